//! The REMUS 100 steering plant behind the FMI layer: its variable table and the [`Model`]
//! adapter. Outputs `x[1]` = v, `x[2]` = r, `x[3]` = ψ (named so that they connect to an FSMC's
//! inputs by name) and `rudder_applied`; the input is the commanded rudder angle `rudder`
//! (connect the controller's `u` to it explicitly).

pub mod design;

/// What documentation/index.html says about the model, before its table of variables.
pub const ABOUT: &str = "<p>The horizontal-plane model of the REMUS 100 AUV (Prestero, MIT/WHOI 2001): sway velocity \
            <code>x[1]</code> = v, yaw rate <code>x[2]</code> = r, heading <code>x[3]</code> = psi at constant surge \
            speed <code>U</code>, with nonlinear cross-flow drag. The commanded rudder <code>rudder</code> is saturated \
            at <code>rudder_limit</code> and followed at no more than <code>rate_limit</code>; \
            <code>rudder_applied</code> is the angle acting on the vehicle. External sway force and yaw moment \
            (constant + sinusoid) are disturbances. Each communication step is integrated with RK4 on substeps \
            no longer than <code>internal_step</code>.</p>";

use fsmc_control::remus::{Load, SteeringParameters, SteeringPlant};
use fsmc_control::{Readable, Sinusoid};
use fsmc_fmi_slave::{DependencyKind, Log, Model, Step, Variable, VariableTable};

/// Value references: the outputs, the input, then the parameters in [`PARAMETERS`] order.
#[derive(Clone, Copy, Debug)]
pub struct RemusLayout {
    pub x: u32,
    pub rudder_applied: u32,
    pub rudder: u32,
    pub parameters: u32,
}

/// Name, unit, description of each parameter, in value-reference order.
pub const PARAMETERS: [(&str, &str, &str); 15] = [
    ("U", "m/s", "surge speed (held constant)"),
    ("v0", "m/s", "initial sway velocity"),
    ("r0", "rad/s", "initial yaw rate"),
    ("psi0", "rad", "initial heading"),
    (
        "rudder_limit",
        "rad",
        "rudder saturation: the applied rudder stays within +-rudder_limit",
    ),
    ("rate_limit", "rad/s", "rudder rate limit of the fin servo"),
    (
        "sway_force",
        "N",
        "external sway force, constant part (unmatched disturbance)",
    ),
    (
        "sway_force_amplitude",
        "N",
        "external sway force, sinusoid amplitude",
    ),
    (
        "sway_force_frequency",
        "rad/s",
        "external sway force, sinusoid angular frequency",
    ),
    (
        "sway_force_phase",
        "rad",
        "external sway force, sinusoid phase",
    ),
    ("yaw_moment", "N.m", "external yaw moment, constant part"),
    (
        "yaw_moment_amplitude",
        "N.m",
        "external yaw moment, sinusoid amplitude",
    ),
    (
        "yaw_moment_frequency",
        "rad/s",
        "external yaw moment, sinusoid angular frequency",
    ),
    (
        "yaw_moment_phase",
        "rad",
        "external yaw moment, sinusoid phase",
    ),
    (
        "internal_step",
        "s",
        "upper bound of the RK4 substep inside each communication step",
    ),
];

fn parameter_values(p: &SteeringParameters) -> [f64; 15] {
    let (y, n) = (p.sway_force, p.yaw_moment);
    [
        p.surge_speed,
        p.x0[0],
        p.x0[1],
        p.x0[2],
        p.rudder_limit,
        p.rate_limit,
        y.constant,
        y.sinusoid.amplitude,
        y.sinusoid.frequency,
        y.sinusoid.phase,
        n.constant,
        n.sinusoid.amplitude,
        n.sinusoid.frequency,
        n.sinusoid.phase,
        p.internal_step,
    ]
}

fn parameters_from(v: &[f64]) -> SteeringParameters {
    let load = |k: usize| Load {
        constant: v[k],
        sinusoid: Sinusoid {
            amplitude: v[k + 1],
            frequency: v[k + 2],
            phase: v[k + 3],
        },
    };
    SteeringParameters {
        surge_speed: v[0],
        x0: [v[1], v[2], v[3]],
        rudder_limit: v[4],
        rate_limit: v[5],
        sway_force: load(6),
        yaw_moment: load(10),
        internal_step: v[14],
        ..SteeringParameters::DEFAULT
    }
}

