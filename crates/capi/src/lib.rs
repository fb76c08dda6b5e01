//! The direct embedded C API (`fsmc_*`): a controller from a design given as plain arrays,
//! stepped with a measured state, without an FMI host. See `docs/use-from-c.md` and the
//! generated header `include/fsmc.h`.
//!
//! A thin shell over [`Design`] and [`Fsmc`]: every pointer and length is checked here, every
//! entry point catches panics, and nothing allocates after `fsmc_create` (messages go to
//! fixed-size buffers). Messages: the controller keeps the message of its last failing or
//! warning call (`fsmc_message`); every failing or warning call also leaves its message in a
//! per-thread buffer (`fsmc_last_error`), which is the only way to learn why `fsmc_create`
//! failed. There is no process-global mutable state.
//!
//! Two builds of one source: with the default feature `std` (libfsmc.so, the FMU binaries:
//! controllers on the heap, panics caught, module `hosted`) and with `embedded` instead (a
//! static library for a microcontroller: `#![no_std]`, at most `FSMC_MAX_ORDER` states,
//! controllers in a static pool, a fault handler, module `embedded`; docs/embedded.md).
// The safety contract of every function here is the one documented in the header.
#![allow(clippy::missing_safety_doc)]
#![cfg_attr(not(any(feature = "std", test)), no_std)]

#[cfg(all(feature = "std", feature = "embedded"))]
compile_error!("fsmc-capi: choose `std` (the default) or `embedded`, not both");
#[cfg(not(any(feature = "std", feature = "embedded")))]
compile_error!("fsmc-capi: build with `std` (the default) or `embedded`");

#[cfg(not(feature = "std"))]
mod embedded;
#[cfg(not(feature = "std"))]
use embedded as shell;
#[cfg(not(feature = "std"))]
pub use embedded::{FSMC_MAX_ORDER, FSMC_POOL_SIZE, fsmc_controller_size, fsmc_last_fault};
#[cfg(feature = "std")]
mod hosted;
#[cfg(feature = "std")]
use hosted as shell;

use core::ffi::c_char;
use core::fmt::Write as _;
use fsmc_control::storage::{DMatrix, DVector, Row, RowDVector, filled};
use fsmc_control::{BaselineGains, Controller, Design, Gains, Law, Signals};

/// Status of every `fsmc_*` call that can fail.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FsmcStatus {
    /// Success.
    FSMC_OK = 0,
    /// Success with a finding worth reading (e.g. the sample period makes the estimator
    /// oscillate); the message says what. `fsmc_create` has created the controller.
    FSMC_WARNING = 1,
    /// A NULL pointer, a wrong size, a pointer that is not a controller (see `FsmcController`)
    /// or a non-finite measurement; nothing changed.
    FSMC_INVALID_ARGUMENT = 2,
    /// The design or the sample period was rejected (the checks of docs/maths.md, "Design
    /// checks"); no controller.
    FSMC_INVALID_DESIGN = 3,
    /// A bug: a panic was caught. The controller must be reset (or freed) before it steps again.
    FSMC_INTERNAL_ERROR = 4,
    /// The measurement is finite, but the law's result at it is not (it overflows double
    /// precision for this design): nothing changed, the controller is as before the call and
    /// steps on with the next measurement. No call returns `FSMC_OK` with a NaN or an
    /// infinity.
    FSMC_OUT_OF_RANGE = 5,
}

/// A design as plain arrays: the plant model `dx/dt = A x + B (u + d)`, the surface row `C`
/// and the gains (docs/maths.md gives the meaning of each). The arrays are read by
/// `fsmc_create` only.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct FsmcDesign {
    /// Number of plant states.
    pub n: usize,
    /// `n*n` entries, row-major: `a[i*n + j]` is `A[i][j]`.
    pub a: *const f64,
    /// `n` entries: the input vector `B`.
    pub b: *const f64,
    /// `n` entries: the surface row vector `C` (`z = C x`).
    pub c: *const f64,
    /// Surface slope (> 0).
    pub lambda: f64,
    /// Linear reaching gain (> 0; 2 in the paper's example).
    pub gamma: f64,
    /// Switching gain (> 0; must exceed the perturbation bound).
    pub delta: f64,
    /// Estimator linear gain (> 0).
    pub beta: f64,
    /// Estimator nonlinear gain (> 0).
    pub rho: f64,
    /// Estimator smoothing width (> 0).
    pub epsilon: f64,
    /// Initial value of the integrator state `u`.
    pub u0: f64,
}

/// The controller's signals at one sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FsmcSignals {
    /// Control for the plant over the coming sample period (the integrator state).
    pub u: f64,
    /// Switching signal `du/dt`.
    pub omega: f64,
    /// Estimated sliding variable.
    pub sigma_hat: f64,
    /// Estimated matched disturbance.
    pub d_hat: f64,
}

