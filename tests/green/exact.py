"""The closed form of one triangle's Green coordinates evaluated in 40-digit arithmetic
(mpmath), as written in the paper, with no care for cancellation: the reference answer
where double precision is delicate (close to an edge, a corner or the triangle's plane).

The input corners are taken as exact binary numbers, so the result is the exact value of
the coordinates at the given floating-point point, rounded to double at the end.
"""
from __future__ import annotations

import mpmath
import numpy as np

DIGITS = 40


def _vec(x):
    return [mpmath.mpf(float(c)) for c in x]


def _sub(a, b):
    return [x - y for x, y in zip(a, b)]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _norm(a):
    return mpmath.sqrt(_dot(a, a))


def triangle_terms_exact(eta, corners):
    """(phi (3,), psi) of the triangle ``corners`` (3, 3) seen from ``eta`` (3,)."""
    with mpmath.workdps(DIGITS):
        return _terms(eta, corners)


def _terms(eta, corners):
    phi, psi, _ = terms_mp(_vec(eta), [_vec(c) for c in corners])
    return np.array([float(x) for x in phi]), float(psi)


def terms_mp(p, v):
    """(phi (3 mpf), psi, omega) of the triangle v (three mp vectors) seen from p (an mp
    vector), at the current precision: omega is the solid angle / 4 pi."""
    e = [_sub(vk, p) for vk in v]
    r = [_norm(ek) for ek in e]
    n2 = _cross(_sub(v[1], v[0]), _sub(v[2], v[0]))
    twice_area = _norm(n2)
    N = [c / twice_area for c in n2]
    det = _dot(e[0], _cross(e[1], e[2]))
    den = r[0] * r[1] * r[2] + _dot(e[0], e[1]) * r[2] + _dot(e[0], e[2]) * r[1] + _dot(e[1], e[2]) * r[0]
    omega = 2 * mpmath.atan2(det, den) / (4 * mpmath.pi)
    Q = [-omega * c for c in N]
    psi = -omega * _dot(e[0], N)
    J = []
    for k in range(3):
        a, b = (k + 1) % 3, (k + 2) % 3
        d = _sub(v[a], v[b])
        length = _norm(d)
        R = r[a] + r[b]
        C = mpmath.log((R + length) / (R - length)) / (4 * mpmath.pi * length)
        Q = [x + C * y for x, y in zip(Q, _cross(N, d))]
        J.append(_cross(e[b], e[a]))
        psi -= C * _dot(J[k], N)
    return [_dot(Q, Jk) / twice_area for Jk in J], psi, omega


def green_exact(eta, V, F):
    """Green coordinates of one point (3,) for the cage (V, F) in 40 digits, rounded:
    (phi (m,), psi (t,))."""
    phi, psi = np.zeros(len(V)), np.zeros(len(F))
    for j, tri in enumerate(F):
        p, psi[j] = triangle_terms_exact(eta, V[tri])
        np.add.at(phi, tri, p)
    return phi, psi
