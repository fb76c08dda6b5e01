//! The horizontal-plane (sway–yaw–heading) model of the REMUS 100 AUV with the hydrodynamic
//! coefficients of T. Prestero, "Verification of a six-degree of freedom simulation model for
//! the REMUS autonomous underwater vehicle", MS thesis, MIT/WHOI, 2001 (see `docs/auv.md`).
//!
//! Surge speed `u = U` is held constant (no surge dynamics), roll, pitch, heave are zero. With
//! `x = (v, r, ψ)` and the applied rudder angle `δ`:
//!
//! ```text
//! [m − Y_v̇      m x_G − Y_ṙ] [v̇]   [Y_v|v| v|v| + Y_r|r| r|r| + Y_uv U v + (Y_ur − m) U r      + Y_uuδr U² δ + Y_ext(t)]
//! [m x_G − N_v̇  I_zz − N_ṙ ] [ṙ] = [N_v|v| v|v| + N_r|r| r|r| + N_uv U v + (N_ur − m x_G) U r + N_uuδr U² δ + N_ext(t)]
//! ψ̇ = r
//! ```
//!
//! The commanded rudder is saturated at `±rudder_limit` and followed by the applied rudder at
//! no more than `rate_limit` (rad/s). Within a communication step the applied rudder is an exact
//! ramp towards the saturated command; the state is integrated with classic RK4 on substeps.

use super::plant::{Sinusoid, SubstepBound, TooManySubsteps, count_substeps, substeps_in};
use fsmc_numbers::Readable;
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

/// Rigid-body and hydrodynamic coefficients (SI units, body axes: x forward, y starboard,
/// z down; positive rudder turns the vehicle to port, i.e. gives `r < 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    /// Mass, kg.
    pub m: f64,
    /// Yaw moment of inertia, kg·m².
    pub izz: f64,
    /// Longitudinal centre of gravity w.r.t. the origin (centre of buoyancy), m.
    pub xg: f64,
    /// Added mass, kg.
    pub y_vdot: f64,
    /// kg·m/rad
    pub y_rdot: f64,
    /// kg·m
    pub n_vdot: f64,
    /// kg·m²/rad
    pub n_rdot: f64,
    /// Cross-flow drag, kg/m.
    pub y_vv: f64,
    /// kg·m/rad²
    pub y_rr: f64,
    /// kg
    pub n_vv: f64,
    /// kg·m²/rad²
    pub n_rr: f64,
    /// Combined body lift, Munk moment and fin lift: kg/m.
    pub y_uv: f64,
    /// Combined added-mass cross term and fin lift: kg/rad.
    pub y_ur: f64,
    /// kg
    pub n_uv: f64,
    /// kg·m/rad
    pub n_ur: f64,
    /// Rudder (fin) lift, kg/(m·rad).
    pub y_uudr: f64,
    /// kg/rad
    pub n_uudr: f64,
}

impl Coefficients {
    /// Prestero (2001): mass properties and the final nonlinear maneuvering coefficients.
    /// The mass is 30.48 kg (the value of the widely used coefficient files; Prestero's table
    /// of vehicle parameters rounds it to 30.5 kg).
    pub const PRESTERO: Coefficients = Coefficients {
        m: 30.48,
        izz: 3.45,
        xg: 0.0,
        y_vdot: -35.5,
        y_rdot: 1.93,
        n_vdot: 1.93,
        n_rdot: -4.88,
        y_vv: -1310.0,
        y_rr: 0.632,
        n_vv: -3.18,
        n_rr: -94.0,
        y_uv: -28.6,
        y_ur: 5.22,
        n_uv: -24.0,
        n_ur: -2.0,
        y_uudr: 9.64,
        n_uudr: -6.15,
    };

    /// The mass matrix including added mass, for `(v̇, ṙ)`.
    pub fn mass_matrix(&self) -> Matrix2<f64> {
        Matrix2::new(
            self.m - self.y_vdot,
            self.m * self.xg - self.y_rdot,
            self.m * self.xg - self.n_vdot,
            self.izz - self.n_rdot,
        )
    }
}

