# The C examples over the C interface (crates/boundwatch-ffi), linked against its static library.
#
#   make -C examples/c            builds monitor and bench (runs `cargo build --release -p
#                                 boundwatch-ffi` first: a no-op when the library is current)
#   make -C examples/c CARGO=     uses the library already built in target/release
#   make -C examples/c boundwatch.pc   writes a pkg-config file for this build tree
#
# Other C projects: `pkg-config --cflags --libs boundwatch` with PKG_CONFIG_PATH set to this
# folder (after `make boundwatch.pc`): the static library and what it needs, or the flags below.
# (The shared library is target/release/libboundwatch_ffi.so.)

ROOT := $(abspath ../..)
LIBDIR := $(ROOT)/target/release
INCLUDE := $(ROOT)/crates/boundwatch-ffi/include
LIB := $(LIBDIR)/libboundwatch_ffi.a
CARGO ?= cargo
CC ?= cc
CFLAGS ?= -O2 -Wall -Wextra -Werror -std=c11
CXX ?= c++
CXXFLAGS ?= -O2 -Wall -Wextra -Werror -std=c++17
# what the Rust standard library needs from the system (`cargo rustc --print native-static-libs`)
NATIVE_LIBS := -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc
# unused sections dropped, as rustc links: in a build with the `lmi` feature the solver's
# single-precision paths refer to LAPACK routines the pure-Rust LAPACK shim does not define
# (only the double-precision ones are used)
LDFLAGS ?= -Wl,--gc-sections

.PHONY: all library clean
all: monitor bench

library:
ifneq ($(CARGO),)
	cd $(ROOT) && $(CARGO) build --release -p boundwatch-ffi
endif

$(LIB): library

monitor: monitor.c $(INCLUDE)/boundwatch.h $(LIB)
	$(CC) $(CFLAGS) -I$(INCLUDE) -o $@ monitor.c $(LIB) $(LDFLAGS) $(NATIVE_LIBS)

bench: bench.c $(INCLUDE)/boundwatch.h $(LIB)
	$(CC) $(CFLAGS) -I$(INCLUDE) -o $@ bench.c $(LIB) $(LDFLAGS) $(NATIVE_LIBS)

monitor_cpp: monitor.cpp $(INCLUDE)/boundwatch.h $(INCLUDE)/boundwatch.hpp $(LIB)
	$(CXX) $(CXXFLAGS) -I$(INCLUDE) -o $@ monitor.cpp $(LIB) $(LDFLAGS) $(NATIVE_LIBS)

boundwatch.pc:
	printf 'libdir=%s\nincludedir=%s\n\nName: boundwatch\nDescription: %s\nVersion: %s\nCflags: -I$${includedir}\nLibs: $${libdir}/libboundwatch_ffi.a %s\n' \
		'$(LIBDIR)' '$(INCLUDE)' 'Sound interval observers and run-time monitors (C interface)' \
		"$$(sed -n 's/^version = "\(.*\)"/\1/p' $(ROOT)/Cargo.toml | head -1)" '$(LDFLAGS) $(NATIVE_LIBS)' > $@

clean:
	rm -f monitor bench monitor_cpp boundwatch.pc
