//! Where the C API keeps things in the `std` build (libfsmc.so, the FMU binaries):
//! controllers on the heap, the last error per thread, panics caught at the boundary.

use super::{FsmcController, Message};
use core::ffi::c_char;
use core::fmt;
use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind};

thread_local! {
    /// The message of the last failing or warning `fsmc_*` call on this thread.
    static LAST_ERROR: RefCell<Message> = const { RefCell::new(Message::new()) };
}

pub fn set_last_error(message: &Message) {
    let _ = LAST_ERROR.try_with(|m| {
        if let Ok(mut m) = m.try_borrow_mut() {
            m.copy_from(message);
        }
    });
}

pub fn last_error() -> *const c_char {
    // The pointer stays valid after the borrow ends: the buffer lives as long as the thread.
    LAST_ERROR
        .try_with(|m| m.try_borrow().map(|m| m.as_ptr()).ok())
        .ok()
        .flatten()
        .unwrap_or(c"(the thread's error buffer is unavailable)".as_ptr())
}

/// A panic caught at the C boundary.
pub struct Caught(Box<dyn std::any::Any + Send>);

impl fmt::Display for Caught {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(s) = self.0.downcast_ref::<&str>() {
            f.write_str(s)
        } else if let Some(s) = self.0.downcast_ref::<String>() {
            f.write_str(s)
        } else {
            f.write_str("panic")
        }
    }
}

/// Runs `f`, catching a panic (a bug) so that it becomes `FSMC_INTERNAL_ERROR`.
pub fn guarded<R>(f: impl FnOnce() -> R) -> Result<R, Caught> {
    catch_unwind(AssertUnwindSafe(f)).map_err(Caught)
}

/// Moves a new controller to the heap (never refused).
pub fn store(ctrl: FsmcController) -> Option<&'static mut FsmcController> {
    Some(Box::leak(Box::new(ctrl)))
}

/// The controller behind `c`, if `c` passes the checks `FsmcController` documents.
pub unsafe fn controller<'a>(c: *mut FsmcController) -> Option<&'a mut FsmcController> {
    if c.is_null() || (c as usize) % core::mem::align_of::<FsmcController>() != 0 {
        return None;
    }
    // SAFETY: non-NULL and aligned; the caller promises it came from fsmc_create and was not
    // freed. The magic number catches some violations of that promise.
    let ctrl = unsafe { &mut *c };
    ctrl.is_live().then_some(ctrl)
}

/// Frees a controller that `controller` accepted and whose magic number was cleared.
pub unsafe fn release(c: *mut FsmcController) {
    // SAFETY: `c` was produced by Box::leak in `store` and is freed once (magic cleared).
    let boxed = unsafe { Box::from_raw(c) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}
