"""Compiled hot path of the elastic blades: the generalised force, its exact tangent, the
Newmark/modified-Newton sub-step and the hub loads, each one compiled call (docs/design.md,
"Compiled hot path").

The arithmetic is that of the reference numpy implementation, written out per point:

* inertial loads (Li & Chen 2010 Eqs. 18-22, ``inertial_loads``): section kinematics of each inertia point on
  the basis (1, y0, z0), the triad T_du of Eq. (4) and its exact derivatives (the closed-form
  angular velocity of ``structural_operator.triad_derivatives``), the absolute acceleration of
  Eq. (19) without E q_ddot, and the virtual work with E = d rho / d q_e;
* structural loads (Li & Chen 2010 Eqs. 4-17, ``structural_operator.section_loads``): the generalised
  strains of Eq. (A1) with their exact derivatives, four-fibre Green strains, stresses and
  resultants (Eqs. 5-15), the operators conjugate to the strains and the Gauss quadrature of
  Eq. (17). The inertia points of the distributed mass are the structural Gauss points, so the
  triad is computed once per Gauss point for both;
* airloads by virtual work at the stations (``ElasticBlade._airload_element_loads``);
* the root springs and lag damper (``ElasticBlade._root_terms``).

Shape functions are block-sparse (u, v, w, phi each touch their own 4, 4, 4, 3 local dofs), so
they are stored per field block and every product runs over its block only.

Every function is generic over the dtype of the dofs: the tangent K = -d f / d q and
C = -d f / d q_dot is the complex step (h = 1e-30) through the element forces, one variant per
local dof (exact to round-off, as the reference ``ElasticBlade.tangent_matrices``), compiled as the
complex128 specialisation of the same code.

``BladeKernel`` (built from an ``ElasticBlade``) holds the constant arrays; ``BladeLoads`` binds the
inputs of one sub-step (hub motion, pitch, airloads) and offers ``force(q, q_dot)``,
``tangent(q, q_dot)`` and ``newton(...)`` (the iterations of ``blade_dynamics.BladeIntegrator``
in one call). Without numba (``compiled.COMPILED`` False) the same functions run as plain Python,
far too slowly for use: the rotor then uses the reference numpy path instead.
"""
from __future__ import annotations

import math

import numpy as np

from ..common.compiled import COMPILED, FALLBACK_REASON, jit
from . import beam_element as be
from .blade import COMPLEX_STEP, SectionAirloads

__all__ = ["BladeKernel", "BladeLoads", "COMPILED", "FALLBACK_REASON"]

# local dof blocks of the 15-dof element: u 0:4, v 4:8, w 8:12, phi 12:15
_BLOCK_START = np.array([0, 4, 8, 12], dtype=np.int64)
_BLOCK_SIZE = np.array([4, 4, 4, 3], dtype=np.int64)
FRAME_NONE, FRAME_DEFORMED, FRAME_UNDEFORMED = 0, 1, 2
DIFFERENCE_STEP = 1e-7        # forward-difference step of the iteration-matrix tangent (m and rad dofs)


# ---------------------------------------------------------------------------------------------
# triad of Eq. (4) and its closed-form derivatives (structural_operator, section 1b)
# ---------------------------------------------------------------------------------------------
@jit(inline="always")
def _triad(a, b, c, theta, T):
    """T_du rows into T (3, 3); returns (h, lam, inv_h, inv_h2, inv_lam2, cz, sz, cb, sb)."""
    h2 = a * a + b * b
    h = np.sqrt(h2)
    lam = np.sqrt(h2 + c * c)
    inv_lam = 1.0 / lam
    inv_h = 1.0 / h
    cz, sz = a * inv_h, b * inv_h
    cb, sb = h * inv_lam, c * inv_lam
    ct, st = np.cos(theta), np.sin(theta)
    e30, e31, e32 = -sb * cz, -sb * sz, cb
    T[0, 0], T[0, 1], T[0, 2] = cb * cz, cb * sz, sb
    T[1, 0] = ct * -sz + st * e30
    T[1, 1] = ct * cz + st * e31
    T[1, 2] = st * e32
    T[2, 0] = ct * e30 - st * -sz
    T[2, 1] = ct * e31 - st * cz
    T[2, 2] = ct * e32
    return h, lam, inv_h, inv_h * inv_h, inv_lam * inv_lam, cz, sz, cb, sb


@jit(inline="always")
def _triad_dk(T, a, b, c, h, inv_h, inv_h2, inv_lam2, cz, sz, dT):
    """d T / d k_j (4, 3, 3) (``structural_operator.triad_k_derivatives``)."""
    dz0, dz1 = -b * inv_h2, a * inv_h2
    c_h = c * inv_h * inv_lam2
    db0, db1, db2 = -a * c_h, -b * c_h, h * inv_lam2
    for i in range(3):
        z0, z1 = -T[i, 1], T[i, 0]                                     # e_z x s_i (third entry 0)
        y0, y1, y2 = cz * T[i, 2], sz * T[i, 2], -sz * T[i, 1] - cz * T[i, 0]   # e2 x s_i
        dT[0, i, 0] = dz0 * z0 - db0 * y0
        dT[0, i, 1] = dz0 * z1 - db0 * y1
        dT[0, i, 2] = -db0 * y2
        dT[1, i, 0] = dz1 * z0 - db1 * y0
        dT[1, i, 1] = dz1 * z1 - db1 * y1
        dT[1, i, 2] = -db1 * y2
        dT[2, i, 0] = -db2 * y0
        dT[2, i, 1] = -db2 * y1
        dT[2, i, 2] = -db2 * y2
    for j in range(3):
        dT[3, 0, j] = 0.0 * T[0, j]
        dT[3, 1, j] = T[2, j]
        dT[3, 2, j] = -T[1, j]


@jit(inline="always")
def _rate_scalars(a, b, c, h, inv_h, inv_h2, inv_lam2, pa, pb, pc):
    """(zeta'(p), h'(p), beta'(p)) (``structural_operator.triad_rate_scalars``)."""
    dzeta = (a * pb - b * pa) * inv_h2
    dh = (a * pa + b * pb) * inv_h
    dbeta = (h * pc - c * dh) * inv_lam2
    return dzeta, dh, dbeta


@jit(inline="always")
def _omega(dzeta, dbeta, pt, cz, sz, T):
    """Omega(p) = zeta'(p) e_z - beta'(p) e2 + p_theta s_1 (``triad_angular_velocity``)."""
    return (dbeta * sz + pt * T[0, 0], -dbeta * cz + pt * T[0, 1], dzeta + pt * T[0, 2])


@jit(inline="always")
def _domega(c, h, inv_h, inv_h2, inv_lam2, cz, sz, cb, sb, pa, pb, pc, pt, dz_p, dh_p, db_p,
            ra, rb, rc, dz_r, dh_r, db_r):
    """D_r Omega(p) (``triad_angular_velocity_derivative``)."""
    Dz = (ra * pb - rb * pa) * inv_h2 - 2.0 * dz_p * dh_r * inv_h
    Dh = (ra * pa + rb * pb) * inv_h - dh_p * dh_r * inv_h
    Db = (dh_r * pc - rc * dh_p - c * Dh) * inv_lam2 - 2.0 * db_p * (h * dh_r + c * rc) * inv_lam2
    ds1_x = -dz_r * cb * sz - db_r * sb * cz
    ds1_y = dz_r * cb * cz - db_r * sb * sz
    ds1_z = db_r * cb
    return (Db * sz + db_p * dz_r * cz + pt * ds1_x,
            -Db * cz + db_p * dz_r * sz + pt * ds1_y,
            Dz + pt * ds1_z)


