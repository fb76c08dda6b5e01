"""Two tanks that the input cannot both reach: an uncontrollable plant.

    x1' = -a1 x1 + u        (tank 1, filled by the pump u)
    x2' = -a2 x2            (tank 2, draining on its own; not connected to the pump)

Outputs: x[1], x[2] (levels, m).  Input: u (m/s).  Parameters: a1 = 1, a2 = 0.5 (1/s),
start values x0[1], x0[2], internal_step.  The pair (A, B) = ([[-a1, 0], [0, -a2]], [1, 0])
is not controllable: no surface can steer x[2], and through FMI the input never moves
x[2], so the identification regressor is rank-deficient.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class TwoTanks(Fmi2Slave):
    author = "fsmc project"
    description = "Two tanks, the second not reachable from the input (uncontrollable)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.a1, self.a2 = 1.0, 0.5
        self.internal_step = 1e-3
        self.x0 = [0.0, 0.0]
        self.x = [0.0, 0.0]
        self.u = 0.0
        for i in range(2):
            self.register_variable(Real(f"x[{i + 1}]", description=f"level of tank {i + 1} (m)",
                                        causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                        getter=lambda i=i: self.x[i]))
        self.register_variable(Real("u", description="pump inflow into tank 1 (m/s)",
                                    causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        for name in ["a1", "a2", "internal_step"]:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        for i in range(2):
            self.register_variable(Real(f"x0[{i + 1}]", causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, getter=lambda i=i: self.x0[i],
                                        setter=lambda v, i=i: self.x0.__setitem__(i, v)))

    def exit_initialization_mode(self):
        self.x = list(self.x0)

    def do_step(self, current_time, step_size):
        # Exact solution of the two decoupled first-order systems with u held.
        e1, e2 = math.exp(-self.a1 * step_size), math.exp(-self.a2 * step_size)
        self.x = [self.x[0] * e1 + (1 - e1) * self.u / self.a1, self.x[1] * e2]
        return True

    def _get_fmu_state(self):
        return {"x": list(self.x), "u": self.u}

    def _set_fmu_state(self, st):
        self.x = list(st["x"])
        self.u = st["u"]
