"""Inertial loads of the elastic blade from the absolute acceleration of each point (Li & Chen 2010,
section 2.3 (2), Eqs. 18-24).

Position of a section point relative to the hub centre, rotating-frame components (Eq. 5 with
the warping neglected, as Li & Chen do for the inertia, Eq. 18)::

    rho = e x_r + P^T [ (x0 + u, v, w) + y0 s_2 + z0 s_3 ]

with e the hinge offset, P the precone rotation (e_u = P e_r) and s_2, s_3 the rows of T_du
(``structural_operator.transformation_T_du``). Absolute acceleration (Eq. 19, Coriolis'
theorem, hub translation and rotation included)::

    a_P = a_hub + alpha_R x rho + omega_R x (omega_R x rho) + 2 omega_R x rho_dot + rho_ddot

where omega_R = omega_hub + Omega z_r and alpha_R = alpha_hub + omega_hub x Omega z_r (constant
rotor speed), all in the rotating frame of the blade at azimuth psi.

The acceleration-dependent part is collected numerically (Eq. 23, a_P = E q_ddot + g): the
relative velocity, the q_ddot-free acceleration of each point and E = d rho / d q_e come from
the exact first and second derivatives of T_du (``structural_operator.triad_derivatives``: the
triad's angular velocity along k_dot, its rate with k_ddot, and one variation per kinematic
variable), so no term of Eq. (19) is expanded by hand. Section integration (Eqs. 20-21): as
Li & Chen write a_P in terms of the cross-section coordinates (Eq. 7 form), rho, E and a_P are
linear in (1, y0, z0); the section integrals then reduce to the mass moments
mu_ab = int rho phi_a phi_b dA (mass, c.g. offset, the two second moments), exactly. Point masses are sections with mu_00 = mass only.

Nodal loads (Eq. 22) are formed by virtual work with the exact virtual displacement of each
point, P_I = int rho E^T (g - a_P) dA dx, and the mass matrix M = int rho E^T E dA dx. This is the Galerkin
projection of Li & Chen's p_I, q_I; their Eq. (22) is its form with the section rotation
linearised (only q_Ix against H_phi). The exact form keeps M symmetric and positive and the
rotary inertia of bending consistent with the kinematics.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .structural_operator import cross, triad_derivatives
from .structural_operator import triad as transformation_triad


@dataclass(frozen=True)
class HubKinematics:
    """Hub motion in the non-rotating shaft frame S (DESIGN section 4), SI units.

    velocity (m/s), angular_velocity (rad/s), acceleration (m/s^2, inertial acceleration of the
    hub centre), angular_acceleration (rad/s^2), gravity (m/s^2, the gravity vector in S). Each
    is shape (3,) or (B, 3). ``azimuth`` (rad, (B,)) of each blade; if None the blade uses
    psi_b = Omega t + 2 pi b / B.
    """

    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    azimuth: np.ndarray | None = None


@dataclass(frozen=True)
class RotatingHub:
    """Hub kinematics resolved in each blade's rotating frame, (B, 3) arrays."""

    velocity: np.ndarray
    omega: np.ndarray          # total angular velocity of the rotating frame, omega_hub + Omega z
    alpha: np.ndarray          # its inertial derivative
    acceleration: np.ndarray
    gravity: np.ndarray
    C_rs: np.ndarray           # (B, 3, 3) rotating-from-shaft


def hub_in_rotating_frame(hub: HubKinematics, azimuth: np.ndarray, rotor_speed: float) -> RotatingHub:
    """Resolve the shaft-frame hub kinematics in the rotating frame of each blade."""
    psi = np.asarray(azimuth, dtype=float)
    n = psi.shape[0]
    # C_rs of common.frames.dcm_rotating_from_shaft, written directly (it sits on the per-step path)
    c, s = np.cos(psi), np.sin(psi)
    C = np.zeros((n, 3, 3))
    C[:, 0, 0], C[:, 0, 1], C[:, 1, 0], C[:, 1, 1], C[:, 2, 2] = c, s, -s, c, 1.0
    # the five vectors rotated at once: C_rs has rows (c, s, 0), (-s, c, 0), (0, 0, 1)
    v = np.empty((5, n, 3))
    for k, name in enumerate(("velocity", "angular_velocity", "angular_acceleration", "acceleration", "gravity")):
        v[k] = np.asarray(getattr(hub, name), dtype=float)
    r = np.empty_like(v)
    r[..., 0] = c * v[..., 0] + s * v[..., 1]
    r[..., 1] = c * v[..., 1] - s * v[..., 0]
    r[..., 2] = v[..., 2]
    w_hub = r[1]
    omega = w_hub.copy()
    omega[:, 2] += rotor_speed
    alpha = r[2].copy()            # + w_hub x (0, 0, Omega) = Omega (w_y, -w_x, 0)
    alpha[:, 0] += w_hub[:, 1] * rotor_speed
    alpha[:, 1] -= w_hub[:, 0] * rotor_speed
    return RotatingHub(velocity=r[0], omega=omega, alpha=alpha, acceleration=r[3], gravity=r[4], C_rs=C)


