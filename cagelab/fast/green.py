"""A compiled fast path for chapter 4's Green coordinates.

Read this beside ``solutions/green.py``: :func:`green_coordinates_fast` computes the same
coordinates with the same formulas (the closed form of the VHM appendix, the solid angle
by ``atan2``, the edge logarithms without cancellation), equal to the reference to 1e-12
(``tests/tooling/test_fast_green.py``); within a distance ``delta`` of a cage edge both
carry rounding errors of order ``1e-16 * size / delta``, the condition of the coordinates
there, and agree to that.

The reference is vectorised over (points, triangles, corners) and recomputes everything
per point-triangle pair. Here numba compiles one plain loop per point, and each quantity is
computed where it belongs:

* per cage triangle, once for all points: the unit normal ``N``, twice the area, and the
  three vectors ``N x d_k`` (``d_k`` the edge opposite corner k), which do not depend on
  the point;
* per cage vertex and point: ``e_v = v - eta`` and its length;
* per cage edge ``(a, b)`` and point (3 t / 2 edges for a closed cage, half of the
  reference's 3 t): the cross product ``e_a x e_b``, the dot ``e_a . e_b`` and the edge
  term ``C = log1p(d (R + d) / q) / (4 pi d)``; a triangle uses the cross product with the
  sign of its own walk along the edge;
* per triangle and point: the determinant (from the cross product of the edge opposite
  corner 0), the ``atan2`` of the solid angle, and the sums that give ``phi`` and ``psi``.

The same loop decides whether the point is on the cage (closer than ``ON_CAGE_EPS`` times
the cage's diagonal to a corner, to an edge between its ends, or to a face's plane above
the face), from the quantities it already has; the wrapper then raises the reference's
error.

Memory: the outputs (n, m) and (n, t), and per block of points scratch of O(m + t)
numbers. The threads (``prange``) take blocks of ``BLOCK`` points one at a time; every
point is computed by the same operations whatever the thread, so the result does not
depend on the number of threads, bit for bit. The first call compiles (a few seconds; ``cache=True`` keeps the
machine code in ``__pycache__`` for later processes).
"""
from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, prange

from cagelab.fast.mvc import cage_edges
from cagelab.fast.threads import numba_threads
from cagelab.geometry.validate import CageError, as_cage, as_points, cage_scale

__all__ = ["green_coordinates_fast", "ON_CAGE_EPS"]

#: The reference's tolerance for points on the cage (relative to the bounding-box diagonal);
#: ``tests/tooling/test_fast_green.py`` checks that it is the same as in solutions/green.py.
ON_CAGE_EPS = 1e-13

#: Compiled without fast-math (no reordering of the reference's operations), with numpy's
#: error model (a division by zero gives inf, as in numpy), machine code cached on disk.
_JIT = dict(cache=True, fastmath=False, error_model="numpy")

_INV_4PI = 1.0 / (4.0 * math.pi)

#: Points per block of work. The threads take blocks one at a time (a chunk size of one
#: block), so that a thread slowed down by another process on a shared machine does not
#: hold the others up at the end, as a fixed half of the points each would.
BLOCK = 32


def _triangle_frames(V, F):
    """Per triangle: unit normal N (t, 3), twice the area (t,), and N x d_k (t, 3, 3) with
    d_k = v_{k+1} - v_{k-1}."""
    T = V[F]
    twice_area_normal = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    twice_area = np.linalg.norm(twice_area_normal, axis=1)
    N = twice_area_normal / twice_area[:, None]
    D = T[:, [1, 2, 0]] - T[:, [2, 0, 1]]
    return (np.ascontiguousarray(N), twice_area,
            np.ascontiguousarray(np.cross(N[:, None, :], D)))


