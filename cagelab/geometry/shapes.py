"""Shapes the course builds deterministically in code: cages made by hand and simple meshes.

Every function returns ``(V, F)``: vertices (m, 3) float64 and triangles (t, 3) int64,
counter-clockwise seen from outside.
"""
from __future__ import annotations

import numpy as np

__all__ = ["box_cage", "grid_box_cage", "icosphere_cage", "icosphere_inradius", "l_cage",
           "notched_box_cage", "tetrahedron_cage"]


def _quad_grid(nu, nv):
    """Triangles of a (nu+1) x (nv+1) vertex grid, vertex (a, b) at index a*(nv+1)+b,
    counter-clockwise when u x v points outward."""
    F = []
    for a in range(nu):
        for b in range(nv):
            i00 = a * (nv + 1) + b
            i10, i01, i11 = i00 + nv + 1, i00 + 1, i00 + nv + 2
            F += [[i00, i10, i11], [i00, i11, i01]]
    return np.array(F, dtype=np.int64)


def grid_box_cage(lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 1.0), divisions=(1, 1, 1)):
    """Axis-aligned box whose faces are regular grids of divisions[k] cells along axis k.

    Parameters
    ----------
    lo, hi : 3 floats
        Opposite corners.
    divisions : 3 ints
        Cells along x, y, z (a bar: (4, 1, 1)).

    Returns
    -------
    V : (m, 3) float64, F : (t, 3) int64 with t = 4 (nx ny + ny nz + nz nx).
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    div = np.asarray(divisions, int)
    points, faces = [], []
    for axis in range(3):
        u_ax, v_ax = (axis + 1) % 3, (axis + 2) % 3
        nu, nv = div[u_ax], div[v_ax]
        for side, normal_sign in ((lo[axis], -1), (hi[axis], +1)):
            us = np.linspace(lo[u_ax], hi[u_ax], nu + 1)
            vs = np.linspace(lo[v_ax], hi[v_ax], nv + 1)
            G = np.zeros(((nu + 1) * (nv + 1), 3))
            G[:, axis] = side
            G[:, u_ax] = np.repeat(us, nv + 1)
            G[:, v_ax] = np.tile(vs, nu + 1)
            T = _quad_grid(nu, nv)          # outward along +axis, since e_u x e_v = e_axis
            if normal_sign < 0:
                T = T[:, ::-1]
            faces.append(T + sum(len(p) for p in points))
            points.append(G)
    V, F = np.concatenate(points), np.concatenate(faces)
    return _weld(V, F)


def _weld(V, F, decimals=12):
    """Merge duplicate vertices (the shared box edges) and re-index the faces."""
    key = np.round(V, decimals)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)                 # keep first-appearance order: deterministic
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return V[first[order]].copy(), rank[inverse.ravel()][F]


def box_cage(lo=(-1.0, -1.0, -1.0), hi=(1.0, 1.0, 1.0)):
    """The 8-vertex, 12-triangle box: the smallest convex cage of the course."""
    return grid_box_cage(lo, hi, (1, 1, 1))


def tetrahedron_cage():
    """A regular-ish tetrahedron (4 vertices, 4 triangles)."""
    V = np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])
    F = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]], dtype=np.int64)
    return V, F


def _union_of_cells(cells):
    """Closed surface of a union of unit cubes given by integer cells (i, j, k): every cube
    face not shared by two cells, split into two triangles, outward oriented."""
    cells = {tuple(c) for c in cells}
    quads = []
    for c in sorted(cells):
        for axis in range(3):
            for s in (-1, 1):
                nb = list(c)
                nb[axis] += s
                if tuple(nb) in cells:
                    continue
                u_ax, v_ax = (axis + 1) % 3, (axis + 2) % 3
                base = np.array(c, float)
                if s > 0:
                    base[axis] += 1
                corners = []
                for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1)):
                    p = base.copy()
                    p[u_ax] += du
                    p[v_ax] += dv
                    corners.append(p)
                q = corners if s > 0 else corners[::-1]
                quads.append(q)
    V = np.array([p for q in quads for p in q])
    F = []
    for k in range(len(quads)):
        a, b, c, d = 4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3
        F += [[a, b, c], [a, c, d]]
    return _weld(V, np.array(F, dtype=np.int64))


def l_cage(scale=1.0):
    """An L-shaped prism made of three unit cubes: a non-convex cage on which mean value
    coordinates take negative values (in the inner corner's shadow)."""
    V, F = _union_of_cells([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    return V * scale, F


def notched_box_cage():
    """A 3 x 3 x 1 block of cubes with the middle cube of one side removed: a box with a
    notch, non-convex with a reflex edge on each side of the notch."""
    cells = [(i, j, 0) for i in range(3) for j in range(3) if (i, j) != (1, 2)]
    return _union_of_cells(cells)


def _icosahedron():
    """The regular icosahedron on the unit sphere: 12 vertices, 20 outward triangles."""
    g = (1.0 + 5.0 ** 0.5) / 2.0
    V = np.array([[-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0],
                  [0, -1, g], [0, 1, g], [0, -1, -g], [0, 1, -g],
                  [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1]], dtype=np.float64)
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
                  [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
                  [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
                  [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    return V / np.linalg.norm(V, axis=1, keepdims=True), F


def icosphere_cage(subdivisions=1, radius=1.0, center=(0.0, 0.0, 0.0)):
    """A convex cage close to a sphere: the icosahedron, each triangle split into four
    ``subdivisions`` times, the new vertices pushed onto the sphere.

    Parameters
    ----------
    subdivisions : int
        0 gives the icosahedron (20 triangles); each level multiplies the triangle count by 4
        (3 gives 1280 triangles, the benchmark cage).
    radius : float
        Radius of the sphere through the vertices. The faces lie inside that sphere: the
        cage contains the ball of radius ``radius * icosphere_inradius(subdivisions)``.
    center : 3 floats
        Centre of the sphere.

    Returns
    -------
    V : (10 4**s + 2, 3) float64, F : (20 4**s, 3) int64.

    Examples
    --------
    >>> V, F = icosphere_cage(3)
    >>> V.shape, F.shape
    ((642, 3), (1280, 3))
    """
    V, F = _icosahedron()
    points = list(V)
    for _ in range(int(subdivisions)):
        midpoint = {}

        def mid(i, j):
            key = (min(i, j), max(i, j))
            if key not in midpoint:
                p = points[i] + points[j]
                points.append(p / np.linalg.norm(p))
                midpoint[key] = len(points) - 1
            return midpoint[key]

        new = []
        for a, b, c in F.tolist():
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        F = np.array(new, dtype=np.int64)
    V = np.array(points) * float(radius) + np.asarray(center, dtype=np.float64)
    return V, F


def icosphere_inradius(subdivisions=1):
    """Distance from the centre to the nearest face plane of ``icosphere_cage(subdivisions)``
    (radius 1): scale a sphere cage by ``r / icosphere_inradius(s)`` to enclose a ball of
    radius ``r``."""
    V, F = icosphere_cage(subdivisions)
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(B - A, C - A)
    return float((np.einsum("ij,ij->i", A, n) / np.linalg.norm(n, axis=1)).min())
