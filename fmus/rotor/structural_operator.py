"""Implicit structural operator of the elastic blade (Li & Chen 2010, section 2.3 (1) and Appendix A).

Li & Chen (2010) build the structural loads numerically from the deformed kinematics, with no
ordering scheme and no symbolic expansion, each ingredient separately. Here every ingredient is
its own function, evaluated at all Gauss points (and blades) at once:

1. ``transformation_T_du`` -- Eq. (4): the triad of the deformed section, e_d = T_du e_u, as an
   exact function of (1 + u_x, v_x, w_x, theta_1) with theta_1 = theta_G + phi. Variant chosen:
   the Rosen-Friedmann / Hodges-Dowell sequence lag (zeta) - flap (beta) - pitch (theta_1) about
   the deformed axis, with e_x^d the exact unit tangent r_x/|r_x| (no small-angle step).
2. ``curvatures_and_twist`` -- Eq. (A1): kappa_y = s_2i s_1i,x, kappa_z = s_3i s_1i,x,
   tau = s_3i s_2i,x. T_du,x and every derivative of T_du with respect to the kinematic
   variables are exact: on the hot path from the closed-form angular velocity of the triad
   (``triad``, ``triad_derivatives``), and independently from hyper-dual arithmetic
   (``beam_hyperdual``) in ``strain_energy_density``, the check of the operator.
3. ``base_vectors`` -- Eqs. (5)-(7): G_x, G_y, G_z of a section point (y0, z0) in the deformed
   triad. The warping function is taken as zero: the torsion constant GJ of the data already
   contains the warping of the real section (Saint-Venant), so its shear strain is represented
   by effective shear fibres (see ``SectionFibres``).
4. ``green_strains`` -- Eq. (8): eps_xx = (G_x.G_x - 1)/2, eps_xy = G_x.G_y/2, eps_xz = G_x.G_z/2,
   each less its value in the undeformed pretwisted blade (variant chosen: Li & Chen's form would
   give the built-in twist rate a torsion prestress GJ theta_tw,x; see the function).
5. ``stresses`` -- Eq. (9), (A12): sigma = E eps_xx, tau_xy = 2 G eps_xy, tau_xz = 2 G eps_xz.
6. ``section_resultants`` -- Eqs. (10)-(14): t = sigma G_x + tau_xy G_y + tau_xz G_z,
   F = [T V_y V_z] = int t dA and M = int d x t dA, d = [0, y0, z0] (deformed components).
   The cross-section integrals (Li & Chen's D matrices) are done by quadrature over section
   fibres whose modulus weights reproduce EA, EI_flap, EI_lag (zero first moments: tension axis
   on the elastic axis, as in the Yeo/Dymore data) and GJ.
7. ``to_undeformed`` -- Eq. (15).
8. ``equilibrium_operators`` -- Eq. (16) in weak form, i.e. the coefficients of Eq. (17)
   (Li & Chen's A14 p^1, p^2, q^0, q^1): the derivatives of the section strain energy with respect
   to (u_x, v_x, w_x, theta_1) and (u_xx, v_xx, w_xx, theta_1,x), obtained from the resultants by
   the exact chain rule N_gamma . d gamma / d k with N = (T, M_z, -M_y, M_x) conjugate to
   gamma = (|r_x|, kappa_y, kappa_z, tau). For the Rosen-Friedmann parameterisation this is what
   A14 expresses; writing it through d gamma / d k keeps it exact for the chosen T_du, so the
   operator is the gradient of the strain energy (tested against finite differences).
   Unlike Li & Chen's Eq. (17) the axial equation keeps its u_xx term (the curvature depends on
   the stretch of the tangent exactly), which Li & Chen drop.
9. ``structural_nodal_loads`` -- Eq. (17): Gauss quadrature of the operators against the shape
   functions. ``strain_energy`` is the independent check.

All functions are complex-analytic so a complex-step derivative can pass through them (the
tangent stiffness of ``blade.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import beam_hyperdual as hd
from .beam_hyperdual import HyperDual

N_KIN = 4  # kinematic variables k = (1 + u_x, v_x, w_x, theta_1); k_x = their span derivatives


# ---------------------------------------------------------------------------------------------
# section fibres (cross-section quadrature)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SectionFibres:
    """Four fibres at (+-a, 0) and (0, +-b) of the deformed section.

    ``E_weight`` (N, per fibre, = E dA) gives sum = EA, sum y^2 = EI_lag, sum z^2 = EI_flap, zero
    first moments. ``G_weight`` (N) gives sum (y^2 + z^2) = GJ (effective Saint-Venant torsion).
    Arrays have shape (..., 4) with the leading shape of the quadrature points.
    """

    y: np.ndarray
    z: np.ndarray
    E_weight: np.ndarray
    G_weight: np.ndarray


def section_fibres(EA, EI_flap, EI_lag, GJ) -> SectionFibres:
    EA, EI_flap, EI_lag, GJ = (np.asarray(v, dtype=float) for v in (EA, EI_flap, EI_lag, GJ))
    a = np.sqrt(2.0 * EI_lag / EA)
    b = np.sqrt(2.0 * EI_flap / EA)
    zero = np.zeros_like(a)
    y = np.stack([a, -a, zero, zero], -1)
    z = np.stack([zero, zero, b, -b], -1)
    ew = np.repeat((0.25 * EA)[..., None], 4, -1)
    gw = np.repeat((GJ / (2.0 * (a * a + b * b)))[..., None], 4, -1)
    return SectionFibres(y=y, z=z, E_weight=ew, G_weight=gw)


# ---------------------------------------------------------------------------------------------
# 1. transformation T_du (Eq. 4)
# ---------------------------------------------------------------------------------------------
def transformation_T_du(one_plus_ux, vx, wx, theta1):
    """Rows (s_1, s_2, s_3) of T_du, each a list of 3 entries (arrays or HyperDuals).

    s_1 = r_x/|r_x| (exact tangent); s_2, s_3 follow from the lag angle zeta, the flap angle beta
    of that tangent and the pitch theta_1 about it: e_y = cos(theta_1) e2' + sin(theta_1) e3',
    e_z = -sin(theta_1) e2' + cos(theta_1) e3', with e2' = (-sin zeta, cos zeta, 0) and
    e3' = (-sin beta cos zeta, -sin beta sin zeta, cos beta).
    """
    a, b, c = one_plus_ux, vx, wx
    h2 = a * a + b * b
    h = hd.sqrt(h2)
    lam = hd.sqrt(h2 + c * c)
    inv_lam = 1.0 / lam
    inv_h = 1.0 / h
    cz, sz = a * inv_h, b * inv_h          # cos, sin of the lag angle
    cb, sb = h * inv_lam, c * inv_lam      # cos, sin of the flap angle
    ct, st = hd.cos(theta1), hd.sin(theta1)
    s1 = [cb * cz, cb * sz, sb]
    e2 = [-sz, cz, 0.0 * cz]
    e3 = [-sb * cz, -sb * sz, cb]
    s2 = [ct * e2[i] + st * e3[i] for i in range(3)]
    s3 = [ct * e3[i] - st * e2[i] for i in range(3)]
    return [s1, s2, s3], lam


def hyperdual_parts(rows) -> tuple[np.ndarray, ...]:
    """Stack the (3 x 3) HyperDual entries into arrays (..., 3, 3) for the parts a, b, c, d
    (the leading shape is the broadcast shape of the entries, variants included)."""
    comps = [getattr(x, n) for r in rows for x in r for n in "abcd"]
    shape = np.broadcast_shapes(*(np.shape(c) for c in comps))
    dtype = np.result_type(*comps)
    out = []
    for n in "abcd":
        arr = np.empty(shape + (3, 3), dtype=dtype)
        for i, r in enumerate(rows):
            for j, x in enumerate(r):
                arr[..., i, j] = getattr(x, n)
        out.append(arr)
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# 1b. T_du and its derivatives from the triad's angular velocity (analytic; the hot path)
# ---------------------------------------------------------------------------------------------
# The triad of Eq. (4) is three rigid rotations of e_u: lag zeta = atan2(v_x, 1 + u_x) about e_z,
# flap beta = atan2(w_x, h) about -e2 (h = sqrt((1 + u_x)^2 + v_x^2), e2 the lagged y axis), pitch
# theta_1 about s_1. A variation p = (dk_a, dk_b, dk_c, dk_theta) of k therefore moves every row
# as ds_i = Omega(p) x s_i with Omega(p) = zeta'(p) e_z - beta'(p) e2 + p_theta s_1,
#   zeta'(p) = (a p_b - b p_a)/h^2,  h'(p) = (a p_a + b p_b)/h,  beta'(p) = (h p_c - c h'(p))/lam^2.
# Second derivatives follow by differentiating once more, D2T[p, r] = D_r Omega(p) x T +
# Omega(p) x (Omega(r) x T). These closed forms give the same numbers as the hyper-dual
# evaluation of ``transformation_T_du`` (to round-off; tested) with a fraction of the array
# operations, and stay complex-analytic (only + - * / sqrt) for the complex-step tangents.

def cross(u, v):
    """u x v over the last axis (size 3) with broadcasting (``np.cross`` without its axis moves)."""
    u0, u1, u2 = u[..., 0], u[..., 1], u[..., 2]
    v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
    out = np.empty(np.broadcast_shapes(np.shape(u), np.shape(v)), dtype=np.result_type(u, v))
    out[..., 0] = u1 * v2 - u2 * v1
    out[..., 1] = u2 * v0 - u0 * v2
    out[..., 2] = u0 * v1 - u1 * v0
    return out


@dataclass(frozen=True)
class Triad:
    """T_du of Eq. (4) at k (``T`` (..., 3, 3), rows s_1, s_2, s_3) with the intermediate
    quantities its analytic derivatives use: a = 1 + u_x, b = v_x, c = w_x, h, lam = |r_x| and
    their inverses, the lag and flap cosines/sines (cz, sz, cb, sb), all of shape (...)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    h: np.ndarray
    lam: np.ndarray
    inv_h: np.ndarray
    inv_h2: np.ndarray
    inv_lam2: np.ndarray
    cz: np.ndarray
    sz: np.ndarray
    cb: np.ndarray
    sb: np.ndarray
    T: np.ndarray

    def with_variant_axis(self) -> "Triad":
        """The same triad with a trailing axis of size 1 on every scalar (and before the 3 x 3 of
        T), to broadcast against a set of directions on that axis."""
        return Triad(*(getattr(self, f)[..., None] for f in ("a", "b", "c", "h", "lam", "inv_h", "inv_h2",
                                                            "inv_lam2", "cz", "sz", "cb", "sb")),
                     T=self.T[..., None, :, :])


