"""Blade definition files (TOML + CSV): the shipped UH-60A blade loads, and wrong input gives an
error that names the key or the column."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fmus.common.config import ConfigError, data_dir
from fmus.rotor.blade_definition import REQUIRED_COLUMNS, load_blade_definition

GOOD_TOML = """[blade]
radius = 5.0
root = "hinged"
hinge_offset = 0.3
precone_deg = 2.0
pitch_link_stiffness = 1.0e5
lag_damper = 100.0
elements = 6
properties = "props.csv"
[[blade.point_mass]]
r = 4.0
mass = 1.5
"""
GOOD_CSV = ",".join(REQUIRED_COLUMNS) + "\n0.3,10,1e5,1e6,5e4,1e8,0.1,0.0,8,0.5\n5.0,10,1e5,1e6,5e4,1e8,0.1,0.01,-8,0.5\n"


def write(tmp_path, toml=GOOD_TOML, csv=GOOD_CSV):
    (tmp_path / "props.csv").write_text(csv)
    p = tmp_path / "blade.toml"
    p.write_text(toml)
    return p


def test_shipped_uh60a_definition_loads():
    d = load_blade_definition(data_dir() / "uh60a" / "uh60a_blade.toml")
    assert d.root == "hinged" and d.hinge_offset == 0.381 and d.rotor_speed == 27.0
    assert d.properties.r[0] == 0.381 and abs(d.properties.r[-1] - d.radius) < 1e-3
    assert d.point_masses == [(0.3842, 3.479)]


def test_good_definition_values(tmp_path):
    d = load_blade_definition(write(tmp_path))
    assert d.precone == pytest.approx(math.radians(2.0))
    assert d.length == pytest.approx(4.7)
    assert d.properties("twist_deg", np.array([2.65])) == pytest.approx(0.0)
    assert d.properties("flap_inertia_kg_m", np.array([1.0])) == pytest.approx(0.0)   # optional column
    assert d.torsion_root == "spring" and d.gauss_points == 6


@pytest.mark.parametrize("edit, needle", [
    (lambda t, c: (t.replace('root = "hinged"', 'root = "teetering"'), c), "root"),
    (lambda t, c: (t.replace("elements = 6", "elements = 0"), c), "elements"),
    (lambda t, c: (t.replace("radius = 5.0", "radius = -5.0"), c), "radius"),
    (lambda t, c: (t.replace("lag_damper = 100.0", "lag_dampr = 100.0"), c), "lag_dampr"),
    (lambda t, c: (t.replace("pitch_link_stiffness = 1.0e5\n", ""), c), "pitch_link_stiffness"),
    (lambda t, c: (t.replace('properties = "props.csv"', 'properties = "none.csv"'), c), "properties"),
    (lambda t, c: (t.replace("hinge_offset = 0.3", "hinge_offset = 6.0"), c), "hinge_offset"),
    (lambda t, c: (t.replace("r = 4.0", "r = 7.0"), c), "point_mass[0]"),
    (lambda t, c: (t.replace("mass = 1.5", "mass = -1.5"), c), "mass"),
    (lambda t, c: (t.replace('root = "hinged"', 'root = "cantilever"'), c), "lag_damper"),
    (lambda t, c: (t, c.replace("EI_lag_Nm2", "EI_edge_Nm2")), "EI_lag_Nm2"),
    (lambda t, c: (t, c.replace("chord_m", "chord_m,extra").replace(",0.5\n", ",0.5,1\n")), "extra"),
    (lambda t, c: (t, c.replace("5.0,10,1e5", "0.2,10,1e5")), "r_m"),
    (lambda t, c: (t, c.replace("0.3,10,1e5,1e6,5e4", "0.3,10,1e5,1e6,-5e4")), "GJ_Nm2"),
    (lambda t, c: (t, c.replace("5.0,10", "4.0,10")), "r_m"),
])
def test_errors_name_the_key_or_column(tmp_path, edit, needle):
    toml, csv = edit(GOOD_TOML, GOOD_CSV)
    with pytest.raises(ConfigError) as exc:
        load_blade_definition(write(tmp_path, toml, csv))
    assert needle in str(exc.value), str(exc.value)
