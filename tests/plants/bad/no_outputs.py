"""A plant FMU without outputs (it computes a state but exposes none): the design tool must
refuse it before any simulation.  Input u; parameter k."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class NoOutputs(Fmi2Slave):
    author = "fsmc project"
    description = "A plant without outputs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 1.0
        self.u = 0.0
        self.hidden = 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        self.hidden += step_size * (self.u - self.k * self.hidden)
        return True
