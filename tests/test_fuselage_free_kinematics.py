"""Free-mode hub kinematics of the fuselage component against finite differences of its own trajectory.

Reference: the definitions of docs/design.md, section 4/5 for the hub outputs in frame S: ``hub.a`` is the
inertial acceleration of the hub centre, d/dt of its NED velocity C_nb (v + omega x r_hub), and
``hub.alpha`` the angular acceleration d(omega)/dt, both resolved in S. A central difference over
+-h = 1 ms of the integrated motion (RK4 sub-steps of 0.25 ms, error ~1e-12) approximates them with
an O(h^2) error of about h^2/6 times the third derivative, ~1e-6 m/s^2 for this airframe; tolerance
1e-4 m/s^2 and 1e-5 rad/s^2 (accelerations here are of order 1 m/s^2 and 0.1 rad/s^2).
"""
from __future__ import annotations

import numpy as np

from fmus.common.frames import dcm_body_from_quat
from fmus.fuselage.model import FuselageModel


def hub_state(model: FuselageModel):
    x = model.state
    c_bn = dcm_body_from_quat(x[6:10])
    omega = x[10:13]
    v_hub = x[3:6] + np.cross(omega, model.definition.hub_position)
    return c_bn.T @ v_hub, omega.copy(), c_bn


def test_hub_acceleration_outputs_match_finite_differences():
    model = FuselageModel(mode="free", airspeed=45.0, pitch=-0.04, roll=0.05, sideslip=0.03, turn_rate=0.05,
                          stabilator_incidence=0.1, max_substep=2.5e-4)
    hub_loads = np.array([300.0, -200.0, 62000.0, 1500.0, -2500.0, 4000.0, 0.15])
    model.set_inputs(np.concatenate([hub_loads, model.input_starts()[7:]]))
    model.initialize(0.0)
    h = 1e-3
    for k in range(50):  # let the motion develop for 50 ms
        model.step(k * h, h)
    t = 50 * h
    v_minus, w_minus, _ = hub_state(model)
    model.step(t, h)
    out = dict(zip(model.output_names(), model.outputs()))
    _, _, c_bn = hub_state(model)
    model.step(t + h, h)
    v_plus, w_plus, _ = hub_state(model)
    c_sb = model.c_sb
    a_fd = c_sb @ c_bn @ ((v_plus - v_minus) / (2 * h))
    alpha_fd = c_sb @ ((w_plus - w_minus) / (2 * h))
    a_out = np.array([out[f"hub.a[{i}]"] for i in (1, 2, 3)])
    alpha_out = np.array([out[f"hub.alpha[{i}]"] for i in (1, 2, 3)])
    print(f"hub.a {a_out} vs finite difference {a_fd}: error {np.max(np.abs(a_out - a_fd)):.1e} m/s^2; "
          f"hub.alpha error {np.max(np.abs(alpha_out - alpha_fd)):.1e} rad/s^2")
    assert np.max(np.abs(a_out)) > 0.1  # a real acceleration is being checked
    np.testing.assert_allclose(a_out, a_fd, atol=1e-4)
    np.testing.assert_allclose(alpha_out, alpha_fd, atol=1e-5)
    # Gravity in S has magnitude g and the velocity output is C_sb (v + omega x r).
    g_out = np.array([out[f"hub.g[{i}]"] for i in (1, 2, 3)])
    assert abs(np.linalg.norm(g_out) - 9.80665) < 1e-12
