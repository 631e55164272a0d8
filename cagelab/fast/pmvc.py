"""A compiled fast path for chapter 3's positive mean value coordinates.

Read this beside ``solutions/pmvc.py``: :func:`positive_mean_value_coordinates_fast` casts
the same rays (the pixel centres of a ``resolution x resolution`` cube map per face), finds
the same first hits with the same Moller-Trumbore test and tolerance ``HIT_EPS``, weights
them by the same exact pixel solid angles and adds them up per vertex in the same order of
rays. It agrees with the reference to 1e-12 (``tests/tooling/test_fast_pmvc.py``); the last
bits differ because numpy's ``einsum`` and matrix products add the products of a dot
product in their own order, and because the hit test multiplies by one reciprocal where the
reference divides three times.

What makes it fast is the order of the loops, the way a GPU rasterises: per point and per
cube face, each triangle is projected onto the face and tested only against the pixels
whose centres fall inside its projection, with a depth buffer keeping the nearest hit per
pixel. The reference tests every ray against every triangle, 6 r^2 t tests per point;
here each pixel is tested against the few triangles that project onto it (on the ant's
cage about 1.04 per pixel). Three things make the projection safe:

* the triangle is first grown about its centroid by the factor 1 + 4 HIT_EPS, so that it
  holds every point the reference's tolerant hit test accepts, and then clipped against the
  four planes of the face's pyramid of rays (Sutherland-Hodgman) before it is projected;
  a triangle with all three corners in one face's pyramid needs no clipping and is tried on
  that face only;
* each pixel row's span is widened by ``SPAN_MARGIN`` (1e-6 of a face's half-width), far
  more than the rounding of the projection; a clipped corner that comes so close to the
  point that the projection cannot be trusted (``CLOSE``) makes the whole face be tested;
* a triangle the point sees from its back (the point on the outer side of its plane) is
  skipped: from inside a closed cage a ray's first hit always leaves the cage, so it
  crosses that triangle's plane from the inner side (a triangle whose plane holds the
  point up to rounding is kept).

Triangles are taken in index order and a hit replaces the pixel's current one only when
strictly nearer, so equal distances keep the lowest triangle index, as ``np.argmin`` does in
the reference.

The corrected method (``corrected_positive_mean_value_coordinates_fast``, the reference's
``corrected_positive_mean_value_coordinates``) comes next: chapter 1's compiled MVC, the
back triangles' weights from the mean-vector form, and the exits beyond them by the
reference's adaptive pieces, in the reference's order (agreement to 1e-12 in the same test
file). Last, the exact method (``exact_positive_mean_value_coordinates_fast``, the
reference's ``exact_positive_mean_value_coordinates``): no sampling at all, each front
triangle's visible part clipped on the sphere and weighted in closed form; on the ant about
2.8 times chapter 1's MVC's CPU time, less than the cube map at resolution 32 (4.5 times;
``benchmarks/bench_pmvc.py``).

The threads (``prange``) share the points out; each point is computed by the same
operations whatever the thread, so the result does not depend on the number of threads.
The first call compiles the kernel (a few seconds); ``cache=True`` stores the machine code
in ``__pycache__``.
"""
from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from cagelab.geometry.inside import require_inside
from cagelab.fast.mvc import _distances_and_directions, _edge_quantities, cage_edges, mean_value_coordinates_fast
from cagelab.fast.threads import numba_threads
from cagelab.geometry.validate import CageError, as_cage, as_points, cage_scale, signed_volume

__all__ = ["positive_mean_value_coordinates_fast", "corrected_positive_mean_value_coordinates_fast",
           "exact_positive_mean_value_coordinates_fast",
           "cube_map_directions", "RESOLUTION", "CORRECTION_RESOLUTION", "HIT_EPS"]

#: The reference's default resolution and hit tolerance, repeated here (cagelab does not
#: import solutions/); ``tests/tooling/test_fast_pmvc.py`` checks that they are the same.
RESOLUTION = 32
HIT_EPS = 1e-12

#: Margin, in the face's coordinates (a face spans -1 .. 1), around a triangle's projected
#: polygon: far wider than the rounding of the projection, so no pixel the reference's test
#: would accept is left out. CLOSE: a clipped polygon whose corner comes closer to the point
#: than CLOSE times the triangle's size is not projected (the whole face is tested).
SPAN_MARGIN = 1e-6
CLOSE = 1e-6

_JIT = dict(cache=True, fastmath=False, error_model="numpy")


def cube_map_directions(resolution=RESOLUTION):
    """The reference's rays: pixel-centre directions D (6 r^2, 3) of a cube map with r x r
    pixels per face and their exact solid angles A (6 r^2,), in the reference's order
    (face axis 0, 1, 2, sign + then -, pixel (i, j) at row i r + j of its face)."""
    _check_resolution(resolution)
    r = int(resolution)
    edges = (2.0 * np.arange(r + 1) - r) / r
    centres = (2.0 * np.arange(r) + 1 - r) / r

    def rectangle(x, y):                     # solid angle of [0, x] x [0, y] on z = 1
        return np.arctan2(x * y, np.sqrt(1.0 + x * x + y * y))

    x0, x1, y0, y1 = edges[:-1, None], edges[1:, None], edges[None, :-1], edges[None, 1:]
    pixel = (rectangle(x1, y1) - rectangle(x0, y1) - rectangle(x1, y0) + rectangle(x0, y0)).ravel()
    X, Y = (a.ravel() for a in np.meshgrid(centres, centres, indexing="ij"))
    D = np.empty((6, r * r, 3))
    for axis in range(3):
        for k, sign in enumerate((1.0, -1.0)):
            D[2 * axis + k, :, axis] = sign
            D[2 * axis + k, :, (axis + 1) % 3] = X
            D[2 * axis + k, :, (axis + 2) % 3] = Y
    D = D.reshape(-1, 3)
    D /= np.sqrt(np.einsum("kx,kx->k", D, D))[:, None]
    return D, np.tile(pixel, 6)


def _check_resolution(resolution):
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or resolution < 1:
        raise CageError(f"resolution must be a positive integer (pixels per side of a cube-map "
                        f"face), got {resolution!r}.")


@njit(**_JIT)
def _pixel_range(lo, hi, r):
    """Pixels i of a face row or column whose centre (2 i + 1 - r) / r lies in [lo, hi],
    clamped to 0 .. r - 1: (first, last), empty when first > last."""
    first = int(math.ceil((lo * r + r - 1) / 2.0))
    last = int(math.floor((hi * r + r - 1) / 2.0))
    return max(first, 0), min(last, r - 1)


@njit(**_JIT)
def _face_polygon(Wv, a, b, c, axis, ax1, ax2, sign, poly, proj):
    """Where the triangle (a, b, c) can be hit through one cube face, projected onto it.

    In the face's frame (X, Y across it, Z along its outward axis) the face's rays fill the
    pyramid |X| <= Z, |Y| <= Z. The triangle (corners Wv[a], Wv[b], Wv[c], relative to the
    point), grown about its centroid by the factor 1 + 4 HIT_EPS so as to hold every point
    the hit test accepts, is clipped against the planes of the pyramid that it crosses
    (Sutherland-Hodgman, ``poly`` (2, 8, 3) scratch); the rest projects through the point
    onto a convex polygon ``proj[:n]`` (n <= 7 corners (X / Z, Y / Z)) of the face.

    Returns n: 0 when the triangle cannot be hit through this face, -1 when the clipped
    polygon comes so close to the point that its projection is not trustworthy to
    ``SPAN_MARGIN`` (the caller then tests the whole face)."""
    grow = 1.0 + 4.0 * HIT_EPS
    scale = 0.0
    for i in range(3):
        v = (a, b, c)[i]
        poly[0, i, 0], poly[0, i, 1], poly[0, i, 2] = Wv[v, ax1], Wv[v, ax2], sign * Wv[v, axis]
    for x in range(3):
        g = (poly[0, 0, x] + poly[0, 1, x] + poly[0, 2, x]) / 3.0
        for i in range(3):
            poly[0, i, x] = g + grow * (poly[0, i, x] - g)
            scale = max(scale, abs(poly[0, i, x]))
    # Outcodes: bit q set when a corner lies outside plane q (Z - X, Z + X, Z - Y, Z + Y
    # >= 0). All three corners outside one plane: no ray of this face hits the triangle.
    common, either = 15, 0
    for i in range(3):
        X, Y, Z = poly[0, i, 0], poly[0, i, 1], poly[0, i, 2]
        code = (1 if Z - X < 0.0 else 0) | (2 if Z + X < 0.0 else 0) \
            | (4 if Z - Y < 0.0 else 0) | (8 if Z + Y < 0.0 else 0)
        common &= code
        either |= code
    if common != 0:
        return 0
    n, cur = 3, 0
    for plane in range(4):
        if not either & (1 << plane):
            continue
        coord, side = plane // 2, 1.0 - 2.0 * (plane % 2)      # keep Z - side * X_coord >= 0
        out = 0
        for i in range(n):
            j = (i + 1) % n
            fp = poly[cur, i, 2] - side * poly[cur, i, coord]
            fq = poly[cur, j, 2] - side * poly[cur, j, coord]
            if fp >= 0.0:
                for x in range(3):
                    poly[1 - cur, out, x] = poly[cur, i, x]
                out += 1
            if (fp >= 0.0) != (fq >= 0.0):
                lam = fp / (fp - fq)
                for x in range(3):
                    poly[1 - cur, out, x] = poly[cur, i, x] + lam * (poly[cur, j, x] - poly[cur, i, x])
                out += 1
        n, cur = out, 1 - cur
        if n == 0:
            return 0
    for i in range(n):
        z = poly[cur, i, 2]
        if not z > CLOSE * scale:
            return -1
        proj[i, 0], proj[i, 1] = poly[cur, i, 0] / z, poly[cur, i, 1] / z
    return n