@jit(inline="always")
def _cross_row(w0, w1, w2, T, i, out, j):
    """out[j] = w x T[i]."""
    out[j, 0] = w1 * T[i, 2] - w2 * T[i, 1]
    out[j, 1] = w2 * T[i, 0] - w0 * T[i, 2]
    out[j, 2] = w0 * T[i, 1] - w1 * T[i, 0]


# ---------------------------------------------------------------------------------------------
# per-point contributions
# ---------------------------------------------------------------------------------------------
@jit(inline="always")
def _fields(S, qe, row):
    """sum over the block of field ``row`` of S[row, j] q_e[start + j] (S: (4, 4) block values)."""
    s0 = _BLOCK_START[row]
    acc = S[row, 0] * qe[s0]
    for j in range(1, _BLOCK_SIZE[row]):
        acc += S[row, j] * qe[s0 + j]
    return acc


@jit(inline="always")
def _structural_point(kin, kin_x, tr, T, tau0, fib, weight, S1, S2, S0, fe):
    """Eq. (17) contribution of one Gauss point, subtracted from fe (15,) (P_S enters f with -)."""
    a, b, c = kin[0], kin[1], kin[2]
    h, lam, inv_h, inv_h2, inv_lam2, cz, sz, cb, sb = tr
    pa, pb, pc, pt = kin_x[0], kin_x[1], kin_x[2], kin_x[3]
    dz_x, dh_x, db_x = _rate_scalars(a, b, c, h, inv_h, inv_h2, inv_lam2, pa, pb, pc)
    om0, om1, om2 = _omega(dz_x, db_x, pt, cz, sz, T)
    # T_x rows: om_x x s_i; Eq. (A1)
    tx00 = om1 * T[0, 2] - om2 * T[0, 1]
    tx01 = om2 * T[0, 0] - om0 * T[0, 2]
    tx02 = om0 * T[0, 1] - om1 * T[0, 0]
    tx10 = om1 * T[1, 2] - om2 * T[1, 1]
    tx11 = om2 * T[1, 0] - om0 * T[1, 2]
    tx12 = om0 * T[1, 1] - om1 * T[1, 0]
    ky = T[1, 0] * tx00 + T[1, 1] * tx01 + T[1, 2] * tx02
    kz = T[2, 0] * tx00 + T[2, 1] * tx01 + T[2, 2] * tx02
    tw = T[2, 0] * tx10 + T[2, 1] * tx11 + T[2, 2] * tx12
    # fibres: base vectors, Green strains, stresses, resultants (Eqs. 5-14)
    F0 = 0.0 * a
    M0 = 0.0 * a
    M1 = 0.0 * a
    M2 = 0.0 * a
    t0sq = tau0 * tau0
    for f in range(4):
        y0, z0, Ew, Gw = fib[0, f], fib[1, f], fib[2, f], fib[3, f]
        first = lam - y0 * ky - z0 * kz
        g1 = -z0 * tw
        g2 = y0 * tw
        exx = 0.5 * (first * first + g1 * g1 + g2 * g2 - 1.0 - t0sq * (y0 * y0 + z0 * z0))
        exy = 0.5 * (g1 + z0 * tau0)
        exz = 0.5 * (g2 - y0 * tau0)
        sig = Ew * exx
        txy = 2.0 * Gw * exy
        txz = 2.0 * Gw * exz
        t0 = sig * first
        t1 = sig * g1 + txy
        t2 = sig * g2 + txz
        F0 += t0
        M0 += y0 * t2 - z0 * t1
        M1 += z0 * t0
        M2 -= y0 * t0
    # conjugate N = (T, M_z, -M_y, M_x); R rows (s_3, -s_2, s_1)
    n1, n2, n3 = M2, -M1, M0
    inv_lam = 1.0 / lam
    for j in range(4):
        # Omega(e_j) and D_j omega_x for the unit direction e_j, the closed forms of
        # _rate_scalars / _omega / _domega with its zero entries dropped
        if j == 3:                                   # theta_1: Omega = s_1, D_j omega_x = 0
            u0, u1, u2 = T[0, 0], T[0, 1], T[0, 2]
            d0 = d1 = d2 = 0.0 * a
            gk0 = 0.0 * a
        elif j == 2:                                 # w_x
            db_r = h * inv_lam2
            u0, u1, u2 = db_r * sz, -db_r * cz, 0.0 * a
            Db = (-dh_x) * inv_lam2 - 2.0 * db_x * c * inv_lam2
            ds1_x = -(db_r * sb * cz)
            ds1_y = -(db_r * sb * sz)
            ds1_z = db_r * cb
            d0 = Db * sz + pt * ds1_x
            d1 = -Db * cz + pt * ds1_y
            d2 = pt * ds1_z
            gk0 = c * inv_lam
        else:                                        # 1 + u_x (j = 0) or v_x (j = 1)
            if j == 0:
                dz_r = (-b) * inv_h2
                dh_r = a * inv_h
                Dz = pb * inv_h2 - 2.0 * dz_x * dh_r * inv_h
                Dh = pa * inv_h - dh_x * dh_r * inv_h
                gk0 = a * inv_lam
            else:
                dz_r = a * inv_h2
                dh_r = b * inv_h
                Dz = (-pa) * inv_h2 - 2.0 * dz_x * dh_r * inv_h
                Dh = pb * inv_h - dh_x * dh_r * inv_h
                gk0 = b * inv_lam
            db_r = (-(c * dh_r)) * inv_lam2
            u0, u1, u2 = db_r * sz, -db_r * cz, dz_r
            Db = (dh_r * pc - c * Dh) * inv_lam2 - 2.0 * db_x * (h * dh_r) * inv_lam2
            ds1_x = -dz_r * cb * sz - db_r * sb * cz
            ds1_y = dz_r * cb * cz - db_r * sb * sz
            ds1_z = db_r * cb
            d0 = Db * sz + db_x * dz_r * cz + pt * ds1_x
            d1 = -Db * cz + db_x * dz_r * sz + pt * ds1_y
            d2 = Dz + pt * ds1_z
        v0 = d0 + (om1 * u2 - om2 * u1)
        v1 = d1 + (om2 * u0 - om0 * u2)
        v2 = d2 + (om0 * u1 - om1 * u0)
        # d gamma / d k_j and d gamma / d k_x,j, rows 1..3 = R . v_k and R . Omega(e_j)
        gk1 = T[2, 0] * v0 + T[2, 1] * v1 + T[2, 2] * v2
        gk2 = -(T[1, 0] * v0 + T[1, 1] * v1 + T[1, 2] * v2)
        gk3 = T[0, 0] * v0 + T[0, 1] * v1 + T[0, 2] * v2
        gx1 = T[2, 0] * u0 + T[2, 1] * u1 + T[2, 2] * u2
        gx2 = -(T[1, 0] * u0 + T[1, 1] * u1 + T[1, 2] * u2)
        gx3 = T[0, 0] * u0 + T[0, 1] * u1 + T[0, 2] * u2
        p_k = F0 * gk0 + n1 * gk1 + n2 * gk2 + n3 * gk3
        p_kx = n1 * gx1 + n2 * gx2 + n3 * gx3
        # B_k rows: N1 of u, v, w and N0 of phi; B_kx: N2 of u, v, w and N1 of phi
        s0 = _BLOCK_START[j]
        if j < 3:
            for m in range(_BLOCK_SIZE[j]):
                fe[s0 + m] -= weight * (p_k * S1[j, m] + p_kx * S2[j, m])
        else:
            for m in range(_BLOCK_SIZE[j]):
                fe[s0 + m] -= weight * (p_k * S0[j, m] + p_kx * S1[j, m])