/// A force or moment `constant + amplitude sin(frequency t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load {
    pub constant: f64,
    pub sinusoid: Sinusoid,
}

impl Load {
    pub const ZERO: Load = Load {
        constant: 0.0,
        sinusoid: Sinusoid::ZERO,
    };
    pub fn at(&self, t: f64) -> f64 {
        self.constant + self.sinusoid.at(t)
    }
}

/// Everything that defines a run of the steering plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteeringParameters {
    pub coefficients: Coefficients,
    /// Surge speed `U`, m/s (held constant).
    pub surge_speed: f64,
    /// Initial `(v, r, ψ)`.
    pub x0: [f64; 3],
    /// Rudder saturation, rad (applied rudder within `±rudder_limit`).
    pub rudder_limit: f64,
    /// Rudder rate limit, rad/s.
    pub rate_limit: f64,
    /// External sway force, N.
    pub sway_force: Load,
    /// External yaw moment, N·m.
    pub yaw_moment: Load,
    /// Upper bound for one RK4 substep, s.
    pub internal_step: f64,
}

impl SteeringParameters {
    /// REMUS at 1.5 m/s, ±30° rudder, 40°/s rudder rate, no disturbance, 1 ms substeps.
    pub const DEFAULT: SteeringParameters = SteeringParameters {
        coefficients: Coefficients::PRESTERO,
        surge_speed: 1.5,
        x0: [0.0; 3],
        rudder_limit: 30.0 * std::f64::consts::PI / 180.0,
        rate_limit: 40.0 * std::f64::consts::PI / 180.0,
        sway_force: Load::ZERO,
        yaw_moment: Load::ZERO,
        internal_step: 1e-3,
    };

    /// Checks that every number is usable; the error names the parameter.
    pub fn check(&self) -> Result<(), String> {
        let finite = |name: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(format!("{name} = {v} is not a finite number"))
            }
        };
        let positive = |name: &str, v: f64| {
            finite(name, v)?;
            if v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {v} must be positive"))
            }
        };
        finite("U", self.surge_speed)?;
        for (name, v) in ["v0", "r0", "psi0"].iter().zip(self.x0) {
            finite(name, v)?;
        }
        positive("rudder_limit", self.rudder_limit)?;
        positive("rate_limit", self.rate_limit)?;
        positive("internal_step", self.internal_step)?;
        for (prefix, load) in [("Y_ext", self.sway_force), ("N_ext", self.yaw_moment)] {
            finite(prefix, load.constant)?;
            finite(&format!("{prefix}_amplitude"), load.sinusoid.amplitude)?;
            finite(&format!("{prefix}_frequency"), load.sinusoid.frequency)?;
            finite(&format!("{prefix}_phase"), load.sinusoid.phase)?;
        }
        let c = self.coefficients;
        for (name, v) in [
            ("m", c.m),
            ("Izz", c.izz),
            ("xG", c.xg),
            ("Y_vdot", c.y_vdot),
            ("Y_rdot", c.y_rdot),
            ("N_vdot", c.n_vdot),
            ("N_rdot", c.n_rdot),
            ("Y_vv", c.y_vv),
            ("Y_rr", c.y_rr),
            ("N_vv", c.n_vv),
            ("N_rr", c.n_rr),
            ("Y_uv", c.y_uv),
            ("Y_ur", c.y_ur),
            ("N_uv", c.n_uv),
            ("N_ur", c.n_ur),
            ("Y_uudr", c.y_uudr),
            ("N_uudr", c.n_uudr),
        ] {
            finite(name, v)?;
        }
        let det = c.mass_matrix().determinant();
        if !(det.is_finite() && det > 0.0) {
            return Err(format!("the mass matrix is singular (det = {det})"));
        }
        Ok(())
    }

    /// The linearisation at straight-line motion `v = r = 0`, `δ = 0` at surge speed `U`:
    /// `ẋ = A x + B δ` with `x = (v, r, ψ)`.
    pub fn linearisation(&self) -> (Matrix3<f64>, Vector3<f64>) {
        let c = &self.coefficients;
        let u = self.surge_speed;
        let minv = c
            .mass_matrix()
            .try_inverse()
            .expect("a checked mass matrix is invertible");
        let damping = minv
            * Matrix2::new(
                c.y_uv * u,
                (c.y_ur - c.m) * u,
                c.n_uv * u,
                (c.n_ur - c.m * c.xg) * u,
            );
        let fin = minv * Vector2::new(c.y_uudr * u * u, c.n_uudr * u * u);
        let a = Matrix3::new(
            damping[(0, 0)],
            damping[(0, 1)],
            0.0,
            damping[(1, 0)],
            damping[(1, 1)],
            0.0,
            0.0,
            1.0,
            0.0,
        );
        (a, Vector3::new(fin[0], fin[1], 0.0))
    }

    /// The Jacobian `∂f/∂x` of the nonlinear model at any `x` (the cross-flow terms give
    /// `∂(v|v|)/∂v = 2|v|`), and `∂f/∂δ`.
    pub fn jacobian(&self, x: [f64; 3]) -> (Matrix3<f64>, Vector3<f64>) {
        let (mut a, b) = self.linearisation();
        let c = &self.coefficients;
        let minv = c
            .mass_matrix()
            .try_inverse()
            .expect("a checked mass matrix is invertible");
        let extra = minv
            * Matrix2::new(
                2.0 * c.y_vv * x[0].abs(),
                2.0 * c.y_rr * x[1].abs(),
                2.0 * c.n_vv * x[0].abs(),
                2.0 * c.n_rr * x[1].abs(),
            );
        for i in 0..2 {
            for j in 0..2 {
                a[(i, j)] += extra[(i, j)];
            }
        }
        (a, b)
    }
}

