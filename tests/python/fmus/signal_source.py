"""A deterministic signal source: y(t) = offset + amplitude * sin(omega * t).

Built into an FMU by pythonfmu in the interoperability tests. The output at a communication
point depends only on that time and the parameters, so any master that steps it to the same
points sees the same values.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class SignalSource(Fmi2Slave):
    author = "URIS co-simulation project"
    description = "y = offset + amplitude * sin(omega * t)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.amplitude = 1.0
        self.omega = 0.5
        self.offset = 0.25
        self.y = 0.0
        self.start_time = 0.0
        for name in ("amplitude", "omega", "offset"):
            self.register_variable(
                Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
            )
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def _signal(self, t):
        return self.offset + self.amplitude * math.sin(self.omega * t)

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.start_time = start_time

    def exit_initialization_mode(self):
        self.y = self._signal(self.start_time)

    def do_step(self, current_time, step_size):
        self.y = self._signal(current_time + step_size)
        return True
