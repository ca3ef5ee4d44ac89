#!/usr/bin/env python3
"""Fixed-step co-simulation of FMI 2.0 Co-Simulation FMUs with fmpy's low-level `FMU2Slave` API.

Two layers:

* `CoSimulation`: any set of FMUs, connections output -> input (Real, Integer, Boolean), start
  values, and one of two fixed-step algorithms over the communication points t_n = t0 + n*h:
    - Gauss-Seidel, in a given order: before an instance steps from t_n, its inputs are set from
      the *current* outputs of their sources, so an instance later in the order sees the outputs
      its predecessors computed for t_{n+1};
    - Jacobi: all inputs are set from the outputs at t_n, then every instance steps.
  It records the chosen variables at t0 (after initialization) and after every step.

* `run_uris`: the URIS system of the project (controller stepped first, then vehicle), as the
  `uris` master runs it, writing a CSV. Per step n (t = t0 + n*h):
    1. controller inputs <- vehicle outputs at t;  controller.doStep(t, h)
    2. vehicle inputs <- controller outputs;       vehicle.doStep(t, h)
    3. record.

CLI:  scripts/fmpy_master.py --steps 1000 --step 1 --seed 1 --out results/fmpy.csv

Floats are written with `repr`, the shortest text that reads back to the same double, so two CSVs
of bit-identical trajectories compare equal after parsing.
"""

from __future__ import annotations

import argparse
import csv
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

sys.path.insert(0, str(Path(__file__).resolve().parent))

from systems import CONTROLLER_FMU, REPO, SENSORS, SETPOINTS, VEHICLE_FMU, uris  # noqa: E402,F401

class FmuError(RuntimeError):
    """An FMU call failed; the message names the instance, the call and the time."""