impl From<Signals> for FsmcSignals {
    fn from(s: Signals) -> FsmcSignals {
        FsmcSignals {
            u: s.u,
            omega: s.omega,
            sigma_hat: s.sigma_hat,
            d_hat: s.d_hat,
        }
    }
}

/// Capacity of a message buffer, including the terminating NUL.
const MESSAGE_CAPACITY: usize = 512;

/// A NUL-terminated message in a fixed buffer: writing never allocates; a message too long
/// is cut at a character boundary.
struct Message {
    bytes: [u8; MESSAGE_CAPACITY],
    len: usize,
}

impl Message {
    const fn new() -> Message {
        Message {
            bytes: [0; MESSAGE_CAPACITY],
            len: 0,
        }
    }

    fn clear(&mut self) {
        self.len = 0;
        self.bytes[0] = 0;
    }

    fn set(&mut self, args: core::fmt::Arguments<'_>) {
        self.clear();
        let _ = self.write_fmt(args);
    }

    fn copy_from(&mut self, other: &Message) {
        self.bytes = other.bytes;
        self.len = other.len;
    }

    fn as_ptr(&self) -> *const c_char {
        self.bytes.as_ptr() as *const c_char
    }

    fn as_str(&self) -> &str {
        let bytes = self.bytes.get(..self.len).unwrap_or(&[]);
        core::str::from_utf8(bytes).unwrap_or("")
    }
}

impl core::fmt::Write for Message {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        // Checked accesses only: no panic path (the embedded build has no unwinding).
        let room = (MESSAGE_CAPACITY - 1).saturating_sub(self.len);
        let mut take = s.len().min(room);
        while take > 0 && !s.is_char_boundary(take) {
            take -= 1;
        }
        let end = self.len + take;
        let Some(dst) = self.bytes.get_mut(self.len..end) else {
            return Err(core::fmt::Error);
        };
        // A NUL inside the text would cut the C string short: replace it.
        for (dst, src) in dst.iter_mut().zip(s.as_bytes()) {
            *dst = if *src == 0 { b' ' } else { *src };
        }
        self.len = end;
        if let Some(nul) = self.bytes.get_mut(end) {
            *nul = 0;
        }
        Ok(())
    }
}

fn set_last_error(message: &Message) {
    shell::set_last_error(message);
}

/// Reports a failure that has no controller to keep it.
fn fail(status: FsmcStatus, args: core::fmt::Arguments<'_>) -> FsmcStatus {
    let mut m = Message::new();
    m.set(args);
    set_last_error(&m);
    status
}

/// Tells a live controller from a stray pointer (and from a freed one, most of the time).
const MAGIC: u64 = 0x4653_4d43_4341_5049; // "FSMCCAPI"

/// An FSMC for one plant and one sample period. Opaque in C.
///
/// What every function checks about a `FsmcController *` before it uses it: that it is not
/// NULL, that it is aligned for the struct (8 bytes), and that the struct holds the 64-bit
/// magic number `fsmc_create` writes and `fsmc_free` clears. A pointer that fails a check is
/// refused: `FSMC_INVALID_ARGUMENT` (with `fsmc_last_error()` saying so), `0` from
/// `fsmc_order`, NaN from `fsmc_sample_period`, a fixed message from `fsmc_message`, nothing
/// from `fsmc_free`. So a foreign pointer to readable memory is almost always refused, and so is
/// a second `fsmc_free` (or any call) on a controller whose memory the allocator has not
/// reused yet; this detection is best-effort, not a guarantee.
///
/// Undefined behaviour, not detected: a pointer to memory that cannot be read (a crash); any
/// use of a controller after `fsmc_free` (the check above reads freed memory, which valgrind
/// reports, and a reused block can hold anything, even the magic number); calls with the same
/// controller from two threads at once (a controller belongs to one thread at a time;
/// different controllers may run in parallel); arrays shorter than the lengths passed (the
/// library checks NULL, alignment and that the length fits in memory, not the memory itself).
pub struct FsmcController {
    magic: u64,
    controller: Controller,
    /// The design's `u0`: `u` before the first step.
    u0: f64,
    sample_period: f64,
    /// `n` zeros: the set point when the caller passes `x_ref = NULL`.
    zeros: Row,
    /// The signals of the last successful step (zeros and `u = u0` before the first).
    last: FsmcSignals,
    /// A step panicked: refuse to step until reset.
    poisoned: bool,
    message: Message,
}

/// Records a failure (or warning) of a controller in its message and in the thread's buffer.
fn report(message: &mut Message, status: FsmcStatus, args: core::fmt::Arguments<'_>) -> FsmcStatus {
    message.set(args);
    set_last_error(message);
    status
}

impl FsmcController {
    fn is_live(&self) -> bool {
        self.magic == MAGIC
    }
}

