"""The lecture's C++ listing of mean value coordinates, ported line by line to Python.

``computeCoordinatesOriginalCode`` of the slides ("Code from 'Mean Value Coordinates for
Closed Triangular Meshes' Schaeffer Siggraph 2005"): one query point at a time, a loop over
the cage vertices, then a loop over the triangles, scalar arithmetic with the ``math``
module. It is kept here only as a contrast, for ``benchmarks/bench_mvc.py``: it shows what a
straightforward per-point loop costs in Python, and how the listing differs from the
course's reference (``solutions/mvc.py``).

The structure and the known bugs of the listing are kept on purpose; each is marked
``LISTING BUG`` below. Do not use this code for anything but timing.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["listing_mvc", "listing_point"]


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _norm(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _asin(x):
    """C's ``asin``: NaN outside [-1, 1] (Python's ``math.asin`` raises instead)."""
    return math.asin(x) if -1.0 <= x <= 1.0 else math.nan


def listing_point(eta, cage_triangles, cage_vertices):
    """Weights of one point ``eta`` (3 floats) for the cage given as lists of index
    triples and of vertex triples; a list of m floats. (The listing also takes the cage
    normals, which it never uses.)"""
    n_vertices = len(cage_vertices)
    # LISTING BUG: an absolute tolerance, whatever the size of the cage: the same point is
    # "on a vertex" for a cage in millimetres and not for the same cage in metres. The
    # reference uses 1e-12 times the bounding-box diagonal.
    epsilon = 0.00000001

    weights = [0.0] * n_vertices
    sum_weights = 0.0

    d = [0.0] * n_vertices
    u = [None] * n_vertices

    for v in range(n_vertices):
        d[v] = _norm(_sub(eta, cage_vertices[v]))
        if d[v] < epsilon:
            weights[v] = 1.0
            return weights
        e = _sub(cage_vertices[v], eta)
        u[v] = (e[0] / d[v], e[1] / d[v], e[2] / d[v])

    w_weights = [0.0] * n_vertices

    vid = [0, 0, 0]
    l = [0.0] * 3
    theta = [0.0] * 3
    w = [0.0] * 3
    c = [0.0] * 3
    s = [0.0] * 3
    for t in range(len(cage_triangles)):           # the Norm is CCW
        for i in range(3):
            vid[i] = cage_triangles[t][i]
        for i in range(3):
            l[i] = _norm(_sub(u[vid[(i + 1) % 3]], u[vid[(i + 2) % 3]]))
        # LISTING BUG: 2 asin(l / 2) is ill-conditioned when l is close to 2 (an edge seen
        # under nearly 180 degrees, a point close to the edge): it loses half of the digits,
        # and rounding can push l / 2 above 1, where asin is NaN. The reference uses
        # 2 atan2(|a - b|, |a + b|).
        for i in range(3):
            theta[i] = 2.0 * _asin(l[i] / 2.0)
        h = (theta[0] + theta[1] + theta[2]) / 2.0
        # LISTING BUG: pi - h shrinks like the square of the distance to the triangle, so with
        # an absolute epsilon of 1e-8 points up to a few 1e-5 away from a face take this
        # branch and get the face's barycentric coordinates (1e-5 above the top of the
        # 2 x 2 x 2 box the weights are off by 0.06). The reference also requires
        # |det| <= 1e-15 and pi - h < 1e-12.
        if math.pi - h < epsilon:
            # eta is on the triangle t, use 2d barycentric coordinates:
            # LISTING BUG: the chord lengths l (between unit vectors) stand where the
            # distances d belong: sin(theta_i) d_{i-1} d_{i+1} is twice the area of the
            # sub-triangle opposite corner i. At 0.6 a + 0.3 b + 0.1 c of the triangle
            # a = (0, 0, 0), b = (1, 0, 0), c = (0, 1, 0) this gives (0.359, 0.483, 0.157)
            # instead of (0.6, 0.3, 0.1).
            for i in range(3):
                w[i] = math.sin(theta[i]) * l[(i + 2) % 3] * l[(i + 1) % 3]

            sum_weights = w[0] + w[1] + w[2]

            w_weights.clear()
            weights[vid[0]] = w[0] / sum_weights
            weights[vid[1]] = w[1] / sum_weights
            weights[vid[2]] = w[2] / sum_weights
            return weights

        # LISTING BUG: c = 2 sin h sin(h - theta) / (...) - 1 cancels where c is close to
        # -1 or 1: near the triangle's plane (half of the digits lost) and for triangles
        # seen under small angles, far from the cage (the reference uses the great-circle
        # normals, and a quadrature far away).
        try:
            for i in range(3):
                c[i] = (2.0 * math.sin(h) * math.sin(h - theta[i])) / (
                    math.sin(theta[(i + 1) % 3]) * math.sin(theta[(i + 2) % 3])) - 1.0
        except ZeroDivisionError:
            # C++ divides by zero here (an edge seen under the angle 0: the point is on the
            # line of an edge, outside it), gets an infinite c and s = 0, and skips the
            # triangle below; Python raises, so skip it here.
            continue

        sign_basis_u0u1u2 = 1.0
        if _dot(_cross(u[vid[0]], u[vid[1]]), u[vid[2]]) < 0.0:
            sign_basis_u0u1u2 = -1.0
        for i in range(3):
            s[i] = sign_basis_u0u1u2 * math.sqrt(max(0.0, 1.0 - c[i] * c[i]))
        # eta is on the same plane, outside t -> ignore triangle t:
        # LISTING BUG: an absolute threshold on a sine that comes from the cancelling c
        # above: near a face's plane, outside the face, triangles that still count are
        # dropped or computed with half of the digits (errors of 1e-9 at 1e-8 from the
        # plane of the box's top, outside it). The reference tests the determinant
        # det[u0, u1, u2] against 1e-15 and gets s from the law of sines.
        if abs(s[0]) < epsilon or abs(s[1]) < epsilon or abs(s[2]) < epsilon:
            continue
        for i in range(3):
            w[i] = (theta[i] - c[(i + 1) % 3] * theta[(i + 2) % 3] - c[(i + 2) % 3] * theta[(i + 1) % 3]) / (
                2.0 * d[vid[i]] * math.sin(theta[(i + 1) % 3]) * s[(i + 2) % 3])

        sum_weights += w[0] + w[1] + w[2]
        w_weights[vid[0]] += w[0]
        w_weights[vid[1]] += w[1]
        w_weights[vid[2]] += w[2]

    for v in range(n_vertices):
        weights[v] = w_weights[v] / sum_weights

    return weights


def listing_mvc(P, V, F):
    """The listing for many points: P (n, 3), V (m, 3), F (t, 3) -> W (n, m).

    No input checks (the listing has none): give it a valid closed cage."""
    vertices = [tuple(map(float, v)) for v in np.asarray(V, dtype=np.float64)]
    triangles = [tuple(map(int, f)) for f in np.asarray(F)]
    P = np.asarray(P, dtype=np.float64)
    W = np.empty((len(P), len(vertices)))
    for p in range(len(P)):
        W[p] = listing_point(tuple(map(float, P[p])), triangles, vertices)
    return W