/// The nonlinear steering plant with its state: `(v, r, ψ)` and the applied rudder.
#[derive(Clone, Debug)]
pub struct SteeringPlant {
    p: SteeringParameters,
    minv: Matrix2<f64>,
    x: [f64; 3],
    rudder: f64,
}

impl SteeringPlant {
    pub fn new(p: SteeringParameters) -> Result<SteeringPlant, String> {
        p.check()?;
        let minv = p
            .coefficients
            .mass_matrix()
            .try_inverse()
            .ok_or("the mass matrix is singular")?;
        Ok(SteeringPlant {
            p,
            minv,
            x: p.x0,
            rudder: 0.0,
        })
    }

    pub fn parameters(&self) -> &SteeringParameters {
        &self.p
    }

    /// `(v, r, ψ)`
    pub fn state(&self) -> [f64; 3] {
        self.x
    }

    /// The rudder angle acting on the vehicle now, rad.
    pub fn rudder(&self) -> f64 {
        self.rudder
    }

    /// `(v, r, ψ, δ)` for snapshots.
    pub fn snapshot(&self) -> [f64; 4] {
        [self.x[0], self.x[1], self.x[2], self.rudder]
    }

    /// Restores a snapshot, or refuses one the plant cannot be in (a non-finite number, the
    /// rudder beyond its limit) and changes nothing.
    pub fn restore(&mut self, s: [f64; 4]) -> Result<(), String> {
        if !s.iter().all(|v| v.is_finite()) || s[3].abs() > self.p.rudder_limit {
            return Err(format!(
                "REMUS state (v, r, psi, rudder) = ({}, {}, {}, {}) is not finite or has the rudder beyond rudder_limit = {}",
                Readable(s[0]),
                Readable(s[1]),
                Readable(s[2]),
                Readable(s[3]),
                Readable(self.p.rudder_limit)
            ));
        }
        self.x = [s[0], s[1], s[2]];
        self.rudder = s[3];
        Ok(())
    }

    pub fn reset(&mut self) {
        self.x = self.p.x0;
        self.rudder = 0.0;
    }

