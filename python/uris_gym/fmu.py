"""One instance of `uris_vehicle.fmu`, driven through fmpy's `FMU2Slave`.

The set-points, sonars and camera outputs are the vehicle's interface to the controller as the
system description connects it (`uris_gym.interface`), checked against the modelDescription.
The archive is unpacked into a private temporary directory and instantiated once; every episode
starts with `fmi2Reset` (after the first), the parameters, the seed, `fmi2SetupExperiment` and
initialization. The step loop calls the functions that `FMU2Slave` loaded from the FMU's shared
library with buffers allocated once (one `fmi2SetReal` of the three set-points, `fmi2DoStep`, one
`fmi2GetReal` of every Real output used, one `fmi2GetBoolean`, one `fmi2GetInteger`), and checks
each status as fmpy does: anything worse than `fmi2Warning` raises `FMICallException`. With an
`fmi_call_logger` every call goes through fmpy's own wrappers instead, so each one is logged.
"""

from __future__ import annotations

import ctypes
import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Boolean, fmi2Integer, fmi2Real, fmi2ValueReference

from .interface import Interface, InterfaceError, interface_of

#: Ground truth read with the sensors in the same `fmi2GetReal` (plan view, `ground_truth()`):
#: the vehicle's own outputs, not part of its interface to the controller.
GROUND_TRUTH = ("x", "y", "z", "psi", "target_world_x", "target_world_y", "target_world_z")
#: The vehicle's collision counter (an Integer output).
COLLISIONS = "collisions"

FMI2_WARNING = 1
ENV_FMU = "URIS_VEHICLE_FMU"
ENV_FMU_DIR = "URIS_FMU_DIR"


def find_fmu(path: str | os.PathLike | None = None) -> Path:
    """The vehicle FMU: `path` if given, else `$URIS_VEHICLE_FMU`, else
    `$URIS_FMU_DIR/uris_vehicle.fmu`, else `target/fmu/uris_vehicle.fmu` of the repository this
    package lives in (what `cargo run --release -- pack` writes)."""
    if path is None:
        if os.environ.get(ENV_FMU):
            path = os.environ[ENV_FMU]
        elif os.environ.get(ENV_FMU_DIR):
            path = Path(os.environ[ENV_FMU_DIR]) / "uris_vehicle.fmu"
        else:
            repo = Path(__file__).resolve().parents[2]
            target = repo / os.environ.get("CARGO_TARGET_DIR", "target")
            path = target / "fmu" / "uris_vehicle.fmu"
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(
            f"{p}: no vehicle FMU there; build it with `cargo run --release -- pack` in the "
            f"repository, or pass fmu_path= (or set {ENV_FMU})"
        )
    return p


@dataclass(frozen=True)
class Parameter:
    name: str
    type: str
    start: Any
    unit: str | None
    description: str | None


def generated_world(seed: int) -> str:
    """The scenario JSON of the generated world `seed`, from `uris world` (the binary named by
    `$URIS_BIN`, else `target/release/uris`, else `uris` on PATH). Only plots need it: the FMU
    generates the world itself from `world:SEED`."""
    import subprocess

    candidates = [os.environ.get("URIS_BIN"), "target/release/uris", shutil.which("uris")]
    binary = next((c for c in candidates if c and Path(c).is_file()), None)
    if binary is None:
        raise FileNotFoundError(
            "drawing a generated world needs the uris binary: set URIS_BIN or build it "
            "(cargo build --release)")
    out = subprocess.run([binary, "world", "--seed", str(seed)], check=True,
                         capture_output=True, text=True)
    return out.stdout