def precone_matrix(precone: float) -> np.ndarray:
    """P with e_u = P e_r: the blade axis raised by the precone angle about -y_r."""
    c, s = np.cos(precone), np.sin(precone)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass
class PointKinematics:
    """Kinematics of the sections at span points, rotating-frame components.

    A material point (y0, z0) of a section sits at rho = rho_0 + y0 rho_y + z0 rho_z (Eq. 7 form
    of Li & Chen, warping neglected), so every quantity is stored on the basis (1, y0, z0), axis -2
    of size 3: position (B, P, 3, 3) [rho_0, rho_y = P^T s_2, rho_z = P^T s_3], velocity relative
    to the rotating frame, accel_known (the relative acceleration without the q_ddot part, unless
    ``point_kinematics`` was given q_ddot), and
    E (B, P, 3, 15, 3) = d rho / d q_e (Eq. 23). T_du (B, P, 3, 3), dT_dk (B, P, 4, 3, 3).

    E is kept factored, E_1 = N0[u, v, w]^T P and E_{y,z} = B_k^T (d s_{2,3} / d k) P with
    B_k = d k / d q_e (P, 4, 15) (``shape_N0``, ``shape_Bk``; ``precone`` P, None for the
    identity): ``E_transpose_times`` (the nodal loads) uses the factors, and the full array is formed
    on first access of ``E`` (the mass matrices).
    """

    position: np.ndarray
    velocity: np.ndarray
    accel_known: np.ndarray | None
    T_du: np.ndarray
    dT_dk: np.ndarray | None
    T_du_rate: np.ndarray | None
    shape_N0: np.ndarray | None = None
    shape_Bk: np.ndarray | None = None
    precone: np.ndarray | None = None
    _E: np.ndarray | None = field(default=None, repr=False)

    @property
    def E(self) -> np.ndarray | None:
        if self._E is None and self.dT_dk is not None:
            nb, npt = self.dT_dk.shape[:2]
            E = np.empty((nb, npt, 3, 15, 3), dtype=self.dT_dk.dtype)
            E[:, :, 0] = _times_P(np.swapaxes(self.shape_N0[:, :3], -1, -2), self.precone)
            dTP = _times_P(self.dT_dk[..., 1:, :], self.precone).reshape(nb, npt, 4, 6)
            Eyz = (np.swapaxes(self.shape_Bk, -1, -2) @ dTP).reshape(nb, npt, 15, 2, 3)
            E[:, :, 1:] = np.swapaxes(Eyz, 2, 3)
            self._E = E
        return self._E


_IDENTITY = np.eye(3)


def _times_P(x, P):
    """x @ P for rotating-frame components (P None: the identity, no product)."""
    return x if P is None else x @ P


def E_transpose_times(pk: PointKinematics, w: np.ndarray) -> np.ndarray:
    """sum_ac E_ajc w_ac (B, P, 15) for per-point basis vectors w (B, P, 3 basis, 3), from the
    factors: N0[u, v, w]^T (P w_1) + B_k^T g with g_k = sum_s (d s_s / d k_k) . (P w_s)."""
    nb, npt = w.shape[:2]
    wP = w if pk.precone is None else w @ pk.precone.T
    f = wP[:, :, 0, None, :] @ pk.shape_N0[:, :3]                                # (B, P, 1, 15)
    g = pk.dT_dk[..., 1:, :].reshape(nb, npt, 4, 6) @ wP[:, :, 1:].reshape(nb, npt, 6, 1)
    return (f + np.swapaxes(g, -1, -2) @ pk.shape_Bk)[..., 0, :]


