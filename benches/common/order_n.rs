//! Plants and controllers of order n for the cost curves (docs/performance.md, how cost grows
//! with n): `A = −diag(1, 2, …, n)` with a weak coupling to the next state, `B = (1, …, 1)`,
//! `C = (1, …, 1)/n` (`CB = 1`), the paper's gains and disturbance. Stable for every n, the
//! law's design checks pass, and every entry of `A` is set, so that the work is that of a
//! full `n×n` plant and not of a diagonal one.

use std::path::{Path, PathBuf};

use fsmc::control::{Design, Gains, LinearPlant, Sinusoid};
use fsmc::models::DesignFile;
use nalgebra::{DMatrix, DVector, RowDVector};

/// The orders of the curves.
pub const ORDERS: [usize; 4] = [2, 6, 20, 50];

/// `A[i][j]`: `−(i + 1)` on the diagonal, 0.1 above it, 1e-3 everywhere else (upper
/// triangular plus a small lower part: the diagonal dominates, all eigenvalues stay in the
/// left half-plane).
pub fn a_entry(i: usize, j: usize) -> f64 {
    if i == j {
        -((i + 1) as f64)
    } else if j == i + 1 {
        0.1
    } else {
        1e-3
    }
}

fn a_matrix(n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, a_entry)
}

pub fn design(n: usize) -> Design {
    let c = RowDVector::from_element(n, 1.0 / n as f64);
    Design::new(
        a_matrix(n),
        DVector::from_element(n, 1.0),
        c,
        Gains::PAPER,
        0.0,
    )
    .unwrap_or_else(|e| panic!("the order-{n} design: {e}"))
}

pub fn linear_plant(n: usize) -> LinearPlant {
    let x0 = DVector::from_fn(n, |i, _| 1.0 - 0.01 * i as f64);
    LinearPlant::new(
        a_matrix(n),
        DVector::from_element(n, 1.0),
        x0,
        Sinusoid::PAPER,
        1e-3,
    )
    .expect("the order-n plant")
}

