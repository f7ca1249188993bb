"""Section flow and airloads of the rotor blades (Li & Chen 2010, Eqs. 25-28).

For each blade b and aerodynamic station k (arrays of shape (B, K)):

- Eq. (25)-(26): the velocity of the elastic-axis point relative to the air,
  ``V_T = V_a - V_i``, with ``V_a`` the absolute velocity of the point (hub motion, rotation,
  elastic motion; from the blade's ``section_kinematics``) and ``V_i`` the induced velocity
  (``lambda_i`` m/s, positive down along -z_S, so ``V_i = -lambda_i z``). Resolved in the
  deformed section triad e_d (x along the deformed elastic axis, y along the chord towards the
  leading edge, z normal to the chord; e_d includes the geometric pitch and the elastic twist).
- Eq. (27): angle of attack. With the components taken in the deformed section triad, which
  already contains the geometric pitch theta_G + phi, Li & Chen's expression (written with
  U_T, U_P in the unpitched frame and the pitch theta_G) becomes the angle of the flow in the
  section's normal plane, ``alpha = atan2(-V_Tz, V_Ty)``; the radial (yawed) component
  ``U_R = -V_Tx`` is excluded from the angle and from the dynamic pressure (independence
  principle; the yaw angle ``gamma = atan(|U_R| / V)`` is reported). This is the cos(gamma)
  correction of Eq. (27): the chord-normal plane sees the flow at the unswept angle.
- Eq. (28): pitch rate ``q = c (theta_G_dot + phi_dot) / V`` (non-dimensional, the L-B input).
- Mach number and speed from the normal-plane velocity ``V = sqrt(V_Ty^2 + V_Tz^2)``.

Airloads per unit span from the section coefficients (``airloads``): normal force
``q_d c c_n`` along +z_d, chord force ``q_d c c_c`` along +y_d (towards the leading edge, so
drag is a negative chord force), pitching moment ``q_d c^2 c_m`` about +x_d (nose up), with
``q_d = rho V^2 / 2``. The aerodynamic centre is taken at the elastic axis (the UH-60A elastic
axis lies near the quarter chord: Davis ea -131.8 mm from the leading edge, 0.25 c; SOURCES.md).

``section_flow`` and ``section_airloads`` run a compiled loop over the stations (numba, through
``fmus.common.compiled``) when it is available and ``compiled`` is not False; the numpy functions
(``section_flow_reference``, ``airloads``, ``chord_axis_total``) are the reference the kernels are
tested against, and the path taken without numba.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.compiled import COMPILED, jit


@dataclass(frozen=True)
class SectionFlow:
    alpha: np.ndarray        # rad, angle of attack in the chord-normal plane
    pitch_rate: np.ndarray   # -, q = c theta_dot / V (L-B input)
    speed: np.ndarray        # m/s, normal-plane speed V
    mach: np.ndarray         # -
    yaw: np.ndarray          # rad, yaw (radial flow) angle gamma
    v_section: np.ndarray    # (B, K, 3) V_T in the deformed section triad, m/s


def section_flow(velocity_absolute_r: np.ndarray, T_dr: np.ndarray, induced_down: np.ndarray,
                 pitch_rate: np.ndarray, chord: np.ndarray, speed_of_sound: float,
                 min_speed: float = 1.0, compiled: bool | None = None) -> SectionFlow:
    """Eqs. (25)-(28) at every station (arguments as ``section_flow_reference``); compiled loop when
    ``compiled`` (default: when numba is available)."""
    if not (COMPILED if compiled is None else compiled):
        return section_flow_reference(velocity_absolute_r, T_dr, induced_down, pitch_rate, chord, speed_of_sound,
                                      min_speed)
    shape = np.shape(induced_down)
    if len(shape) != 2 or shape != np.shape(velocity_absolute_r)[:-1]:  # (the rotor's case needs no broadcast)
        shape = np.broadcast_shapes(np.shape(velocity_absolute_r)[:-1], np.shape(T_dr)[:-2], np.shape(induced_down),
                                    np.shape(pitch_rate), (1, np.shape(chord)[-1]))
    if len(shape) != 2:
        raise ValueError(f"section_flow: station arrays must be (blades, stations), got shape {shape}")
    out = np.empty((5,) + shape)
    v_d = np.empty(shape + (3,))
    _section_flow_kernel(_as(velocity_absolute_r, shape + (3,)), _as(T_dr, shape + (3, 3)), _as(induced_down, shape),
                         _as(pitch_rate, shape), _as(chord, shape[1:]), float(speed_of_sound), float(min_speed),
                         out, v_d)
    return SectionFlow(out[0], out[1], out[2], out[3], out[4], v_d)


def _as(a, shape) -> np.ndarray:
    """A float array of exactly this shape for a kernel (a broadcast view where it has fewer elements)."""
    a = np.asarray(a, dtype=float)
    return a if a.shape == shape else np.broadcast_to(a, shape)


@jit(error_model="numpy")  # divisions as numpy (inf, nan), not exceptions
def _section_flow_kernel(v_abs, T_dr, induced, pitch_rate, chord, speed_of_sound, min_speed, out, v_d):
    """Rows of out: alpha, q, speed, mach, yaw (B, K); v_d (B, K, 3); the loop of section_flow_reference."""
    for b in range(induced.shape[0]):
        for k in range(induced.shape[1]):
            v0, v1, v2 = v_abs[b, k, 0], v_abs[b, k, 1], v_abs[b, k, 2] + induced[b, k]
            for i in range(3):
                v_d[b, k, i] = T_dr[b, k, i, 0] * v0 + T_dr[b, k, i, 1] * v1 + T_dr[b, k, i, 2] * v2
            speed = max(math.hypot(v_d[b, k, 1], v_d[b, k, 2]), min_speed)
            out[0, b, k] = math.atan2(-v_d[b, k, 2], v_d[b, k, 1])
            out[1, b, k] = chord[k] * pitch_rate[b, k] / speed
            out[2, b, k] = speed
            out[3, b, k] = speed / speed_of_sound
            out[4, b, k] = math.atan2(abs(v_d[b, k, 0]), speed)


def section_flow_reference(velocity_absolute_r: np.ndarray, T_dr: np.ndarray, induced_down: np.ndarray,
                           pitch_rate: np.ndarray, chord: np.ndarray, speed_of_sound: float,
                           min_speed: float = 1.0) -> SectionFlow:
    """Eqs. (25)-(28) at every station (numpy reference).

    velocity_absolute_r (B, K, 3): absolute velocity of the elastic-axis points, rotating-frame
    components (m/s); T_dr (B, K, 3, 3): rows are e_d in rotating components; induced_down
    (B, K): induced velocity, m/s positive down along the shaft (-z_r = -z_S); pitch_rate (B, K):
    theta_G_dot + phi_dot (rad/s); chord (K,) m.
    """
    v_rel = velocity_absolute_r.copy()
    v_rel[..., 2] += induced_down          # V_T = V_a - V_i, V_i = (0, 0, -lambda_i)
    v_d = np.einsum("bkij,bkj->bki", T_dr, v_rel)
    speed = np.maximum(np.hypot(v_d[..., 1], v_d[..., 2]), min_speed)
    alpha = np.arctan2(-v_d[..., 2], v_d[..., 1])
    yaw = np.arctan2(np.abs(v_d[..., 0]), speed)
    q = chord[None, :] * pitch_rate / speed
    return SectionFlow(alpha, q, speed, speed / speed_of_sound, yaw, v_d)


def airloads(flow: SectionFlow, cn, cc, cm, chord: np.ndarray, density: float) -> tuple[np.ndarray, np.ndarray]:
    """Force and moment per unit span in the deformed section triad (B, K, 3) each: N/m, N m/m."""
    qc = 0.5 * density * flow.speed ** 2 * chord[None, :]
    force = np.stack([np.zeros_like(qc), qc * cc, qc * cn], -1)
    moment = np.stack([qc * chord[None, :] * cm, np.zeros_like(qc), np.zeros_like(qc)], -1)
    return force, moment


def chord_axis_total(cl, cd, alpha) -> tuple[np.ndarray, np.ndarray]:
    """Normal and chord coefficients (c_n along +z_d, c_c towards the leading edge) of the total
    force including the viscous drag: c_n = c_l cos a + c_d sin a, c_c = c_l sin a - c_d cos a."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    return cl * ca + cd * sa, cl * sa - cd * ca


