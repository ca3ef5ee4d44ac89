"""Whole systems through several masters: the `uris` master, the fmpy script, libcosim and ecos.

* URIS, Gauss-Seidel (controller, then vehicle): `uris run` and scripts/fmpy_master.py must give
  bit-identical trajectories over 1,000 steps with the same seeds.
* URIS, Jacobi: `uris run --algorithm jacobi`, libcosim and ecos (both Jacobi-like, see
  scripts/INTEROP.md) must give bit-identical trajectories too; libcosim has no observable t_0.
* The pythonfmu pair through `uris run` of an .ssd written here, against fmpy's loop with the same
  algorithm. pythonfmu binaries take libpython's symbols from the host process, so the master runs
  with libpython preloaded (scripts/INTEROP.md).
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest

import ecos_run
import libcosim_run
import systems
from fmpy_master import REPO, CoSimulation, Instance, run_uris

STEPS = 1000
SEED = 7
# Compared in every URIS comparison (more are compared when both sides have them).
KEY = [
    "vehicle.x", "vehicle.y", "vehicle.z", "vehicle.psi", "vehicle.u", "vehicle.w", "vehicle.r",
    "vehicle.sonar_0", "vehicle.sonar_down", "vehicle.target_visible", "vehicle.target_x",
    "vehicle.collisions", "controller.u_setpoint", "controller.w_setpoint", "controller.r_setpoint",
]  # fmt: skip


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {}
    for j, name in enumerate(header):
        text = [r[j] for r in body]
        lowered = {t.strip().lower() for t in text}
        if lowered <= {"true", "false"}:
            cols[name.strip()] = np.array([t.strip().lower() == "true" for t in text], dtype=float)
        else:
            cols[name.strip()] = np.array([float(t) for t in text])
    return cols


def as_columns(header, rows) -> dict[str, np.ndarray]:
    data = np.array([[float(v) for v in r] for r in rows])
    return {name: data[:, j] for j, name in enumerate(header)}


def master(uris_bin: Path, out: Path, *args: str, env=None) -> dict[str, np.ndarray]:
    r = subprocess.run(
        [str(uris_bin), "run", *args, "--output", str(out)], capture_output=True, text=True, env=env, timeout=600
    )
    assert r.returncode == 0, f"uris run {' '.join(args)} failed:\n{r.stdout}\n{r.stderr}"
    csvs = sorted(out.rglob("*.csv"))
    assert len(csvs) == 1, f"expected one CSV under {out}, found {csvs}"
    return read_csv(csvs[0])


def assert_same_trajectory(a: dict, b: dict, what: str, first_row_b: int = 0) -> None:
    common = sorted(set(a) & set(b) - {"time"})
    missing = [k for k in KEY if k not in common]
    assert not missing, f"{what}: columns missing on one side: {missing}"
    n = min(len(a["time"]), len(b["time"]) - first_row_b)
    assert n > 0
    np.testing.assert_array_equal(a["time"][:n], b["time"][first_row_b : first_row_b + n], err_msg=f"{what}: time")
    for k in common:
        x, y = a[k][:n], b[k][first_row_b : first_row_b + n]
        diff = np.flatnonzero(x != y)
        assert diff.size == 0, f"{what}: {k} first differs at row {diff[0]}: {x[diff[0]]!r} vs {y[diff[0]]!r}"


@pytest.fixture(scope="module")
def fmpy_gauss_seidel(vehicle_fmu, controller_fmu):
    header, rows = run_uris(STEPS, 1.0, SEED, vehicle_fmu=vehicle_fmu, controller_fmu=controller_fmu)
    return as_columns(header, rows)


def uris_args(vehicle_fmu: Path) -> list[str]:
    """The default system over STEPS steps of 1 s, with the archives the fmpy side uses."""
    return ["--fmu-dir", str(vehicle_fmu.parent), "--stop-time", str(float(STEPS)), "--step", "1", "--seed", str(SEED)]


def test_fmpy_master_and_uris_master_bit_identical(fmpy_gauss_seidel, uris_bin, vehicle_fmu, tmp_path):
    got = master(uris_bin, tmp_path / "gs", *uris_args(vehicle_fmu))
    assert len(got["time"]) == STEPS + 1
    assert_same_trajectory(fmpy_gauss_seidel, got, "fmpy (Gauss-Seidel) vs uris run")
    # the trajectory is not trivial
    assert np.ptp(fmpy_gauss_seidel["vehicle.x"]) > 1.0


@pytest.fixture(scope="module")
def uris_jacobi(uris_bin, vehicle_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("jacobi")
    return master(uris_bin, out, *uris_args(vehicle_fmu), "--algorithm", "jacobi")


@pytest.fixture(scope="module")
def fmpy_jacobi(vehicle_fmu, controller_fmu):
    s = systems.uris(SEED, vehicle_fmu, controller_fmu)
    insts = [Instance(n, c.fmu, c.start_values) for n, c in s.components.items()]
    header, rows = CoSimulation(insts, s.connections, order=s.order, algorithm="jacobi").run(
        0.0, 1.0, STEPS, s.outputs()
    )
    return as_columns(header, rows)


def test_libcosim_and_ecos_equal_fmpy_jacobi(fmpy_jacobi, fmpy_gauss_seidel, vehicle_fmu, controller_fmu, tmp_path):
    """The peers among themselves, whatever the master does."""
    s = systems.uris(SEED, vehicle_fmu, controller_fmu)
    header, rows = libcosim_run.run(s, 1.0, STEPS)
    lc = as_columns(header, rows)
    assert len(lc["time"]) == STEPS
    assert_same_trajectory(lc, fmpy_jacobi, "libcosim vs fmpy (Jacobi)", first_row_b=1)
    header, rows = ecos_run.run(s, 1.0, STEPS)
    ec = as_columns(header, rows)
    assert len(ec["time"]) == STEPS + 1
    assert_same_trajectory(ec, fmpy_jacobi, "ecos vs fmpy (Jacobi)")
    # the same through the SSP readers of both engines, from an .ssd of the same system
    ssd = systems.write_ssd(s, tmp_path / "ssp")
    types = s.variable_types()
    header, rows = libcosim_run.run_ssp(ssd, 1.0, STEPS, s.outputs(), types)
    assert_same_trajectory(as_columns(header, rows), fmpy_jacobi, "libcosim (.ssd) vs fmpy (Jacobi)", first_row_b=1)
    header, rows = ecos_run.run_ssp(ssd.parent, 1.0, STEPS, s.outputs(), types)
    assert_same_trajectory(as_columns(header, rows), fmpy_jacobi, "ecos (.ssd) vs fmpy (Jacobi)")
    # Jacobi and Gauss-Seidel really differ, so these comparisons can tell the data flows apart
    assert np.any(fmpy_jacobi["vehicle.x"] != fmpy_gauss_seidel["vehicle.x"])
    assert np.ptp(fmpy_jacobi["vehicle.x"]) > 1.0


def test_fmpy_jacobi_equals_uris_jacobi(uris_jacobi, fmpy_jacobi):
    assert_same_trajectory(fmpy_jacobi, uris_jacobi, "fmpy (Jacobi) vs uris run --algorithm jacobi")


def test_libcosim_equals_uris_jacobi(uris_jacobi, vehicle_fmu, controller_fmu):
    header, rows = libcosim_run.run(systems.uris(SEED, vehicle_fmu, controller_fmu), 1.0, STEPS)
    # libcosim's rows start at t_1
    assert_same_trajectory(as_columns(header, rows), uris_jacobi, "libcosim vs uris run --algorithm jacobi", 1)


def test_ecos_equals_uris_jacobi(uris_jacobi, vehicle_fmu, controller_fmu):
    header, rows = ecos_run.run(systems.uris(SEED, vehicle_fmu, controller_fmu), 1.0, STEPS)
    assert_same_trajectory(as_columns(header, rows), uris_jacobi, "ecos vs uris run --algorithm jacobi")


def test_fmpy_master_cli_writes_the_csv(vehicle_fmu, controller_fmu, fmpy_gauss_seidel, tmp_path):
    out = tmp_path / "cli.csv"
    r = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "fmpy_master.py"), "--steps", "50", "--step", "1",
         "--seed", str(SEED), "--out", str(out), "--vehicle", str(vehicle_fmu), "--controller", str(controller_fmu)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    got = read_csv(out)
    assert len(got["time"]) == 51
    for k in KEY:
        np.testing.assert_array_equal(got[k], fmpy_gauss_seidel[k][:51], err_msg=k)


def libpython() -> str:
    path = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("LDLIBRARY")
    assert path.is_file() and ".so" in path.name, (
        f"pythonfmu FMUs need a shared libpython to run in a native master; {path} is not one"
    )
    return str(path)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_uris_master_runs_pythonfmu_fmus_like_fmpy(pythonfmu_pair, uris_bin, tmp_path, algorithm):
    s = systems.source_lag(pythonfmu_pair["SignalSource"], pythonfmu_pair["FirstOrderLag"], 2.0, 1.5)
    ssd = systems.write_ssd(s, tmp_path / "ssp")
    env = dict(os.environ, LD_PRELOAD=libpython())
    got = master(uris_bin, tmp_path / "out", str(ssd), "--stop-time", "20", "--step", "0.5",
                 "--algorithm", algorithm, env=env)  # fmt: skip
    insts = [Instance(n, c.fmu, c.start_values) for n, c in s.components.items()]
    header, rows = CoSimulation(insts, s.connections, order=s.order, algorithm=algorithm).run(
        0.0, 0.5, 40, [("source", "y"), ("lag", "y")]
    )
    want = as_columns(header, rows)
    for k in ("source.y", "lag.y"):
        assert k in got, f"uris run CSV has no column {k}: {sorted(got)}"
    np.testing.assert_array_equal(got["time"], want["time"])
    np.testing.assert_array_equal(got["source.y"], want["source.y"])
    np.testing.assert_array_equal(got["lag.y"], want["lag.y"])
    if algorithm == "jacobi":
        # and libcosim, reading the same .ssd (its rows start at t_1)
        _, rows = libcosim_run.run_ssp(ssd, 0.5, 40, [("source", "y"), ("lag", "y")], s.variable_types())
        lc = np.array(rows)
        np.testing.assert_array_equal(lc[:, 0], got["time"][1:])
        np.testing.assert_array_equal(lc[:, 1], got["source.y"][1:])
        np.testing.assert_array_equal(lc[:, 2], got["lag.y"][1:])
