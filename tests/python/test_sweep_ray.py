"""`uris sweep --backend ray` against the local backend, and the Ray driver's retries.

Each test starts its own local Ray instance through the driver (`ray.init(num_cpus=2)`, no
dashboard) and shuts it down at the end; no cluster is assumed.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

from conftest import REPO

SWEEP = """
coordinator = ["hybrid", "competitive"]
iterations = 3000
window = 1000
seeds = [1, 2]
[grid]
"controller.tf_h_gamma" = [0.3, 0.7]
[[zip]]
"vehicle.scenario" = ["", "no/such/pool.json"]
"""


def sweep(uris_bin, file, out, fmu_dir, *extra):
    args = [str(uris_bin), "sweep", str(file), "--output", str(out), "--fmu-dir", str(fmu_dir),
            "--jobs", "2", "--retries", "1", *extra]
    r = subprocess.run(args, capture_output=True, text=True, timeout=600,
                       env={**os.environ, "URIS_PYTHON": sys.executable})
    return r


def table(path: Path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_the_same_sweep_on_ray_gives_the_local_rows_bit_for_bit(tmp_path, uris_bin, vehicle_fmu):
    file = tmp_path / "study.toml"
    file.write_text(SWEEP)
    fmu_dir = vehicle_fmu.parent
    local = sweep(uris_bin, file, tmp_path / "local", fmu_dir)
    ray = sweep(uris_bin, file, tmp_path / "ray", fmu_dir, "--backend", "ray")
    for r in (local, ray):
        # 8 episodes fail on the missing scenario file: exit 1, after writing every row
        assert r.returncode == 1, r.stderr
        assert ": 8 ok, 8 failed, 0 not run" in r.stdout, r.stdout + r.stderr
        assert r.stderr.strip().splitlines()[-1].startswith("uris: error: 8 of 16 episodes have no result")
    a, b = table(tmp_path / "local" / "results.csv"), table(tmp_path / "ray" / "results.csv")
    assert len(a) == len(b) == 16
    assert list(a[0]) == list(b[0])
    compared = [c for c in a[0] if c not in ("wall_time_s", "error")]
    assert "target_in_view_pct" in compared and "tf_h_avg_reward" in compared
    for ra, rb in zip(a, b):
        assert {c: ra[c] for c in compared} == {c: rb[c] for c in compared}, ra["episode"]
        if ra["vehicle.scenario"]:
            assert ra["status"] == rb["status"] == "failed"
            for e in (ra["error"], rb["error"]):
                assert e.startswith("failed after 2 attempts: vehicle: fmi2ExitInitializationMode"), e
                assert "no/such/pool.json" in e
        else:
            assert ra["status"] == "ok" and rb["wall_time_s"] and not rb["error"]
            assert 0.0 <= float(ra["target_in_view_pct"]) <= 100.0
    # the episodes' own seeds: two seeds of a point differ, a coordinator's seeds are the same
    ok = [r for r in a if r["status"] == "ok"]
    assert [r["seed"] for r in ok] == ["1", "2"] * 4
    assert ok[0]["tf_h_null_q_pct"] != ok[1]["tf_h_null_q_pct"]
    # the summary is computed from those rows: the same too
    assert (tmp_path / "local" / "summary.csv").read_text() == (tmp_path / "ray" / "summary.csv").read_text()
    timing = json.loads((tmp_path / "ray" / "ray_timing.json").read_text())
    assert timing["episodes"] == 16 and timing["failed"] == 8 and timing["cluster_cpus"] == 2.0
    # a second run on Ray runs only the failed ones
    again = sweep(uris_bin, file, tmp_path / "ray", fmu_dir, "--backend", "ray")
    assert "(8 already done, 8 run in" in again.stdout, again.stdout + again.stderr


FAKE_URIS = """#!{python}
# A stand-in for `uris sweep-episode`: episode 0 fails on its first attempt, episode 1 always.
import json, os, sys
ep = json.load(sys.stdin)
marks = {marks!r}
n = len([f for f in os.listdir(marks) if f.startswith(f"{{ep['index']}}-")])
open(os.path.join(marks, f"{{ep['index']}}-{{n}}"), "w").close()
if ep["index"] == 1 or (ep["index"] == 0 and n == 0):
    print("some warning", file=sys.stderr)
    print(f"uris: error: boom {{n}}", file=sys.stderr)
    sys.exit(1)
print(json.dumps({{"id": ep["id"], "key": ep["key"], "status": "ok",
                   "values": {{"collisions": str(n)}}, "wall_time_s": "0.0", "error": ""}}))
"""


def test_the_driver_retries_a_failed_task_and_keeps_the_others(tmp_path):
    marks = tmp_path / "marks"
    marks.mkdir()
    fake = tmp_path / "uris"
    fake.write_text(FAKE_URIS.format(python=sys.executable, marks=str(marks)))
    fake.chmod(0o755)
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    for name in ("uris_vehicle.fmu", "uris_controller.fmu"):
        (fmus / name).write_bytes(b"not used by the fake")
    episodes = [{"index": i, "id": f"{i:016x}", "key": f"k{i}", "seed": i} for i in range(3)]
    (tmp_path / "episodes.json").write_text(json.dumps(episodes))
    out = tmp_path / "out"
    (out / "episodes").mkdir(parents=True)
    r = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "ray_sweep.py"), "--uris", str(fake),
         "--fmu-dir", str(fmus), "--episodes", str(tmp_path / "episodes.json"),
         "--output", str(out), "--num-cpus", "2", "--retries", "2"],
        capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    rows = [json.loads((out / "episodes" / f"{i:016x}.json").read_text()) for i in range(3)]
    assert [row["status"] for row in rows] == ["ok", "failed", "ok"]
    assert rows[0]["values"] == {"collisions": "1"}, "the second attempt's row"
    assert rows[1]["error"] == "failed after 3 attempts: boom 2"
    assert rows[1]["key"] == "k1" and rows[1]["values"] == {}
    attempts = sorted(p.name for p in marks.iterdir())
    assert attempts == ["0-0", "0-1", "1-0", "1-1", "1-2", "2-0"]