@dataclass
class Instance:
    """One FMU instance driven through `FMU2Slave`."""

    name: str
    fmu: Path
    start_values: dict[str, object] = field(default_factory=dict)
    log: bool = False

    def __post_init__(self) -> None:
        self.fmu = Path(self.fmu)
        if not self.fmu.is_file():
            raise FileNotFoundError(f"{self.name}: no FMU at {self.fmu}")
        self.md = read_model_description(str(self.fmu))
        if self.md.coSimulation is None:
            raise ValueError(f"{self.name}: {self.fmu} has no Co-Simulation interface")
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(str(self.fmu))
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        self.messages: list[str] = []

    def variable(self, name: str):
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"{self.name}: no variable {name!r} in {self.fmu.name}") from None

    # -- life cycle ------------------------------------------------------------------------

    def instantiate(self, start_time: float) -> None:
        self.slave.instantiate(loggingOn=self.log)
        self.slave.setupExperiment(startTime=start_time)
        for name, value in self.start_values.items():
            self.set([name], [value])
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def terminate(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()

    def cleanup(self) -> None:
        shutil.rmtree(self.unzipdir, ignore_errors=True)

    # -- values ------------------------------------------------------------------------------

    def get(self, names: Sequence[str]) -> list:
        """Values of `names`, read with one get call per type."""
        groups: dict[str, list[tuple[int, int]]] = {}
        for k, n in enumerate(names):
            v = self.variable(n)
            groups.setdefault(v.type, []).append((k, v.valueReference))
        out: list = [None] * len(names)
        for ty, items in groups.items():
            vrs = [vr for _, vr in items]
            if ty == "Real":
                values = self.slave.getReal(vrs)
            elif ty in ("Integer", "Enumeration"):
                values = self.slave.getInteger(vrs)
            elif ty == "Boolean":
                values = [bool(b) for b in self.slave.getBoolean(vrs)]
            elif ty == "String":
                values = [b.decode("utf-8") for b in self.slave.getString(vrs)]
            else:
                raise TypeError(f"{self.name}: unsupported type {ty}")
            for (k, _), value in zip(items, values):
                out[k] = value
        return out

    def set(self, names: Sequence[str], values: Sequence) -> None:
        for n, value in zip(names, values):
            v = self.variable(n)
            vr = [v.valueReference]
            if v.type == "Real":
                self.slave.setReal(vr, [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                self.slave.setInteger(vr, [int(value)])
            elif v.type == "Boolean":
                self.slave.setBoolean(vr, [bool(value)])
            elif v.type == "String":
                self.slave.setString(vr, [str(value)])
            else:
                raise TypeError(f"{self.name}.{n}: unsupported type {v.type}")


class _Transfer:
    """A connection resolved to value references and typed get/set calls."""

    def __init__(self, src: Instance, out: str, dst: Instance, inp: str):
        vo, vi = src.variable(out), dst.variable(inp)
        if vo.type != vi.type:
            raise TypeError(
                f"connection {src.name}.{out} ({vo.type}) -> {dst.name}.{inp} ({vi.type}): types differ"
            )
        self.src, self.dst, self.type = src, dst, vo.type
        self.out_vr, self.in_vr = [vo.valueReference], [vi.valueReference]
        getter, setter = {
            "Real": ("getReal", "setReal"),
            "Integer": ("getInteger", "setInteger"),
            "Boolean": ("getBoolean", "setBoolean"),
        }.get(vo.type, (None, None))
        if getter is None:
            raise TypeError(f"connection of type {vo.type} is not supported")
        self._get = getattr(src.slave, getter)
        self._set = getattr(dst.slave, setter)

    def read(self):
        return self._get(self.out_vr)

    def write(self, values) -> None:
        self._set(self.in_vr, values)


class CoSimulation:
    """A fixed-step co-simulation of several FMU instances (see the module docstring)."""

    def __init__(
        self,
        instances: Iterable[Instance],
        connections: Iterable[tuple[str, str, str, str]],
        order: Sequence[str] | None = None,
        algorithm: str = "gauss-seidel",
    ):
        self.instances = {i.name: i for i in instances}
        if algorithm not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"unknown algorithm {algorithm!r}")
        self.algorithm = algorithm
        self.order = list(order) if order is not None else list(self.instances)
        if sorted(self.order) != sorted(self.instances):
            raise ValueError(f"order {self.order} must name every instance once")
        self.transfers = [
            _Transfer(self.instances[s], o, self.instances[d], i) for s, o, d, i in connections
        ]
        self._into = {name: [t for t in self.transfers if t.dst.name == name] for name in self.instances}

    def run(
        self,
        start_time: float,
        step: float,
        steps: int,
        record: Sequence[tuple[str, str]],
    ) -> tuple[list[str], list[list]]:
        """Runs `steps` steps of size `step`; returns (header, rows) with `time` first."""
        header = ["time"] + [f"{i}.{v}" for i, v in record]
        by_instance: dict[str, list[str]] = {}
        for i, v in record:
            self.instances[i].variable(v)
            by_instance.setdefault(i, []).append(v)

        def sample(t: float) -> list:
            values = {i: dict(zip(vs, self.instances[i].get(vs))) for i, vs in by_instance.items()}
            return [t] + [values[i][v] for i, v in record]

        started = []
        try:
            for inst in self.instances.values():
                inst.instantiate(start_time)
                started.append(inst)
            rows = [sample(start_time)]
            for n in range(steps):
                t = start_time + n * step
                if self.algorithm == "jacobi":
                    pending = [(tr, tr.read()) for tr in self.transfers]
                    for tr, value in pending:
                        tr.write(value)
                for name in self.order:
                    if self.algorithm == "gauss-seidel":
                        for tr in self._into[name]:
                            tr.write(tr.read())
                    self._do_step(self.instances[name], t, step)
                rows.append(sample(start_time + (n + 1) * step))
            return header, rows
        finally:
            for inst in started:
                try:
                    inst.terminate()
                except Exception:  # noqa: BLE001 - a failed terminate must not hide the first error
                    pass
            for inst in self.instances.values():
                inst.cleanup()

    @staticmethod
    def _do_step(inst: Instance, t: float, h: float) -> None:
        try:
            inst.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except Exception as e:  # fmpy raises FMICallException with the status
            raise FmuError(f"{inst.name}: fmi2DoStep at t = {t!r} failed: {e}") from e


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in rows:
            w.writerow([_text(v) for v in row])


def _text(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def outputs_of(inst: Instance) -> list[str]:
    return [v.name for v in inst.md.modelVariables if v.causality == "output"]


def run_uris(
    steps: int,
    step: float = 1.0,
    seed: int = 1,
    out: Path | None = None,
    vehicle_fmu: Path = VEHICLE_FMU,
    controller_fmu: Path = CONTROLLER_FMU,
    vehicle_params: dict | None = None,
    controller_params: dict | None = None,
    start_time: float = 0.0,
    record: Sequence[tuple[str, str]] | None = None,
) -> tuple[list[str], list[list]]:
    """The URIS system, controller then vehicle (Gauss-Seidel); returns (header, rows).

    Start values are those of the default system (systems/uris.ssd), `seed` set on both FMUs,
    then `vehicle_params` / `controller_params`."""
    system = uris(seed, vehicle_fmu, controller_fmu)
    vehicle = Instance("vehicle", vehicle_fmu, {**system.components["vehicle"].start_values, **(vehicle_params or {})})
    controller = Instance(
        "controller", controller_fmu, {**system.components["controller"].start_values, **(controller_params or {})}
    )
    if record is None:
        record = [("vehicle", v) for v in outputs_of(vehicle)] + [
            ("controller", v) for v in outputs_of(controller)
        ]
    sim = CoSimulation([vehicle, controller], system.connections, order=system.order)
    header, rows = sim.run(start_time, step, steps, record)
    if out is not None:
        write_csv(out, header, rows)
    return header, rows


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=1000, help="number of communication steps")
    p.add_argument("--step", type=float, default=1.0, help="communication step size h (s)")
    p.add_argument("--seed", type=int, default=1, help="run seed (sets `seed` of each FMU)")
    p.add_argument("--out", type=Path, default=REPO / "results" / "fmpy" / "uris.csv")
    p.add_argument("--vehicle", type=Path, default=VEHICLE_FMU)
    p.add_argument("--controller", type=Path, default=CONTROLLER_FMU)
    a = p.parse_args(argv)
    if a.steps < 0 or not a.step > 0:
        p.error("--steps must be >= 0 and --step > 0")
    for f in (a.vehicle, a.controller):
        if not f.is_file():
            print(f"error: {f} not found; run `cargo run --release -- pack` first", file=sys.stderr)
            return 2
    t = time.perf_counter()
    try:
        run_uris(a.steps, a.step, a.seed, a.out, a.vehicle, a.controller)
    except Exception as e:  # noqa: BLE001 - one readable line at the CLI
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(f"{a.steps} steps in {time.perf_counter() - t:.2f} s -> {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
