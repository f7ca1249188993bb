"""Rotating natural frequencies of the elastic blade (Li & Chen 2010, section 3.2, Table 1).

1. Nonlinear steady deflection under the centrifugal load (and, if given, a control pitch):
   Newton iterations on f(q, 0) = 0 of ``ElasticBlade`` with its exact tangent.
2. Linearisation about it: K = -df/dq (structural + centrifugal stiffness), M(q0); the
   eigenproblem K x = omega^2 M x is solved in the UMARC / BModes convention: the Coriolis
   (gyroscopic) matrix is not included (see references/structures_and_rigid_body.md, section 3);
   K is symmetrised (its antisymmetric part, reported as ``asymmetry``, is round-off level for a
   conservative centrifugal field).
3. Labels: each mode gets the type (axial / lag / flap / torsion) holding the largest share of its
   kinetic energy x^T M x split by field blocks, and its order within that type.
4. Fan plot: the sweep solves at each rotor speed and tracks modes between speeds with the
   mass-weighted modal assurance criterion (Hungarian assignment), starting from the last speed.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from .blade import ElasticBlade
from .blade_definition import BladeDefinition

TYPE_NAMES = ("axial", "lag", "flap", "torsion")


@dataclass
class Mode:
    order_overall: int
    type: str
    order: int
    frequency_hz: float
    per_rev: float | None
    energy_fractions: dict
    shape: np.ndarray = field(repr=False)

    def as_dict(self) -> dict:
        return {"order_overall": self.order_overall, "type": self.type, "order": self.order,
                "frequency_hz": self.frequency_hz, "per_rev": self.per_rev,
                "energy_fractions": self.energy_fractions}


@dataclass
class ModalResult:
    omega: float
    modes: list
    steady_q: np.ndarray
    newton_iterations: int
    asymmetry: float

    def by_label(self) -> dict:
        return {f"{m.type}_{m.order}": m for m in self.modes}


def steady_deflection(blade: ElasticBlade, control_pitch: float = 0.0, q0=None, tol: float = 1e-10,
                      max_iter: int = 30, hub=None):
    """Solve f(q, 0) = 0 (centrifugal equilibrium, blade 0 of the hub) by Newton's method.

    Converged when the update is below ``tol`` times (1 + |q|) in the max norm (full Newton with
    the exact tangent: quadratic convergence). Returns (q (n_dof,), iterations, K) with K the
    last tangent -df/dq (evaluated one update before convergence, i.e. at round-off distance).
    """
    q = np.zeros(blade.n_dof) if q0 is None else np.array(q0, dtype=float)
    zero = np.zeros((blade.n_blades, blade.n_dof))
    dq = np.zeros_like(q)
    axial = np.flatnonzero(blade.block_of_dofs() == 0)
    # Stage 1 (only from the undeformed state): the axial dofs alone. The centrifugal stiffening
    # of flap and lag is the tension times the slope, and the tension exists only once the blade
    # has stretched; a full Newton step from q = 0 sees an untensioned hinged blade (no flap
    # stiffness) and overshoots.
    stages = [axial, None] if q0 is None else [None]
    it = 0
    for dofs in stages:
        for _ in range(max_iter):
            it += 1
            qb = np.broadcast_to(q, zero.shape)
            f = blade.generalized_force(qb, zero, 0.0, hub, control_pitch)[0]
            K = blade.tangent_matrices(qb, zero, None, 0.0, hub, control_pitch, damping=False)[0][0]
            K_full = K
            if dofs is not None:
                K, f = K[np.ix_(dofs, dofs)], f[dofs]
            # a relative shift of 1e-12 keeps a zero-stiffness rigid mode (hinged blade on the axis)
            # solvable; elsewhere it changes the Newton step at round-off level only
            shift = 1e-12 * np.max(np.abs(np.diag(K)))
            step = np.linalg.solve(K + shift * np.eye(K.shape[0]), f)
            dq = np.zeros_like(q)
            dq[slice(None) if dofs is None else dofs] = step
            q = q + dq
            if np.max(np.abs(dq)) <= tol * (1.0 + np.max(np.abs(q))):
                if dofs is None:
                    return q, it, K_full
                break
        else:
            raise RuntimeError(f"steady deflection did not converge in {max_iter} Newton iterations "
                               f"(last update {np.max(np.abs(dq)):.3e})")
    raise AssertionError("unreachable: the last stage returns")


def _energy_fractions(blade: ElasticBlade, M: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Kinetic-energy share of each field block (4, n_modes)."""
    blk = blade.block_of_dofs()
    out = np.zeros((4, X.shape[1]))
    for i in range(4):
        idx = np.flatnonzero(blk == i)
        Xi = X[idx]
        out[i] = np.einsum("im,ij,jm->m", Xi, M[np.ix_(idx, idx)], Xi)
    out = np.maximum(out, 0.0)
    return out / np.maximum(out.sum(0), 1e-300)


