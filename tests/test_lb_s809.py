"""S809 oscillating-airfoil loops (OSU-type tests via UNIFI, CC BY 4.0) against the model with the
constants UNIFI calibrated (fmus/data/airfoils/s809_unifi.toml) and the low-Mach stall onset of Sheng,
Galbraith & Coton (2008) that the file selects; plots saved under the test's tmp dir. The Leishman-Beddoes
(1989) onset |CN'| > CN1 with UNIFI's CN1 is kept as strict expected failures of the moment-stall angle."""
import functools
import glob
import math
import re

import numpy as np
import pytest

from fmus.common.config import data_dir
from fmus.rotor.airfoil_tables import AirfoilTable, extend_full_circle
from fmus.rotor.lb_parameters import load_parameters
from fmus.rotor.leishman_beddoes import LBAirfoil, LeishmanBeddoes

DATA = "tests/data/references/aerodynamics/S809_OSU/"
CHORD, MACH, SPEED = 0.457, 0.1, 34.0  # chord and Mach of the tests (SOURCE.md); V = M a, a = 340 m/s
CASES = sorted(glob.glob(DATA + "S809_dynamic_*.txt"))


def s809_airfoil(onset=None):
    st = np.loadtxt(DATA + "S809_static_polar_Re1000k.txt")
    a, cl, cd, cm = extend_full_circle(st[:, 0], st[:, 1], st[:, 2], st[:, 3])
    table = AirfoilTable(a, np.array([MACH]), cl, cd, cm, name="S809")
    params = load_parameters(data_dir() / "airfoils" / "s809_unifi.toml")
    return LBAirfoil(params.with_options(separation_point="table", moment="table", drag="table", onset=onset), table)


def moment_stall_angle(alpha_up, cm_up, drop=0.04, window_deg=3.0):
    """First angle on the up-stroke where cm falls `drop` below its maximum over the preceding `window_deg`
    of the stroke: a moment break, as opposed to the slow attached-flow drift (the 8+10 k = 0.077 loop drifts
    0.042 from -3.4 to 9 deg before its break at 17.2 deg; a running maximum from the loop start took that
    drift for the stall)."""
    for i in range(alpha_up.size):
        recent = (alpha_up >= alpha_up[i] - window_deg) & (np.arange(alpha_up.size) <= i)
        if cm_up[i] < cm_up[recent].max() - drop:
            return alpha_up[i]
    return np.nan


def kinematics(path):
    """Nominal mean angle, amplitude (deg) and reduced frequency of a case, from its file name."""
    m = re.search(r"dynamic_(\d+)\+(\d+)_k(\d+)_", path)
    return float(m.group(1)), float(m.group(2)), float("0." + m.group(3)[1:])


@functools.lru_cache(maxsize=None)
def simulated_loop(mean, amp, k, onset=None):
    """The phase-averaged loop of one case, computed once for both tests of that case."""
    return simulate(s809_airfoil(onset), mean, amp, k)


def simulate(airfoil, mean, amp, k, steps=240, cycles=5):
    """Phase-averaged loop over the cycles after the first (the measured loops are ensemble averages, and
    repeated vortex shedding is not phase-locked to the motion, so single model cycles differ)."""
    model = LeishmanBeddoes(airfoil, (1,))
    omega = 2 * k * SPEED / CHORD
    dt = 2 * math.pi / omega / steps
    a0, a1 = math.radians(mean), math.radians(amp)
    phase = -math.pi / 2  # start at the lowest angle, as the measured files do
    alpha = lambda t: a0 + a1 * math.sin(omega * t + phase)  # noqa: E731
    q = lambda t: a1 * omega * math.cos(omega * t + phase) * CHORD / SPEED  # noqa: E731
    model.initialize(alpha(0.0), q(0.0), MACH, SPEED, CHORD)
    out = []
    for n in range(1, steps * cycles + 1):
        c = model.step(alpha(n * dt), q(n * dt), MACH, SPEED, CHORD, dt)
        if n > steps:
            out.append((math.degrees(alpha(n * dt)), c.cn[0], c.cm[0], c.cl[0], c.cd[0]))
    return np.array(out).reshape(cycles - 1, steps, 5).mean(axis=0)