/// The controller behind `c`, if `c` is one of ours.
unsafe fn controller<'a>(c: *mut FsmcController) -> Option<&'a mut FsmcController> {
    // SAFETY: the shell checks the pointer as `FsmcController` documents.
    unsafe { shell::controller(c) }
}

/// A C array as a slice: NULL is only accepted for length 0.
unsafe fn slice<'a, T>(ptr: *const T, len: usize) -> Result<&'a [T], &'static str> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err("is NULL");
    }
    if (ptr as usize) % core::mem::align_of::<T>() != 0 {
        return Err("is not aligned");
    }
    if len > isize::MAX as usize / core::mem::size_of::<T>().max(1) {
        return Err("is too long");
    }
    // SAFETY: non-NULL, aligned, size in range; the caller promises `len` valid elements.
    Ok(unsafe { core::slice::from_raw_parts(ptr, len) })
}

/// The library's version, e.g. `"0.1.0"`: a static string.
#[unsafe(no_mangle)]
pub extern "C" fn fsmc_version() -> *const c_char {
    const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
    VERSION.as_ptr() as *const c_char
}

/// The message of the last failing or warning `fsmc_*` call on the calling thread (`""` if
/// none). Valid until the next `fsmc_*` call on this thread; never NULL.
#[unsafe(no_mangle)]
pub extern "C" fn fsmc_last_error() -> *const c_char {
    shell::last_error()
}

/// The message of the last failing or warning call on controller `c` (`""` if none). Valid
/// until the next call with `c`; never NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fsmc_message(c: *const FsmcController) -> *const c_char {
    // SAFETY: validated by `controller`; only read.
    match unsafe { controller(c as *mut FsmcController) } {
        Some(ctrl) => ctrl.message.as_ptr(),
        None => c"not a controller (NULL, freed or foreign pointer)".as_ptr(),
    }
}

/// Creates a controller from `design` (copied: the arrays may be freed afterwards), checked
/// as docs/maths.md describes, for steps of `sample_period` seconds. On `FSMC_OK` or
/// `FSMC_WARNING`, `*out` is a controller to free with `fsmc_free`; otherwise `*out` is NULL
/// and `fsmc_last_error()` says why.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fsmc_create(
    design: *const FsmcDesign,
    sample_period: f64,
    out: *mut *mut FsmcController,
) -> FsmcStatus {
    // SAFETY: the caller's promises are those of fsmc_create_law.
    unsafe {
        create_controller(
            design,
            FsmcLaw::FSMC_LAW_FSMC as i32,
            sample_period,
            out,
            "fsmc_create",
        )
    }
}

/// The laws of `fsmc_create_law`, with the values of the FMUs' `law` enumeration
/// (docs/fmus.md): the paper's FSMC, the baseline laws (their gains at the FMU's defaults
/// `k = 2`, `delta_c = 1.5`, `phi = 0.05`, `sta_L = 5`) and the implicit laws
/// (docs/implicit.md; `implicit_fsmc` with its predictor's defaults, 80 rad/s and 10 per s;
/// not in the embedded build, which refuses it).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(non_camel_case_types)]
pub enum FsmcLaw {
    FSMC_LAW_FSMC = 1,
    FSMC_LAW_SMC = 2,
    FSMC_LAW_BOUNDARY_LAYER = 3,
    FSMC_LAW_SUPER_TWISTING = 4,
    FSMC_LAW_IMPLICIT_FSMC = 5,
    FSMC_LAW_IMPLICIT_SUPER_TWISTING = 6,
}

/// `fsmc_create` for any law: `law` is one of the `FsmcLaw` values (an `int`, so that a
/// wrong value is refused with `FSMC_INVALID_ARGUMENT`, not undefined behaviour).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fsmc_create_law(
    design: *const FsmcDesign,
    law: i32,
    sample_period: f64,
    out: *mut *mut FsmcController,
) -> FsmcStatus {
    // SAFETY: the caller's promises are passed on.
    unsafe { create_controller(design, law, sample_period, out, "fsmc_create_law") }
}

/// `law = 1, 2, ...` of the laws this build runs, for messages (no allocation).
struct LawValues;

impl core::fmt::Display for LawValues {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let mut first = true;
        for law in Law::ALL.into_iter().filter(|l| l.available()) {
            if !first {
                f.write_str(", ")?;
            }
            first = false;
            write!(f, "{} = {}", law.name(), law.value())?;
        }
        Ok(())
    }
}

