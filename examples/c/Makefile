# The C examples over the C interface (crates/boundwatch-ffi), linked against its static library.
#
#   make -C examples/c            builds monitor, bench and plan_monitor (runs `cargo build --release -p
#                                 boundwatch-ffi` first: a no-op when the library is current)
#   make -C examples/c CARGO=     uses the library already built in target/release
#   make -C examples/c boundwatch.pc   writes a pkg-config file for this build tree
#   make -C examples/c plan_monitor    the exported ACC plan (acc_plan/, `boundwatch export
#                                 examples/acc_nominal.toml --format c --out examples/c/acc_plan`)
#                                 over the no_std library (`cargo build --profile nostd -p
#                                 boundwatch-plan-c --no-default-features`), with no allocator
#   make -C examples/c plan_bank_monitor   the same program over the exported ACC bank
#                                 (acc_bank_plan/, `boundwatch export examples/acc_bank.toml
#                                 --format c --out examples/c/acc_bank_plan`)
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
# the plan's no_std static library: it needs only the C library's abort (and memcpy, memset)
PLAN_LIB := $(ROOT)/target/nostd/libboundwatch_plan_c.a
PLAN_INCLUDE := $(ROOT)/crates/boundwatch-plan-c/include
# every allocation from the program and the library goes to wrappers that abort
NO_HEAP := -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free

.PHONY: all library plan-library clean FORCE
all: monitor bench plan_monitor plan_bank_monitor

# the libraries are cargo's to keep current: asked every time (FORCE), and the programs are
# relinked only when cargo rewrote them (make reads a target's time again after its recipe)
library: $(LIB)
$(LIB): FORCE
ifneq ($(CARGO),)
	cd $(ROOT) && $(CARGO) build --release -p boundwatch-ffi
endif

plan-library: $(PLAN_LIB)
$(PLAN_LIB): FORCE
ifneq ($(CARGO),)
	cd $(ROOT) && $(CARGO) build --profile nostd -p boundwatch-plan-c --no-default-features
endif

FORCE:

plan_monitor: plan_monitor.c acc_plan/boundwatch_plan.c acc_plan/boundwatch_plan.h $(PLAN_INCLUDE)/bw_plan.h $(PLAN_LIB)
	$(CC) $(CFLAGS) -I$(PLAN_INCLUDE) -Iacc_plan -o $@ plan_monitor.c acc_plan/boundwatch_plan.c $(PLAN_LIB) \
		$(LDFLAGS) $(NO_HEAP)

plan_bank_monitor: plan_monitor.c acc_bank_plan/boundwatch_plan.c acc_bank_plan/boundwatch_plan.h $(PLAN_INCLUDE)/bw_plan.h $(PLAN_LIB)
	$(CC) $(CFLAGS) -I$(PLAN_INCLUDE) -Iacc_bank_plan -o $@ plan_monitor.c acc_bank_plan/boundwatch_plan.c $(PLAN_LIB) \
		$(LDFLAGS) $(NO_HEAP)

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
	rm -f monitor bench monitor_cpp plan_monitor plan_bank_monitor boundwatch.pc