def rotating_modes(blade: ElasticBlade, n_modes: int = 12, control_pitch: float = 0.0,
                   q0=None) -> ModalResult:
    """Natural frequencies about the steady deflection at ``blade.rotor_speed``.

    ``q0``: starting guess of the steady deflection (continuation in rotor speed); None starts
    from the undeformed blade."""
    q, its, K = steady_deflection(blade, control_pitch, q0)
    qb = np.broadcast_to(q, (blade.n_blades, blade.n_dof))
    M = blade.mass_matrix(qb, control_pitch)[0]
    asym = float(np.max(np.abs(K - K.T)) / np.max(np.abs(K)))
    Ks = 0.5 * (K + K.T)
    Ms = 0.5 * (M + M.T)
    n = min(n_modes, blade.n_dof)
    lam, X = scipy.linalg.eigh(Ks, Ms, subset_by_index=[0, n - 1])
    omega = np.sqrt(np.abs(lam)) * np.sign(lam)
    frac = _energy_fractions(blade, Ms, X)
    counts = {t: 0 for t in TYPE_NAMES}
    modes = []
    for k in range(n):
        t = TYPE_NAMES[int(np.argmax(frac[:, k]))]
        counts[t] += 1
        w = float(omega[k])
        modes.append(Mode(order_overall=k + 1, type=t, order=counts[t], frequency_hz=w / (2 * np.pi),
                          per_rev=(w / blade.rotor_speed) if blade.rotor_speed > 0 else None,
                          energy_fractions={TYPE_NAMES[i]: float(frac[i, k]) for i in range(4)},
                          shape=X[:, k]))
    return ModalResult(omega=blade.rotor_speed, modes=modes, steady_q=q, newton_iterations=its, asymmetry=asym)


def modes_of_definition(definition: BladeDefinition, rotor_speed: float, n_modes: int = 12,
                        control_pitch: float = 0.0) -> ModalResult:
    return rotating_modes(ElasticBlade(definition, rotor_speed), n_modes, control_pitch)


@dataclass
class FanPlot:
    rotor_speeds: np.ndarray          # (S,) rad/s
    frequencies_hz: np.ndarray        # (S, n) tracked modes
    labels: list                      # label of each tracked mode at the last speed, e.g. "flap 2"


def fan_plot_sweep(definition: BladeDefinition, rotor_speeds, n_modes: int = 10,
                   control_pitch: float = 0.0) -> FanPlot:
    """Frequencies against rotor speed with MAC tracking (mass-weighted) between speeds."""
    speeds = np.asarray(rotor_speeds, dtype=float)
    blade = ElasticBlade(definition, float(speeds[0]))
    freqs = np.zeros((speeds.size, n_modes))
    prev_X = None
    order = np.arange(n_modes)
    q0 = None
    labels = []
    prev_speed = 0.0
    for s, om in enumerate(speeds):
        blade.rotor_speed = float(om)
        # predictor: the steady deflection scales with Omega^2 to first order
        guess = None if (q0 is None or prev_speed == 0.0) else q0 * (om / prev_speed) ** 2
        res = rotating_modes(blade, n_modes + 2, control_pitch, guess)
        q0, prev_speed = res.steady_q, float(om)
        M = blade.mass_matrix(np.broadcast_to(q0, (1, blade.n_dof)) if blade.n_blades == 1 else
                              np.broadcast_to(q0, (blade.n_blades, blade.n_dof)), control_pitch)[0]
        X = np.stack([m.shape for m in res.modes], 1)
        f = np.array([m.frequency_hz for m in res.modes])
        if prev_X is None:
            order = np.arange(n_modes)
        else:
            mac = (prev_X.T @ M @ X) ** 2 / np.outer(np.einsum("im,ij,jm->m", prev_X, M, prev_X),
                                                    np.einsum("im,ij,jm->m", X, M, X))
            _, order = linear_sum_assignment(-mac)
        freqs[s] = f[order]
        prev_X = X[:, order]
        labels = [f"{res.modes[i].type} {res.modes[i].order}" for i in order]
    return FanPlot(rotor_speeds=speeds, frequencies_hz=freqs, labels=labels)


def draw_fan_plot(fan: FanPlot, path, nominal_speed: float, max_per_rev: int = 8) -> None:
    """Frequency (Hz) against rotor speed (% of nominal) with the 1/rev .. max_per_rev lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pct = 100.0 * fan.rotor_speeds / nominal_speed
    fig, ax = plt.subplots(figsize=(7, 6))
    for k in range(1, max_per_rev + 1):
        ax.plot(pct, k * fan.rotor_speeds / (2 * np.pi), color="0.75", lw=0.8, ls="--")
        ax.annotate(f"{k}/rev", (pct[-1], k * fan.rotor_speeds[-1] / (2 * np.pi)), fontsize=7, color="0.4")
    colours = {"flap": "C0", "lag": "C1", "torsion": "C2", "axial": "C3"}
    dashes = ["-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (3, 1, 1, 1, 1, 1))]
    for j, lab in enumerate(fan.labels):
        kind, order = lab.split()
        ax.plot(pct, fan.frequencies_hz[:, j], color=colours.get(kind, "k"), lw=1.6,
                ls=dashes[(int(order) - 1) % len(dashes)], label=lab)
    ax.axvline(100.0, color="0.5", lw=0.6)
    ax.set_xlabel("rotor speed, % of nominal")
    ax.set_ylabel("frequency, Hz")
    ax.set_ylim(0, 1.05 * float(np.max(fan.frequencies_hz)))
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Blade fan plot")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