def triad(kin) -> Triad:
    """T_du (Eq. 4) at k = ``kin`` (..., 4) = (1 + u_x, v_x, w_x, theta_1), the same arithmetic as
    ``transformation_T_du`` on plain arrays."""
    a, b, c, theta = kin[..., 0], kin[..., 1], kin[..., 2], kin[..., 3]
    h2 = a * a + b * b
    h = np.sqrt(h2)
    lam = np.sqrt(h2 + c * c)
    inv_lam = 1.0 / lam
    inv_h = 1.0 / h
    cz, sz = a * inv_h, b * inv_h
    cb, sb = h * inv_lam, c * inv_lam
    ct, st = np.cos(theta), np.sin(theta)
    T = np.empty(kin.shape[:-1] + (3, 3), dtype=kin.dtype)
    T[..., 0, 0], T[..., 0, 1], T[..., 0, 2] = cb * cz, cb * sz, sb
    e3 = (-sb * cz, -sb * sz, cb)
    T[..., 1, 0] = ct * -sz + st * e3[0]
    T[..., 1, 1] = ct * cz + st * e3[1]
    T[..., 1, 2] = st * e3[2]
    T[..., 2, 0] = ct * e3[0] - st * -sz
    T[..., 2, 1] = ct * e3[1] - st * cz
    T[..., 2, 2] = ct * e3[2]
    return Triad(a=a, b=b, c=c, h=h, lam=lam, inv_h=inv_h, inv_h2=inv_h * inv_h, inv_lam2=inv_lam * inv_lam,
                 cz=cz, sz=sz, cb=cb, sb=sb, T=T)


