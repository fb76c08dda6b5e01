//! The `[controller]` keys of the design file and the FMU parameters they start, declared
//! together: one line per key gives its name (the TOML key and the FMU variable's name), its
//! type and default in the design file, its role in the variable table, the start value and
//! the parameter's description. [`controller_keys!`] writes the design file's section (serde:
//! the same keys, types, defaults and messages) and the parameters' declarations and handles
//! from those lines, so a key and its variable cannot drift apart. The keys after
//! `design_only` configure the FMU binary through `resources/design.toml` and are no variables.

use super::{NO_LIMIT, law_enumeration, law_parameter_description};
use fsmc_control::{BaselineGains, Design, Gains, Law};
use fsmc_fmi_slave::{Scalar, Unit, Variable, VariableTable, Vector};
use serde::{Deserialize, Serialize};

/// What the parameters start at: the checked design's values (the design file's keys with
/// their defaults applied).
pub struct ControllerStarts<'a> {
    pub design: &'a Design,
    pub law: Law,
    pub baseline: &'a BaselineGains,
    /// `(u_min, u_max)`, infinite where there is no limit.
    pub limits: (f64, f64),
    pub sample_period: f64,
}

/// The handle of a parameter of `role`.
macro_rules! parameter_handle {
    (vector) => {
        Vector
    };
    ($role:ident) => {
        Scalar
    };
}

/// Declares the parameter `name` of `role` in the table `t`: `vector` (`name[1]` ... from a
/// slice of start values), `scalar`, `seconds` (a scalar in s) or `law` (the enumeration).
macro_rules! declare_parameter {
    ($t:ident, vector, $name:expr, $start:expr, $description:expr) => {{
        let start: &[f64] = $start;
        $t.vector(start.len(), |i| {
            Variable::parameter(format!("{}[{}]", $name, i + 1), start[i], $description)
        })
    }};
    ($t:ident, scalar, $name:expr, $start:expr, $description:expr) => {
        $t.scalar(Variable::parameter($name, $start, $description))
    };
    ($t:ident, seconds, $name:expr, $start:expr, $description:expr) => {
        $t.scalar(Variable::parameter($name, $start, $description).with_unit(Unit::SECOND))
    };
    ($t:ident, law, $name:expr, $start:expr, $description:expr) => {{
        let enumeration = $t.declare_enumeration(law_enumeration());
        $t.scalar(Variable::enumeration_parameter(
            $name,
            enumeration,
            $start,
            $description,
        ))
    }};
}

