"""Tabular Q-learning on `uris_gym/URIS-Discrete-v0`, numpy only.

Two learners, as the paper's target following: a horizontal one choosing among the 45 (u, r)
actions on the state (X bin, yaw bin) of the camera's target position (20 bins of X over
[0, 20] m × 11 bins of atan2(Y, X) over ±30°, Table 2), learning from the `tf_h` critic, and a
vertical one choosing among the 11 w actions on the pitch bin (11 bins of atan2(Z, X) over
±22.5°), learning from `tf_v`. One-step Q-learning, ε-greedy, Q starting at 0 (every critic is
≤ 0, so untried actions look best). While the target is not visible neither learner acts: as in
the paper, a preprogrammed recovery does (spin towards the side where the target was last seen:
the discrete action u = 0, r = ±1, w = 0), and losing the target is the end of the learners'
experience, worth −7 at every step from then on: V(lost) = −7 / (1 − γ).

    python python/examples/q_learning.py [--steps 5000] [--seed 1]

It trains for `--steps` steps, then runs the greedy policy for 1,000 steps and prints the share
of steps with the target in view and the mean reward, next to the same for random actions
(with the same recovery).
A few thousand steps are far from convergence (the paper runs 100,000): the point is the loop.
"""

from __future__ import annotations

import argparse
import math

import gymnasium as gym
import numpy as np

import uris_gym  # noqa: F401 - registers the environments

X_BINS, YAW_BINS, PITCH_BINS = 20, 11, 11


def bin_of(v: float, lo: float, hi: float, n: int) -> int:
    """Equal-width bins over [lo, hi]; values outside fall into the edge bins."""
    return min(max(int((v - lo) / (hi - lo) * n), 0), n - 1)


def states(obs) -> tuple[int, int]:
    """(horizontal state, vertical state) of a visible target."""
    x, y, z = obs[8], obs[9], obs[10]
    h = bin_of(x, 0.0, 20.0, X_BINS) * YAW_BINS + bin_of(math.degrees(math.atan2(y, x)), -30.0, 30.0, YAW_BINS)
    v = bin_of(math.degrees(math.atan2(z, x)), -22.5, 22.5, PITCH_BINS)
    return h, v


class Recovery:
    """Target recovery on the discrete actions: spin towards the side where the target was last
    seen (u = 0, r = ±1, w = 0 of target following's sets)."""

    def __init__(self) -> None:
        self.side = 1.0

    def observe(self, obs) -> None:
        if obs[7] > 0.5 and obs[9] != 0.0:
            self.side = math.copysign(1.0, obs[9])

    def action(self) -> np.ndarray:
        i_u, i_r, i_w = 2, (8 if self.side > 0 else 0), 5  # u = 0, r = ±1, w = 0
        return np.array([i_u * 9 + i_r, i_w])


def choose(q_row: np.ndarray, eps: float, rng: np.random.Generator) -> int:
    if rng.random() < eps:
        return int(rng.integers(len(q_row)))
    best = np.flatnonzero(q_row == q_row.max())
    return int(rng.choice(best))  # ties at random


def evaluate(env, policy, steps: int, seed: int) -> tuple[float, float]:
    obs, _ = env.reset(seed=seed)
    in_view, total = 0, 0.0
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        in_view += obs[7] > 0.5
        total += reward
        if terminated or truncated:
            obs, _ = env.reset()
    return in_view / steps, total / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--alpha", type=float, default=0.2)
    ap.add_argument("--gamma", type=float, default=0.7)
    ap.add_argument("--epsilon", type=float, default=0.05)
    a = ap.parse_args()

    env = gym.make("uris_gym/URIS-Discrete-v0")
    n_h, n_v = env.action_space.nvec
    q_h = np.zeros((X_BINS * YAW_BINS, n_h))
    q_v = np.zeros((PITCH_BINS, n_v))
    v_lost = -7.0 / (1.0 - a.gamma)
    rng = np.random.default_rng(a.seed)
    recovery = Recovery()

    obs, _ = env.reset(seed=a.seed)
    in_view, episodes = [], 0
    for t in range(a.steps):
        visible = obs[7] > 0.5
        recovery.observe(obs)
        if visible:
            sh, sv = states(obs)
            ah, av = choose(q_h[sh], a.epsilon, rng), choose(q_v[sv], a.epsilon, rng)
            action = np.array([ah, av])
        else:
            action = recovery.action()
        obs, _, terminated, truncated, info = env.step(action)
        if visible:
            c = info["critics"]
            if obs[7] > 0.5:
                nh, nv = states(obs)
                next_h, next_v = q_h[nh].max(), q_v[nv].max()
            else:
                next_h = next_v = v_lost
            q_h[sh, ah] += a.alpha * (c["tf_h"] + a.gamma * next_h - q_h[sh, ah])
            q_v[sv, av] += a.alpha * (c["tf_v"] + a.gamma * next_v - q_v[sv, av])
        in_view.append(obs[7])
        if (t + 1) % 1000 == 0:
            print(f"step {t + 1:>6}: target in view {np.mean(in_view[-1000:]):.1%} of the last 1,000 steps")
        if terminated or truncated:
            episodes += 1
            obs, _ = env.reset()
            recovery = Recovery()

    greedy_recovery = Recovery()

    def greedy(o):
        greedy_recovery.observe(o)
        if o[7] < 0.5:
            return greedy_recovery.action()
        h, v = states(o)
        return np.array([choose(q_h[h], 0.0, rng), choose(q_v[v], 0.0, rng)])

    random_recovery = Recovery()

    def random_policy(o):  # the same recovery, random actions while the target is visible
        random_recovery.observe(o)
        return random_recovery.action() if o[7] < 0.5 else env.action_space.sample()

    env.action_space.seed(a.seed)
    tried = np.count_nonzero(q_h) / q_h.size
    print(f"trained {a.steps} steps ({episodes} episode ends); horizontal Q entries updated: {tried:.1%}")
    greedy_recovery.side = 1.0
    for name, policy in (("greedy evaluation", greedy), ("random + recovery", random_policy)):
        view, reward = evaluate(env, policy, 1000, seed=a.seed + 1000)
        print(f"{name:<18}: target in view {view:.1%}, mean reward {reward:.2f} over 1,000 steps")
    env.close()


if __name__ == "__main__":
    main()