def triad_rate_scalars(tr: Triad, p):
    """(zeta'(p), h'(p), beta'(p)): the lag-angle, h and flap-angle derivatives along p (..., 4)."""
    pa, pb, pc = p[..., 0], p[..., 1], p[..., 2]
    dzeta = (tr.a * pb - tr.b * pa) * tr.inv_h2
    dh = (tr.a * pa + tr.b * pb) * tr.inv_h
    dbeta = (tr.h * pc - tr.c * dh) * tr.inv_lam2
    return dzeta, dh, dbeta


def _vector(x, y, z):
    out = np.empty(np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z)) + (3,),
                   dtype=np.result_type(x, y, z))
    out[..., 0], out[..., 1], out[..., 2] = x, y, z
    return out


def triad_angular_velocity(tr: Triad, p, scalars=None):
    """Omega(p) (..., 3), undeformed components: d s_i [p] = Omega(p) x s_i for every row.

    Omega(p) = zeta'(p) e_z - beta'(p) e2 + p_theta s_1 with e2 = (-sin zeta, cos zeta, 0)."""
    dzeta, _, dbeta = triad_rate_scalars(tr, p) if scalars is None else scalars
    pt = p[..., 3]
    s1 = tr.T[..., 0, :]
    return _vector(dbeta * tr.sz + pt * s1[..., 0], -dbeta * tr.cz + pt * s1[..., 1], dzeta + pt * s1[..., 2])


