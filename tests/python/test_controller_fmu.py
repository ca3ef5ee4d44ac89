"""The packed controller FMU (target/fmu/uris_controller.fmu) as fmpy sees it, fed by hand."""

from __future__ import annotations

import math
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

import systems

# the interface as systems/uris.ssd connects it
SONARS = tuple(s for s in systems.SENSORS if s.startswith("sonar_"))
TARGET = tuple(s for s in systems.SENSORS if s.startswith("target_") and s != "target_visible")
SETPOINTS = systems.SETPOINTS
LEARNERS = ("oa_h", "oa_v", "tf_h", "tf_v")
BEHAVIOURS = ("oa_h", "oa_v", "tf_h", "tf_v", "tr_h", "tr_v")


def bits(values) -> list:
    return [struct.pack("<d", v) if isinstance(v, float) else v for v in values]


def sensor_sequence(n: int, seed: int = 2024) -> list[dict]:
    """A reproducible sequence of plausible sensor readings: obstacles near and far, the target
    in and out of view."""
    rng = np.random.default_rng(seed)
    seq = []
    for _ in range(n):
        visible = bool(rng.random() < 0.6)
        x = float(rng.uniform(0.5, 20.0))
        seq.append(
            {
                **{s: float(rng.uniform(0.3, 6.0)) for s in SONARS},
                "target_visible": visible,
                "target_x": x if visible else 0.0,
                "target_y": float(rng.uniform(-0.5, 0.5) * x) if visible else 0.0,
                "target_z": float(rng.uniform(-0.4, 0.4) * x) if visible else 0.0,
            }
        )
    return seq


def drive(s, seq: list[dict], t0: float = 0.0, record=None) -> list:
    names = record or s.outputs()
    out = []
    for k, sensors in enumerate(seq):
        s.set(**sensors)
        s.fmu.doStep(currentCommunicationPoint=t0 + k, communicationStepSize=1.0)
        out.append(bits(s.get(*names)))
    return out


