"""Small independent checks for the visible tests of chapter 3 (each much less than a
solution): which pixel a direction goes through, the solid angle of a flat triangle, where
a ray enters or leaves an axis-aligned box, and rays that run exactly through a cube's
edges.

The full brute-force route to PMVC (every ray against every triangle) lives in
``brute_force_hidden.py``, used by the hidden tests only: it is not in the students' copy.
"""
from __future__ import annotations

import itertools

import numpy as np


def triangle_solid_angle(a, b, c):
    """Signed solid angle of the triangles (a, b, c) seen from the origin (van Oosterom and
    Strackee); arrays (..., 3) -> (...)."""
    la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
    det = np.einsum("...x,...x->...", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("...x,...x->...", a, b) * lc
           + np.einsum("...x,...x->...", b, c) * la + np.einsum("...x,...x->...", c, a) * lb)
    return 2.0 * np.arctan2(det, den)


def pixels_of(D, r):
    """For unit directions D (k, 3) of a cube map with r x r pixels per face: (axis (k,),
    sign (k,), i (k,) float, j (k,) float), the face the direction goes through and the
    position of its point on that face as pixel indices (integers for pixel centres,
    c_i = (2 i + 1 - r) / r)."""
    axis = np.abs(D).argmax(axis=1)
    rows = np.arange(len(D))
    lead = D[rows, axis]
    x = D[rows, (axis + 1) % 3] / np.abs(lead)
    y = D[rows, (axis + 2) % 3] / np.abs(lead)
    return axis, np.sign(lead), (x * r + r - 1) / 2, (y * r + r - 1) / 2


def pixel_solid_angles(axis, sign, i, j, r):
    """Solid angles (k,) of the pixels (i, j) (integers) of the faces (axis, sign), each
    split into two flat triangles."""
    corners = []
    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
        p = np.zeros((len(axis), 3))
        rows = np.arange(len(axis))
        p[rows, axis] = sign
        p[rows, (axis + 1) % 3] = (2 * (i + di) - r) / r
        p[rows, (axis + 2) % 3] = (2 * (j + dj) - r) / r
        corners.append(p)
    a, b, c, d = corners
    return np.abs(triangle_solid_angle(a, b, c)) + np.abs(triangle_solid_angle(a, c, d))


def box_hit_distance(origin, D, lo=-1.0, hi=1.0):
    """Distance (k,) along each ray from ``origin`` (3,) to its first point on the surface
    of the box [lo, hi]^3 (slab method), inf for rays that miss it."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - origin) / D, (hi - origin) / D
    near = np.nanmax(np.minimum(t1, t2), axis=1)
    far = np.nanmin(np.maximum(t1, t2), axis=1)
    inside = near < 0
    dist = np.where(inside, far, near)
    return np.where((near <= far) & (dist > 0), dist, np.inf)



def edge_rays(n, seed=0):
    """Unit directions that, from the centre of an axis-aligned cube, run exactly through
    its faces' diagonals, edges and corners: (1, t, t), (1, t, -t) for n random t on every
    face, (1, 1, t) towards every edge, and the 8 corner directions (each with every axis
    and sign)."""
    t = np.random.default_rng(seed).uniform(-0.95, 0.95, n)
    one = np.ones(n)
    base = [np.stack([one, t, t], 1), np.stack([one, t, -t], 1), np.stack([one, one, t], 1),
            np.stack([one, -one, t], 1), np.ones((1, 3))]
    D = []
    for B in base:
        for axes in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
            for signs in itertools.product([1.0, -1.0], repeat=3):
                d = np.empty_like(B)
                d[:, list(axes)] = B * np.array(signs)
                D.append(d)
    D = np.unique(np.vstack(D), axis=0)
    return D / np.linalg.norm(D, axis=1, keepdims=True)