@njit(**_JIT)
def _span(proj, n, x):
    """(lo, hi): the range of Y over the convex polygon ``proj[:n]`` on the line X = x;
    for x just outside the polygon's X range (the caller's margin), the Y range of the
    corners within ``2 SPAN_MARGIN`` of the line."""
    lo, hi = np.inf, -np.inf
    for i in range(n):
        j = (i + 1) % n
        x0, y0, x1, y1 = proj[i, 0], proj[i, 1], proj[j, 0], proj[j, 1]
        if not min(x0, x1) <= x <= max(x0, x1):
            continue
        if x0 == x1:                                  # an edge along the line: both ends
            lo, hi = min(lo, y0, y1), max(hi, y0, y1)
        else:
            y = y0 + min(max((x - x0) / (x1 - x0), 0.0), 1.0) * (y1 - y0)
            lo, hi = min(lo, y), max(hi, y)
    if lo > hi:
        for i in range(n):
            if abs(proj[i, 0] - x) <= 2.0 * SPAN_MARGIN:
                lo, hi = min(lo, proj[i, 1]), max(hi, proj[i, 1])
    return lo, hi


@njit(**_JIT)
def _one_point(o, V, F, D, A, r, orientation, Wv, vertex_face, S0, Q, E1, E2, E2Q, front_facing,
               single_face, poly, proj, best_s, best_t, best_u, best_v, row):
    """Positive mean value coordinates of the point ``o`` (3,) into ``row`` (m,).

    Scratch: Wv (m, 3) vertices minus the point; S0, Q (t, 3) and E2Q (t,) the per-triangle
    parts of the Moller-Trumbore test (E1, E2 (t, 3) are the triangles' edges, shared by
    every point); best_* (r^2,) the depth buffer of one cube face."""
    m, t = V.shape[0], F.shape[0]
    for v in range(m):
        for x in range(3):
            Wv[v, x] = V[v, x] - o[x]
        row[v] = 0.0
        # The cube face whose pyramid holds the vertex: its largest coordinate's axis and sign.
        ax = 0
        if abs(Wv[v, 1]) > abs(Wv[v, ax]):
            ax = 1
        if abs(Wv[v, 2]) > abs(Wv[v, ax]):
            ax = 2
        vertex_face[v] = 2 * ax + (0 if Wv[v, ax] >= 0.0 else 1)
    for j in range(t):
        a = F[j, 0]
        S0[j, 0], S0[j, 1], S0[j, 2] = o[0] - V[a, 0], o[1] - V[a, 1], o[2] - V[a, 2]
        # q = (origin - a) x e1 and e2 . q do not depend on the ray
        Q[j, 0] = S0[j, 1] * E1[j, 2] - S0[j, 2] * E1[j, 1]
        Q[j, 1] = S0[j, 2] * E1[j, 0] - S0[j, 0] * E1[j, 2]
        Q[j, 2] = S0[j, 0] * E1[j, 1] - S0[j, 1] * E1[j, 0]
        E2Q[j] = E2[j, 0] * Q[j, 0] + E2[j, 1] * Q[j, 1] + E2[j, 2] * Q[j, 2]
        # e2 . ((origin - a) x e1) = (origin - a) . (e1 x e2): negative, times
        # ``orientation`` (+1 for outward faces), when the point is on the inner side of the
        # triangle's plane, the only side from which a first hit can reach it; a margin keeps
        # the triangles whose plane holds the point up to rounding.
        n_len = math.sqrt((E1[j, 1] * E2[j, 2] - E1[j, 2] * E2[j, 1]) ** 2
                          + (E1[j, 2] * E2[j, 0] - E1[j, 0] * E2[j, 2]) ** 2
                          + (E1[j, 0] * E2[j, 1] - E1[j, 1] * E2[j, 0]) ** 2)
        s_len = math.sqrt(S0[j, 0] ** 2 + S0[j, 1] ** 2 + S0[j, 2] ** 2)
        front_facing[j] = -orientation * E2Q[j] >= -HIT_EPS * n_len * s_len
        # A triangle whose corners lie in one face's (convex) pyramid lies in it whole, and
        # no other face's rays can hit it (the common case); else -1, every face is tried.
        f0 = vertex_face[F[j, 0]]
        single_face[j] = f0 if f0 == vertex_face[F[j, 1]] and f0 == vertex_face[F[j, 2]] else -1
    rr = r * r
    for face in range(6):
        axis, sign = face // 2, 1.0 - 2.0 * (face % 2)
        ax1, ax2 = (axis + 1) % 3, (axis + 2) % 3
        base = face * rr
        for k in range(rr):
            best_s[k] = np.inf
            best_t[k] = -1
        for j in range(t):
            if not front_facing[j] or (single_face[j] >= 0 and single_face[j] != face):
                continue
            n = _face_polygon(Wv, F[j, 0], F[j, 1], F[j, 2], axis, ax1, ax2, sign, poly, proj)
            if n == 0:
                continue
            # the triangle's constants of the hit test, as local scalars (kept in registers)
            e1x, e1y, e1z = E1[j, 0], E1[j, 1], E1[j, 2]
            e2x, e2y, e2z = E2[j, 0], E2[j, 1], E2[j, 2]
            sx, sy, sz = S0[j, 0], S0[j, 1], S0[j, 2]
            qx, qy, qz = Q[j, 0], Q[j, 1], Q[j, 2]
            e2q = E2Q[j]
            if n > 0:
                xlo, xhi = np.inf, -np.inf
                for c in range(n):
                    xlo, xhi = min(xlo, proj[c, 0]), max(xhi, proj[c, 0])
                i0, i1 = _pixel_range(xlo - SPAN_MARGIN, xhi + SPAN_MARGIN, r)
            else:
                i0, i1 = 0, r - 1
            for i in range(i0, i1 + 1):
                # The pixels of row i that the polygon covers, and a margin.
                if n > 0:
                    ylo, yhi = _span(proj, n, (2.0 * i + 1 - r) / r)
                    k0, k1 = _pixel_range(ylo - SPAN_MARGIN, yhi + SPAN_MARGIN, r)
                else:
                    k0, k1 = 0, r - 1
                for kk in range(k0, k1 + 1):
                    p = i * r + kk
                    dx, dy, dz = D[base + p, 0], D[base + p, 1], D[base + p, 2]
                    # Moller-Trumbore, as in the reference: p = d x e2
                    px = dy * e2z - dz * e2y
                    py = dz * e2x - dx * e2z
                    pz = dx * e2y - dy * e2x
                    det = px * e1x + py * e1y + pz * e1z
                    if det == 0.0:
                        continue
                    # one reciprocal instead of three divisions (the last bit may differ
                    # from the reference's)
                    inv = 1.0 / det
                    s = e2q * inv                       # the distance first: depth test
                    if not (s > 0.0 and s < best_s[p]):
                        continue
                    u = (px * sx + py * sy + pz * sz) * inv
                    if u < -HIT_EPS:
                        continue
                    w = (dx * qx + dy * qy + dz * qz) * inv
                    if w >= -HIT_EPS and u + w <= 1.0 + HIT_EPS:
                        best_s[p], best_t[p], best_u[p], best_v[p] = s, j, u, w
        # The face's samples, in ray order as the reference's bincount adds them.
        for p in range(rr):
            j = best_t[p]
            if j < 0:
                continue
            b0 = max(1.0 - best_u[p] - best_v[p], 0.0)
            b1 = max(best_u[p], 0.0)
            b2 = max(best_v[p], 0.0)
            total = b0 + b1 + b2
            weight = A[base + p] / best_s[p]
            row[F[j, 0]] += weight * (b0 / total)
            row[F[j, 1]] += weight * (b1 / total)
            row[F[j, 2]] += weight * (b2 / total)
    total = 0.0
    for v in range(m):
        total += row[v]
    for v in range(m):
        row[v] /= total