class VehicleFMU:
    """An instantiated `uris_vehicle.fmu` with fast typed access to the set-points and outputs.

    `parameters` maps FMU parameter names to values (any `causality="parameter"` variable except
    `seed`, which `start` takes); `scenario` is the path of a scenario JSON file, or the scenario
    itself as a dict (written to a file in the instance's directory), or None for the FMU's
    `resources/scenario.json`. `ssd` is the system description the interface is read from
    (default: `uris_gym.interface.find_ssd()`, else the modelDescription alone).
    """

    def __init__(
        self,
        path: str | os.PathLike | None = None,
        parameters: Mapping[str, Any] | None = None,
        scenario: str | os.PathLike | Mapping | None = None,
        instance_name: str = "uris_gym",
        fmi_call_logger: Callable[[str], None] | None = None,
        ssd: str | os.PathLike | None = None,
    ) -> None:
        self.path = find_fmu(path)
        self.md = read_model_description(str(self.path))
        self.variables = {v.name: v for v in self.md.modelVariables}
        #: The set-points, sonars and camera: `uris_gym.interface.Interface`.
        self.interface: Interface = interface_of(self.md, ssd)
        for name, ty in [(n, "Real") for n in GROUND_TRUTH] + [(COLLISIONS, "Integer")]:
            v = self.variables.get(name)
            if v is None or (v.causality, v.type) != ("output", ty):
                raise InterfaceError(f"{self.path}: the vehicle FMU has no {ty} output {name!r}")
        #: Every Real output read per step, in this order: sonars, camera, ground truth.
        self.real_outputs = self.interface.sonars + self.interface.camera + GROUND_TRUTH
        self.parameters = self._checked_parameters(parameters or {})
        self._slave: FMU2Slave | None = None
        self._dir = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix="uris_gym_"))
        try:
            if scenario is None:
                self.scenario = None
            elif isinstance(scenario, Mapping):
                file = Path(self._dir) / "uris_gym_scenario.json"
                file.write_text(json.dumps(scenario))
                self.scenario = str(file)
            elif isinstance(scenario, str) and scenario.startswith("world:"):
                # a generated world: the FMU makes it from its seed (`uris world --seed N`)
                if not scenario[len("world:"):].strip().isdigit():
                    raise ValueError(f"scenario {scenario!r}: a generated world is world:SEED, SEED >= 0")
                self.scenario = scenario
            else:
                file = Path(scenario).resolve()
                if not file.is_file():
                    raise FileNotFoundError(f"scenario file {scenario} does not exist")
                self.scenario = str(file)
            self._slave = FMU2Slave(
                guid=self.md.guid,
                unzipDirectory=self._dir,
                modelIdentifier=self.md.coSimulation.modelIdentifier,
                instanceName=instance_name,
                fmiCallLogger=fmi_call_logger,
            )
            self._slave.instantiate(loggingOn=False)
        except Exception:
            self._slave = None
            shutil.rmtree(self._dir, ignore_errors=True)
            raise
        self._initialized = False
        self._bind(logged=fmi_call_logger is not None)

    # -------------------------------------------------------------- variables and parameters

    def _vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def _checked_parameters(self, parameters: Mapping[str, Any]) -> dict[str, Any]:
        out = {}
        for name, value in parameters.items():
            v = self.variables.get(name)
            if v is None or v.causality != "parameter":
                known = ", ".join(sorted(p.name for p in self.parameter_list()))
                raise ValueError(f"{name!r} is not a parameter of the vehicle FMU (parameters: {known})")
            if name == "seed":
                raise ValueError("the seed is not a parameter here: pass reset(seed=...)")
            if name == "scenario":
                raise ValueError("pass the scenario as scenario=..., not as a parameter")
            if v.type == "Real":
                value = float(value)
            elif v.type == "Integer":
                value = int(value)
            elif v.type == "Boolean":
                value = bool(value)
            else:
                value = str(value)
            out[name] = value
        return out

    def parameter_list(self) -> list[Parameter]:
        """Every parameter of the FMU, with its start value from the modelDescription."""
        return [
            Parameter(v.name, v.type, v.start, getattr(v, "unit", None), v.description)
            for v in self.md.modelVariables
            if v.causality == "parameter"
        ]

    def parameter(self, name: str) -> Any:
        """The value `name` has in this instance: the one passed in, else the start value."""
        if name in self.parameters:
            return self.parameters[name]
        v = self.variables[name]
        return {"Real": float, "Integer": int, "Boolean": lambda s: s in ("true", "1", True)}.get(
            v.type, str
        )(v.start)

    def scenario_path(self) -> Path:
        """The scenario file this instance reads (a generated world is written here first)."""
        if self.scenario and self.scenario.startswith("world:"):
            file = Path(self._dir) / f"uris_gym_{self.scenario.replace(':', '_')}.json"
            if not file.is_file():
                file.write_text(generated_world(int(self.scenario[len("world:"):])))
            return file
        return Path(self.scenario) if self.scenario else Path(self._dir) / "resources" / "scenario.json"

    def scenario_json(self) -> dict:
        return json.loads(self.scenario_path().read_text())

    # -------------------------------------------------------------- the fast path

    def _bind(self, logged: bool) -> None:
        s = self._slave
        names = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal", "fmi2GetBoolean", "fmi2GetInteger")
        # FMU2Slave's wrappers log and check; the ctypes functions behind them (declared by
        # fmpy with their argument types) are what the wrappers call.
        fns = [getattr(s, n) if logged else getattr(s.dll, n) for n in names]
        for n, f in zip(names, fns):
            if not logged and not getattr(f, "argtypes", None):
                raise RuntimeError(f"fmpy did not declare the argument types of {n}")
        self._set_real, self._do_step, self._get_real, self._get_bool, self._get_int = fns
        self._c = s.component
        setpoints, outputs = self.interface.setpoints, self.real_outputs
        self._in_vr = (fmi2ValueReference * len(setpoints))(*(self._vr(n) for n in setpoints))
        #: The set-points applied by the next `step`, in `interface.setpoints` order (u, w, r).
        self.inputs = (fmi2Real * len(setpoints))()
        self._n_in = len(setpoints)
        self._out_vr = (fmi2ValueReference * len(outputs))(*(self._vr(n) for n in outputs))
        #: The Real outputs of the last communication point, in `real_outputs` order.
        self.reals = (fmi2Real * len(outputs))()
        self._vis_vr = (fmi2ValueReference * 1)(self._vr(self.interface.visible))
        self._vis = (fmi2Boolean * 1)()
        self._col_vr = (fmi2ValueReference * 1)(self._vr(COLLISIONS))
        self._col = (fmi2Integer * 1)()
        self._n_out = len(outputs)

    @staticmethod
    def _check(function: str, status: int) -> None:
        if status > FMI2_WARNING:
            raise FMICallException(function=function, status=status)

    def _read(self) -> None:
        c = self._c
        self._check("fmi2GetReal", self._get_real(c, self._out_vr, self._n_out, self.reals))
        self._check("fmi2GetBoolean", self._get_bool(c, self._vis_vr, 1, self._vis))
        self._check("fmi2GetInteger", self._get_int(c, self._col_vr, 1, self._col))

    def start(self, seed: int, start_time: float = 0.0) -> None:
        """A new run: reset (after the first), parameters, `seed`, initialization at `start_time`;
        the outputs of the initial communication point are read."""
        s = self._require()
        if self._initialized:
            s.reset()
            self._initialized = False
        values = dict(self.parameters)
        values["seed"] = int(seed)
        if self.scenario is not None:
            values["scenario"] = self.scenario
        for name, value in values.items():
            vr = [self._vr(name)]
            ty = self.variables[name].type
            if ty == "Real":
                s.setReal(vr, [value])
            elif ty == "Integer":
                s.setInteger(vr, [value])
            elif ty == "Boolean":
                s.setBoolean(vr, [value])
            else:
                s.setString(vr, [value])
        s.setupExperiment(startTime=start_time)
        s.enterInitializationMode()
        s.exitInitializationMode()
        self._initialized = True
        self.time = start_time
        self._read()

    def step(self, t: float, h: float) -> None:
        """Applies `inputs` (set before) over [t, t + h] and reads the outputs at t + h."""
        if self._slave is None:
            self._require()
        c = self._c
        self._check("fmi2SetReal", self._set_real(c, self._in_vr, self._n_in, self.inputs))
        self._check("fmi2DoStep", self._do_step(c, t, h, 1))
        self._read()

    @property
    def target_visible(self) -> bool:
        return bool(self._vis[0])

    @property
    def collisions(self) -> int:
        return int(self._col[0])

    # -------------------------------------------------------------- lifetime

    def _require(self) -> FMU2Slave:
        if self._slave is None:
            raise RuntimeError("the vehicle FMU instance has been freed (close() was called)")
        return self._slave

    @property
    def freed(self) -> bool:
        return self._slave is None

    def close(self) -> None:
        """Terminates and frees the instance, unloads the library, removes the unpacked files.
        Safe to call more than once."""
        s, self._slave = self._slave, None
        if s is None:
            return
        try:
            if self._initialized:
                try:
                    s.terminate()
                except FMICallException:
                    pass  # in an error state: free it all the same
            s.freeInstance()
        finally:
            self._initialized = False
            shutil.rmtree(self._dir, ignore_errors=True)

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown: nothing to report to
            pass