def triad_angular_velocity_derivative(tr: Triad, p, scalars_p, r, scalars_r):
    """D_r Omega(p): derivative of Omega(p) along r with the direction p held fixed (..., 3).

    D_r zeta' = (r_a p_b - r_b p_a)/h^2 - 2 zeta'(p) h'(r)/h,
    D_r h'    = (r_a p_a + r_b p_b)/h - h'(p) h'(r)/h,
    D_r beta' = (h'(r) p_c - r_c h'(p) - c D_r h')/lam^2 - 2 beta'(p) (h h'(r) + c r_c)/lam^2,
    D_r e2 = zeta'(r) (-cz, -sz, 0), D_r s_1 = zeta'(r) (-cb sz, cb cz, 0) + beta'(r) e3."""
    dz_p, dh_p, db_p = scalars_p
    dz_r, dh_r, db_r = scalars_r
    pa, pb, pc, pt = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    ra, rb, rc = r[..., 0], r[..., 1], r[..., 2]
    Dz = (ra * pb - rb * pa) * tr.inv_h2 - 2.0 * dz_p * dh_r * tr.inv_h
    Dh = (ra * pa + rb * pb) * tr.inv_h - dh_p * dh_r * tr.inv_h
    Db = (dh_r * pc - rc * dh_p - tr.c * Dh) * tr.inv_lam2 - 2.0 * db_p * (tr.h * dh_r + tr.c * rc) * tr.inv_lam2
    # Omega(p) = dz_p e_z - db_p e2 + pt s1, differentiated term by term
    ds1_x = -dz_r * tr.cb * tr.sz - db_r * tr.sb * tr.cz
    ds1_y = dz_r * tr.cb * tr.cz - db_r * tr.sb * tr.sz
    ds1_z = db_r * tr.cb
    return _vector(Db * tr.sz + db_p * dz_r * tr.cz + pt * ds1_x,
                   -Db * tr.cz + db_p * dz_r * tr.sz + pt * ds1_y,
                   Dz + pt * ds1_z)


def rotate_rows(omega, T):
    """Omega x s_i for each row of T: omega (..., 3), T (..., 3, 3) -> (..., 3, 3)."""
    return cross(omega[..., None, :], T)