def section_airloads(flow: SectionFlow, cl, cd, cm, chord: np.ndarray, load_fraction: np.ndarray, density: float,
                     compiled: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Force and moment per unit span (B, K, 3) from the section lift, drag and moment coefficients: the
    total normal and chord coefficients (``chord_axis_total``) scaled by the fraction of each strip inside
    the tip-loss radius (``load_fraction`` (K,); a strip outside it carries no chord force either), then
    ``airloads``. Compiled loop when ``compiled`` (default: when numba is available)."""
    if not (COMPILED if compiled is None else compiled):
        cn, cc = chord_axis_total(cl, cd, flow.alpha)
        cn = cn * load_fraction[None, :]
        cc = np.where(load_fraction[None, :] > 0, cc, cc * 0.0)
        return airloads(flow, cn, cc, cm * load_fraction[None, :], chord, density)
    shape = np.shape(flow.alpha)
    if len(shape) != 2:
        raise ValueError(f"section_airloads: station arrays must be (blades, stations), got shape {shape}")
    force = np.empty(shape + (3,))
    moment = np.empty(shape + (3,))
    _section_airloads_kernel(_as(cl, shape), _as(cd, shape), _as(cm, shape), _as(flow.alpha, shape),
                             _as(flow.speed, shape), _as(chord, shape[1:]), _as(load_fraction, shape[1:]),
                             float(density), force, moment)
    return force, moment


@jit(error_model="numpy")
def _section_airloads_kernel(cl, cd, cm, alpha, speed, chord, load_fraction, density, force, moment):
    """The loop of the reference path of section_airloads."""
    for b in range(alpha.shape[0]):
        for k in range(alpha.shape[1]):
            ca, sa = math.cos(alpha[b, k]), math.sin(alpha[b, k])
            lf = load_fraction[k]
            cn = (cl[b, k] * ca + cd[b, k] * sa) * lf
            cc = cl[b, k] * sa - cd[b, k] * ca
            if not lf > 0:
                cc = cc * 0.0
            qc = 0.5 * density * speed[b, k] ** 2 * chord[k]
            force[b, k, 0] = 0.0
            force[b, k, 1] = qc * cc
            force[b, k, 2] = qc * cn
            moment[b, k, 0] = qc * chord[k] * (cm[b, k] * lf)
            moment[b, k, 1] = 0.0
            moment[b, k, 2] = 0.0