@jit(inline="always")
def _point_load(qe, qde, qdde, with_qdd, S0, S1, x0, theta_rate, theta_acc, P, hinge, hub, T, tr, kin, work):
    """Position rho (work[3]) and specific load g - a (work[4]) of one inertia point on the basis
    (1, y0, z0), rotating components (Eq. 19; ``inertial_loads.point_kinematics`` and
    ``absolute_acceleration_known``): without the E q_ddot part, or with it (``with_qdd``, q_ddot
    ``qdde``: the whole acceleration). T, tr, kin: the point's triad (already computed);
    work (5, 3, 3) scratch."""
    a, b, c = kin[0], kin[1], kin[2]
    h, lam, inv_h, inv_h2, inv_lam2, cz, sz, cb, sb = tr
    disp0 = _fields(S0, qe, 0)
    disp1 = _fields(S0, qe, 1)
    disp2 = _fields(S0, qe, 2)
    dr0 = _fields(S0, qde, 0)
    dr1 = _fields(S0, qde, 1)
    dr2 = _fields(S0, qde, 2)
    dr3 = _fields(S0, qde, 3)
    sr0 = _fields(S1, qde, 0)
    sr1 = _fields(S1, qde, 1)
    sr2 = _fields(S1, qde, 2)
    kr3 = theta_rate + dr3
    dz, dh, db = _rate_scalars(a, b, c, h, inv_h, inv_h2, inv_lam2, sr0, sr1, sr2)
    om0, om1, om2 = _omega(dz, db, kr3, cz, sz, T)
    d0, d1, d2 = _domega(c, h, inv_h, inv_h2, inv_lam2, cz, sz, cb, sb, sr0, sr1, sr2, kr3, dz, dh, db,
                         sr0, sr1, sr2, dz, dh, db)
    pos_u = work[0]
    vel_u = work[1]
    acc_u = work[2]
    if with_qdd:
        # + Omega(k_ddot) with k_ddot = B_k q_ddot + (0, 0, 0, theta_acc)
        ka3 = theta_acc + _fields(S0, qdde, 3)
        dz2, dh2, db2 = _rate_scalars(a, b, c, h, inv_h, inv_h2, inv_lam2, _fields(S1, qdde, 0),
                                      _fields(S1, qdde, 1), _fields(S1, qdde, 2))
        e0, e1, e2 = _omega(dz2, db2, ka3, cz, sz, T)
        d0 += e0
        d1 += e1
        d2 += e2
        acc_u[0, 0], acc_u[0, 1], acc_u[0, 2] = _fields(S0, qdde, 0), _fields(S0, qdde, 1), _fields(S0, qdde, 2)
    else:
        # + Omega(k_ddot) with k_ddot = (0, 0, 0, theta_acc): theta_acc s_1
        d0 += theta_acc * T[0, 0]
        d1 += theta_acc * T[0, 1]
        d2 += theta_acc * T[0, 2]
        for m in range(3):
            acc_u[0, m] = 0.0 * a
    pos_u[0, 0], pos_u[0, 1], pos_u[0, 2] = x0 + disp0, disp1, disp2
    vel_u[0, 0], vel_u[0, 1], vel_u[0, 2] = dr0, dr1, dr2
    for i in range(1, 3):
        for m in range(3):
            pos_u[i, m] = T[i, m]
        _cross_row(om0, om1, om2, T, i, vel_u, i)               # T_rate rows
        _cross_row(d0, d1, d2, T, i, acc_u, i)
        acc_u[i, 0] += om1 * vel_u[i, 2] - om2 * vel_u[i, 1]
        acc_u[i, 1] += om2 * vel_u[i, 0] - om0 * vel_u[i, 2]
        acc_u[i, 2] += om0 * vel_u[i, 1] - om1 * vel_u[i, 0]
    # rotating components (x @ P), absolute acceleration (Eq. 19), g - a, mu (g - a)
    rho = work[3]
    load = work[4]
    w0, w1, w2 = hub[0, 0], hub[0, 1], hub[0, 2]
    al0, al1, al2 = hub[1, 0], hub[1, 1], hub[1, 2]
    for r in range(3):
        p0 = pos_u[r, 0] * P[0, 0] + pos_u[r, 1] * P[1, 0] + pos_u[r, 2] * P[2, 0]
        p1 = pos_u[r, 0] * P[0, 1] + pos_u[r, 1] * P[1, 1] + pos_u[r, 2] * P[2, 1]
        p2 = pos_u[r, 0] * P[0, 2] + pos_u[r, 1] * P[1, 2] + pos_u[r, 2] * P[2, 2]
        v0 = vel_u[r, 0] * P[0, 0] + vel_u[r, 1] * P[1, 0] + vel_u[r, 2] * P[2, 0]
        v1 = vel_u[r, 0] * P[0, 1] + vel_u[r, 1] * P[1, 1] + vel_u[r, 2] * P[2, 1]
        v2 = vel_u[r, 0] * P[0, 2] + vel_u[r, 1] * P[1, 2] + vel_u[r, 2] * P[2, 2]
        k0 = acc_u[r, 0] * P[0, 0] + acc_u[r, 1] * P[1, 0] + acc_u[r, 2] * P[2, 0]
        k1 = acc_u[r, 0] * P[0, 1] + acc_u[r, 1] * P[1, 1] + acc_u[r, 2] * P[2, 1]
        k2 = acc_u[r, 0] * P[0, 2] + acc_u[r, 1] * P[1, 2] + acc_u[r, 2] * P[2, 2]
        if r == 0:
            p0 += hinge
        rho[r, 0], rho[r, 1], rho[r, 2] = p0, p1, p2
        wr0 = w1 * p2 - w2 * p1
        wr1 = w2 * p0 - w0 * p2
        wr2 = w0 * p1 - w1 * p0
        acc0 = (al1 * p2 - al2 * p1) + (w1 * wr2 - w2 * wr1) + 2.0 * (w1 * v2 - w2 * v1) + k0
        acc1 = (al2 * p0 - al0 * p2) + (w2 * wr0 - w0 * wr2) + 2.0 * (w2 * v0 - w0 * v2) + k1
        acc2 = (al0 * p1 - al1 * p0) + (w0 * wr1 - w1 * wr0) + 2.0 * (w0 * v1 - w1 * v0) + k2
        if r == 0:
            load[0, 0] = -(acc0 + hub[2, 0]) + hub[3, 0]
            load[0, 1] = -(acc1 + hub[2, 1]) + hub[3, 1]
            load[0, 2] = -(acc2 + hub[2, 2]) + hub[3, 2]
        else:
            load[r, 0], load[r, 1], load[r, 2] = -acc0, -acc1, -acc2


@jit(inline="always")
def _inertial_point(qe, qde, S0, S1, x0, mu, theta_rate, theta_acc, P, hinge, hub, T, tr, kin, fe,
                    dT, work):
    """Eqs. (18)-(22) of one inertia point into fe (15,); T, tr, kin: its triad (already computed).
    ``work`` (5, 3, 3) scratch."""
    _point_load(qe, qde, qde, False, S0, S1, x0, theta_rate, theta_acc, P, hinge, hub, T, tr, kin, work)
    h, lam, inv_h, inv_h2, inv_lam2, cz, sz, cb, sb = tr
    _triad_dk(T, kin[0], kin[1], kin[2], h, inv_h, inv_h2, inv_lam2, cz, sz, dT)
    pos_u = work[0]
    load = work[4]
    # w_a = mu_ab load_b, then back to undeformed components (w P^T)
    for r in range(3):
        x = mu[r, 0] * load[0, 0] + mu[r, 1] * load[1, 0] + mu[r, 2] * load[2, 0]
        y = mu[r, 0] * load[0, 1] + mu[r, 1] * load[1, 1] + mu[r, 2] * load[2, 1]
        z = mu[r, 0] * load[0, 2] + mu[r, 1] * load[1, 2] + mu[r, 2] * load[2, 2]
        pos_u[r, 0] = x * P[0, 0] + y * P[0, 1] + z * P[0, 2]
        pos_u[r, 1] = x * P[1, 0] + y * P[1, 1] + z * P[1, 2]
        pos_u[r, 2] = x * P[2, 0] + y * P[2, 1] + z * P[2, 2]
    wP = pos_u
    # E^T w: N0[u, v, w]^T wP_1 + B_k^T g, g_k = sum_{s=2,3} (d s_s / d k_k) . wP_s
    for i in range(3):
        s0 = _BLOCK_START[i]
        for m in range(_BLOCK_SIZE[i]):
            fe[s0 + m] += wP[0, i] * S0[i, m]
    for k in range(4):
        g = (dT[k, 1, 0] * wP[1, 0] + dT[k, 1, 1] * wP[1, 1] + dT[k, 1, 2] * wP[1, 2]
             + dT[k, 2, 0] * wP[2, 0] + dT[k, 2, 1] * wP[2, 1] + dT[k, 2, 2] * wP[2, 2])
        s0 = _BLOCK_START[k]
        if k < 3:
            for m in range(_BLOCK_SIZE[k]):
                fe[s0 + m] += g * S1[k, m]
        else:
            for m in range(_BLOCK_SIZE[k]):
                fe[s0 + m] += g * S0[k, m]