def triad_k_derivatives(tr: Triad):
    """d T / d k_j (..., 4, 3, 3), rows d s_i / d k_j = Omega(e_j) x s_i written out:
    for j = 1 + u_x, v_x, w_x, Omega(e_j) = zeta'_j e_z - beta'_j e2 with zeta' = (-b, a, 0)/h^2 and
    beta' = (-c a/h, -c b/h, h)/lam^2, so d s_i/d k_j = zeta'_j (e_z x s_i) - beta'_j (e2 x s_i);
    for j = theta_1, Omega = s_1: (0, s_3, -s_2)."""
    T = tr.T
    Z = np.empty_like(T)                                  # e_z x s_i
    Z[..., 0], Z[..., 1], Z[..., 2] = -T[..., 1], T[..., 0], 0.0
    Y = np.empty_like(T)                                  # e2 x s_i, e2 = (-sz, cz, 0)
    cz, sz = tr.cz[..., None], tr.sz[..., None]
    Y[..., 0], Y[..., 1], Y[..., 2] = cz * T[..., 2], sz * T[..., 2], -sz * T[..., 1] - cz * T[..., 0]
    dzeta = (-tr.b * tr.inv_h2, tr.a * tr.inv_h2)
    c_h = tr.c * tr.inv_h * tr.inv_lam2
    dbeta = (-tr.a * c_h, -tr.b * c_h, tr.h * tr.inv_lam2)
    out = np.empty(T.shape[:-2] + (N_KIN, 3, 3), dtype=T.dtype)
    for j in range(2):
        out[..., j, :, :] = dzeta[j][..., None, None] * Z - dbeta[j][..., None, None] * Y
    out[..., 2, :, :] = -dbeta[2][..., None, None] * Y
    out[..., 3, 0, :] = 0.0
    out[..., 3, 1, :] = T[..., 2, :]
    out[..., 3, 2, :] = -T[..., 1, :]
    return out


def triad_derivatives(tr: Triad, rate=None, second=None, dk=True):
    """Analytic derivatives of T_du (replacing the hyper-dual evaluation on the hot path).

    Returns a dict with, as asked:
    * ``dT_dk`` (..., 4, 3, 3): d T / d k_j (with ``dk``; ``triad_k_derivatives``);
    * ``T_rate`` = DT[rate] = Omega(rate) x s_i and, with ``second`` (..., 4) (the known second
      derivative of k), ``T_acc`` = D2T[rate, rate] + DT[second]
      = (D_rate Omega(rate) + Omega(second)) x s_i + Omega(rate) x (Omega(rate) x s_i)
      (the e1e2 part of the hyper-dual with e1 = e2 = rate, e1e2 = second)."""
    out = {}
    if dk:
        out["dT_dk"] = triad_k_derivatives(tr)
    if rate is not None:
        sc = triad_rate_scalars(tr, rate)
        om = triad_angular_velocity(tr, rate, sc)
        T_rate = rotate_rows(om, tr.T)
        out["T_rate"] = T_rate
        if second is not None:
            d_om = triad_angular_velocity_derivative(tr, rate, sc, rate, sc) + triad_angular_velocity(tr, second)
            out["T_acc"] = rotate_rows(d_om, tr.T) + rotate_rows(om, T_rate)
    return out


# ---------------------------------------------------------------------------------------------
# 2. curvatures and twist (Eq. A1)
# ---------------------------------------------------------------------------------------------
def curvatures_and_twist(T, T_x):
    """kappa_y = s_2i s_1i,x, kappa_z = s_3i s_1i,x, tau = s_3i s_2i,x; T, T_x: (..., 3, 3)."""
    def dot(u, v):      # the 3-term sum written out (np.sum's reduction machinery dominates here)
        return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]
    kappa_y = dot(T[..., 1, :], T_x[..., 0, :])
    kappa_z = dot(T[..., 2, :], T_x[..., 0, :])
    tau = dot(T[..., 2, :], T_x[..., 1, :])
    return kappa_y, kappa_z, tau