/// Creates a controller of any law (`function` names the entry point in messages).
unsafe fn create_controller(
    design: *const FsmcDesign,
    law: i32,
    sample_period: f64,
    out: *mut *mut FsmcController,
    function: &str,
) -> FsmcStatus {
    use FsmcStatus::*;
    if out.is_null() || (out as usize) % core::mem::align_of::<*mut FsmcController>() != 0 {
        return fail(
            FSMC_INVALID_ARGUMENT,
            format_args!("{function}: out is NULL or not aligned"),
        );
    }
    // SAFETY: non-NULL and aligned; the caller promises a writable pointer.
    let out = unsafe { &mut *out };
    *out = core::ptr::null_mut();
    // SAFETY: NULL-checked by `as_ref`; the caller promises a valid struct.
    let Some(d) = (unsafe { design.as_ref() }) else {
        return fail(
            FSMC_INVALID_ARGUMENT,
            format_args!("{function}: design is NULL"),
        );
    };
    let Some(law) = Law::from_value(law) else {
        return fail(
            FSMC_INVALID_ARGUMENT,
            format_args!("{function}: law = {law}: expected one of {LawValues}"),
        );
    };
    let mut why = Message::new();
    // SAFETY: `create`'s contract is this function's (the arrays of `d`).
    match shell::guarded(|| unsafe { create(d, law, sample_period, &mut why) }) {
        Ok(Ok(ctrl)) => {
            let Some(ctrl) = shell::store(ctrl) else {
                return fail(
                    FSMC_INVALID_ARGUMENT,
                    format_args!(
                        "{function}: all {} controllers of this build are in use (fsmc_free one)",
                        POOL_SIZE
                    ),
                );
            };
            let status = if why.len > 0 {
                report(
                    &mut ctrl.message,
                    FSMC_WARNING,
                    format_args!("{function}: {}", why.as_str()),
                )
            } else {
                FSMC_OK
            };
            *out = ctrl;
            status
        }
        Ok(Err(status)) => fail(status, format_args!("{function}: {}", why.as_str())),
        Err(panic) => fail(
            FSMC_INTERNAL_ERROR,
            format_args!("{function}: panic: {panic}"),
        ),
    }
}

/// How many controllers can exist at once (only the embedded build has a limit).
#[cfg(feature = "std")]
const POOL_SIZE: usize = usize::MAX;
#[cfg(not(feature = "std"))]
const POOL_SIZE: usize = FSMC_POOL_SIZE;

/// The checks of `fsmc_create` and the new controller; on failure (the status) and on a
/// warning, `why` says what.
unsafe fn create(
    d: &FsmcDesign,
    law: Law,
    sample_period: f64,
    why: &mut Message,
) -> Result<FsmcController, FsmcStatus> {
    use FsmcStatus::*;
    let n = d.n;
    if n == 0 {
        why.set(format_args!("design.n is 0: the plant has no states"));
        return Err(FSMC_INVALID_DESIGN);
    }
    #[cfg(not(feature = "std"))]
    if n > FSMC_MAX_ORDER {
        why.set(format_args!(
            "design.n = {n} exceeds FSMC_MAX_ORDER = {FSMC_MAX_ORDER} of this build"
        ));
        return Err(FSMC_INVALID_ARGUMENT);
    }
    let Some(nn) = n.checked_mul(n) else {
        why.set(format_args!("design.n = {n} is too large"));
        return Err(FSMC_INVALID_ARGUMENT);
    };
    let arrays = [
        ("design.a", d.a, nn),
        ("design.b", d.b, n),
        ("design.c", d.c, n),
    ];
    let mut slices: [&[f64]; 3] = [&[], &[], &[]];
    for ((name, ptr, len), slot) in arrays.into_iter().zip(slices.iter_mut()) {
        // SAFETY: checked in `slice`; the caller promises `len` readable doubles.
        match unsafe { slice(ptr, len) } {
            Ok(s) => *slot = s,
            Err(e) => {
                why.set(format_args!("{name} {e} (length {len})"));
                return Err(FSMC_INVALID_ARGUMENT);
            }
        }
    }
    let [a, b, c] = slices;
    let gains = Gains {
        lambda: d.lambda,
        gamma: d.gamma,
        delta: d.delta,
        beta: d.beta,
        rho: d.rho,
        epsilon: d.epsilon,
    };
    let design = Design::new(
        DMatrix::from_row_slice(n, n, a),
        DVector::from_column_slice(b),
        RowDVector::from_row_slice(c),
        gains,
        d.u0,
    );
    let design = match design {
        Ok(design) => design,
        Err(e) => {
            why.set(format_args!("{e}"));
            return Err(FSMC_INVALID_DESIGN);
        }
    };
    if law.has_estimator() {
        match design.check_sample_period(sample_period) {
            Ok(Some(warning)) => why.set(format_args!("{warning}")),
            Ok(None) => why.clear(),
            Err(e) => {
                why.set(format_args!("{e}"));
                return Err(FSMC_INVALID_DESIGN);
            }
        }
    } else if sample_period.is_finite() && sample_period > 0.0 {
        why.clear();
    } else {
        why.set(format_args!(
            "sample_period = {}: must be a positive number of seconds",
            fsmc_control::Readable(sample_period)
        ));
        return Err(FSMC_INVALID_DESIGN);
    }
    let mut controller = Controller::new(&design, law, BaselineGains::DEFAULT);
    controller.prepare(sample_period);
    Ok(FsmcController {
        magic: MAGIC,
        last: FsmcSignals {
            u: design.u0(),
            ..FsmcSignals::default()
        },
        controller,
        u0: design.u0(),
        sample_period,
        zeros: filled(0.0, n),
        poisoned: false,
        message: Message::new(),
    })
}