/// `starts: s;` names the [`ControllerStarts`] the start expressions read; then the keys that
/// are FMU parameters, in value-reference order (`key: design-file type => role(start),
/// description;`, with their doc and serde attributes), then the design-only keys.
macro_rules! controller_keys {
    (
        starts: $s:ident;
        parameters {
            $(
                $(#[$meta:meta])*
                $key:ident: $ty:ty => $role:ident($start:expr), $description:expr;
            )*
        }
        design_only {
            $(
                $(#[$dmeta:meta])*
                $dkey:ident: $dty:ty;
            )*
        }
    ) => {
        /// The `[controller]` section of an FSMC design file.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(non_snake_case)]
        pub struct ControllerSection {
            $($(#[$meta])* pub $key: $ty,)*
            $($(#[$dmeta])* pub $dkey: $dty,)*
        }

        /// The handles of the parameters the `[controller]` keys start.
        #[derive(Clone, Copy, Debug)]
        #[allow(non_snake_case)]
        pub struct ControllerParameters {
            $(pub $key: parameter_handle!($role),)*
        }

        impl ControllerParameters {
            /// The keys that are FMU parameters (a vector's elements are `key[i]`).
            pub const KEYS: &'static [&'static str] = &[$(stringify!($key)),*];
            /// The keys that are not.
            pub const DESIGN_ONLY_KEYS: &'static [&'static str] = &[$(stringify!($dkey)),*];

            /// Declares the parameters in key order.
            pub fn declare(t: &mut VariableTable, $s: &ControllerStarts) -> ControllerParameters {
                ControllerParameters {
                    $($key: declare_parameter!(t, $role, stringify!($key), $start, $description),)*
                }
            }
        }
    };
}

const LIMIT: &str =
    "actuator limit: u is clamped to [u_min, u_max] and not integrated beyond it (anti-windup)";

controller_keys! {
    starts: s;
    parameters {
        /// The surface row vector, n entries.
        C: Vec<f64> => vector(s.design.c().as_slice()), "surface row vector C: z = C x";
        #[serde(default = "paper::lambda")]
        lambda: f64 => scalar(s.design.gains().lambda), "surface slope: sigma = dz/dt + lambda*z";
        #[serde(default = "paper::gamma")]
        gamma: f64 => scalar(s.design.gains().gamma), "linear reaching gain on sigma_hat";
        #[serde(default = "paper::delta")]
        delta: f64 => scalar(s.design.gains().delta),
            "switching gain (must exceed the perturbation bound |(CAB+lambda*CB)d + CB*dd/dt|)";
        #[serde(default = "paper::beta")]
        beta: f64 => scalar(s.design.gains().beta), "disturbance estimator: linear gain";
        #[serde(default = "paper::rho")]
        rho: f64 => scalar(s.design.gains().rho), "disturbance estimator: nonlinear gain";
        #[serde(default = "paper::epsilon")]
        epsilon: f64 => scalar(s.design.gains().epsilon), "disturbance estimator: smoothing width";
        #[serde(default)]
        u0: f64 => scalar(s.design.u0()), "initial value of the integrator state u";
        /// The default of the FMU's `law` parameter, by name (`Law::names`); default "fsmc".
        #[serde(default, skip_serializing_if = "Option::is_none")]
        law: Option<String> => law(s.law.value()), law_parameter_description();
        /// Baseline gains (defaults: `BaselineGains::DEFAULT`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        k: Option<f64> => scalar(s.baseline.k),
            "smc, boundary_layer, super_twisting: linear gain on s = C x";
        #[serde(default, skip_serializing_if = "Option::is_none")]
        delta_c: Option<f64> => scalar(s.baseline.delta_c), "smc, boundary_layer: switching gain";
        #[serde(default, skip_serializing_if = "Option::is_none")]
        phi: Option<f64> => scalar(s.baseline.phi),
            "boundary_layer: width of the boundary layer, sat(s/phi)";
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sta_L: Option<f64> => scalar(s.baseline.sta_l),
            "super_twisting: perturbation derivative bound L; k1 = 1.5 sqrt(L), k2 = 1.1 L";
        /// Actuator limits: `u` is clamped to `[u_min, u_max]` and not integrated beyond them;
        /// XML has no infinity, so no limit starts at ±`NO_LIMIT`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        u_min: Option<f64> => scalar(s.limits.0.clamp(-NO_LIMIT, NO_LIMIT)), LIMIT;
        #[serde(default, skip_serializing_if = "Option::is_none")]
        u_max: Option<f64> => scalar(s.limits.1.clamp(-NO_LIMIT, NO_LIMIT)), LIMIT;
        /// The controller's own sample period in s (docs/sample-clock.md); 0: every
        /// communication step is one sample. Default: the `[experiment] step`, else 1 ms.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sample_period: Option<f64> => seconds(s.sample_period),
            "the controller's sample period Ts: it samples at t_start + k*Ts whatever the \
             communication step; 0: every communication step is one sample";
    }
    design_only {
        /// `implicit_fsmc`: the disturbance predictor's observer bandwidth, rad/s (default 80).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        predictor_bandwidth: Option<f64>;
        /// `implicit_fsmc`: the bound on the predicted disturbance's rate, per s (default 10;
        /// `inf`: none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        d_rate_max: Option<f64>;
        /// Integral action of the `fsmc` law: the state whose error is integrated (1-based);
        /// absent: none.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        integral_state: Option<usize>;
        /// The coefficient of the integral in `z` (with `integral_state`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        integral_gain: Option<f64>;
        /// The bound on the integrand (with `integral_state`; default: none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        integral_limit: Option<f64>;
    }
}

impl ControllerParameters {
    /// The gains of the law as the parameters hold them.
    pub fn gains(&self, values: &[f64]) -> Gains {
        Gains {
            lambda: self.lambda.get(values),
            gamma: self.gamma.get(values),
            delta: self.delta.get(values),
            beta: self.beta.get(values),
            rho: self.rho.get(values),
            epsilon: self.epsilon.get(values),
        }
    }

    /// The baseline laws' gains as the parameters hold them.
    pub fn baseline(&self, values: &[f64]) -> BaselineGains {
        BaselineGains {
            k: self.k.get(values),
            delta_c: self.delta_c.get(values),
            phi: self.phi.get(values),
            sta_l: self.sta_L.get(values),
        }
    }
}

/// The design file's defaults of the gains: the paper's.
mod paper {
    use fsmc_control::Gains;
    pub fn lambda() -> f64 {
        Gains::PAPER.lambda
    }
    pub fn gamma() -> f64 {
        Gains::PAPER.gamma
    }
    pub fn delta() -> f64 {
        Gains::PAPER.delta
    }
    pub fn beta() -> f64 {
        Gains::PAPER.beta
    }
    pub fn rho() -> f64 {
        Gains::PAPER.rho
    }
    pub fn epsilon() -> f64 {
        Gains::PAPER.epsilon
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DesignFile;
    use crate::design::ModelDesign;
    use crate::fsmc::FsmcModel;
    use fsmc_fmi_slave::{Causality, Model};

    /// Every parameter key of a design file starts the FMU parameter of its name, and every
    /// parameter of the controller is a key (or a plant matrix of `[plant]`).
    #[test]
    fn each_key_starts_the_parameter_of_its_name() {
        // A value for each key that differs from its default and from every other key's.
        let given: [(&str, &str, f64); 15] = [
            ("C", "[1.5, 1.25]", 1.5),
            ("lambda", "2.5", 2.5),
            ("gamma", "3.5", 3.5),
            ("delta", "17.5", 17.5),
            ("beta", "90.5", 90.5),
            ("rho", "1.25", 1.25),
            ("epsilon", "0.75", 0.75),
            ("u0", "0.125", 0.125),
            (
                "law",
                "\"super_twisting\"",
                Law::SuperTwisting.value() as f64,
            ),
            ("k", "2.75", 2.75),
            ("delta_c", "1.75", 1.75),
            ("phi", "0.0625", 0.0625),
            ("sta_L", "5.5", 5.5),
            ("u_min", "-4.5", -4.5),
            ("u_max", "4.25", 4.25),
        ];
        let mut text = String::from(
            "kind = \"fsmc\"\n[plant]\nA = [[2.0, 0.0], [1.0, 0.0]]\nB = [1.0, 0.0]\n[controller]\n",
        );
        for (key, value, _) in given {
            text.push_str(&format!("{key} = {value}\n"));
        }
        text.push_str("sample_period = 0.0025\n");
        let design = DesignFile::parse(&text, "keys.toml").unwrap();
        let model: FsmcModel = design.as_fsmc().unwrap().build().unwrap();
        let table = model.variables();
        let start = |name: &str| {
            let vr = table
                .by_name(name)
                .unwrap_or_else(|| panic!("no variable {name}"));
            table.get(vr).unwrap().start.unwrap()
        };
        for (key, _, value) in given {
            let name = if key == "C" { "C[1]" } else { key };
            assert_eq!(start(name), value, "{key}");
        }
        assert_eq!(start("C[2]"), 1.25);
        assert_eq!(start("sample_period"), 0.0025);
        let mut keys: Vec<&str> = given.iter().map(|(k, _, _)| *k).collect();
        keys.push("sample_period");
        assert_eq!(ControllerParameters::KEYS, keys);
        // The table's parameters: A and B (from [plant]) and the keys, nothing else.
        for (_, v) in table.iter() {
            if v.causality == Causality::Parameter {
                let base = v.name.split('[').next().unwrap();
                assert!(
                    ["A", "B"].contains(&base) || ControllerParameters::KEYS.contains(&base),
                    "{} is a parameter but no [controller] key",
                    v.name
                );
            }
        }
        // The design-only keys are keys of the section too, and no variables.
        let mut with_all = text.clone();
        for key in ControllerParameters::DESIGN_ONLY_KEYS {
            let value = if *key == "integral_state" { "1" } else { "0.5" };
            with_all.push_str(&format!("{key} = {value}\n"));
            assert!(table.by_name(key).is_none(), "{key}");
        }
        // Every key is read (a check on the values may refuse them, an unknown key may not).
        if let Err(e) = DesignFile::parse(&with_all, "keys.toml") {
            assert!(!e.reason.contains("unknown field"), "{e}");
        }
    }
}