def point_kinematics(N0, N1, x0, q_e, qd_e, theta_G, theta_rate, theta_acc, hinge_offset, P, *,
                     rates: bool = True, derivatives: bool = True, qdd_e=None):
    """Kinematics of the sections at span x0 (m from the blade root), on the basis (1, y0, z0).

    N0, N1: (P, 4, 15) shape functions and span derivatives at the points; q_e, qd_e: (B, P, 15)
    element dofs of the element of each point; theta_G (B, P) geometric pitch (control + twist);
    theta_rate, theta_acc (B, P) its time derivatives (control pitch rate and acceleration).

    T_du and its derivatives come from the analytic angular-velocity formulas of
    ``structural_operator.triad_derivatives`` (the same values as the hyper-dual evaluation
    with e1 = e2 = k_dot, e1e2 = k_ddot, to round-off). Callers that need only part of the result
    say so: ``rates=False`` leaves accel_known and T_du_rate as None and returns the velocity of
    the elastic-axis point only (basis function 1, shape (B, P, 1, 3): it needs no triad
    derivative); ``derivatives=False`` leaves E and dT_dk as None. With ``qdd_e`` (B, P, 15), the
    dof accelerations, and ``rates``, ``accel_known`` is the whole relative acceleration (E q_ddot
    included, as the second derivative of T_du along k_dot with k_ddot = B_k q_ddot +
    (0, 0, 0, theta_acc)).
    """
    nb, npt = q_e.shape[:2]
    dtype = np.result_type(q_e, qd_e, theta_G)
    # u, v, w, phi and their span derivatives at the points, for q and q_dot in one product
    shape_fns = np.concatenate([N0, N1], 1)                                   # (P, 8, 15)
    n_col = 2 if qdd_e is None else 3
    dofs = np.empty((nb, npt, 15, n_col), dtype=np.result_type(dtype, qdd_e) if n_col == 3 else dtype)
    dofs[..., 0], dofs[..., 1] = q_e, qd_e
    if qdd_e is not None:
        dofs[..., 2] = qdd_e
    fields = shape_fns @ dofs                                                 # (B, P, 8, n_col)
    disp, slope = fields[:, :, :4, 0], fields[:, :, 4:, 0]
    disp_rate, slope_rate = fields[:, :, :4, 1], fields[:, :, 4:, 1]
    kin = np.empty((nb, npt, 4), dtype=dtype)
    kin[..., 0] = 1.0 + slope[..., 0]
    kin[..., 1:3] = slope[..., 1:3]
    kin[..., 3] = theta_G + disp[..., 3]
    tr = transformation_triad(kin)
    T = tr.T
    der = {}
    if rates or derivatives:
        kin_rate = kin_acc = None
        if rates:
            kin_rate = np.empty_like(kin)
            kin_rate[..., :3] = slope_rate[..., :3]
            kin_rate[..., 3] = theta_rate + disp_rate[..., 3]
            kin_acc = np.zeros_like(kin)
            kin_acc[..., 3] = theta_acc
            if qdd_e is not None:
                kin_acc[..., :3] = fields[:, :, 4:7, 2]
                kin_acc[..., 3] += fields[:, :, 3, 2]
        der = triad_derivatives(tr, kin_rate, kin_acc, dk=derivatives)
    pos_u = np.empty((nb, npt, 3, 3), dtype=dtype)                               # (B, P, basis, 3)
    pos_u[:, :, 0, 0] = x0 + disp[..., 0]
    pos_u[:, :, 0, 1:] = disp[..., 1:3]
    pos_u[:, :, 1:] = T[..., 1:, :]
    P = None if (P == _IDENTITY).all() else P                 # no precone: skip the rotations
    position = _times_P(pos_u, P)
    position[:, :, 0, 0] += hinge_offset
    vel_u = np.zeros((nb, npt, 3, 3), dtype=dtype)
    vel_u[:, :, 0] = disp_rate[..., :3]
    accel_known = T_rate = None
    if rates:
        T_rate = der["T_rate"]
        vel_u[:, :, 1:] = T_rate[..., 1:, :]
        acc_u = np.zeros_like(vel_u)
        if qdd_e is not None:
            acc_u[:, :, 0] = fields[:, :, :3, 2]
        acc_u[:, :, 1:] = der["T_acc"][..., 1:, :]
        accel_known = _times_P(acc_u, P)
    velocity = _times_P(vel_u if rates else vel_u[:, :, :1], P)
    dT = Bk = None
    if derivatives:
        dT = der["dT_dk"]                                                         # (B, P, 4, 3, 3)
        # d k / d q_e: (1 + u_x, v_x, w_x, theta_1) against the local dofs
        Bk = np.concatenate([N1[:, :3], N0[:, 3:]], 1)                            # (P, 4, 15)
    return PointKinematics(position=position, velocity=velocity, accel_known=accel_known, T_du=T, dT_dk=dT,
                           T_du_rate=T_rate, shape_N0=N0, shape_Bk=Bk, precone=P)


