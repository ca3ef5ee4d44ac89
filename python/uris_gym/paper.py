"""The paper's critics (reward functions) and discrete action sets (Tables 1 and 2), as the
controller FMU defines them (`fmu-controller/src/learners.rs`).

Critics, each on the sensors at the end of a step (the reward of the action applied during it):

======  ==============================================  ===========================================
critic  quantity                                        reward
======  ==============================================  ===========================================
oa_h    d = nearest echo of the six horizontal sonars   0 if d > 4 m or no echo, −1 if d > 2.5 m,
                                                        else −3
oa_v    Z = the down sonar's range                      0 if Z > 4 m or no echo, −1 if Z > 2.5 m,
                                                        else −3
tf_h    √((X − 4)² + Y²), the target's horizontal       −7 if > 9 m, −5 if > 5 m, −3 if > 1 m,
        distance from the desired position (4, 0, 0)    else 0; −7 when the target is not visible
tf_v    |Z| of the target                               −7 if > 9 m, −5 if > 5 m, −3 if > 1 m,
                                                        else 0; −7 when the target is not visible
======  ==============================================  ===========================================

A sonar "has no echo" when it reads its maximum range (the FMU's `sonar_max_range`, 6 m by
default), exactly what the FMU returns then. Thresholds are strict (`>`), as in the controller.
"""

from __future__ import annotations


#: Names of the four critics, in the order of `info["critics"]` and of the reward weights.
CRITICS = ("oa_h", "oa_v", "tf_h", "tf_v")
#: The desired position of the target in the body frame (m), Table 2.
TARGET_DESIRED = (4.0, 0.0, 0.0)

#: Obstacle avoidance's set-point values (Table 1): u and r of OA-h, w of OA-v.
OA_SPEEDS = (-1.0, -0.5, 0.0, 0.5, 1.0)
OA_HEAVE = (-1.0, -0.6, -0.3, 0.0, 0.3, 0.6, 1.0)
#: Target following's set-point values (Table 2): u and r of TF-h, w of TF-v.
TF_SURGE = (-1.0, -0.5, 0.0, 0.5, 1.0)
TF_YAW = tuple(-1.0 + 0.25 * i for i in range(9))
TF_HEAVE = tuple(round(-1.0 + 0.2 * i, 10) for i in range(11))

#: The discrete action sets of the paper: (u values, r values, w values) per behavior. The
#: horizontal action index is mixed radix, u before r: `a_h = i_u · len(r) + i_r`.
ACTION_SETS = {
    "target_following": (TF_SURGE, TF_YAW, TF_HEAVE),
    "obstacle_avoidance": (OA_SPEEDS, OA_SPEEDS, OA_HEAVE),
}


def oa_reward(d: float) -> float:
    """Obstacle avoidance's critic on a range `d` (m); `math.inf` = no echo."""
    if d > 4.0:
        return 0.0
    if d > 2.5:
        return -1.0
    return -3.0


def tf_reward(q: float) -> float:
    """Target following's critic on a distance `q` (m)."""
    if q > 9.0:
        return -7.0
    if q > 5.0:
        return -5.0
    if q > 1.0:
        return -3.0
    return 0.0


#: Target following's reward when the target is not visible (the critic's worst).
TF_LOST = -7.0
