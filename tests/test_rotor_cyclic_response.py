"""Flapping response of the elastic UH-60A blade to 1 deg of lateral cyclic in hover: the modal
basis against the physical basis (the check of the modal reduction).

Reference: the same rotor integrated in the physical basis (every finite-element dof). The modal
basis keeps 8 rotating modes plus the physical axial dofs (a flapping blade must shorten; frozen
axial dofs stiffened the flap response three times and shifted its phase by 60 deg before that
was fixed). Tolerances: first-harmonic tip-flap amplitude within 5 % (modal truncation; measured
3.6 %), phase within 2 deg (measured 0.3 deg); the moment about the free flap hinge from the
hub-load force summation below 1 % of the blade's aerodynamic flap moment (~85 kN m), which
checks that the blade is in dynamic equilibrium about its hinge. For orientation: a rigid
hinged blade (nu_beta = 1.035, Lock number 8.2) responds with about 0.136 m and 86 deg.
"""
import math

import numpy as np
import pytest

from fmus.rotor.model import RotorModel

H = math.radians(2.0) / 27.0


def cyclic_response(basis: str):
    rotor = RotorModel(blades=1, stations=8, blade_elements=6, blade_basis=basis, n_modes=8)
    rotor.initialize(0.0)
    names = rotor.input_names()
    u = np.zeros(len(names))
    u[names.index("theta0")] = 0.14
    u[names.index("theta1c")] = math.radians(1.0)
    u[names.index("hub.g[3]")] = -9.81
    u[names.index("lambda_i[1,1]"):] = 10.0           # uniform inflow, m/s down
    rotor.set_inputs(u)
    psi, flap, hinge = [], [], []
    for k in range(3 * 180):
        rotor.step(k * H, H)
        if k >= 2 * 180:                                  # the third revolution
            q, qd, qdd = rotor._integrator.displacements(rotor.blade_state)
            azimuth = rotor._azimuth(rotor.time)
            pitch, rate, acc = rotor._pitch(azimuth)
            F, M = rotor.blade.root_loads(q, qd, qdd, rotor.time, rotor._hub(azimuth), pitch, rotor._airloads, rate, acc)
            hinge.append(M[0, 1] - np.cross([rotor.blade.hinge_offset, 0.0, 0.0], F[0])[1])
            psi.append(azimuth[0])
            flap.append(dict(zip(rotor.output_names(), rotor.outputs()))["tip.flap"])
    psi, flap = np.array(psi), np.array(flap)
    c1, s1 = 2 * np.mean(flap * np.cos(psi)), 2 * np.mean(flap * np.sin(psi))
    return math.hypot(c1, s1), math.degrees(math.atan2(s1, c1)), float(np.sqrt(np.mean(np.square(hinge))))


def test_modal_basis_flaps_like_the_physical_basis():
    amp_m, phase_m, hinge_m = cyclic_response("modal")
    amp_p, phase_p, hinge_p = cyclic_response("physical")
    print(f"modal {amp_m:.4f} m {phase_m:.2f} deg; physical {amp_p:.4f} m {phase_p:.2f} deg; "
          f"hinge moment rms {hinge_m:.0f} / {hinge_p:.0f} N m")
    assert amp_m == pytest.approx(amp_p, rel=0.05)
    assert abs(phase_m - phase_p) < 2.0
    assert hinge_m < 850.0 and hinge_p < 850.0