@njit(parallel=True, **_JIT)
def _pmvc_kernel(P, V, F, D, A, r, orientation, workers, W):
    """Fill W (n, m) for the points P (n, 3); each of the ``workers`` threads takes a
    contiguous share of the points with its own scratch, writing only its rows."""
    n, m, t = P.shape[0], V.shape[0], F.shape[0]
    E1 = np.empty((t, 3))
    E2 = np.empty((t, 3))
    for j in range(t):
        for x in range(3):
            E1[j, x] = V[F[j, 1], x] - V[F[j, 0], x]
            E2[j, x] = V[F[j, 2], x] - V[F[j, 0], x]
    for k in prange(workers):
        Wv = np.empty((m, 3))
        S0 = np.empty((t, 3))
        Q = np.empty((t, 3))
        E2Q = np.empty(t)
        front_facing = np.empty(t, dtype=np.bool_)
        vertex_face = np.empty(m, dtype=np.int64)
        single_face = np.empty(t, dtype=np.int64)
        poly = np.empty((2, 8, 3))
        proj = np.empty((8, 2))
        best_s = np.empty(r * r)
        best_t = np.empty(r * r, dtype=np.int64)
        best_u = np.empty(r * r)
        best_v = np.empty(r * r)
        for p in range(k * n // workers, (k + 1) * n // workers):
            _one_point(P[p], V, F, D, A, r, orientation, Wv, vertex_face, S0, Q, E1, E2, E2Q,
                       front_facing, single_face, poly, proj, best_s, best_t, best_u, best_v, W[p])


def positive_mean_value_coordinates_fast(P, V, F, resolution=RESOLUTION, threads=None):
    """Positive mean value coordinates, compiled; same arguments, result (to 1e-12) and
    errors as ``solutions.pmvc.positive_mean_value_coordinates``.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, strictly inside the cage.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles (closed, manifold, consistently oriented; either orientation).
    resolution : int
        Pixels per side of each cube-map face (6 resolution^2 rays per point).
    threads : int, optional
        Number of threads (1 .. ``numba.config.NUMBA_NUM_THREADS``); default: numba's
        current setting. The result does not depend on it.

    Returns
    -------
    W : (n, m) float64
        Non-negative; rows sum to one and ``W @ V`` reproduces ``P``.

    Raises
    ------
    CageError
        For points not inside the cage, a bad cage, bad arrays, a bad resolution.
    ValueError
        For a number of threads out of range.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=False)
    _check_resolution(resolution)
    require_inside(P, V, F, "Positive mean value coordinates")
    D, A = cube_map_directions(resolution)
    orientation = 1.0 if signed_volume(V, F) > 0 else -1.0
    W = np.empty((len(P), len(V)))
    if len(P) == 0:
        return W
    with numba_threads(threads) as threads:
        _pmvc_kernel(P, V, F, D, A, int(resolution), orientation, min(threads, len(P)), W)
    return W


# ----------------------------------------------------------------------------------------
# The corrected method (``solutions/pmvc.py``: corrected_positive_mean_value_coordinates):
# chapter 1's compiled MVC minus the crossings after the first hit, the exits beyond the
# back triangles sampled by the same adaptive subdivision as the reference, in the same
# order. What the point sees of the cage's vertices and edges (unit vectors, angles, great
# circles) is computed once per vertex and per edge with chapter 1's compiled helpers.

#: The reference's constants of the corrected method (checked equal by the tests).
CORRECTION_RESOLUTION = 64
MAX_DEPTH = 12
BEYOND = 1e-9
SEPARATION_EPS = 1e-12
IN_PLANE_EPS = 1e-15             # chapter 1's threshold of a triangle seen edge-on
STACK = 3 * MAX_DEPTH + 4        # pieces waiting, depth first: 3 per level and the last 4


@njit(inline='always', **_JIT)
def _dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(**_JIT)
def _mean_vector(C, m):
    """The integral of omega over the spherical triangle of the corners C (3, 3) (relative
    to the point) into m (3,): ``sign(det) / 2 sum_j theta_j n_j`` as in the reference.
    (Scalars only: an array allocated here would cost more than the arithmetic.)"""
    l0 = math.sqrt(C[0, 0] ** 2 + C[0, 1] ** 2 + C[0, 2] ** 2)
    l1 = math.sqrt(C[1, 0] ** 2 + C[1, 1] ** 2 + C[1, 2] ** 2)
    l2 = math.sqrt(C[2, 0] ** 2 + C[2, 1] ** 2 + C[2, 2] ** 2)
    ax, ay, az = C[0, 0] / l0, C[0, 1] / l0, C[0, 2] / l0
    bx, by, bz = C[1, 0] / l1, C[1, 1] / l1, C[1, 2] / l1
    cx, cy, cz = C[2, 0] / l2, C[2, 1] / l2, C[2, 2] / l2
    m[0] = m[1] = m[2] = 0.0
    _add_edge(ax, ay, az, bx, by, bz, m)
    _add_edge(bx, by, bz, cx, cy, cz, m)
    _add_edge(cx, cy, cz, ax, ay, az, m)
    det = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    half = 0.5 if det > 0 else (-0.5 if det < 0 else 0.0)
    m[0] *= half
    m[1] *= half
    m[2] *= half


@njit(**_JIT)
def _add_edge(ax, ay, az, bx, by, bz, m):
    """m += theta n for the arc from the unit vector a to b: its angle theta and the unit
    normal n of its great circle (a x b normalised)."""
    chord = math.sqrt((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2)
    cochord = math.sqrt((ax + bx) ** 2 + (ay + by) ** 2 + (az + bz) ** 2)
    theta = 2.0 * math.atan2(chord, cochord)
    nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    scale = theta / math.sqrt(nx * nx + ny * ny + nz * nz)
    m[0] += scale * nx
    m[1] += scale * ny
    m[2] += scale * nz


@njit(**_JIT)
def _solid_angle_of(C):
    """Unsigned solid angle of the triangle C (3, 3) seen from the origin."""
    a, b, c = C[0], C[1], C[2]
    la, lb, lc = math.sqrt(_dot3(a, a)), math.sqrt(_dot3(b, b)), math.sqrt(_dot3(c, c))
    det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) \
        + a[2] * (b[0] * c[1] - b[1] * c[0])
    return abs(2.0 * math.atan2(det, la * lb * lc + _dot3(a, b) * lc + _dot3(b, c) * la + _dot3(c, a) * lb))


@njit(**_JIT)
def _unit_edge_normals(C, G):
    """G (3, 3): unit normals of the planes through the origin and the edges j -> j + 1
    of the triangle C (3, 3), pointing into its cone."""
    for j in range(3):
        a, b = C[j], C[(j + 1) % 3]
        G[j, 0], G[j, 1], G[j, 2] = a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]
    flip = -1.0 if _dot3(C[2], G[0]) < 0.0 else 1.0
    for j in range(3):
        length = flip * math.sqrt(_dot3(G[j], G[j]))
        for x in range(3):
            G[j, x] /= length


@njit(**_JIT)
def _cone(X, i0, i1, i2, axis):
    """A cone holding the unit vectors X[i0], X[i1], X[i2]: its unit axis into axis (3,)
    (their normalised sum), returns (cos, sin) of its half-angle, with a margin that only
    widens it (the cones only skip the exact tests where these cannot succeed)."""
    for x in range(3):
        axis[x] = X[i0, x] + X[i1, x] + X[i2, x]
    length = math.sqrt(_dot3(axis, axis))
    for x in range(3):
        axis[x] /= length
    c = max(min(_dot3(axis, X[i0]), _dot3(axis, X[i1]), _dot3(axis, X[i2])) - 1e-9, -1.0)
    return c, math.sqrt(1.0 - c * c)


@njit(inline='always', **_JIT)
def _cone_of(X, i0, i1, i2, axis, cs, j):
    """_cone into axis[j] and cs[j] (index-based, for the exact kernel)."""
    ax = X[i0, 0] + X[i1, 0] + X[i2, 0]
    ay = X[i0, 1] + X[i1, 1] + X[i2, 1]
    az = X[i0, 2] + X[i1, 2] + X[i2, 2]
    length = math.sqrt(ax * ax + ay * ay + az * az)
    ax, ay, az = ax / length, ay / length, az / length
    axis[j, 0], axis[j, 1], axis[j, 2] = ax, ay, az
    c = min(ax * X[i0, 0] + ay * X[i0, 1] + az * X[i0, 2], ax * X[i1, 0] + ay * X[i1, 1] + az * X[i1, 2],
            ax * X[i2, 0] + ay * X[i2, 1] + az * X[i2, 2])
    c = max(c - 1e-9, -1.0)
    cs[j, 0], cs[j, 1] = c, math.sqrt(1.0 - c * c)


@njit(inline='always', **_JIT)
def _cones_meet(a1, c1, s1, a2, c2, s2):
    """Whether two cones (unit axis, cos and sin of the half-angle) may overlap."""
    if c1 + c2 <= 0.0:                # half-angles adding up to pi or more
        return True
    return _dot3(a1, a2) >= c1 * c2 - s1 * s2


@njit(**_JIT)
def _outside_one_plane(X, i0, i1, i2, G):
    """True when the unit vectors X[i0], X[i1], X[i2] lie outside one of the unit planes
    G (3, 3) by more than SEPARATION_EPS (the reference's _separated, one way)."""
    for j in range(3):
        if _dot3(X[i0], G[j]) < -SEPARATION_EPS and _dot3(X[i1], G[j]) < -SEPARATION_EPS \
                and _dot3(X[i2], G[j]) < -SEPARATION_EPS:
            return True
    return False


@njit(**_JIT)
def _exit_hit(C, n_b, h_b, Wv, F, cands, m):
    """The reference's _exit_sample: along the mean vector of the piece C (3, 3), the
    nearest of the triangles F[cands] (corners Wv (m, 3) relative to the point) beyond the
    back triangle's plane ``x . n_b = h_b``. Returns (triangle or -1, w0, w1, w2): the
    corner weights times chapter 1's factor, 2 |m| / distance."""
    _mean_vector(C, m)
    weight = math.sqrt(_dot3(m, m))
    dx, dy, dz = m[0] / weight, m[1] / weight, m[2] / weight
    start = h_b / (dx * n_b[0] + dy * n_b[1] + dz * n_b[2]) * (1.0 + BEYOND)
    best, best_s, bu, bv = -1, np.inf, 0.0, 0.0
    for j in cands:
        a, b, c = F[j, 0], F[j, 1], F[j, 2]
        ax, ay, az = Wv[a, 0], Wv[a, 1], Wv[a, 2]
        e1x, e1y, e1z = Wv[b, 0] - ax, Wv[b, 1] - ay, Wv[b, 2] - az
        e2x, e2y, e2z = Wv[c, 0] - ax, Wv[c, 1] - ay, Wv[c, 2] - az
        px, py, pz = dy * e2z - dz * e2y, dz * e2x - dx * e2z, dx * e2y - dy * e2x
        det = px * e1x + py * e1y + pz * e1z
        if det == 0.0:
            continue
        qx, qy, qz = -ay * e1z + az * e1y, -az * e1x + ax * e1z, -ax * e1y + ay * e1x   # (-a) x e1
        u = (-px * ax - py * ay - pz * az) / det
        v = (qx * dx + qy * dy + qz * dz) / det
        s = (e2x * qx + e2y * qy + e2z * qz) / det
        if u >= -HIT_EPS and v >= -HIT_EPS and u + v <= 1.0 + HIT_EPS and s > start and s < best_s:
            best, best_s, bu, bv = j, s, u, v
    if best < 0:
        return -1, 0.0, 0.0, 0.0
    b0, b1, b2 = max(1.0 - bu - bv, 0.0), max(bu, 0.0), max(bv, 0.0)
    scale = 2.0 * weight / best_s / (b0 + b1 + b2)
    return best, b0 * scale, b1 * scale, b2 * scale


@njit(**_JIT)
def _exits_beyond(b, Wv, Uv, F, G, axis, cs, facing, cell, X, stack, depth, region_start, region_end,
                  pool, m, Gp, Cn):
    """The reference's hidden_exits for the back triangle b, added into X (m,).

    Wv, Uv (m, 3): the vertices relative to the point and their unit vectors; G (t, 3, 3)
    the triangles' unit inward edge normals, axis (t, 3) and cs (t, 2) their bounding cones
    (:func:`_cone`). Scratch: stack (STACK, 3, 3) of pieces (popped
    from the end, as the reference's list), depth, region_start, region_end (STACK,) where
    each piece's candidate list lies in ``pool`` (siblings share one; a piece writes its
    own filtered list just past it), m (3,), Gp, Cn (3, 3)."""
    t = F.shape[0]
    i0, i1, i2 = F[b, 0], F[b, 1], F[b, 2]
    n_b = np.empty(3)
    e1x, e1y, e1z = Wv[i1, 0] - Wv[i0, 0], Wv[i1, 1] - Wv[i0, 1], Wv[i1, 2] - Wv[i0, 2]
    e2x, e2y, e2z = Wv[i2, 0] - Wv[i0, 0], Wv[i2, 1] - Wv[i0, 1], Wv[i2, 2] - Wv[i0, 2]
    n_b[0], n_b[1], n_b[2] = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
    h_b = _dot3(Wv[i0], n_b)
    count = 0
    for f in range(t):                # fronts with a corner beyond b's plane, near b
        if facing[f] > 0 and _cones_meet(axis[b], cs[b, 0], cs[b, 1], axis[f], cs[f, 0], cs[f, 1]) \
                and (_dot3(Wv[F[f, 0]], n_b) / h_b > 1.0 + BEYOND
                              or _dot3(Wv[F[f, 1]], n_b) / h_b > 1.0 + BEYOND
                              or _dot3(Wv[F[f, 2]], n_b) / h_b > 1.0 + BEYOND):
            pool[count] = f
            count += 1
    for k in range(3):
        for x in range(3):
            stack[0, k, x] = Wv[F[b, k], x]
    depth[0], region_start[0], region_end[0] = 0, 0, count
    top = 1
    while top > 0:
        top -= 1
        C = stack[top]                # a view: the children overwrite it once it is used
        lo, hi, level = region_start[top], region_end[top], depth[top]
        _unit_edge_normals(C, Gp)
        for k in range(3):
            length = math.sqrt(_dot3(C[k], C[k]))
            for x in range(3):
                Cn[k, x] = C[k, x] / length
        cp, sp = _cone(Cn, 0, 1, 2, m)
        k = 0
        for c in range(lo, hi):       # the candidates that may be seen through the piece
            f = pool[c]
            if _cones_meet(m, cp, sp, axis[f], cs[f, 0], cs[f, 1]) and not (_outside_one_plane(Cn, 0, 1, 2, G[f])
                    or _outside_one_plane(Uv, F[f, 0], F[f, 1], F[f, 2], Gp)):
                pool[hi + k] = f
                k += 1
        if k > 1 and level < MAX_DEPTH and _solid_angle_of(C) > cell:
            # The reference's _split order: (a, ab, ca), (ab, b, bc), (ca, bc, c),
            # (bc, ca, ab); the first child is written last, over the parent.
            for x in range(3):
                a, b_, c_ = C[0, x], C[1, x], C[2, x]
                ab, bc, ca = (a + b_) / 2, (b_ + c_) / 2, (c_ + a) / 2
                stack[top + 1, 0, x], stack[top + 1, 1, x], stack[top + 1, 2, x] = ab, b_, bc
                stack[top + 2, 0, x], stack[top + 2, 1, x], stack[top + 2, 2, x] = ca, bc, c_
                stack[top + 3, 0, x], stack[top + 3, 1, x], stack[top + 3, 2, x] = bc, ca, ab
                stack[top, 0, x], stack[top, 1, x], stack[top, 2, x] = a, ab, ca
            for child in range(4):
                depth[top + child] = level + 1
                region_start[top + child], region_end[top + child] = hi, hi + k
            top += 4
            continue
        if k > 0:
            j, w0, w1, w2 = _exit_hit(C, n_b, h_b, Wv, F, pool[hi:hi + k], m)
            if j >= 0:
                X[F[j, 0]] += w0
                X[F[j, 1]] += w1
                X[F[j, 2]] += w2


@njit(**_JIT)
def _solve3(H, g, out):
    """out = H^-1 g for H (3, 3) symmetric positive definite (Cramer's rule)."""
    d = H[0, 0] * (H[1, 1] * H[2, 2] - H[1, 2] * H[2, 1]) - H[0, 1] * (H[1, 0] * H[2, 2] - H[1, 2] * H[2, 0]) \
        + H[0, 2] * (H[1, 0] * H[2, 1] - H[1, 1] * H[2, 0])
    for col in range(3):
        M = H.copy()
        for r in range(3):
            M[r, col] = g[r]
        out[col] = (M[0, 0] * (M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1])
                    - M[0, 1] * (M[1, 0] * M[2, 2] - M[1, 2] * M[2, 0])
                    + M[0, 2] * (M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0])) / d


