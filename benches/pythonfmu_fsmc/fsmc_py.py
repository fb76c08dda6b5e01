"""The FSMC of docs/maths.md for the paper's example, written as a Python user would with
pythonfmu: the peer of our FSMC.fmu in benchmark (5b) of docs/performance.md.

Build: ``pythonfmu build -f fsmc_py.py -d <dir>`` (benches/fmpy_loop.py does it). Same design
as fmu/FSMC.toml: A = [[2,0],[1,0]], B = [1,0], C = [1,1], lambda 2, gamma 2, delta 16.08,
beta 100, rho 1.2, epsilon 0.5, u0 0. Plain floats (numpy on 2-vectors is slower).

Difference to FSMC.fmu: outputs are updated in do_step (pythonfmu has no output
calculation on fmi2GetReal), so omega, sigma_hat and d_hat lag one step; u, the output the
plant uses, is the integrator state exactly as in FSMC.fmu, so the closed loop is the same.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


def sgn(v):
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


class FSMCpy(Fmi2Slave):
    author = "fsmc project"
    description = "FSMC for the paper's 2-state example (pythonfmu peer, benchmark only)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # Design: A, B, C and gains of fmu/FSMC.toml, precomputed rows as in crates/control/src/fsmc.rs.
        a = [[2.0, 0.0], [1.0, 0.0]]
        b = [1.0, 0.0]
        c = [1.0, 1.0]
        self.lam, self.gamma, self.delta = 2.0, 2.0, 16.08
        self.beta, self.rho, self.epsilon = 100.0, 1.2, 0.5
        ca = [sum(c[i] * a[i][j] for i in range(2)) for j in range(2)]
        caa = [sum(ca[i] * a[i][j] for i in range(2)) for j in range(2)]
        self.c = c
        self.ca = ca
        self.surface = [ca[j] + self.lam * c[j] for j in range(2)]
        self.surface_rate = [caa[j] + self.lam * ca[j] for j in range(2)]
        self.cb = sum(c[i] * b[i] for i in range(2))
        self.surface_rate_u = sum(ca[i] * b[i] for i in range(2)) + self.lam * self.cb
        self.x = [0.0, 0.0]
        self.z_hat = 0.0
        self.started = False
        self.u = 0.0
        self.omega = 0.0
        self.sigma_hat = 0.0
        self.d_hat = 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.output))
        self.register_variable(Real("omega", causality=Fmi2Causality.output))
        self.register_variable(Real("sigma_hat", causality=Fmi2Causality.output))
        self.register_variable(Real("d_hat", causality=Fmi2Causality.output))
        for i in range(2):
            self.register_variable(
                Real(
                    f"x[{i + 1}]",
                    causality=Fmi2Causality.input,
                    getter=lambda i=i: self.x[i],
                    setter=lambda v, i=i: self.x.__setitem__(i, v),
                )
            )

    def do_step(self, current_time, step_size):
        x1, x2 = self.x
        c, ca, s, sr = self.c, self.ca, self.surface, self.surface_rate
        cb, u = self.cb, self.u
        z = c[0] * x1 + c[1] * x2
        if not self.started:
            self.z_hat = z
            self.started = True
        e = z - self.z_hat
        v = sgn(cb) * self.rho * e / (abs(e) + self.epsilon)
        d_hat = self.beta * e / cb + v
        sigma_hat = s[0] * x1 + s[1] * x2 + cb * (u + d_hat)
        omega = (
            -(sr[0] * x1 + sr[1] * x2)
            - self.surface_rate_u * u
            - self.gamma * sigma_hat
            - self.delta * sgn(sigma_hat)
        ) / cb
        z_hat_rate = ca[0] * x1 + ca[1] * x2 + self.beta * e + cb * (u + v)
        self.u = u + step_size * omega
        self.z_hat = self.z_hat + step_size * z_hat_rate
        self.omega, self.sigma_hat, self.d_hat = omega, sigma_hat, d_hat
        return True
