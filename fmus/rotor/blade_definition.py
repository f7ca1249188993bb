"""User-written blade definition: a TOML file ``[blade]`` plus a CSV of sectional properties.

Format (SI units; README "Aircraft and blade definitions")::

    [blade]
    radius = 8.178               # m, rotation axis to tip (along the undeformed blade axis)
    root = "hinged"              # "hinged" (coincident flap-lag hinge) or "cantilever"
    hinge_offset = 0.381         # m, rotation axis to the hinge / clamp: the elastic blade starts here
    precone_deg = 0.0
    pitch_link_stiffness = 1.0e5 # N m/rad, torsion spring at the root (pitch link / control system)
    lag_damper = 0.0             # N m s/rad at the lag hinge (hinged root only)
    elements = 10
    properties = "uh60a_blade.csv"
    # optional keys
    rotor_speed = 27.0           # rad/s, nominal (used when the CLI gets no --omega)
    torsion_root = "spring"      # "spring" (pitch_link_stiffness) or "clamped" (phi = 0 at the root)
    flap_hinge_stiffness = 0.0   # N m/rad (hinged root)
    lag_hinge_stiffness = 0.0    # N m/rad (hinged root)
    gauss_points = 6
    [[blade.point_mass]]         # optional, any number; on the elastic axis
    r = 8.0                      # m from the rotation axis
    mass = 1.0                   # kg

CSV columns (one header row, ``#`` comments allowed; properties linear between rows, a repeated
``r_m`` makes a step): ``r_m, mass_kg_per_m, EI_flap_Nm2, EI_lag_Nm2, GJ_Nm2, EA_N,
polar_inertia_kg_m, cg_offset_m, twist_deg, chord_m`` and optionally ``flap_inertia_kg_m``.
``polar_inertia_kg_m`` is the mass polar moment per length about the section mass centre;
``flap_inertia_kg_m`` is its flapwise part int rho z^2 dA (default 0: thin section, so that the
propeller moment acts with its full value). ``cg_offset_m`` is chordwise from the elastic axis,
positive towards the leading edge. Errors name the file and the key or column.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..common.config import ConfigError, Field, load_toml, validate
from ..common.interpolation import read_csv_table

REQUIRED_COLUMNS = ("r_m", "mass_kg_per_m", "EI_flap_Nm2", "EI_lag_Nm2", "GJ_Nm2", "EA_N",
                    "polar_inertia_kg_m", "cg_offset_m", "twist_deg", "chord_m")
OPTIONAL_COLUMNS = ("flap_inertia_kg_m",)

BLADE_SCHEMA = {
    "radius": Field("float", unit="m", description="rotation axis to blade tip", low=0.0, open_low=True),
    "root": Field("str", description="root boundary condition", choices=("hinged", "cantilever")),
    "hinge_offset": Field("float", unit="m", description="rotation axis to the hinge / clamp", low=0.0),
    "precone_deg": Field("float", 0.0, unit="deg", description="precone angle", low=-20.0, high=20.0),
    "pitch_link_stiffness": Field("float", unit="N m/rad", description="root torsion spring (pitch link)",
                                  low=0.0, open_low=True),
    "lag_damper": Field("float", 0.0, unit="N m s/rad", description="linear lag damper at the hinge", low=0.0),
    "elements": Field("int", unit="-", description="number of beam elements", low=1, high=200),
    "properties": Field("path", description="CSV of sectional properties"),
    "rotor_speed": Field("float", None, unit="rad/s", description="nominal rotor speed", low=0.0, open_low=True),
    "torsion_root": Field("str", "spring", description="root torsion condition", choices=("spring", "clamped")),
    "flap_hinge_stiffness": Field("float", 0.0, unit="N m/rad", description="flap hinge spring", low=0.0),
    "lag_hinge_stiffness": Field("float", 0.0, unit="N m/rad", description="lag hinge spring", low=0.0),
    "gauss_points": Field("int", 6, unit="-", description="Gauss points per element", low=2, high=12),
    "point_mass": Field("list", [], description="list of {r, mass} tables"),
}
POINT_MASS_SCHEMA = {
    "r": Field("float", unit="m", description="radial position from the rotation axis", low=0.0),
    "mass": Field("float", unit="kg", description="point mass on the elastic axis", low=0.0),
}


@dataclass
class SectionTable:
    """Sectional properties against r (m from the rotation axis), linear between rows."""

    r: np.ndarray
    columns: dict

    def __call__(self, name: str, r) -> np.ndarray:
        return np.interp(np.asarray(r, dtype=float), self.r, self.columns[name])


@dataclass
class BladeDefinition:
    radius: float
    root: str
    hinge_offset: float
    precone: float                 # rad
    pitch_link_stiffness: float
    lag_damper: float
    elements: int
    properties: SectionTable
    rotor_speed: float | None = None
    torsion_root: str = "spring"
    flap_hinge_stiffness: float = 0.0
    lag_hinge_stiffness: float = 0.0
    gauss_points: int = 6
    point_masses: list = field(default_factory=list)   # [(r, mass)]
    source: str = "<in memory>"

    @property
    def length(self) -> float:
        """Length of the elastic blade (hinge / clamp to tip), m."""
        return self.radius - self.hinge_offset


def read_section_table(path: str | Path) -> SectionTable:
    path = Path(path)
    try:
        header, data = read_csv_table(path)
    except (FileNotFoundError, ValueError) as exc:
        raise ConfigError(str(exc)) from None
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise ConfigError(f"blade properties {str(path)!r}: missing column {missing[0]!r}; "
                          f"required columns are {', '.join(REQUIRED_COLUMNS)}")
    unknown = [c for c in header if c not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS]
    if unknown:
        raise ConfigError(f"blade properties {str(path)!r}: unknown column {unknown[0]!r}; allowed are "
                          f"{', '.join(REQUIRED_COLUMNS + OPTIONAL_COLUMNS)}")
    if data.shape[0] < 2:
        raise ConfigError(f"blade properties {str(path)!r}: needs at least 2 rows, has {data.shape[0]}")
    cols = {name: data[:, header.index(name)] for name in header}
    cols.setdefault("flap_inertia_kg_m", np.zeros(data.shape[0]))
    for name, values in cols.items():
        if not np.all(np.isfinite(values)):
            i = int(np.flatnonzero(~np.isfinite(values))[0])
            raise ConfigError(f"blade properties {str(path)!r}: column {name!r} row {i + 1} is not finite")
    r = cols["r_m"]
    if np.any(np.diff(r) < 0.0):
        i = int(np.flatnonzero(np.diff(r) < 0.0)[0])
        raise ConfigError(f"blade properties {str(path)!r}: column 'r_m' must not decrease; row {i + 2} "
                          f"= {r[i + 1]} follows {r[i]}")
    positive = ("EI_flap_Nm2", "EI_lag_Nm2", "GJ_Nm2", "EA_N")
    nonneg = ("mass_kg_per_m", "polar_inertia_kg_m", "chord_m", "flap_inertia_kg_m")
    for name in positive:
        if np.any(cols[name] <= 0.0):
            i = int(np.flatnonzero(cols[name] <= 0.0)[0])
            raise ConfigError(f"blade properties {str(path)!r}: column {name!r} row {i + 1} = {cols[name][i]}: "
                              f"must be > 0")
    for name in nonneg:
        if np.any(cols[name] < 0.0):
            i = int(np.flatnonzero(cols[name] < 0.0)[0])
            raise ConfigError(f"blade properties {str(path)!r}: column {name!r} row {i + 1} = {cols[name][i]}: "
                              f"must be >= 0")
    if np.any(cols["flap_inertia_kg_m"] > cols["polar_inertia_kg_m"]):
        i = int(np.flatnonzero(cols["flap_inertia_kg_m"] > cols["polar_inertia_kg_m"])[0])
        raise ConfigError(f"blade properties {str(path)!r}: column 'flap_inertia_kg_m' row {i + 1} exceeds "
                          f"'polar_inertia_kg_m' (it is a part of it)")
    return SectionTable(r=r, columns=cols)


def check_definition(d: BladeDefinition) -> BladeDefinition:
    """Cross-key checks (the per-key ranges are in BLADE_SCHEMA)."""
    where = f"{d.source} [blade]"
    if not d.hinge_offset < d.radius:
        raise ConfigError(f"{where} hinge_offset = {d.hinge_offset}: must be less than radius = {d.radius}")
    r = d.properties.r
    tol = 1e-6 * d.radius
    if r[0] > d.hinge_offset + tol or r[-1] < d.radius - tol:
        raise ConfigError(f"{where} properties: column 'r_m' spans [{r[0]}, {r[-1]}] m but must cover "
                          f"hinge_offset..radius = [{d.hinge_offset}, {d.radius}] m")
    if d.root == "cantilever" and (d.lag_damper > 0 or d.flap_hinge_stiffness > 0 or d.lag_hinge_stiffness > 0):
        raise ConfigError(f"{where} lag_damper / flap_hinge_stiffness / lag_hinge_stiffness need root = 'hinged'")
    for i, (rp, _) in enumerate(d.point_masses):
        if not d.hinge_offset <= rp <= d.radius:
            raise ConfigError(f"{where} point_mass[{i}] r = {rp}: must lie in hinge_offset..radius "
                              f"= [{d.hinge_offset}, {d.radius}] m")
    return d


def load_blade_definition(path: str | Path) -> BladeDefinition:
    """Read and validate a blade TOML (and its CSV, relative to the TOML's folder)."""
    path = Path(path)
    doc = load_toml(path)
    if "blade" not in doc:
        raise ConfigError(f"{str(path)!r}: missing table [blade]")
    extra = sorted(set(doc) - {"blade"})
    if extra:
        raise ConfigError(f"{str(path)!r}: unknown table [{extra[0]}]; only [blade] is allowed")
    where = f"{str(path)!r} [blade]"
    v = validate(doc["blade"], BLADE_SCHEMA, where, base_dir=path.parent)
    masses = []
    for i, pm in enumerate(v["point_mass"]):
        pv = validate(pm, POINT_MASS_SCHEMA, f"{where} point_mass[{i}]")
        masses.append((pv["r"], pv["mass"]))
    d = BladeDefinition(
        radius=v["radius"], root=v["root"], hinge_offset=v["hinge_offset"],
        precone=math.radians(v["precone_deg"]), pitch_link_stiffness=v["pitch_link_stiffness"],
        lag_damper=v["lag_damper"], elements=v["elements"], properties=read_section_table(v["properties"]),
        rotor_speed=v["rotor_speed"], torsion_root=v["torsion_root"],
        flap_hinge_stiffness=v["flap_hinge_stiffness"], lag_hinge_stiffness=v["lag_hinge_stiffness"],
        gauss_points=v["gauss_points"], point_masses=masses, source=repr(str(path)))
    return check_definition(d)


def uniform_blade(length: float, mass: float, EI_flap: float, EI_lag: float, GJ: float, EA: float,
                  polar_inertia: float, *, hinge_offset: float = 0.0, root: str = "cantilever",
                  cg_offset: float = 0.0, flap_inertia: float = 0.0, twist: float = 0.0,
                  elements: int = 10, pitch_link_stiffness: float = 1.0, torsion_root: str = "clamped",
                  precone: float = 0.0, point_masses=(), gauss_points: int = 6, chord: float = 0.1,
                  lag_damper: float = 0.0, flap_hinge_stiffness: float = 0.0,
                  lag_hinge_stiffness: float = 0.0) -> BladeDefinition:
    """A uniform blade built in memory (verification cases). ``twist`` in rad, constant."""
    r = np.array([hinge_offset, hinge_offset + length])
    ones = np.ones(2)
    cols = {"r_m": r, "mass_kg_per_m": mass * ones, "EI_flap_Nm2": EI_flap * ones, "EI_lag_Nm2": EI_lag * ones,
            "GJ_Nm2": GJ * ones, "EA_N": EA * ones, "polar_inertia_kg_m": polar_inertia * ones,
            "cg_offset_m": cg_offset * ones, "twist_deg": math.degrees(twist) * ones, "chord_m": chord * ones,
            "flap_inertia_kg_m": flap_inertia * ones}
    d = BladeDefinition(radius=hinge_offset + length, root=root, hinge_offset=hinge_offset, precone=precone,
                        pitch_link_stiffness=pitch_link_stiffness, lag_damper=lag_damper, elements=elements,
                        properties=SectionTable(r=r, columns=cols), torsion_root=torsion_root,
                        flap_hinge_stiffness=flap_hinge_stiffness, lag_hinge_stiffness=lag_hinge_stiffness,
                        gauss_points=gauss_points, point_masses=list(point_masses))
    return check_definition(d)
