"""Mass-spring-damper plant as an FMI 2.0 Co-Simulation FMU (built with pythonfmu).

    m x'' = -k x - c x' - k3 x^3 - F_c sgn(x') + u + d

States (outputs): x[1] = position x (m), x[2] = velocity x' (m/s).
Inputs: u = actuator force (N); d = disturbance force (N), added to u (a *matched*
disturbance: it enters where u does).
Parameters: m (kg), k (N/m), c (N s/m), k3 (N/m^3, hardening spring, default 0),
coulomb = F_c (N, dry friction, default 0), the start values x0[1], x0[2], and the RK4
substep bound internal_step (s).

With k3 = coulomb = 0 the plant is linear:

    A = [[0, 1], [-k/m, -c/m]],   B = [0, 1/m]^T

and with the defaults (m = 1, k = 4, c = 0.4) its eigenvalues are -0.2 +- 1.98997i
(natural frequency 2 rad/s, damping ratio 0.1).  coulomb > 0 makes the small-signal
response non-linear at every amplitude (stick-slip): a plant that a linearisation through
FMI must refuse.

The input is held constant over a communication step (zero-order hold) and the state is
integrated with classic RK4 on equal substeps no longer than internal_step.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class MassSpringDamper(Fmi2Slave):
    author = "fsmc project"
    description = "Mass-spring-damper m x'' = -k x - c x' - k3 x^3 - F_c sgn(x') + u + d"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.m = 1.0
        self.k = 4.0
        self.c = 0.4
        self.k3 = 0.0
        self.coulomb = 0.0
        self.internal_step = 1e-3
        self.x0 = [0.0, 0.0]
        self.x = [0.0, 0.0]
        self.u = 0.0
        self.d = 0.0

        out = dict(causality=Fmi2Causality.output, variability=Fmi2Variability.continuous)
        self.register_variable(Real("x[1]", description="position (m)", getter=lambda: self.x[0], **out))
        self.register_variable(Real("x[2]", description="velocity (m/s)", getter=lambda: self.x[1], **out))
        inp = dict(causality=Fmi2Causality.input, variability=Fmi2Variability.continuous)
        self.register_variable(Real("u", description="actuator force (N)", **inp))
        self.register_variable(Real("d", description="matched disturbance force (N), added to u", **inp))
        for name, text in [
            ("m", "mass (kg)"),
            ("k", "spring stiffness (N/m)"),
            ("c", "viscous damping (N s/m)"),
            ("k3", "cubic (hardening) spring coefficient (N/m^3)"),
            ("coulomb", "dry (Coulomb) friction force (N); > 0 makes the plant non-linear at any amplitude"),
            ("internal_step", "upper bound of the RK4 substep (s)"),
        ]:
            self.register_variable(
                Real(name, description=text, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
            )
        for i in range(2):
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

    def rate(self, x, force):
        pos, vel = x
        friction = self.coulomb * (1.0 if vel > 0 else -1.0 if vel < 0 else 0.0)
        acc = (-self.k * pos - self.c * vel - self.k3 * pos**3 - friction + force) / self.m
        return [vel, acc]

    def do_step(self, current_time, step_size):
        substeps = max(1, math.ceil(step_size / self.internal_step - 1e-9))
        h = step_size / substeps
        force = self.u + self.d
        x = self.x
        for _ in range(substeps):
            k1 = self.rate(x, force)
            k2 = self.rate([x[i] + 0.5 * h * k1[i] for i in range(2)], force)
            k3 = self.rate([x[i] + 0.5 * h * k2[i] for i in range(2)], force)
            k4 = self.rate([x[i] + h * k3[i] for i in range(2)], force)
            x = [x[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(2)]
        self.x = x
        return True

    # The FMU state must hold the integrator state, which is not a settable variable.
    def _get_fmu_state(self):
        return {"x": list(self.x), "u": self.u, "d": self.d}

    def _set_fmu_state(self, state):
        self.x = list(state["x"])
        self.u = state["u"]
        self.d = state["d"]
