#!/usr/bin/env python3
"""Run a system of FMUs under libcosim (Open Simulation Platform) through libcosimpy, fixed step.

libcosim's fixed-step algorithm is Jacobi-like (see scripts/INTEROP.md): in each step every slave
steps from t_n with the inputs it received at t_n, and the connections are transferred after all
slaves have stepped. So it is to be compared with a Jacobi master, not with Gauss-Seidel.

Two ways in:
  * `run(system, ...)`: builds the execution from a `systems.System` (slaves, typed connections,
    initial values) through the libcosimpy API;
  * `run_ssp(path, ...)`: lets libcosim read the SSP itself (`SystemStructure.ssd`, its directory or
    an `.ssp` archive; inline parameter bindings are applied).

Both return (header, rows) with one row per communication point t_1 .. t_N: libcosim initializes
the slaves inside the first `step()`, so no values are observable at t_0.

CLI:  scripts/libcosim_run.py uris --steps 1000 --step 1 --seed 1 --out results/libcosim.csv
      scripts/libcosim_run.py ssp path/to/SystemStructure.ssd --steps 10 --step 0.5 --out x.csv
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Sequence

sys.path.insert(0, str(Path(__file__).resolve().parent))

import systems  # noqa: E402
from engine_cli import engine_main  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

NS = 1_000_000_000


def _nanos(seconds: float) -> int:
    ns = round(seconds * NS)
    if ns <= 0 or abs(ns / NS - seconds) > 1e-15 * max(1.0, seconds):
        raise ValueError(f"step {seconds!r} s is not a whole number of nanoseconds (libcosim's time unit)")
    return ns


class _Recorder:
    """Reads the recorded variables through a last-value observer."""

    def __init__(self, execution: CosimExecution, index: dict[str, int], types, record):
        self.observer = CosimObserver.create_last_value()
        execution.add_observer(self.observer)
        self.execution, self.index, self.record = execution, index, list(record)
        self.groups: dict[tuple[str, str], list[tuple[int, int]]] = {}
        for col, (comp, var) in enumerate(self.record):
            ty, vr, _ = types[comp][var]
            self.groups.setdefault((comp, ty), []).append((col, vr))

    def sample(self) -> list:
        row = [None] * len(self.record)
        for (comp, ty), cols in self.groups.items():
            vrs = [vr for _, vr in cols]
            i = self.index[comp]
            if ty == "Real":
                vals = self.observer.last_real_values(i, vrs)
            elif ty in ("Integer", "Enumeration"):
                vals = self.observer.last_integer_values(i, vrs)
            elif ty == "Boolean":
                vals = [bool(v) for v in self.observer.last_boolean_values(i, vrs)]
            else:
                vals = [v.decode() for v in self.observer.last_string_values(i, vrs)]
            for (col, _), v in zip(cols, vals):
                row[col] = v
        return row


def _step_all(execution: CosimExecution, recorder: _Recorder, step_ns: int, steps: int):
    rows = []
    for n in range(1, steps + 1):
        if not execution.step():
            raise RuntimeError(f"libcosim: step {n} (to t = {n * step_ns / NS}) failed")
        t = execution.status().current_time
        if t != n * step_ns:
            raise RuntimeError(f"libcosim: expected time {n * step_ns} ns after step {n}, got {t}")
        rows.append([t / NS] + recorder.sample())
    return rows


def run(
    system: systems.System,
    step: float,
    steps: int,
    record: Sequence[tuple[str, str]] | None = None,
    log_level: CosimLogLevel = CosimLogLevel.WARNING,
) -> tuple[list[str], list[list]]:
    log_output_level(log_level)
    step_ns = _nanos(step)
    types = system.variable_types()
    record = list(record) if record is not None else system.outputs()
    ex = CosimExecution.from_step_size(step_ns)
    index = {}
    for name, comp in system.components.items():
        i = ex.add_local_slave(CosimLocalSlave(fmu_path=str(Path(comp.fmu).resolve()), instance_name=name))
        if i < 0:
            raise RuntimeError(f"libcosim: cannot load {comp.fmu} as {name}")
        index[name] = i
        for var, value in comp.start_values.items():
            ty, vr, _ = types[name][var]
            ok = {
                "Real": lambda: ex.real_initial_value(i, vr, float(value)),
                "Integer": lambda: ex.integer_initial_value(i, vr, int(value)),
                "Boolean": lambda: ex.boolean_initial_value(i, vr, bool(value)),
                "String": lambda: ex.string_initial_value(i, vr, str(value)),
            }[ty]()
            if not ok:
                raise RuntimeError(f"libcosim: cannot set initial value {name}.{var} = {value!r}")
    for s, o, d, inp in system.connections:
        ty, vo, _ = types[s][o]
        _, vi, _ = types[d][inp]
        connect = {
            "Real": ex.connect_real_variables,
            "Integer": ex.connect_integer_variables,
            "Boolean": ex.connect_boolean_variables,
            "String": ex.connect_string_variables,
        }[ty]
        connect(index[s], vo, index[d], vi)
    recorder = _Recorder(ex, index, types, record)
    rows = _step_all(ex, recorder, step_ns, steps)
    return ["time"] + [f"{c}.{v}" for c, v in record], rows


def run_ssp(
    path: Path,
    step: float,
    steps: int,
    record: Sequence[tuple[str, str]],
    types: dict,
    log_level: CosimLogLevel = CosimLogLevel.WARNING,
) -> tuple[list[str], list[list]]:
    """libcosim reads the SSP; `types` maps component -> variable -> (type, vr, causality)."""
    log_output_level(log_level)
    step_ns = _nanos(step)
    ex = CosimExecution.from_ssp_file(str(path), step_size=step_ns)
    index = {info.name.decode(): info.index for info in ex.slave_infos()}
    recorder = _Recorder(ex, index, types, record)
    rows = _step_all(ex, recorder, step_ns, steps)
    return ["time"] + [f"{c}.{v}" for c, v in record], rows


def main(argv: Sequence[str] | None = None) -> int:
    return engine_main(
        argv,
        description=__doc__.split("\n\n")[0],
        engine="libcosim",
        run=run,
        run_ssp=run_ssp,
        ssp_help="with `ssp`: the .ssd, its directory or an .ssp",
        ssp_ok=lambda path: True,
        ssp_error="`ssp` needs the path of a SystemStructure.ssd or its directory",
    )


if __name__ == "__main__":
    sys.exit(main())
