//! Where the C API keeps things in the build without `std` (a microcontroller's static
//! library, `--no-default-features --features embedded`): controllers in a static pool, one
//! static last-error buffer, and panics, which only a bug can cause (every argument is
//! checked), recorded by the panic handler in a RAM record that survives a reset and handed
//! to the firmware's `fsmc_fault_hook`. Nothing is allocated.
//!
//! The API must be called from one thread of control: the pool and the last-error buffer are
//! not protected against an interrupt handler calling `fsmc_*` while the main loop does.

use super::{FsmcController, Message};
use core::cell::UnsafeCell;
use core::ffi::c_char;
use core::fmt;
use core::mem::MaybeUninit;
use core::sync::atomic::{AtomicBool, Ordering};

/// The largest plant order (`design.n`) of this build.
pub const FSMC_MAX_ORDER: usize = 8;
const _: () = assert!(FSMC_MAX_ORDER == fsmc_control::MAX_ORDER);
/// How many controllers can exist at once (each takes one slot of a static pool).
pub const FSMC_POOL_SIZE: usize = 2;

/// State of a single thread of control (see the module's documentation): `Sync` because the
/// API is documented as not reentrant.
struct Global<T>(UnsafeCell<T>);
// SAFETY: every access happens from the one thread of control that calls the API.
unsafe impl<T> Sync for Global<T> {}

static LAST_ERROR: Global<Message> = Global(UnsafeCell::new(Message::new()));
static POOL: Global<[MaybeUninit<FsmcController>; FSMC_POOL_SIZE]> = Global(UnsafeCell::new(
    [const { MaybeUninit::uninit() }; FSMC_POOL_SIZE],
));
static CLAIMED: [AtomicBool; FSMC_POOL_SIZE] = [const { AtomicBool::new(false) }; FSMC_POOL_SIZE];

pub fn set_last_error(message: &Message) {
    // SAFETY: one thread of control (see `Global`); the reference ends with this call.
    unsafe { (*LAST_ERROR.0.get()).copy_from(message) }
}

pub fn last_error() -> *const c_char {
    // SAFETY: as above; only the address is taken.
    unsafe { (*LAST_ERROR.0.get()).as_ptr() }
}

/// A panic does not return here (`panic = "abort"`, see the panic handler): never built.
pub enum Caught {}

impl fmt::Display for Caught {
    fn fmt(&self, _: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {}
    }
}

pub fn guarded<R>(f: impl FnOnce() -> R) -> Result<R, Caught> {
    Ok(f())
}

/// Moves a new controller into a free pool slot (`None` if all are in use).
pub fn store(ctrl: FsmcController) -> Option<&'static mut FsmcController> {
    let slot = CLAIMED.iter().position(|claimed| {
        claimed
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Acquire)
            .is_ok()
    })?;
    // SAFETY: the slot was just claimed by this call, so nothing else refers to it.
    let pool = unsafe { &mut *POOL.0.get() };
    Some(pool.get_mut(slot)?.write(ctrl))
}

/// The pool slot `c` points to, if it is one and holds a live controller: exact (unlike the
/// heap build's best-effort check), so a second `fsmc_free` or a foreign pointer is refused.
fn slot_of(c: *const FsmcController) -> Option<usize> {
    let base = POOL.0.get() as *const FsmcController as usize;
    let size = core::mem::size_of::<FsmcController>();
    let offset = (c as usize).wrapping_sub(base);
    let slot = offset / size;
    let claimed = CLAIMED.get(slot)?.load(Ordering::Acquire);
    (!c.is_null() && offset % size == 0 && claimed).then_some(slot)
}

pub unsafe fn controller<'a>(c: *mut FsmcController) -> Option<&'a mut FsmcController> {
    slot_of(c)?;
    // SAFETY: a claimed slot of the pool, initialised by `store`.
    let ctrl = unsafe { &mut *c };
    ctrl.is_live().then_some(ctrl)
}

