//! The FSMC controller behind the FMI layer: its variable table and the [`Model`] adapter.

use crate::control::{Design, Fsmc, Gains};
use crate::fmi2::{Log, Model, Variable, VariableTable};
use nalgebra::{DMatrix, DVector, RowDVector};

/// Where each variable sits in the value store (value reference of the first element).
#[derive(Clone, Copy, Debug)]
pub struct FsmcLayout {
    pub n: usize,
    pub u: u32,
    pub omega: u32,
    pub sigma_hat: u32,
    pub d_hat: u32,
    pub x: u32,
    pub x_ref: u32,
    pub a: u32,
    pub b: u32,
    pub c: u32,
    /// lambda, gamma, delta, beta, rho, epsilon, u0 in that order.
    pub gains: u32,
    /// u_min, u_max
    pub limits: u32,
}

/// The start value of `u_min`/`u_max` that stands for "no limit" (XML has no infinity).
pub const NO_LIMIT: f64 = 1e300;

const GAIN_NAMES: [(&str, &str); 7] = [
    ("lambda", "surface slope: sigma = dz/dt + lambda*z"),
    ("gamma", "linear reaching gain on sigma_hat"),
    (
        "delta",
        "switching gain (must exceed the perturbation bound |(CAB+lambda*CB)d + CB*dd/dt|)",
    ),
    ("beta", "disturbance estimator: linear gain"),
    ("rho", "disturbance estimator: nonlinear gain"),
    ("epsilon", "disturbance estimator: smoothing width"),
    ("u0", "initial value of the integrator state u"),
];

/// Builds the table for a design; start values are the design's.
pub fn variable_table(design: &Design) -> (VariableTable, FsmcLayout) {
    variable_table_with_limits(design, (-NO_LIMIT, NO_LIMIT))
}

/// As [`variable_table`], with the start values of the actuator limits `u_min`, `u_max`
/// (infinite ones become ±[`NO_LIMIT`]).
pub fn variable_table_with_limits(
    design: &Design,
    limits: (f64, f64),
) -> (VariableTable, FsmcLayout) {
    let n = design.order();
    let mut t = VariableTable::new();
    let u = t.push(Variable::output(
        "u",
        "control to the plant: the integrator state, held over the sample (no direct feedthrough)",
        vec![],
    ));
    // The inputs come right after the four outputs; their value references are known now.
    let x_start = 4;
    let inputs: Vec<u32> = (x_start..x_start + 2 * n as u32).collect();
    let omega = t.push(Variable::output(
        "omega",
        "switching signal omega = du/dt at this sample",
        inputs.clone(),
    ));
    let sigma_hat = t.push(Variable::output(
        "sigma_hat",
        "estimated sliding variable",
        inputs.clone(),
    ));
    let d_hat = t.push(Variable::output(
        "d_hat",
        "estimated matched disturbance",
        inputs,
    ));
    let x = t.push(Variable::input("x[1]", 0.0, "measured plant state 1"));
    debug_assert_eq!(x, x_start);
    for i in 2..=n {
        t.push(Variable::input(
            format!("x[{i}]"),
            0.0,
            format!("measured plant state {i}"),
        ));
    }
    let x_ref = t.len() as u32;
    for i in 1..=n {
        t.push(Variable::input(
            format!("x_ref[{i}]"),
            0.0,
            format!("set point of state {i}; the law acts on x - x_ref"),
        ));
    }
    let a = t.len() as u32;
    for i in 0..n {
        for j in 0..n {
            t.push(Variable::parameter(
                format!("A[{},{}]", i + 1, j + 1),
                design.a()[(i, j)],
                "plant model matrix A used by the controller",
            ));
        }
    }
    let b = t.len() as u32;
    for i in 0..n {
        t.push(Variable::parameter(
            format!("B[{}]", i + 1),
            design.b()[i],
            "plant input vector B used by the controller",
        ));
    }
    let c = t.len() as u32;
    for i in 0..n {
        t.push(Variable::parameter(
            format!("C[{}]", i + 1),
            design.c()[i],
            "surface row vector C: z = C x",
        ));
    }
    let gains = t.len() as u32;
    let g = design.gains();
    let values = [
        g.lambda,
        g.gamma,
        g.delta,
        g.beta,
        g.rho,
        g.epsilon,
        design.u0(),
    ];
    for ((name, description), value) in GAIN_NAMES.iter().zip(values) {
        t.push(Variable::parameter(*name, value, *description));
    }
    let limits_vr = t.len() as u32;
    let finite = |v: f64| v.clamp(-NO_LIMIT, NO_LIMIT);
    t.push(Variable::parameter(
        "u_min",
        finite(limits.0),
        "actuator limit: u is clamped to [u_min, u_max] and not integrated beyond it (anti-windup)",
    ));
    t.push(Variable::parameter(
        "u_max",
        finite(limits.1),
        "actuator limit: u is clamped to [u_min, u_max] and not integrated beyond it (anti-windup)",
    ));
    let layout = FsmcLayout {
        n,
        u,
        omega,
        sigma_hat,
        d_hat,
        x,
        x_ref,
        a,
        b,
        c,
        gains,
        limits: limits_vr,
    };
    (t, layout)
}

