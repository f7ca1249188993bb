"""UH-60A blade (shipped definition fmus/data/uh60a/uh60a_blade.toml) against Li & Chen 2010, Table 1.

Reference: Li & Chen (2010) Table 1, UMARC column (Sitaraman 2003 as quoted), per-rev rotating
natural frequencies at 27.0 rad/s, transcribed in fmus/data/uh60a/flight_test_counters.json.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from fmus.common.config import data_dir
from fmus.rotor.blade import ElasticBlade
from fmus.rotor.blade_definition import load_blade_definition
from fmus.rotor.modes import rotating_modes

TABLE1 = json.loads((data_dir() / "uh60a" / "flight_test_counters.json").read_text())["table1_rotating_frequencies_per_rev"]


@pytest.fixture(scope="module")
def uh60a():
    d = load_blade_definition(data_dir() / "uh60a" / "uh60a_blade.toml")
    return d, rotating_modes(ElasticBlade(d, 27.0), 14)


def test_mass_properties_match_genhel(uh60a):
    """Reference: GenHel (main_rotor_global.json) blade weight 116.5 kg, S_beta 385.7 kg m,
    I_beta 2050.8 kg m^2 about the hinge. The shipped table (Yeo/Dymore from 0.818 m, Davis
    inboard, root lump) must agree within 3.5 % (the Dymore linear interpolation between stations
    differs from the Davis steps; SOURCES.md: the Davis table alone gives 118.9 kg, 386.4, 2052.1).
    """
    d, _ = uh60a
    r = np.linspace(d.hinge_offset, d.radius, 200001)
    m = d.properties("mass_kg_per_m", r)
    e = d.hinge_offset
    mass = np.trapezoid(m, r) + sum(p[1] for p in d.point_masses)
    S = np.trapezoid(m * (r - e), r) + sum(p[1] * (p[0] - e) for p in d.point_masses)
    I = np.trapezoid(m * (r - e) ** 2, r) + sum(p[1] * (p[0] - e) ** 2 for p in d.point_masses)
    print(f"mass {mass:.1f} kg, S {S:.1f} kg m, I {I:.1f} kg m^2")
    assert abs(mass / 116.528 - 1) < 0.035
    assert abs(S / 385.66 - 1) < 0.035
    assert abs(I / 2050.8 - 1) < 0.035


def test_table1_flap_and_lag_within_5_percent(uh60a):
    """Each flap and lag mode of Table 1 within 5 % of UMARC (the project's tolerance; Li & Chen's own
    calculation differs from UMARC by up to 2 % for these modes). Torsion is printed, not asserted
    here: it is set by the assumed pitch-link stiffness (next test)."""
    _, res = uh60a
    lab = res.by_label()
    worst = 0.0
    print("\nmode        UMARC   Li&Chen   ours    error%")
    for key, (umarc, lichen) in ((k, v) for k, v in TABLE1.items() if not k.startswith("_")):
        ours = lab[key].per_rev
        err = 100 * (ours / umarc - 1)
        print(f"{key:10s} {umarc:7.3f} {lichen:8.3f} {ours:8.3f} {err:+7.2f}")
        if not key.startswith("torsion"):
            worst = max(worst, abs(err))
    assert worst < 5.0


def test_torsion_depends_on_the_assumed_pitch_link_stiffness(uh60a):
    """The pitch-link stiffness is not public; the shipped 3.2e4 N m/rad was chosen to put torsion 1
    at the UMARC 3.88 /rev (a calibration, stated in the TOML). This test records the dependence:
    with the assumed value torsion 1 is within 1 % of UMARC and torsion 2 (not calibrated) within
    5 %; doubling the stiffness raises torsion 1 by more than 5 % while flap 1, flap 2 and lag 1
    move by less than 0.5 % (the stiffness matters for torsion only)."""
    d, res = uh60a
    lab = res.by_label()
    assert abs(lab["torsion_1"].per_rev / TABLE1["torsion_1"][0] - 1) < 0.01
    assert abs(lab["torsion_2"].per_rev / TABLE1["torsion_2"][0] - 1) < 0.05
    d2 = load_blade_definition(data_dir() / "uh60a" / "uh60a_blade.toml")
    d2.pitch_link_stiffness *= 2.0
    lab2 = rotating_modes(ElasticBlade(d2, 27.0), 14, q0=res.steady_q).by_label()
    print(f"torsion 1: {lab['torsion_1'].per_rev:.3f} -> {lab2['torsion_1'].per_rev:.3f} /rev with 2 x k")
    assert lab2["torsion_1"].per_rev > 1.05 * lab["torsion_1"].per_rev
    for key in ("flap_1", "flap_2", "lag_1"):
        assert abs(lab2[key].per_rev / lab[key].per_rev - 1) < 0.005
