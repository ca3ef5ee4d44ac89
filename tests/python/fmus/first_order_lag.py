"""A first-order lag, T x' = u - x, y = x, integrated exactly for an input held over the step.

Built into an FMU by pythonfmu in the interoperability tests. With u held constant over
[t, t + h] the update x(t + h) = u + (x(t) - u) * exp(-h / T) is exact, so the result depends
only on which input value a master hands it at each communication point: that is what the
tests compare between masters (Gauss-Seidel hands it the source's value at t + h, Jacobi the
value at t).
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class FirstOrderLag(Fmi2Slave):
    author = "URIS co-simulation project"
    description = "T dx/dt = u - x, y = x (exact zero-order-hold update)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time_constant = 2.0
        self.x0 = 0.0
        self.u = 0.0
        self.y = 0.0
        self.register_variable(
            Real("time_constant", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
        )
        self.register_variable(
            Real("x0", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
        )
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def exit_initialization_mode(self):
        self.y = self.x0

    def do_step(self, current_time, step_size):
        decay = math.exp(-step_size / self.time_constant)
        self.y = self.u + (self.y - self.u) * decay
        return True