fn rows(n: usize) -> String {
    let rows: Vec<String> = (0..n)
        .map(|i| {
            let row: Vec<String> = (0..n).map(|j| format!("{:?}", a_entry(i, j))).collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

fn list(n: usize, v: f64) -> String {
    let items: Vec<String> = (0..n).map(|_| format!("{v:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// Design files of the order-n FSMC and plant FMUs (model identifiers `FSMC_n<n>`,
/// `Plant_n<n>`; the variables are named as in the shipped FSMC.fmu and Plant.fmu, so
/// `connect_by_name` couples them).
pub fn design_files(n: usize) -> (String, String) {
    let fsmc = format!(
        "kind = \"fsmc\"\nmodel_identifier = \"FSMC_n{n}\"\n[plant]\nA = {}\nB = {}\n\
         [controller]\nC = {}\nlambda = 2.0\ngamma = 2.0\ndelta = 16.08\nbeta = 100.0\n\
         rho = 1.2\nepsilon = 0.5\nsample_period = 0.001\n\
         [experiment]\nstart = 0.0\nstop = 10.0\nstep = 0.001\n",
        rows(n),
        list(n, 1.0),
        list(n, 1.0 / n as f64)
    );
    let x0: Vec<String> = (0..n)
        .map(|i| format!("{:?}", 1.0 - 0.01 * i as f64))
        .collect();
    let plant = format!(
        "kind = \"plant\"\nmodel_identifier = \"Plant_n{n}\"\n[plant]\nA = {}\nB = {}\n\
         x0 = [{}]\n[disturbance]\namplitude = 1.0\nfrequency = 2.0\nphase = 1.5707963267948966\n\
         [experiment]\nstart = 0.0\nstop = 10.0\nstep = 0.001\n",
        rows(n),
        list(n, 1.0),
        x0.join(", ")
    );
    (fsmc, plant)
}

/// Exports the order-n FSMC and plant FMUs into `dir`: (FSMC, Plant).
pub fn export(n: usize, dir: &Path) -> (PathBuf, PathBuf) {
    let library = fsmc::export::find_library().expect("libfsmc.so (cargo bench builds it)");
    let (fsmc_text, plant_text) = design_files(n);
    let mut out = Vec::new();
    for (name, text) in [("FSMC", fsmc_text), ("Plant", plant_text)] {
        let id = format!("{name}_n{n}");
        let design = DesignFile::parse(&text, &format!("{id}.toml"))
            .unwrap_or_else(|e| panic!("{id}.toml: {e}"));
        let path = dir.join(format!("{id}.fmu"));
        fsmc::export::export_fmu(&design, &library, &path).expect("export");
        out.push(path);
    }
    let plant = out.pop().expect("two");
    (out.pop().expect("two"), plant)
}

/// The sample of an order-n FSMC FMU: `fmi2SetReal(x, n values)`, `fmi2DoStep(t, ts)`,
/// `fmi2GetReal(u, omega, sigma_hat, d_hat)`.
pub struct FsmcSampleN {
    ctrl: super::RawInstance,
    inputs: Vec<u32>,
    outputs: [u32; 4],
    pub y: [f64; 4],
    t: f64,
    ts: f64,
}

impl FsmcSampleN {
    pub fn new(fsmc: &Path, n: usize, ts: f64) -> FsmcSampleN {
        let ctrl = super::RawInstance::new(fsmc, &[]);
        let inputs = (1..=n).map(|i| ctrl.vr(&format!("x[{i}]"))).collect();
        let outputs = [
            ctrl.vr("u"),
            ctrl.vr("omega"),
            ctrl.vr("sigma_hat"),
            ctrl.vr("d_hat"),
        ];
        FsmcSampleN {
            ctrl,
            inputs,
            outputs,
            y: [0.0; 4],
            t: 0.0,
            ts,
        }
    }

    /// One sample at measurement `x` (`n` values); the statuses OR-ed (0: all fmi2OK).
    #[inline(always)]
    pub fn run(&mut self, x: &[f64]) -> fsmc_fmi_slave::ffi::Fmi2Status {
        let c = &self.ctrl;
        debug_assert_eq!(x.len(), self.inputs.len());
        // SAFETY: a live component; arrays of the lengths passed.
        let status = unsafe {
            (c.set_real)(c.component, self.inputs.as_ptr(), x.len(), x.as_ptr())
                | (c.do_step)(c.component, self.t, self.ts, 1)
                | (c.get_real)(c.component, self.outputs.as_ptr(), 4, self.y.as_mut_ptr())
        };
        self.t += self.ts;
        status
    }
}

/// The order-n plant FMU's communication step as a host makes it: `fmi2SetReal(u)`,
/// `fmi2DoStep(t, h)`, `fmi2GetReal(x, d)`.
pub struct PlantStepN {
    plant: super::RawInstance,
    u: u32,
    outputs: Vec<u32>,
    pub y: Vec<f64>,
    t: f64,
    h: f64,
}

impl PlantStepN {
    pub fn new(path: &Path, n: usize, h: f64) -> PlantStepN {
        let plant = super::RawInstance::new(path, &[]);
        let mut outputs: Vec<u32> = (1..=n).map(|i| plant.vr(&format!("x[{i}]"))).collect();
        outputs.push(plant.vr("d"));
        PlantStepN {
            u: plant.vr("u"),
            y: vec![0.0; outputs.len()],
            plant,
            outputs,
            t: 0.0,
            h,
        }
    }

    /// One step with the stabilising input `u` (the plant is stable: any bounded `u`).
    #[inline(always)]
    pub fn run(&mut self, u: f64) -> fsmc_fmi_slave::ffi::Fmi2Status {
        let p = &self.plant;
        // SAFETY: a live component; arrays of the lengths passed.
        let status = unsafe {
            (p.set_real)(p.component, &self.u, 1, &u)
                | (p.do_step)(p.component, self.t, self.h, 1)
                | (p.get_real)(
                    p.component,
                    self.outputs.as_ptr(),
                    self.outputs.len(),
                    self.y.as_mut_ptr(),
                )
        };
        self.t += self.h;
        status
    }
}

/// The order-n closed loop in the project's master, 10 s at 1 ms; returns `|x(end)|∞`.
pub fn closed_loop(fsmc: &fsmc::master::Fmu, plant: &fsmc::master::Fmu, n: usize) -> f64 {
    use fsmc::master::{Options, Participant, connect_by_name, run_jacobi};
    let participants = [
        Participant {
            name: "FSMC".into(),
            fmu: fsmc,
            parameters: Vec::new(),
        },
        Participant {
            name: "Plant".into(),
            fmu: plant,
            parameters: Vec::new(),
        },
    ];
    let connections = connect_by_name(&participants);
    assert_eq!(connections.len(), n + 1, "x[1..n] and u connected");
    let run = run_jacobi(&participants, &connections, Options::new(0.0, 10.0, 1e-3))
        .expect("closed loop");
    (1..=n)
        .map(|i| {
            run.column(&format!("Plant.x[{i}]"))
                .unwrap()
                .last()
                .unwrap()
                .abs()
        })
        .fold(0.0, f64::max)
}