@jit(inline="always")
def _airload_station(qe, S0, S1, theta_G, width, force, moment, frame, T, dT, fe):
    """Virtual work of one station's airload into fe (15,) (``_airload_element_loads``)."""
    a = 1.0 + _fields(S1, qe, 0)
    b = _fields(S1, qe, 1)
    c = _fields(S1, qe, 2)
    theta = theta_G + _fields(S0, qe, 3)
    h, lam, inv_h, inv_h2, inv_lam2, cz, sz, cb, sb = _triad(a, b, c, theta, T)
    _triad_dk(T, a, b, c, h, inv_h, inv_h2, inv_lam2, cz, sz, dT)
    if frame == FRAME_DEFORMED:
        f0 = force[0] * T[0, 0] + force[1] * T[1, 0] + force[2] * T[2, 0]
        f1 = force[0] * T[0, 1] + force[1] * T[1, 1] + force[2] * T[2, 1]
        f2 = force[0] * T[0, 2] + force[1] * T[1, 2] + force[2] * T[2, 2]
        m0, m1, m2 = moment[0], moment[1], moment[2]
    else:
        f0, f1, f2 = force[0], force[1], force[2]
        m0 = T[0, 0] * moment[0] + T[0, 1] * moment[1] + T[0, 2] * moment[2]
        m1 = T[1, 0] * moment[0] + T[1, 1] * moment[1] + T[1, 2] * moment[2]
        m2 = T[2, 0] * moment[0] + T[2, 1] * moment[1] + T[2, 2] * moment[2]
    fu = (f0, f1, f2)
    for i in range(3):
        s0 = _BLOCK_START[i]
        for m in range(_BLOCK_SIZE[i]):
            fe[s0 + m] += width * fu[i] * S0[i, m]
    for k in range(4):
        # virtual rotation per unit k_k, deformed components: (s3.ds2, s1.ds3, s2.ds1)
        r0 = T[2, 0] * dT[k, 1, 0] + T[2, 1] * dT[k, 1, 1] + T[2, 2] * dT[k, 1, 2]
        r1 = T[0, 0] * dT[k, 2, 0] + T[0, 1] * dT[k, 2, 1] + T[0, 2] * dT[k, 2, 2]
        r2 = T[1, 0] * dT[k, 0, 0] + T[1, 1] * dT[k, 0, 1] + T[1, 2] * dT[k, 0, 2]
        wk = width * (r0 * m0 + r1 * m1 + r2 * m2)
        s0 = _BLOCK_START[k]
        if k < 3:
            for m in range(_BLOCK_SIZE[k]):
                fe[s0 + m] += wk * S1[k, m]
        else:
            for m in range(_BLOCK_SIZE[k]):
                fe[s0 + m] += wk * S0[k, m]


# ---------------------------------------------------------------------------------------------
# element forces of one blade, the assembled force, the tangent
# ---------------------------------------------------------------------------------------------
@jit
def _element_forces(qe, qde, pitch, hub, air, frame, structural, g_elem, g_S, g_par, g_fib, g_mu, p_elem, p_S, p_par,
                    p_mu, s_elem, s_S, s_par, P, hinge, fe):
    """Element generalised forces fe (E, 15) of one blade: inertial - structural + airloads.

    qe, qde (E, 15) element dofs; pitch (3,) theta_c, rate, acceleration; hub (4, 3) omega, alpha,
    acceleration, gravity in the rotating frame; air (K, 2, 3) station force and moment (frame
    ``frame``). Gauss points: g_S (NG, 3, 4, 4) block values of N0, N1, N2; g_par (NG, 4) x0,
    weight, twist, twist rate; g_fib (NG, 4, 4) fibre y, z, E dA, G dA; g_mu (NG, 3, 3) mass
    moments times the weight. Point masses p_*: p_S (NP, 2, 4, 4), p_par (NP, 2) x0, twist.
    Stations s_*: s_S (K, 2, 4, 4), s_par (K, 3) x0, twist, width. ``structural`` False leaves out
    the structural loads (which do not depend on q_dot: the damping tangent needs the rest only)."""
    dtype = qe.dtype
    for e in range(fe.shape[0]):
        for m in range(fe.shape[1]):
            fe[e, m] = 0.0
    T = np.empty((3, 3), dtype=dtype)
    dT = np.empty((4, 3, 3), dtype=dtype)
    work = np.empty((5, 3, 3), dtype=dtype)
    kin = np.empty(4, dtype=dtype)
    kin_x = np.empty(4, dtype=dtype)
    theta_c, theta_rate, theta_acc = pitch[0], pitch[1], pitch[2]
    for g in range(g_elem.size):
        e = g_elem[g]
        S0, S1, S2 = g_S[g, 0], g_S[g, 1], g_S[g, 2]
        q = qe[e]
        kin[0] = 1.0 + _fields(S1, q, 0)
        kin[1] = _fields(S1, q, 1)
        kin[2] = _fields(S1, q, 2)
        kin[3] = theta_c + g_par[g, 2] + _fields(S0, q, 3)
        kin_x[0] = _fields(S2, q, 0)
        kin_x[1] = _fields(S2, q, 1)
        kin_x[2] = _fields(S2, q, 2)
        kin_x[3] = _fields(S1, q, 3) + g_par[g, 3]
        tr = _triad(kin[0], kin[1], kin[2], kin[3], T)
        _inertial_point(q, qde[e], S0, S1, g_par[g, 0], g_mu[g], theta_rate, theta_acc, P, hinge, hub,
                        T, tr, kin, fe[e], dT, work)
        if structural:
            _structural_point(kin, kin_x, tr, T, g_par[g, 3], g_fib[g], g_par[g, 1], S1, S2, S0, fe[e])
    for p in range(p_elem.size):
        e = p_elem[p]
        S0, S1 = p_S[p, 0], p_S[p, 1]
        q = qe[e]
        kin[0] = 1.0 + _fields(S1, q, 0)
        kin[1] = _fields(S1, q, 1)
        kin[2] = _fields(S1, q, 2)
        kin[3] = theta_c + p_par[p, 1] + _fields(S0, q, 3)
        tr = _triad(kin[0], kin[1], kin[2], kin[3], T)
        _inertial_point(q, qde[e], S0, S1, p_par[p, 0], p_mu[p], theta_rate, theta_acc, P, hinge, hub,
                        T, tr, kin, fe[e], dT, work)
    if frame != FRAME_NONE:
        for k in range(s_elem.size):
            e = s_elem[k]
            _airload_station(qe[e], s_S[k, 0], s_S[k, 1], theta_c + s_par[k, 1], s_par[k, 2], air[k, 0], air[k, 1],
                             frame, T, dT, fe[e])


