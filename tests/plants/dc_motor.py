"""DC motor with armature inductance (position, speed, current) as an FMI 2.0 Co-Simulation
FMU (built with pythonfmu).

    theta' = omega
    J omega' = K i - b omega - tau_load
    L i'     = (u + d) - R i - K omega

States (outputs): x[1] = shaft angle theta (rad), x[2] = speed omega (rad/s),
x[3] = armature current i (A).
Inputs: u = armature voltage (V); d = voltage disturbance (V), added to u (matched);
tau_load = load torque on the shaft (N m), which is *not* matched (it enters the speed
equation, u enters the current equation).
Parameters: J (kg m^2), b (N m s), K (N m/A = V s), R (Ohm), L (H), the start values
x0[1..3], and the RK4 substep bound internal_step (s).

The defaults are the widely used teaching motor (J = 0.01, b = 0.1, K = 0.01, R = 1,
L = 0.5).  The plant is linear:

    A = [[0, 1, 0], [0, -b/J, K/J], [0, -K/L, -R/L]],   B = [0, 0, 1/L]^T

with eigenvalues 0, -2.0025 and -9.9975 at the defaults (the characteristic polynomial
of the speed loop is s^2 + (b/J + R/L) s + (b R + K^2)/(J L)).

The inputs are held constant over a communication step (zero-order hold); RK4 on equal
substeps no longer than internal_step.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class DcMotor(Fmi2Slave):
    author = "fsmc project"
    description = "DC motor with inductance: states angle, speed, current; input armature voltage"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.J = 0.01
        self.b = 0.1
        self.K = 0.01
        self.R = 1.0
        self.L = 0.5
        self.internal_step = 1e-3
        self.x0 = [0.0, 0.0, 0.0]
        self.x = [0.0, 0.0, 0.0]
        self.u = 0.0
        self.d = 0.0
        self.tau_load = 0.0

        out = dict(causality=Fmi2Causality.output, variability=Fmi2Variability.continuous)
        for i, text in enumerate(["shaft angle (rad)", "shaft speed (rad/s)", "armature current (A)"]):
            self.register_variable(Real(f"x[{i + 1}]", description=text, getter=lambda i=i: self.x[i], **out))
        inp = dict(causality=Fmi2Causality.input, variability=Fmi2Variability.continuous)
        self.register_variable(Real("u", description="armature voltage (V)", **inp))
        self.register_variable(Real("d", description="matched disturbance voltage (V), added to u", **inp))
        self.register_variable(
            Real("tau_load", description="load torque on the shaft (N m); not matched to u", **inp)
        )
        for name, text in [
            ("J", "rotor inertia (kg m^2)"),
            ("b", "viscous friction (N m s)"),
            ("K", "torque constant = back-EMF constant (N m/A)"),
            ("R", "armature resistance (Ohm)"),
            ("L", "armature inductance (H)"),
            ("internal_step", "upper bound of the RK4 substep (s)"),
        ]:
            self.register_variable(
                Real(name, description=text, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
            )
        for i in range(3):
            self.register_variable(
                Real(
                    f"x0[{i + 1}]",
                    description=f"start value of x[{i + 1}]",
                    causality=Fmi2Causality.parameter,
                    variability=Fmi2Variability.fixed,
                    getter=lambda i=i: self.x0[i],
                    setter=lambda v, i=i: self.x0.__setitem__(i, v),
                )
            )

    def exit_initialization_mode(self):
        self.x = list(self.x0)

    def rate(self, x, voltage):
        _, omega, current = x
        return [
            omega,
            (self.K * current - self.b * omega - self.tau_load) / self.J,
            (voltage - self.R * current - self.K * omega) / self.L,
        ]

    def do_step(self, current_time, step_size):
        substeps = max(1, math.ceil(step_size / self.internal_step - 1e-9))
        h = step_size / substeps
        voltage = self.u + self.d
        x = self.x
        n = 3
        for _ in range(substeps):
            k1 = self.rate(x, voltage)
            k2 = self.rate([x[i] + 0.5 * h * k1[i] for i in range(n)], voltage)
            k3 = self.rate([x[i] + 0.5 * h * k2[i] for i in range(n)], voltage)
            k4 = self.rate([x[i] + h * k3[i] for i in range(n)], voltage)
            x = [x[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(n)]
        self.x = x
        return True

    def _get_fmu_state(self):
        return {"x": list(self.x), "u": self.u, "d": self.d, "tau_load": self.tau_load}

    def _set_fmu_state(self, state):
        self.x = list(state["x"])
        self.u = state["u"]
        self.d = state["d"]
        self.tau_load = state["tau_load"]