@njit(**_JIT)
def _restore_linear_precision(row, Xs):
    """The reference's _restore_linear_precision, in place on row (m,) >= 0 with Xs (m, 3)
    the vertices minus the point over the cage's size."""
    m = row.shape[0]
    lam, g, step = np.zeros(3), np.zeros(3), np.zeros(3)
    H = np.zeros((3, 3))
    for _ in range(30):
        total = 0.0
        g[:] = 0.0
        H[:, :] = 0.0
        for v in range(m):
            e = row[v] * math.exp(Xs[v, 0] * lam[0] + Xs[v, 1] * lam[1] + Xs[v, 2] * lam[2])
            total += e
            for x in range(3):
                g[x] += e * Xs[v, x]
                for y in range(3):
                    H[x, y] += e * Xs[v, x] * Xs[v, y]
        if max(abs(g[0]), abs(g[1]), abs(g[2])) <= 1e-15 * total:
            break
        _solve3(H, g, step)
        lam -= step
    for v in range(m):
        row[v] *= math.exp(Xs[v, 0] * lam[0] + Xs[v, 1] * lam[1] + Xs[v, 2] * lam[2])


@njit(**_JIT)
def _corrected_point(o, V, F, edges, tri_edges, tri_sign, W_mvc, orientation, size, cell, s, row):
    """One point's corrected PMVC into row (m,), from its chapter 1 coordinates W_mvc (m,).

    The back triangles' closed-form weights and the total S of all triangles' weights come
    from the mean-vector form ``w = 2 M^-1 m`` (M the corners minus the point, m from the
    edges' angles and great circles), so that ``S W_mvc`` are chapter 1's unnormalised
    weights. ``s``: the thread's scratch (see :func:`_scratch`)."""
    t, nv = F.shape[0], V.shape[0]
    Wv, Uv = s.Wv, s.Uv
    _distances_and_directions(o[0], o[1], o[2], V, Wv, s.dv, Uv)
    _edge_quantities(Uv, edges, s.theta, s.sin_t, s.normal)
    backs = 0
    for j in range(t):
        det = tri_sign[j, 0] * _dot3(Uv[F[j, 0]], s.normal[tri_edges[j, 0]])   # det[u0, u1, u2]
        s.facing[j] = 1 if orientation * det > IN_PLANE_EPS else (-1 if orientation * det < -IN_PLANE_EPS else 0)
        backs += s.facing[j] < 0
    if backs == 0:                    # nothing hidden: MVC
        for v in range(nv):
            row[v] = W_mvc[v]
        return
    for v in range(nv):
        s.entries[v] = 0.0
        s.X[v] = 0.0
        for x in range(3):
            s.Xs[v, x] = Wv[v, x] / size
    S = 0.0
    m = s.m
    for j in range(t):
        if s.facing[j] == 0:
            continue
        sign = 1.0 if orientation * s.facing[j] > 0 else -1.0          # sign of det[u0, u1, u2]
        m[0] = m[1] = m[2] = 0.0
        for i in range(3):            # edge opposite corner i: u_{i+1} x u_{i-1} = tri_sign normal
            e = tri_edges[j, i]
            scale = 0.5 * sign * tri_sign[j, i] * s.theta[e] / s.sin_t[e]
            for x in range(3):
                m[x] += scale * s.normal[e, x]
                # unit inward normals of the edge planes, in the order (0 1), (1 2), (2 0)
                s.G[j, (i + 2) % 3, x] = sign * tri_sign[j, i] * s.normal[e, x] / s.sin_t[e]
        s.cs[j, 0], s.cs[j, 1] = _cone(Uv, F[j, 0], F[j, 1], F[j, 2], s.axis[j])
        a, b, c = Wv[F[j, 0]], Wv[F[j, 1]], Wv[F[j, 2]]
        triple = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) \
            + a[2] * (b[0] * c[1] - b[1] * c[0])
        # M^-1 m by the cofactors (rows b x c, c x a, a x b over det M); M^-1 m >= 0, the
        # mean vector pointing into the triangle: chapter 1's sign is the facing.
        scale = 2.0 * s.facing[j] / triple
        w0 = ((b[1] * c[2] - b[2] * c[1]) * m[0] + (b[2] * c[0] - b[0] * c[2]) * m[1]
              + (b[0] * c[1] - b[1] * c[0]) * m[2]) * scale
        w1 = ((c[1] * a[2] - c[2] * a[1]) * m[0] + (c[2] * a[0] - c[0] * a[2]) * m[1]
              + (c[0] * a[1] - c[1] * a[0]) * m[2]) * scale
        w2 = ((a[1] * b[2] - a[2] * b[1]) * m[0] + (a[2] * b[0] - a[0] * b[2]) * m[1]
              + (a[0] * b[1] - a[1] * b[0]) * m[2]) * scale
        S += w0 + w1 + w2
        if s.facing[j] < 0:
            s.entries[F[j, 0]] += w0
            s.entries[F[j, 1]] += w1
            s.entries[F[j, 2]] += w2
    for b in range(t):
        if s.facing[b] < 0:
            _exits_beyond(b, Wv, Uv, F, s.G, s.axis, s.cs, s.facing, cell, s.X, s.stack, s.depth, s.region_start,
                          s.region_end, s.pool, m, s.Gp, s.Cn)
    negative = False
    for v in range(nv):
        row[v] = S * W_mvc[v] - s.entries[v] - s.X[v]
        if row[v] < 0.0:
            negative = True
            row[v] = 0.0
    if negative:
        _restore_linear_precision(row, s.Xs)
    total = 0.0
    for v in range(nv):
        total += row[v]
    for v in range(nv):
        row[v] /= total


