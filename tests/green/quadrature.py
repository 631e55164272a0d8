"""An independent route to Green coordinates: numerical quadrature of the defining
integrals, with no closed form in it.

For a triangle T with unit normal n (outward) and a point eta off T,

    phi_k = 1/(4 pi) * integral over T of Gamma_k(x) (x - eta) . n / |x - eta|^3 dA,
    psi   = 1/(4 pi) * integral over T of 1 / |x - eta| dA,

Gamma_k being the hat function of corner k (the barycentric coordinate on T). Each
triangle is split into 4**levels sub-triangles, each integrated with a collapsed (Duffy)
tensor Gauss-Legendre rule: accurate to about 1e-13 for points further from the triangle
than a tenth of its size.
"""
from __future__ import annotations

import numpy as np


def _rule(order, levels):
    """Barycentric nodes (q, 3) and weights (q,) summing to 1 on the reference triangle."""
    x, w = np.polynomial.legendre.leggauss(order)
    x, w = (x + 1) / 2, w / 2
    s, t = (a.ravel() for a in np.meshgrid(x, x, indexing="ij"))
    weights = (2 * s * np.outer(w, w).ravel())
    nodes = np.stack([1 - s, s * (1 - t), s * t], axis=1)
    pieces = np.eye(3)[None]
    for _ in range(levels):
        a, b, c = pieces[:, 0], pieces[:, 1], pieces[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        pieces = np.concatenate([np.stack(p, 1) for p in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    nodes = np.einsum("qa,kab->kqb", nodes, pieces).reshape(-1, 3)
    return nodes, np.tile(weights, len(pieces)) / len(pieces)


def triangle_integrals(eta, corners, order=12, levels=3):
    """(phi (3,), psi) of one triangle (corners (3, 3), counter-clockwise) at eta (3,)."""
    nodes, weights = _rule(order, levels)
    X = nodes @ corners - eta                                    # (q, 3)
    twice_area_normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    area = np.linalg.norm(twice_area_normal) / 2
    n = twice_area_normal / (2 * area)
    r = np.linalg.norm(X, axis=1)
    w = weights * area / (4 * np.pi)
    phi = (w * (X @ n) / r**3) @ nodes
    psi = w @ (1 / r)
    return phi, psi


def green_by_quadrature(eta, V, F, order=12, levels=3):
    """Green coordinates of one point (3,) for the cage (V, F): (phi (m,), psi (t,))."""
    phi, psi = np.zeros(len(V)), np.zeros(len(F))
    for j, tri in enumerate(F):
        p, psi[j] = triangle_integrals(eta, V[tri], order, levels)
        np.add.at(phi, tri, p)
    return phi, psi