/// One sample: computes the signals for the measured state `x` (`n` entries) and set point
/// `x_ref` (`n` entries, or NULL for zeros), writes them to `*out` (may be NULL) and advances
/// the controller by its sample period. `out->u` is the control to apply until the next
/// sample. Does not allocate. On failure nothing changes: a non-finite `x` or `x_ref` is
/// `FSMC_INVALID_ARGUMENT`, a finite one at which the law overflows `FSMC_OUT_OF_RANGE`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fsmc_step(
    c: *mut FsmcController,
    x: *const f64,
    x_ref: *const f64,
    n: usize,
    out: *mut FsmcSignals,
) -> FsmcStatus {
    use FsmcStatus::*;
    // SAFETY: validated by `controller`.
    let Some(ctrl) = (unsafe { controller(c) }) else {
        return fail(
            FSMC_INVALID_ARGUMENT,
            format_args!("fsmc_step: not a controller (NULL, freed or foreign pointer)"),
        );
    };
    if ctrl.poisoned {
        return report(
            &mut ctrl.message,
            FSMC_INTERNAL_ERROR,
            format_args!("fsmc_step: an earlier step failed internally; call fsmc_reset first"),
        );
    }
    let order = ctrl.zeros.len();
    if n != order {
        return report(
            &mut ctrl.message,
            FSMC_INVALID_ARGUMENT,
            format_args!("fsmc_step: n = {n}, but the controller has {order} states"),
        );
    }
    if !out.is_null() && (out as usize) % core::mem::align_of::<FsmcSignals>() != 0 {
        return report(
            &mut ctrl.message,
            FSMC_INVALID_ARGUMENT,
            format_args!("fsmc_step: out is not aligned"),
        );
    }
    // SAFETY: checked in `slice`; the caller promises `n` readable doubles.
    let x = match unsafe { slice(x, n) } {
        Ok(x) => x,
        Err(e) => {
            return report(
                &mut ctrl.message,
                FSMC_INVALID_ARGUMENT,
                format_args!("fsmc_step: x {e}"),
            );
        }
    };
    let x_ref = if x_ref.is_null() {
        &ctrl.zeros[..]
    } else {
        // SAFETY: checked in `slice`; the caller promises `n` readable doubles.
        match unsafe { slice(x_ref, n) } {
            Ok(r) => r,
            Err(e) => {
                return report(
                    &mut ctrl.message,
                    FSMC_INVALID_ARGUMENT,
                    format_args!("fsmc_step: x_ref {e}"),
                );
            }
        }
    };
    for (name, values) in [("x", x), ("x_ref", x_ref)] {
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return report(
                &mut ctrl.message,
                FSMC_INVALID_ARGUMENT,
                format_args!("fsmc_step: {name}[{i}] = {v} is not finite"),
            );
        }
    }
    let ts = ctrl.sample_period;
    match shell::guarded(|| checked_step(&mut ctrl.controller, x, x_ref, ts)) {
        Ok(Ok(signals)) => {
            ctrl.last = signals.into();
            ctrl.message.clear();
            if !out.is_null() {
                // SAFETY: non-NULL and aligned (checked above); the caller promises it is writable.
                unsafe { out.write(ctrl.last) };
            }
            FSMC_OK
        }
        Ok(Err(overflow)) => report(
            &mut ctrl.message,
            FSMC_OUT_OF_RANGE,
            format_args!("fsmc_step: {overflow}; nothing changed"),
        ),
        Err(panic) => {
            ctrl.poisoned = true;
            report(
                &mut ctrl.message,
                FSMC_INTERNAL_ERROR,
                format_args!("fsmc_step: panic: {panic}"),
            )
        }
    }
}

/// What [`checked_step`] refused: the first signal or state that is not finite.
struct Overflow {
    what: &'static str,
    value: f64,
}

impl core::fmt::Display for Overflow {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "the law gives {} = {} at this measurement (it overflows double precision for this design)",
            self.what,
            fsmc_control::Readable(self.value)
        )
    }
}