    /// `ẋ = f(x, δ, t)` of the nonlinear model.
    pub fn rate(&self, t: f64, x: [f64; 3], rudder: f64) -> [f64; 3] {
        let c = &self.p.coefficients;
        let u = self.p.surge_speed;
        let [v, r, _] = x;
        let y = c.y_vv * v * v.abs()
            + c.y_rr * r * r.abs()
            + c.y_uv * u * v
            + (c.y_ur - c.m) * u * r
            + c.y_uudr * u * u * rudder
            + self.p.sway_force.at(t);
        let n = c.n_vv * v * v.abs()
            + c.n_rr * r * r.abs()
            + c.n_uv * u * v
            + (c.n_ur - c.m * c.xg) * u * r
            + c.n_uudr * u * u * rudder
            + self.p.yaw_moment.at(t);
        let acc = self.minv * Vector2::new(y, n);
        [acc[0], acc[1], r]
    }

    /// The longest RK4 substep: at most `internal_step`, and short against the disturbance
    /// periods.
    pub fn substep_length(&self) -> f64 {
        self.substep_bound().0
    }

    /// [`Self::substep_length`] and what sets it.
    fn substep_bound(&self) -> (f64, SubstepBound) {
        let mut bound = (self.p.internal_step, SubstepBound::InternalStep);
        for load in [self.p.sway_force, self.p.yaw_moment] {
            let s = load.sinusoid;
            if s.amplitude != 0.0 && s.frequency != 0.0 && 0.1 / s.frequency.abs() < bound.0 {
                bound = (0.1 / s.frequency.abs(), SubstepBound::Disturbance);
            }
        }
        bound
    }

    /// Floating-point operations of one RK4 substep (an estimate: four evaluations of the
    /// model, about 40 operations and two sines each, and the sums).
    pub const SUBSTEP_FLOPS: f64 = 400.0;

    /// Advances from `t` to `t + h` with the commanded rudder `command` held over the step.
    /// The step is split where the rate-limited rudder reaches the (saturated) command, so that
    /// the input is smooth on each RK4 substep.
    /// A step that would take more than [`super::plant::WORK_BUDGET`] operations is refused
    /// and changes nothing.
    pub fn advance(&mut self, t: f64, h: f64, command: f64) -> Result<(), TooManySubsteps> {
        // The two parts of a split step take at most one substep more than the whole.
        let (substep, bound) = self.substep_bound();
        count_substeps(h, substep, bound, Self::SUBSTEP_FLOPS, 2)?;
        let lim = self.p.rudder_limit;
        let target = command.clamp(-lim, lim);
        let rate = self.p.rate_limit;
        let reach = (target - self.rudder).abs() / rate;
        if reach > 0.0 && reach < h {
            self.integrate(t, reach, target, substep);
            self.rudder = target;
            self.integrate(t + reach, h - reach, target, substep);
        } else {
            self.integrate(t, h, target, substep);
        }
        Ok(())
    }

    /// RK4 over `[t, t + h]` with the rudder ramping from its value towards `target`.
    fn integrate(&mut self, t: f64, h: f64, target: f64, substep: f64) {
        // A part of a step `advance` checked whole.
        let m = substeps_in(h, substep);
        let dt = h / m as f64;
        let rate = self.p.rate_limit;
        for k in 0..m {
            let t0 = t + k as f64 * dt;
            let start = self.rudder;
            // The applied rudder moves towards the target at the rate limit, exactly.
            let ramp = |tau: f64| start + (target - start).clamp(-rate * tau, rate * tau);
            let x = self.x;
            let add = |x: [f64; 3], k: [f64; 3], s: f64| {
                [x[0] + s * k[0], x[1] + s * k[1], x[2] + s * k[2]]
            };
            let k1 = self.rate(t0, x, ramp(0.0));
            let k2 = self.rate(t0 + 0.5 * dt, add(x, k1, 0.5 * dt), ramp(0.5 * dt));
            let k3 = self.rate(t0 + 0.5 * dt, add(x, k2, 0.5 * dt), ramp(0.5 * dt));
            let k4 = self.rate(t0 + dt, add(x, k3, dt), ramp(dt));
            for i in 0..3 {
                self.x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            self.rudder = ramp(dt);
        }
    }
}
