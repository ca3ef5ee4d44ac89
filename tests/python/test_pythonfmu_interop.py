"""Third-party FMUs (built by pythonfmu from tests/python/fmus) under every engine we have.

The system: SignalSource.y -> FirstOrderLag.u, fixed step. The lag integrates exactly for an input
held over the step, so its trajectory depends only on which source value each engine hands it at
each communication point: with Jacobi the value at t_n, with Gauss-Seidel (source first) the value
at t_{n+1}. Both sequences are also computed here in closed form, independently of any engine.

Tolerances. Every engine calls the same Python code with the same doubles, so with a step that is
exact in binary and in nanoseconds (0.5 s) the results must be bit-identical, and the tests say so.
libcosim keeps time as integer nanoseconds and passes t = n*h_ns/1e9 to the FMU, while fmpy computes
t0 + n*h; for h = 0.1 s these differ in the last bit (e.g. 0.30000000000000004 vs 0.3), which moves
sin(omega*t) by about 1e-16: that case is compared with an absolute tolerance of 1e-12, far below
any error that a wrong data flow causes (those are of order 1e-2 here).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

import ecos_run
import libcosim_run
import systems
from fmpy_master import CoSimulation, Instance

AMPLITUDE, OMEGA, OFFSET, TAU = 2.0, 0.5, 0.25, 1.5
RECORD = [("source", "y"), ("lag", "y")]


def system(pair) -> systems.System:
    return systems.source_lag(pair["SignalSource"], pair["FirstOrderLag"], AMPLITUDE, TAU)


def closed_form(h: float, n_steps: int, gauss_seidel: bool) -> np.ndarray:
    """rows (t, source y, lag y) for t_0..t_N; the lag's input over [t_n, t_n+1] is y(t_n) (Jacobi)
    or y(t_n+1) (Gauss-Seidel)."""
    y = lambda t: OFFSET + AMPLITUDE * math.sin(OMEGA * t)  # noqa: E731
    x, rows = 0.0, [(0.0, y(0.0), 0.0)]
    for n in range(n_steps):
        u = y((n + 1) * h) if gauss_seidel else y(n * h)
        x = u + (x - u) * math.exp(-h / TAU)
        rows.append(((n + 1) * h, y((n + 1) * h), x))
    return np.array(rows)


def fmpy_loop(pair, h: float, n: int, algorithm: str) -> np.ndarray:
    s = system(pair)
    insts = [Instance(name, c.fmu, c.start_values) for name, c in s.components.items()]
    _, rows = CoSimulation(insts, s.connections, order=s.order, algorithm=algorithm).run(0.0, h, n, RECORD)
    return np.array(rows, dtype=float)


def test_fmpy_loop_follows_the_closed_form_of_each_algorithm(pythonfmu_pair):
    for algorithm, gs in (("jacobi", False), ("gauss-seidel", True)):
        got = fmpy_loop(pythonfmu_pair, 0.5, 40, algorithm)
        want = closed_form(0.5, 40, gs)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-14, err_msg=algorithm)
    # and the two algorithms really differ, so the comparisons below can tell them apart
    jac, gs = fmpy_loop(pythonfmu_pair, 0.5, 40, "jacobi"), fmpy_loop(pythonfmu_pair, 0.5, 40, "gauss-seidel")
    assert np.max(np.abs(jac[:, 2] - gs[:, 2])) > 1e-2


def test_simulate_fmu_chain_equals_jacobi_loop(pythonfmu_pair):
    """fmpy's simulate_fmu of the source, fed as the input signal of the lag's simulate_fmu: fmpy
    sets the input at t_n before each doStep(t_n, h), which is the Jacobi data flow."""
    h, n = 0.5, 40
    src = simulate_fmu(
        str(pythonfmu_pair["SignalSource"]),
        stop_time=n * h,
        step_size=h,
        output_interval=h,
        start_values={"amplitude": AMPLITUDE},
        output=["y"],
    )
    inp = np.array(list(zip(src["time"], src["y"])), dtype=[("time", np.float64), ("u", np.float64)])
    lag = simulate_fmu(
        str(pythonfmu_pair["FirstOrderLag"]),
        stop_time=n * h,
        step_size=h,
        output_interval=h,
        start_values={"time_constant": TAU},
        input=inp,
        output=["y"],
    )
    got = np.column_stack([src["time"], src["y"], lag["y"]])
    np.testing.assert_array_equal(got, fmpy_loop(pythonfmu_pair, h, n, "jacobi"))


def test_libcosim_equals_fmpy_jacobi_bit_for_bit(pythonfmu_pair):
    h, n = 0.5, 40
    _, rows = libcosim_run.run(system(pythonfmu_pair), h, n, RECORD)
    # libcosim initializes inside its first step: rows are t_1..t_N
    np.testing.assert_array_equal(np.array(rows), fmpy_loop(pythonfmu_pair, h, n, "jacobi")[1:])


def test_libcosim_reads_the_ssd_and_its_parameters(pythonfmu_pair, tmp_path):
    h, n = 0.5, 20
    s = system(pythonfmu_pair)
    ssd = systems.write_ssd(s, tmp_path / "ssp")
    _, rows = libcosim_run.run_ssp(ssd, h, n, RECORD, s.variable_types())
    # amplitude and time constant come from the .ssd's parameter bindings
    np.testing.assert_array_equal(np.array(rows), closed_form(h, n, gauss_seidel=False)[1:])


def test_libcosim_with_a_step_of_0_1_agrees_within_1e_12(pythonfmu_pair):
    h, n = 0.1, 100
    _, rows = libcosim_run.run(system(pythonfmu_pair), h, n, RECORD)
    got, want = np.array(rows), fmpy_loop(pythonfmu_pair, h, n, "jacobi")[1:]
    np.testing.assert_allclose(got[:, 0], want[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[:, 1:], want[:, 1:], rtol=0, atol=1e-12)


def test_ecos_equals_fmpy_jacobi_bit_for_bit(pythonfmu_pair):
    h, n = 0.5, 40
    _, rows = ecos_run.run(system(pythonfmu_pair), h, n, RECORD)
    np.testing.assert_array_equal(np.array(rows), fmpy_loop(pythonfmu_pair, h, n, "jacobi"))


def test_ecos_reads_the_ssp_directory_and_its_parameters(pythonfmu_pair, tmp_path):
    h, n = 0.5, 20
    s = system(pythonfmu_pair)
    ssd = systems.write_ssd(s, tmp_path / "ssp")
    _, rows = ecos_run.run_ssp(ssd.parent, h, n, RECORD, s.variable_types())
    np.testing.assert_array_equal(np.array(rows), closed_form(h, n, gauss_seidel=False))


def test_read_ssd_round_trips_the_system(pythonfmu_pair, tmp_path):
    s = system(pythonfmu_pair)
    back = systems.read_ssd(systems.write_ssd(s, tmp_path / "ssp"))
    assert back.connections == s.connections
    assert {k: c.start_values for k, c in back.components.items()} == {
        k: c.start_values for k, c in s.components.items()
    }
    assert {k: c.fmu.resolve() for k, c in back.components.items()} == {
        k: c.fmu.resolve() for k, c in s.components.items()
    }


def _uris_env(**extra: str) -> dict[str, str]:
    """The environment of a user who runs `uris` from this venv: its python3 first on PATH,
    no LD_PRELOAD, no PYTHONPATH."""
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env.update(extra)
    return env


def test_uris_runs_pythonfmu_fmus_without_ld_preload(pythonfmu_pair, uris_bin, tmp_path):
    h, n = 0.5, 20
    ssd = systems.write_ssd(system(pythonfmu_pair), tmp_path / "ssp")
    out = tmp_path / "out"
    args = [str(uris_bin), "run", str(ssd), "--algorithm", "jacobi", "--step", str(h),
            "--stop-time", str(h * n), "--variables", "source.y,lag.y", "-o", str(out)]
    r = subprocess.run(args, capture_output=True, text=True, env=_uris_env())
    assert r.returncode == 0, r.stderr
    rows = np.loadtxt(out / "episode_1.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(rows, closed_form(h, n, gauss_seidel=False))
    # With --python naming an interpreter that does not exist, the error says what failed.
    r = subprocess.run(args + ["--python", str(tmp_path / "no-python")], capture_output=True,
                       text=True, env=_uris_env())
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uris: error: "), r.stderr
    assert "no-python" in lines[0] and "Python runtime" in lines[0], r.stderr