def generalised_strains(kin, kin_x):
    """gamma = (|r_x|, kappa_y, kappa_z, tau) and d gamma/d k, d gamma/d k_x (exact).

    ``kin``, ``kin_x``: (..., 4) arrays of k = (1 + u_x, v_x, w_x, theta_1) and k_x. Returns
    gamma (..., 4), d_gamma_dk (..., 4, 4), d_gamma_dkx (..., 4, 4) [gamma index, k index], T_du
    (..., 3, 3) and T_du,x.

    T_du,x = Omega(k_x) x s_i (the triad's span "angular velocity", see ``triad_angular_velocity``)
    and gamma from Eq. (A1) with it. The derivatives are analytic (replacing the hyper-dual
    evaluation with e1 = k_x, e2 = e_j; the same values to round-off, tested): with
    s_i,x = omega_x x s_i, Eq. (A1) reads kappa_y = omega_x . s_3, kappa_z = -omega_x . s_2,
    tau = omega_x . s_1, and since omega_x = sum_j Omega(e_j) k_x,j and d s_m / d k_j =
    Omega(e_j) x s_m,
      d (kappa_y, kappa_z, tau) / d k_x,j = (s_3, -s_2, s_1) . Omega(e_j),
      d (kappa_y, kappa_z, tau) / d k_j   = (s_3, -s_2, s_1) . (D_j omega_x + omega_x x Omega(e_j)),
    and d |r_x| / d k = (1 + u_x, v_x, w_x, 0)/|r_x|.
    """
    tr = triad(kin)
    T = tr.T
    sc_x = triad_rate_scalars(tr, kin_x)
    om_x = triad_angular_velocity(tr, kin_x, sc_x)                               # (..., 3)
    T_x = rotate_rows(om_x, T)
    ky, kz, tw = curvatures_and_twist(T, T_x)
    tv = tr.with_variant_axis()
    unit = np.eye(N_KIN)
    sc_unit = triad_rate_scalars(tv, unit)
    om_unit = triad_angular_velocity(tv, unit, sc_unit)                          # Omega(e_j): (..., 4, 3)
    d_om_x = triad_angular_velocity_derivative(tv, kin_x[..., None, :], tuple(s[..., None] for s in sc_x),
                                               unit, sc_unit)                   # D_j omega_x: (..., 4, 3)
    v_k = d_om_x + cross(om_x[..., None, :], om_unit)
    gamma = np.empty(kin.shape, dtype=T_x.dtype)
    gamma[..., 0], gamma[..., 1], gamma[..., 2], gamma[..., 3] = tr.lam, ky, kz, tw
    d_gamma_dk = np.empty(kin.shape + (N_KIN,), dtype=T_x.dtype)
    d_gamma_dkx = np.empty_like(d_gamma_dk)
    inv_lam = 1.0 / tr.lam
    d_gamma_dk[..., 0, 0], d_gamma_dk[..., 0, 1], d_gamma_dk[..., 0, 2] = tr.a * inv_lam, tr.b * inv_lam, tr.c * inv_lam
    d_gamma_dk[..., 0, 3] = 0.0
    d_gamma_dkx[..., 0, :] = 0.0
    R = T[..., ::-1, :] * _SIGNS_3_2_1                  # rows (s_3, -s_2, s_1)
    d_gamma_dk[..., 1:, :] = R @ np.swapaxes(v_k, -1, -2)
    d_gamma_dkx[..., 1:, :] = R @ np.swapaxes(om_unit, -1, -2)
    return gamma, d_gamma_dk, d_gamma_dkx, T, T_x


_SIGNS_3_2_1 = np.array([1.0, -1.0, 1.0])[:, None]