/// [`Controller::step`], refused (and the controller left as it was) if a signal or the new
/// state is not finite. No allocation.
fn checked_step(
    fsmc: &mut Controller,
    x: &[f64],
    x_ref: &[f64],
    ts: f64,
) -> Result<Signals, Overflow> {
    let evaluation = fsmc.evaluate(x, x_ref);
    let s = evaluation.signals;
    for (what, value) in [
        ("omega", s.omega),
        ("sigma_hat", s.sigma_hat),
        ("d_hat", s.d_hat),
        ("dz_hat/dt", evaluation.z_hat_rate),
    ] {
        if !value.is_finite() {
            return Err(Overflow { what, value });
        }
    }
    let before = fsmc.state();
    let signals = fsmc.advance(&evaluation, ts);
    let after = fsmc.state();
    let names = match fsmc {
        Controller::Baseline(_) => ["the next w", "u", "the period", "started"],
        _ => [
            "the next u",
            "the next z_hat",
            "started",
            "the next predictor state",
        ],
    };
    for (k, value) in after.into_iter().enumerate() {
        let what = names[k.min(3)];
        if !value.is_finite() {
            // Cannot fail: the controller was in that state.
            let restored = fsmc.set_state(before);
            debug_assert!(restored.is_ok());
            return Err(Overflow { what, value });
        }
    }
    Ok(signals)
}

/// The signals of the last successful `fsmc_step` (before the first: `u = u0`, the rest 0).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fsmc_signals(
    c: *const FsmcController,
    out: *mut FsmcSignals,
) -> FsmcStatus {
    use FsmcStatus::*;
    // SAFETY: validated by `controller`; only read.
    let Some(ctrl) = (unsafe { controller(c as *mut FsmcController) }) else {
        return fail(
            FSMC_INVALID_ARGUMENT,
            format_args!("fsmc_signals: not a controller (NULL, freed or foreign pointer)"),
        );
    };
    if out.is_null() || (out as usize) % core::mem::align_of::<FsmcSignals>() != 0 {
        return fail(
            FSMC_INVALID_ARGUMENT,
            format_args!("fsmc_signals: out is NULL or not aligned"),
        );
    }
    // SAFETY: non-NULL and aligned; the caller promises it is writable.
    unsafe { out.write(ctrl.last) };
    FSMC_OK
}

/// Back to the state right after `fsmc_create` (`u = u0`, estimator restarted at the next
/// sample); also clears the state left by an internal error.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fsmc_reset(c: *mut FsmcController) -> FsmcStatus {
    use FsmcStatus::*;
    // SAFETY: validated by `controller`.
    let Some(ctrl) = (unsafe { controller(c) }) else {
        return fail(
            FSMC_INVALID_ARGUMENT,
            format_args!("fsmc_reset: not a controller (NULL, freed or foreign pointer)"),
        );
    };
    match shell::guarded(|| ctrl.controller.reset()) {
        Ok(()) => {
            ctrl.poisoned = false;
            ctrl.last = FsmcSignals {
                u: ctrl.u0,
                ..FsmcSignals::default()
            };
            ctrl.message.clear();
            FSMC_OK
        }
        Err(panic) => {
            ctrl.poisoned = true;
            report(
                &mut ctrl.message,
                FSMC_INTERNAL_ERROR,
                format_args!("fsmc_reset: panic: {panic}"),
            )
        }
    }
}

/// Number of plant states the controller expects (0 if `c` is not a controller).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fsmc_order(c: *const FsmcController) -> usize {
    // SAFETY: validated by `controller`; only read.
    unsafe { controller(c as *mut FsmcController) }.map_or(0, |ctrl| ctrl.zeros.len())
}

/// The sample period given to `fsmc_create` (NaN if `c` is not a controller).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fsmc_sample_period(c: *const FsmcController) -> f64 {
    // SAFETY: validated by `controller`; only read.
    unsafe { controller(c as *mut FsmcController) }.map_or(f64::NAN, |ctrl| ctrl.sample_period)
}

/// Frees a controller. NULL, a misaligned pointer and a block without the controller's magic
/// number (a foreign pointer, or a controller already freed whose memory was not reused) are
/// ignored; freeing a controller twice is undefined behaviour all the same (see
/// `FsmcController`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fsmc_free(c: *mut FsmcController) {
    // SAFETY: validated by `controller`; after the check we own the box fsmc_create leaked.
    let Some(ctrl) = (unsafe { controller(c) }) else {
        return;
    };
    ctrl.magic = 0;
    // SAFETY: accepted by `controller` just now, and its magic number is cleared.
    unsafe { shell::release(c) };
}

#[cfg(test)]
mod tests {
    use super::FsmcStatus::*;
    use super::*;
    use std::ffi::CStr;

    const A: [f64; 4] = [2.0, 0.0, 1.0, 0.0];
    const B: [f64; 2] = [1.0, 0.0];
    const C: [f64; 2] = [1.0, 1.0];

