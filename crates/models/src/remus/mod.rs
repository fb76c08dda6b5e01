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

use fsmc_control::Readable;
use fsmc_control::remus::{SteeringParameters, SteeringPlant};
use fsmc_fmi_slave::{DependencyKind, Log, Model, Scalar, Step, Variable, VariableTable, Vector};

/// The parameters: one line each declares the FMU parameter (name, unit, description) and
/// its place in [`SteeringParameters`]; the handles are read back into that struct at
/// initialization. The order is the value-reference order.
macro_rules! remus_parameters {
    ($($name:ident: $unit:literal, $description:literal => [$($place:tt)+],)*) => {
        /// The handles of the parameters.
        #[derive(Clone, Copy, Debug)]
        #[allow(non_snake_case)]
        pub struct ParameterVariables {
            $(pub $name: Scalar,)*
        }

        impl ParameterVariables {
            fn declare(t: &mut VariableTable, p: &SteeringParameters) -> ParameterVariables {
                ParameterVariables {
                    $($name: t.scalar(
                        Variable::parameter(stringify!($name), p.$($place)+, $description)
                            .with_unit($unit),
                    ),)*
                }
            }

            fn read(&self, values: &[f64]) -> SteeringParameters {
                let mut p = SteeringParameters::DEFAULT;
                $(p.$($place)+ = self.$name.get(values);)*
                p
            }
        }
    };
}

remus_parameters! {
    U: "m/s", "surge speed (held constant)" => [surge_speed],
    v0: "m/s", "initial sway velocity" => [x0[0]],
    r0: "rad/s", "initial yaw rate" => [x0[1]],
    psi0: "rad", "initial heading" => [x0[2]],
    rudder_limit: "rad", "rudder saturation: the applied rudder stays within +-rudder_limit" => [rudder_limit],
    rate_limit: "rad/s", "rudder rate limit of the fin servo" => [rate_limit],
    sway_force: "N", "external sway force, constant part (unmatched disturbance)" => [sway_force.constant],
    sway_force_amplitude: "N", "external sway force, sinusoid amplitude" => [sway_force.sinusoid.amplitude],
    sway_force_frequency: "rad/s", "external sway force, sinusoid angular frequency" => [sway_force.sinusoid.frequency],
    sway_force_phase: "rad", "external sway force, sinusoid phase" => [sway_force.sinusoid.phase],
    yaw_moment: "N.m", "external yaw moment, constant part" => [yaw_moment.constant],
    yaw_moment_amplitude: "N.m", "external yaw moment, sinusoid amplitude" => [yaw_moment.sinusoid.amplitude],
    yaw_moment_frequency: "rad/s", "external yaw moment, sinusoid angular frequency" => [yaw_moment.sinusoid.frequency],
    yaw_moment_phase: "rad", "external yaw moment, sinusoid phase" => [yaw_moment.sinusoid.phase],
    internal_step: "s", "upper bound of the RK4 substep inside each communication step" => [internal_step],
}

/// The steering plant's variables, each declared once in [`variable_table`].
#[derive(Clone, Copy, Debug)]
pub struct RemusVariables {
    /// v, r, psi.
    pub x: Vector,
    pub rudder_applied: Scalar,
    pub rudder: Scalar,
    pub parameters: ParameterVariables,
}

pub fn variable_table(p: &SteeringParameters) -> (VariableTable, RemusVariables) {
    let mut t = VariableTable::new();
    let outputs = [
        ("x[1]", "m/s", "sway velocity v"),
        ("x[2]", "rad/s", "yaw rate r"),
        ("x[3]", "rad", "heading psi (not wrapped)"),
    ];
    // The outputs come first; their dependencies name the parameters declared after them.
    let x = t.vector(3, |i| {
        let (name, unit, description) = outputs[i];
        Variable::output(name, description, vec![]).with_unit(unit)
    });
    let rudder_applied = t.scalar(
        Variable::output(
            "rudder_applied",
            "rudder angle acting on the vehicle (after saturation and rate limit)",
            vec![],
        )
        .with_unit("rad"),
    );
    let rudder = t.scalar(
        Variable::input(
            "rudder",
            0.0,
            "commanded rudder angle (connect the controller's u here)",
        )
        .with_unit("rad"),
    );
    let parameters = ParameterVariables::declare(&mut t, p);
    let x0 = [parameters.v0, parameters.r0, parameters.psi0];
    for (i, x0) in x0.iter().enumerate() {
        t.set_initial_dependencies(x.at(i), vec![(x0.vr(), DependencyKind::Constant)]);
    }
    let vars = RemusVariables {
        x,
        rudder_applied,
        rudder,
        parameters,
    };
    (t, vars)
}

pub struct RemusModel {
    table: VariableTable,
    vars: RemusVariables,
    plant: Option<SteeringPlant>,
}

impl RemusModel {
    pub fn new(p: &SteeringParameters) -> RemusModel {
        let (table, vars) = variable_table(p);
        RemusModel {
            table,
            vars,
            plant: None,
        }
    }

    pub fn vars(&self) -> &RemusVariables {
        &self.vars
    }
}

impl Model for RemusModel {
    fn variables(&self) -> &VariableTable {
        &self.table
    }

    fn configure(&mut self, values: &[f64], log: &mut dyn Log) -> Result<(), String> {
        let p = self.vars.parameters.read(values);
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
        let v = &self.vars;
        v.x.get_mut(values).copy_from_slice(&plant.state());
        v.rudder_applied.set(values, plant.rudder());
    }

    /// `(v, r, psi) = (v0, r0, psi0)` and the rudder at rest, from the parameters alone.
    fn calculate_initial(&mut self, _time: f64, values: &mut [f64]) {
        let v = &self.vars;
        let p = &v.parameters;
        for (i, x0) in [p.v0, p.r0, p.psi0].into_iter().enumerate() {
            v.x.at(i).set(values, x0.get(values));
        }
        v.rudder_applied.set(values, 0.0);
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
        let command = self.vars.rudder.get(values);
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
