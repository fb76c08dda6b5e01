//! The linear plant behind the FMI layer: its variable table and the [`Model`] adapter.

use crate::control::exact_plant::{Phase, ROTATIONS_BEFORE_RESYNC};
use crate::control::{LinearPlant, Readable, Sinusoid};
use crate::fmi2::{DependencyKind, Log, Model, Step, Variable, VariableTable};
use nalgebra::{DMatrix, DVector};

/// Where each variable sits in the value store (value reference of the first element).
#[derive(Clone, Copy, Debug)]
pub struct PlantLayout {
    pub n: usize,
    pub x: u32,
    pub d: u32,
    pub u: u32,
    pub d_ext: u32,
    pub a: u32,
    pub b: u32,
    pub x0: u32,
    /// d_amplitude, d_frequency, d_phase, internal_step in that order.
    pub settings: u32,
}

pub fn variable_table(plant: &LinearPlant) -> (VariableTable, PlantLayout) {
    let (a, b, x0) = (plant.a(), plant.b(), plant.x0());
    let n = plant.order();
    let mut t = VariableTable::new();
    let x = 0;
    // The layout is fixed (asserted below), so the outputs can name the value references of
    // the inputs and parameters they depend on.
    let u_vr = n as u32 + 1;
    let d_ext_vr = n as u32 + 2;
    let x0_vr_start = d_ext_vr + 1 + (n * n + n) as u32;
    let settings_start = x0_vr_start + n as u32;
    for i in 1..=n {
        // x = x0 in Initialization Mode; the plant integrates, so no input reaches x directly.
        t.push(
            Variable::output(format!("x[{i}]"), format!("plant state {i}"), vec![])
                .with_initial_dependencies(vec![(
                    x0_vr_start + i as u32 - 1,
                    DependencyKind::Constant,
                )]),
        );
    }
    let d = t.push(
        Variable::output(
            "d",
            "matched disturbance acting now: d_amplitude*sin(d_frequency*t + d_phase) + d_ext",
            vec![d_ext_vr],
        )
        .with_initial_dependencies(vec![
            (d_ext_vr, DependencyKind::Constant),
            (settings_start, DependencyKind::Dependent),
            (settings_start + 1, DependencyKind::Dependent),
            (settings_start + 2, DependencyKind::Dependent),
        ]),
    );
    let u = t.push(Variable::input("u", 0.0, "control input"));
    let d_ext = t.push(Variable::input(
        "d_ext",
        0.0,
        "additional matched disturbance from outside",
    ));
    debug_assert_eq!((u, d_ext), (u_vr, d_ext_vr));
    let a_vr = t.len() as u32;
    for i in 0..n {
        for j in 0..n {
            t.push(Variable::parameter(
                format!("A[{},{}]", i + 1, j + 1),
                a[(i, j)],
                "plant matrix A",
            ));
        }
    }
    let b_vr = t.len() as u32;
    for i in 0..n {
        t.push(Variable::parameter(
            format!("B[{}]", i + 1),
            b[i],
            "plant input vector B",
        ));
    }
    let x0_vr = t.len() as u32;
    for (i, v) in x0.iter().enumerate() {
        t.push(Variable::parameter(
            format!("x0[{}]", i + 1),
            *v,
            format!("initial value of x[{}]", i + 1),
        ));
    }
    let settings = t.len() as u32;
    assert!(
        x0_vr == x0_vr_start && settings == settings_start,
        "plant variable layout"
    );
    let s = plant.disturbance;
    t.push(Variable::parameter(
        "d_amplitude",
        s.amplitude,
        "disturbance amplitude",
    ));
    t.push(
        Variable::parameter("d_frequency", s.frequency, "disturbance angular frequency")
            .with_unit("rad/s"),
    );
    t.push(Variable::parameter("d_phase", s.phase, "disturbance phase").with_unit("rad"));
    t.push(
        Variable::parameter(
            "internal_step",
            plant.internal_step(),
            "not used by the exact step (kept so that designs that set it load unchanged)",
        )
        .with_unit("s"),
    );
    let layout = PlantLayout {
        n,
        x,
        d,
        u,
        d_ext,
        a: a_vr,
        b: b_vr,
        x0: x0_vr,
        settings,
    };
    (t, layout)
}

/// The numbers after `x` in the saved state: the disturbance's carried phase.
const PHASE_NUMBERS: usize = 5;

pub struct PlantModel {
    table: VariableTable,
    layout: PlantLayout,
    plant: Option<LinearPlant>,
    /// The state before the step in progress (allocated at `configure`), put back if the
    /// step leaves the finite range.
    before_step: Vec<f64>,
}

impl PlantModel {
    pub fn new(plant: &LinearPlant) -> PlantModel {
        let (table, layout) = variable_table(plant);
        PlantModel {
            table,
            layout,
            plant: None,
            before_step: Vec::new(),
        }
    }