def absolute_acceleration_known(pk: PointKinematics, hub: RotatingHub) -> np.ndarray:
    """Eq. (19) without the E q_ddot part (the g of Eq. 23) on the basis (1, y0, z0): (B, P, 3, 3).

    Every term is linear in the point position except the hub acceleration, which is uniform over
    the section (basis function 1 only)."""
    rho = pk.position
    w = hub.omega[:, None, None, :]
    acc = (cross(hub.alpha[:, None, None, :], rho) + cross(w, cross(w, rho))
           + 2.0 * cross(w, pk.velocity) + pk.accel_known)
    acc[:, :, 0] += hub.acceleration[:, None, :]
    return acc


def absolute_velocity(pk: PointKinematics, hub: RotatingHub) -> np.ndarray:
    """Eq. (25) at the elastic axis (y0 = z0 = 0): hub velocity + omega_R x rho + rho_dot."""
    return hub.velocity[:, None, :] + cross(hub.omega[:, None, :], pk.position[:, :, 0]) + pk.velocity[:, :, 0]


def specific_load(accel: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """g - a_P on the basis (1, y0, z0): gravity is uniform over the section (basis 1)."""
    out = -accel
    out[:, :, 0] = out[:, :, 0] + gravity[:, None, :]
    return out


def section_mass_moments(mass, cg_offset, chordwise_inertia, flapwise_inertia) -> np.ndarray:
    """mu_ab = int rho phi_a phi_b dA on the basis (1, y0, z0): Li & Chen's D-matrix integrals of
    the mass (P, 3, 3), from mass, chordwise c.g. offset and the two second moments about the
    c.g. (no flapwise c.g. offset, no product of inertia: as in the data)."""
    m = np.asarray(mass, dtype=float)
    e = np.asarray(cg_offset, dtype=float)
    mu = np.zeros(m.shape + (3, 3))
    mu[..., 0, 0] = m
    mu[..., 0, 1] = mu[..., 1, 0] = m * e
    mu[..., 1, 1] = chordwise_inertia + m * e * e
    mu[..., 2, 2] = flapwise_inertia
    return mu


def inertial_nodal_loads(pk: PointKinematics, mu: np.ndarray, load: np.ndarray) -> np.ndarray:
    """Eqs. (20)-(22) by virtual work, sum_ab mu_ab E_a^T (g - a)_b: (B, P, 15) per point."""
    return E_transpose_times(pk, mu @ load)


def point_mass_matrices(pk: PointKinematics, mu: np.ndarray) -> np.ndarray:
    """Eqs. (23)-(24): sum_ab mu_ab E_a^T E_b per point, (B, P, 15, 15)."""
    weighted = np.einsum("pas,bpsjc->bpajc", mu, pk.E)
    lead = pk.E.shape[:2]
    a = np.swapaxes(pk.E, 2, 3).reshape(lead + (15, 9))          # (B, P, 15, basis*3)
    b = np.swapaxes(weighted, 2, 3).reshape(lead + (15, 9))
    return a @ np.swapaxes(b, -1, -2)


def resultant_load(pk: PointKinematics, mu: np.ndarray, load: np.ndarray):
    """Force sum_b mu_0b (g - a)_b and moment about the hub centre sum_ab mu_ab rho_a x (g - a)_b
    of the points, (B, 3) each (force summation of the inertial and gravity loads)."""
    nb, npt = load.shape[:2]
    force = mu[:, 0, :].reshape(1, -1) @ load.reshape(nb, -1, 3)
    # sum_ab mu_ab rho_a x load_b = sum_a rho_a x (sum_b mu_ab load_b)
    moment = cross(pk.position, mu @ load).reshape(nb, -1, 3).sum(1)
    return force[:, 0], moment
