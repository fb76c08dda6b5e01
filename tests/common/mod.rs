//! Shared by the conformance tests: an FMU's resources in a temporary directory and a thin
//! RAII wrapper that drives an instance through the `extern "C"` functions exactly as a C
//! host does (the functions are plain Rust functions of the `fsmc` rlib).
#![allow(dead_code)]

pub mod fmu;
pub mod harness;

use fmu::*;
use fsmc::models::{DesignFile, build_model};
use fsmc_fmi_slave::Model;
use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub const OK: u32 = 0;
pub const WARNING: u32 = 1;
pub const DISCARD: u32 = 2;
pub const ERROR: u32 = 3;

/// One of the shipped designs (`fmu/<id>.toml`) laid out as an unzipped FMU's `resources/`.
pub struct Fixture {
    pub id: String,
    pub guid: String,
    pub resources: PathBuf,
    pub uri: CString,
    pub vr: HashMap<String, u32>,
    pub names: Vec<String>,
    pub outputs: Vec<u32>,
    pub inputs: Vec<u32>,
}

/// The repository root (this file is also compiled into `fuzz/`, one level down).
pub fn root() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if dir.join("fmu").is_dir() {
        dir
    } else {
        dir.parent().map(Path::to_path_buf).unwrap_or(dir)
    }
}

