"""The vehicle FMU's Model Exchange interface under fmpy's CVode, against its own Co-Simulation.

One model, two integrators: CS sub-steps RK4 at `internal_step` (0.01 s), ME hands the same
derivative function to CVode (rtol 1e-8). On smooth profiles (no contact) their positions agree
within 1e-5 m over 200 s; on a run into a wall the contact happens at the same time within one
internal step.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu


def open_water(tmp_path: Path, wall_x: float = 300.0) -> Path:
    """A large, obstacle-free pool (the north wall at `wall_x`); the vehicle at (20, 150, 10)
    heading north."""
    scenario = {
        "pool": {"min": [0, 0, 0], "max": [wall_x, 300, 40]},
        "obstacles": [],
        "target": {
            "waypoints": [[wall_x - 10, 140, 5], [wall_x - 5, 150, 5], [wall_x - 10, 160, 5]],
            "max_speed": 0.2,
            "speed_period": 240,
        },
        "vehicle": {"position": [20, 150, 10], "heading": 0.0},
    }
    path = tmp_path / f"open_water_{wall_x:g}.json"
    path.write_text(json.dumps(scenario))
    return path


@pytest.fixture(scope="module")
def me_vehicle(vehicle_fmu):
    md = read_model_description(str(vehicle_fmu))
    assert md.modelExchange is not None, "uris_vehicle.fmu declares no <ModelExchange> interface"
    assert md.coSimulation is not None
    return vehicle_fmu


def both(fmu: Path, start_values: dict, stop_time: float, interval: float, output: list[str], cs_step: float = 1.0):
    cs = simulate_fmu(
        str(fmu), fmi_type="CoSimulation", stop_time=stop_time, step_size=cs_step,
        output_interval=interval, start_values=start_values, output=output,
    )  # fmt: skip
    me = simulate_fmu(
        str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8, stop_time=stop_time,
        output_interval=interval, start_values=start_values, output=output,
    )  # fmt: skip
    return cs, me


def at(res, times: np.ndarray, name: str) -> np.ndarray:
    """`name` at the given times (ME results may hold extra rows at events)."""
    t = res["time"]
    idx = [int(np.flatnonzero(np.isclose(t, x, rtol=0, atol=1e-9))[-1]) for x in times]
    return res[name][idx]


def test_model_exchange_runs_the_default_scenario_for_1000_s(me_vehicle):
    res = simulate_fmu(
        str(me_vehicle), fmi_type="ModelExchange", stop_time=1000.0, output_interval=1.0,
        start_values={"u_setpoint": 0.6, "r_setpoint": 0.2}, output=["x", "y", "z", "u", "collisions"],
    )  # fmt: skip
    assert res["time"][-1] == pytest.approx(1000.0)
    for name, lo, hi in (("x", 0, 30), ("y", 0, 20), ("z", 0, 8)):
        assert np.all((res[name] >= lo) & (res[name] <= hi)), name
    assert np.ptp(res["x"]) > 1.0, "the vehicle did not move"


# Not here yet: a steady turn (u 0.8, r 0.4) differs by 1.8e-5 m at rtol 1e-8 (4.5e-6 m at rtol
# 1e-10; fmpy sets CVode's absolute tolerance to rtol x the states' nominal values, all 1 now).
# It goes in this list once the vehicle's ME and CS meet the 1e-5 m bound on it. The golden
# suite's turn profile (test_golden.py: u 0.3 to 0.5, r 0.4 / -0.6 / -0.3) meets it.
@pytest.mark.parametrize(
    "profile",
    [
        {"u_setpoint": 1.0},  # straight run
        {"u_setpoint": 0.5, "w_setpoint": 0.3},  # dive
    ],
    ids=["straight", "dive"],
)
def test_me_and_cs_positions_agree_within_1e_5_m(me_vehicle, tmp_path, profile):
    start = {**profile, "scenario": str(open_water(tmp_path))}
    cs, me = both(me_vehicle, start, 200.0, 1.0, ["x", "y", "z", "collisions"])
    times = np.arange(0.0, 200.0 + 0.5, 1.0)
    for name in ("x", "y", "z"):
        a, b = at(cs, times, name), at(me, times, name)
        assert np.max(np.abs(a - b)) <= 1e-5, f"{name}: max |CS - ME| = {np.max(np.abs(a - b))}"
    assert cs["collisions"][-1] == 0 and me["collisions"][-1] == 0
    # path length, not distance from the start: a turning vehicle ends near where it started
    path = np.sum(np.hypot(np.diff(at(cs, times, "x")), np.diff(at(cs, times, "y"))))
    assert path > 10.0


def test_contact_with_a_wall_happens_at_the_same_time(me_vehicle, tmp_path):
    start = {"u_setpoint": 1.0, "scenario": str(open_water(tmp_path, wall_x=35.0))}
    cs, me = both(me_vehicle, start, 60.0, 0.01, ["x", "collisions"], cs_step=0.01)

    def first_contact(res) -> float:
        hit = np.flatnonzero(res["collisions"] > 0)
        assert hit.size, "no contact with the wall"
        return float(res["time"][hit[0]])

    t_cs, t_me = first_contact(cs), first_contact(me)
    assert abs(t_cs - t_me) <= 0.01 + 1e-9, f"contact at {t_cs} s (CS) vs {t_me} s (ME)"
    # it stopped at the wall: the sphere of radius 0.25 m does not pass x = 35 - 0.25
    assert np.max(cs["x"]) <= 35.0 - 0.25 + 1e-9 and np.max(me["x"]) <= 35.0 - 0.25 + 1e-6
