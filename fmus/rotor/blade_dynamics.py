"""Time integration of the elastic blades: Newmark average acceleration with modified Newton.

Solves the blade equations of motion of Li & Chen 2010 (Eq. 2, in the form M(q) q_ddot = f(q, q_dot, t),
``fmus/rotor/blade.py``) over one sub-step, for B blades at once, in one of three bases:

- ``physical``: every free dof of the finite-element model;
- ``modal``: q = q_s + Phi eta with the lowest ``n_modes`` rotating modes Phi about the steady
  deflection q_s (mass-normalised); the nonlinear loads are still evaluated on the elements at
  the full q (f projected with Phi^T), only the motion is restricted to the modal subspace;
- ``rigid``: the blades keep their undeformed shape (q = 0), for rigid-blade reference runs.

Scheme (Newmark 1959) with gamma = 0.6, beta = (gamma + 1/2)^2 / 4 = 0.3025: unconditionally
stable, with numerical damping of the high-frequency content (the stiff axial dofs, which
average acceleration, gamma = 1/2, would leave ringing undamped in the in-plane hub loads) and a
numerical damping ratio of only about (gamma - 1/2) omega h / 2 (0.2 % of critical at 1/rev, 1 %
at 5/rev with 2 deg steps) on the modes of interest. With the predictor
``x* = x_n + h v_n + h^2 (1/2 - beta) a_n``, ``v* = v_n + h (1 - gamma) a_n`` the unknown is
a_{n+1}; the residual ``R(a) = M_r a - Phi^T f(q_s + Phi x, Phi v, t_{n+1})`` is driven to zero by
modified Newton iterations with the iteration matrix ``J = M_r + gamma h C_r + beta h^2 K_r``
(tangents at the steady deflection, inverted once; a blade whose iterations have not converged
after 8 gets its own J refreshed from the tangent at its current iterate, which it keeps for the
following steps). The mass matrix is taken at
the steady deflection (``M_r`` constant): the acceleration-dependent terms of Eq. (23) vary with
the deflection only at second order for the deflections of a trimmed rotor; everything else
(structural operator, inertial loads with hub motion, centrifugal and Coriolis terms, airloads)
is evaluated at the current state in every iteration.

Convergence of the iterations, per blade (the blades are independent within a sub-step: the hub
motion and the airloads are given): the blade's last displacement correction ``beta h^2 |da|``
below ``tolerance * (1e-3 + max|x|)``, with ``max|x|`` its largest generalised coordinate of the
step (in the modal basis of the UH-60A rotor, the first lag mode's coordinate: the aerodynamic
lag-back from the vacuum deflection). A blade that has converged stops iterating (the compiled
path then skips its force evaluations). The default, 1e-7, is set by the periodicity a trim asks for, not by
the accuracy of one step: the number of iterations is a discrete function of the state, so the
iteration error left at convergence (about the tolerance times ``max|x|``, in every coordinate)
changes in jumps from one revolution to the next, and the one-revolution map of the rotor is
discontinuous at that level. With 1e-5 those jumps (about 1 % of the torsion and higher flap
coordinates per step, which are 1 % of the lag coordinate) kept the elastic C8534 rotor at mu = 0.37
non-periodic: the tip first-harmonic flap changed by 0.1-1 mm per revolution indefinitely (the
trim's periodicity 1e-2 to 8e-2 after 30 revolutions), and the kicks toggled the Leishman-Beddoes
vortex flags at the advancing tip and the reverse-flow edge from one revolution to the next (a
symptom: with the vortex switched off the floor was the same). With 1e-7 the flags stop toggling
and the periodicity decays with the lag mode to below 1e-5 (1e-8 and 1e-9 give the same), for
about 30 % more force evaluations per step than 1e-5 (3.8 against 2.9, measured when all blades
iterated until the slowest one converged; per-blade convergence needs 3.1 per blade).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg

from ..common.component import StepError

BASES = ("modal", "physical", "rigid")


@dataclass
class BladeState:
    x: np.ndarray   # (B, n) generalised displacements in the basis
    v: np.ndarray   # (B, n) velocities
    a: np.ndarray   # (B, n) accelerations

    def copy(self) -> "BladeState":
        return BladeState(self.x.copy(), self.v.copy(), self.a.copy())


class BladeIntegrator:
    """Newmark integration of ``M q_ddot = f`` in a physical, modal or rigid basis."""

    def __init__(self, q_steady: np.ndarray, mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray,
                 basis: str = "modal", n_modes: int = 8, beta: float = 0.3025, gamma: float = 0.6,
                 tolerance: float = 1e-7, max_iterations: int = 16, axial_dofs=None):
        if basis not in BASES:
            raise ValueError(f"basis = {basis!r}: must be one of {', '.join(BASES)}")
        n_dof = q_steady.size
        self.basis = basis
        self.q_steady = np.asarray(q_steady, dtype=float)
        self.beta, self.gamma = beta, gamma
        self.tolerance, self.max_iterations = tolerance, max_iterations
        Ms = 0.5 * (mass + mass.T)
        if basis == "physical":
            self.phi = np.eye(n_dof)
        elif basis == "modal":
            if not 1 <= n_modes <= n_dof:
                raise ValueError(f"n_modes = {n_modes!r}: must be in 1..{n_dof}")
            Ks = 0.5 * (stiffness + stiffness.T)
            shift = 1e-10 * np.max(np.abs(np.diag(Ks)))   # a zero-frequency rigid lag mode stays solvable
            _, vecs = scipy.linalg.eigh(Ks + shift * Ms, Ms, subset_by_index=[0, n_modes - 1])
            axial = np.asarray([] if axial_dofs is None else axial_dofs, dtype=int)
            if axial.size:
                # The axial dofs stay physical: a blade that flaps or lags must shorten along its
                # axis (the geometrically exact operator has no ordering scheme that would do it
                # for it), and the axial modes that would carry that foreshortening lie far above
                # the bending modes kept. Frozen axial dofs would stretch the blade instead.
                vecs = vecs.copy()
                vecs[axial] = 0.0
                vecs = np.concatenate([vecs, np.eye(n_dof)[:, axial]], axis=1)
            self.phi = vecs
        else:
            self.phi = np.zeros((n_dof, 0))
            self.q_steady = np.zeros(n_dof)
        self.mass_r = self.phi.T @ Ms @ self.phi
        self.stiffness_r = self.phi.T @ stiffness @ self.phi
        self.damping_r = self.phi.T @ damping @ self.phi
        self._factor_h = None
        # the basis as the compiled iterations take it: Phi, Phi^T, q_s, M_r^T (C-contiguous)
        self._basis_arrays = tuple(np.ascontiguousarray(a) for a in (self.phi, self.phi.T, self.q_steady,
                                                                     self.mass_r.T))
        self.tangent_refreshes = 0
        # steps accepted after max_iterations with a correction above tolerance (below 1e-4 of the scale):
        # each one leaves an error that a periodic trim sees, so they are counted
        self.loose_steps = 0
        # force evaluations of one blade (summed over the blades) and sub-steps since the start (benchmarks)
        self.blade_force_evaluations = 0
        self.steps = 0

    @property
    def n(self) -> int:
        return self.phi.shape[1]

    def displacements(self, s: BladeState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Physical (q, q_dot, q_ddot), each (B, n_dof)."""
        return (self.q_steady[None, :] + s.x @ self.phi.T, s.v @ self.phi.T, s.a @ self.phi.T)

    def initial_state(self, n_blades: int, force: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> BladeState:
        """At rest in the basis, with the consistent initial acceleration M_r a = Phi^T f."""
        x = np.zeros((n_blades, self.n))
        s = BladeState(x, x.copy(), x.copy())
        if self.n:
            q, qd, _ = self.displacements(s)
            s.a = np.linalg.solve(self.mass_r, (force(q, qd) @ self.phi).T).T
        return s

    def _inverse(self, h: float) -> np.ndarray:
        # the iteration matrix is small (modes) or moderate (physical dofs) and constant for a
        # given h: its inverse turns every Newton correction into one matrix product
        if self._factor_h is None or self._factor_h[0] != h:
            J = self.mass_r + self.gamma * h * self.damping_r + self.beta * h * h * self.stiffness_r
            self._factor_h = (h, np.linalg.inv(J).T)
        return self._factor_h[1]

    def step(self, s: BladeState, h: float, force: Callable[[np.ndarray, np.ndarray], np.ndarray],
             tangent: Callable[..., tuple[np.ndarray, np.ndarray]] | None = None,
             ) -> tuple[BladeState, int]:
        """Advance one sub-step h; ``force(q, q_dot)`` is f at the end of the step (B, n_dof).
        ``tangent(q, q_dot, blades)`` -> (K, C) of the listed blades, each (len(blades), n_dof, n_dof),
        refreshes the iteration matrix of a blade whose modified Newton iterations converge slowly
        (its deflection has moved far from the state of its last tangent). The blades are independent
        within a sub-step (the hub motion is given): each iterates until its own correction is below
        the tolerance. A ``force`` with a ``newton`` method (``blade_kernel.BladeLoads``) runs the
        iterations in compiled calls, the same arithmetic. Returns the new state and the largest
        number of force evaluations of a blade."""
        if self.n == 0:
            return s, 0
        b, g = self.beta, self.gamma
        nb = s.a.shape[0]
        x_pred = s.x + h * s.v + h * h * (0.5 - b) * s.a
        v_pred = s.v + h * (1.0 - g) * s.a
        a = s.a.copy()
        j_inv_t = self._inverse(h)
        iterations = np.zeros(nb, dtype=np.int64)
        change, x_max = np.zeros(nb), np.zeros(nb)
        converged = np.zeros(nb, dtype=bool)
        q, qd = np.empty((nb, self.q_steady.size)), np.empty((nb, self.q_steady.size))
        out = (iterations, change, x_max, converged, q, qd)
        fused = getattr(force, "newton", None)
        active = np.ones(nb, dtype=bool)
        stops = [self._REFRESH_AFTER, self.max_iterations] if tangent is not None else [self.max_iterations]
        first = 1
        for k, last in enumerate(stops):
            if fused is not None:
                finite = fused(x_pred, v_pred, a, active, b, g, h, self._basis_arrays, j_inv_t, self.tolerance,
                               first, last, out)
            else:
                finite = self._iterations(force, x_pred, v_pred, a, active, h, j_inv_t, first, last, out)
            if not finite:
                raise StepError("blade integration diverged (non-finite accelerations)")
            active = ~converged
            if not active.any() or k == len(stops) - 1:
                break
            j_inv_t = self._refresh(h, tangent, q, qd, np.flatnonzero(active))
            first = last + 1
        if active.any():
            scale = 1e-3 + x_max[active]
            if np.any(change[active] > 1e-4 * scale):
                worst = float(np.max(change[active]))
                raise StepError(f"blade integration did not converge in {self.max_iterations} iterations "
                                f"(last displacement correction {worst:.3e}); reduce the step")
            self.loose_steps += 1
        self.blade_force_evaluations += int(iterations.sum())
        self.steps += 1
        return BladeState(x_pred + b * h * h * a, v_pred + g * h * a, a), int(iterations.max())

    # the iterations after which a slow convergence refreshes the tangent (a tangent costs ~50 force calls)
    _REFRESH_AFTER = 8

    def _iterations(self, force, x_pred, v_pred, a, active, h, j_inv_t, first, last, out) -> bool:
        """Reference iterations first..last of the ``active`` blades (numpy; ``force`` evaluates all
        blades, only the active ones are updated); ``a`` and the per-blade arrays of ``out``
        (iterations, change, x_max, converged, q, q_dot) in place. False if they diverged."""
        iterations, change, x_max, converged, q_out, qd_out = out
        b, g = self.beta, self.gamma
        act = active.copy()
        converged[act] = False
        for it in range(first, last + 1):
            if not act.any():
                break
            x = x_pred + b * h * h * a
            v = v_pred + g * h * a
            q = self.q_steady[None, :] + x @ self.phi.T
            qd = v @ self.phi.T
            with np.errstate(over="ignore", invalid="ignore"):   # divergence is reported below
                residual = a @ self.mass_r.T - force(q, qd) @ self.phi
            da = -(residual @ j_inv_t if j_inv_t.ndim == 2 else np.einsum("bi,bij->bj", residual, j_inv_t))
            a[act] += da[act]
            if not np.all(np.isfinite(a)):
                return False
            # a blade has converged when its correction moves its displacements by a negligible amount
            ch = b * h * h * np.max(np.abs(da), axis=1)
            xm = np.max(np.abs(x), axis=1)
            iterations[act], change[act], x_max[act] = it, ch[act], xm[act]
            q_out[act], qd_out[act] = q[act], qd[act]
            done = act & (ch <= self.tolerance * (1e-3 + xm))
            converged[done] = True
            act &= ~done
        return True

    def _refresh(self, h: float, tangent, q: np.ndarray, qd: np.ndarray, blades: np.ndarray) -> np.ndarray:
        """Iteration matrices of the listed blades from their tangents at the current iterate (the
        other blades keep theirs)."""
        K, C = tangent(q, qd, blades)
        # projections as two matrix products (a three-operand einsum loops over all four indices at once)
        Kr = self.phi.T @ K @ self.phi
        Cr = self.phi.T @ C @ self.phi
        J = self.mass_r[None] + self.gamma * h * Cr + self.beta * h * h * Kr
        inv_t = self._factor_h[1]
        if inv_t.ndim == 2:
            inv_t = np.broadcast_to(inv_t, (q.shape[0],) + inv_t.shape)
        inv_t = inv_t.copy()
        inv_t[blades] = np.swapaxes(np.linalg.inv(J), -1, -2)
        self._factor_h = (h, inv_t)
        self.tangent_refreshes += len(blades)
        return inv_t

    # --- state copies (the rotor's declared state, fmus/common/state_format.py) -------------------
    # The basis (q_steady, phi, reduced matrices) is fixed at construction; what a step changes is the
    # iteration matrix inverse (shared, or per blade after a tangent refresh, with its step h) and the
    # counters. The per-blade slot holds the shared inverse in blade 0 when there is no refresh.
    FACTOR_NONE, FACTOR_SHARED, FACTOR_PER_BLADE = 0, 1, 2

    @staticmethod
    def basis_size(basis: str, n_dof: int, n_modes: int, n_axial: int) -> int:
        """Number of generalised coordinates of a basis (as the constructor builds it)."""
        return {"physical": n_dof, "modal": n_modes + n_axial, "rigid": 0}[basis]

    @staticmethod
    def state_fields(n_blades: int, n: int) -> dict[str, tuple[tuple[int, ...], str]]:
        """Name -> (shape, kind) of ``get_state``."""
        return {"factor_h": ((), "float64"), "factor_kind": ((), "int64"),
                "factor_inverse_t": ((n_blades, n, n), "float64"),
                "tangent_refreshes": ((), "int64"), "loose_steps": ((), "int64")}

    def get_state(self, n_blades: int) -> dict[str, np.ndarray]:
        stack = np.zeros((n_blades, self.n, self.n))
        if self._factor_h is None:
            h, kind = np.nan, self.FACTOR_NONE
        else:
            h, inverse = self._factor_h
            kind = self.FACTOR_SHARED if inverse.ndim == 2 else self.FACTOR_PER_BLADE
            if kind == self.FACTOR_SHARED:
                stack[0] = inverse
            else:
                stack[...] = inverse
        return {"factor_h": np.array(float(h)), "factor_kind": np.array(kind, dtype=np.int64),
                "factor_inverse_t": stack, "tangent_refreshes": np.array(self.tangent_refreshes, dtype=np.int64),
                "loose_steps": np.array(self.loose_steps, dtype=np.int64)}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        kind = int(state["factor_kind"])
        stack = np.asarray(state["factor_inverse_t"], dtype=float)
        if kind not in (self.FACTOR_NONE, self.FACTOR_SHARED, self.FACTOR_PER_BLADE) or stack.shape[1:] != (self.n, self.n):
            raise ValueError(f"BladeIntegrator.set_state: factor kind {kind} (0, 1 or 2) with inverse of shape "
                             f"{stack.shape} (expected (B, {self.n}, {self.n}))")
        if kind == self.FACTOR_NONE:
            self._factor_h = None
        else:
            # the same memory layout as _inverse/_refresh build (the transpose of a C-ordered inverse), so
            # that the products of a restored run take the same BLAS path and round the same way
            inverse = stack[0] if kind == self.FACTOR_SHARED else stack
            self._factor_h = (float(state["factor_h"]),
                              np.swapaxes(np.ascontiguousarray(np.swapaxes(inverse, -1, -2)), -1, -2))
        self.tangent_refreshes = int(state["tangent_refreshes"])
        self.loose_steps = int(state["loose_steps"])
