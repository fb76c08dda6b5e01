"""Cart-pole (inverted pendulum on a cart) with the full non-linear model, as an FMI 2.0
Co-Simulation FMU (built with pythonfmu).

A cart of mass M on a straight track, a point mass m at the end of a massless rod of length
l, pivot on the cart; theta is the rod angle from the UPRIGHT position (positive when the
mass is on the +x side); F is the horizontal force on the cart and b_c a viscous cart
friction.  With s = sin(theta), c = cos(theta), the equations of motion are

    x''     = (F - b_c x' + m l theta'^2 s - m g s c) / (M + m s^2)
    theta'' = (g s - x'' c) / l

States (outputs): x[1] = cart position x (m), x[2] = cart speed x' (m/s),
x[3] = angle theta (rad), x[4] = angular speed theta' (rad/s).
Inputs: u = force on the cart (N); d = disturbance force on the cart (N), added to u
(matched).
Parameters: M, m (kg), l (m), g (m/s^2), b_c (N s/m, default 0), start values x0[1..4],
RK4 substep bound internal_step (s).

Linearised at the upright equilibrium (x, x', theta, theta') = 0, F = 0:

    A = [[0, 1, 0, 0],
         [0, -b_c/M, -m g/M, 0],
         [0, 0, 0, 1],
         [0, b_c/(M l), (M + m) g/(M l), 0]]
    B = [0, 1/M, 0, -1/(M l)]^T

With the defaults (M = 1, m = 0.1, l = 0.5, g = 9.81, b_c = 0) the eigenvalues are 0, 0 and
+-sqrt((M + m) g/(M l)) = +-4.6454: open-loop unstable.  The FMU integrates the non-linear
model, not the linearisation.

The inputs are held constant over a communication step (zero-order hold); RK4 on equal
substeps no longer than internal_step.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class CartPole(Fmi2Slave):
    author = "fsmc project"
    description = "Cart-pole, non-linear; theta = 0 is upright; input force on the cart"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.M = 1.0
        self.m = 0.1
        self.l = 0.5
        self.g = 9.81
        self.b_c = 0.0
        self.internal_step = 1e-3
        self.x0 = [0.0, 0.0, 0.0, 0.0]
        self.x = [0.0, 0.0, 0.0, 0.0]
        self.u = 0.0
        self.d = 0.0

        out = dict(causality=Fmi2Causality.output, variability=Fmi2Variability.continuous)
        for i, text in enumerate(
            ["cart position (m)", "cart speed (m/s)", "rod angle from upright (rad)", "rod angular speed (rad/s)"]
        ):
            self.register_variable(Real(f"x[{i + 1}]", description=text, getter=lambda i=i: self.x[i], **out))
        inp = dict(causality=Fmi2Causality.input, variability=Fmi2Variability.continuous)
        self.register_variable(Real("u", description="force on the cart (N)", **inp))
        self.register_variable(Real("d", description="matched disturbance force on the cart (N), added to u", **inp))
        for name, text in [
            ("M", "cart mass (kg)"),
            ("m", "pendulum point mass (kg)"),
            ("l", "rod length (m)"),
            ("g", "gravity (m/s^2)"),
            ("b_c", "viscous cart friction (N s/m)"),
            ("internal_step", "upper bound of the RK4 substep (s)"),
        ]:
            self.register_variable(
                Real(name, description=text, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
            )
        for i in range(4):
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
        _, speed, theta, omega = x
        s, c = math.sin(theta), math.cos(theta)
        m, M, l, g = self.m, self.M, self.l, self.g
        acc = (force - self.b_c * speed + m * l * omega * omega * s - m * g * s * c) / (M + m * s * s)
        return [speed, acc, omega, (g * s - acc * c) / l]

    def do_step(self, current_time, step_size):
        substeps = max(1, math.ceil(step_size / self.internal_step - 1e-9))
        h = step_size / substeps
        force = self.u + self.d
        x = self.x
        n = 4
        for _ in range(substeps):
            k1 = self.rate(x, force)
            k2 = self.rate([x[i] + 0.5 * h * k1[i] for i in range(n)], force)
            k3 = self.rate([x[i] + 0.5 * h * k2[i] for i in range(n)], force)
            k4 = self.rate([x[i] + h * k3[i] for i in range(n)], force)
            x = [x[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(n)]
        self.x = x
        return True

    def _get_fmu_state(self):
        return {"x": list(self.x), "u": self.u, "d": self.d}

    def _set_fmu_state(self, state):
        self.x = list(state["x"])
        self.u = state["u"]
        self.d = state["d"]