@jit(inline="always")
def _gather(q, gather, qe):
    n = q.size
    for e in range(gather.shape[0]):
        for m in range(gather.shape[1]):
            i = gather[e, m]
            qe[e, m] = q[i] if i < n else 0.0 * q[0]


@jit
def _force_one(q, qd, pitch, hub, air, frame, gather, root_idx, root_k, root_c, g_elem, g_S, g_par, g_fib, g_mu,
               p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, qe, qde, fe, out):
    """Generalised force of one blade (n_dof,) into ``out``; qe, qde, fe (E, 15) scratch."""
    n = q.size
    _gather(q, gather, qe)
    _gather(qd, gather, qde)
    _element_forces(qe, qde, pitch, hub, air, frame, True, g_elem, g_S, g_par, g_fib, g_mu,
                    p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, fe)
    for i in range(n):
        out[i] = 0.0
    for e in range(gather.shape[0]):
        for m in range(15):
            i = gather[e, m]
            if i < n:
                out[i] += fe[e, m]
    for r in range(3):
        i = root_idx[r]
        if i >= 0:
            out[i] -= root_k[r] * q[i] + root_c[r] * qd[i]


@jit
def blade_force(q, qd, pitch, hub, air, frame, gather, root_idx, root_k, root_c, g_elem, g_S, g_par, g_fib, g_mu,
                p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, out):
    """Generalised force f (B, n_dof) of ``M q_ddot = f`` into ``out`` (``ElasticBlade.generalized_force``)."""
    E = gather.shape[0]
    qe = np.empty((E, 15))
    qde = np.empty((E, 15))
    fe = np.empty((E, 15))
    for b in range(q.shape[0]):
        _force_one(q[b], qd[b], pitch[b], hub[b], air[b], frame, gather, root_idx, root_k, root_c, g_elem, g_S, g_par,
                   g_fib, g_mu, p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, qe, qde, fe, out[b])


@jit
def _scatter_column(target, ib, gather, e, j, n, column):
    """Add ``column`` (15,), the derivative of element e's forces by its local dof j, into the free
    dofs of ``target[ib]`` (constrained dofs gather to n and are skipped)."""
    col = gather[e, j]
    if col >= n:
        return
    for m in range(15):
        row = gather[e, m]
        if row < n:
            target[ib, row, col] += column[m]


@jit
def _add_root_terms(K, C, ib, root_idx, root_k, root_c):
    """The root springs and damper (hinge springs, lag damper, pitch link) on their diagonal entries."""
    for r in range(3):
        i = root_idx[r]
        if i >= 0:
            K[ib, i, i] += root_k[r]
            C[ib, i, i] += root_c[r]


@jit
def blade_tangent(q, qd, blades, pitch, hub, air, frame, gather, root_idx, root_k, root_c, g_elem, g_S, g_par, g_fib,
                  g_mu, p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, K, C):
    """K = -d f / d q and C = -d f / d q_dot (len(blades), n_dof, n_dof) of the listed blades by the
    complex step through the element forces, one variant per local dof (``ElasticBlade.tangent_matrices``
    with q_ddot None). The structural loads and the airloads do not depend on q_dot: the C variants
    leave them out."""
    n = q.shape[1]
    E = gather.shape[0]
    qe = np.empty((E, 15), dtype=np.complex128)
    qde = np.empty((E, 15), dtype=np.complex128)
    fe = np.empty((E, 15), dtype=np.complex128)
    qc = q.astype(np.complex128)
    qdc = qd.astype(np.complex128)
    column = np.empty(15)
    hstep = COMPLEX_STEP
    K[:] = 0.0
    C[:] = 0.0
    for ib in range(blades.size):
        b = blades[ib]
        for which in range(2):
            for j in range(15):
                _gather(qc[b], gather, qe)
                _gather(qdc[b], gather, qde)
                for e in range(E):
                    if which == 0:
                        qe[e, j] += 1j * hstep
                    else:
                        qde[e, j] += 1j * hstep
                if which == 0:
                    _element_forces(qe, qde, pitch[b], hub[b], air[b], frame, True, g_elem, g_S, g_par, g_fib, g_mu,
                                    p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, fe)
                else:
                    _element_forces(qe, qde, pitch[b], hub[b], air[b], FRAME_NONE, False, g_elem, g_S, g_par, g_fib,
                                    g_mu, p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, fe)
                target = K if which == 0 else C
                for e in range(E):
                    for m in range(15):
                        column[m] = -fe[e, m].imag / hstep
                    _scatter_column(target, ib, gather, e, j, n, column)
        _add_root_terms(K, C, ib, root_idx, root_k, root_c)


@jit
def blade_tangent_difference(q, qd, blades, step, pitch, hub, air, frame, gather, root_idx, root_k, root_c, g_elem,
                             g_S, g_par, g_fib, g_mu, p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, K, C):
    """``blade_tangent`` by forward differences in real arithmetic (element dof j of every element
    moved by ``step`` at once, as the complex step does): about seven times cheaper than the
    complex step, with a relative error of about ``step`` (1e-7: the iteration matrix of the modified
    Newton iterations, whose convergence it leaves as with the exact tangent)."""
    n = q.shape[1]
    E = gather.shape[0]
    qe = np.empty((E, 15))
    qde = np.empty((E, 15))
    fe = np.empty((E, 15))
    base = np.empty((E, 15))
    base_inertial = np.empty((E, 15))
    saved = np.empty(E)
    taken = np.empty(E)
    column = np.empty(15)
    K[:] = 0.0
    C[:] = 0.0
    for ib in range(blades.size):
        b = blades[ib]
        _gather(q[b], gather, qe)
        _gather(qd[b], gather, qde)
        _element_forces(qe, qde, pitch[b], hub[b], air[b], frame, True, g_elem, g_S, g_par, g_fib, g_mu,
                        p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, base)
        _element_forces(qe, qde, pitch[b], hub[b], air[b], FRAME_NONE, False, g_elem, g_S, g_par, g_fib, g_mu,
                        p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, base_inertial)
        for which in range(2):
            for j in range(15):
                for e in range(E):
                    # the step actually taken (x + step - x is not step in floating point)
                    if which == 0:
                        saved[e] = qe[e, j]
                        qe[e, j] = saved[e] + step
                        taken[e] = qe[e, j] - saved[e]
                    else:
                        saved[e] = qde[e, j]
                        qde[e, j] = saved[e] + step
                        taken[e] = qde[e, j] - saved[e]
                if which == 0:
                    _element_forces(qe, qde, pitch[b], hub[b], air[b], frame, True, g_elem, g_S, g_par, g_fib, g_mu,
                                    p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, fe)
                    ref = base
                else:
                    _element_forces(qe, qde, pitch[b], hub[b], air[b], FRAME_NONE, False, g_elem, g_S, g_par, g_fib,
                                    g_mu, p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, fe)
                    ref = base_inertial
                for e in range(E):
                    if which == 0:
                        qe[e, j] = saved[e]
                    else:
                        qde[e, j] = saved[e]
                    for m in range(15):
                        column[m] = -(fe[e, m] - ref[e, m]) / taken[e]
                    _scatter_column(K if which == 0 else C, ib, gather, e, j, n, column)
        _add_root_terms(K, C, ib, root_idx, root_k, root_c)


