//! The direct C API allocates only in `fsmc_create`: `fsmc_step` (also when it fails),
//! `fsmc_signals`, `fsmc_reset` and the message getters never touch the heap. Checked with a
//! counting global allocator (this test binary only).

use fsmc_capi::{
    FsmcController, FsmcDesign, FsmcSignals, FsmcStatus, fsmc_create, fsmc_free, fsmc_last_error,
    fsmc_message, fsmc_reset, fsmc_signals, fsmc_step,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator and only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn nothing_allocates_after_create() {
    let (a, b, c) = ([2.0, 0.0, 1.0, 0.0], [1.0, 0.0], [1.0, 1.0]);
    let design = FsmcDesign {
        n: 2,
        a: a.as_ptr(),
        b: b.as_ptr(),
        c: c.as_ptr(),
        lambda: 2.0,
        gamma: 2.0,
        delta: 16.08,
        beta: 100.0,
        rho: 1.2,
        epsilon: 0.5,
        u0: 0.0,
    };
    let mut ctrl: *mut FsmcController = std::ptr::null_mut();
    // SAFETY: valid pointers throughout; the controller is live until fsmc_free.
    unsafe {
        assert_eq!(fsmc_create(&design, 1e-3, &mut ctrl), FsmcStatus::FSMC_OK);
        // Touch the thread's message buffer once so that its lazy set-up is not counted.
        let _ = fsmc_last_error();
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let mut x = [1.0, 1.0];
        let x_ref = [0.1, 0.0];
        let mut s = FsmcSignals::default();
        for k in 0..5000 {
            let r = if k % 2 == 0 {
                std::ptr::null()
            } else {
                x_ref.as_ptr()
            };
            assert_eq!(
                fsmc_step(ctrl, x.as_ptr(), r, 2, &mut s),
                FsmcStatus::FSMC_OK
            );
            x = [x[0] + 1e-3 * (2.0 * x[0] + s.u), x[1] + 1e-3 * x[0]];
        }
        let nan = [f64::NAN, 0.0];
        assert_eq!(
            fsmc_step(ctrl, nan.as_ptr(), std::ptr::null(), 2, &mut s),
            FsmcStatus::FSMC_INVALID_ARGUMENT
        );
        assert_eq!(
            fsmc_step(ctrl, x.as_ptr(), std::ptr::null(), 5, &mut s),
            FsmcStatus::FSMC_INVALID_ARGUMENT
        );
        assert_eq!(
            fsmc_step(
                std::ptr::null_mut(),
                x.as_ptr(),
                std::ptr::null(),
                2,
                &mut s
            ),
            FsmcStatus::FSMC_INVALID_ARGUMENT
        );
        let _ = fsmc_message(ctrl);
        let _ = fsmc_last_error();
        assert_eq!(fsmc_signals(ctrl, &mut s), FsmcStatus::FSMC_OK);
        assert_eq!(fsmc_reset(ctrl), FsmcStatus::FSMC_OK);
        let after = ALLOCATIONS.load(Ordering::SeqCst);
        assert_eq!(after - before, 0, "allocations after fsmc_create");
        fsmc_free(ctrl);
    }
}
