"""The packed vehicle FMU (target/fmu/uris_vehicle.fmu) as fmpy sees it."""

from __future__ import annotations

import json
import math
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

import systems

SETPOINTS = systems.SETPOINTS  # as systems/uris.ssd connects them
SENSORS = systems.SENSORS
SONARS = tuple(s for s in SENSORS if s.startswith("sonar_"))


def bits(values) -> list:
    """Values as exact bit patterns, so equality means bit-identical (and NaN == NaN)."""
    return [struct.pack("<d", v) if isinstance(v, float) else v for v in values]


def open_water(tmp_path: Path) -> Path:
    """A pool far larger than 200 s at 0.5 m/s, with no obstacles: the default 30 m pool would end
    a straight run at its wall after about a minute."""
    scenario = {
        "pool": {"min": [0, 0, 0], "max": [300, 300, 20]},
        "obstacles": [],
        "target": {"waypoints": [[150, 150, 5], [160, 150, 5], [160, 160, 5]], "max_speed": 0.2, "speed_period": 240},
        "vehicle": {"position": [20, 150, 5], "heading": 0.0},
    }
    path = tmp_path / "open_water.json"
    path.write_text(json.dumps(scenario))
    return path


def test_fmpy_validate_reports_no_problem(vehicle_fmu):
    assert validate_fmu(str(vehicle_fmu)) == []
    exe = Path(sys.executable).with_name("fmpy")
    r = subprocess.run([str(exe), "validate", str(vehicle_fmu)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip() == "No problems found.", r.stdout + r.stderr


def test_fmu_declares_the_agreed_interface(slave_factory, vehicle_fmu):
    s = slave_factory(vehicle_fmu)
    v = s.vars
    for name in SETPOINTS:
        assert v[name].causality == "input" and v[name].type == "Real", name
    # the sensors as systems/uris.ssd connects them: Reals but the visibility flag
    assert [n for n in SENSORS if v[n].type == "Boolean"] == ["target_visible"]
    ground_truth = [
        "x", "y", "z", "psi", "u", "v", "w", "r", "target_world_x", "target_world_y", "target_world_z",
        "thrust_port", "thrust_stbd", "thrust_vert_port", "thrust_vert_stbd",
    ]  # fmt: skip
    for name in [n for n in SENSORS if n != "target_visible"] + ground_truth:
        assert v[name].causality == "output" and v[name].type == "Real", name
    assert v["target_visible"].causality == "output"
    assert v["collisions"].type == "Integer" and v["collisions"].causality == "output"
    for name, ty in (("seed", "Integer"), ("scenario", "String"), ("internal_step", "Real"),
                     ("sensor_period", "Real"), ("sonar_noise_sd", "Real"), ("camera_noise_rel", "Real")):  # fmt: skip
        assert v[name].causality == "parameter" and v[name].type == ty, name
    de = s.md.defaultExperiment
    assert (float(de.startTime), float(de.stopTime), float(de.stepSize)) == (0.0, 100000.0, 1.0)
    assert s.md.coSimulation.modelIdentifier == "uris_vehicle"


@pytest.mark.parametrize("how", ["start_values", "input"])
def test_simulate_fmu_surge_setpoint_1_settles_at_half_a_metre_per_second(vehicle_fmu, tmp_path, how):
    start = {"scenario": str(open_water(tmp_path))}
    signal = None
    if how == "start_values":
        start["u_setpoint"] = 1.0
    else:
        signal = np.array([(0.0, 1.0), (200.0, 1.0)], dtype=[("time", np.float64), ("u_setpoint", np.float64)])
    res = simulate_fmu(
        str(vehicle_fmu),
        stop_time=200.0,
        step_size=1.0,
        output_interval=1.0,
        start_values=start,
        input=signal,
        output=["u", "v", "x", "z", "collisions"],
    )
    t, u = res["time"], res["u"]
    assert t[-1] == pytest.approx(200.0)
    late = u[t >= 100.0]
    assert np.all(np.abs(late - 0.5) <= 0.02 * 0.5), f"u over [100, 200] s: {late.min()} .. {late.max()}"
    assert res["collisions"][-1] == 0
    # it actually travelled: x grows by about 0.5 m/s
    assert res["x"][-1] - res["x"][t == 100.0][0] == pytest.approx(50.0, rel=0.03)


def test_simulate_fmu_default_scenario_from_resources(vehicle_fmu):
    """No `scenario` given: the FMU's resources/scenario.json is used; the run must stay inside
    the default 30 x 20 x 8 m pool whatever it does."""
    res = simulate_fmu(
        str(vehicle_fmu),
        stop_time=120.0,
        step_size=1.0,
        output_interval=1.0,
        start_values={"u_setpoint": 1.0, "r_setpoint": 0.3},
        output=["x", "y", "z", "sonar_0", "collisions"],
    )
    for name, lo, hi in (("x", 0, 30), ("y", 0, 20), ("z", 0, 8)):
        assert np.all((res[name] >= lo) & (res[name] <= hi)), name
    assert np.all((res["sonar_0"] > -1.0) & (res["sonar_0"] < 7.0))


def test_illegal_call_sequence_is_an_error_and_the_process_survives(slave_factory, vehicle_fmu):
    s = slave_factory(vehicle_fmu, "early")
    s.fmu.setupExperiment(startTime=0.0)
    with pytest.raises(FMICallException) as e:
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    assert e.value.status == 3  # fmi2Error
    assert "illegal call sequence" in s.log.text().lower(), s.log.text()

    # this process goes on: a fresh instance runs normally
    ok = slave_factory(vehicle_fmu, "after")
    ok.initialize(u_setpoint=1.0)
    ok.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    assert ok.get("u")[0] > 0.0


@pytest.mark.parametrize(
    "bad",
    ["nan_input", "infinite_input", "unknown_value_reference", "wrong_type", "set_output"],
)
def test_bad_calls_are_errors_not_crashes(slave_factory, vehicle_fmu, bad):
    s = slave_factory(vehicle_fmu, bad)
    s.initialize()
    u = s.vr("u_setpoint")
    unknown = max(v.valueReference for v in s.md.modelVariables) + 1000
    call = {
        "nan_input": lambda: s.fmu.setReal([u], [math.nan]),
        "infinite_input": lambda: s.fmu.setReal([u], [math.inf]),
        "unknown_value_reference": lambda: s.fmu.getReal([unknown]),
        "wrong_type": lambda: s.fmu.setInteger([s.vr("u_setpoint")], [1]),
        "set_output": lambda: s.fmu.setReal([s.vr("x")], [1.0]),
    }[bad]
    with pytest.raises(FMICallException):
        call()
    assert s.log.records, "the error must be explained in the log"


def run_steps(s, t0: float, n: int, h: float = 1.0, inputs=(0.8, 0.1, 0.3)) -> list:
    out, names = [], s.outputs()
    s.set(**dict(zip(SETPOINTS, inputs)))
    for k in range(n):
        s.fmu.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
        out.append(bits(s.get(*names)))
    return out


def test_get_set_fmu_state_rolls_back_to_bit_identical_outputs(slave_factory, vehicle_fmu):
    s = slave_factory(vehicle_fmu)
    s.initialize(seed=3)
    run_steps(s, 0.0, 10)
    state = s.fmu.getFMUstate()
    first = run_steps(s, 10.0, 30)
    s.fmu.setFMUstate(state)
    again = run_steps(s, 10.0, 30)
    s.fmu.freeFMUstate(state)
    assert first == again
    assert first[0] != first[-1], "the outputs must move, or the comparison shows nothing"


def test_serialized_state_restores_bit_identical_outputs_in_another_instance(slave_factory, vehicle_fmu):
    a = slave_factory(vehicle_fmu, "a")
    a.initialize(seed=5)
    run_steps(a, 0.0, 15)
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    a.fmu.freeFMUstate(state)
    assert len(blob) > 0
    first = run_steps(a, 15.0, 25)

    # the same instance, rolled back through the bytes
    restored = a.fmu.deSerializeFMUstate(blob)
    a.fmu.setFMUstate(restored)
    a.fmu.freeFMUstate(restored)
    assert run_steps(a, 15.0, 25) == first

    # another instance, with another seed, becomes the first one
    b = slave_factory(vehicle_fmu, "b")
    b.initialize(seed=99)
    restored = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(restored)
    b.fmu.freeFMUstate(restored)
    assert run_steps(b, 15.0, 25) == first


@pytest.mark.parametrize("damage", ["truncated", "flipped_header"])
def test_damaged_serialized_state_is_an_error(slave_factory, vehicle_fmu, damage):
    s = slave_factory(vehicle_fmu)
    s.initialize()
    state = s.fmu.getFMUstate()
    blob = bytearray(s.fmu.serializeFMUstate(state))
    s.fmu.freeFMUstate(state)
    if damage == "truncated":
        blob = blob[: len(blob) // 2]
    else:
        blob[0] ^= 0xFF
    with pytest.raises(FMICallException):
        s.fmu.deSerializeFMUstate(bytes(blob))
    assert s.log.records


def test_same_seed_bit_identical_different_seeds_differ(slave_factory, vehicle_fmu):
    runs, names = {}, None
    for name, seed in (("a", 11), ("b", 11), ("c", 12)):
        s = slave_factory(vehicle_fmu, name)
        s.initialize(seed=seed)
        runs[name] = run_steps(s, 0.0, 60)
        names = s.outputs()
    assert runs["a"] == runs["b"]
    # sonars with an echo carry noise; without one they read exactly the 6 m maximum range
    sonars = [names.index(n) for n in SONARS]
    echoes = [(k, i) for k in range(60) for i in sonars if struct.unpack("<d", runs["a"][k][i])[0] < 5.9]
    assert len(echoes) >= 60, "too few echoes to see the noise"
    differ = sum(runs["a"][k][i] != runs["c"][k][i] for k, i in echoes)
    assert differ >= 0.9 * len(echoes), f"another seed changed only {differ} of {len(echoes)} echo samples"
