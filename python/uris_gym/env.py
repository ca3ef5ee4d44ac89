"""`URISEnv`: the URIS vehicle FMU as a Gymnasium environment (see the package docstring)."""

from __future__ import annotations

import math
import os
from typing import Any, Callable, Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import interface, paper
from .fmu import GROUND_TRUTH, VehicleFMU

#: The default reward weights: the four critics summed, collisions not penalized.
DEFAULT_WEIGHTS = {"oa_h": 1.0, "oa_v": 1.0, "tf_h": 1.0, "tf_v": 1.0, "collision": 0.0}
#: Largest FMU seed (the FMU's `seed` is a 32-bit Integer).
MAX_FMU_SEED = 2**31 - 1


def __getattr__(name: str):
    # `OBSERVATION`, the names of the observation's entries in order (the 7 sonars, the
    # visibility flag, the camera's X, Y, Z), read from the system description or the default
    # vehicle FMU when first asked for (an environment's own are `URISEnv.observation_names`).
    if name == "OBSERVATION":
        return interface.default().observation
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _bound(var, attribute: str, derived: float) -> float:
    """A declared min/max of the modelDescription when there is one, else `derived`."""
    declared = getattr(var, attribute, None)
    return float(declared) if declared not in (None, "") else derived


class URISEnv(gym.Env):
    """The URIS AUV in its pool, following a moving target, one step per communication step.

    Args:
        action_type: ``"continuous"`` — ``Box([-1, 1]^3)`` of normalized (u, w, r) set-points —
            or ``"discrete"`` — ``MultiDiscrete([n_h, n_v])``, the paper's action sets.
        action_set: for ``"discrete"``: ``"target_following"`` (5 u × 9 r horizontal, 11 w
            vertical: ``MultiDiscrete([45, 11])``) or ``"obstacle_avoidance"`` (5 u × 5 r, 7 w:
            ``MultiDiscrete([25, 7])``). The horizontal index is ``i_u · n_r + i_r``.
        reward_weights: weights of the critics ``oa_h``, ``oa_v``, ``tf_h``, ``tf_v`` and of
            ``collision`` (per new collision, a penalty: the reward gets ``− w · n``); missing
            keys keep the defaults (1, 1, 1, 1, 0).
        step_size: communication step (s), one paper iteration by default.
        scenario: scenario JSON file or dict (None: the FMU's ``resources/scenario.json``).
        parameters: any other FMU parameters by name (``mass``, ``u_max``, ``sonar_noise_sd``,
            ``internal_step``, …; not ``seed``, which ``reset`` sets).
        terminate_on_target_lost: end the episode (terminated) when the target is not in view.
        terminate_on_collision: end the episode (terminated) at a new collision.
        fmu_path: the ``uris_vehicle.fmu`` archive (default: see ``uris_gym.fmu.find_fmu``).
        render_mode: ``"rgb_array"`` or None.
        render_scale: pixels per metre of the plan view.
        fmi_call_logger: passed to fmpy's ``FMU2Slave``; every FMI call is then logged (slower).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        action_type: str = "continuous",
        action_set: str = "target_following",
        reward_weights: Mapping[str, float] | None = None,
        step_size: float = 1.0,
        scenario: str | os.PathLike | Mapping | None = None,
        parameters: Mapping[str, Any] | None = None,
        terminate_on_target_lost: bool = False,
        terminate_on_collision: bool = False,
        fmu_path: str | os.PathLike | None = None,
        render_mode: str | None = None,
        render_scale: float = 16.0,
        fmi_call_logger: Callable[[str], None] | None = None,
    ) -> None:
        if action_type not in ("continuous", "discrete"):
            raise ValueError(f"action_type must be 'continuous' or 'discrete', not {action_type!r}")
        if action_set not in paper.ACTION_SETS:
            raise ValueError(f"action_set must be one of {sorted(paper.ACTION_SETS)}, not {action_set!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        if not (step_size > 0.0 and math.isfinite(step_size)):
            raise ValueError(f"step_size must be a positive number of seconds, not {step_size}")
        weights = dict(DEFAULT_WEIGHTS)
        for k, v in (reward_weights or {}).items():
            if k not in weights:
                raise ValueError(f"unknown reward weight {k!r} (known: {', '.join(weights)})")
            weights[k] = float(v)
        self.reward_weights = weights
        self._w = tuple(weights[c] for c in paper.CRITICS)
        self._w_collision = weights["collision"]
        self.step_size = float(step_size)
        self.terminate_on_target_lost = bool(terminate_on_target_lost)
        self.terminate_on_collision = bool(terminate_on_collision)
        self.render_mode = render_mode
        self.render_scale = float(render_scale)

        self.fmu = VehicleFMU(fmu_path, parameters, scenario, "uris_gym", fmi_call_logger)
        #: Names of the observation's entries, in order (the FMU's interface).
        self.observation_names = self.fmu.interface.observation
        p = self.fmu.parameter
        self.sonar_max_range = p("sonar_max_range")

        # observation bounds: declared min/max of the outputs, else the sensors' geometry
        rng_c, fov_h, fov_v = p("camera_range"), p("camera_fov_h"), p("camera_fov_v")
        derived = [(0.0, self.sonar_max_range)] * 7 + [
            (0.0, 1.0),
            (0.0, rng_c),
            (-rng_c * math.sin(fov_h), rng_c * math.sin(fov_h)),
            (-rng_c * math.sin(fov_v), rng_c * math.sin(fov_v)),
        ]
        low, high = [], []
        for name, (lo, hi) in zip(self.observation_names, derived, strict=True):
            var = self.fmu.variables[name]
            low.append(_bound(var, "min", lo))
            high.append(_bound(var, "max", hi))
        self.observation_space = spaces.Box(np.array(low), np.array(high), dtype=np.float64)
        self._cam_low, self._cam_high = tuple(low[8:]), tuple(high[8:])

        self.action_type = action_type
        self.action_set = action_set
        if action_type == "continuous":
            self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float64)
            self._h_table = self._w_values = ()
        else:
            us, rs, ws = paper.ACTION_SETS[action_set]
            self._h_table = tuple((u, r) for u in us for r in rs)
            self._w_values = ws
            self.action_space = spaces.MultiDiscrete([len(self._h_table), len(ws)])

        self._k = 0
        self._collisions = 0
        self._view = None

    # -------------------------------------------------------------- the Gymnasium API

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Starts a new episode. `seed` (0 ≤ seed < 2³¹) is the FMU's noise seed itself; any
        other seed, and `reset()` without one, takes the FMU seed from the environment's
        generator (seeded by the last `reset(seed=…)`)."""
        super().reset(seed=seed)
        if seed is not None and 0 <= seed <= MAX_FMU_SEED:
            fmu_seed = int(seed)
        else:
            fmu_seed = int(self.np_random.integers(0, MAX_FMU_SEED, endpoint=True))
        self.fmu_seed = fmu_seed
        self.fmu.start(fmu_seed)
        self._k = 0
        self._collisions = self.fmu.collisions
        obs, _ = self._observe()
        return obs, {"time": 0.0, "collisions": self._collisions, "fmu_seed": fmu_seed}

    def setpoints(self, action) -> tuple[float, float, float]:
        """The normalized (u, w, r) set-points of `action`."""
        if self._h_table:
            ih, iv = int(action[0]), int(action[1])
            if not (0 <= ih < len(self._h_table) and 0 <= iv < len(self._w_values)):
                raise ValueError(f"action {action!r} is outside {self.action_space}")
            u, r = self._h_table[ih]
            return u, self._w_values[iv], r
        u, w, r = (float(a) for a in action)
        if not (math.isfinite(u) and math.isfinite(w) and math.isfinite(r)):
            raise ValueError(f"action {action!r} is not finite")
        return min(max(u, -1.0), 1.0), min(max(w, -1.0), 1.0), min(max(r, -1.0), 1.0)

    def step(self, action):
        fmu = self.fmu
        inputs = fmu.inputs
        inputs[0], inputs[1], inputs[2] = self.setpoints(action)
        h = self.step_size
        fmu.step(self._k * h, h)
        self._k += 1
        obs, c = self._observe()
        collisions = fmu.collisions
        new = collisions - self._collisions
        self._collisions = collisions
        w = self._w
        reward = w[0] * c[0] + w[1] * c[1] + w[2] * c[2] + w[3] * c[3] - self._w_collision * new
        terminated = (self.terminate_on_collision and new > 0) or (
            self.terminate_on_target_lost and not fmu.target_visible
        )
        info = {
            "time": self._k * h,
            "collisions": collisions,
            "new_collisions": new,
            "critics": {"oa_h": c[0], "oa_v": c[1], "tf_h": c[2], "tf_v": c[3]},
        }
        return obs, reward, terminated, False, info

    def _observe(self):
        """The observation and the four critics (`uris_gym.paper`) of the FMU's current outputs;
        the critics see the observation's (clipped) camera values."""
        fmu = self.fmu
        r = fmu.reals[0:10]  # 7 sonars, then the camera's X, Y, Z
        sonars = r[0:7]
        m = self.sonar_max_range
        horizontal = [s for s in sonars[0:6] if s < m]
        oa_h = paper.oa_reward(min(horizontal)) if horizontal else 0.0
        oa_v = paper.oa_reward(sonars[6]) if sonars[6] < m else 0.0
        if fmu.target_visible:
            lo, hi = self._cam_low, self._cam_high
            x = min(max(r[7], lo[0]), hi[0])
            y = min(max(r[8], lo[1]), hi[1])
            z = min(max(r[9], lo[2]), hi[2])
            obs = np.array(sonars + [1.0, x, y, z])
            dx, dy, dz = paper.TARGET_DESIRED
            tf_h = paper.tf_reward(math.hypot(x - dx, y - dy))
            tf_v = paper.tf_reward(abs(z - dz))
        else:
            obs = np.array(sonars + [0.0, 0.0, 0.0, 0.0])
            tf_h = tf_v = paper.TF_LOST
        return obs, (oa_h, oa_v, tf_h, tf_v)

    def ground_truth(self) -> dict[str, float]:
        """The vehicle's pose and the target's world position at the current time (not part of
        the observation: the sensors are)."""
        vals = self.fmu.reals[10:]
        return dict(zip(GROUND_TRUTH, vals))

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._view is None:
            from .render import PlanView

            self._view = PlanView(self.fmu.scenario_json(), self.render_scale)
        g = self.fmu.reals
        p = self.fmu.parameter
        return self._view.frame(
            pose=(g[10], g[11], g[12], g[13]),
            target=(g[14], g[15], g[16]),
            visible=self.fmu.target_visible,
            sonars=g[0:6],
            camera_range=p("camera_range"),
            camera_fov_h=p("camera_fov_h"),
            radius=p("radius"),
        )

    def close(self) -> None:
        """Frees the FMU instance (terminate, free, unload, remove the unpacked archive)."""
        fmu = getattr(self, "fmu", None)
        if fmu is not None:
            fmu.close()
        super().close()