def test_fmpy_validate_reports_no_problem(controller_fmu):
    assert validate_fmu(str(controller_fmu)) == []
    exe = Path(sys.executable).with_name("fmpy")
    r = subprocess.run([str(exe), "validate", str(controller_fmu)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip() == "No problems found.", r.stdout + r.stderr


def test_fmu_declares_the_agreed_interface(slave_factory, controller_fmu):
    s = slave_factory(controller_fmu)
    v = s.vars
    for name in SONARS + TARGET:
        assert v[name].causality == "input" and v[name].type == "Real", name
    assert v["target_visible"].causality == "input" and v["target_visible"].type == "Boolean"
    outputs = list(SETPOINTS) + [f"act_{b}" for b in BEHAVIOURS] + [f"cl_{b}" for b in BEHAVIOURS]
    outputs += [f"{p}_{q}" for p in LEARNERS for q in ("reward", "avg_reward", "null_q", "active_share")]
    for name in outputs:
        assert v[name].causality == "output" and v[name].type == "Real", name
    params = {"seed": "Integer", "coordination": "Integer", "dominance_k": "Real", "learning": "Boolean",
              "epsilon": "Real", "trace_cutoff": "Real", "q_load_file": "String", "q_save_file": "String"}  # fmt: skip
    params.update({f"{p}_{k}": "Real" for p in LEARNERS for k in ("lambda", "gamma", "alpha")})
    for name, ty in params.items():
        assert v[name].causality == "parameter" and v[name].type == ty, name
    assert v["learning"].variability == "tunable"
    assert s.md.coSimulation.modelIdentifier == "uris_controller"


@pytest.mark.parametrize("coordination", [0, 1, 2])
@pytest.mark.parametrize(
    "case",
    [
        {"sonars": 5.5, "down": 5.5, "visible": True, "target": (6.0, 1.0, 0.5)},  # open water, target ahead
        {"sonars": 0.6, "down": 0.4, "visible": True, "target": (3.0, -0.5, 0.2)},  # close to walls
        {"sonars": 6.0, "down": 6.0, "visible": False, "target": (0.0, 0.0, 0.0)},  # nothing in view
        {"sonars": 1.5, "down": 3.0, "visible": False, "target": (0.0, 0.0, 0.0)},
    ],
)
def test_constant_sensors_give_setpoints_in_range(slave_factory, controller_fmu, coordination, case):
    s = slave_factory(controller_fmu)
    s.initialize(seed=4, coordination=coordination)
    sensors = {n: case["sonars"] for n in SONARS[:-1]} | {"sonar_down": case["down"]}
    sensors |= {"target_visible": case["visible"]} | dict(zip(TARGET, case["target"]))
    act = [f"act_{b}" for b in BEHAVIOURS]
    cl = [f"cl_{b}" for b in BEHAVIOURS]
    for k in range(300):
        s.set(**sensors)
        s.fmu.doStep(currentCommunicationPoint=float(k), communicationStepSize=1.0)
        sp = s.get(*SETPOINTS)
        assert all(math.isfinite(x) and -1.0 <= x <= 1.0 for x in sp), (k, sp)
        a = s.get(*act)
        assert all(0.0 <= x <= 1.0 for x in a), (k, a)
        c = s.get(*cl)
        assert all(0.0 <= x <= 1.0 + 1e-12 for x in c), (k, c)
        # control levels of each plane sum to 1 when a behavior is active
        for plane in ("h", "v"):
            plane_cl = [x for name, x in zip(cl, c) if name.endswith("_" + plane)]
            plane_act = [x for name, x in zip(act, a) if name.endswith("_" + plane)]
            if max(plane_act) > 0:
                assert sum(plane_cl) == pytest.approx(1.0, abs=1e-9), (k, plane, plane_cl)
    shares = s.get(*[f"{p}_active_share" for p in LEARNERS])
    assert all(0.0 <= x <= 1.0 for x in shares)


def learn_and_save(slave_factory, controller_fmu, path: Path, steps: int = 400) -> dict:
    a = slave_factory(controller_fmu, "teacher")
    a.initialize(seed=8, q_save_file=str(path))
    drive(a, sensor_sequence(steps))
    stats = dict(zip([f"{p}_null_q" for p in LEARNERS], a.get(*[f"{p}_null_q" for p in LEARNERS])))
    a.free()  # fmi2Terminate writes the table
    assert path.is_file() and path.stat().st_size > 0, "q_save_file was not written at termination"
    return stats


def test_saved_table_reloads_to_identical_decisions(slave_factory, controller_fmu, tmp_path):
    table = tmp_path / "q.table"
    learned = learn_and_save(slave_factory, controller_fmu, table)
    assert all(v < 1.0 for v in learned.values()), f"the teacher learned nothing: {learned}"

    seq = sensor_sequence(200, seed=77)
    runs = {}
    for name, load in (("b", table), ("c", table), ("fresh", None)):
        s = slave_factory(controller_fmu, name)
        params = {"seed": 21, "learning": False}
        if load is not None:
            params["q_load_file"] = str(load)
        s.initialize(**params)
        if load is not None:
            # the loaded table is the teacher's: same share of never-updated entries
            got = dict(zip(learned, s.get(*learned)))
            assert got == learned
        runs[name] = drive(s, seq, record=list(SETPOINTS))
    assert runs["b"] == runs["c"], "two instances loading the same table decide differently"
    assert runs["b"] != runs["fresh"], "decisions with the loaded table equal those of an empty one"


def test_table_saved_again_without_learning_is_the_same_file(slave_factory, controller_fmu, tmp_path):
    table = tmp_path / "q.table"
    learn_and_save(slave_factory, controller_fmu, table)
    again = tmp_path / "again.table"
    s = slave_factory(controller_fmu, "relay")
    s.initialize(seed=3, learning=False, q_load_file=str(table), q_save_file=str(again))
    drive(s, sensor_sequence(50, seed=5))
    s.free()
    assert again.read_bytes() == table.read_bytes()


@pytest.mark.parametrize("damage", ["garbage", "truncated", "missing", "empty"])
def test_corrupt_table_file_is_an_error_not_a_crash(slave_factory, controller_fmu, tmp_path, damage):
    good = tmp_path / "good.table"
    learn_and_save(slave_factory, controller_fmu, good, steps=100)
    bad = tmp_path / f"{damage}.table"
    if damage == "garbage":
        bad.write_bytes(b"this is not a Q table\n" * 10)
    elif damage == "truncated":
        bad.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    elif damage == "empty":
        bad.write_bytes(b"")
    s = slave_factory(controller_fmu, damage)
    s.fmu.setupExperiment(startTime=0.0)
    s.set(q_load_file=str(bad))
    with pytest.raises(FMICallException):
        s.fmu.enterInitializationMode()
        s.fmu.exitInitializationMode()
    assert bad.name in s.log.text(), f"the log must name the file:\n{s.log.text()}"
    # the process is alive and a good table still loads
    ok = slave_factory(controller_fmu, "ok")
    ok.initialize(q_load_file=str(good), learning=False)
    drive(ok, sensor_sequence(5))


def test_serialize_deserialize_gives_identical_subsequent_outputs(slave_factory, controller_fmu):
    seq = sensor_sequence(160, seed=9)
    a = slave_factory(controller_fmu, "a")
    a.initialize(seed=13)
    drive(a, seq[:80])
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    a.fmu.freeFMUstate(state)
    first = drive(a, seq[80:], t0=80.0)
    assert first[0] != first[-1]

    b = slave_factory(controller_fmu, "b")
    b.initialize(seed=1)
    restored = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(restored)
    b.fmu.freeFMUstate(restored)
    assert drive(b, seq[80:], t0=80.0) == first


def test_same_seed_same_decisions_other_seed_differs(slave_factory, controller_fmu):
    seq = sensor_sequence(200, seed=31)
    runs = {}
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        s = slave_factory(controller_fmu, name)
        s.initialize(seed=seed)
        runs[name] = drive(s, seq, record=list(SETPOINTS))
    assert runs["a"] == runs["b"]
    assert runs["a"] != runs["c"], "random tie-breaking of another seed must show"
