"""An independent route to mean value coordinates: numerical quadrature of the defining
integral, with no closed form in it.

Seen from ``eta``, a surface element dA at x covers the solid angle
``(x - eta) . n dA / |x - eta|^3``, so the mean value weight of cage vertex i is

    w_i = integral over the cage of Gamma_i(x) (x - eta) . n(x) / |x - eta|^4 dA,

Gamma_i being the hat function of vertex i (the barycentric coordinate on each triangle).
Each triangle is split into 4**levels sub-triangles, each integrated with a collapsed
(Duffy) tensor Gauss-Legendre rule. Accurate for points well away from the triangle.
"""
from __future__ import annotations

import numpy as np


def _triangle_rule(order):
    """Nodes as barycentric coordinates (q, 3) and weights (q,) summing to 1 on a triangle."""
    x, w = np.polynomial.legendre.leggauss(order)
    x, w = (x + 1) / 2, w / 2
    s, t = np.meshgrid(x, x, indexing="ij")
    ws = np.outer(w, w) * s * 2                    # Jacobian of the collapse, normalised
    s, t, ws = s.ravel(), t.ravel(), ws.ravel()
    bary = np.stack([1 - s, s * (1 - t), s * t], axis=1)
    return bary, ws


def _subdivide(bary_tris, levels):
    """Split triangles given by barycentric corners (k, 3, 3) into 4**levels pieces."""
    for _ in range(levels):
        a, b, c = bary_tris[:, 0], bary_tris[:, 1], bary_tris[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        bary_tris = np.concatenate([np.stack(s, 1) for s in
                                    ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return bary_tris


def triangle_weight_integrals(eta, corners, order=14, levels=3):
    """w_i for one triangle: eta (3,), corners (3, 3) -> (3,) (the integral above)."""
    bary, ws = _triangle_rule(order)
    pieces = _subdivide(np.eye(3)[None], levels)            # (k, 3, 3) barycentric corners
    # node barycentric coordinates in the whole triangle: (k*q, 3)
    nodes = np.einsum("qa,kab->kqb", bary, pieces).reshape(-1, 3)
    weights = np.tile(ws, len(pieces)) / len(pieces)
    X = nodes @ corners                                      # (k*q, 3) points on the triangle
    normal2A = np.cross(corners[1] - corners[0], corners[2] - corners[0])   # n * 2 area
    R = X - eta
    r = np.linalg.norm(R, axis=1)
    kernel = (R @ normal2A) / 2 / r**4                       # (x-eta).n / |x-eta|^4 * area
    return (weights * kernel) @ nodes


def mvc_by_quadrature(eta, V, F, order=14, levels=3):
    """Mean value coordinates of one point (3,) for the cage (V, F): (m,)."""
    w = np.zeros(len(V))
    for tri in F:
        np.add.at(w, tri, triangle_weight_integrals(eta, V[tri], order, levels))
    return w / w.sum()