@jit
def newmark_iterations(x_pred, v_pred, a, active, beta, gamma, h, phi, phi_t, q_steady, mass_r_t, j_inv_t, tolerance,
                       it_first, it_last, pitch, hub, air, frame, gather, root_idx, root_k, root_c, g_elem, g_S, g_par,
                       g_fib, g_mu, p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, iterations, change,
                       x_max, converged, q_out, qd_out):
    """Modified Newton iterations it_first..it_last of ``BladeIntegrator.step`` for each ``active`` blade
    (in place on ``a``; the blades are independent within a sub-step).

    x = x_pred + beta h^2 a, v = v_pred + gamma h a, q = q_s + Phi x, q_dot = Phi v; residual
    M_r a - Phi^T f(q, q_dot); da = -J^-1 residual (j_inv_t (B, n, n) = J^-T per blade). A blade stops
    when beta h^2 max|da| <= tolerance (1e-3 + max|x|). Per blade: iterations (the last one done),
    change (its correction), x_max (max|x| of its last iterate), converged; q_out, qd_out hold the last
    iterate's (q, q_dot). Returns False if an acceleration became non-finite."""
    nb, nm = a.shape
    nd = q_steady.size
    E = gather.shape[0]
    qe = np.empty((E, 15))
    qde = np.empty((E, 15))
    fe = np.empty((E, 15))
    f = np.empty(nd)
    x = np.empty(nm)
    v = np.empty(nm)
    residual = np.empty(nm)
    da = np.empty(nm)
    bh2 = beta * h * h
    gh = gamma * h
    for b in range(nb):
        if not active[b]:
            continue
        converged[b] = False
        for it in range(it_first, it_last + 1):
            xm = 0.0
            for i in range(nm):
                x[i] = x_pred[b, i] + bh2 * a[b, i]
                v[i] = v_pred[b, i] + gh * a[b, i]
                if abs(x[i]) > xm:
                    xm = abs(x[i])
            qb = q_out[b]
            qdb = qd_out[b]
            for i in range(nd):
                qb[i] = q_steady[i]
                qdb[i] = 0.0
            for k in range(nm):
                xk, vk = x[k], v[k]
                for i in range(nd):
                    qb[i] += xk * phi_t[k, i]
                    qdb[i] += vk * phi_t[k, i]
            _force_one(qb, qdb, pitch[b], hub[b], air[b], frame, gather, root_idx, root_k, root_c, g_elem, g_S,
                       g_par, g_fib, g_mu, p_elem, p_S, p_par, p_mu, s_elem, s_S, s_par, P, hinge, qe, qde, fe, f)
            # residual = M_r a - Phi^T f, da = -J^-1 residual (loops: no BLAS call overhead at these sizes)
            for i in range(nm):
                residual[i] = 0.0
            for k in range(nm):
                ak = a[b, k]
                for i in range(nm):
                    residual[i] += ak * mass_r_t[k, i]
            for d in range(nd):
                fd = f[d]
                for i in range(nm):
                    residual[i] -= fd * phi[d, i]
            jb = j_inv_t[b]
            for i in range(nm):
                da[i] = 0.0
            for k in range(nm):
                rk = residual[k]
                for i in range(nm):
                    da[i] -= rk * jb[k, i]
            amax = 0.0
            for i in range(nm):
                a[b, i] += da[i]
                if not np.isfinite(a[b, i]):
                    return False
                if abs(da[i]) > amax:
                    amax = abs(da[i])
            iterations[b] = it
            change[b] = bh2 * amax
            x_max[b] = xm
            if change[b] <= tolerance * (1e-3 + xm):
                converged[b] = True
                break
    return True


@jit(inline="always")
def _resultant_point(qe, qde, qdde, S0, S1, x0, mu, theta_G, theta_rate, theta_acc, P, hinge, hub, T, kin, work,
                     out):
    """Force sum_b mu_0b (g - a)_b and moment about the hub centre sum_a rho_a x (mu (g - a))_a of one
    inertia point with the whole relative acceleration (q_ddot included), added to out (2, 3)
    (``inertial_loads.resultant_load``)."""
    kin[0] = 1.0 + _fields(S1, qe, 0)
    kin[1] = _fields(S1, qe, 1)
    kin[2] = _fields(S1, qe, 2)
    kin[3] = theta_G + _fields(S0, qe, 3)
    tr = _triad(kin[0], kin[1], kin[2], kin[3], T)
    _point_load(qe, qde, qdde, True, S0, S1, x0, theta_rate, theta_acc, P, hinge, hub, T, tr, kin, work)
    rho = work[3]
    load = work[4]
    for r in range(3):
        x = mu[r, 0] * load[0, 0] + mu[r, 1] * load[1, 0] + mu[r, 2] * load[2, 0]
        y = mu[r, 0] * load[0, 1] + mu[r, 1] * load[1, 1] + mu[r, 2] * load[2, 1]
        z = mu[r, 0] * load[0, 2] + mu[r, 1] * load[1, 2] + mu[r, 2] * load[2, 2]
        if r == 0:
            out[0, 0] += x
            out[0, 1] += y
            out[0, 2] += z
        out[1, 0] += rho[r, 1] * z - rho[r, 2] * y
        out[1, 1] += rho[r, 2] * x - rho[r, 0] * z
        out[1, 2] += rho[r, 0] * y - rho[r, 1] * x


@jit
def blade_root_loads(q, qd, qdd, pitch, hub, air, frame, gather, g_elem, g_S, g_par, g_mu, p_elem, p_S, p_par,
                     p_mu, s_elem, s_S, s_par, P, hinge, out):
    """Force and moment (about the hub centre) of each blade on the hub, rotating frame, out (B, 2, 3)
    (``ElasticBlade.root_loads``): inertial with the weight (q_ddot included) and the airloads."""
    nb, n = q.shape
    E = gather.shape[0]
    qe = np.empty((E, 15))
    qde = np.empty((E, 15))
    qdde = np.empty((E, 15))
    T = np.empty((3, 3))
    work = np.empty((5, 3, 3))
    kin = np.empty(4)
    out[:] = 0.0
    for b in range(nb):
        _gather(q[b], gather, qe)
        _gather(qd[b], gather, qde)
        _gather(qdd[b], gather, qdde)
        tc, trate, tacc = pitch[b, 0], pitch[b, 1], pitch[b, 2]
        ob = out[b]
        for g in range(g_elem.size):
            e = g_elem[g]
            _resultant_point(qe[e], qde[e], qdde[e], g_S[g, 0], g_S[g, 1], g_par[g, 0], g_mu[g], tc + g_par[g, 2],
                             trate, tacc, P, hinge, hub[b], T, kin, work, ob)
        for p in range(p_elem.size):
            e = p_elem[p]
            _resultant_point(qe[e], qde[e], qdde[e], p_S[p, 0], p_S[p, 1], p_par[p, 0], p_mu[p], tc + p_par[p, 1],
                             trate, tacc, P, hinge, hub[b], T, kin, work, ob)
        if frame != FRAME_NONE:
            for k in range(s_elem.size):
                e = s_elem[k]
                S0, S1 = s_S[k, 0], s_S[k, 1]
                qk = qe[e]
                _triad(1.0 + _fields(S1, qk, 0), _fields(S1, qk, 1), _fields(S1, qk, 2),
                       tc + s_par[k, 1] + _fields(S0, qk, 3), T)
                u0 = s_par[k, 0] + _fields(S0, qk, 0)
                u1 = _fields(S0, qk, 1)
                u2 = _fields(S0, qk, 2)
                force, moment = air[b, k, 0], air[b, k, 1]
                # force and moment in undeformed components, then (with the position) rotating ones
                if frame == FRAME_DEFORMED:
                    f0 = force[0] * T[0, 0] + force[1] * T[1, 0] + force[2] * T[2, 0]
                    f1 = force[0] * T[0, 1] + force[1] * T[1, 1] + force[2] * T[2, 1]
                    f2 = force[0] * T[0, 2] + force[1] * T[1, 2] + force[2] * T[2, 2]
                    m0 = moment[0] * T[0, 0] + moment[1] * T[1, 0] + moment[2] * T[2, 0]
                    m1 = moment[0] * T[0, 1] + moment[1] * T[1, 1] + moment[2] * T[2, 1]
                    m2 = moment[0] * T[0, 2] + moment[1] * T[1, 2] + moment[2] * T[2, 2]
                else:
                    f0, f1, f2 = force[0], force[1], force[2]
                    m0, m1, m2 = moment[0], moment[1], moment[2]
                pr0 = u0 * P[0, 0] + u1 * P[1, 0] + u2 * P[2, 0] + hinge
                pr1 = u0 * P[0, 1] + u1 * P[1, 1] + u2 * P[2, 1]
                pr2 = u0 * P[0, 2] + u1 * P[1, 2] + u2 * P[2, 2]
                fr0 = f0 * P[0, 0] + f1 * P[1, 0] + f2 * P[2, 0]
                fr1 = f0 * P[0, 1] + f1 * P[1, 1] + f2 * P[2, 1]
                fr2 = f0 * P[0, 2] + f1 * P[1, 2] + f2 * P[2, 2]
                mr0 = m0 * P[0, 0] + m1 * P[1, 0] + m2 * P[2, 0]
                mr1 = m0 * P[0, 1] + m1 * P[1, 1] + m2 * P[2, 1]
                mr2 = m0 * P[0, 2] + m1 * P[1, 2] + m2 * P[2, 2]
                width = s_par[k, 2]
                ob[0, 0] += width * fr0
                ob[0, 1] += width * fr1
                ob[0, 2] += width * fr2
                ob[1, 0] += width * ((pr1 * fr2 - pr2 * fr1) + mr0)
                ob[1, 1] += width * ((pr2 * fr0 - pr0 * fr2) + mr1)
                ob[1, 2] += width * ((pr0 * fr1 - pr1 * fr0) + mr2)


