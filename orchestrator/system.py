"""System description (TOML): components, parameters, connections, stepping, outputs.

Format (all SI; azimuth steps in degrees because that is how rotor engineers state them)::

    [system]
    description = "UH-60A fuselage in prescribed level flight"
    rotor_speed = 27.0            # rad/s; converts the azimuth step to seconds
    step_deg = 2.0                # communication step, degrees of azimuth (< 5)
    stop_revolutions = 2.0        # run length, rotor revolutions
    algorithm = "gauss-seidel"    # or "jacobi"
    order = ["fuselage", "inflow", "rotor"]
    blades = 4                    # structural sizes of the rotor and inflow FMUs
    stations = 20

    [components.fuselage]
    model = "fuselage"            # fuselage | rotor | inflow
    backend = "fmu"               # fmu | in-process
    # fmu = "path/to/fuselage.fmu" (default: built on demand into the FMU folder)
    [components.fuselage.parameters]
    mode = "prescribed"
    [components.fuselage.inputs]  # constant values of unconnected inputs
    "tail.theta0" = 0.14

    [wiring]
    connections = ["rotor.hub.F[*] -> fuselage.hub.F[*]", "rotor.Ln[*,*] -> inflow.Ln[*,*]"]

    [output]
    file = "results.csv"
    record = ["fuselage.u", "rotor.hub.F[*]"]   # default: every output of every component

A ``*`` in a connection stands for any index and must match the same indices on both sides.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fmus.common.config import ConfigError, Field, load_toml, validate

MODELS = {
    "fuselage": ("fmus.fuselage.model", "FuselageModel"),
    "rotor": ("fmus.rotor.model", "RotorModel"),
    "inflow": ("fmus.inflow.model", "InflowModel"),
}
MAX_STEP_DEG = 5.0

SYSTEM_SCHEMA = {
    "description": Field("str", "", description="what the system is"),
    "flight_test": Field("str", "", description="flight-test counter the system reproduces (e.g. C8534), "
                         "for the trim report's comparison"),
    "rotor_speed": Field("float", 27.0, "rad/s", "rotor speed that converts azimuth to time", low=0.0, open_low=True),
    "step_deg": Field("float", 2.0, "deg", "communication step in degrees of azimuth", low=0.0, open_low=True),
    "stop_revolutions": Field("float", 1.0, "rev", "run length in rotor revolutions", low=0.0, open_low=True),
    "start_time": Field("float", 0.0, "s", "start time"),
    "algorithm": Field("str", "gauss-seidel", description="coupling scheme", choices=("gauss-seidel", "jacobi")),
    "order": Field("list", None, description="Gauss-Seidel order of the components"),
    "blades": Field("int", 4, "-", "number of blades (rotor and inflow FMUs)", low=1, high=8),
    "stations": Field("int", 20, "-", "aerodynamic stations per blade", low=1, high=100),
}
COMPONENT_SCHEMA = {
    "model": Field("str", description="which helicosim component", choices=tuple(MODELS)),
    "backend": Field("str", "fmu", description="FMU through fmpy, or the model in this process",
                     choices=("fmu", "in-process")),
    "fmu": Field("str", "", description="path of the FMU (default: built on demand)"),
    "parameters": Field("table", {}, description="parameters of the component"),
    "inputs": Field("table", {}, description="constant values of unconnected inputs"),
}
OUTPUT_SCHEMA = {
    "file": Field("str", "results.csv", description="CSV result file"),
    "record": Field("list", [], description="outputs to record (default all)"),
    "plot": Field("str", "", description="PNG with the recorded time histories"),
}


@dataclass
class ComponentSpec:
    name: str
    model: str
    backend: str
    fmu: str
    parameters: dict[str, Any]
    inputs: dict[str, Any]


@dataclass
class SystemSpec:
    path: Path | None
    settings: dict[str, Any]
    components: dict[str, ComponentSpec]
    connections: list[tuple[str, str]]
    output: dict[str, Any]
    order: list[str] = field(default_factory=list)

    @property
    def step_time(self) -> float:
        return math.radians(self.settings["step_deg"]) / self.settings["rotor_speed"]

    @property
    def n_steps(self) -> int:
        return int(round(self.settings["stop_revolutions"] * 360.0 / self.settings["step_deg"]))


def check_step(step_deg: float) -> None:
    if not (isinstance(step_deg, (int, float)) and math.isfinite(step_deg) and 0.0 < step_deg < MAX_STEP_DEG):
        raise ConfigError(f"[system] step_deg = {step_deg!r}: the communication step must be above 0 and "
                          f"below {MAX_STEP_DEG:g} deg of azimuth (dynamic stall is not resolved with larger "
                          "steps; Li & Chen 2010, section 3.2)")


def parse_system(data: dict[str, Any], path: Path | None = None) -> SystemSpec:
    where = str(path) if path else "system"
    unknown = sorted(set(data) - {"system", "components", "wiring", "output"})
    if unknown:
        raise ConfigError(f"{where}: unknown table [{unknown[0]}]; allowed: [system], [components.NAME], [wiring], [output]")
    settings = validate(data.get("system", {}), SYSTEM_SCHEMA, f"{where} [system]")
    check_step(settings["step_deg"])
    comps_raw = data.get("components", {})
    if not comps_raw:
        raise ConfigError(f"{where}: no [components.NAME] table")
    components = {}
    for name, raw in comps_raw.items():
        if not re.fullmatch(r"[A-Za-z_]\w*", name):
            raise ConfigError(f"{where} [components.{name}]: a component name must be an identifier")
        c = validate(raw, COMPONENT_SCHEMA, f"{where} [components.{name}]")
        components[name] = ComponentSpec(name, c["model"], c["backend"], c["fmu"], dict(c["parameters"]),
                                         dict(c["inputs"]))
    wiring = validate(data.get("wiring", {}), {"connections": Field("list", [])}, f"{where} [wiring]")
    connections = []
    for text in wiring["connections"]:
        if not isinstance(text, str) or text.count("->") != 1:
            raise ConfigError(f"{where} [wiring] connection {text!r}: write 'source.output -> target.input'")
        src, dst = (s.strip() for s in text.split("->"))
        for end in (src, dst):
            comp = end.split(".", 1)[0]
            if comp not in components or "." not in end:
                raise ConfigError(f"{where} [wiring] connection {text!r}: {end!r} must start with a component "
                                  f"name ({', '.join(components)}) and a dot")
        connections.append((src, dst))
    output = validate(data.get("output", {}), OUTPUT_SCHEMA, f"{where} [output]")
    order = settings["order"] or list(components)
    if sorted(order) != sorted(components):
        raise ConfigError(f"{where} [system] order = {order!r}: must list each component once ({', '.join(components)})")
    return SystemSpec(path, settings, components, connections, output, order)


def load_system(path: str | Path) -> SystemSpec:
    path = Path(path)
    return parse_system(load_toml(path), path)


def expand_connection(src: str, dst: str, outputs: dict[str, list[str]], inputs: dict[str, list[str]]) \
        -> list[tuple[str, str, str, str]]:
    """Expand wildcards: returns (src_comp, src_var, dst_comp, dst_var) tuples."""
    src_comp, src_pat = src.split(".", 1)
    dst_comp, dst_pat = dst.split(".", 1)

    def regex(pat: str) -> re.Pattern:
        return re.compile("^" + re.escape(pat).replace(r"\*", r"(\d+)") + "$")

    rs, rd = regex(src_pat), regex(dst_pat)
    src_matches = {m.groups(): n for n in outputs[src_comp] if (m := rs.match(n))}
    dst_matches = {m.groups(): n for n in inputs[dst_comp] if (m := rd.match(n))}
    if not src_matches:
        raise ConfigError(f"connection {src} -> {dst}: {src_comp} has no output matching {src_pat!r}")
    if not dst_matches:
        raise ConfigError(f"connection {src} -> {dst}: {dst_comp} has no input matching {dst_pat!r}")
    if set(src_matches) != set(dst_matches):
        raise ConfigError(f"connection {src} -> {dst}: {len(src_matches)} outputs but {len(dst_matches)} inputs "
                          "match; the indices must agree")
    return [(src_comp, src_matches[k], dst_comp, dst_matches[k]) for k in sorted(src_matches)]


def expand_record(patterns: list[str], outputs: dict[str, list[str]]) -> list[tuple[str, str]]:
    """(component, output) pairs for the record patterns (all outputs when empty)."""
    if not patterns:
        return [(c, n) for c, names in outputs.items() for n in names]
    pairs = []
    for pat in patterns:
        if not isinstance(pat, str) or "." not in pat or pat.split(".", 1)[0] not in outputs:
            raise ConfigError(f"[output] record {pat!r}: write 'component.output' with a component of "
                              f"{', '.join(outputs)}")
        comp, var = pat.split(".", 1)
        r = re.compile("^" + re.escape(var).replace(r"\*", r"\d+") + "$")
        found = [n for n in outputs[comp] if r.match(n)]
        if not found:
            raise ConfigError(f"[output] record {pat!r}: {comp} has no output matching {var!r}")
        pairs += [(comp, n) for n in found]
    return pairs
