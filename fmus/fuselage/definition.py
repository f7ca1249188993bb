"""Aircraft definition (TOML) loader: validation, unit conversion and station-to-body geometry.

Reads a file like ``fmus/data/uh60a/uh60a.toml`` with ``fmus.common.config`` schemas, so that an
unknown key, a missing key, a wrong type, a value out of range or a missing table file gives a
``ConfigError`` naming the file, the section, the key and what is allowed. Locations are station
coordinates [FS, BL, WL] in m; body axes at the fuselage c.g. (x fwd, y stbd, z down) follow as
``x = -(FS - FS_cg), y = BL - BL_cg, z = -(WL - WL_cg)``. Keys ending in ``_deg`` are converted to
radians for the fuselage's own objects; ``sections`` keeps the validated values of the fuselage's
sections under their file names, degrees included. ``[main_rotor]`` is validated by the shared
schema of ``fmus.common.main_rotor`` (the rotor FMU does not ship this package) and is passed on
as a ``MainRotorDefinition`` (SI, radians; hub still in station coordinates). With ``remove_blades`` the main-rotor blades (point masses at the hub centre) are
removed from the gross mass and c.g., because the rotor component carries them (J-GenHel does
the same).

The fuselage component uses everything except the main-rotor entries other than the hub
position, shaft tilt and blade mass; the rest of ``main_rotor`` is there for the rotor and inflow
components, which read the same section with ``load_main_rotor``. The ``blade`` file and the
airfoil files named there must exist (checked by the shared schema); their contents are read by
the rotor.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..common.config import ConfigError, Field, data_dir, load_toml, validate
from ..common.main_rotor import MainRotorDefinition, main_rotor_from_section
from .aerodynamics import FuselageAerodynamics, LiftingSurface, TailInterference, read_empennage
from .rigid_body import inertia_tensor
from .rotor_wake import MainRotorWake
from .tail_rotor import TailRotor, TailRotorData

DEG = np.pi / 180.0


def default_definition_path() -> Path:
    return data_dir() / "uh60a" / "uh60a.toml"


def _location(description: str) -> Field:
    return Field("float_list", unit="m", description=description, low=-100.0, high=100.0,
                 check=lambda v: len(v) == 3, check_text="three numbers [FS, BL, WL] in m")


def _positive(unit: str, description: str, high: float | None = None, default: Any = None) -> Field:
    kw = {} if default is None else {"default": default}
    return Field("float", unit=unit, description=description, low=0.0, open_low=True, high=high, **kw)


SCHEMAS: dict[str, dict[str, Field]] = {
    "aircraft": {
        "name": Field("str", description="aircraft name"),
        "gravity": Field("float", 9.80665, "m/s^2", "gravitational acceleration", low=0.0, high=30.0),
    },
    "mass": {
        "gross_mass": _positive("kg", "gross mass including the main-rotor blades", 1e6),
        "gross_cg": _location("c.g. of the gross mass"),
        "remove_blades": Field("bool", True, description="remove the main-rotor blades (carried by the rotor)"),
        "ixx": _positive("kg m^2", "roll moment of inertia about the c.g.", 1e8),
        "iyy": _positive("kg m^2", "pitch moment of inertia about the c.g.", 1e8),
        "izz": _positive("kg m^2", "yaw moment of inertia about the c.g.", 1e8),
        "ixz": Field("float", 0.0, "kg m^2", "product of inertia integral(x z dm)", low=-1e8, high=1e8),
    },
    "fuselage_aerodynamics": {
        "enabled": Field("bool", True, description="include the fuselage aerodynamic loads"),
        "reference_point": _location("aerodynamic reference point of the tables"),
        "alpha_table": Field("path", description="D/q, L/q, M/q vs alpha"),
        "beta_table": Field("path", description="Y/q, dL/q, R/q, N/q vs psi_w"),
        "abs_beta_table": Field("path", description="dD/q, dM/q vs |psi_w|"),
    },
    "stabilator": {
        "enabled": Field("bool", True, description="include the stabilator"),
        "area": _positive("m^2", "stabilator area", 100.0),
        "location": _location("stabilator aerodynamic centre"),
        "dihedral_deg": Field("float", 0.0, "deg", "stabilator dihedral (roll of its frame)", low=-90.0, high=90.0),
        "table": Field("path", description="empennage CL/CD table"),
        "incidence_min_deg": Field("float", unit="deg", description="lowest incidence", low=-90.0, high=90.0),
        "incidence_max_deg": Field("float", unit="deg", description="highest incidence", low=-90.0, high=90.0),
        "collective_datum_offset_deg": Field("float", 0.0, "deg", "GenHel blade collective (root of its twist "
                                             "table) minus the rotor component's collective, for the GenHel "
                                             "stabilator schedule", low=-45.0, high=45.0),
    },
    "fin": {
        "enabled": Field("bool", True, description="include the vertical fin"),
        "area": _positive("m^2", "fin area", 100.0),
        "location": _location("fin aerodynamic centre"),
        "dihedral_deg": Field("float", -90.0, "deg", "roll of the fin frame (-90: vertical)", low=-180.0, high=180.0),
        "incidence_deg": Field("float", 0.0, "deg", "fin incidence", low=-90.0, high=90.0),
        "table": Field("path", description="empennage CL/CD table"),
    },
    "interference": {
        "enabled": Field("bool", True, description="include fuselage-on-tail interference"),
        "table": Field("path", description="GenHel interference tables"),
        "main_rotor_wake": Field("bool", False, description="main-rotor wake on the fuselage and stabilator "
                                 "(GenHel EK tables of the same file; needs the main-rotor inputs)"),
    },
    "tail_rotor": {
        "enabled": Field("bool", True, description="include the tail rotor"),
        "location": _location("tail-rotor hub centre"),
        "cant_deg": Field("float", unit="deg", description="cant of the thrust axis up from horizontal",
                          low=-90.0, high=90.0),
        "radius": _positive("m", "tail-rotor radius", 10.0),
        "chord": _positive("m", "blade chord", 2.0),
        "number_of_blades": Field("int", unit="-", description="number of blades", low=1, high=12),
        "rotor_speed": _positive("rad/s", "tail-rotor speed", 1000.0),
        "twist_deg": Field("float", unit="deg", description="linear twist root to tip", low=-45.0, high=45.0),
        "lift_slope": _positive("1/rad", "section lift slope", 10.0),
        "tip_loss_factor": _positive("-", "tip-loss factor B", 1.0),
        "drag_coefficients": Field("float_list", unit="-", description="D0, D1 (1/rad), D2 (1/rad^2)",
                                   low=-10.0, high=10.0, check=lambda v: len(v) == 3,
                                   check_text="three numbers D0, D1, D2"),
        "tan_delta3": Field("float", 0.0, "-", "tan of the pitch-flap coupling angle", low=-5.0, high=5.0),
        "coning_per_thrust": Field("float", 0.0, "rad/N", "quasi-static coning per thrust", low=0.0, high=1e-3),
        "collective_reference_radius": Field("float", 0.75, "-", "r/R at which tail.theta0 is the pitch",
                                             low=0.0, high=1.0),
        "rotation": Field("str", choices=("top_blade_forward", "top_blade_aft"),
                          description="direction of rotation"),
        "blockage_factor": Field("float", 1.0, "-", "thrust ratio from fin blockage in hover", low=0.0, high=1.0,
                                 open_low=True),
        "blockage_speed": _positive("m/s", "speed above which there is no blockage", 200.0, default=15.433333),
    },
}


# Section order of the file; [main_rotor] is validated by fmus.common.main_rotor (one schema for the
# fuselage, rotor and inflow components).
SECTION_NAMES: tuple[str, ...] = ("aircraft", "mass", "main_rotor") + tuple(n for n in SCHEMAS if n not in ("aircraft", "mass"))


@dataclass
class AircraftDefinition:
    """A validated aircraft, in SI units, positions in body axes relative to the fuselage c.g."""

    path: Path
    name: str
    gravity: float
    mass: float
    cg_station: np.ndarray
    inertia: np.ndarray
    hub_position: np.ndarray
    shaft_tilt: float
    shaft_lateral_tilt: float
    main_rotor: MainRotorDefinition
    fuselage: FuselageAerodynamics | None
    stabilator: LiftingSurface | None
    stabilator_incidence_limits: tuple[float, float]
    fin: LiftingSurface | None
    fin_incidence: float
    interference: TailInterference
    tail_rotor: TailRotor | None
    rotor_wake: MainRotorWake | None = None
    collective_datum_offset: float = 0.0
    sections: dict[str, dict[str, Any]] = field(repr=False, default_factory=dict)

    def body_position(self, station: np.ndarray) -> np.ndarray:
        return station_to_body(station, self.cg_station)


def station_to_body(station, cg_station) -> np.ndarray:
    fs, bl, wl = np.asarray(station, dtype=float)
    fs0, bl0, wl0 = np.asarray(cg_station, dtype=float)
    return np.array([-(fs - fs0), bl - bl0, -(wl - wl0)])


def load_definition(path: str | Path | None = None, gross_mass: float | None = None,
                    gross_cg: np.ndarray | None = None) -> AircraftDefinition:
    """Load and validate an aircraft definition TOML (default: the shipped UH-60A).

    ``gross_mass`` (kg, with the main-rotor blades) and ``gross_cg`` ([FS, BL, WL] in m) replace the
    file's values: a flight condition's loading. The inertia is the file's (a c.g. or weight
    change of a few per cent changes it by less than the uncertainty of the published values)."""
    path = Path(path) if path is not None else default_definition_path()
    raw = load_toml(path)
    where = str(path)
    unknown = sorted(set(raw) - set(SECTION_NAMES))
    if unknown:
        raise ConfigError(f"{where}: unknown section [{unknown[0]}]; allowed sections are "
                          f"{', '.join('[' + s + ']' for s in SECTION_NAMES)}")
    base = path.parent
    sec: dict[str, dict[str, Any]] = {}
    for name in SECTION_NAMES:  # in file order, so the first wrong key of the file is the one reported
        if name == "main_rotor":
            rotor = main_rotor_from_section(raw.get(name, {}), f"{where} [{name}]", base, source=path)
        else:
            sec[name] = validate(raw.get(name, {}), SCHEMAS[name], f"{where} [{name}]", base)

    mass_s = sec["mass"]
    gross_cg = np.array(mass_s["gross_cg"] if gross_cg is None else gross_cg, dtype=float)
    hub_station = np.array(rotor.hub_location)
    mass = mass_s["gross_mass"] if gross_mass is None else float(gross_mass)
    cg = gross_cg.copy()
    if mass_s["remove_blades"]:
        blades = rotor.number_of_blades * rotor.blade_mass
        if blades >= mass:
            raise ConfigError(f"{where} [mass] gross_mass = {mass!r}: must exceed the blade mass {blades:g} kg "
                              "that remove_blades takes away")
        cg = (mass * gross_cg - blades * hub_station) / (mass - blades)
        mass -= blades
    inertia = inertia_tensor(mass_s["ixx"], mass_s["iyy"], mass_s["izz"], mass_s["ixz"])
    if np.linalg.eigvalsh(inertia)[0] <= 0.0:
        raise ConfigError(f"{where} [mass] ixz = {mass_s['ixz']!r}: the inertia tensor is not positive definite")

    def body(station) -> np.ndarray:
        return station_to_body(station, cg)

    fus_s = sec["fuselage_aerodynamics"]
    fuselage = None
    if fus_s["enabled"]:
        fuselage = FuselageAerodynamics(fus_s["alpha_table"], fus_s["beta_table"], fus_s["abs_beta_table"],
                                        body(fus_s["reference_point"]))

    stab_s, fin_s = sec["stabilator"], sec["fin"]
    limits = (stab_s["incidence_min_deg"] * DEG, stab_s["incidence_max_deg"] * DEG)
    if limits[0] >= limits[1]:
        raise ConfigError(f"{where} [stabilator] incidence_min_deg = {stab_s['incidence_min_deg']!r}: "
                          f"must be below incidence_max_deg = {stab_s['incidence_max_deg']!r}")
    stabilator = None
    if stab_s["enabled"]:
        angle, cl, cd = read_empennage(stab_s["table"])["stabilator"]
        stabilator = LiftingSurface("stabilator", stab_s["area"], body(stab_s["location"]),
                                    stab_s["dihedral_deg"] * DEG, angle, cl, cd)
    fin = None
    if fin_s["enabled"]:
        angle, cl, cd = read_empennage(fin_s["table"])["fin"]
        fin = LiftingSurface("fin", fin_s["area"], body(fin_s["location"]), fin_s["dihedral_deg"] * DEG,
                             angle, cl, cd)

    int_s = sec["interference"]
    interference = TailInterference(int_s["table"] if int_s["enabled"] else None)
    rotor_wake = None
    if int_s["enabled"] and int_s["main_rotor_wake"]:
        try:
            rotor_wake = MainRotorWake(int_s["table"])
        except ValueError as exc:
            raise ConfigError(f"{where} [interference] main_rotor_wake = true: {exc}") from None

    tr_s = sec["tail_rotor"]
    tail_rotor = None
    if tr_s["enabled"]:
        tail_rotor = TailRotor(TailRotorData(
            radius=tr_s["radius"], chord=tr_s["chord"], number_of_blades=tr_s["number_of_blades"],
            rotor_speed=tr_s["rotor_speed"], twist=tr_s["twist_deg"] * DEG, lift_slope=tr_s["lift_slope"],
            tip_loss=tr_s["tip_loss_factor"], drag_coefficients=tuple(tr_s["drag_coefficients"]),
            tan_delta3=tr_s["tan_delta3"], coning_per_thrust=tr_s["coning_per_thrust"],
            reference_radius=tr_s["collective_reference_radius"], cant=tr_s["cant_deg"] * DEG,
            location=body(tr_s["location"]),
            reaction_sign=1.0 if tr_s["rotation"] == "top_blade_forward" else -1.0,
            blockage_factor=tr_s["blockage_factor"], blockage_speed=tr_s["blockage_speed"]))

    return AircraftDefinition(
        path=path, name=sec["aircraft"]["name"], gravity=sec["aircraft"]["gravity"], mass=float(mass),
        cg_station=cg, inertia=inertia, hub_position=body(hub_station),
        shaft_tilt=rotor.shaft_tilt, shaft_lateral_tilt=rotor.shaft_lateral_tilt,
        main_rotor=rotor, fuselage=fuselage, stabilator=stabilator, stabilator_incidence_limits=limits,
        fin=fin, fin_incidence=fin_s["incidence_deg"] * DEG, interference=interference, tail_rotor=tail_rotor,
        sections=sec, rotor_wake=rotor_wake, collective_datum_offset=stab_s["collective_datum_offset_deg"] * DEG)