@njit(**_JIT)
def _one_point(px, py, pz, V, F, edges, edge_length, tri_edges, tri_sign, N, twice_area, M,
               tol, E, r, cross, dot, C, phi, psi):
    """Green coordinates of the point (px, py, pz) into ``phi`` (m,) and ``psi`` (t,).
    Returns True when the point is on the cage (then the rows are not meaningful).
    Scratch: E (m, 3), r (m,) per vertex; cross (e, 3), dot, C (e,) per edge."""
    for v in range(V.shape[0]):
        ex, ey, ez = V[v, 0] - px, V[v, 1] - py, V[v, 2] - pz
        E[v, 0], E[v, 1], E[v, 2] = ex, ey, ez
        r[v] = math.sqrt(ex * ex + ey * ey + ez * ez)
        if r[v] <= tol:
            return True
        phi[v] = 0.0

    for k in range(edges.shape[0]):
        a, b = edges[k, 0], edges[k, 1]
        cx = E[a, 1] * E[b, 2] - E[a, 2] * E[b, 1]
        cy = E[a, 2] * E[b, 0] - E[a, 0] * E[b, 2]
        cz = E[a, 0] * E[b, 1] - E[a, 1] * E[b, 0]
        along = E[a, 0] * E[b, 0] + E[a, 1] * E[b, 1] + E[a, 2] * E[b, 2]
        cross[k, 0], cross[k, 1], cross[k, 2] = cx, cy, cz
        dot[k] = along
        rr = r[a] * r[b]
        c2 = cx * cx + cy * cy + cz * cz
        length = edge_length[k]
        if along >= 0.0:
            q = rr + along
        else:
            if c2 <= (tol * length) * (tol * length):
                return True                       # on the edge, between its ends
            q = c2 / (rr - along)                 # r1 r2 + e1.e2 without cancellation
        C[k] = math.log1p(length * (r[a] + r[b] + length) / q) * _INV_4PI / length

    for j in range(F.shape[0]):
        i0, i1, i2 = F[j, 0], F[j, 1], F[j, 2]
        k0, k1, k2 = tri_edges[j, 0], tri_edges[j, 1], tri_edges[j, 2]
        s0, s1, s2 = tri_sign[j, 0], tri_sign[j, 1], tri_sign[j, 2]
        # J_k = e_{k-1} x e_{k+1}, from the edges' cross products
        J0x, J0y, J0z = s0 * cross[k0, 0], s0 * cross[k0, 1], s0 * cross[k0, 2]
        J1x, J1y, J1z = s1 * cross[k1, 0], s1 * cross[k1, 1], s1 * cross[k1, 2]
        J2x, J2y, J2z = s2 * cross[k2, 0], s2 * cross[k2, 1], s2 * cross[k2, 2]
        # det[e_0, e_1, e_2] = e_0 . (e_1 x e_2) = -e_0 . J_0
        det = -(E[i0, 0] * J0x + E[i0, 1] * J0y + E[i0, 2] * J0z)
        r0, r1, r2 = r[i0], r[i1], r[i2]
        # e_1 . e_2 belongs to edge 0, e_2 . e_0 to edge 1, e_0 . e_1 to edge 2
        den = r0 * r1 * r2 + dot[k2] * r2 + dot[k1] * r1 + dot[k0] * r0
        nx, ny, nz = N[j, 0], N[j, 1], N[j, 2]
        height = E[i0, 0] * nx + E[i0, 1] * ny + E[i0, 2] * nz
        if abs(height) <= tol and den <= 0.0:
            return True                           # on the face
        omega = 2.0 * math.atan2(det, den) * _INV_4PI
        c0, c1, c2 = C[k0], C[k1], C[k2]
        Qx = -omega * nx + c0 * M[j, 0, 0] + c1 * M[j, 1, 0] + c2 * M[j, 2, 0]
        Qy = -omega * ny + c0 * M[j, 0, 1] + c1 * M[j, 1, 1] + c2 * M[j, 2, 1]
        Qz = -omega * nz + c0 * M[j, 0, 2] + c1 * M[j, 1, 2] + c2 * M[j, 2, 2]
        w = 1.0 / twice_area[j]
        phi[i0] += (Qx * J0x + Qy * J0y + Qz * J0z) * w
        phi[i1] += (Qx * J1x + Qy * J1y + Qz * J1z) * w
        phi[i2] += (Qx * J2x + Qy * J2y + Qz * J2z) * w
        psi[j] = -omega * height - (c0 * (J0x * nx + J0y * ny + J0z * nz)
                                    + c1 * (J1x * nx + J1y * ny + J1z * nz)
                                    + c2 * (J2x * nx + J2y * ny + J2z * nz))
    return False


@njit(parallel=True, **_JIT)
def _green_kernel(P, V, F, edges, edge_length, tri_edges, tri_sign, N, twice_area, M, tol,
                  phi, psi, touching):
    """Fill phi (n, m), psi (n, t) and touching (n,) for the points P (n, 3), in blocks of
    BLOCK points; a thread takes one block at a time (see green_coordinates_fast) and
    allocates its scratch per block."""
    n, m, ne = P.shape[0], V.shape[0], edges.shape[0]
    for b in prange((n + BLOCK - 1) // BLOCK):
        E = np.empty((m, 3))
        r = np.empty(m)
        cross = np.empty((ne, 3))
        dot = np.empty(ne)
        C = np.empty(ne)
        for p in range(b * BLOCK, min((b + 1) * BLOCK, n)):
            touching[p] = _one_point(P[p, 0], P[p, 1], P[p, 2], V, F, edges, edge_length,
                                     tri_edges, tri_sign, N, twice_area, M, tol, E, r, cross,
                                     dot, C, phi[p], psi[p])


def green_coordinates_fast(P, V, F, threads=None):
    """Green coordinates of query points for a closed, outward-oriented cage, compiled;
    same arguments, results and errors as ``solutions.green.green_coordinates``.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, not on the cage.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles, counter-clockwise seen from outside.
    threads : int, optional
        Number of threads (1 .. ``numba.config.NUMBA_NUM_THREADS``); default: numba's
        current setting. The result does not depend on it.

    Returns
    -------
    phi : (n, m) float64
    psi : (n, t) float64

    Raises
    ------
    CageError
        For a bad or inward cage, bad points, or points on the cage.
    ValueError
        For a number of threads out of range.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=True)
    # Chapter 1's edge table; its sign is for u_{k+1} x u_{k-1}, the reverse of the
    # reference's J_k = e_{k-1} x e_{k+1}, so tri_sign is +1 where corner k - 1 is the
    # edge's first end.
    edges, tri_edges, mvc_sign = cage_edges(F)
    tri_sign = -mvc_sign
    edge_length = np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1)
    N, twice_area, M = _triangle_frames(V, F)
    tol = ON_CAGE_EPS * cage_scale(V)
    phi, psi = np.empty((len(P), len(V))), np.empty((len(P), len(F)))
    touching = np.zeros(len(P), dtype=np.bool_)
    with numba_threads(threads), numba.parallel_chunksize(1):
        _green_kernel(P, V, F, edges, edge_length, tri_edges, tri_sign, N, twice_area, M, tol,
                      phi, psi, touching)
    if touching.any():
        raise CageError(f"{touching.sum()} query point(s) lie on the cage, where Green "
                        f"coordinates are not defined, first {P[np.argmax(touching)].tolist()}; "
                        "move them inside.")
    return phi, psi
