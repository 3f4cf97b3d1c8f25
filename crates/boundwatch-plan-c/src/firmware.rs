//! Without std: the panic handler (abort) and a global allocator that refuses every request.
//! The step allocates nothing and a checked plan does not panic, so neither is reached; the
//! library has no reference to malloc or free.

use core::alloc::{GlobalAlloc, Layout};

unsafe extern "C" {
    /// The C library's abort (newlib, picolibc and glibc have it).
    fn abort() -> !;
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // SAFETY: abort takes no argument and does not return
    unsafe { abort() }
}

/// The global allocator of a library with no heap: every request fails (and a failed request
/// ends in the panic handler).
struct NoHeap;

// SAFETY: never returns memory, so no block is ever shared or freed twice
unsafe impl GlobalAlloc for NoHeap {
    unsafe fn alloc(&self, _: Layout) -> *mut u8 {
        core::ptr::null_mut()
    }

    unsafe fn dealloc(&self, _: *mut u8, _: Layout) {}
}

#[global_allocator]
static ALLOCATOR: NoHeap = NoHeap;