# ---------------------------------------------------------------------------------------------
# 3.-5. base vectors, strains, stresses (Eqs. 5-9)
# ---------------------------------------------------------------------------------------------
def base_vectors(gamma, y0, z0):
    """G_x, G_y, G_z (..., fibres, 3) in the deformed triad, warping function zero (Eqs. 6-7).

    From the position y0 e_y^d + z0 e_z^d and e_y,x = -kappa_y e_x + tau e_z,
    e_z,x = -kappa_z e_x - tau e_y:  G_x = (|r_x| - y0 kappa_y - z0 kappa_z, -z0 tau, y0 tau).
    """
    lam, ky, kz, tw = (gamma[..., i, None] for i in range(4))
    first = lam - y0 * ky - z0 * kz
    gx = np.empty(first.shape + (3,), dtype=first.dtype)
    gx[..., 0], gx[..., 1], gx[..., 2] = first, -z0 * tw, y0 * tw
    gy = np.broadcast_to(_E_Y, gx.shape)
    gz = np.broadcast_to(_E_Z, gx.shape)
    return gx, gy, gz


_E_Y = np.array([0.0, 1.0, 0.0])
_E_Z = np.array([0.0, 0.0, 1.0])


def _dot3(u, v):
    """u . v over the last axis (size 3), the sum written out (np.sum's reduction dominates here)."""
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def green_strains(gx, gy, gz, tau0, y0, z0):
    """Eq. (8), measured from the undeformed pretwisted blade: eps_ij = (G_i.G_j - g_i.g_j)/2.

    The undeformed base vectors are g_x = (1, -z0 tau0, y0 tau0), g_y = e_y, g_z = e_z with tau0
    the built-in twist rate theta_G,x. Li & Chen write (G_x.G_x - 1)/2 and G_x.G_y/2, which for a
    pretwisted blade leaves a spurious torsion prestress GJ tau0 in the undeformed state; removing
    the undeformed metric is what makes phi the elastic twist (Rosen & Friedmann, Hodges & Dowell).
    """
    t0 = tau0[..., None]
    eps_xx = 0.5 * (_dot3(gx, gx) - 1.0 - t0 * t0 * (y0 * y0 + z0 * z0))
    eps_xy = 0.5 * (_dot3(gx, gy) + z0 * t0)
    eps_xz = 0.5 * (_dot3(gx, gz) - y0 * t0)
    return eps_xx, eps_xy, eps_xz


def stresses(eps_xx, eps_xy, eps_xz, fibres: SectionFibres):
    """Eq. (9) with Q = diag(E, 2G, 2G), as stress times fibre area (N)."""
    return fibres.E_weight * eps_xx, 2.0 * fibres.G_weight * eps_xy, 2.0 * fibres.G_weight * eps_xz


# ---------------------------------------------------------------------------------------------
# 6.-7. resultants (Eqs. 10-15)
# ---------------------------------------------------------------------------------------------
def section_resultants(sigma, tau_xy, tau_xz, gx, gy, gz, fibres: SectionFibres):
    """F = [T, V_y, V_z] and M = [M_x, M_y, M_z] about the elastic axis, deformed components."""
    t = sigma[..., None] * gx + tau_xy[..., None] * gy + tau_xz[..., None] * gz   # Eq. (10)
    force = np.sum(t, -2)                                                          # Eq. (12)
    # Eq. (14): d x t with d = (0, y0, z0) = (y0 t_z - z0 t_y, z0 t_x, -y0 t_x), summed over fibres
    y, z = fibres.y, fibres.z
    moment = np.empty(force.shape, dtype=force.dtype)
    moment[..., 0] = np.sum(y * t[..., 2] - z * t[..., 1], -1)
    moment[..., 1] = np.sum(z * t[..., 0], -1)
    moment[..., 2] = -np.sum(y * t[..., 0], -1)
    return force, moment


def to_undeformed(T, force, moment):
    """Eq. (15): the resultants in the undeformed triad e_u (F_u = T_du^T F_d)."""
    return np.einsum("...ji,...j->...i", T, force), np.einsum("...ji,...j->...i", T, moment)


