"""Rotating uniform beams against the reference tables of tests/data/references/structures/.

Each test names its reference and tolerance. The blades are built in memory with
``uniform_blade``: L = 1 m, m = 1 kg/m, EI = 1 N m^2, so lambda = Omega sqrt(m L^4/EI) = Omega and
the nondimensional frequency is omega in rad/s. EA = 1e8 N (stretch under the centrifugal
tension below 1e-6, i.e. the inextensible limit of the tables) and a negligible polar inertia
(1e-8 kg m: no rotary inertia, as in the Euler-Bernoulli tables) unless stated.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from fmus.rotor.blade import ElasticBlade
from fmus.rotor.blade_definition import uniform_blade
from fmus.rotor.modes import rotating_modes

REF = Path(__file__).parent / "data" / "references" / "structures"


def read_table(name):
    with (REF / name).open() as fh:
        rows = list(csv.reader(line for line in fh if not line.startswith("#")))
    head = rows[0]
    data = np.array([[float(c) if c else np.nan for c in r] for r in rows[1:]])
    return {h: data[:, i] for i, h in enumerate(head)}


def frequencies(blade, kind, n_modes=8, q0=None):
    res = rotating_modes(blade, n_modes, q0=q0)
    return np.array([m.frequency_hz * 2 * np.pi for m in res.modes if m.type == kind]), res


def beam(**kw):
    args = dict(length=1.0, mass=1.0, EI_flap=1.0, EI_lag=1.0e3, GJ=1.0, EA=1.0e8, polar_inertia=1e-8)
    args.update(kw)
    return uniform_blade(**args)


def test_flap_cantilever_wright_table():
    """Wright, Smith, Thresher & Wang (1982) J. Appl. Mech. 49:197, as tabulated by Bir (2009)
    Table 3a (3 decimals): uniform rotating cantilever, flap modes 1-3 for lambda = 0..12.

    Tolerance 1e-3 absolute (the table's precision), with 36 equal elements: the Hermite discretisation
    error of mode 3 is then 1.2e-4 and the published 3-decimal values are double-rounded by up
    to 8e-4 (pitfall 1 of the reference notes). The own 60-digit Frobenius values in the same
    file are checked at 2e-4 absolute for modes 1-3.
    """
    t = read_table("rotating_beam_flap_published_vs_own.csv")
    # 4 Gauss points integrate the uniform-beam integrands (polynomials of degree <= 6) exactly
    blade = ElasticBlade(beam(elements=36, gauss_points=4), 0.0)
    worst_pub = worst_own = 0.0
    q_prev, lam_prev = None, 0.0
    for i, lam in enumerate(t["lambda"]):
        blade.rotor_speed = float(lam)
        guess = None if lam_prev == 0.0 else q_prev * (lam / lam_prev) ** 2   # continuation in Omega
        flap, res = frequencies(blade, "flap", 6, guess)
        q_prev, lam_prev = res.steady_q, float(lam)
        pub = np.array([t[f"pub_wright_mode{k}"][i] for k in (1, 2, 3)])
        own = np.array([t[f"own_mode{k}"][i] for k in (1, 2, 3)])
        worst_pub = max(worst_pub, np.max(np.abs(flap[:3] - pub)))
        worst_own = max(worst_own, np.max(np.abs(flap[:3] - own)))
    print(f"Wright flap: worst |error| vs published {worst_pub:.2e}, vs own exact {worst_own:.2e}")
    assert worst_pub < 1e-3
    assert worst_own < 2e-4


def test_flap_mesh_convergence_is_fourth_order():
    """h^4 convergence of the Hermite flap frequencies (pitfall 7): errors against the exact
    Frobenius values of rotating_beam_flap_clamped.csv (6 decimals) at lambda = 0 and 6, modes 2
    and 3, with 4, 8 and 16 elements. The order log2(e_8 / e_16) must lie in [3.8, 4.2]
    (asymptotic order 4). Mode 1 is left out: its error at 16 elements (about 3e-7) is below the
    table's 6-decimal precision."""
    t = read_table("rotating_beam_flap_clamped.csv")
    for lam in (0.0, 6.0):
        i = int(np.flatnonzero(t["lambda"] == lam)[0])
        exact = np.array([t[f"mode{k}"][i] for k in (2, 3)])
        errs = []
        for n in (4, 8, 16):
            blade = ElasticBlade(beam(elements=n), lam)
            errs.append(frequencies(blade, "flap", 6)[0][1:3] - exact)
        errs = np.array(errs)
        assert np.all(errs > 0), "the Hermite element bounds the frequencies from above"
        orders = np.log2(errs[:-1] / errs[1:])
        print(f"lambda={lam}: observed orders (4->8, 8->16) {np.round(orders, 3).tolist()}")
        assert np.all((orders[-1] > 3.8) & (orders[-1] < 4.2)), orders


def test_lag_cantilever_inextensible_table():
    """rotating_beam_lag_clamped_inextensible.csv (own Legendre-Galerkin, exactly
    sqrt(omega_flap^2 - lambda^2)): lag modes 1-3 with hub offset delta = 0, 0.1, 0.5, 1.

    The (K, M) eigenproblem without Coriolis coupling and a nearly inextensible beam is the
    model of that table (pitfall 2). Tolerance 2e-3 relative with 12 elements (discretisation of
    mode 3 about 1e-4 relative; the lag stiffness includes the -m Omega^2 v term exactly).
    lambda = 4 and 12 for every delta of the table.
    """
    t = read_table("rotating_beam_lag_clamped_inextensible.csv")
    worst = 0.0
    rows = [i for i in range(t["delta"].size) if t["lambda"][i] in (4.0, 12.0)]
    for delta in sorted(set(t["delta"][rows])):
        blade = ElasticBlade(beam(EI_flap=1e3, EI_lag=1.0, hinge_offset=float(delta), elements=12), 0.0)
        q_prev, lam_prev = None, 0.0
        for i in [i for i in rows if t["delta"][i] == delta]:
            lam = float(t["lambda"][i])
            blade.rotor_speed = lam
            guess = None if lam_prev == 0.0 else q_prev * (lam / lam_prev) ** 2
            lag, res = frequencies(blade, "lag", 6, guess)
            q_prev, lam_prev = res.steady_q, lam
            ref = np.array([t[f"mode{k}"][i] for k in (1, 2, 3)])
            worst = max(worst, np.max(np.abs(lag[:3] / ref - 1)))
    print(f"lag inextensible: worst relative error {worst:.2e} over {len(rows)} cases")
    assert worst < 2e-3


def test_torsion_with_propeller_moment_closed_form():
    """rotating_torsion_uniform.csv, exact column: thin section (I_m3 = 0), omega_n^2 =
    ((2n-1) pi/2)^2 + lambda_t^2 with lambda_t = Omega sqrt(I_theta L^2/GJ) (Johnson; Hodges &
    Dowell propeller moment). GJ = I_theta = 1 so lambda_t = Omega. EA = 1e10 makes the trapeze
    (tension-torsion, T k_A^2 with k_A^2 = 2 EI/EA) effect below 1e-9. Tolerance 1e-4 relative
    with 16 elements (quadratic torsion element, O(h^4): mode 3 error 4e-5)."""
    t = read_table("rotating_torsion_uniform.csv")
    worst = 0.0
    blade = ElasticBlade(beam(GJ=1.0, polar_inertia=1.0, EI_flap=1.0, EI_lag=1.0, EA=1e10, elements=16), 0.0)
    q_prev, lam_prev = None, 0.0
    for i, lam in enumerate(t["lambda_t"]):
        blade.rotor_speed = float(lam)
        guess = None if lam_prev == 0.0 else q_prev * (lam / lam_prev) ** 2
        tor, res = frequencies(blade, "torsion", 14, guess)
        q_prev, lam_prev = res.steady_q, float(lam)
        exact = np.array([t[f"exact_mode{k}"][i] for k in (1, 2, 3)])
        worst = max(worst, np.max(np.abs(tor[:3] / exact - 1)))
    print(f"torsion propeller moment: worst relative error {worst:.2e}")
    assert worst < 1e-4


def test_hinged_nearly_rigid_blade_formulas():
    """rigid_blade_hinge_offset.csv: nu_beta^2 = 1 + (3/2) e/(1-e), nu_zeta^2 = (3/2) e/(1-e)
    (Johnson, Helicopter Theory). The reference's own elastic check uses lambda = 0.05; so do we
    (EI = 400 m Omega^2 L^4, EA = 1e4 EI). Compared in nu^2 (the lag of e = 0 is a zero
    eigenvalue) with tolerance 1e-5: the table's 6 decimals and the elastic correction at
    lambda = 0.05 are below it."""
    t = read_table("rigid_blade_hinge_offset.csv")
    worst = 0.0
    for i, e in enumerate(t["e_over_R"]):
        L = 1.0 - e
        omega = 1.0
        EI = (omega / 0.05) ** 2 * L ** 4
        d = uniform_blade(L, 1.0, EI, EI, 1.0, 1e4 * EI, 1e-8, hinge_offset=float(e), root="hinged", elements=6)
        res = rotating_modes(ElasticBlade(d, omega), 4)
        lab = res.by_label()
        flap_sq = np.sign(lab["flap_1"].per_rev) * lab["flap_1"].per_rev ** 2
        lag_sq = np.sign(lab["lag_1"].per_rev) * lab["lag_1"].per_rev ** 2
        worst = max(worst, abs(flap_sq - t["nu_beta_sq"][i]), abs(lag_sq - t["nu_zeta_sq"][i]),
                    abs(lab["flap_1"].per_rev - t["check_elastic_hinged_flap1_per_rev"][i]))
    print(f"hinged rigid-blade formulas: worst |error| {worst:.2e} in nu^2 (per rev squared)")
    assert worst < 1e-5


@pytest.mark.parametrize("lam", [3.0, 12.0])
def test_zero_offset_hinged_blade_flap_is_one_per_rev_and_lag_zero(lam):
    """Elastic hinged blade with zero offset (reference notes, section 2 and pitfall 4): the first
    flap frequency is exactly Omega (rigid flapping about a hinge on the axis) and the first lag
    frequency exactly 0, at any stiffness. Tolerances: 1e-8 relative for flap (round-off of the
    exact tangent); for lag |nu^2| < 1e-8: the zero eigenvalue carries the round-off of the
    axial equilibrium (relative 1e-16 EA/T with EA = 1e6 EI)."""
    d = uniform_blade(1.0, 1.0, 1.0, 1.0, 1.0, 1e6, 1e-8, root="hinged", elements=8)
    lab = rotating_modes(ElasticBlade(d, lam), 6).by_label()
    print(f"lambda={lam}: flap1 {lab['flap_1'].per_rev:.12f} /rev, lag1 {lab['lag_1'].per_rev:.2e} /rev")
    assert abs(lab["flap_1"].per_rev - 1.0) < 1e-8
    assert abs(lab["lag_1"].per_rev) ** 2 < 1e-8


def test_tip_mass_nonrotating_closed_form_and_rotating_tension():
    """Point mass at the tip, mu = M_tip/(m L) = 1. Nonrotating reference: the Euler-Bernoulli
    frequency equation of a cantilever with a tip mass, 1 + cos b cosh b + mu b (cos b sinh b -
    sin b cosh b) = 0, root b = 1.24792 -> omega = b^2 (solved here with brentq). Rotating
    reference: Bir (2010) NREL/CP-500-47953 Table 5 as quoted in the reference notes (pitfall 5):
    lambda = 12, flap mode 1 = 12.481 (the tip mass must add its tension mu lambda^2 inboard;
    without it 5.834). 24 elements (12.48142; 12 elements give 12.48206, i.e. the Hermite error
    from above); tolerances 1e-6 relative and 1e-3 absolute (3-decimal source)."""
    from scipy.optimize import brentq

    mu = 1.0
    b = brentq(lambda b: 1 + np.cos(b) * np.cosh(b) + mu * b * (np.cos(b) * np.sinh(b) - np.sin(b) * np.cosh(b)),
               0.5, 2.0)
    blade = ElasticBlade(beam(elements=24, point_masses=[(1.0, mu)]), 0.0)
    f0, _ = frequencies(blade, "flap", 4)
    print(f"tip mass: nonrotating {f0[0]:.7f} vs {b * b:.7f}")
    assert abs(f0[0] / (b * b) - 1) < 1e-6
    blade.rotor_speed = 12.0
    f12, _ = frequencies(blade, "flap", 4)
    print(f"tip mass: lambda = 12 flap 1 {f12[0]:.5f} vs 12.481")
    assert abs(f12[0] - 12.481) < 1e-3
