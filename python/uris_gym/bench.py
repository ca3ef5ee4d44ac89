"""Throughput of the environments: `python -m uris_gym.bench`.

Measures, `--repeats` times each, and prints every run and the median:

1. the FMU alone: `VehicleFMU.step` with fixed set-points (the floor under everything else);
2. one env from `gym.make("uris_gym/URIS-v0")` (its wrappers included), stepped with
   pre-drawn random actions and reset at every episode end (2,000 steps);
3. `SyncVectorEnv` and `AsyncVectorEnv` of `--workers` envs: env steps/s = vector steps/s × envs.

The action draws are made before the clock starts: the figure is the environment's cost, not the
generator's. The machine's load average is printed with the results, since other processes
sharing the cores change them.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import gymnasium as gym
import numpy as np

from .fmu import VehicleFMU

ENV_ID = "uris_gym/URIS-v0"


def fmu_alone(steps: int, fmu_path) -> float:
    fmu = VehicleFMU(fmu_path)
    try:
        fmu.start(1)
        fmu.inputs[0], fmu.inputs[1], fmu.inputs[2] = 0.5, 0.0, 0.2
        t0 = time.perf_counter()
        for k in range(steps):
            fmu.step(float(k), 1.0)
        return steps / (time.perf_counter() - t0)
    finally:
        fmu.close()


def one_env(steps: int, fmu_path) -> float:
    env = gym.make(ENV_ID, fmu_path=fmu_path)
    try:
        actions = np.random.default_rng(0).uniform(-1.0, 1.0, (steps, 3))
        env.reset(seed=1)
        step, reset = env.step, env.reset
        t0 = time.perf_counter()
        for k in range(steps):
            _, _, terminated, truncated, _ = step(actions[k])
            if terminated or truncated:
                reset()
        return steps / (time.perf_counter() - t0)
    finally:
        env.close()


def vector_env(kind: str, steps: int, workers: int, fmu_path) -> float:
    fns = [lambda: gym.make(ENV_ID, fmu_path=fmu_path)] * workers
    vec = gym.vector.AsyncVectorEnv(fns) if kind == "async" else gym.vector.SyncVectorEnv(fns)
    try:
        actions = np.random.default_rng(0).uniform(-1.0, 1.0, (steps, workers, 3))
        vec.reset(seed=1)
        t0 = time.perf_counter()
        for k in range(steps):
            vec.step(actions[k])  # episode ends reset by the vector env itself
        return steps * workers / (time.perf_counter() - t0)
    finally:
        vec.close()


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=50_000, help="steps per single-env run")
    ap.add_argument("--vector-steps", type=int, default=20_000, help="vector steps per vector-env run")
    ap.add_argument("--workers", type=int, default=2, help="envs of the vector envs")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--fmu", default=None, help="uris_vehicle.fmu (default: uris_gym.fmu.find_fmu)")
    a = ap.parse_args(argv)
    print(
        f"python {platform.python_version()}, {os.cpu_count()} logical CPUs, "
        f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}"
    )
    cases = [
        ("FMU alone (VehicleFMU.step)", lambda: fmu_alone(a.steps, a.fmu)),
        (f"one env ({ENV_ID}, gym.make)", lambda: one_env(a.steps, a.fmu)),
        (f"SyncVectorEnv, {a.workers} envs", lambda: vector_env("sync", a.vector_steps, a.workers, a.fmu)),
        (f"AsyncVectorEnv, {a.workers} workers", lambda: vector_env("async", a.vector_steps, a.workers, a.fmu)),
    ]
    for name, run in cases:
        rates = [run() for _ in range(a.repeats)]
        med = statistics.median(rates)
        print(f"{name:<40} median {med:>9,.0f} env steps/s   runs: {', '.join(f'{r:,.0f}' for r in rates)}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
