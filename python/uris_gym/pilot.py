"""The hand-coded target-following pilot of `examples/pilot_baseline.rs` ("pilot + recovery"),
as a policy of the continuous environment.

While the target is visible (camera at body-frame X, Y, Z)::

    r = clamp(K_R · atan2(Y, X), −1, 1)     K_R = 2 /rad
    u = clamp(K_U · (X − 4), −1, 1)         K_U = 0.5 /m
    w = clamp(K_W · Z, −1, 1)               K_W = 0.5 /m

and while it is not, the controller's target recovery with its default configuration: spin
(yaw rate 1) towards the side where the target was last seen, heave (0.5) towards its last seen
depth for ⌈|Z| / (0.5 · 0.4 m)⌉ steps, and after a whole turn without a sighting (13 steps) also
advance (u = 0.5), reversing the spin after every turn. As in the controller's hybrid node, the
horizontal response (u, r) is scaled to unit Euclidean norm when its norm exceeds 1. No obstacle
avoidance.
"""

from __future__ import annotations

import math

import numpy as np

K_R, K_U, K_W = 2.0, 0.5, 0.5
RECOVERY_R, RECOVERY_W, RECOVERY_W_DISTANCE, RECOVERY_R_ANGLE, RECOVERY_U = 1.0, 0.5, 0.4, 0.5, 0.5


def _clamp(v: float) -> float:
    return min(max(v, -1.0), 1.0)


def _sign(v: float) -> float:
    return math.copysign(1.0, v)


class Pilot:
    """Call with an observation, get the action; `reset()` between episodes."""

    def __init__(self) -> None:
        self.turn = math.ceil(2.0 * math.pi / (RECOVERY_R * RECOVERY_R_ANGLE))
        self.reset()

    def reset(self) -> None:
        self.last_side = 1.0
        self.last_vertical = 0.0
        self.heave_left = 0
        self.heaving = False
        self.lost_for = 0

    def _heave_iterations(self, z: float) -> int:
        return math.ceil(abs(z) / (RECOVERY_W * RECOVERY_W_DISTANCE))

    def __call__(self, obs) -> np.ndarray:
        visible = obs[7] > 0.5
        x, y, z = float(obs[8]), float(obs[9]), float(obs[10])
        # recovery's memory (Recovery::observe)
        if visible:
            if y != 0.0:
                self.last_side = _sign(y)
            if z != 0.0:
                self.last_vertical = _sign(z)
            self.heave_left = self._heave_iterations(z)
            self.heaving = False
            self.lost_for = 0
        else:
            self.heaving = self.heave_left > 0
            self.heave_left = max(self.heave_left - 1, 0)
            self.lost_for += 1
        if visible:
            u, r, w = _clamp(K_U * (x - 4.0)), _clamp(K_R * math.atan2(y, x)), _clamp(K_W * z)
        else:
            if self.turn > 0 and self.lost_for > self.turn:
                k = (self.lost_for - 1) // self.turn
                side = -self.last_side if k % 2 == 1 else self.last_side
                u, r = RECOVERY_U, RECOVERY_R * side
            else:
                u, r = 0.0, RECOVERY_R * self.last_side
            w = RECOVERY_W * self.last_vertical if self.heaving else 0.0
        n = math.hypot(u, r)
        if n > 1.0:
            u, r = u / n, r / n
        return np.array([u, w, r])
