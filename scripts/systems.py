"""Systems of FMUs shared by the drivers (fmpy, libcosim, ecos) and the tests.

A `System` is components (name -> FMU path and start values) plus connections
(source, output, destination, input). `write_ssd` writes it as an SSP 1.0
`SystemStructure.ssd` with inline parameter bindings, the form the `uris` master, libcosim and
ecos all read. `variable_types` reads each FMU's modelDescription (through fmpy) so the drivers
can pick typed get/set/connect calls.
"""

from __future__ import annotations

import os
import xml.sax.saxutils as su
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description

REPO = Path(__file__).resolve().parent.parent
# what `uris pack` writes: $CARGO_TARGET_DIR/fmu (relative to the repository), else target/fmu
FMU_DIR = REPO / os.environ.get("CARGO_TARGET_DIR", "target") / "fmu"
VEHICLE_FMU = FMU_DIR / "uris_vehicle.fmu"
CONTROLLER_FMU = FMU_DIR / "uris_controller.fmu"

URIS_SSD = REPO / "systems" / "uris.ssd"


def _ssd_connections(path: Path) -> list[tuple[str, str, str, str]]:
    """(source instance, output, destination instance, input) of every connection of an .ssd."""
    import xml.etree.ElementTree as ET

    ns = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
    return [
        (c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
        for c in ET.parse(path).getroot().iter(f"{ns}Connection")
    ]


# The contract between the two FMUs, read from the URIS system (same names on both sides).
_URIS = _ssd_connections(URIS_SSD)
SENSORS = tuple(out for src, out, dst, _ in _URIS if (src, dst) == ("vehicle", "controller"))
SETPOINTS = tuple(out for src, out, dst, _ in _URIS if (src, dst) == ("controller", "vehicle"))


def uris_connections() -> list[tuple[str, str, str, str]]:
    """(source instance, output, destination instance, input) of the default URIS system."""
    return list(_URIS)


def uris_seeds(seed: int) -> dict[str, int]:
    """The `seed` parameter of each instance for a run seed, as the `uris` master assigns them."""
    return {"vehicle": seed, "controller": seed}



# Name of the one inline parameter set of every component in the .ssd files written here; ecos
# applies parameter sets only when `init` names them.
PARAMETER_SET = "initial"


@dataclass
class Component:
    fmu: Path
    start_values: dict[str, object] = field(default_factory=dict)


@dataclass
class System:
    name: str
    components: dict[str, Component]
    connections: list[tuple[str, str, str, str]]
    # Gauss-Seidel order (the drivers of Jacobi-only engines ignore it)
    order: list[str] | None = None

    def variable_types(self) -> dict[str, dict[str, tuple[str, int, str]]]:
        """component -> variable -> (type, value reference, causality)."""
        out = {}
        for name, c in self.components.items():
            md = read_model_description(str(c.fmu))
            out[name] = {v.name: (v.type, v.valueReference, v.causality) for v in md.modelVariables}
        return out

    def outputs(self) -> list[tuple[str, str]]:
        types = self.variable_types()
        return [
            (c, v) for c in self.components for v, (_, _, causality) in types[c].items() if causality == "output"
        ]


def source_lag(source_fmu: Path, lag_fmu: Path, amplitude: float = 2.0, time_constant: float = 1.5) -> System:
    """The two pythonfmu FMUs of tests/python/fmus: SignalSource.y -> FirstOrderLag.u."""
    return System(
        name="source_lag",
        components={
            "source": Component(Path(source_fmu), {"amplitude": amplitude}),
            "lag": Component(Path(lag_fmu), {"time_constant": time_constant}),
        },
        connections=[("source", "y", "lag", "u")],
        order=["source", "lag"],
    )


DEFAULT_SSD = REPO / "systems" / "uris.ssd"


def uris(seed: int = 1, vehicle_fmu: Path = VEHICLE_FMU, controller_fmu: Path = CONTROLLER_FMU) -> System:
    """The default URIS system: controller first, then vehicle, with the start values of
    systems/uris.ssd (the system the `uris` master compiles in) and `seed` on both FMUs."""
    defaults = read_ssd(DEFAULT_SSD).components if DEFAULT_SSD.is_file() else {}
    seeds = uris_seeds(seed)

    def values(name: str) -> dict:
        base = dict(defaults[name].start_values) if name in defaults else {}
        return {**base, "seed": seeds[name]}

    return System(
        name="uris",
        components={
            "vehicle": Component(Path(vehicle_fmu), values("vehicle")),
            "controller": Component(Path(controller_fmu), values("controller")),
        },
        connections=uris_connections(),
        order=["controller", "vehicle"],
    )


_SSC_TYPE = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean", "String": "String"}


def _value_xml(ty: str, value) -> str:
    if ty == "Boolean":
        text = "true" if value else "false"
    elif ty == "Real":
        text = repr(float(value))
    else:
        text = str(value)
    return f"<ssv:{_SSC_TYPE[ty]} value={su.quoteattr(text)}/>"


def write_ssd(system: System, directory: Path, relative: bool = True) -> Path:
    """Writes `directory/SystemStructure.ssd`; component sources are paths relative to it."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    types = system.variable_types()
    connected: dict[str, dict[str, str]] = {c: {} for c in system.components}
    for s, o, d, i in system.connections:
        connected[s][o] = "output"
        connected[d][i] = "input"
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<ssd:SystemStructureDescription version="1.0" name=' + su.quoteattr(system.name),
        '    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"',
        '    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"',
        '    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">',
        f"  <ssd:System name={su.quoteattr(system.name)}>",
        "    <ssd:Elements>",
    ]
    for name, comp in system.components.items():
        fmu = Path(comp.fmu).resolve()
        src = os.path.relpath(fmu, directory.resolve()) if relative else str(fmu)
        lines.append(
            f"      <ssd:Component name={su.quoteattr(name)} type=\"application/x-fmu-sharedlibrary\" "
            f"source={su.quoteattr(src)}>"
        )
        lines.append("        <ssd:Connectors>")
        kinds = dict(connected[name])
        for p in comp.start_values:
            kinds.setdefault(p, "parameter")
        for var, kind in kinds.items():
            ty = types[name][var][0]
            lines.append(
                f"          <ssd:Connector name={su.quoteattr(var)} kind=\"{kind}\"><ssc:{_SSC_TYPE[ty]}/></ssd:Connector>"
            )
        lines.append("        </ssd:Connectors>")
        if comp.start_values:
            lines += [
                "        <ssd:ParameterBindings>",
                "          <ssd:ParameterBinding>",
                "            <ssd:ParameterValues>",
                f'              <ssv:ParameterSet version="1.0" name="{PARAMETER_SET}">',
                "                <ssv:Parameters>",
            ]
            for p, value in comp.start_values.items():
                ty = types[name][p][0]
                lines.append(
                    f"                  <ssv:Parameter name={su.quoteattr(p)}>{_value_xml(ty, value)}</ssv:Parameter>"
                )
            lines += [
                "                </ssv:Parameters>",
                "              </ssv:ParameterSet>",
                "            </ssd:ParameterValues>",
                "          </ssd:ParameterBinding>",
                "        </ssd:ParameterBindings>",
            ]
        lines.append("      </ssd:Component>")
    lines += ["    </ssd:Elements>", "    <ssd:Connections>"]
    for s, o, d, i in system.connections:
        lines.append(
            f"      <ssd:Connection startElement={su.quoteattr(s)} startConnector={su.quoteattr(o)} "
            f"endElement={su.quoteattr(d)} endConnector={su.quoteattr(i)}/>"
        )
    lines += ["    </ssd:Connections>", "  </ssd:System>", "</ssd:SystemStructureDescription>", ""]
    path = directory / "SystemStructure.ssd"
    path.write_text("\n".join(lines))
    return path


_NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}


def read_ssd(path: Path) -> System:
    """Reads a `SystemStructure.ssd` (or its directory): components, inline parameters, connections."""
    import xml.etree.ElementTree as ET

    path = Path(path)
    if path.is_dir():
        path = path / "SystemStructure.ssd"
    root = ET.parse(path).getroot()
    sysnode = root.find("ssd:System", _NS)
    if sysnode is None:
        raise ValueError(f"{path}: no <ssd:System>")
    components = {}
    for comp in sysnode.iterfind("ssd:Elements/ssd:Component", _NS):
        values: dict[str, object] = {}
        for par in comp.iterfind(".//ssv:Parameter", _NS):
            for child in par:
                tag = child.tag.split("}")[1]
                text = child.get("value")
                values[par.get("name")] = {
                    "Real": float,
                    "Integer": int,
                    "Boolean": lambda t: t == "true",
                }.get(tag, str)(text)
        components[comp.get("name")] = Component(path.parent / comp.get("source"), values)
    connections = [
        (c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
        for c in sysnode.iterfind("ssd:Connections/ssd:Connection", _NS)
    ]
    return System(sysnode.get("name") or path.stem, components, connections)


__all__ = [
    "read_ssd",
    "Component",
    "System",
    "source_lag",
    "uris",
    "write_ssd",
    "SENSORS",
    "SETPOINTS",
    "PARAMETER_SET",
]