@jit
def blade_section_kinematics(q, qd, pitch, hub_vw, gather, s_elem, s_S, s_par, P, hinge, pos, vel, vabs, T, T_dr, phi,
                             phi_rate):
    """Elastic-axis kinematics at the stations (``ElasticBlade.section_kinematics``): position and
    velocity relative to the rotating frame (rotating components), the absolute velocity of Eq. (25)
    with the hub velocity and angular velocity hub_vw (B, 2, 3), T_du, T_dr = T_du P, the elastic
    twist and its rate; pitch (B, >= 1) theta_c first."""
    nb = q.shape[0]
    E = gather.shape[0]
    qe = np.empty((E, 15))
    qde = np.empty((E, 15))
    for b in range(nb):
        _gather(q[b], gather, qe)
        _gather(qd[b], gather, qde)
        w0, w1, w2 = hub_vw[b, 1, 0], hub_vw[b, 1, 1], hub_vw[b, 1, 2]
        for k in range(s_elem.size):
            e = s_elem[k]
            S0, S1 = s_S[k, 0], s_S[k, 1]
            qk, qdk = qe[e], qde[e]
            Tk = T[b, k]
            _triad(1.0 + _fields(S1, qk, 0), _fields(S1, qk, 1), _fields(S1, qk, 2),
                   pitch[b, 0] + s_par[k, 1] + _fields(S0, qk, 3), Tk)
            u0 = s_par[k, 0] + _fields(S0, qk, 0)
            u1 = _fields(S0, qk, 1)
            u2 = _fields(S0, qk, 2)
            d0 = _fields(S0, qdk, 0)
            d1 = _fields(S0, qdk, 1)
            d2 = _fields(S0, qdk, 2)
            for c in range(3):
                pos[b, k, c] = u0 * P[0, c] + u1 * P[1, c] + u2 * P[2, c]
                vel[b, k, c] = d0 * P[0, c] + d1 * P[1, c] + d2 * P[2, c]
                for i in range(3):
                    T_dr[b, k, i, c] = Tk[i, 0] * P[0, c] + Tk[i, 1] * P[1, c] + Tk[i, 2] * P[2, c]
            pos[b, k, 0] += hinge
            p0, p1, p2 = pos[b, k, 0], pos[b, k, 1], pos[b, k, 2]
            vabs[b, k, 0] = hub_vw[b, 0, 0] + (w1 * p2 - w2 * p1) + vel[b, k, 0]
            vabs[b, k, 1] = hub_vw[b, 0, 1] + (w2 * p0 - w0 * p2) + vel[b, k, 1]
            vabs[b, k, 2] = hub_vw[b, 0, 2] + (w0 * p1 - w1 * p0) + vel[b, k, 2]
            phi[b, k] = _fields(S0, qk, 3)
            phi_rate[b, k] = _fields(S0, qdk, 3)


# ---------------------------------------------------------------------------------------------
# Python side: constant arrays and the inputs of one sub-step
# ---------------------------------------------------------------------------------------------
def _blocks(N: np.ndarray) -> np.ndarray:
    """(n, 4, 15) shape-function rows -> (n, 4, 4) values on each field's own block."""
    out = np.zeros(N.shape[:-2] + (4, 4))
    for i, sl in enumerate(be.LOCAL_SLICES.values()):
        out[..., i, : sl.stop - sl.start] = N[..., i, sl]
    return out


class BladeKernel:
    """Constant arrays of an ``ElasticBlade`` laid out for the compiled kernels.

    ``tangent_method``: how ``BladeLoads.tangent`` (the refresh of the Newton iteration matrix)
    differentiates: "difference" (forward differences, the default: the iteration matrix needs no
    more) or "complex-step" (exact to round-off, as the reference ``ElasticBlade.tangent_matrices``)."""

    def __init__(self, blade, tangent_method: str = "difference"):
        if tangent_method not in ("difference", "complex-step"):
            raise ValueError(f"tangent_method = {tangent_method!r}: must be 'difference' or 'complex-step'")
        self.tangent_method = tangent_method
        self.blade = blade
        d = blade.definition
        E = blade.mesh.n_elements
        G = blade._twist_g.shape[1]
        nd = blade._n_distributed_points
        if nd != E * G:
            raise ValueError("the distributed inertia points must be the structural Gauss points")
        xg, _ = be.gauss_points(d.gauss_points)
        xi = np.broadcast_to(xg, (E, G))
        el = np.broadcast_to(blade.mesh.lengths[:, None], (E, G))
        N0, N1, N2 = be.shape_functions(xi, el)
        self.g_elem = np.repeat(np.arange(E), G).astype(np.int64)
        self.g_S = np.ascontiguousarray(np.stack([_blocks(N0), _blocks(N1), _blocks(N2)], 1))
        f = blade._fibres
        self.g_par = np.ascontiguousarray(np.stack([blade._mp_x0[:nd], blade._gauss_weight.ravel(), blade._twist_g.ravel(),
                                                    blade._twist_x_g.ravel()], -1))
        self.g_fib = np.ascontiguousarray(np.stack([a.reshape(E * G, 4) for a in (f.y, f.z, f.E_weight, f.G_weight)], 1))
        self.g_mu = np.ascontiguousarray(blade._mp_mu[:nd])
        self.p_elem = blade._mp_elem[nd:].astype(np.int64)
        self.p_S = np.ascontiguousarray(np.stack([_blocks(blade._mp_N0[nd:]), _blocks(blade._mp_N1[nd:])], 1))
        self.p_par = np.ascontiguousarray(np.stack([blade._mp_x0[nd:], blade._mp_twist[nd:]], -1))
        self.p_mu = np.ascontiguousarray(blade._mp_mu[nd:])
        self.gather = blade._element_gather.astype(np.int64)
        self.P = np.ascontiguousarray(blade.P, dtype=float)
        self.hinge = float(blade.hinge_offset)
        rt, ff = blade._root, blade._full_to_free
        hinged, spring = d.root == "hinged", d.torsion_root == "spring"
        self.root_idx = np.array([ff[rt["w_x"]], ff[rt["v_x"]], ff[rt["phi"]]], dtype=np.int64)
        self.root_k = np.array([d.flap_hinge_stiffness if hinged else 0.0, d.lag_hinge_stiffness if hinged else 0.0,
                                d.pitch_link_stiffness if spring else 0.0])
        self.root_c = np.array([0.0, d.lag_damper if hinged else 0.0, 0.0])
        self._station_cache: dict = {}
        self.no_stations = (np.zeros(0, dtype=np.int64), np.zeros((0, 2, 4, 4)), np.zeros((0, 3)))

    def stations(self, r, width):
        """(element, block shape functions (K, 2, 4, 4), (x0, twist, width) (K, 3)) of stations r (K,) m
        with strip widths ``width`` (None: ``ElasticBlade._stations``' midpoints); cached by value."""
        key = (np.asarray(r, dtype=float).tobytes(), None if width is None else np.asarray(width, dtype=float).tobytes())
        hit = self._station_cache.get(key)
        if hit is None:
            r, width, e, N0, N1, twist = self.blade._stations(r, width)
            hit = (e.astype(np.int64), np.ascontiguousarray(np.stack([_blocks(N0), _blocks(N1)], 1)),
                   np.ascontiguousarray(np.stack([r - self.hinge, twist, width], -1)))
            if len(self._station_cache) > 16:
                self._station_cache.clear()
            self._station_cache[key] = hit
        return hit

    def section_kinematics(self, q, qd, r, pitch, hubR):
        """``ElasticBlade.section_kinematics`` at stations r (K,) m: position, velocity,
        velocity_absolute (None without ``hubR``), T_du, T_dr, elastic twist and its rate, (B, K, ...);
        pitch (B, 2) theta_c and its rate."""
        s_elem, s_S, s_par = self.stations(r, np.ones(np.size(r)))
        nb, K = q.shape[0], s_elem.size
        pos, vel, vabs = np.empty((nb, K, 3)), np.empty((nb, K, 3)), np.empty((nb, K, 3))
        T, T_dr = np.empty((nb, K, 3, 3)), np.empty((nb, K, 3, 3))
        phi, phi_rate = np.empty((nb, K)), np.empty((nb, K))
        hv = np.zeros((nb, 2, 3)) if hubR is None else np.ascontiguousarray(np.stack([hubR.velocity, hubR.omega], 1))
        blade_section_kinematics(np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(qd, dtype=float),
                                 np.ascontiguousarray(pitch, dtype=float), hv, self.gather, s_elem, s_S, s_par,
                                 self.P, self.hinge, pos, vel, vabs, T, T_dr, phi, phi_rate)
        return pos, vel, (None if hubR is None else vabs), T, T_dr, phi, phi_rate

    def loads(self, hubR, pitch, airloads: SectionAirloads | None) -> "BladeLoads":
        return BladeLoads(self, hubR, pitch, airloads)


