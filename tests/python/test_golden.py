"""The golden regression suite seen from outside the project: fmpy's Co-Simulation and fmpy's
CVode (Model Exchange) against tests/golden/<name>_out.csv, which the `uris` master wrote for
the profile tests/golden/profiles/<name>.csv (scripts/regen-golden; tests/golden/README.md).

Settings as in the goldens: seed 1, noise-free sensors, start 0, stop = the profile's last row.

Tolerances (each check states its own):
- fmpy CS vs golden: every output within 1e-9 relative (floor 1). Same FMU, same RK4 steps; fmpy
  only rebuilds the input by interpolating between equal values, which can move the last bit.
- ME (CVode, rtol 1e-8) vs golden (CS, RK4 at 0.01 s), smooth profiles (straight, turn, dive):
  position within 1e-5 m and heading within 1e-5 rad at every second over 200 s (issue 6);
  sonars within 1e-3 m, target visibility identical (sensors sampled at the same instants).
- wall: every contact at the same time within one internal step (0.01 s); before the first
  contact positions within 1e-5 m; after it 0.05 m, since CS projects the sphere out of the wall
  after each RK4 sub-step while ME stops it at the exact event time.
- loop (240 s, 17 set-point changes): position within 5e-4 m.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
PROFILES = sorted(p.stem for p in (GOLDEN / "profiles").glob("*.csv"))
SMOOTH = ["straight", "turn", "dive"]
START = {"seed": 1, "sonar_noise_sd": 0.0, "camera_noise_rel": 0.0}


def test_the_suite_has_the_profiles_of_issue_6():
    assert PROFILES == ["dive", "loop", "straight", "turn", "wall"]


def golden(name: str) -> np.ndarray:
    return np.genfromtxt(GOLDEN / f"{name}_out.csv", delimiter=",", names=True)


def signals(name: str) -> np.ndarray:
    """The profile as fmpy input: a repeated time before each change, so that fmpy sees a step
    (it interpolates linearly between rows otherwise). At the change instant itself fmpy's CS
    loop applies the value after the step (`after_event=True`), as the master does (the last row
    with time <= t), so both feed [t, t + h] with the same set-points."""
    with open(GOLDEN / "profiles" / f"{name}.csv", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [tuple(float(c) for c in r) for r in reader if r]
    assert header == ["time", "u_setpoint", "w_setpoint", "r_setpoint"], header
    out = []
    for i, row in enumerate(rows):
        if i > 0 and row[1:] != rows[i - 1][1:]:
            out.append((row[0], *rows[i - 1][1:]))
        out.append(row)
    return np.array(out, dtype=[(h, np.float64) for h in header])


def stop_time(name: str) -> float:
    return float(signals(name)["time"][-1])


def outputs(g: np.ndarray) -> list[str]:
    return [n for n in g.dtype.names if n != "time"]


def on_grid(res: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The rows of `res` at `times` (the last one at each, i.e. after any event there)."""
    idx = [int(np.flatnonzero(np.abs(res["time"] - t) <= 1e-9)[-1]) for t in times]
    return res[idx]


def run(fmu: Path, name: str, fmi_type: str, **kw) -> np.ndarray:
    g = golden(name)
    return simulate_fmu(
        str(fmu), fmi_type=fmi_type, start_time=0.0, stop_time=stop_time(name), input=signals(name),
        start_values=START, output=outputs(g), **kw,
    )  # fmt: skip


def model_exchange(fmu: Path, name: str) -> np.ndarray:
    return run(fmu, name, "ModelExchange", solver="CVode", relative_tolerance=1e-8, output_interval=1.0)


def max_dev(a: np.ndarray, b: np.ndarray, names) -> float:
    return max(float(np.max(np.abs(a[n] - b[n]))) for n in names)


