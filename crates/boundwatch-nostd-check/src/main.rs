//! The no_std proof: a `#![no_std]`, `#![no_main]` program with its own panic handler and a
//! counting bump allocator over a static array. It links only when no crate in its graph uses
//! std (std brings its own panic handler: a second one is a link-time error), runs
//! [`boundwatch_nostd_check::run`], writes the step lines to stdout and the summary to stderr,
//! and exits 0 only when every step was sound and allocation-free.
//!
//! Built alone with `cargo build --profile nostd -p boundwatch-nostd-check --features binary`
//! (panic = "abort"); it is linked by the host's C compiler against libc, which provides only
//! `main`'s start-up, `write` and `abort`.

#![no_std]
#![no_main]
#![deny(missing_docs)]

use core::alloc::{GlobalAlloc, Layout};
use core::fmt::{self, Write};
use core::sync::atomic::{AtomicUsize, Ordering};

/// Bytes of the heap: construction only (the steps allocate nothing).
const HEAP_BYTES: usize = 1 << 20;

/// The heap: a static array handed out front to back, never reused.
struct Heap(core::cell::UnsafeCell<[u8; HEAP_BYTES]>);

// SAFETY: the bump pointer is advanced atomically, so no two allocations overlap.
unsafe impl Sync for Heap {}

static HEAP: Heap = Heap(core::cell::UnsafeCell::new([0; HEAP_BYTES]));
/// Bytes handed out so far.
static USED: AtomicUsize = AtomicUsize::new(0);
/// Allocations so far (reallocations count too).
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

/// A bump allocator that counts: deallocation frees nothing.
struct Bump;

// SAFETY: every returned block lies inside HEAP, is aligned as asked, and no two overlap.
unsafe impl GlobalAlloc for Bump {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        let base = HEAP.0.get() as *mut u8;
        let mut used = USED.load(Ordering::Relaxed);
        loop {
            let address = base as usize + used;
            let start = (address + layout.align() - 1) & !(layout.align() - 1);
            let end = start - base as usize + layout.size();
            if end > HEAP_BYTES {
                return core::ptr::null_mut();
            }
            match USED.compare_exchange_weak(used, end, Ordering::Relaxed, Ordering::Relaxed) {
                // SAFETY: start − base + size ≤ HEAP_BYTES
                Ok(_) => return unsafe { base.add(start - base as usize) },
                Err(now) => used = now,
            }
        }
    }

    unsafe fn dealloc(&self, _: *mut u8, _: Layout) {}
}

#[global_allocator]
static ALLOCATOR: Bump = Bump;

#[link(name = "c")]
unsafe extern "C" {
    fn write(fd: i32, buffer: *const u8, count: usize) -> isize;
    fn abort() -> !;
}

/// A file descriptor as a `fmt::Write`.
struct Fd(i32);

impl Write for Fd {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let mut rest = s.as_bytes();
        while !rest.is_empty() {
            // SAFETY: the pointer and length describe `rest`, a live byte slice
            let written = unsafe { write(self.0, rest.as_ptr(), rest.len()) };
            if written <= 0 {
                return Err(fmt::Error);
            }
            rest = &rest[written as usize..];
        }
        Ok(())
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    let _ = writeln!(Fd(2), "panic: {info}");
    // SAFETY: abort never returns
    unsafe { abort() }
}

/// The precompiled `core` of the host target is built with unwinding and names the personality
/// routine; with panic = "abort" nothing unwinds, so it is never called.
#[unsafe(no_mangle)]
pub extern "C" fn rust_eh_personality() {}

/// As [`rust_eh_personality`]: referenced by the precompiled `core`, never called.
#[unsafe(no_mangle)]
pub extern "C" fn _Unwind_Resume() -> ! {
    // SAFETY: abort never returns
    unsafe { abort() }
}

/// The program: 0 when the run succeeded, 1 otherwise.
#[unsafe(no_mangle)]
pub extern "C" fn main(_argc: i32, _argv: *const *const u8) -> i32 {
    let count = || ALLOCATIONS.load(Ordering::Relaxed);
    match boundwatch_nostd_check::run(&mut Fd(1), &count) {
        Ok(summary) => {
            let _ = writeln!(
                Fd(2),
                "no_std: {} steps sound and allocation-free, {} candidates accepted; construction: {} allocations, \
                 {} heap bytes",
                summary.steps,
                summary.accepted,
                summary.construction_allocations,
                USED.load(Ordering::Relaxed)
            );
            0
        }
        Err(failure) => {
            let _ = writeln!(Fd(2), "no_std: {failure}");
            1
        }
    }
}