pub struct FsmcModel {
    table: VariableTable,
    layout: FsmcLayout,
    /// Built from the parameters at initialization.
    running: Option<(Design, Fsmc)>,
    /// The step size last checked against the estimator's stability limit.
    checked_step: f64,
}

impl FsmcModel {
    pub fn new(design: &Design) -> FsmcModel {
        FsmcModel::with_limits(design, (f64::NEG_INFINITY, f64::INFINITY))
    }

    /// A model whose `u_min`, `u_max` parameters start at `limits`.
    pub fn with_limits(design: &Design, limits: (f64, f64)) -> FsmcModel {
        let (table, layout) = variable_table_with_limits(design, limits);
        FsmcModel {
            table,
            layout,
            running: None,
            checked_step: f64::NAN,
        }
    }

    pub fn layout(&self) -> &FsmcLayout {
        &self.layout
    }

    fn design_from(&self, values: &[f64]) -> Result<Design, String> {
        let l = &self.layout;
        let n = l.n;
        let at = |vr: u32, k: usize| values[vr as usize + k];
        let a = DMatrix::from_fn(n, n, |i, j| at(l.a, i * n + j));
        let b = DVector::from_fn(n, |i, _| at(l.b, i));
        let c = RowDVector::from_fn(n, |_, j| at(l.c, j));
        let gains = Gains {
            lambda: at(l.gains, 0),
            gamma: at(l.gains, 1),
            delta: at(l.gains, 2),
            beta: at(l.gains, 3),
            rho: at(l.gains, 4),
            epsilon: at(l.gains, 5),
        };
        Design::new(a, b, c, gains, at(l.gains, 6)).map_err(|e| e.to_string())
    }
}

impl Model for FsmcModel {
    fn variables(&self) -> &VariableTable {
        &self.table
    }

    fn configure(&mut self, values: &[f64], log: &mut dyn Log) -> Result<(), String> {
        let design = self.design_from(values)?;
        log.info(&format!(
            "FSMC design: CB = {}, estimator bandwidth {} rad/s, zeros {:?}",
            design.cb(),
            design.estimator_bandwidth(),
            design
                .zeros()
                .iter()
                .map(|z| (z.re, z.im))
                .collect::<Vec<_>>()
        ));
        let mut controller = Fsmc::new(&design);
        let l = &self.layout;
        controller.set_u_limits(values[l.limits as usize], values[l.limits as usize + 1])?;
        self.running = Some((design, controller));
        self.checked_step = f64::NAN;
        Ok(())
    }

    fn calculate(&self, _time: f64, values: &mut [f64]) {
        let Some((_, controller)) = &self.running else {
            return;
        };
        let l = &self.layout;
        let (x, x_ref) = inputs(values, l);
        let s = controller.signals(x, x_ref);
        values[l.u as usize] = s.u;
        values[l.omega as usize] = s.omega;
        values[l.sigma_hat as usize] = s.sigma_hat;
        values[l.d_hat as usize] = s.d_hat;
    }

    fn save_state(&self, out: &mut Vec<f64>) {
        if let Some((_, controller)) = &self.running {
            out.extend_from_slice(&controller.state());
            out.push(self.checked_step);
        }
    }

    fn restore_state(&mut self, state: &[f64]) -> Result<(), String> {
        let Some((_, controller)) = &mut self.running else {
            return if state.is_empty() {
                Ok(())
            } else {
                Err("the controller is not configured".into())
            };
        };
        let [u, z_hat, started, checked_step] = state else {
            return Err(format!(
                "FSMC state has {} numbers, expected 4",
                state.len()
            ));
        };
        controller.set_state([*u, *z_hat, *started]);
        self.checked_step = *checked_step;
        Ok(())
    }

    fn do_step(
        &mut self,
        _time: f64,
        h: f64,
        values: &[f64],
        log: &mut dyn Log,
    ) -> Result<(), String> {
        let Some((design, controller)) = &mut self.running else {
            return Err("the controller is not configured".into());
        };
        if h != self.checked_step {
            match design.check_sample_period(h) {
                Err(e) => return Err(e.to_string()),
                Ok(Some(warning)) => log.warning(&warning.to_string()),
                Ok(None) => {}
            }
            self.checked_step = h;
        }
        let (x, x_ref) = inputs(values, &self.layout);
        controller.step(x, x_ref, h);
        Ok(())
    }
}

fn inputs<'a>(values: &'a [f64], l: &FsmcLayout) -> (&'a [f64], &'a [f64]) {
    let x = &values[l.x as usize..l.x as usize + l.n];
    let x_ref = &values[l.x_ref as usize..l.x_ref as usize + l.n];
    (x, x_ref)
}
