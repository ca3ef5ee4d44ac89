"""Gymnasium environments over the URIS vehicle FMU (`uris_vehicle.fmu`).

The vehicle, its pool with obstacles, the moving target and the sensors are the FMI 2.0
Co-Simulation FMU of this repository, driven through fmpy's `FMU2Slave`; one `step` is one
communication step (1 s by default, one iteration of the paper).

Environments
============

``uris_gym/URIS-v0``
    Continuous: the action is the normalized set-points ``(u, w, r)`` in ``[-1, 1]³``
    (``Box``, float64; values outside are clipped), which the vehicle's onboard controller
    scales to 0.5 m/s surge, 0.4 m/s heave (+ down) and 0.5 rad/s yaw rate (+ starboard).
``uris_gym/URIS-Discrete-v0``
    The paper's discrete action sets: ``MultiDiscrete([45, 11])``, target following's
    horizontal set (5 u × 9 r, index ``i_u · 9 + i_r``) and vertical set (11 w); with
    ``action_set="obstacle_avoidance"`` obstacle avoidance's ``MultiDiscrete([25, 7])``.
    The values are `uris_gym.paper.ACTION_SETS`.

Both are registered with ``max_episode_steps=2000``: the time limit truncates
(``truncated=True``); nothing terminates unless asked (``terminate_on_target_lost``,
``terminate_on_collision``).

Observation
===========

A flat ``Box(11,)`` of float64, in this order (`uris_gym.env.OBSERVATION`; the names are the
vehicle's sensors as ``systems/uris.ssd``, or ``$URIS_SSD``, connects them, `uris_gym.interface`):

=====  ==================  ===================================================================
index  name                bounds
=====  ==================  ===================================================================
0–6    ``sonar_0``,        [0, ``sonar_max_range``] m (6 m): bearings 0°, +40°, −40°, +90°,
       ``sonar_40``, …,    −90°, 180° and down, the FMU's output order; a sonar with no echo
       ``sonar_down``      reads exactly the maximum range
7      ``target_visible``  0 or 1
8      ``target_x``        [0, R] m, R = ``camera_range`` (20 m); body frame, + ahead
9      ``target_y``        ±R·sin(``camera_fov_h``) m, + starboard
10     ``target_z``        ±R·sin(``camera_fov_v``) m, + down
=====  ==================  ===================================================================

The camera entries are 0 when the target is not visible. A bound is the output's ``min``/``max``
in the modelDescription where it declares one, else the sensor's geometry above, computed from
the parameter values in force (those passed in, else the modelDescription's start values). The
camera's noise (σ = 2 % of the distance) can carry a reading at the edge of the field of view
past its bound; such a reading is clipped into the box (sonars are clipped by the FMU itself).

Reward
======

The paper's four critics (Tables 1 and 2, `uris_gym.paper`), on the observation at the end of
the step, combined linearly::

    reward = w_oa_h·oa_h + w_oa_v·oa_v + w_tf_h·tf_h + w_tf_v·tf_v − w_collision·(new collisions)

- ``oa_h``: nearest echo d of the six horizontal sonars: 0 if d > 4 m (or no echo), −1 if
  d > 2.5 m, else −3;
- ``oa_v``: the down sonar's range, the same thresholds;
- ``tf_h``: √((X − 4)² + Y²), the target's distance from 4 m dead ahead: −7 if > 9 m, −5 if
  > 5 m, −3 if > 1 m, else 0; −7 when the target is not visible;
- ``tf_v``: |Z| of the target, the same thresholds; −7 when not visible.

Default weights ``reward_weights={"oa_h": 1, "oa_v": 1, "tf_h": 1, "tf_v": 1, "collision": 0}``
(a constructor argument; missing keys keep these), so the reward lies in [−20, 0]. ``info``
carries each critic (``info["critics"]``), the FMU's collision count (``info["collisions"]``)
and the collisions of this step (``info["new_collisions"]``), and the time (s).

Seeding
=======

``reset(seed=s)`` with 0 ≤ s < 2³¹ sets the FMU's noise ``seed`` to s (the same seed as
``uris run --seed``); other seeds, and ``reset()`` without a seed, draw the FMU seed from the
environment's generator. The same seed and actions give bit-identical observations, rewards
and infos. ``info["fmu_seed"]`` of ``reset`` names the seed used.

Everything else
===============

``scenario=`` (a JSON file or a dict, the FMU's scenario format), ``parameters=`` (any FMU
parameter by name: ``mass``, ``u_max``, ``sonar_noise_sd``, ``internal_step``, …),
``step_size=``, ``fmu_path=`` (default: ``$URIS_VEHICLE_FMU``, ``$URIS_FMU_DIR/uris_vehicle.fmu``,
then the repository's ``target/fmu/uris_vehicle.fmu``), ``render_mode="rgb_array"`` (a plan
view, `uris_gym.render`). ``close()`` terminates and frees the FMU instance.
"""

from gymnasium.envs.registration import register

from .env import DEFAULT_WEIGHTS, URISEnv
from .pilot import Pilot

__all__ = ["URISEnv", "Pilot", "OBSERVATION", "DEFAULT_WEIGHTS"]


def __getattr__(name: str):
    # OBSERVATION is read from the system description (or the FMU) when first asked for, so that
    # importing the package needs neither.
    if name == "OBSERVATION":
        from . import env

        return env.OBSERVATION
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

#: Episode length (steps) of the registered environments.
MAX_EPISODE_STEPS = 2000

register(
    id="uris_gym/URIS-v0",
    entry_point="uris_gym.env:URISEnv",
    max_episode_steps=MAX_EPISODE_STEPS,
    kwargs={"action_type": "continuous"},
)
register(
    id="uris_gym/URIS-Discrete-v0",
    entry_point="uris_gym.env:URISEnv",
    max_episode_steps=MAX_EPISODE_STEPS,
    kwargs={"action_type": "discrete"},
)
