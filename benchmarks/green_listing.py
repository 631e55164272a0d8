"""The lecture's C++ listing of Green coordinates, ported line by line to Python.

``computeCoordinates`` of the slides: one query point at a time, a loop over the cage
triangles, scalar arithmetic with the ``math`` module, the face normals given by the
caller. It is kept here only as a contrast, for ``benchmarks/bench_green.py``: it shows
what a straightforward per-point loop costs in Python, and how the listing differs from
the course's reference (``solutions/green.py``).

The listing's structure and its known bugs are kept, each marked ``LISTING BUG``; the one
line that would not compile (the area) is fixed, since it has to run.
"""
from __future__ import annotations

import math

import numpy as np

from lecture_listing import _cross, _dot, _norm, _sub   # the same 3-vector helpers

__all__ = ["listing_green", "listing_point"]


def _scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def signed_solid_angle(a, b, c):
    """``__signed_solid_angle`` of the listing, for unit vectors a, b, c."""
    det = _dot(a, _cross(b, c))
    # LISTING BUG: a fixed threshold on det, and M_2_PI is 2/pi (0.64), not 2 pi: a point in
    # a triangle's plane outside it gets 2/pi instead of 0. (The reference: atan2(det, div)
    # with no special case.)
    if abs(det) < 0.0000000001:
        return 2.0 / math.pi
    al, bl, cl = _norm(a), _norm(b), _norm(c)
    div = al * bl * cl + _dot(a, b) * cl + _dot(a, c) * bl + _dot(b, c) * al
    at = math.atan2(abs(det), div)
    if at < 0:
        at += math.pi
    omega = 2.0 * at
    return omega if det > 0.0 else -omega


def listing_point(eta, cage_triangles, cage_vertices, cage_normals):
    """(phi list of m floats, psi list of t floats) of one point ``eta`` (3 floats)."""
    phi = [0.0] * len(cage_vertices)
    psi = [0.0] * len(cage_triangles)
    for t, tri in enumerate(cage_triangles):
        Nt = cage_normals[t]
        e = [_sub(cage_vertices[tri[v]], eta) for v in range(3)]
        e_norm = [_norm(e[v]) for v in range(3)]
        e_normalized = [_scale(e[v], 1.0 / e_norm[v]) for v in range(3)]
        solid = signed_solid_angle(e_normalized[0], e_normalized[1], e_normalized[2]) / (4.0 * math.pi)
        signed_volume = _dot(_cross(e[0], e[1]), e[2]) / 6.0
        # LISTING BUG (fixed here, it would not compile): the slide applies .norm() to the
        # vertex cage_vertices[tri[0]] inside the cross product instead of to the product.
        At = _norm(_cross(_sub(cage_vertices[tri[1]], cage_vertices[tri[0]]),
                          _sub(cage_vertices[tri[2]], cage_vertices[tri[0]]))) / 2.0
        R = [e_norm[(v + 1) % 3] + e_norm[(v + 2) % 3] for v in range(3)]
        d = [_sub(cage_vertices[tri[(v + 1) % 3]], cage_vertices[tri[(v + 2) % 3]]) for v in range(3)]
        d_norm = [_norm(d[v]) for v in range(3)]
        # LISTING BUG: R - |d| cancels near an edge (4 digits lost at 1e-7 of the size, a
        # division by zero at 1e-10); the reference rewrites the quotient (edge_logs).
        C = [math.log((R[v] + d_norm[v]) / (R[v] - d_norm[v])) / (4.0 * math.pi * d_norm[v]) for v in range(3)]
        Pt = _scale(Nt, -solid)
        for v in range(3):
            Pt = tuple(p + q for p, q in zip(Pt, _cross(Nt, _scale(d[v], C[v]))))
        J = [_cross(e[(v + 2) % 3], e[(v + 1) % 3]) for v in range(3)]
        psi[t] = -3.0 * solid * signed_volume / At
        for v in range(3):
            psi[t] -= C[v] * _dot(J[v], Nt)
        for v in range(3):
            phi[tri[v]] += _dot(Pt, J[v]) / (2.0 * At)
    return phi, psi


def listing_green(P, V, F):
    """The listing for many points: P (n, 3), V (m, 3), F (t, 3) -> (phi (n, m), psi (n, t)).

    No input checks (the listing has none): give it a valid, outward-oriented cage."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F)
    N = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    vertices = [tuple(map(float, v)) for v in V]
    triangles = [tuple(map(int, f)) for f in F]
    normals = [tuple(map(float, n)) for n in N]
    P = np.asarray(P, dtype=np.float64)
    phi, psi = np.empty((len(P), len(V))), np.empty((len(P), len(F)))
    for p in range(len(P)):
        phi[p], psi[p] = listing_point(tuple(map(float, P[p])), triangles, vertices, normals)
    return phi, psi