@pytest.mark.parametrize("name", PROFILES)
def test_fmpy_cs_reproduces_the_golden_result(vehicle_fmu, name):
    g = golden(name)
    cs = run(vehicle_fmu, name, "CoSimulation", step_size=1.0, output_interval=1.0)
    assert len(cs) == len(g)
    assert np.array_equal(cs["time"], g["time"])
    for n in outputs(g):
        err = np.abs(cs[n] - g[n]) / np.maximum(np.abs(g[n]), 1.0)
        k = int(np.argmax(err))
        assert err[k] <= 1e-9, f"{name}.{n} at t = {g['time'][k]}: fmpy {cs[n][k]}, golden {g[n][k]}"


@pytest.mark.parametrize("name", SMOOTH)
def test_me_under_cvode_and_cs_agree_within_1e_5_m(vehicle_fmu, name):
    g = golden(name)
    assert g["collisions"][-1] == 0, "a smooth profile touches nothing"
    me = on_grid(model_exchange(vehicle_fmu, name), g["time"])
    pos = max_dev(me, g, ("x", "y", "z"))
    assert pos <= 1e-5, f"{name}: max |ME - CS| position {pos:.3g} m"
    psi = max_dev(me, g, ("psi",))
    assert psi <= 1e-5, f"{name}: max |ME - CS| heading {psi:.3g} rad"
    sonar = max_dev(me, g, [n for n in outputs(g) if n.startswith("sonar_")])
    assert sonar <= 1e-3, f"{name}: max |ME - CS| sonar {sonar:.3g} m"
    assert np.array_equal(me["target_visible"], g["target_visible"])
    assert np.array_equal(me["collisions"], g["collisions"])
    # the profile exercises what it is named for
    path = np.sum(np.hypot(np.diff(g["x"]), np.diff(g["y"])))
    assert path > 5.0 or np.ptp(g["z"]) > 3.0, f"{name}: the vehicle hardly moved"


def contact_times(res: np.ndarray) -> list[float]:
    """Times at which the collision count rises, one per new contact."""
    c = res["collisions"]
    return [float(res["time"][int(np.argmax(c >= k))]) for k in range(1, int(c[-1]) + 1)]


def test_wall_contacts_happen_at_the_same_time_in_me_and_cs(vehicle_fmu):
    g = golden("wall")
    assert g["collisions"][-1] == 2
    # CS at a communication step of one internal step resolves the contact to that step; the
    # trajectory is the golden one (tests/golden.rs checks 0.1 s against 1 s)
    cs = run(vehicle_fmu, "wall", "CoSimulation", step_size=0.01, output_interval=0.01)
    me_all = model_exchange(vehicle_fmu, "wall")  # event rows included (record_events)
    t_cs, t_me = contact_times(cs), contact_times(me_all)
    assert len(t_cs) == len(t_me) == 2, (t_cs, t_me)
    for a, b in zip(t_cs, t_me):
        assert abs(a - b) <= 0.01 + 1e-9, f"contact at {a} s (CS) vs {b} s (ME)"
        assert a >= b - 1e-9, "CS sees a contact at the end of the sub-step in which it happens"
    # the 1 s golden counts each contact at the next communication point
    assert contact_times(g) == [float(np.ceil(t)) for t in t_cs]
    me = on_grid(me_all, g["time"])
    before = g["time"] < t_me[0]
    assert max_dev(me[before], g[before], ("x", "y", "z")) <= 1e-5
    assert max_dev(me, g, ("x", "y", "z")) <= 0.05
    # stopped at the wall y = 0 by the sphere's radius 0.25 m, in both
    assert np.min(g["y"]) >= 0.25 - 1e-9 and np.min(me["y"]) >= 0.25 - 1e-6


