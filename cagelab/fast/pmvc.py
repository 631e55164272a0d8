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

The threads (``prange``) share the points out; each point is computed by the same
operations whatever the thread, so the result does not depend on the number of threads.
The first call compiles the kernel (a few seconds); ``cache=True`` stores the machine code
in ``__pycache__``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from cagelab.geometry.inside import require_inside
from cagelab.fast.threads import numba_threads
from cagelab.geometry.validate import CageError, as_cage, as_points, signed_volume

__all__ = ["positive_mean_value_coordinates_fast", "cube_map_directions", "RESOLUTION", "HIT_EPS"]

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
