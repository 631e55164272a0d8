"""Derivatives of the Green coordinates in 40-digit arithmetic: central differences of
the closed form evaluated with mpmath (the reference where double precision is delicate).

At 40 digits a step of 1e-12 (first derivatives) or 1e-10 (second) leaves truncation and
rounding errors far below double precision, so the rounded results are exact to the last
digit or two of a float64.
"""
from __future__ import annotations

import mpmath
import numpy as np

from ..green.exact import DIGITS, terms_mp

STEP_GRADIENT, STEP_HESSIAN = mpmath.mpf("1e-12"), mpmath.mpf("1e-10")


def _cage_values(p, V, F):
    """(phi (m mpf), psi (t mpf), omega (t mpf)) of the whole cage at p."""
    phi, psi, omega = [mpmath.mpf(0)] * len(V), [], []
    for tri in F:
        t_phi, t_psi, t_omega = terms_mp(p, [V[i] for i in tri])
        for i, x in zip(tri, t_phi):
            phi[i] += x
        psi.append(t_psi)
        omega.append(t_omega)
    return phi, psi, omega


def _shifted(p, steps):
    return [c + s for c, s in zip(p, steps)]


def derivatives_exact(eta, V, F):
    """Gradients and Hessians of the Green coordinates of one point, in 40 digits, rounded.

    Parameters
    ----------
    eta : (3,) float64
    V : (m, 3), F : (t, 3)

    Returns
    -------
    dict of float64 arrays: ``grad_phi`` (m, 3), ``grad_psi`` (t, 3), ``grad_omega`` (t, 3)
    (of each face's solid angle / 4 pi), ``hess_phi`` (m, 3, 3), ``hess_psi`` (t, 3, 3).
    """
    with mpmath.workdps(DIGITS):
        p = [mpmath.mpf(float(c)) for c in eta]
        Vmp = [[mpmath.mpf(float(c)) for c in v] for v in V]
        F = [list(map(int, f)) for f in F]

        def values(steps):
            phi, psi, omega = _cage_values(_shifted(p, steps), Vmp, F)
            return phi + psi + omega

        def unit(a, h):
            return [h if b == a else mpmath.mpf(0) for b in range(3)]

        centre = values([0, 0, 0])
        h = STEP_GRADIENT
        grad = [[(x - y) / (2 * h) for x, y in zip(values(unit(a, h)), values(unit(a, -h)))] for a in range(3)]
        h = STEP_HESSIAN
        plus = [values(unit(a, h)) for a in range(3)]
        minus = [values(unit(a, -h)) for a in range(3)]
        hess = [[None] * 3 for _ in range(3)]
        for a in range(3):
            hess[a][a] = [(x - 2 * c + y) / h ** 2 for x, c, y in zip(plus[a], centre, minus[a])]
            for b in range(a + 1, 3):
                pp = values([h if c in (a, b) else 0 for c in range(3)])
                mm = values([-h if c in (a, b) else 0 for c in range(3)])
                pm = values([h if c == a else (-h if c == b else 0) for c in range(3)])
                mp = values([-h if c == a else (h if c == b else 0) for c in range(3)])
                hess[a][b] = hess[b][a] = [(w - x - y + z) / (4 * h ** 2) for w, x, y, z in zip(pp, pm, mp, mm)]
        G = np.array([[float(x) for x in row] for row in grad]).T            # (m + 2t, 3)
        H = np.array([[[float(x) for x in hess[a][b]] for b in range(3)] for a in range(3)])
        H = H.transpose(2, 0, 1)                                            # (m + 2t, 3, 3)
    m, t = len(V), len(F)
    return {"grad_phi": G[:m], "grad_psi": G[m:m + t], "grad_omega": G[m + t:],
            "hess_phi": H[:m], "hess_psi": H[m:m + t]}
