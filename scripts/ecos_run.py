#!/usr/bin/env python3
"""Run a system of FMUs under ecos through ecospy, fixed step.

ecos offers one algorithm, `fixed_step_algorithm` (optionally stepping the instances in parallel
with TBB; it needs Debian's libtbb12). Its data flow is Jacobi-like (see scripts/INTEROP.md): all
instances step from t_n on inputs received at t_n, then the connections are transferred, so its
results are to be compared with a Jacobi master.

Two ways in:
  * `run(system, ...)`: builds an `EcosSimulationStructure` from a `systems.System` (models,
    typed connections, one parameter set applied at `init`);
  * `run_ssp(path, ...)`: ecos reads the SSP (the directory holding `SystemStructure.ssd`, or an
    `.ssp` archive; a bare `.ssd` path is not accepted). Inline parameter sets are applied only
    when `init` names them: `systems.write_ssd` names every component's set `initial`.

Both return (header, rows) with one row per communication point t_0 .. t_N (ecos initializes in
`init`, so t_0 is observable).

CLI:  scripts/ecos_run.py uris --steps 1000 --step 1 --seed 1 --out results/ecos.csv
      scripts/ecos_run.py ssp path/to/ssd-directory --steps 10 --step 0.5 --out x.csv
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Sequence

sys.path.insert(0, str(Path(__file__).resolve().parent))

import systems  # noqa: E402
from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure  # noqa: E402
from engine_cli import engine_main  # noqa: E402


def _getter(sim: EcosSimulation, ty: str):
    return {
        "Real": sim.get_real,
        "Integer": sim.get_integer,
        "Enumeration": sim.get_integer,
        "Boolean": sim.get_bool,
        "String": sim.get_string,
    }[ty]


def _simulate(sim: EcosSimulation, types, record, steps: int, step: float, parameter_set: str | None):
    getters = [(_getter(sim, types[c][v][0]), f"{c}::{v}") for c, v in record]
    if not sim.init(0.0, parameter_set):
        raise RuntimeError(f"ecos: init failed: {EcosLib.get_last_error()}")
    try:
        rows = [[sim.get_time()] + [g(ident) for g, ident in getters]]
        for _ in range(steps):
            t = sim.step()
            rows.append([t] + [g(ident) for g, ident in getters])
        return rows
    finally:
        sim.terminate()


def run(
    system: systems.System,
    step: float,
    steps: int,
    record: Sequence[tuple[str, str]] | None = None,
    log_level: str = "warn",
) -> tuple[list[str], list[list]]:
    EcosLib.set_log_level(log_level)
    types = system.variable_types()
    record = list(record) if record is not None else system.outputs()
    structure = EcosSimulationStructure()
    params: dict[str, object] = {}
    for name, comp in system.components.items():
        structure.add_model(name, str(Path(comp.fmu).resolve()))
        for var, value in comp.start_values.items():
            ty = types[name][var][0]
            params[f"{name}::{var}"] = {"Real": float, "Integer": int, "Boolean": bool, "String": str}[ty](value)
    connect = {
        "Real": structure.make_real_connection,
        "Integer": structure.make_int_connection,
        "Boolean": structure.make_bool_connection,
        "String": structure.make_string_connection,
    }
    for s, o, d, i in system.connections:
        connect[types[s][o][0]](f"{s}::{o}", f"{d}::{i}")
    if params:
        structure.add_parameter_set(systems.PARAMETER_SET, params)
    with EcosSimulation(structure=structure, step_size=step) as sim:
        rows = _simulate(sim, types, record, steps, step, systems.PARAMETER_SET if params else None)
    structure.free()
    return ["time"] + [f"{c}.{v}" for c, v in record], rows


def run_ssp(
    path: Path,
    step: float,
    steps: int,
    record: Sequence[tuple[str, str]],
    types: dict,
    parameter_set: str | None = systems.PARAMETER_SET,
    log_level: str = "warn",
) -> tuple[list[str], list[list]]:
    EcosLib.set_log_level(log_level)
    with EcosSimulation(ssp_path=str(path), step_size=step) as sim:
        rows = _simulate(sim, types, record, steps, step, parameter_set)
    return ["time"] + [f"{c}.{v}" for c, v in record], rows


def main(argv: Sequence[str] | None = None) -> int:
    return engine_main(
        argv,
        description=__doc__.split("\n\n")[0],
        engine="ecos",
        run=run,
        run_ssp=run_ssp,
        ssp_help="with `ssp`: directory of SystemStructure.ssd, or .ssp",
        ssp_ok=lambda path: path.is_dir(),
        ssp_error="`ssp` needs the directory holding SystemStructure.ssd",
    )


if __name__ == "__main__":
    sys.exit(main())
