"""Elastic blades in vacuum: the response to a small pitch pulse rings at the rotating natural
frequencies of the blade (the frequencies of ``rotating_modes``).

Reference: the (K, M) rotating modes of the same blade model about the same steady deflection.
The time integration is Newmark (gamma = 0.6, slightly dissipative) with the nonlinear operator evaluated on
the elements (physical basis), so the ringing differs from the eigenvalues only by Newmark's
period elongation, (omega h)^2 / 12 (0.4 % at 8/rev with 2 deg steps), the weak Coriolis coupling
(no coning in vacuum) and the fit (a slowly decaying sinusoid; the natural frequency is
sqrt(omega_d^2 + sigma^2)). The lag damper is removed, since the reference is the undamped
problem. Tolerance: 1 % for every mode below 8.5/rev that the pulse
excites measurably (modal amplitude above 1 % of the largest).
"""
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from fmus.common.config import data_dir
from fmus.rotor.model import RotorModel
from fmus.rotor.modes import rotating_modes

OMEGA = 27.0
H = math.radians(2.0) / OMEGA


def undamped_definition(folder: Path) -> str:
    """A copy of the UH-60A definition without the lag damper: the damper (at the hinge, not
    proportional) changes the lag modes themselves, and the reference is the undamped problem."""
    src = data_dir() / "uh60a"
    for f in src.iterdir():
        if f.is_file():
            shutil.copy2(f, folder / f.name)
    blade = folder / "uh60a_blade.toml"
    text = re.sub(r"^lag_damper = .*$", "lag_damper = 0.0", blade.read_text(), flags=re.M)
    blade.write_text(text)
    return str(folder / "uh60a.toml")


@pytest.fixture(scope="module")
def ringing(tmp_path_factory):
    rotor = RotorModel(blades=1, stations=4, blade_elements=6, blade_basis="physical", air_density=0.0,
                       definition=undamped_definition(tmp_path_factory.mktemp("undamped")))
    rotor.initialize(0.0)
    u = np.zeros(len(rotor.input_names()))
    u[0] = 0.05                      # collective pulse of 0.05 rad for two steps
    rotor.set_inputs(u)
    rotor.step(0.0, H)
    rotor.step(H, H)
    u[0] = 0.0
    rotor.set_inputs(u)
    times, coords = [], []
    for k in range(2, 2 * 180):
        rotor.step(k * H, H)
        coords.append(rotor.blade_state.x[0].copy())
        times.append((k + 1) * H)
    return rotor, np.array(times), np.array(coords)


def test_pitch_pulse_rings_at_the_rotating_frequencies(ringing):
    rotor, t, x = ringing
    modes = rotating_modes(rotor.blade, 8, 0.0).modes
    mass = rotor._integrator.mass_r
    amplitudes, results = [], []
    for mode in modes:
        shape = mode.shape / math.sqrt(mode.shape @ mass @ mode.shape)
        eta = x @ (mass @ shape)                       # modal coordinate of the response
        w0 = 2 * math.pi * mode.frequency_hz
        # a damped sinusoid (the lag damper damps the lag modes): natural frequency sqrt(w_d^2 + s^2)
        fit = least_squares(lambda p: (p[0] * np.sin(p[1] * t) + p[2] * np.cos(p[1] * t)) * np.exp(-p[4] * t)
                            + p[3] - eta, [np.ptp(eta) / 2, w0, 0.0, float(np.mean(eta)), 0.0])
        amplitudes.append(np.ptp(eta))
        results.append((mode, math.hypot(fit.x[1], fit.x[4]) / w0 - 1.0))
    largest = max(amplitudes)
    checked = [(m, e) for (m, e), a in zip(results, amplitudes) if a > 0.01 * largest and m.per_rev < 8.5]
    labels = {f"{m.type}{m.order}" for m, _ in checked}
    assert {"flap1", "lag1", "torsion1"} <= labels, labels
    for mode, err in checked:
        assert abs(err) < 0.01, f"{mode.type} {mode.order} ({mode.per_rev:.3f}/rev): ringing off by {100 * err:.2f} %"
