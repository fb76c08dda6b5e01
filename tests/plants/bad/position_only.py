"""A mass-spring-damper that exposes only its position (output y), not its velocity:
an FMU without the full state as outputs, which a linearisation for a state-feedback
design must refuse.

    m y'' = -k y - c y' + u,   m = 1, k = 4, c = 0.4

Output: y = position (m).  Input: u = force (N).  Parameters: m, k, c, internal_step.
RK4 on substeps no longer than internal_step, input held over the step.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class PositionOnly(Fmi2Slave):
    author = "fsmc project"
    description = "Mass-spring-damper with the position as its only output"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.m, self.k, self.c = 1.0, 4.0, 0.4
        self.internal_step = 1e-3
        self.state = [0.0, 0.0]
        self.u = 0.0
        self.register_variable(
            Real("y", description="position (m)", causality=Fmi2Causality.output,
                 variability=Fmi2Variability.continuous, getter=lambda: self.state[0])
        )
        self.register_variable(Real("u", description="force (N)", causality=Fmi2Causality.input,
                                    variability=Fmi2Variability.continuous))
        for name in ["m", "k", "c", "internal_step"]:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))

    def rate(self, s):
        return [s[1], (-self.k * s[0] - self.c * s[1] + self.u) / self.m]

    def do_step(self, current_time, step_size):
        substeps = max(1, math.ceil(step_size / self.internal_step - 1e-9))
        h = step_size / substeps
        s = self.state
        for _ in range(substeps):
            k1 = self.rate(s)
            k2 = self.rate([s[i] + 0.5 * h * k1[i] for i in range(2)])
            k3 = self.rate([s[i] + 0.5 * h * k2[i] for i in range(2)])
            k4 = self.rate([s[i] + h * k3[i] for i in range(2)])
            s = [s[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(2)]
        self.state = s
        return True

    def _get_fmu_state(self):
        return {"state": list(self.state), "u": self.u}

    def _set_fmu_state(self, st):
        self.state = list(st["state"])
        self.u = st["u"]