    fn paper() -> FsmcDesign {
        let g = Gains::PAPER;
        FsmcDesign {
            n: 2,
            a: A.as_ptr(),
            b: B.as_ptr(),
            c: C.as_ptr(),
            lambda: g.lambda,
            gamma: g.gamma,
            delta: g.delta,
            beta: g.beta,
            rho: g.rho,
            epsilon: g.epsilon,
            u0: 0.0,
        }
    }

    fn last_error() -> String {
        // SAFETY: never NULL, NUL-terminated.
        unsafe { CStr::from_ptr(fsmc_last_error()) }
            .to_string_lossy()
            .into_owned()
    }

    fn create(d: &FsmcDesign, ts: f64) -> (FsmcStatus, *mut FsmcController) {
        let mut c = std::ptr::dangling_mut();
        // SAFETY: valid pointers.
        let status = unsafe { fsmc_create(d, ts, &mut c) };
        (status, c)
    }

    #[test]
    fn version_is_the_crate_version() {
        // SAFETY: a static NUL-terminated string.
        let v = unsafe { CStr::from_ptr(fsmc_version()) };
        assert_eq!(v.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
    }

    /// Every law through `fsmc_create_law` steps like the Rust controller of that law, bit
    /// for bit; a value that is no law is refused.
    #[test]
    fn every_law_steps_like_the_rust_controller() {
        for law in Law::ALL.into_iter().filter(|l| l.available()) {
            let mut c = core::ptr::dangling_mut();
            // SAFETY: valid pointers.
            let status = unsafe { fsmc_create_law(&paper(), law.value(), 1e-3, &mut c) };
            assert_eq!(status, FSMC_OK, "{law}");
            let mut reference =
                Controller::new(&Design::paper_example(), law, BaselineGains::DEFAULT);
            let mut x = [1.0, 1.0];
            let mut out = FsmcSignals::default();
            for _ in 0..300 {
                // SAFETY: valid controller and arrays.
                let st = unsafe { fsmc_step(c, x.as_ptr(), core::ptr::null(), 2, &mut out) };
                assert_eq!(st, FSMC_OK);
                let expected: FsmcSignals = reference.step(&x, &[0.0, 0.0], 1e-3).into();
                assert_eq!(out, expected, "{law}");
                x = [x[0] + 1e-3 * (2.0 * x[0] + out.u), x[1] + 1e-3 * x[0]];
            }
            // SAFETY: created above.
            unsafe { fsmc_free(c) };
        }
        let mut c = core::ptr::dangling_mut();
        // SAFETY: valid pointers.
        let status = unsafe { fsmc_create_law(&paper(), 7, 1e-3, &mut c) };
        assert_eq!(status, FSMC_INVALID_ARGUMENT);
        assert!(c.is_null());
        // SAFETY: a static NUL-terminated string.
        let message = unsafe { CStr::from_ptr(fsmc_last_error()) }
            .to_str()
            .unwrap();
        assert!(
            message.contains("law = 7") && message.contains("super_twisting = 4"),
            "{message}"
        );
    }

    #[test]
    fn steps_like_the_rust_controller() {
        let (status, c) = create(&paper(), 1e-3);
        assert_eq!(status, FSMC_OK);
        let mut reference = fsmc_control::Fsmc::new(&Design::paper_example());
        let mut x = [1.0, 1.0];
        let mut out = FsmcSignals::default();
        for k in 0..200 {
            // SAFETY: valid controller and arrays.
            assert_eq!(
                unsafe { fsmc_step(c, x.as_ptr(), std::ptr::null(), 2, &mut out) },
                FSMC_OK
            );
            let expected: FsmcSignals = reference.step(&x, &[0.0, 0.0], 1e-3).into();
            assert_eq!(out, expected, "step {k}");
            x = [x[0] * 0.999 + 1e-3 * out.u, x[1] + 1e-3 * x[0]];
        }
        let mut again = FsmcSignals::default();
        // SAFETY: valid controller and pointers.
        unsafe {
            assert_eq!(fsmc_signals(c, &mut again), FSMC_OK);
            assert_eq!(again, out);
            assert_eq!(fsmc_order(c), 2);
            assert_eq!(fsmc_sample_period(c), 1e-3);
            assert_eq!(fsmc_reset(c), FSMC_OK);
            assert_eq!(fsmc_signals(c, &mut again), FSMC_OK);
            assert_eq!(again, FsmcSignals::default());
            fsmc_free(c);
        }
    }

    #[test]
    fn bad_designs_are_reported() {
        let mut d = paper();
        let zero_cb = [0.0, 1.0];
        d.c = zero_cb.as_ptr();
        let (status, c) = create(&d, 1e-3);
        assert_eq!((status, c), (FSMC_INVALID_DESIGN, std::ptr::null_mut()));
        assert!(last_error().contains("C*B"), "{}", last_error());

        let mut d = paper();
        d.delta = -1.0;
        assert_eq!(create(&d, 1e-3).0, FSMC_INVALID_DESIGN);
        assert!(last_error().contains("delta"), "{}", last_error());

        let mut d = paper();
        d.b = std::ptr::null();
        assert_eq!(create(&d, 1e-3).0, FSMC_INVALID_ARGUMENT);
        assert!(
            last_error().contains("design.b is NULL"),
            "{}",
            last_error()
        );

        let mut d = paper();
        d.n = 0;
        assert_eq!(create(&d, 1e-3).0, FSMC_INVALID_DESIGN);
        d.n = usize::MAX;
        assert_eq!(create(&d, 1e-3).0, FSMC_INVALID_ARGUMENT);

        // SAFETY: NULL design, NULL out.
        unsafe {
            let mut c = std::ptr::null_mut();
            assert_eq!(
                fsmc_create(std::ptr::null(), 1e-3, &mut c),
                FSMC_INVALID_ARGUMENT
            );
            assert_eq!(
                fsmc_create(&paper(), 1e-3, std::ptr::null_mut()),
                FSMC_INVALID_ARGUMENT
            );
        }
    }

    #[test]
    fn sample_period_is_checked_at_create() {
        let bandwidth = 102.4;
        assert_eq!(create(&paper(), 2.0 / bandwidth).0, FSMC_INVALID_DESIGN);
        // The message names the values Ts*a is made of.
        assert!(
            last_error().contains("*(100 + 1*1.2/0.5) = 2 >= 2"),
            "{}",
            last_error()
        );
        assert_eq!(create(&paper(), 0.0).0, FSMC_INVALID_DESIGN);
        assert_eq!(create(&paper(), f64::NAN).0, FSMC_INVALID_DESIGN);
        let (status, c) = create(&paper(), 1.5 / bandwidth);
        assert_eq!(status, FSMC_WARNING);
        assert!(!c.is_null());
        assert!(last_error().contains("oscillates"), "{}", last_error());
        // SAFETY: a live controller.
        unsafe {
            let m = CStr::from_ptr(fsmc_message(c)).to_string_lossy();
            assert!(m.contains("oscillates"), "{m}");
            fsmc_free(c);
        }
    }

    #[test]
    fn bad_step_arguments_change_nothing() {
        let (_, c) = create(&paper(), 1e-3);
        let x = [1.0, 1.0];
        let mut out = FsmcSignals::default();
        // SAFETY: the controller is live; the bad pointers are never dereferenced.
        unsafe {
            assert_eq!(
                fsmc_step(c, x.as_ptr(), std::ptr::null(), 3, &mut out),
                FSMC_INVALID_ARGUMENT
            );
            let m = CStr::from_ptr(fsmc_message(c)).to_string_lossy();
            assert!(m.contains("n = 3"), "{m}");
            assert_eq!(
                fsmc_step(c, std::ptr::null(), std::ptr::null(), 2, &mut out),
                FSMC_INVALID_ARGUMENT
            );
            let nan = [1.0, f64::NAN];
            assert_eq!(
                fsmc_step(c, nan.as_ptr(), std::ptr::null(), 2, &mut out),
                FSMC_INVALID_ARGUMENT
            );
            assert!(last_error().contains("x[1]"), "{}", last_error());
            assert_eq!(
                fsmc_step(c, x.as_ptr(), nan.as_ptr(), 2, &mut out),
                FSMC_INVALID_ARGUMENT
            );
            assert_eq!(out, FsmcSignals::default());
            assert_eq!(
                fsmc_step(
                    std::ptr::null_mut(),
                    x.as_ptr(),
                    std::ptr::null(),
                    2,
                    &mut out
                ),
                FSMC_INVALID_ARGUMENT
            );
            assert_eq!(fsmc_reset(std::ptr::null_mut()), FSMC_INVALID_ARGUMENT);
            assert_eq!(fsmc_order(std::ptr::null()), 0);
            assert!(fsmc_sample_period(std::ptr::null()).is_nan());
            // NULL out is allowed: the signals stay readable.
            assert_eq!(
                fsmc_step(c, x.as_ptr(), std::ptr::null(), 2, std::ptr::null_mut()),
                FSMC_OK
            );
            assert_eq!(CStr::from_ptr(fsmc_message(c)).to_bytes(), b"");
            fsmc_free(c);
            fsmc_free(std::ptr::null_mut());
        }
    }

    #[test]
    fn long_messages_are_cut_at_a_char_boundary() {
        let mut m = Message::new();
        let long = "é".repeat(MESSAGE_CAPACITY);
        m.set(format_args!("{long}"));
        assert!(m.len < MESSAGE_CAPACITY);
        assert_eq!(m.bytes[m.len], 0);
        assert!(m.as_str().chars().all(|c| c == 'é'));
        m.set(format_args!("a\0b"));
        assert_eq!(m.as_str(), "a b");
    }
}
