"""The vehicle FMU's interface to its controller: which variables are the set-points, the sonars,
the camera's visibility flag and its X, Y, Z.

The names are not written in this package. They come from the URIS system description,
`systems/uris.ssd` (the connections between vehicle and controller, in their order), when it is
present: `$URIS_SSD`, else the repository this package lives in. Without it they come from the
vehicle FMU's modelDescription: the set-points are its inputs (by causality, in declaration
order), the sensors its outputs named as the system description names them (``sonar_*`` in
declaration order, the Boolean output, ``target_*`` Reals but the ground truth). Either way
every name is checked against the modelDescription; a variable that is missing, or of another
type or causality, is an `InterfaceError` naming it and where the name came from.

The sensors split by the modelDescription: the Boolean one is the visibility flag, the Reals
named ``sonar_*`` the sonars (the six horizontal ones, then the down one, in the order given),
the other Reals the camera's X, Y, Z.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

ENV_SSD = "URIS_SSD"
SSD_NS = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"

#: Sizes the environments are built on: 3 set-points (u, w, r), 7 sonars, 3 camera coordinates.
N_SETPOINTS, N_SONARS, N_CAMERA = 3, 7, 3


class InterfaceError(ValueError):
    """The vehicle FMU does not have the interface the system description (or the convention)
    names."""


@dataclass(frozen=True)
class Interface:
    """The names of the vehicle's variables the environments use, in their order."""

    #: The set-point inputs, in the order of the continuous action (u, w, r).
    setpoints: tuple[str, ...]
    #: The sonar outputs: the six horizontal ones, then the down one.
    sonars: tuple[str, ...]
    #: The camera's Boolean output: the target is visible.
    visible: str
    #: The camera's X, Y, Z outputs (body frame).
    camera: tuple[str, ...]
    #: Where the names came from (for messages).
    source: str

    @property
    def observation(self) -> tuple[str, ...]:
        """Names of the observation's entries, in order: sonars, visibility, camera."""
        return self.sonars + (self.visible,) + self.camera


def find_ssd() -> Path | None:
    """The URIS system description: `$URIS_SSD` if set, else `systems/uris.ssd` of the
    repository this package lives in, if it is there."""
    if os.environ.get(ENV_SSD):
        p = Path(os.environ[ENV_SSD])
        if not p.is_file():
            raise FileNotFoundError(f"{p}: no system description there (${ENV_SSD})")
        return p
    p = Path(__file__).resolve().parents[2] / "systems" / "uris.ssd"
    return p if p.is_file() else None


def _variables(md: Any) -> dict[str, Any]:
    return {v.name: v for v in md.modelVariables}


def _component_of(root: ET.Element, model_identifier: str, ssd: Path) -> str:
    """The name of the component whose source is the FMU `model_identifier`."""
    components = [
        (c.get("name"), c.get("source") or "") for c in root.iter(f"{SSD_NS}Component")
    ]
    for name, source in components:
        if Path(source).stem == model_identifier:
            return name
    known = ", ".join(f"{n} ({s})" for n, s in components) or "none"
    raise InterfaceError(
        f"{ssd}: no component has {model_identifier}.fmu as its source (components: {known})"
    )


def from_ssd(ssd: str | os.PathLike, md: Any) -> Interface:
    """The interface as the system description `ssd` connects the vehicle FMU described by `md`
    (fmpy's `read_model_description`): the connections into the vehicle are the set-points, those
    out of it the sensors, both in the order of the file."""
    ssd = Path(ssd)
    root = ET.parse(ssd).getroot()
    vehicle = _component_of(root, md.coSimulation.modelIdentifier, ssd)
    setpoints, sensors = [], []
    for c in root.iter(f"{SSD_NS}Connection"):
        if c.get("endElement") == vehicle and c.get("startElement") != vehicle:
            setpoints.append(c.get("endConnector"))
        elif c.get("startElement") == vehicle and c.get("endElement") != vehicle:
            sensors.append(c.get("startConnector"))
    variables = _variables(md)
    source = f"{ssd} (component {vehicle!r})"
    for name in sensors:
        if name not in variables:
            raise InterfaceError(f"the vehicle FMU has no variable {name!r}, which {source} connects")
    booleans = [n for n in sensors if variables[n].type == "Boolean"]
    sonars = [n for n in sensors if n.startswith("sonar_")]
    camera = [n for n in sensors if n not in booleans and n not in sonars]
    if len(booleans) != 1:
        raise InterfaceError(
            f"{source} connects {len(booleans)} Boolean outputs of the vehicle {booleans}, "
            "expected one (the target is visible)"
        )
    return _checked(setpoints, sonars, booleans[0], camera, variables, source)


def from_model_description(md: Any) -> Interface:
    """The interface of the vehicle FMU described by `md` alone: its inputs (by causality, in
    declaration order) are the set-points; its outputs named ``sonar_*`` the sonars and its
    Boolean output the visibility flag, both in declaration order, its Real outputs named
    ``target_*`` but ``target_world_*`` (the ground truth) the camera."""
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    setpoints = [v.name for v in md.modelVariables if v.causality == "input"]
    sonars = [v.name for v in outputs if v.type == "Real" and v.name.startswith("sonar_")]
    booleans = [v.name for v in outputs if v.type == "Boolean"]
    camera = [
        v.name
        for v in outputs
        if v.type == "Real" and v.name.startswith("target_") and not v.name.startswith("target_world_")
    ]
    source = "the vehicle FMU's modelDescription (no systems/uris.ssd)"
    if len(booleans) != 1:
        raise InterfaceError(
            f"{source} declares {len(booleans)} Boolean outputs {booleans}, expected one (the target is visible)"
        )
    return _checked(setpoints, sonars, booleans[0], camera, _variables(md), source)


def _checked(
    setpoints: Iterable[str],
    sonars: Iterable[str],
    visible: str,
    camera: Iterable[str],
    variables: dict[str, Any],
    source: str,
) -> Interface:
    it = Interface(tuple(setpoints), tuple(sonars), visible, tuple(camera), source)
    for what, names, n in (
        ("set-points", it.setpoints, N_SETPOINTS),
        ("sonars", it.sonars, N_SONARS),
        ("camera coordinates", it.camera, N_CAMERA),
    ):
        if len(names) != n:
            raise InterfaceError(f"{source} gives {len(names)} {what} {list(names)}, expected {n}")
    for names, causality, ty in (
        (it.setpoints, "input", "Real"),
        (it.sonars + it.camera, "output", "Real"),
        ((it.visible,), "output", "Boolean"),
    ):
        for name in names:
            v = variables.get(name)
            if v is None:
                raise InterfaceError(f"the vehicle FMU has no variable {name!r} (named by {source})")
            if (v.causality, v.type) != (causality, ty):
                raise InterfaceError(
                    f"the vehicle FMU's {name!r} is a {v.type} {v.causality}, expected a {ty} {causality} "
                    f"(named by {source})"
                )
    return it


def interface_of(md: Any, ssd: str | os.PathLike | None = None) -> Interface:
    """The interface of the vehicle FMU described by `md`: from `ssd` if given, else from
    `find_ssd()` if there is one, else from the modelDescription alone."""
    path = Path(ssd) if ssd is not None else find_ssd()
    return from_ssd(path, md) if path is not None else from_model_description(md)


def default() -> Interface:
    """The interface of the default vehicle FMU (`uris_gym.fmu.find_fmu()`)."""
    from fmpy import read_model_description

    from .fmu import find_fmu

    return interface_of(read_model_description(str(find_fmu())))