pub unsafe fn release(c: *mut FsmcController) {
    if let Some(slot) = slot_of(c).and_then(|slot| CLAIMED.get(slot)) {
        slot.store(false, Ordering::Release);
    }
}

/// Size of one controller in bytes: the RAM one more pool slot costs.
#[unsafe(no_mangle)]
pub extern "C" fn fsmc_controller_size() -> usize {
    core::mem::size_of::<FsmcController>()
}

/// Capacity of the fault record, including the terminating NUL.
const FAULT_CAPACITY: usize = 160;
/// Marks a record as written by this library (RAM that is not cleared holds anything).
const FAULT_MAGIC: u32 = 0x4641_554c; // "FAUL"

/// The last fault, NUL-terminated. In section `.uninit.fsmc_fault`, which the firmware's
/// linker script places outside `.bss` (NOLOAD, not cleared at start-up), so that the
/// record survives a reset.
#[unsafe(link_section = ".uninit.fsmc_fault")]
static FAULT: Global<([u8; FAULT_CAPACITY], u32)> =
    Global(UnsafeCell::new(([0; FAULT_CAPACITY], 0)));

/// The fault the library recorded before the last reset ("fsmc: panicked at FILE:LINE:
/// MESSAGE"), or NULL if none.
#[unsafe(no_mangle)]
pub extern "C" fn fsmc_last_fault() -> *const c_char {
    // SAFETY: one thread of control; a record is trusted only with its magic number.
    let (text, valid) = unsafe { &mut *FAULT.0.get() };
    if *valid != FAULT_MAGIC {
        return core::ptr::null();
    }
    if let Some(last) = text.last_mut() {
        *last = 0;
    }
    text.as_ptr() as *const c_char
}

/// Writes the fault record (only the panic handler does, once: it never returns).
#[cfg(target_os = "none")]
struct FaultWriter {
    len: usize,
}

#[cfg(target_os = "none")]
impl fmt::Write for FaultWriter {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        // SAFETY: see the type's documentation.
        let (text, _) = unsafe { &mut *FAULT.0.get() };
        for &byte in s.as_bytes() {
            match text.get_mut(self.len) {
                Some(slot) if self.len + 1 < FAULT_CAPACITY => *slot = byte,
                _ => break,
            }
            self.len += 1;
        }
        if let Some(nul) = text.get_mut(self.len) {
            *nul = 0;
        }
        Ok(())
    }
}

#[cfg(target_os = "none")]
unsafe extern "C" {
    /// Provided by the firmware (a link error otherwise): called with the fault record's text
    /// ("fsmc: panicked at FILE:LINE: MESSAGE") when the library hits a bug. It should not
    /// return: put the actuator in its safe state and reset (the record survives the reset,
    /// see `fsmc_last_fault`). If it returns, the library executes a permanently undefined
    /// instruction (a HardFault).
    fn fsmc_fault_hook(message: *const c_char);
}

#[cfg(target_os = "none")]
#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    let mut writer = FaultWriter { len: 0 };
    let _ = fmt::Write::write_fmt(&mut writer, format_args!("fsmc: {info}"));
    // SAFETY: see FaultWriter; the hook is the firmware's, declared in the header.
    unsafe {
        (*FAULT.0.get()).1 = FAULT_MAGIC;
        fsmc_fault_hook(FAULT.0.get() as *const c_char);
    }
    loop {
        #[cfg(target_arch = "arm")]
        // SAFETY: `udf` raises an exception (HardFault) and has no other effect.
        unsafe {
            core::arch::asm!("udf #0xfe")
        };
    }
}

/// Raises a panic inside the library: for the firmware test of the fault record only (a
/// build with the feature `fault-probe`; never in a shipped library).
#[cfg(feature = "fault-probe")]
#[unsafe(no_mangle)]
pub extern "C" fn fsmc_fault_probe(index: usize) -> f64 {
    let values = [1.0, 2.0, 3.0];
    values[index]
}
