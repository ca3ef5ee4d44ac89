"""An exponential decay integrated by scipy, x' = -rate * x, with erf(t) from scipy.special.

Built into an FMU by pythonfmu in tests/master_python_scipy.rs. Its point is what it imports:
numpy and scipy load extension modules that crash when an embedded interpreter is finalized
(Py_FinalizeEx), which pythonfmu's binary does when the library is unloaded, at the latest at
process exit, if it initialized the interpreter itself. The master must end such a run
cleanly. The values are checkable: x(t) = x0 * exp(-rate * t) to the solver's tolerance, and
erf_t = erf(t).
"""

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from scipy.integrate import solve_ivp
from scipy.special import erf


class ScipyDecay(Fmi2Slave):
    author = "URIS co-simulation project"
    description = "x' = -rate * x by scipy.integrate.solve_ivp, erf_t = scipy.special.erf(t)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.rate = 0.5
        self.x0 = 1.0
        self.x = 0.0
        self.erf_t = 0.0
        self.start_time = 0.0
        for name in ("rate", "x0"):
            self.register_variable(
                Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
            )
        self.register_variable(Real("x", causality=Fmi2Causality.output))
        self.register_variable(Real("erf_t", causality=Fmi2Causality.output))

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.start_time = start_time

    def exit_initialization_mode(self):
        self.x = self.x0
        self.erf_t = float(erf(self.start_time))

    def do_step(self, current_time, step_size):
        t1 = current_time + step_size
        sol = solve_ivp(
            lambda t, x: -self.rate * x,
            (current_time, t1),
            np.array([self.x]),
            method="DOP853",
            rtol=1e-12,
            atol=1e-14,
        )
        if not sol.success:
            return False
        self.x = float(sol.y[0, -1])
        self.erf_t = float(erf(t1))
        return True