/// A fresh directory under cargo's per-test temporary directory.
pub fn temp_dir(name: &str) -> PathBuf {
    let base = option_env!("CARGO_TARGET_TMPDIR").map_or_else(std::env::temp_dir, PathBuf::from);
    let dir = base.join(format!(
        "{name}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

impl Fixture {
    pub fn new(id: &str) -> Fixture {
        let design = DesignFile::load(&root().join(format!("fmu/{id}.toml"))).unwrap();
        Fixture::from_design(id, &design)
    }

    pub fn from_design(id: &str, design: &DesignFile) -> Fixture {
        let text = design.to_toml();
        let resources = temp_dir(&format!("fixture-{id}")).join("resources");
        std::fs::create_dir_all(&resources).unwrap();
        std::fs::write(resources.join("design.toml"), &text).unwrap();
        let model = build_model(design).unwrap();
        let table = model.variables();
        let mut vr = HashMap::new();
        let mut names = Vec::new();
        let mut outputs = Vec::new();
        let mut inputs = Vec::new();
        for (r, v) in table.iter() {
            vr.insert(v.name.clone(), r);
            names.push(v.name.clone());
            match v.causality.as_str() {
                "output" => outputs.push(r),
                "input" => inputs.push(r),
                _ => {}
            }
        }
        Fixture {
            id: id.to_string(),
            guid: fsmc::models::design_guid(&text).expect("a shipped design"),
            uri: file_uri(&resources),
            resources,
            vr,
            names,
            outputs,
            inputs,
        }
    }

    pub fn vr(&self, name: &str) -> u32 {
        *self
            .vr
            .get(name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.id))
    }

    pub fn instantiate(&self, name: &str) -> Inst {
        Inst::new(self, name).unwrap_or_else(|log| panic!("fmi2Instantiate failed: {log}"))
    }
}

pub fn file_uri(dir: &Path) -> CString {
    CString::new(format!("file://{}", dir.display())).unwrap()
}

/// The log of one instance: the logger's `componentEnvironment` points at it.
pub type Log = Mutex<Vec<String>>;

/// A non-variadic logger: what is called is the same ABI for the five fixed arguments the FMU
/// passes (it passes no variadic ones), as the project's master does.
unsafe extern "C" fn logger(
    env: *mut c_void,
    name: *const c_char,
    status: u32,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            "(NULL)".to_string()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings valid during the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let line = format!(
        "[{}] {} {}: {}",
        text(name),
        status,
        text(category),
        text(message)
    );
    if env.is_null() {
        return;
    }
    // SAFETY: env is the `Log` the test handed to fmi2Instantiate, alive while the instance is.
    let log = unsafe { &*(env as *const Log) };
    log.lock().unwrap().push(line);
}

pub fn callbacks(env: *mut c_void) -> Fmi2CallbackFunctions {
    type Variadic =
        unsafe extern "C" fn(*mut c_void, *const c_char, u32, *const c_char, *const c_char, ...);
    Fmi2CallbackFunctions {
        // SAFETY: see `logger`: same calling convention for the fixed arguments on x86-64/aarch64.
        logger: Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(*mut c_void, *const c_char, u32, *const c_char, *const c_char),
                Variadic,
            >(logger)
        }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: env,
    }
}

/// One instance, freed on drop.
pub struct Inst {
    pub c: Fmi2Component,
    pub log: Box<Log>,
    _callbacks: Box<Fmi2CallbackFunctions>,
}

// The tests move instances between threads as a host may; the FMU has no thread affinity.
unsafe impl Send for Inst {}

impl Inst {
    /// `fmi2Instantiate`; the log on failure.
    pub fn new(fx: &Fixture, name: &str) -> Result<Inst, String> {
        Inst::with(fx.guid.as_str(), Some(&fx.uri), name)
    }

    pub fn with(guid: &str, uri: Option<&CStr>, name: &str) -> Result<Inst, String> {
        let log: Box<Log> = Box::default();
        let callbacks = Box::new(callbacks(&*log as *const Log as *mut c_void));
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        // SAFETY: every pointer is valid for the call; the callbacks outlive the instance.
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                1,
                guid.as_ptr(),
                uri.map_or(std::ptr::null(), |u| u.as_ptr()),
                &*callbacks,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        if c.is_null() {
            return Err(log.lock().unwrap().join("\n"));
        }
        Ok(Inst {
            c,
            log,
            _callbacks: callbacks,
        })
    }

    pub fn log_text(&self) -> String {
        self.log.lock().unwrap().join("\n")
    }

    pub fn last_log(&self) -> String {
        self.log.lock().unwrap().last().cloned().unwrap_or_default()
    }

    pub fn clear_log(&self) {
        self.log.lock().unwrap().clear();
    }

    pub fn setup(&mut self, t0: f64) -> u32 {
        // SAFETY: live instance.
        unsafe { fmi2SetupExperiment(self.c, FMI2_FALSE, 0.0, t0, FMI2_FALSE, 0.0) }
    }
    pub fn enter(&mut self) -> u32 {
        // SAFETY: live instance.
        unsafe { fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit(&mut self) -> u32 {
        // SAFETY: live instance.
        unsafe { fmi2ExitInitializationMode(self.c) }
    }
    /// setup, enter, exit; panics unless all give fmi2OK.
    pub fn init(&mut self, t0: f64) {
        assert_eq!(self.setup(t0), OK, "{}", self.log_text());
        assert_eq!(self.enter(), OK, "{}", self.log_text());
        assert_eq!(self.exit(), OK, "{}", self.log_text());
    }
    pub fn set(&mut self, vrs: &[u32], values: &[f64]) -> u32 {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: live instance, arrays of the given length.
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get(&mut self, vrs: &[u32], out: &mut [f64]) -> u32 {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: live instance, arrays of the given length.
        unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
    pub fn get_vec(&mut self, vrs: &[u32]) -> Vec<f64> {
        let mut out = vec![0.0; vrs.len()];
        assert_eq!(self.get(vrs, &mut out), OK, "{}", self.log_text());
        out
    }
    pub fn step(&mut self, t: f64, h: f64) -> u32 {
        // SAFETY: live instance.
        unsafe { fmi2DoStep(self.c, t, h, FMI2_TRUE) }
    }
    pub fn reset(&mut self) -> u32 {
        // SAFETY: live instance.
        unsafe { fmi2Reset(self.c) }
    }
    pub fn terminate(&mut self) -> u32 {
        // SAFETY: live instance.
        unsafe { fmi2Terminate(self.c) }
    }
    /// The FMI state the instance is in, read from the message of a call that is illegal in
    /// every state this FMU can be in (fmi2CancelStep: only legal in StepInProgress, which a
    /// synchronous FMU never enters). The probe itself moves the instance to Error.
    pub fn probe_state(&mut self) -> String {
        // SAFETY: live instance.
        let status = unsafe { fmi2CancelStep(self.c) };
        assert_eq!(status, ERROR);
        let last = self.last_log();
        let marker = "illegal call in state ";
        let at = last
            .find(marker)
            .unwrap_or_else(|| panic!("no state in {last:?}"));
        last[at + marker.len()..].to_string()
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once.
        unsafe { fmi2FreeInstance(self.c) }
    }
}

/// One row of a closed-loop run: time, then the controller's outputs, then the plant's.
pub type Row = Vec<f64>;

/// The FSMC + Plant pair, coupled as `tests/python/cosim.py` does (Jacobi: read both at t_k,
/// set the inputs, record, step both).
pub struct Loop {
    pub ctrl: Inst,
    pub plant: Inst,
    /// (plant output vr, controller input vr)
    to_ctrl: Vec<(u32, u32)>,
    /// (controller output vr, plant input vr)
    to_plant: Vec<(u32, u32)>,
    ctrl_out: Vec<u32>,
    plant_out: Vec<u32>,
    buf: Vec<f64>,
}

impl Loop {
    pub fn new(fsmc: &Fixture, plant: &Fixture) -> Loop {
        let mut ctrl = fsmc.instantiate("FSMC");
        let mut p = plant.instantiate("Plant");
        ctrl.init(0.0);
        p.init(0.0);
        Loop::from_instances(fsmc, plant, ctrl, p)
    }

    pub fn from_instances(fsmc: &Fixture, plant: &Fixture, ctrl: Inst, p: Inst) -> Loop {
        let connect = |from: &Fixture, to: &Fixture| -> Vec<(u32, u32)> {
            from.outputs
                .iter()
                .filter_map(|&o| {
                    let name = &from.names[o as usize];
                    to.vr
                        .get(name)
                        .filter(|r| to.inputs.contains(r))
                        .map(|&i| (o, i))
                })
                .collect()
        };
        let to_ctrl = connect(plant, fsmc);
        let to_plant = connect(fsmc, plant);
        assert_eq!(to_ctrl.len(), 2, "x[1], x[2]");
        assert_eq!(to_plant.len(), 1, "u");
        Loop {
            ctrl,
            plant: p,
            to_ctrl,
            to_plant,
            ctrl_out: fsmc.outputs.clone(),
            plant_out: plant.outputs.clone(),
            buf: Vec::new(),
        }
    }

    /// Exchanges the values of t_k and returns the row of t_k.
    pub fn exchange(&mut self, t: f64) -> Row {
        for &(o, i) in &self.to_ctrl.clone() {
            let v = self.plant.get_vec(&[o]);
            assert_eq!(self.ctrl.set(&[i], &v), OK, "{}", self.ctrl.log_text());
        }
        for &(o, _) in &self.to_plant.clone() {
            let mut v = [0.0];
            assert_eq!(self.ctrl.get(&[o], &mut v), OK);
            self.buf.push(v[0]);
        }
        // Jacobi: the controller's u of t_k was read before its inputs were set; u has no
        // direct feedthrough, so reading it before or after gives the same value.
        for (k, &(_, i)) in self.to_plant.clone().iter().enumerate() {
            let v = self.buf[k];
            assert_eq!(self.plant.set(&[i], &[v]), OK, "{}", self.plant.log_text());
        }
        self.buf.clear();
        let mut row = vec![t];
        let co = self.ctrl_out.clone();
        let po = self.plant_out.clone();
        row.extend(self.ctrl.get_vec(&co));
        row.extend(self.plant.get_vec(&po));
        row
    }

    pub fn step(&mut self, t: f64, h: f64) {
        assert_eq!(self.ctrl.step(t, h), OK, "{}", self.ctrl.log_text());
        assert_eq!(self.plant.step(t, h), OK, "{}", self.plant.log_text());
    }

    /// Runs steps k0..k1 at step h (t_k = k·h), recording the row of every t_k, k0 ≤ k < k1.
    pub fn run(&mut self, k0: usize, k1: usize, h: f64) -> Vec<Row> {
        let mut rows = Vec::with_capacity(k1 - k0);
        for k in k0..k1 {
            let t = k as f64 * h;
            rows.push(self.exchange(t));
            self.step(t, h);
        }
        rows
    }
}

/// Compares two runs bit for bit (f64::to_bits), naming the first difference.
pub fn assert_bit_identical(a: &[Row], b: &[Row], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: row counts differ");
    for (k, (ra, rb)) in a.iter().zip(b).enumerate() {
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert!(
                x.to_bits() == y.to_bits(),
                "{what}: row {k} column {j}: {x:e} != {y:e}"
            );
        }
    }
}
