"""Shared fixtures: paths of the packed FMUs and the master, pythonfmu builds, log capture.

Nothing is skipped: a missing FMU or master binary fails the test that needs it, with the
command that makes it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from ctypes import byref
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts"))

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import printLogMessage  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    defaultCallbacks,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy  # noqa: E402

# cargo's target directory: $CARGO_TARGET_DIR (relative to the repository, where scripts/test
# runs cargo) or target/
CARGO_TARGET = REPO / os.environ.get("CARGO_TARGET_DIR", "target")
# URIS_FMU_DIR points the tests at other archives (default: what `uris pack` writes)
FMU_DIR = Path(os.environ.get("URIS_FMU_DIR", CARGO_TARGET / "fmu"))
PACK = "run `cargo run --release -- pack` (or scripts/test) first"
FMUS_SRC = Path(__file__).resolve().parent / "fmus"


def require(path: Path, how: str = PACK) -> Path:
    if not path.is_file():
        pytest.fail(f"{path.relative_to(REPO) if path.is_relative_to(REPO) else path} is missing: {how}")
    return path


# What a packed FMU is made of (see study/build.rs): an archive older than any of these was
# packed before the last edit of its model.
FMU_SOURCES = ("state-codec", "fmi2", "fmu-vehicle", "fmu-controller", "modelDescription", "Cargo.lock")


def newest_source() -> tuple[float, Path]:
    newest = (0.0, REPO)
    for name in FMU_SOURCES:
        root = REPO / name
        for p in [root] if root.is_file() else root.rglob("*"):
            if p.is_file():
                newest = max(newest, (p.stat().st_mtime, p))
    return newest


def require_fresh(path: Path) -> Path:
    """A packed FMU of this repository, not older than its sources (unless URIS_FMU_DIR points
    the tests elsewhere)."""
    require(path)
    if "URIS_FMU_DIR" not in os.environ:
        t, src = newest_source()
        if path.stat().st_mtime < t:
            pytest.fail(f"{path.name} is older than {src.relative_to(REPO)}: {PACK}")
    return path


@pytest.fixture(scope="session")
def vehicle_fmu() -> Path:
    return require_fresh(FMU_DIR / "uris_vehicle.fmu")


@pytest.fixture(scope="session")
def controller_fmu() -> Path:
    return require_fresh(FMU_DIR / "uris_controller.fmu")


@pytest.fixture(scope="session")
def uris_bin() -> Path:
    return require(CARGO_TARGET / "release" / "uris", "run `cargo build --release` (or scripts/test) first")


@pytest.fixture(scope="session")
def pythonfmu_pair(tmp_path_factory) -> dict[str, Path]:
    """Builds SignalSource.fmu and FirstOrderLag.fmu from tests/python/fmus with pythonfmu."""
    out = tmp_path_factory.mktemp("pythonfmu")
    built = {}
    for script, ident in (("signal_source.py", "SignalSource"), ("first_order_lag.py", "FirstOrderLag")):
        r = subprocess.run(
            [sys.executable, "-m", "pythonfmu", "build", "-f", str(FMUS_SRC / script), "-d", str(out)],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, f"pythonfmu build {script} failed:\n{r.stdout}\n{r.stderr}"
        built[ident] = require(out / f"{ident}.fmu", f"pythonfmu did not write {ident}.fmu")
    return built


# fmpy's logger proxy (a small C function that formats the printf-style varargs, which ctypes
# cannot receive) forwards to ONE process-wide Python logger: each `addLoggerProxy` call replaces
# it. So one dispatcher is installed, kept alive for the whole session, and routes each message by
# the `componentEnvironment` pointer the FMU hands back (which FMI says it must) to the capture
# that registered it; anything else goes to fmpy's printing logger.
_captures: dict[int, "LogCapture"] = {}
_next_env = iter(range(1, 1 << 30))


def _dispatch(env, instance, status, category, message) -> None:
    capture = _captures.get(env or 0)
    if capture is None:
        printLogMessage(env, instance, status, category, message)
    else:
        capture.record(instance, status, category, message)


_DISPATCHER = fmi2CallbackLoggerTYPE(_dispatch)


class LogCapture:
    """FMI callbacks whose log messages are recorded as (instance, status, category, message)."""

    def __init__(self) -> None:
        self.records: list[tuple[str, int, str, str]] = []
        self.env = next(_next_env)
        _captures[self.env] = self
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _DISPATCHER
        self.callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self.callbacks.freeMemory = defaultCallbacks.freeMemory
        self.callbacks.componentEnvironment = self.env
        addLoggerProxy(byref(self.callbacks))

    def record(self, instance, status, category, message) -> None:
        dec = lambda b: b.decode("utf-8", "replace") if b else ""  # noqa: E731
        self.records.append((dec(instance), int(status), dec(category), dec(message)))

    def text(self) -> str:
        return "\n".join(f"[{s}] {i} {c}: {m}" for i, s, c, m in self.records)


class Slave:
    """An FMU2Slave with its model description and name-based typed access."""

    def __init__(self, fmu: Path, name: str = "instance", logging_on: bool = True):
        self.md = read_model_description(str(fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(str(fmu))
        self.log = LogCapture()
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=self.log.callbacks, loggingOn=logging_on)
        self.freed = False

    def vr(self, name: str) -> int:
        assert name in self.vars, f"{self.md.coSimulation.modelIdentifier} has no variable {name!r}"
        return self.vars[name].valueReference

    def set(self, **values) -> None:
        for name, value in values.items():
            v = self.vars[name] if name in self.vars else pytest.fail(f"no variable {name!r}")
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                self.fmu.setString([v.valueReference], [str(value)])

    def get(self, *names: str) -> list:
        out = []
        for name in names:
            v = self.vars[name] if name in self.vars else pytest.fail(f"no variable {name!r}")
            if v.type == "Real":
                out.append(self.fmu.getReal([v.valueReference])[0])
            elif v.type == "Integer":
                out.append(self.fmu.getInteger([v.valueReference])[0])
            elif v.type == "Boolean":
                out.append(bool(self.fmu.getBoolean([v.valueReference])[0]))
            else:
                out.append(self.fmu.getString([v.valueReference])[0].decode())
        return out

    def outputs(self) -> list[str]:
        return [v.name for v in self.md.modelVariables if v.causality == "output"]

    def initialize(self, start_time: float = 0.0, **parameters) -> None:
        self.fmu.setupExperiment(startTime=start_time)
        self.set(**parameters)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def free(self) -> None:
        if not self.freed:
            self.freed = True
            try:
                self.fmu.terminate()
            except Exception:  # noqa: BLE001 - already terminated or in error: free anyway
                pass
            self.fmu.freeInstance()
            shutil.rmtree(self.unzipdir, ignore_errors=True)


@pytest.fixture
def slave_factory():
    """Makes `Slave`s and frees them at the end of the test."""
    made: list[Slave] = []

    def make(fmu: Path, name: str = "instance", logging_on: bool = True) -> Slave:
        s = Slave(fmu, name, logging_on)
        made.append(s)
        return s

    yield make
    for s in made:
        s.free()