#: A thread's scratch arrays for :func:`_corrected_point` (numba passes a namedtuple of
#: arrays as one argument).
_Scratch = namedtuple("_Scratch", "Wv Uv dv theta sin_t normal facing G axis cs entries X Xs stack depth "
                                  "region_start region_end pool m Gp Cn")


@njit(**_JIT)
def _scratch(nv, t, e):
    """Scratch for one thread: per vertex Wv, Uv (m, 3), dv, entries, X (m,), Xs (m, 3);
    per edge theta, sin_t (e,), normal (e, 3); per triangle facing (t,), G (t, 3, 3), axis
    (t, 3), cs (t, 2); the
    stack of pieces and the candidate pool."""
    return _Scratch(np.empty((nv, 3)), np.empty((nv, 3)), np.empty(nv), np.empty(e), np.empty(e),
                    np.empty((e, 3)), np.empty(t, dtype=np.int64), np.empty((t, 3, 3)), np.empty((t, 3)),
                    np.empty((t, 2)), np.empty(nv),
                    np.empty(nv), np.empty((nv, 3)), np.empty((STACK, 3, 3)), np.empty(STACK, dtype=np.int64),
                    np.empty(STACK, dtype=np.int64), np.empty(STACK, dtype=np.int64),
                    np.empty((MAX_DEPTH + 2) * t, dtype=np.int64), np.empty(3), np.empty((3, 3)),
                    np.empty((3, 3)))