class BladeLoads:
    """The loads of one sub-step: the hub motion (``inertial_loads.RotatingHub``), the pitch
    (theta_c, rate, acceleration: (B,) each) and the airloads, bound to a ``BladeKernel``.

    ``force(q, q_dot)`` and ``tangent(q, q_dot)`` have the signatures ``BladeIntegrator.step`` takes;
    ``newton`` runs its iterations in one compiled call."""

    def __init__(self, kernel: BladeKernel, hubR, pitch, airloads: SectionAirloads | None):
        self.k = kernel
        nb = kernel.blade.n_blades
        self.hub = np.empty((nb, 4, 3))
        self.hub[:, 0], self.hub[:, 1], self.hub[:, 2], self.hub[:, 3] = (hubR.omega, hubR.alpha, hubR.acceleration,
                                                                          hubR.gravity)
        self.pitch = np.empty((nb, 3))
        self.pitch[:, 0], self.pitch[:, 1], self.pitch[:, 2] = pitch
        if airloads is None:
            self.frame = FRAME_NONE
            self.air = np.zeros((nb, 0, 2, 3))
            stations = kernel.no_stations
        else:
            if airloads.frame not in ("deformed", "undeformed"):
                raise ValueError(f"SectionAirloads.frame = {airloads.frame!r}: must be 'deformed' or 'undeformed'")
            stations = kernel.stations(airloads.r, airloads.width)
            K = stations[0].size
            force = np.asarray(airloads.force, dtype=float)
            if force.shape != (nb, K, 3):
                raise ValueError(f"SectionAirloads.force has shape {force.shape}; must be ({nb}, {K}, 3)")
            moment = np.zeros((nb, K, 3)) if airloads.moment is None else np.asarray(airloads.moment, dtype=float)
            if moment.shape != (nb, K, 3):
                raise ValueError(f"SectionAirloads.moment has shape {moment.shape}; must be ({nb}, {K}, 3)")
            self.frame = FRAME_DEFORMED if airloads.frame == "deformed" else FRAME_UNDEFORMED
            self.air = np.empty((nb, K, 2, 3))
            self.air[:, :, 0], self.air[:, :, 1] = force, moment
        k = kernel
        self._common = (self.pitch, self.hub, self.air, self.frame, k.gather, k.root_idx, k.root_k, k.root_c,
                        k.g_elem, k.g_S, k.g_par, k.g_fib, k.g_mu, k.p_elem, k.p_S, k.p_par, k.p_mu,
                        *stations, k.P, k.hinge)
        self._stations = stations
        self.evaluations = 0

    def force(self, q, qd) -> np.ndarray:
        q = np.ascontiguousarray(q, dtype=float)
        qd = np.ascontiguousarray(qd, dtype=float)
        out = np.empty_like(q)
        blade_force(q, qd, *self._common, out)
        self.evaluations += 1
        return out

    __call__ = force

    def tangent(self, q, qd, blades=None, method=None):
        """(K, C) of the listed blades (default all), each (len(blades), n_dof, n_dof); ``method``
        "difference" or "complex-step" (default: the kernel's ``tangent_method``)."""
        q = np.ascontiguousarray(q, dtype=float)
        qd = np.ascontiguousarray(qd, dtype=float)
        nb, n = q.shape
        blades = np.arange(nb) if blades is None else np.asarray(blades, dtype=np.int64).ravel()
        K = np.empty((blades.size, n, n))
        C = np.empty((blades.size, n, n))
        method = self.k.tangent_method if method is None else method
        if method == "complex-step":
            blade_tangent(q, qd, blades, *self._common, K, C)
        elif method == "difference":
            blade_tangent_difference(q, qd, blades, DIFFERENCE_STEP, *self._common, K, C)
        else:
            raise ValueError(f"tangent method = {method!r}: must be 'difference' or 'complex-step'")
        return K, C

    def newton(self, x_pred, v_pred, a, active, beta, gamma, h, basis, j_inv_t, tolerance, it_first, it_last, out):
        """Iterations it_first..it_last of the ``active`` blades on ``a`` (in place); ``basis`` =
        (Phi, Phi^T, q_s, M_r^T) as C-contiguous arrays; ``out`` holds the per-blade arrays iterations,
        change, x_max, converged, q, q_dot (``newmark_iterations``). False if the iterations diverged."""
        nb = a.shape[0]
        if j_inv_t.ndim == 2:
            j_inv_t = np.broadcast_to(j_inv_t, (nb,) + j_inv_t.shape)
        return newmark_iterations(x_pred, v_pred, a, active, float(beta), float(gamma), float(h), *basis,
                                  np.ascontiguousarray(j_inv_t), float(tolerance), int(it_first), int(it_last),
                                  *self._common, *out)

    def root_loads(self, q, qd, qdd):
        """(F, M) (B, 3) each, rotating frame of each blade (``ElasticBlade.root_loads``)."""
        k = self.k
        out = np.empty((q.shape[0], 2, 3))
        blade_root_loads(np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(qd, dtype=float),
                         np.ascontiguousarray(qdd, dtype=float), self.pitch, self.hub, self.air, self.frame,
                         k.gather, k.g_elem, k.g_S, k.g_par, k.g_mu, k.p_elem, k.p_S, k.p_par, k.p_mu,
                         *self._stations, k.P, k.hinge, out)
        return out[:, 0], out[:, 1]