# ---------------------------------------------------------------------------------------------
# 8.-9. equilibrium operators and nodal loads (Eqs. 16-17)
# ---------------------------------------------------------------------------------------------
def equilibrium_operators(force, moment, d_gamma_dk, d_gamma_dkx):
    """Coefficients of Eq. (17): p_k (..., 4) multiplies (H_u,x, H_v,x, H_w,x, H_phi) and p_kx
    multiplies (H_u,xx, H_v,xx, H_w,xx, H_phi,x). N = (T, M_z, -M_y, M_x) is conjugate to
    gamma = (|r_x|, kappa_y, kappa_z, tau) (from Eqs. 12-14 with the base vectors above)."""
    conj = np.empty(force.shape[:-1] + (1, 4), dtype=np.result_type(force, moment))
    conj[..., 0, 0], conj[..., 0, 1], conj[..., 0, 2], conj[..., 0, 3] = (force[..., 0], moment[..., 2],
                                                                          -moment[..., 1], moment[..., 0])
    p_k = (conj @ d_gamma_dk)[..., 0, :]
    p_kx = (conj @ d_gamma_dkx)[..., 0, :]
    return p_k, p_kx


def structural_nodal_loads(p_k, p_kx, B_k, B_kx, weight):
    """Eq. (17): sum over Gauss points of (p_k . B_k + p_kx . B_kx) * w * l.

    p_k, p_kx: (B, E, G, 4); B_k, B_kx: (E, G, 4, 15) = d k / d q_e and d k_x / d q_e;
    weight: (E, G) Gauss weight times element length. Returns (B, E, 15). Done as one matrix
    product per element over (Gauss point, k) with the weighted B (``B_k``, ``B_kx`` may instead
    be given already weighted and flattened, (E, G*4, 15), with ``weight`` None).
    """
    if weight is not None:
        E = B_k.shape[0]
        B_k = (B_k * weight[..., None, None]).reshape(E, -1, B_k.shape[-1])
        B_kx = (B_kx * weight[..., None, None]).reshape(E, -1, B_kx.shape[-1])
    lead = p_k.shape[:-2]
    return ((p_k.reshape(lead + (1, -1)) @ B_k) + (p_kx.reshape(lead + (1, -1)) @ B_kx))[..., 0, :]


def section_loads(kin, kin_x, fibres: SectionFibres, tau0):
    """Chain of ingredients 1-8 at the quadrature points: returns p_k, p_kx, F, M, T_du, gamma.

    ``tau0``: built-in twist rate theta_G,x (rad/m) of the undeformed blade at each point."""
    gamma, dgk, dgkx, T, _ = generalised_strains(kin, kin_x)
    gx, gy, gz = base_vectors(gamma, fibres.y, fibres.z)
    exx, exy, exz = green_strains(gx, gy, gz, tau0, fibres.y, fibres.z)
    sig, txy, txz = stresses(exx, exy, exz, fibres)
    force, moment = section_resultants(sig, txy, txz, gx, gy, gz, fibres)
    p_k, p_kx = equilibrium_operators(force, moment, dgk, dgkx)
    return p_k, p_kx, force, moment, T, gamma


def strain_energy_density(kin, kin_x, fibres: SectionFibres, tau0):
    """W = sum over fibres of E dA eps_xx^2/2 + 2 G dA (eps_xy^2 + eps_xz^2) (J/m), computed from
    T_du and Eq. (A1) without the hyper-dual derivatives (independent check of the operator)."""
    rows, lam = transformation_T_du(*[HyperDual(kin[..., j], kin_x[..., j], 0.0, 0.0) for j in range(N_KIN)])
    T, T_x, _, _ = hyperdual_parts(rows)
    ky, kz, tw = curvatures_and_twist(T, T_x)
    gamma = np.stack([np.broadcast_to(lam.a, ky.shape), ky, kz, tw], -1)
    exx, exy, exz = green_strains(*base_vectors(gamma, fibres.y, fibres.z), tau0, fibres.y, fibres.z)
    return np.sum(0.5 * fibres.E_weight * exx ** 2 + 2.0 * fibres.G_weight * (exy ** 2 + exz ** 2), -1)
