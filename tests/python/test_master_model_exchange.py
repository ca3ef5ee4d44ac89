"""The master's own Model Exchange integration (`uris run --interface me`, dopri5) against fmpy's
CVode on the same vehicle FMU, golden profiles and settings (rtol 1e-8, atol = rtol x nominal),
with the tolerances test_golden.py holds CVode to against Co-Simulation:

- smooth profiles (straight, turn, dive): position 1e-5 m and heading 1e-5 rad at every second,
  sonars 1e-3 m, the same target visibility and collision count;
- wall: positions 1e-5 m before the first contact, 0.05 m after, the same contacts;
- loop: position 5e-4 m.

Two adaptive integrators of the same hybrid model: both resolve the same time events (sensor
samples), state events (thruster dead-zone bands) and input events (set-point changes).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_golden import GOLDEN, golden, max_dev, model_exchange, on_grid, outputs, stop_time

PREFIX = "uris_vehicle."


def master_me(uris_bin: Path, fmu: Path, name: str, out: Path) -> np.ndarray:
    cmd = [
        str(uris_bin), "run", str(fmu), "--input", str(GOLDEN / "profiles" / f"{name}.csv"),
        "--start-time", "0", "--stop-time", f"{stop_time(name):g}", "--step", "1", "--seed", "1",
        "--param", "uris_vehicle.sonar_noise_sd=0", "--param", "uris_vehicle.camera_noise_rel=0",
        "--interface", "me", "--solver", "dopri5", "--rtol", "1e-8", "--verbosity", "error",
        "-o", str(out),
    ]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    assert "component uris_vehicle: Model Exchange, dopri5 rtol 1e-8" in r.stdout, r.stdout
    path = out / "episode_1.csv"
    header = path.read_text().splitlines()[0].split(",")
    names = [n[len(PREFIX) :] if n.startswith(PREFIX) else n for n in header]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return np.rec.fromarrays(data.T, names=names)


@pytest.mark.parametrize("name", ["straight", "turn", "dive"])
def test_master_dopri5_and_fmpy_cvode_agree_within_1e_5_m(uris_bin, vehicle_fmu, tmp_path, name):
    g = golden(name)
    ours = master_me(uris_bin, vehicle_fmu, name, tmp_path / name)
    assert np.array_equal(ours["time"], g["time"])
    cvode = on_grid(model_exchange(vehicle_fmu, name), g["time"])
    pos = max_dev(ours, cvode, ("x", "y", "z"))
    assert pos <= 1e-5, f"{name}: max |dopri5 - CVode| position {pos:.3g} m"
    psi = max_dev(ours, cvode, ("psi",))
    assert psi <= 1e-5, f"{name}: max |dopri5 - CVode| heading {psi:.3g} rad"
    sonar = max_dev(ours, cvode, [n for n in outputs(g) if n.startswith("sonar_")])
    assert sonar <= 1e-3, f"{name}: max |dopri5 - CVode| sonar {sonar:.3g} m"
    assert np.array_equal(ours["target_visible"], cvode["target_visible"])
    assert np.array_equal(ours["collisions"], cvode["collisions"])


def test_master_dopri5_and_fmpy_cvode_agree_on_the_loop(uris_bin, vehicle_fmu, tmp_path):
    g = golden("loop")
    ours = master_me(uris_bin, vehicle_fmu, "loop", tmp_path / "loop")
    cvode = on_grid(model_exchange(vehicle_fmu, "loop"), g["time"])
    pos = max_dev(ours, cvode, ("x", "y", "z"))
    assert pos <= 5e-4, f"loop: max |dopri5 - CVode| position {pos:.3g} m"
    assert ours["collisions"][-1] == 0 and cvode["collisions"][-1] == 0


def test_master_dopri5_and_fmpy_cvode_agree_on_the_wall_run(uris_bin, vehicle_fmu, tmp_path):
    g = golden("wall")
    ours = master_me(uris_bin, vehicle_fmu, "wall", tmp_path / "wall")
    cvode = on_grid(model_exchange(vehicle_fmu, "wall"), g["time"])
    assert np.array_equal(ours["collisions"], cvode["collisions"])
    assert ours["collisions"][-1] == 2
    before = ours["time"] < ours["time"][int(np.argmax(ours["collisions"] >= 1))] - 1.0
    assert max_dev(ours[before], cvode[before], ("x", "y", "z")) <= 1e-5
    assert max_dev(ours, cvode, ("x", "y", "z")) <= 0.05