@njit(parallel=True, **_JIT)
def _corrected_kernel(P, V, F, edges, tri_edges, tri_sign, W_mvc, orientation, size, cell, workers, W):
    """Fill W (n, m); each thread takes a contiguous share of the points P (n, 3)."""
    n, nv, t = P.shape[0], V.shape[0], F.shape[0]
    for k in prange(workers):
        s = _scratch(nv, t, edges.shape[0])
        for p in range(k * n // workers, (k + 1) * n // workers):
            _corrected_point(P[p], V, F, edges, tri_edges, tri_sign, W_mvc[p], orientation, size, cell, s, W[p])


def corrected_positive_mean_value_coordinates_fast(P, V, F, resolution=CORRECTION_RESOLUTION, threads=None):
    """The corrected method, compiled: same arguments, result (to 1e-12) and errors as
    ``solutions.pmvc.corrected_positive_mean_value_coordinates``.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, strictly inside the cage.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles (closed, manifold, consistently oriented; either orientation).
    resolution : int
        Finest pieces of the back triangles: about a cube-map pixel of this resolution.
    threads : int, optional
        Number of threads; the result does not depend on it.

    Returns
    -------
    W : (n, m) float64
        Non-negative; rows sum to one and ``W @ V`` reproduces ``P``.

    Raises
    ------
    CageError
        As ``positive_mean_value_coordinates_fast``.
    ValueError
        For a number of threads out of range.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=False)
    _check_resolution(resolution)
    require_inside(P, V, F, "Positive mean value coordinates")
    W = np.empty((len(P), len(V)))
    if len(P) == 0:
        return W
    orientation = 1.0 if signed_volume(V, F) > 0 else -1.0
    cell = 4.0 * np.pi / (6.0 * resolution**2)
    edges, tri_edges, tri_sign = cage_edges(F)
    with numba_threads(threads) as threads:
        W_mvc = mean_value_coordinates_fast(P, V, F, threads=threads)
        _corrected_kernel(P, V, F, edges, tri_edges, tri_sign, W_mvc, orientation, cage_scale(V), cell,
                          min(threads, len(P)), W)
    return W


# ----------------------------------------------------------------------------------------
# The exact method (``solutions/pmvc.py``: exact_positive_mean_value_coordinates): no
# sampling at all. A front triangle f is hidden in the direction omega exactly when a back
# triangle b lies nearer along omega (the crossing just before a hidden exit is an entry).
# Where the cones of b and f overlap, "b nearer" is the half-space omega . g > 0 of one
# great circle, g = n_b / d_b - n_f / d_f (unit plane normals n, signed plane distances d:
# 1 / rho = omega . n / d on either plane), so each b's shadow on f is a convex spherical
# polygon: f's cone cut by b's three edge planes and by g. The weights of a region R of
# f's cone are exactly M_f^-T m(R), m(R) the integral of omega over R, which for a
# spherical polygon is the sum over its edges of angle times great-circle normal (the same
# edge formula as chapter 1), so f's weights are M_f^-T (m(f) - m(hidden part)).
#
# The reference takes the shadows away from f one after the other (the pieces outside
# each shadow stay). Here the usual case is cheaper: two shadows on f overlap only where a
# ray crosses two back triangles before f, so each shadow is clipped once and their mean
# vectors are summed, unless a pairwise test (:func:`_shadows_overlap`) finds two that may
# overlap (about 11 of the 55 fronts with shadows of a point on the ant's cage); then the
# union is the sum of each shadow minus the earlier ones it may overlap
# (:func:`_union_mean_vector`), which cuts a few small pieces instead of the whole front.
#
# Where the time goes (ant, 30,000 points, one thread, in units of chapter 1's compiled
# MVC, measured by leaving each part out): what every triangle looks like from the point
# (angles, mean vectors, edge planes, cones, the winding number) with the final weights
# 0.7; the pairs (back, front) that may hide 0.8 (of 26 x 174 pairs about 610 pass the
# cones, 140 all the tests); clipping the shadows 0.5; their mean vectors 0.25; the overlap
# tests 0.3 and the unions 0.4. What made it fast, from 4.4 to 2.8 times MVC: the helpers
# are inlined (``inline='always'``: a call between compiled functions that passes arrays
# costs more than a clip), polygons are addressed by index (a view of an array costs a
# reference count), the clipping writes every corner and advances its counts instead of
# branching on signs nobody can predict, per-vertex codes (:func:`_candidates`) replace most
# pair tests by bit operations and say which half-spaces need no clipping at all, and the
# winding number that checks the points comes from the kernel's own solid angles instead of
# a second pass over all triangles.

#: A front whose visible part has a mean vector below VISIBLE_EPS times its whole one is
#: all hidden: the rest is the rounding of its shadows' mean vectors (or slivers thinner
#: than CLIP_EPS), and it gets no weight, as in the reference.
VISIBLE_EPS = 1e-13

#: Pieces of one front triangle, corners of one piece and back triangles that may hide one
#: front triangle the compiled kernel has room for; a point that needs more (none of the
#: ant's 30,000 benchmark points does) is computed by the sampled corrected method instead.
MAX_PIECES = 128
MAX_CORNERS = 24
MAX_CANDIDATES = 64

#: A point whose unit directions to a triangle's corners have a triple product below this
#: (about its distance to the plane over theirs), with the triangle around it, is on the
#: triangle: rounding alone puts a face's centroid 1e-15 off its plane, the course's
#: hardest interior points lie 1e-12 of the size inside.
ON_TRIANGLE_DET = 1e-14

#: A piece whose corners all lie within CLIP_EPS (in angle) of a shadow's great circle, on
#: its inner side, is not split by it: slivers of that width change no weight by more than
#: about CLIP_EPS times the triangle's solid angle.
CLIP_EPS = 1e-14

#: Edges of a piece shorter than this (radians; clipping makes such slivers near
#: corners) are not used to separate two pieces: their great circles are mostly rounding.
TINY_EDGE = 1e-9

#: Margin of the plane tests that pick the back triangles which may hide a front one.
PLANE_EPS = 1e-9


@njit(inline='always', **_JIT)
def _polygon_mean_vector(Pc, q, k, sign, out):
    """out (3,) += sign / 2 sum_j theta_j n_j over the k corners Pc[q, :k] (directions, any
    lengths) of a convex spherical polygon: the integral of omega over it when ``sign`` is
    the sign of its orientation (chapter 1's edge formula). Edges of zero length add
    nothing. (Polygons are addressed by index, here and below: a view of an array costs
    more than the arithmetic.)"""
    mx = my = mz = 0.0
    bx, by, bz = Pc[q, k - 1, 0], Pc[q, k - 1, 1], Pc[q, k - 1, 2]
    for j in range(k):
        ax, ay, az = bx, by, bz
        bx, by, bz = Pc[q, j, 0], Pc[q, j, 1], Pc[q, j, 2]
        cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
        length = math.sqrt(cx * cx + cy * cy + cz * cz)
        if length == 0.0:
            continue
        scale = math.atan2(length, ax * bx + ay * by + az * bz) / length
        mx += scale * cx
        my += scale * cy
        mz += scale * cz
    out[0] += 0.5 * sign * mx
    out[1] += 0.5 * sign * my
    out[2] += 0.5 * sign * mz


@njit(inline='always', **_JIT)
def _split_piece(Pc, k, hx, hy, hz, inner, outer):
    """Sutherland-Hodgman with the great circle of normal h = (hx, hy, hz) on the piece Pc[:k]
    (directions, any lengths): the part with omega . h >= 0 into ``inner``, the rest into
    ``outer``, the piece's orientation kept. Returns (k_inner, k_outer); (k, 0) or (0, k),
    writing nothing, when the piece lies on one side (within CLIP_EPS), (-1, -1) when a part
    would have more than MAX_CORNERS corners."""
    lo, hi = np.inf, -np.inf
    for j in range(k):
        f = Pc[j, 0] * hx + Pc[j, 1] * hy + Pc[j, 2] * hz
        lo, hi = min(lo, f), max(hi, f)
    if lo >= -CLIP_EPS:
        return k, 0
    if hi <= CLIP_EPS:
        return 0, k
    if k >= MAX_CORNERS - 2:
        return -1, -1
    ni = no = 0
    bx, by, bz = Pc[k - 1, 0], Pc[k - 1, 1], Pc[k - 1, 2]
    fb = bx * hx + by * hy + bz * hz
    # Without branches on the signs (they are unpredictable): every candidate corner is
    # written, and the counts advance only past those that belong to the part.
    for j in range(k):               # the edge from corner j - 1 (a) to corner j (b)
        ax, ay, az, fa = bx, by, bz, fb
        bx, by, bz = Pc[j, 0], Pc[j, 1], Pc[j, 2]
        fb = bx * hx + by * hy + bz * hz
        # where the chord crosses the plane: a direction of the great circle, between a and b
        # (used only when a and b lie on different sides, so that fa - fb is not 0)
        crosses = (fa >= 0.0) != (fb >= 0.0)
        lam = fa / (fa - fb) if crosses else 0.0
        x, y, z = ax + lam * (bx - ax), ay + lam * (by - ay), az + lam * (bz - az)
        inner[ni, 0], inner[ni, 1], inner[ni, 2] = x, y, z
        outer[no, 0], outer[no, 1], outer[no, 2] = x, y, z
        ni += crosses
        no += crosses
        keep = fb >= 0.0
        inner[ni, 0], inner[ni, 1], inner[ni, 2] = bx, by, bz
        outer[no, 0], outer[no, 1], outer[no, 2] = bx, by, bz
        ni += keep
        no += 1 - keep
    return ni, no


@njit(inline='always', **_JIT)
def _corners(Uv, F, j, C):
    """C (3, 3): the unit directions of triangle j's corners."""
    for c in range(3):
        v = F[j, c]
        C[c, 0], C[c, 1], C[c, 2] = Uv[v, 0], Uv[v, 1], Uv[v, 2]


@njit(inline='always', **_JIT)
def _shadows(f, i, cands, need, count, Uv, F, Gb, H, shadow, counts, corners, inner, outer):
    """Each candidate's shadow on the front triangle f (the i-th front): f's cone cut by
    the four half-spaces of ``cands[i, q]`` (``H[i, q]`` and ``Gb[cands[i, q]]``), those
    that cut f (``need[i, q]``, see :func:`_candidates`);
    the non-empty ones into shadow[:s], their corner counts into counts[0, :s], the back
    triangles that cast them into counts[1, :s] and their candidate numbers q into
    counts[2, :s]. Returns s, or -1 when the scratch is too small."""
    found = 0
    P = corners
    for q in range(count):
        b = cands[i, q]
        for c in range(3):
            for x in range(3):
                P[c, x] = Uv[F[f, c], x]
        k = 3
        cut = need[i, q]
        for side in range(4):
            if not (cut >> side) & 1:     # f lies inside this half-space: nothing to cut
                continue
            if side == 0:
                hx, hy, hz = H[i, q, 0], H[i, q, 1], H[i, q, 2]
            else:
                hx, hy, hz = Gb[b, side - 1, 0], Gb[b, side - 1, 1], Gb[b, side - 1, 2]
            ki, ko = _split_piece(P, k, hx, hy, hz, inner, outer)
            if ki < 0:
                return -1
            if ki == 0:
                k = 0
                break
            if ko > 0:
                for c in range(ki):
                    for x in range(3):
                        P[c, x] = inner[c, x]
                k = ki
        if k > 0:
            if found + 1 >= MAX_PIECES:
                return -1
            for c in range(k):
                for x in range(3):
                    shadow[found, c, x] = P[c, x]
            counts[0, found] = k
            counts[1, found] = b
            counts[2, found] = q
            found += 1
    return found


@njit(inline='always', **_JIT)
def _edge_normal(S, q, a, b):
    """S[q, a] x S[q, b]: the normal of the great circle through two corners."""
    return (S[q, a, 1] * S[q, b, 2] - S[q, a, 2] * S[q, b, 1], S[q, a, 2] * S[q, b, 0] - S[q, a, 0] * S[q, b, 2],
            S[q, a, 0] * S[q, b, 1] - S[q, a, 1] * S[q, b, 0])


@njit(inline='always', **_JIT)
def _separated(S, a, ka, b, kb, sign):
    """Whether an edge's great circle of the convex piece S[a, :ka] (orientation ``sign``)
    has all of S[b, :kb] on its outer side, up to CLIP_EPS: then the two do not overlap
    (they may share an edge)."""
    for j in range(ka):
        nx, ny, nz = _edge_normal(S, a, j, (j + 1) % ka)
        length = math.sqrt(nx * nx + ny * ny + nz * nz)
        if length < TINY_EDGE:        # its great circle is rounding noise: no test
            continue
        outside = True
        for i in range(kb):
            if sign * (nx * S[b, i, 0] + ny * S[b, i, 1] + nz * S[b, i, 2]) > CLIP_EPS * length:
                outside = False
                break
        if outside:
            return True
    return False


@njit(inline='always', **_JIT)
def _may_overlap(shadow, counts, i, j, sign, adjacent, axis, cs):
    """Whether the convex shadows shadow[i] and shadow[j] (corner counts counts[0],
    cast by the back triangles counts[1]) may overlap. Two back triangles that share an
    edge lie on either side of its great circle, and two whose bounding cones (axis, cs)
    do not meet are apart: their shadows need no test."""
    b1, b2 = counts[1, i], counts[1, j]
    if adjacent[b1, 0] == b2 or adjacent[b1, 1] == b2 or adjacent[b1, 2] == b2:
        return False
    c1, c2 = cs[b1, 0], cs[b2, 0]     # the cones meet (see _cones_meet)
    if c1 + c2 > 0.0 and axis[b1, 0] * axis[b2, 0] + axis[b1, 1] * axis[b2, 1] + axis[b1, 2] * axis[b2, 2] \
            < c1 * c2 - cs[b1, 1] * cs[b2, 1]:
        return False
    ki, kj = counts[0, i], counts[0, j]
    return not (_separated(shadow, i, ki, j, kj, sign) or _separated(shadow, j, kj, i, ki, sign))


@njit(inline='always', **_JIT)
def _shadows_overlap(shadow, counts, n, sign, adjacent, axis, cs):
    """Whether two of the convex shadows shadow[:n] may overlap (:func:`_may_overlap`)."""
    for j in range(1, n):
        for i in range(j):
            if _may_overlap(shadow, counts, i, j, sign, adjacent, axis, cs):
                return True
    return False


@njit(inline='always', **_JIT)
def _union_mean_vector(f, shadow, counts, n, sign, adjacent, axis, cs, H, Gb, need, buf, kc, inner, outer, corners, m):
    """m (3,) += the integral of omega over the union of the convex shadows shadow[:n] on
    the f-th front (orientation ``sign``), as the sum over j of shadow j minus the shadows
    before it. Shadow i is cast by back counts[1, i], the candidate counts[2, i] of
    front f: the half-spaces of H[f, q] and Gb[b] that cut f (need[f, q]). Each piece of
    shadow j is cut by those of every earlier shadow that may overlap it: the parts
    outside one stay, the part inside all of them goes (as the reference takes shadows
    away from the whole front). Scratch: buf (2, MAX_PIECES, MAX_CORNERS, 3) and kc (2,
    MAX_PIECES), the pieces before and after one earlier shadow; inner, outer, corners
    (MAX_CORNERS, 3). Returns False when the scratch is too small."""
    for j in range(n):
        for c in range(counts[0, j]):
            for x in range(3):
                buf[0, 0, c, x] = shadow[j, c, x]
        kc[0, 0] = counts[0, j]
        pieces, side = 1, 0
        for i in range(j):
            if not _may_overlap(shadow, counts, i, j, sign, adjacent, axis, cs):
                continue
            b, q = counts[1, i], counts[2, i]
            cut = need[f, q]
            out = 0
            for p in range(pieces):
                k = kc[side, p]
                for c in range(k):
                    for x in range(3):
                        corners[c, x] = buf[side, p, c, x]
                for plane in range(4):
                    if not (cut >> plane) & 1:   # f (so the piece) lies inside this half-space
                        continue
                    if plane == 0:
                        hx, hy, hz = H[f, q, 0], H[f, q, 1], H[f, q, 2]
                    else:
                        hx, hy, hz = Gb[b, plane - 1, 0], Gb[b, plane - 1, 1], Gb[b, plane - 1, 2]
                    ki, ko = _split_piece(corners, k, hx, hy, hz, inner, outer)
                    if ki < 0 or out + 1 >= MAX_PIECES:
                        return False
                    if ko > 0:                # outside this half-space: not in shadow i, stays
                        src = corners if ki == 0 else outer
                        for c in range(ko):
                            for x in range(3):
                                buf[1 - side, out, c, x] = src[c, x]
                        kc[1 - side, out] = ko
                        out += 1
                    if ki == 0:
                        break
                    if ko > 0:
                        for c in range(ki):
                            for x in range(3):
                                corners[c, x] = inner[c, x]
                        k = ki
            side = 1 - side
            pieces = out
            if pieces == 0:
                break
        for p in range(pieces):
            _polygon_mean_vector(buf[side], p, kc[side, p], sign, m)
    return True


@njit(inline='always', **_JIT)
def _candidates(F, Uv, Nt, s, backs):
    """For every front triangle, the back triangles s.backs[:backs] that may hide part of
    it: s.fronts[:k] the fronts, s.ncand[i] how many backs may hide s.fronts[i], which
    (s.cands[i]) and the unit normals of their great circles "b nearer" (s.H[i]). Per
    back, the bounding cones are tested against all fronts at once (a loop that
    vectorises); the few fronts whose cones meet b's then face the exact tests, cheapest
    first: "b nearer" (omega . g > 0) somewhere in both, that is a corner of f beyond b's
    plane and a corner of b in front of f's plane; neither triangle's corners all outside
    one of the other's edge planes. Returns k, or -1 when a front has more than
    MAX_CANDIDATES candidates."""
    k = 0
    fr = s.fr
    for j in range(F.shape[0]):
        if s.facing[j] > 0:
            s.fronts[k] = j
            s.ax[0, k], s.ax[1, k], s.ax[2, k] = s.axis[j, 0], s.axis[j, 1], s.axis[j, 2]
            s.ax[3, k], s.ax[4, k] = s.cs[j, 0], s.cs[j, 1]
            for c in range(3):
                for x in range(3):
                    fr[k, 3 * c + x] = Uv[F[j, c], x]          # corner directions
                    fr[k, 9 + 3 * c + x] = s.G[j, c, x]        # inward edge normals
            s.ncand[k] = 0
            k += 1
    fx, fy, fz, fc, fs = s.ax[0], s.ax[1], s.ax[2], s.ax[3], s.ax[4]
    meet, fronts, nd, G, ncand, cands, H = s.meet, s.fronts, s.nd, s.G, s.ncand, s.cands, s.H
    Cb, code, Wv, need = s.Cb, s.code, s.Wv, s.need
    for q in range(backs):
        b = s.backs[q]
        bx, by, bz, bc, bs = s.axis[b, 0], s.axis[b, 1], s.axis[b, 2], s.cs[b, 0], s.cs[b, 1]
        for i in range(k):            # the cones meet (half-angles adding up to pi or more: always)
            meet[i] = (fc[i] + bc <= 0.0) | (fx[i] * bx + fy[i] * by + fz[i] * bz >= fc[i] * bc - fs[i] * bs)
        _corners(Uv, F, b, Cb)
        # Per vertex, once per back: bit e (0, 1, 2) when its direction lies outside b's edge
        # plane e (within CLIP_EPS), bit 3 when it lies beyond b's plane (1 / rho on b's
        # plane above 1).
        nbx, nby, nbz = nd[b, 0], nd[b, 1], nd[b, 2]
        g0x, g0y, g0z = G[b, 0, 0], G[b, 0, 1], G[b, 0, 2]
        g1x, g1y, g1z = G[b, 1, 0], G[b, 1, 1], G[b, 1, 2]
        g2x, g2y, g2z = G[b, 2, 0], G[b, 2, 1], G[b, 2, 2]
        for v in range(Wv.shape[0]):
            code[v] = (Uv[v, 0] * g0x + Uv[v, 1] * g0y + Uv[v, 2] * g0z <= CLIP_EPS) \
                | ((Uv[v, 0] * g1x + Uv[v, 1] * g1y + Uv[v, 2] * g1z <= CLIP_EPS) << 1) \
                | ((Uv[v, 0] * g2x + Uv[v, 1] * g2y + Uv[v, 2] * g2z <= CLIP_EPS) << 2) \
                | ((Wv[v, 0] * nbx + Wv[v, 1] * nby + Wv[v, 2] * nbz > 1.0 + PLANE_EPS) << 3)
        b0, b1, b2 = F[b, 0], F[b, 1], F[b, 2]
        for i in range(k):
            if not meet[i]:
                continue
            f = fronts[i]
            k0, k1, k2 = code[F[f, 0]], code[F[f, 1]], code[F[f, 2]]
            # f's corners all outside one of b's edge planes, or none beyond b's plane
            if (k0 & k1 & k2 & 7) != 0 or ((k0 | k1 | k2) & 8) == 0:
                continue
            # a corner of b below 1 on f's plane lies in front of it
            if not (Wv[b0, 0] * nd[f, 0] + Wv[b0, 1] * nd[f, 1] + Wv[b0, 2] * nd[f, 2] < 1.0 - PLANE_EPS
                    or Wv[b1, 0] * nd[f, 0] + Wv[b1, 1] * nd[f, 1] + Wv[b1, 2] * nd[f, 2] < 1.0 - PLANE_EPS
                    or Wv[b2, 0] * nd[f, 0] + Wv[b2, 1] * nd[f, 1] + Wv[b2, 2] * nd[f, 2] < 1.0 - PLANE_EPS):
                continue
            # b's corners all outside one of f's edge planes
            if _outside_edge_plane(fr, i, Cb):
                continue
            gx, gy, gz = nd[b, 0] - nd[f, 0], nd[b, 1] - nd[f, 1], nd[b, 2] - nd[f, 2]
            length = math.sqrt(gx * gx + gy * gy + gz * gz)
            if length == 0.0:     # the same plane (cannot happen for a back and a front)
                continue
            n = ncand[i]
            if n >= MAX_CANDIDATES:
                return -1
            cands[i, n] = b
            # the half-spaces that cut f: "b nearer" unless all f's corners are beyond b's
            # plane, edge plane e unless all are inside it by more than CLIP_EPS
            need[i, n] = (((k0 & k1 & k2) >> 3) ^ 1) | ((k0 | k1 | k2) & 7) << 1
            H[i, n, 0], H[i, n, 1], H[i, n, 2] = gx / length, gy / length, gz / length
            ncand[i] = n + 1
    return k


@njit(inline='always', **_JIT)
def _outside_edge_plane(r, i, Cb):
    """Whether the corners Cb (3, 3) of a back triangle all lie outside (within CLIP_EPS)
    one of the unit edge planes r[i, 9:18] of the i-th front."""
    for e in range(3):
        outside = True
        for c in range(3):
            if Cb[c, 0] * r[i, 9 + 3 * e] + Cb[c, 1] * r[i, 10 + 3 * e] + Cb[c, 2] * r[i, 11 + 3 * e] > CLIP_EPS:
                outside = False
                break
        if outside:
            return True
    return False


@njit(inline='always', **_JIT)
def _front_weights(F, Wv, fronts, k, ncand, mt, row):
    """row (m,) += the weights M_f^-T mt[f] of the fronts[:k] (those with ncand -1 are
    wholly hidden), clamped at 0 against rounding."""
    for i in range(k):
        if ncand[i] < 0:
            continue
        f = fronts[i]
        i0, i1, i2 = F[f, 0], F[f, 1], F[f, 2]
        ax, ay, az = Wv[i0, 0], Wv[i0, 1], Wv[i0, 2]
        bx, by, bz = Wv[i1, 0], Wv[i1, 1], Wv[i1, 2]
        cx, cy, cz = Wv[i2, 0], Wv[i2, 1], Wv[i2, 2]
        mx, my, mz = mt[f, 0], mt[f, 1], mt[f, 2]
        # M^-T m by the cofactors (rows b x c, c x a, a x b over det M): >= 0 for m in f's cone
        bcx, bcy, bcz = by * cz - bz * cy, bz * cx - bx * cz, bx * cy - by * cx
        cax, cay, caz = cy * az - cz * ay, cz * ax - cx * az, cx * ay - cy * ax
        abx, aby, abz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
        triple = ax * bcx + ay * bcy + az * bcz
        row[i0] += max((bcx * mx + bcy * my + bcz * mz) / triple, 0.0)
        row[i1] += max((cax * mx + cay * my + caz * mz) / triple, 0.0)
        row[i2] += max((abx * mx + aby * my + abz * mz) / triple, 0.0)


@njit(**_JIT)
def _exact_point(o, V, F, adjacent, edges, tri_edges, tri_sign, Nt, ct, orientation, size, s, row):
    """One point's exact PMVC into row (m,). Returns (ok, w): ok False when the scratch
    ``s`` was too small (the caller then uses the sampled method for this point), w the
    point's winding number from the same solid angles (1 inside; NaN, and nothing in
    row, for a point on a triangle or a vertex).

    adjacent (t, 3): the triangles across each triangle's edges; Nt (t, 3) unit outward
    normals of the triangles' planes, ct (t,) their offsets (``x . Nt = ct`` on the
    plane)."""
    t, nv = F.shape[0], V.shape[0]
    Wv, Uv = s.Wv, s.Uv
    _distances_and_directions(o[0], o[1], o[2], V, Wv, s.dv, Uv)
    _edge_quantities(Uv, edges, s.theta, s.sin_t, s.normal)
    backs, on = 0, -1
    solid = 0.0
    for j in range(t):
        i0, i1, i2 = F[j, 0], F[j, 1], F[j, 2]
        e0 = tri_edges[j, 0]
        det = tri_sign[j, 0] * (Uv[i0, 0] * s.normal[e0, 0] + Uv[i0, 1] * s.normal[e0, 1]
                                + Uv[i0, 2] * s.normal[e0, 2])                     # det[u0, u1, u2]
        # The signed solid angle (van Oosterom and Strackee), for the winding number. A point
        # on the triangle itself (up to rounding: det about 0 with the triangle around the
        # point; NaN at a corner) makes its sign a matter of rounding: the point goes to the
        # full check (require_inside), and if that accepts it, the caller gives it chapter
        # 1's weights on the cage, the interpolation that is PMVC's limit there too.
        den = 1.0 + (Uv[i0, 0] * Uv[i1, 0] + Uv[i0, 1] * Uv[i1, 1] + Uv[i0, 2] * Uv[i1, 2]) \
            + (Uv[i1, 0] * Uv[i2, 0] + Uv[i1, 1] * Uv[i2, 1] + Uv[i1, 2] * Uv[i2, 2]) \
            + (Uv[i2, 0] * Uv[i0, 0] + Uv[i2, 1] * Uv[i0, 1] + Uv[i2, 2] * Uv[i0, 2])
        if abs(det) > ON_TRIANGLE_DET or den > 0.0:
            solid += 2.0 * math.atan2(det, den)
        elif on < 0:
            on = j
        s.dist[j] = ct[j] - (Nt[j, 0] * o[0] + Nt[j, 1] * o[1] + Nt[j, 2] * o[2])   # > 0 front
        facing = 1 if orientation * det > IN_PLANE_EPS else (-1 if orientation * det < -IN_PLANE_EPS else 0)
        if facing * s.dist[j] <= 0.0:  # seen edge-on (det and plane disagree: rounding)
            facing = 0
        s.facing[j] = facing
        if facing == 0:
            continue
        for x in range(3):            # 1 / rho = omega . nd on the triangle's plane
            s.nd[j, x] = Nt[j, x] / s.dist[j]
        sign = 1.0 if det > 0 else -1.0
        s.mt[j, 0] = s.mt[j, 1] = s.mt[j, 2] = 0.0
        for i in range(3):            # edge opposite corner i: u_{i+1} x u_{i-1} = tri_sign normal
            e = tri_edges[j, i]
            scale = sign * tri_sign[j, i] / s.sin_t[e]
            for x in range(3):
                s.mt[j, x] += 0.5 * scale * s.theta[e] * s.normal[e, x]
                # unit inward normals of the edge planes, in the order (0 1), (1 2), (2 0)
                s.G[j, (i + 2) % 3, x] = scale * s.normal[e, x]
        _cone_of(Uv, i0, i1, i2, s.axis, s.cs, j)
        if facing < 0:
            s.backs[backs] = j
            backs += 1
    for v in range(nv):
        row[v] = 0.0
    if on >= 0:
        return True, np.nan
    fronts = _candidates(F, Uv, Nt, s, backs)
    if fronts < 0:
        return False, orientation * solid / (4.0 * math.pi)
    sign = 1.0 if orientation > 0 else -1.0              # det[u0, u1, u2] of a front: orientation
    for i in range(fronts):
        count = s.ncand[i]
        if count > 0:
            covered = False
            for q in range(count):    # f inside all four half-spaces of one back: all hidden
                covered |= s.need[i, q] == 0
            if covered:
                s.ncand[i] = -1
                continue
            f = s.fronts[i]
            mh = s.mh
            mh[0] = mh[1] = mh[2] = 0.0
            # Usually the shadows on f do not overlap (that takes a ray through two back
            # triangles before f): then the hidden part is their sum, one clip each.
            shadows = _shadows(f, i, s.cands, s.need, count, Uv, F, s.G, s.H, s.pieces, s.counts, s.corners, s.inner, s.outer)
            if shadows < 0:
                return False, orientation * solid / (4.0 * math.pi)
            if _shadows_overlap(s.pieces, s.counts, shadows, sign, adjacent, s.axis, s.cs):
                if not _union_mean_vector(i, s.pieces, s.counts, shadows, sign, adjacent, s.axis, s.cs, s.H, s.G,
                                          s.need, s.buf, s.kc, s.inner, s.outer, s.corners, mh):
                    return False, orientation * solid / (4.0 * math.pi)
            else:
                for q in range(shadows):
                    _polygon_mean_vector(s.pieces, q, s.counts[0, q], sign, mh)
            full = max(abs(s.mt[f, 0]), abs(s.mt[f, 1]), abs(s.mt[f, 2]))
            for x in range(3):
                s.mt[f, x] -= mh[x]
            if max(abs(s.mt[f, 0]), abs(s.mt[f, 1]), abs(s.mt[f, 2])) <= VISIBLE_EPS * full:
                s.ncand[i] = -1           # all hidden: what is left is the shadows' rounding
    _front_weights(F, Wv, s.fronts, fronts, s.ncand, s.mt, row)
    if backs > 0:
        # The pieces tile the visible directions up to rounding; restore sum w_i (v_i - o) = 0.
        for v in range(nv):
            for x in range(3):
                s.Xs[v, x] = Wv[v, x] / size
        _restore_linear_precision(row, s.Xs)
    total = 0.0
    for v in range(nv):
        total += row[v]
    for v in range(nv):
        row[v] /= total
    return True, orientation * solid / (4.0 * math.pi)


_ExactScratch = namedtuple("_ExactScratch", "Wv Uv dv theta sin_t normal facing dist mt G axis cs nd backs "
                                            "fronts ax fr ncand meet cands H need code Cb "
                                            "pieces counts corners inner outer buf kc mh Xs")


@njit(**_JIT)
def _exact_scratch(nv, t, e):
    """Scratch for one thread of the exact kernel.

    Per vertex: Wv, Uv (m, 3), dv (m,). Per edge: theta, sin_t (e,), normal (e, 3). Per
    triangle: facing, dist (t,), mean vector mt (t, 3), unit inward edge normals G (t, 3,
    3), cone axis (t, 3) and cs (t, 2), plane normal over distance nd (t, 3), the backs
    (t,). Per front (compacted): fronts (t,), its cone as rows ax (5, t), its corners and
    edge normals fr (t, 18), ncand (t,), meet (t,) bool, and its candidates cands, need
    (t, MAX_CANDIDATES) and H (t, MAX_CANDIDATES, 3). One back's vertex codes, code
    (m,), and corners Cb (3, 3). The shadows on one front: pieces (MAX_PIECES,
    MAX_CORNERS, 3) and counts (3, MAX_PIECES); clipping: corners, inner, outer
    (MAX_CORNERS, 3); a union: buf (2, MAX_PIECES, MAX_CORNERS, 3), kc (2, MAX_PIECES);
    mh (3,); Xs (m, 3) for the linear precision."""
    return _ExactScratch(np.empty((nv, 3)), np.empty((nv, 3)), np.empty(nv), np.empty(e), np.empty(e),
                         np.empty((e, 3)), np.empty(t, dtype=np.int64), np.empty(t), np.empty((t, 3)),
                         np.empty((t, 3, 3)), np.empty((t, 3)), np.empty((t, 2)), np.empty((t, 3)),
                         np.empty(t, dtype=np.int64),
                         np.empty(t, dtype=np.int64), np.empty((5, t)), np.empty((t, 18)),
                         np.empty(t, dtype=np.int64), np.empty(t, dtype=np.bool_),
                         np.empty((t, MAX_CANDIDATES), dtype=np.int64), np.empty((t, MAX_CANDIDATES, 3)),
                         np.empty((t, MAX_CANDIDATES), dtype=np.int64), np.empty(nv, dtype=np.int64),
                         np.empty((3, 3)),
                         np.empty((MAX_PIECES, MAX_CORNERS, 3)), np.empty((3, MAX_PIECES), dtype=np.int64),
                         np.empty((MAX_CORNERS, 3)), np.empty((MAX_CORNERS, 3)), np.empty((MAX_CORNERS, 3)),
                         np.empty((2, MAX_PIECES, MAX_CORNERS, 3)), np.empty((2, MAX_PIECES), dtype=np.int64),
                         np.empty(3), np.empty((nv, 3)))


@njit(parallel=True, **_JIT)
def _exact_kernel(P, V, F, adjacent, edges, tri_edges, tri_sign, Nt, ct, orientation, size, workers, W, ok, wn):
    """Fill W (n, m), ok (n,) (False: the point needs the fallback) and the winding
    numbers wn (n,); each thread takes a contiguous share of the points P (n, 3)."""
    n, nv, t = P.shape[0], V.shape[0], F.shape[0]
    for k in prange(workers):
        s = _exact_scratch(nv, t, edges.shape[0])
        for p in range(k * n // workers, (k + 1) * n // workers):
            ok[p], wn[p] = _exact_point(P[p], V, F, adjacent, edges, tri_edges, tri_sign, Nt, ct, orientation, size, s, W[p])


def triangle_neighbours(F):
    """(t, 3) int64: for each triangle of the closed manifold cage F (t, 3), the triangles
    across its three edges."""
    F = np.asarray(F, dtype=np.int64)
    ends = np.sort(np.stack([F, np.roll(F, -1, axis=1)], axis=-1), axis=-1).reshape(-1, 2)
    _, edge = np.unique(ends, axis=0, return_inverse=True)
    edge = edge.ravel()
    owner = np.repeat(np.arange(len(F)), 3)
    order = np.argsort(edge, kind="stable")          # each edge twice (closed manifold)
    first, second = order[0::2], order[1::2]
    across = np.empty(3 * len(F), dtype=np.int64)
    across[first], across[second] = owner[second], owner[first]
    return across.reshape(-1, 3)


def exact_positive_mean_value_coordinates_fast(P, V, F, threads=None):
    """Positive mean value coordinates without sampling, compiled: the visible part of
    every front triangle as convex spherical pieces, weighted in closed form.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, strictly inside the cage.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles (closed, manifold, consistently oriented; either orientation).
    threads : int, optional
        Number of threads; the result does not depend on it.

    Returns
    -------
    W : (n, m) float64
        Non-negative; rows sum to one and ``W @ V`` reproduces ``P``; exact up to rounding
        (a point whose hidden parts need more than MAX_PIECES pieces per triangle is
        computed by the sampled ``corrected_positive_mean_value_coordinates_fast``).

    Raises
    ------
    CageError
        As ``positive_mean_value_coordinates_fast``.
    ValueError
        For a number of threads out of range.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=False)
    W = np.empty((len(P), len(V)))
    if len(P) == 0:
        return W
    orientation = 1.0 if signed_volume(V, F) > 0 else -1.0
    N = orientation * np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    c = np.einsum("tx,tx->t", N, V[F[:, 0]])
    edges, tri_edges, tri_sign = cage_edges(F)
    ok, wn = np.empty(len(P), dtype=np.bool_), np.empty(len(P))
    with numba_threads(threads) as threads:
        _exact_kernel(P, V, F, triangle_neighbours(F), edges, tri_edges, tri_sign, np.ascontiguousarray(N), c, orientation,
                      cage_scale(V), min(threads, len(P)), W, ok, wn)
        # The kernel's winding numbers are 1 to rounding inside; any other value (or NaN,
        # at a vertex) sends all points to the full check, which names the first bad one.
        if not (np.abs(wn - 1.0) <= 1e-6).all():
            require_inside(P, V, F, "Positive mean value coordinates")
        on_cage = np.isnan(wn)
        if on_cage.any():             # let through by rounding: MVC's interpolation there
            W[on_cage] = mean_value_coordinates_fast(P[on_cage], V, F, threads=threads)
        if not ok.all():
            W[~ok] = corrected_positive_mean_value_coordinates_fast(P[~ok], V, F, threads=threads)
    return W
