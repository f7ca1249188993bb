"""Hyper-dual numbers: exact first and mixed second directional derivatives, vectorised.

A hyper-dual number is ``a + b e1 + c e2 + d e1 e2`` with ``e1**2 = e2**2 = 0`` (Fike & Alonso,
"The development of hyper-dual numbers for exact second-derivative calculations", AIAA
2011-886). Evaluating a smooth function at ``x + e1 p + e2 r + e1 e2 s`` gives

    f(x) + e1 Df[p] + e2 Df[r] + e1 e2 (D2f[p, r] + Df[s])

with no truncation or cancellation error. The blade uses this to obtain, numerically and without
any symbolic expansion (the point of Li & Chen's implicit formulation):

* the deformed triad T_du and its span derivative T_du,x together with their derivatives with
  respect to the kinematic variables (structural operator, Li & Chen 2010 Eqs. 4, A1, 16-17);
* the velocity and the second time derivative of a material point (inertial operator, Li & Chen 2010
  Eqs. 19 and 23: with ``p = r = q_dot`` and ``s = q_ddot`` the e1e2 part is the acceleration).

Each component is a numpy array (real or complex: the arithmetic is complex-analytic, so a
complex-step derivative can be taken through it for the tangent matrices). Only the operations
the blade kinematics needs are provided: + - * /, negation, sqrt, sin, cos.
"""
from __future__ import annotations

import numpy as np


class HyperDual:
    """``a + b e1 + c e2 + d e1 e2`` with array components (broadcasting like numpy)."""

    __slots__ = ("a", "b", "c", "d")
    __array_priority__ = 1000  # so that ndarray * HyperDual calls our __rmul__

    def __init__(self, a, b=0.0, c=0.0, d=0.0):
        self.a, self.b, self.c, self.d = a, b, c, d

    # -- arithmetic ---------------------------------------------------------------------------
    def __add__(self, o):
        if isinstance(o, HyperDual):
            return HyperDual(self.a + o.a, self.b + o.b, self.c + o.c, self.d + o.d)
        return HyperDual(self.a + o, self.b, self.c, self.d)

    __radd__ = __add__

    def __neg__(self):
        return HyperDual(-self.a, -self.b, -self.c, -self.d)

    def __sub__(self, o):
        return self + (-o)

    def __rsub__(self, o):
        return (-self) + o

    def __mul__(self, o):
        if isinstance(o, HyperDual):
            return HyperDual(self.a * o.a,
                             self.a * o.b + self.b * o.a,
                             self.a * o.c + self.c * o.a,
                             self.a * o.d + self.b * o.c + self.c * o.b + self.d * o.a)
        return HyperDual(self.a * o, self.b * o, self.c * o, self.d * o)

    __rmul__ = __mul__

    def reciprocal(self) -> "HyperDual":
        inv = 1.0 / self.a
        return _chain(self, inv, -inv * inv, 2.0 * inv * inv * inv)

    def __truediv__(self, o):
        if isinstance(o, HyperDual):
            return self * o.reciprocal()
        return HyperDual(self.a / o, self.b / o, self.c / o, self.d / o)

    def __rtruediv__(self, o):
        return self.reciprocal() * o


def _chain(x: HyperDual, f0, f1, f2) -> HyperDual:
    """f(x) given f, f', f'' at x.a (the hyper-dual chain rule)."""
    return HyperDual(f0, f1 * x.b, f1 * x.c, f1 * x.d + f2 * x.b * x.c)


def sqrt(x):
    if not isinstance(x, HyperDual):
        return np.sqrt(x)
    s = np.sqrt(x.a)
    return _chain(x, s, 0.5 / s, -0.25 / (s * x.a))


def sin(x):
    if not isinstance(x, HyperDual):
        return np.sin(x)
    s, c = np.sin(x.a), np.cos(x.a)
    return _chain(x, s, c, -s)


def cos(x):
    if not isinstance(x, HyperDual):
        return np.cos(x)
    s, c = np.sin(x.a), np.cos(x.a)
    return _chain(x, c, -s, -c)
