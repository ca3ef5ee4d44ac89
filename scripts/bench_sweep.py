"""Wall time of a 16-episode `uris sweep` on 1 and 2 workers, local threads and Ray, and Ray's
per-task overhead. The figures of docs/sweep.md come from this script.

    .venv/bin/python scripts/bench_sweep.py [--iterations 50000] [--repeat 3] [--out FILE.json]

Needs `target/release/uris` and the packed FMUs (`cargo run --release -- pack`). Each case runs
`--repeat` times into a fresh output directory (nothing resumed) and the median is reported with
the range and the load average around the runs. Cases:

* the sweep: 2 coordinators x 2 tf_h_gamma x 2 guard_side_range x 2 seeds = 16 episodes of
  `--iterations` iterations (the `mission` preset), `--backend local|ray --jobs 1|2`; the whole
  command is timed (for Ray: the start of a local Ray instance included, reported apart);
* the same 16 episodes of 1 iteration: what an episode costs beyond its simulation (local: FMU
  unpacking and instantiation; Ray: also the task, the process of `uris sweep-episode`, the row);
* Ray alone: 2,000 empty tasks on 2 CPUs (throughput) and 200 empty tasks one after the other
  (round trip).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

SWEEP = """preset = "mission"
coordinator = ["hybrid", "competitive"]
iterations = {iterations}
window = {window}
seeds = [1, 2]
[grid]
"controller.tf_h_gamma" = [0.3, 0.7]
"controller.guard_side_range" = [0.6, 0.8]
"""


def run_sweep(uris, file, backend, jobs, fmu_dir):
    out = tempfile.mkdtemp(prefix="bench-sweep-")
    args = [str(uris), "sweep", str(file), "--output", out, "--fmu-dir", str(fmu_dir),
            "--backend", backend, "--jobs", str(jobs)]
    env = {**os.environ, "URIS_PYTHON": sys.executable}
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    r = subprocess.run(args, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    load1 = os.getloadavg()[0]
    if r.returncode != 0:
        sys.exit(f"{' '.join(args)} failed:\n{r.stderr}")
    res = {"wall_s": wall, "load": (load0, load1)}
    timing = Path(out) / "ray_timing.json"
    if timing.is_file():
        t = json.loads(timing.read_text())
        res["ray_init_s"] = t["init_s"]
        res["ray_run_s"] = t["run_s"]
        res["ray_shutdown_s"] = t["shutdown_s"]
    return res


def ray_overhead():
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
             object_store_memory=256 * 1024 * 1024)
    try:
        @ray.remote(num_cpus=1)
        def noop(x):
            return x

        ray.get([noop.remote(i) for i in range(100)])  # workers up
        n = 2000
        t0 = time.perf_counter()
        ray.get([noop.remote(i) for i in range(n)])
        batch = (time.perf_counter() - t0) / n
        m = 200
        t0 = time.perf_counter()
        for i in range(m):
            ray.get(noop.remote(i))
        serial = (time.perf_counter() - t0) / m
    finally:
        ray.shutdown()
    return {"noop_task_s_batched_2cpu": batch, "noop_task_s_round_trip": serial}


def med(xs):
    return statistics.median(xs), min(xs), max(xs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--iterations", type=int, default=50_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", help="also write the results as JSON here")
    a = ap.parse_args()
    target = REPO / os.environ.get("CARGO_TARGET_DIR", "target")
    uris = target / "release" / "uris"
    fmu_dir = target / "fmu"
    work = Path(tempfile.mkdtemp(prefix="bench-sweep-files-"))
    files = {}
    for name, it in (("sweep", a.iterations), ("tiny", 1)):
        f = work / f"{name}.toml"
        f.write_text(SWEEP.format(iterations=it, window=min(10_000, it)))
        files[name] = f
    results = {"iterations": a.iterations, "repeat": a.repeat, "cases": {}}
    cases = [(name, backend, jobs) for name in ("sweep", "tiny")
             for jobs in (1, 2) for backend in ("local", "ray")]
    for _ in range(a.repeat):  # interleaved, so that a change of load hits every case alike
        for name, backend, jobs in cases:
            r = run_sweep(uris, files[name], backend, jobs, fmu_dir)
            results["cases"].setdefault(f"{name} {backend} {jobs}", []).append(r)
            print(f"{name:5} {backend:5} jobs {jobs}: {r['wall_s']:6.2f} s  (load {r['load'][0]:.1f})",
                  file=sys.stderr, flush=True)
    results["ray_noop"] = [ray_overhead() for _ in range(a.repeat)]

    print(f"16 episodes x {a.iterations} iterations, median of {a.repeat} (range), whole command:\n")
    print("| case | wall (s) | range | Ray start (s) | Ray tasks (s) | Ray shutdown (s) | load average |")
    print("|---|---|---|---|---|---|---|")
    for key, runs in results["cases"].items():
        m, lo, hi = med([r["wall_s"] for r in runs])
        init = [r["ray_init_s"] for r in runs if "ray_init_s" in r]
        run = [r["ray_run_s"] for r in runs if "ray_run_s" in r]
        shut = [r["ray_shutdown_s"] for r in runs if "ray_shutdown_s" in r]
        loads = [x for r in runs for x in r["load"]]
        print(f"| {key} | {m:.2f} | {lo:.2f}–{hi:.2f} | "
              f"{statistics.median(init):.2f} | {statistics.median(run):.2f} | "
              f"{statistics.median(shut):.2f} | "
              if init else f"| {key} | {m:.2f} | {lo:.2f}–{hi:.2f} | | | | ", end="")
        print(f"{min(loads):.1f}–{max(loads):.1f} |")
    for k in ("noop_task_s_batched_2cpu", "noop_task_s_round_trip"):
        m, lo, hi = med([r[k] for r in results["ray_noop"]])
        print(f"\n{k}: {1e3 * m:.2f} ms (range {1e3 * lo:.2f}–{1e3 * hi:.2f})", end="")
    print()
    if a.out:
        Path(a.out).write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