def test_the_loop_under_me_follows_cs_within_5e_4_m(vehicle_fmu):
    g = golden("loop")
    me = on_grid(model_exchange(vehicle_fmu, "loop"), g["time"])
    pos = max_dev(me, g, ("x", "y", "z"))
    assert pos <= 5e-4, f"loop: max |ME - CS| position {pos:.3g} m"
    # a full loop: far out along the pool and back near the first waypoint (4, 6)
    assert np.max(g["x"]) > 24.0
    assert np.hypot(g["x"][-1] - 4.0, g["y"][-1] - 6.0) < 1.0
    assert g["collisions"][-1] == 0 and me["collisions"][-1] == 0


def test_me_passes_the_dead_zone_chatter_of_a_setpoint_back_to_zero(vehicle_fmu):
    """Issue 6's formerly failing case: the straight run's surge 0.4 back to exactly 0 at 30 s.
    The onboard controller's wanted force then hovers at the edge of the thrusters' dead zone
    (thrust 0 or 0.015 N); before the dead-zone bands were discrete modes, CVode stopped at
    39 s with "mxstep steps taken". Now each crossing of the edge is a state event.

    Tolerances: until the first crossing, position 1e-5 m as on the smooth profiles. Over 200 s,
    position 1e-3 m and heading 1e-4 rad (measured 3.5e-5 m and 1.4e-5 rad): in the chatter the
    force grazes the edge with ever shorter pulses of thrust, and whether a graze crosses is
    decided at the level of the integration error, so ME and CS (and ME at other tolerances: up
    to 1.3e-3 m at rtol 1e-12) settle the creep to rest differently; the vehicle moves 0.67 mm
    after 40 s in all."""
    sig = np.array(
        [(0.0, 0.4, 0.0, 0.0), (30.0, 0.4, 0.0, 0.0), (30.0, 0.0, 0.0, 0.0), (200.0, 0.0, 0.0, 0.0)],
        dtype=[(h, np.float64) for h in ("time", "u_setpoint", "w_setpoint", "r_setpoint")],
    )
    out = ["x", "y", "z", "psi", "u", "thrust_port", "thrust_stbd", "collisions"]
    common = dict(
        start_time=0.0, stop_time=200.0, input=sig, start_values=START, output=out, output_interval=1.0
    )
    cs = simulate_fmu(str(vehicle_fmu), fmi_type="CoSimulation", step_size=1.0, **common)
    me_all = simulate_fmu(
        str(vehicle_fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8, **common
    )
    assert me_all["time"][-1] == 200.0
    grid = np.arange(0.0, 201.0)
    me = on_grid(me_all, grid)
    # event rows (fmpy records each event before and after): the dead-zone crossings, no contact
    t_ev = np.unique(me_all["time"][np.abs(me_all["time"] - np.round(me_all["time"])) > 1e-9])
    assert 10 < len(t_ev) < 5000, f"{len(t_ev)} state events"  # measured 121
    assert 30.0 < t_ev[0] and t_ev[-1] < 60.0, (t_ev[0], t_ev[-1])
    assert me["collisions"][-1] == 0 and cs["collisions"][-1] == 0
    pos = np.sqrt((me["x"] - cs["x"]) ** 2 + (me["y"] - cs["y"]) ** 2 + (me["z"] - cs["z"]) ** 2)
    before = grid < t_ev[0]
    assert np.max(pos[before]) <= 1e-5, f"before the first crossing: {np.max(pos[before]):.3g} m"
    assert np.max(pos) <= 1e-3, f"max |ME - CS| position {np.max(pos):.3g} m"
    psi = max_dev(me, cs, ("psi",))
    assert psi <= 1e-4, f"max |ME - CS| heading {psi:.3g} rad"
    # it did run 10 m and stop: at rest with the thrusters idle in both
    assert np.hypot(cs["x"][-1] - cs["x"][0], cs["y"][-1] - cs["y"][0]) > 5.0
    for r in (me, cs):
        assert abs(r["u"][-1]) < 1e-6
        assert abs(r["thrust_port"][-1]) < 1e-9 and abs(r["thrust_stbd"][-1]) < 1e-9
