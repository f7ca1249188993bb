"""Blade section loads (internal force and moment resultants) at chosen radii.

The implicit structural operator (Li & Chen 2010, Eqs. 4-14; ``structural_operator.section_loads``)
gives, at any point of the elastic axis, the section force ``F = (T, V_y, V_z)`` and moment
``M = (M_x, M_y, M_z)`` about the elastic axis in the deformed triad e_d (x along the deformed
axis, y chordwise towards the leading edge, z normal, up), from the exact strains of the
displacement field. This module evaluates that chain at a few radii (the "curvature" or
"deflection" method of a comprehensive analysis, here with every kinematic nonlinearity kept),
with the element shape functions of ``beam_element`` at those radii, and reports

- flap bending moment ``-M_y`` (N m): positive when it bends the tip up (upper surface in compression),
- chord bending moment ``M_z`` (N m): positive when it bends the tip towards the leading edge,
- torsion moment ``M_x`` (N m): positive nose up,

which is the sign of the curvature each produces (tested on imposed displacement fields).
"""
from __future__ import annotations

import numpy as np

from . import beam_element as be
from . import structural_operator as so
from .blade import _table_slope


class SectionLoadStations:
    """Section loads of an ``ElasticBlade`` at radii ``r`` (m from the rotation axis)."""

    def __init__(self, blade, r: np.ndarray):
        self.r = np.asarray(r, dtype=float).ravel()
        d = blade.definition
        x0 = self.r - blade.hinge_offset
        mesh = blade.mesh
        self._element, xi = mesh.locate(x0)
        N0, N1, N2 = be.shape_functions(xi, mesh.lengths[self._element])            # (S, 4, 15)
        self._Bk = np.stack([N1[:, 0], N1[:, 1], N1[:, 2], N0[:, 3]], 1)             # (S, 4, 15)
        self._Bkx = np.stack([N2[:, 0], N2[:, 1], N2[:, 2], N1[:, 3]], 1)
        props = d.properties
        self._fibres = so.section_fibres(props("EA_N", self.r), props("EI_flap_Nm2", self.r),
                                         props("EI_lag_Nm2", self.r), props("GJ_Nm2", self.r))
        self._twist = np.radians(props("twist_deg", self.r))
        # the same piecewise-linear twist rate as the blade's Gauss points
        self._twist_rate = np.radians(_table_slope(props.r, props.columns["twist_deg"], self.r))
        self._blade = blade

    def resultants(self, q: np.ndarray, control_pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Section force and moment (B, S, 3) in the deformed triad for q (B, n_dof) and the
        commanded root pitch (B,) rad."""
        qe = self._blade._elements(np.asarray(q, dtype=float))[:, self._element]     # (B, S, 15)
        kin = np.einsum("skl,bsl->bsk", self._Bk, qe)
        kin_x = np.einsum("skl,bsl->bsk", self._Bkx, qe)
        kin[..., 0] += 1.0
        kin[..., 3] += np.asarray(control_pitch, dtype=float)[:, None] + self._twist[None, :]
        tau0 = np.broadcast_to(self._twist_rate, kin.shape[:-1])
        kin_x[..., 3] += tau0
        _, _, force, moment, _, _ = so.section_loads(kin, kin_x, self._fibres, tau0)
        return force, moment

    def moments(self, q: np.ndarray, control_pitch: np.ndarray) -> np.ndarray:
        """(B, S, 3): flap bending, chord bending and torsion moments (module docstring signs)."""
        _, m = self.resultants(q, control_pitch)
        return np.stack([-m[..., 1], m[..., 2], m[..., 0]], -1)
