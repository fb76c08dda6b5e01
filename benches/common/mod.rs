//! Shared by the benches: exporting the two FMUs, a 6-state design, and a minimal host that
//! calls an FMU's library through raw function pointers, as a C host does.
#![allow(dead_code)]

pub mod order_n;

use std::ffi::{CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};

use fsmc::control::{Design, Gains};
use fsmc::master::Fmu;
use fsmc::models::DesignFile;
use fsmc_fmi_slave::ffi::{
    Fmi2CallbackFunctions, Fmi2CallbackLogger, Fmi2Component, Fmi2ComponentEnvironment, Fmi2Status,
    Fmi2String,
};
use nalgebra::{DMatrix, DVector, RowDVector};

/// `fmu/` of this repository.
pub fn design_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu")
}

/// The exported FSMC.fmu and Plant.fmu in a fresh temporary directory (removed on drop).
pub struct ExportedFmus {
    pub dir: PathBuf,
    pub fsmc: PathBuf,
    pub plant: PathBuf,
}

impl Drop for ExportedFmus {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Exports `fmu/FSMC.toml` and `fmu/Plant.toml` with the cdylib cargo built beside the bench
/// (`target/release/libfsmc.so`), exactly as `fsmc export` does.
pub fn export_fmus() -> ExportedFmus {
    let library = fsmc::export::find_library().expect("libfsmc.so (cargo bench builds it)");
    let dir = std::env::temp_dir().join(format!("fsmc-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let mut paths = Vec::new();
    for name in ["FSMC", "Plant"] {
        let design = DesignFile::load(&design_dir().join(format!("{name}.toml")))
            .unwrap_or_else(|e| panic!("{name}.toml: {e}"));
        let out = dir.join(format!("{name}.fmu"));
        fsmc::export::export_fmu(&design, &library, &out).expect("export");
        paths.push(out);
    }
    ExportedFmus {
        dir,
        plant: paths.pop().expect("two"),
        fsmc: paths.pop().expect("two"),
    }
}

/// A controllable 6-state plant in companion form, `B = e6`, and the surface
/// `C = [120, 274, 225, 85, 15, 1]`: `C(sI−A)⁻¹B` has the zeros −1…−5 (minimum phase),
/// `CB = 1`. Paper gains.
pub fn design_n6() -> Design {
    let n = 6;
    let last = [-1.0, -2.0, 0.5, -1.5, 1.0, -0.5];
    let a = DMatrix::from_fn(n, n, |i, j| {
        if i + 1 < n {
            if j == i + 1 { 1.0 } else { 0.0 }
        } else {
            last[j]
        }
    });
    let mut b = DVector::zeros(n);
    b[n - 1] = 1.0;
    let c = RowDVector::from_row_slice(&[120.0, 274.0, 225.0, 85.0, 15.0, 1.0]);
    let design = Design::new(a, b, c, Gains::PAPER, 0.0).expect("the 6-state design validates");
    design
        .check_sample_period(1e-3)
        .expect("1 ms is a stable sample period");
    design
}

// ---------------------------------------------------------------------------------------
// A raw host: dlopen + function pointers, the way a C host calls the FMU.

pub type Instantiate = unsafe extern "C" fn(
    Fmi2String,
    c_int,
    Fmi2String,
    Fmi2String,
    *const Fmi2CallbackFunctions,
    c_int,
    c_int,
) -> Fmi2Component;
pub type ComponentOnly = unsafe extern "C" fn(Fmi2Component) -> Fmi2Status;
pub type FreeInstance = unsafe extern "C" fn(Fmi2Component);
pub type SetupExperiment =
    unsafe extern "C" fn(Fmi2Component, c_int, f64, f64, c_int, f64) -> Fmi2Status;
pub type GetReal = unsafe extern "C" fn(Fmi2Component, *const u32, usize, *mut f64) -> Fmi2Status;
pub type SetReal = unsafe extern "C" fn(Fmi2Component, *const u32, usize, *const f64) -> Fmi2Status;
pub type DoStep = unsafe extern "C" fn(Fmi2Component, f64, f64, c_int) -> Fmi2Status;

/// The logger a host hands in: counts messages and prints errors. Declared without the
/// variadic tail (see `crates/master/src/fmi2_api.rs` for why that is sound on x86_64/AArch64 Linux).
extern "C" fn logger(
    _environment: Fmi2ComponentEnvironment,
    _instance: Fmi2String,
    status: Fmi2Status,
    _category: Fmi2String,
    message: Fmi2String,
) {
    if status >= 2 && !message.is_null() {
        // SAFETY: the FMU passes a NUL-terminated message valid for the call.
        let text = unsafe { std::ffi::CStr::from_ptr(message) };
        eprintln!("FMU error: {}", text.to_string_lossy());
    }
}

unsafe extern "C" {
    fn calloc(nobj: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

unsafe extern "C" fn allocate(nobj: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc has no preconditions.
    unsafe { calloc(nobj.max(1), size.max(1)) }
}

unsafe extern "C" fn release(pointer: *mut c_void) {
    // SAFETY: only pointers from `allocate` (or NULL) are passed back.
    unsafe { free(pointer) }
}

pub fn callbacks() -> Box<Fmi2CallbackFunctions> {
    let logger: extern "C" fn(
        Fmi2ComponentEnvironment,
        Fmi2String,
        Fmi2Status,
        Fmi2String,
        Fmi2String,
    ) = logger;
    Box::new(Fmi2CallbackFunctions {
        // SAFETY: same argument passing for the five fixed arguments of a variadic call on
        // the System V x86_64 ABI; the callee reads no variadic argument.
        logger: unsafe {
            std::mem::transmute::<*const (), Fmi2CallbackLogger>(logger as *const ())
        },
        allocate_memory: Some(allocate),
        free_memory: Some(release),
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    })
}

/// One instance of an FMU, initialized and ready to step, driven through raw pointers from
/// its own `dlopen` of `binaries/linux64/<id>.so` of the extracted FMU.
pub struct RawInstance {
    pub component: Fmi2Component,
    pub set_real: SetReal,
    pub get_real: GetReal,
    pub do_step: DoStep,
    free_instance: FreeInstance,
    terminate: ComponentOnly,
    _callbacks: Box<Fmi2CallbackFunctions>,
    _library: libloading::Library,
    /// Holds the extracted directory (and its own dlopen of the same file).
    _fmu: Fmu,
}

impl RawInstance {
    /// Extracts `path` (with the master's safe extractor), dlopens its library, instantiates
    /// with a real logger and resource URI, sets the `parameters`, initializes.
    pub fn new(path: &Path, parameters: &[(u32, f64)]) -> RawInstance {
        let fmu = Fmu::load(path).expect("load the FMU");
        let id = fmu.description().model_identifier.clone();
        let so = fmu
            .directory()
            .join("binaries/linux64")
            .join(format!("{id}.so"));
        // SAFETY: our own FMU's library; its initialisers are trivial.
        let library = unsafe { libloading::Library::new(&so) }.expect("dlopen");
        // SAFETY: every type is the FMI 2.0 prototype of that symbol.
        let (
            instantiate,
            setup,
            enter,
            exit,
            set_real,
            get_real,
            do_step,
            free_instance,
            terminate,
        ) = unsafe {
            (
                *library.get::<Instantiate>(b"fmi2Instantiate").unwrap(),
                *library
                    .get::<SetupExperiment>(b"fmi2SetupExperiment")
                    .unwrap(),
                *library
                    .get::<ComponentOnly>(b"fmi2EnterInitializationMode")
                    .unwrap(),
                *library
                    .get::<ComponentOnly>(b"fmi2ExitInitializationMode")
                    .unwrap(),
                *library.get::<SetReal>(b"fmi2SetReal").unwrap(),
                *library.get::<GetReal>(b"fmi2GetReal").unwrap(),
                *library.get::<DoStep>(b"fmi2DoStep").unwrap(),
                *library.get::<FreeInstance>(b"fmi2FreeInstance").unwrap(),
                *library.get::<ComponentOnly>(b"fmi2Terminate").unwrap(),
            )
        };
        let callbacks = callbacks();
        let name = CString::new(id.as_str()).unwrap();
        let guid = CString::new(fmu.description().guid.as_str()).unwrap();
        let resources = CString::new(fmu.resource_uri()).unwrap();
        // SAFETY: valid strings for the call; the callbacks outlive the instance (boxed in it).
        let component = unsafe {
            instantiate(
                name.as_ptr() as *const c_char,
                1,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        assert!(!component.is_null(), "fmi2Instantiate failed");
        // SAFETY: a live component; arrays of the given lengths.
        unsafe {
            assert_eq!(setup(component, 0, 0.0, 0.0, 0, 0.0), 0);
            for &(vr, value) in parameters {
                assert_eq!(set_real(component, &vr, 1, &value), 0);
            }
            assert_eq!(enter(component), 0);
            assert_eq!(exit(component), 0);
        }
        RawInstance {
            component,
            set_real,
            get_real,
            do_step,
            free_instance,
            terminate,
            _callbacks: callbacks,
            _library: library,
            _fmu: fmu,
        }
    }

    /// The value reference of a variable by name.
    pub fn vr(&self, name: &str) -> u32 {
        self._fmu
            .description()
            .variable(name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .value_reference
    }
}

impl Drop for RawInstance {
    fn drop(&mut self) {
        // SAFETY: a live component, freed once.
        unsafe {
            (self.terminate)(self.component);
            (self.free_instance)(self.component);
        }
    }
}

/// The closed loop of the paper through the project's master: 10 s at 1 ms, FSMC + Plant
/// connected by name, with the plant's initial state `x0`. Returns the final `x`.
pub fn closed_loop(fsmc: &Fmu, plant: &Fmu, x0: Option<[f64; 2]>) -> [f64; 2] {
    use fsmc::master::{Options, Participant, connect_by_name, run_jacobi};
    let parameters = x0
        .map(|x| vec![("x0[1]".to_string(), x[0]), ("x0[2]".to_string(), x[1])])
        .unwrap_or_default();
    let participants = [
        Participant {
            name: "FSMC".into(),
            fmu: fsmc,
            parameters: Vec::new(),
        },
        Participant {
            name: "Plant".into(),
            fmu: plant,
            parameters,
        },
    ];
    let connections = connect_by_name(&participants);
    let run = run_jacobi(&participants, &connections, Options::new(0.0, 10.0, 1e-3))
        .expect("closed loop");
    assert_eq!(run.len(), 10_001);
    let x1 = run.column("Plant.x[1]").unwrap();
    let x2 = run.column("Plant.x[2]").unwrap();
    [*x1.last().unwrap(), *x2.last().unwrap()]
}

/// The 9×9 grid of `x0` in `[−2, 2]²`.
pub fn grid() -> Vec<[f64; 2]> {
    let points: Vec<f64> = (0..9).map(|i| -2.0 + 0.5 * i as f64).collect();
    points
        .iter()
        .flat_map(|&a| points.iter().map(move |&b| [a, b]))
        .collect()
}

/// The sample of bench (2) as a host makes it every communication step:
/// `fmi2SetReal(x[1], x[2])`, `fmi2DoStep(t, ts)`, `fmi2GetReal(u, omega, sigma_hat, d_hat)`,
/// on the FSMC library dlopen'ed from the exported FMU.
pub struct FsmcSample {
    ctrl: RawInstance,
    inputs: [u32; 2],
    outputs: [u32; 4],
    /// The outputs of the last sample.
    pub y: [f64; 4],
    t: f64,
    ts: f64,
}

impl FsmcSample {
    pub fn new(fsmc: &Path, ts: f64) -> FsmcSample {
        let ctrl = RawInstance::new(fsmc, &[]);
        let inputs = [ctrl.vr("x[1]"), ctrl.vr("x[2]")];
        let outputs = [
            ctrl.vr("u"),
            ctrl.vr("omega"),
            ctrl.vr("sigma_hat"),
            ctrl.vr("d_hat"),
        ];
        FsmcSample {
            ctrl,
            inputs,
            outputs,
            y: [0.0; 4],
            t: 0.0,
            ts,
        }
    }

    /// One sample at measurement `x`; the three statuses OR-ed (0 when all are fmi2OK).
    #[inline(always)]
    pub fn run(&mut self, x: &[f64; 2]) -> Fmi2Status {
        let c = &self.ctrl;
        // SAFETY: a live component; arrays of the lengths passed.
        let status = unsafe {
            (c.set_real)(c.component, self.inputs.as_ptr(), 2, x.as_ptr())
                | (c.do_step)(c.component, self.t, self.ts, 1)
                | (c.get_real)(c.component, self.outputs.as_ptr(), 4, self.y.as_mut_ptr())
        };
        self.t += self.ts;
        status
    }
}
