"""An independent route to the quantities of chapter 3, written differently from the
reference, for the tests to compare against.

* The cube map's pixels are built one face at a time from their four corners, and a
  pixel's solid angle is the sum of the solid angles of the two flat triangles it splits
  into (van Oosterom and Strackee's formula), not the corner formula of the reference.
* A ray's hits are found with the triangle's plane (distance along the ray to the plane,
  then the hit point's barycentric coordinates from the signed areas of the sub-triangles),
  not with Moller and Trumbore's determinants.
* The samples are added up per cage vertex with ``np.add.at``.
"""
from __future__ import annotations

import numpy as np


def triangle_solid_angle(a, b, c):
    """Signed solid angle of the triangles (a, b, c) seen from the origin; arrays (..., 3)."""
    la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
    det = np.einsum("...x,...x->...", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("...x,...x->...", a, b) * lc
           + np.einsum("...x,...x->...", b, c) * la + np.einsum("...x,...x->...", c, a) * lb)
    return 2.0 * np.arctan2(det, den)


def cube_map(r):
    """(D (6 r^2, 3), A (6 r^2,), corners (6 r^2, 4, 3)): pixel-centre directions, their
    solid angles and the pixels' corners on the cube [-1, 1]^3, in no particular order."""
    ticks = np.linspace(-1.0, 1.0, r + 1)
    D, A, C = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            for i in range(r):
                for j in range(r):
                    quad = []
                    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        p = np.zeros(3)
                        p[axis] = sign
                        p[(axis + 1) % 3] = ticks[i + di]
                        p[(axis + 2) % 3] = ticks[j + dj]
                        quad.append(p)
                    quad = np.array(quad)
                    centre = quad.mean(axis=0)
                    D.append(centre / np.linalg.norm(centre))
                    A.append(abs(triangle_solid_angle(quad[0], quad[1], quad[2]))
                             + abs(triangle_solid_angle(quad[0], quad[2], quad[3])))
                    C.append(quad)
    return np.array(D), np.array(A), np.array(C)


def all_hits(origin, D, V, F, tol=1e-10):
    """Every hit of every ray: (s (k, t) distance or inf, bary (k, t, 3))."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(b - a, c - a)                                   # (t, 3), |n| = 2 area
    nn = np.einsum("tx,tx->t", n, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.einsum("tx,tx->t", a - origin, n)[None, :] / (D @ n.T)      # (k, t)
        X = origin + s[..., None] * D[:, None, :]                          # (k, t, 3)
        bary = np.stack([np.einsum("ktx,tx->kt", np.cross(b - X, c - X), n),
                         np.einsum("ktx,tx->kt", np.cross(c - X, a - X), n),
                         np.einsum("ktx,tx->kt", np.cross(a - X, b - X), n)], axis=-1) / nn[:, None]
    ok = np.isfinite(s) & (s > 0) & (bary >= -tol).all(axis=-1)
    return np.where(ok, s, np.inf), np.where(ok[..., None], bary, 0.0)


def first_hits(origin, D, V, F):
    """(tri (k,), dist (k,), B (k, 3)) of the nearest hit per ray (tri -1: none)."""
    s, bary = all_hits(origin, D, V, F)
    tri = s.argmin(axis=1)
    rows = np.arange(len(D))
    dist = s[rows, tri]
    B = np.clip(bary[rows, tri], 0.0, None)
    B = B / np.where(B.sum(axis=1, keepdims=True) > 0, B.sum(axis=1, keepdims=True), 1.0)
    return np.where(np.isfinite(dist), tri, -1), dist, B


def pmvc(P, V, F, r):
    """Positive mean value coordinates (n, m) of the points P at resolution r."""
    D, A, _ = cube_map(r)
    W = np.zeros((len(P), len(V)))
    for p, eta in enumerate(P):
        tri, dist, B = first_hits(eta, D, V, F)
        seen = tri >= 0
        np.add.at(W[p], F[tri[seen]], (A[seen] / dist[seen])[:, None] * B[seen])
        W[p] /= W[p].sum()
    return W