pub fn variable_table(p: &SteeringParameters) -> (VariableTable, RemusLayout) {
    let mut t = VariableTable::new();
    let outputs = [
        ("x[1]", "m/s", "sway velocity v"),
        ("x[2]", "rad/s", "yaw rate r"),
        ("x[3]", "rad", "heading psi (not wrapped)"),
    ];
    let x = t.len() as u32;
    // The parameters follow the four outputs and the input; v0, r0, psi0 are the 2nd to 4th.
    let x0 = 4 + 1 + 1;
    for (i, (name, unit, description)) in outputs.into_iter().enumerate() {
        t.push(
            Variable::output(name, description, vec![])
                .with_unit(unit)
                .with_initial_dependencies(vec![(x0 + i as u32, DependencyKind::Constant)]),
        );
    }
    let rudder_applied = t.push(
        Variable::output(
            "rudder_applied",
            "rudder angle acting on the vehicle (after saturation and rate limit)",
            vec![],
        )
        .with_unit("rad"),
    );
    let rudder = t.push(
        Variable::input(
            "rudder",
            0.0,
            "commanded rudder angle (connect the controller's u here)",
        )
        .with_unit("rad"),
    );
    let parameters = t.len() as u32;
    assert!(
        parameters + 1 == x0 && PARAMETERS[1].0 == "v0" && PARAMETERS[3].0 == "psi0",
        "REMUS variable layout"
    );
    for ((name, unit, description), value) in PARAMETERS.iter().zip(parameter_values(p)) {
        t.push(Variable::parameter(*name, value, *description).with_unit(unit));
    }
    let layout = RemusLayout {
        x,
        rudder_applied,
        rudder,
        parameters,
    };
    (t, layout)
}

pub struct RemusModel {
    table: VariableTable,
    layout: RemusLayout,
    plant: Option<SteeringPlant>,
}

impl RemusModel {
    pub fn new(p: &SteeringParameters) -> RemusModel {
        let (table, layout) = variable_table(p);
        RemusModel {
            table,
            layout,
            plant: None,
        }
    }

    pub fn layout(&self) -> &RemusLayout {
        &self.layout
    }
}

impl Model for RemusModel {
    fn variables(&self) -> &VariableTable {
        &self.table
    }

    fn configure(&mut self, values: &[f64], log: &mut dyn Log) -> Result<(), String> {
        let start = self.layout.parameters as usize;
        let p = parameters_from(&values[start..start + PARAMETERS.len()]);
        let plant = SteeringPlant::new(p)?;
        let eig = p
            .linearisation()
            .0
            .complex_eigenvalues()
            .iter()
            .map(|z| z.re)
            .fold(f64::MIN, f64::max);
        log.info(&format!(
            "REMUS steering at U = {} m/s: largest open-loop eigenvalue {eig:.4} (directionally {})",
            p.surge_speed,
            if eig > 1e-9 { "unstable" } else { "stable" }
        ));
        self.plant = Some(plant);
        Ok(())
    }

    fn calculate(&mut self, _time: f64, values: &mut [f64]) {
        let Some(plant) = &self.plant else { return };
        let l = &self.layout;
        values[l.x as usize..l.x as usize + 3].copy_from_slice(&plant.state());
        values[l.rudder_applied as usize] = plant.rudder();
    }

    /// `(v, r, psi) = (v0, r0, psi0)` and the rudder at rest, from the parameters alone.
    fn calculate_initial(&mut self, _time: f64, values: &mut [f64]) {
        let l = &self.layout;
        let x0 = l.parameters as usize + 1;
        values.copy_within(x0..x0 + 3, l.x as usize);
        values[l.rudder_applied as usize] = 0.0;
    }

    fn save_state(&self, out: &mut Vec<f64>) {
        if let Some(plant) = &self.plant {
            out.extend_from_slice(&plant.snapshot());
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
        let &[v, r, psi, rudder] = state else {
            return Err(format!(
                "REMUS state has {} numbers, expected 4",
                state.len()
            ));
        };
        plant.restore([v, r, psi, rudder])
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
        let command = values[self.layout.rudder as usize];
        if !command.is_finite() {
            return Err(format!("rudder = {command} is not a finite number"));
        }
        let before = plant.snapshot();
        plant.advance(time, h, command).map_err(|e| e.to_string())?;
        let after = plant.snapshot();
        if !after.iter().all(|v| v.is_finite()) {
            plant.restore(before)?;
            return Err(format!(
                "the state (v, r, psi, rudder) became ({}, {}, {}, {}) in the step from t = {} s to {} s: the step is refused, the state is as before it",
                Readable(after[0]),
                Readable(after[1]),
                Readable(after[2]),
                Readable(after[3]),
                Readable(time),
                Readable(time + h)
            ));
        }
        Ok(())
    }
}