    pub fn layout(&self) -> &PlantLayout {
        &self.layout
    }
}

impl Model for PlantModel {
    fn variables(&self) -> &VariableTable {
        &self.table
    }

    fn configure(&mut self, values: &[f64], _log: &mut dyn Log) -> Result<(), String> {
        let l = &self.layout;
        let n = l.n;
        let at = |vr: u32, k: usize| values[vr as usize + k];
        let a = DMatrix::from_fn(n, n, |i, j| at(l.a, i * n + j));
        let b = DVector::from_fn(n, |i, _| at(l.b, i));
        let x0 = DVector::from_fn(n, |i, _| at(l.x0, i));
        let disturbance = Sinusoid {
            amplitude: at(l.settings, 0),
            frequency: at(l.settings, 1),
            phase: at(l.settings, 2),
        };
        let plant = LinearPlant::new(a, b, x0, disturbance, at(l.settings, 3))
            .map_err(|e| e.to_string())?;
        self.before_step = vec![0.0; n];
        self.plant = Some(plant);
        Ok(())
    }

    /// `x = x0` and `d` at the start time, from the parameters and `d_ext` alone.
    fn calculate_initial(&mut self, time: f64, values: &mut [f64]) {
        let l = &self.layout;
        let (x, x0) = (l.x as usize, l.x0 as usize);
        values.copy_within(x0..x0 + l.n, x);
        let at = |k: usize| values[l.settings as usize + k];
        let disturbance = Sinusoid {
            amplitude: at(0),
            frequency: at(1),
            phase: at(2),
        };
        values[l.d as usize] = disturbance.at(time) + values[l.d_ext as usize];
    }

    fn calculate(&mut self, time: f64, values: &mut [f64]) {
        let Some(plant) = &self.plant else { return };
        let l = &self.layout;
        values[l.x as usize..l.x as usize + l.n].copy_from_slice(plant.state());
        values[l.d as usize] = plant.disturbance_at(time, values[l.d_ext as usize]);
    }

    /// `x`, then the disturbance's carried phase: whether there is one (1 or 0), its time,
    /// `sin`, `cos` and rotations, so that a restored run continues bit for bit.
    fn save_state(&self, out: &mut Vec<f64>) {
        if let Some(plant) = &self.plant {
            out.extend_from_slice(plant.state());
            let p = plant.phase();
            let carried = !p.time.is_nan();
            out.extend_from_slice(&[
                f64::from(u8::from(carried)),
                if carried { p.time } else { 0.0 },
                p.sin,
                p.cos,
                f64::from(p.rotations),
            ]);
        }
    }

    fn restore_state(&mut self, state: &[f64]) -> Result<(), String> {
        let Some(plant) = &mut self.plant else {
            return if state.is_empty() {
                Ok(())
            } else {
                Err("the plant is not configured".into())
            };
        };
        let n = plant.order();
        if state.len() != n + PHASE_NUMBERS {
            return Err(format!(
                "plant state has {} numbers, expected {}",
                state.len(),
                n + PHASE_NUMBERS
            ));
        }
        if let Some(i) = state.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "plant state x[{}] = {} is not finite",
                i + 1,
                Readable(state[i])
            ));
        }
        let (x, phase) = state.split_at(n);
        let rotations = phase[4];
        let phase = match phase[0] {
            0.0 => Phase::NONE,
            1.0 if rotations >= 0.0
                && rotations <= f64::from(ROTATIONS_BEFORE_RESYNC)
                && rotations.fract() == 0.0 =>
            {
                Phase {
                    time: phase[1],
                    sin: phase[2],
                    cos: phase[3],
                    rotations: rotations as u32,
                }
            }
            _ => {
                return Err(format!(
                    "plant state: the disturbance's phase record ({}, rotations {}) is malformed",
                    Readable(phase[0]),
                    Readable(rotations)
                ));
            }
        };
        plant.set_phase(phase)?;
        plant.set_state(x);
        Ok(())
    }

    fn do_step(
        &mut self,
        Step { time, h, .. }: Step,
        values: &[f64],
        _calculated: bool,
        _log: &mut dyn Log,
    ) -> Result<(), String> {
        let Some(plant) = &mut self.plant else {
            return Err("the plant is not configured".into());
        };
        let l = &self.layout;
        self.before_step.copy_from_slice(plant.state());
        plant
            .advance(time, h, values[l.u as usize], values[l.d_ext as usize])
            .map_err(|e| e.to_string())?;
        if let Some(i) = plant.state().iter().position(|v| !v.is_finite()) {
            let value = plant.state()[i];
            plant.set_state(&self.before_step);
            return Err(format!(
                "x[{}] became {} in the step from t = {} s to {} s: the step is refused, the state is as before it",
                i + 1,
                Readable(value),
                Readable(time),
                Readable(time + h)
            ));
        }
        Ok(())
    }
}