# Known miss, CN max of 8+10 k = 0.077 (measured 1.31 at 14.4 deg, model 1.20, -8.6 %): with the lagged-angle
# onset the vortex starts near the top of this loop (17.6 deg), so its lift cannot add to the overshoot at 14 deg;
# the model's maximum is the trailing-edge lag alone. The onset constants are not S809 values (borrowed, see
# s809_unifi.toml), and in Sheng's criterion one T_alpha sets both the onset and the f' lag: a larger T_alpha
# (6.95) raises the overshoot (-6.7 %) but moves the break past the top, a smaller one (3.9-5.0) lowers it
# (-15..-12 %) and also fails 14+10 k = 0.026. With the CN1 onset the early vortex gives this loop -3.6 % but
# breaks the moment 4-8 deg early on three loops.
@pytest.mark.parametrize("path", CASES, ids=[re.sub(r".*dynamic_|\.txt", "", p) for p in CASES])
def test_s809_loop(path, tmp_path):
    """Reference: measured S809 loop (alpha, CL, CD, CM; M = 0.1, Re 1e6), CN = CL cos a + CD sin a.
    Model: the UNIFI constants with the separation point, centre of pressure and drag (drag = "table": the
    table drag plus the L-B increment) from the static polar, and the Sheng et al. (2008) onset. Tolerances:
    maximum CD within 0.1 (the CD peak is the vortex pressure drag, as sharp as the CM peak); maximum CN within
    7 % (the spread of the UNIFI model itself against these loops in Melani et al. 2024 is of that order, and
    the digitised loops carry ~0.02 scatter); minimum CM within 0.06 (the vortex-induced moment peak depends
    on Tvl and the x_cp^v law, which differ between implementations; 0.06 is 30 % of the largest measured
    |CM min|). Known miss (strict): CN max of 8+10 k = 0.077, -8.6 % (see the comment above)."""
    mean, amp, k = kinematics(path)
    ex = np.loadtxt(path)
    ex_cn = ex[:, 1] * np.cos(np.radians(ex[:, 0])) + ex[:, 2] * np.sin(np.radians(ex[:, 0]))
    sim = simulated_loop(mean, amp, k)
    cn_max, cm_min = sim[:, 1].max(), sim[:, 2].min()
    if "8+10_k0077" in path:
        with pytest.raises(AssertionError):
            assert abs(cn_max / ex_cn.max() - 1.0) < 0.07
    else:
        assert abs(cn_max / ex_cn.max() - 1.0) < 0.07
    assert abs(sim[:, 4].max() - ex[:, 2].max()) < 0.1
    assert abs(cm_min - ex[:, 3].min()) < 0.06
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, col, meas, label in ((axes[0], 1, ex_cn, "CN"), (axes[1], 2, ex[:, 3], "CM"), (axes[2], 4, ex[:, 2], "CD")):
        ax.plot(sim[:, 0], sim[:, col], "b-", label="Leishman-Beddoes")
        ax.plot(ex[:, 0], meas, "ko", ms=3, label="measured")
        ax.set_xlabel("alpha [deg]")
        ax.set_ylabel(label)
    axes[0].legend()
    fig.suptitle(re.sub(r".*dynamic_|\.txt", "", path))
    out = tmp_path / (re.sub(r".*dynamic_|\.txt", "", path) + ".png")
    fig.savefig(out, dpi=70)
    plt.close(fig)
    assert out.stat().st_size > 0


def _stall_angles(path, onset=None):
    """Moment-stall angles on the up-strokes (to the largest angle) of the model's and the measured loop."""
    mean, amp, k = kinematics(path)
    ex = np.loadtxt(path)
    sim = simulated_loop(mean, amp, k, onset)
    up = slice(0, int(np.argmax(sim[:, 0])) + 1)
    ex_up = slice(0, int(np.argmax(ex[:, 0])) + 1)
    return moment_stall_angle(sim[up, 0], sim[up, 2]), moment_stall_angle(ex[ex_up, 0], ex[ex_up, 3])


@pytest.mark.parametrize("path", CASES, ids=[re.sub(r".*dynamic_|\.txt", "", p) for p in CASES])
def test_s809_moment_stall_angle(path):
    """Reference: the measured loop's moment-stall angle (first up-stroke angle where cm falls 0.04 below its
    maximum over the preceding 3 deg). Tolerance 3 deg: the measured loops have about 2 deg between samples
    near stall. Model: the file's constants, Sheng et al. (2008) onset (lagged angle past alpha_ss = 13.1 deg,
    the static maximum-lift angle, plus 3.6 deg min(r/0.01, 1))."""
    a_sim, a_ex = _stall_angles(path)
    if np.isnan(a_ex):
        assert np.isnan(a_sim)
    else:
        assert abs(a_sim - a_ex) < 3.0


# With the Leishman-Beddoes (1989) onset and UNIFI's CN1 = 0.84 (critical angle ~8 deg) a vortex is shed near
# 8.5 deg on every loop that passes it; on the slow loops the trailing-edge separation of this airfoil makes
# C_v = C_N^C (1 - K_N) large there, and the vortex's travelling centre of pressure dips cm by ~0.04 at
# 10-11 deg, where the measured moment is flat until ~17 deg. Investigated:
# - the UNIFI code these constants were calibrated with (Python/BL.py v2.6, re-stated as a scalar loop; it
#   reproduces their committed Python/Output/Results.dat, 14+10 k=0.077, to 4 digits) breaks at 10.9 and
#   10.7 deg on the two slow loops, also with their smoothed polar and their fitted f and x_cp: the early break
#   belongs to the constant set with the C_N' > CN1 onset, not to a formula variant of this model;
# - no vortex centre-of-pressure amplitude (0.05..0.25) moves the slow breaks without breaking 8+10 k=0.077;
# - a retuned CN1 = 1.3 passes the slow loops but moves 8+10 k=0.077 and cuts its CN max by 8 %.
# The onset criterion is the fault, which is what Sheng et al. (2006, 2008) found for low Mach: there the
# critical C_N' is not a constant but rises with pitch rate. Their lagged-angle criterion (the file's onset)
# passes every moment-stall angle (within 1.3 deg); these strict expected failures keep the CN1 result visible.
CN1_EARLY_BREAK = {"14+10_k0026_M01", "8+10_k0026_M01", "8+10_k0077_M01"}


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.xfail(
    re.sub(r".*dynamic_|\.txt", "", p) in CN1_EARLY_BREAK, strict=True,
    reason="vortex shed at CN1 = 0.84 breaks the moment 4-8 deg before the measurement")) for p in CASES],
    ids=[re.sub(r".*dynamic_|\.txt", "", p) for p in CASES])
def test_s809_moment_stall_angle_cn1_onset(path):
    """As test_s809_moment_stall_angle, with onset = "critical_normal_force" (|CN'| > CN1 = 0.84)."""
    a_sim, a_ex = _stall_angles(path, "critical_normal_force")
    if np.isnan(a_ex):
        assert np.isnan(a_sim)
    else:
        assert abs(a_sim - a_ex) < 3.0
