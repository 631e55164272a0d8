"""Geometric checks on cages: inside/outside by winding number, triangle intersections.

Plain numpy, vectorised and chunked so that a few thousand triangles take well under a
second. Used to certify cages (the automatic ant cage in particular) and by the tests.

Conventions: ``V`` (m, 3) float vertices, ``F`` (t, 3) int triangles counter-clockwise seen
from outside, ``P`` (n, 3) query points.
"""
from __future__ import annotations

import numpy as np

from cagelab.geometry.validate import CageError, as_points, cage_scale

__all__ = ["winding_number", "require_inside", "check_encloses", "self_intersections", "mesh_intersections",
           "triangles_intersect"]

_CHUNK = 1_000_000          # triangle pairs handled at once
_WINDING_CHUNK = 100_000    # point-triangle pairs handled at once (fits in cache)


def winding_number(P, V, F):
    """Generalised winding number of the closed or open triangle mesh ``(V, F)`` at ``P``.

    Sum over the triangles of their signed solid angle seen from each point, divided by
    4 pi. The solid angle of triangle (a, b, c) seen from the origin is (van Oosterom and
    Strackee 1983)
    ``2 atan2(a . (b x c), |a||b||c| + (a . b)|c| + (b . c)|a| + (c . a)|b|)``.
    For a closed mesh with outward faces it is 1 inside and 0 outside. A point in the plane
    of a triangle gets 0 from it, so that points on the surface get the fraction of a small
    ball around them that is inside: 1/2 on a face, less or more on edges and corners.

    Parameters
    ----------
    P : array_like (n, 3)
        Query points.
    V : array_like (m, 3)
        Mesh vertices.
    F : array_like (t, 3) of int
        Mesh triangles.

    Returns
    -------
    w : (n,) float64

    Examples
    --------
    >>> from cagelab.geometry.shapes import box_cage
    >>> V, F = box_cage()
    >>> winding_number([[0, 0, 0], [3, 0, 0]], V, F).round(12)
    array([1., 0.])
    """
    P = as_points(P)
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    A, B, C = V[F[:, 0]].T, V[F[:, 1]].T, V[F[:, 2]].T          # (3, t) each
    w = np.empty(len(P))
    step = max(1, _WINDING_CHUNK // max(1, len(F)))
    for s in range(0, len(P), step):
        Q = P[s:s + step, :, None]                                 # (k, 3, 1)
        # corners minus point, one (k, t) array per coordinate
        ax, ay, az = (A[i] - Q[:, i] for i in range(3))
        bx, by, bz = (B[i] - Q[:, i] for i in range(3))
        cx, cy, cz = (C[i] - Q[:, i] for i in range(3))
        la = np.sqrt(ax * ax + ay * ay + az * az)
        lb = np.sqrt(bx * bx + by * by + bz * bz)
        lc = np.sqrt(cx * cx + cy * cy + cz * cz)
        det = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
        den = (la * lb * lc + (ax * bx + ay * by + az * bz) * lc
               + (bx * cx + by * cy + bz * cz) * la + (cx * ax + cy * ay + cz * az) * lb)
        half_angle = np.where(det == 0.0, 0.0, np.arctan2(det, den))   # 0 in the plane
        w[s:s + step] = half_angle.sum(axis=1) / (2.0 * np.pi)
    return w


def require_inside(P, V, F, coordinates):
    """Raise :class:`CageError` unless every point of ``P`` (n, 3) lies strictly inside the
    closed cage ``(V, F)``, for ``coordinates`` (their name, for the message) defined
    inside only.

    The test is the generalised winding number (1 inside, 0 outside, 1/2 on a face; -1
    inside a cage whose faces point inward): a point is inside when its absolute value
    exceeds 1/2.
    """
    w = np.abs(winding_number(P, V, F))
    bad = ~(w > 0.5)
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise CageError(f"{bad.sum()} of {len(P)} point(s) are not inside the cage, first point {j} "
                        f"{P[j].tolist()} (winding number {w[j]:.3g}: 1 inside, 0 outside, 0.5 on a "
                        f"face). {coordinates} are defined inside the cage only.")


def check_encloses(P, V, F, tol=1e-6):
    """Check that every point of ``P`` lies strictly inside the closed mesh ``(V, F)``.

    Parameters
    ----------
    P : array_like (n, 3)
        Points that must be inside (for a cage: every vertex of the shape it deforms).
    V : array_like (m, 3), F : array_like (t, 3)
        A closed, outward-oriented triangle mesh (a cage).
    tol : float
        Allowed deviation of the winding number from 1.

    Returns
    -------
    w : (n,) float64
        The winding numbers, when all are within ``tol`` of 1.

    Raises
    ------
    CageError
        Naming how many points are not inside, the worst one and its winding number.
    """
    w = winding_number(P, V, F)
    err = np.abs(w - 1.0)
    bad = err > tol
    if bad.any():
        j = int(np.argmax(err))
        raise CageError(f"{bad.sum()} of {len(w)} point(s) are not inside the cage: point {j} "
                        f"{np.asarray(P)[j].tolist()} has winding number {w[j]:.6g} "
                        f"(1 inside, 0 outside, 0.5 on the surface). Enlarge the cage there.")
    return w


# --- triangle-triangle intersection -----------------------------------------------------

def _dot(x, y):
    return np.einsum("...i,...i->...", x, y)


def _unit_normals(T):
    """Unit normals of triangles T (k, 3, 3); zero for degenerate ones."""
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(norm > 0, norm, 1.0)


def _in_triangle(X, T, n, eps):
    """Whether points X (k, 3), assumed within eps of the plane of triangles T (k, 3, 3)
    with unit normals n (k, 3), lie in the closed triangles grown by eps."""
    inside = np.ones(len(X), dtype=bool)
    for i in range(3):
        a, b = T[:, i], T[:, (i + 1) % 3]
        e = b - a
        le = np.linalg.norm(e, axis=1)
        dist = _dot(np.cross(e, X - a), n) / np.where(le > 0, le, 1.0)   # > 0 inside
        inside &= dist >= -eps
    return inside


def _near_shared(X, S1, S2, eps):
    """Whether X (k, 3) lies within eps of the shared element: S1 = S2 a shared vertex,
    S1 != S2 a shared edge (segment S1-S2); rows whose S1 is NaN share nothing."""
    e = S2 - S1
    ee = _dot(e, e)
    s = np.clip(_dot(X - S1, e) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
    d = np.linalg.norm(X - (S1 + s[:, None] * e), axis=1)
    return np.nan_to_num(d, nan=np.inf) <= eps


def _pair_hits(T1, T2, S1, S2, eps):
    """Core test on k pairs of triangles T1, T2 (k, 3, 3): True where they intersect at a
    point farther than eps from their shared vertex or edge (S1, S2, see _near_shared)."""
    n1, n2 = _unit_normals(T1), _unit_normals(T2)
    d12 = np.einsum("kvi,ki->kv", T1 - T2[:, :1], n2)      # T1's corners to plane 2
    d21 = np.einsum("kvi,ki->kv", T2 - T1[:, :1], n1)      # T2's corners to plane 1
    hit = np.zeros(len(T1), dtype=bool)
    # An edge of one triangle crossing the other triangle (covers every non-coplanar case).
    for Ta, Tb, nb, d in ((T1, T2, n2, d12), (T2, T1, n1, d21)):
        for i in range(3):
            j = (i + 1) % 3
            dp, dq = d[:, i], d[:, j]
            crosses = ~((dp > eps) & (dq > eps) | (dp < -eps) & (dq < -eps)
                        | (np.abs(dp) <= eps) & (np.abs(dq) <= eps))
            denom = dp - dq
            t = np.clip(dp / np.where(denom != 0, denom, 1.0), 0.0, 1.0)
            X = Ta[:, i] + t[:, None] * (Ta[:, j] - Ta[:, i])
            hit |= crosses & _in_triangle(X, Tb, nb, eps) & ~_near_shared(X, S1, S2, eps)
    # Coplanar pairs: a corner of one inside the other, or two edges crossing in the plane.
    cop = (np.abs(d12) <= eps).all(axis=1) & (np.abs(d21) <= eps).all(axis=1)
    if cop.any():
        k = np.flatnonzero(cop)
        A, B, n, s1, s2 = T1[k], T2[k], n1[k], S1[k], S2[k]
        h = np.zeros(len(k), dtype=bool)
        for i in range(3):
            h |= _in_triangle(A[:, i], B, n, eps) & ~_near_shared(A[:, i], s1, s2, eps)
            h |= _in_triangle(B[:, i], A, n, eps) & ~_near_shared(B[:, i], s1, s2, eps)
            for j in range(3):
                p, q = A[:, i], A[:, (i + 1) % 3]
                r, u = B[:, j], B[:, (j + 1) % 3]
                den = _dot(np.cross(q - p, u - r), n)
                lengths = np.linalg.norm(q - p, axis=1) + np.linalg.norm(u - r, axis=1)
                ok = np.abs(den) > eps * lengths          # not parallel
                den = np.where(ok, den, 1.0)
                s = _dot(np.cross(r - p, u - r), n) / den
                t = _dot(np.cross(r - p, q - p), n) / den
                X = p + s[:, None] * (q - p)
                h |= ok & (s >= 0) & (s <= 1) & (t >= 0) & (t <= 1) & ~_near_shared(X, s1, s2, eps)
        hit[k] |= h
    return hit


def triangles_intersect(T1, T2, eps=0.0):
    """Whether triangle T1[k] meets triangle T2[k], for k pairs (touching counts).

    Parameters
    ----------
    T1, T2 : array_like (k, 3, 3)
        Corners of the triangles of each pair.
    eps : float
        Distance below which points count as touching (0: exact up to rounding).

    Returns
    -------
    hit : (k,) bool
    """
    T1, T2 = np.asarray(T1, dtype=np.float64), np.asarray(T2, dtype=np.float64)
    none = np.full((len(T1), 3), np.nan)
    return _pair_hits(T1, T2, none, none, eps)


def _box_candidates(TA, TB, pad, upper_only):
    """Pairs (i, j) whose bounding boxes (grown by pad) overlap; i < j when upper_only."""
    loA, hiA = TA.min(axis=1) - pad, TA.max(axis=1) + pad
    loB, hiB = TB.min(axis=1), TB.max(axis=1)
    pairs = []
    step = max(1, _CHUNK // max(1, len(TB)))
    for s in range(0, len(TA), step):
        ov = ((loA[s:s + step, None] <= hiB[None])
              & (hiA[s:s + step, None] >= loB[None])).all(axis=2)
        if upper_only:
            ov &= np.arange(s, s + len(ov))[:, None] < np.arange(len(TB))[None]
        i, j = np.nonzero(ov)
        pairs.append(np.stack([i + s, j], axis=1))
    return np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)


def _shared_elements(FA, FB):
    """For k face pairs (k, 3) of the same mesh: the shared vertex ids (k, 3) padded with -1."""
    same = FA[:, :, None] == FB[:, None, :]                 # (k, 3, 3)
    shared = np.where(same.any(axis=2), FA, -1)
    return -np.sort(-shared, axis=1)                        # shared ids first, -1 last


def _default_eps(*Vs):
    return 1e-9 * max(cage_scale(np.concatenate([np.asarray(V, float) for V in Vs])), 1e-300)


def self_intersections(V, F, eps=None):
    """Pairs of triangles of ``(V, F)`` that intersect other than along what they share.

    Neighbouring triangles touch at their shared vertex or edge: that contact is ignored,
    any other contact (a fold, a crossing, a touch) is reported.

    Parameters
    ----------
    V : array_like (m, 3), F : array_like (t, 3) of int
        A triangle mesh.
    eps : float, optional
        Touching distance; default 1e-9 times the bounding-box diagonal.

    Returns
    -------
    pairs : list of (i, j) with i < j, indices into F.

    Examples
    --------
    >>> from cagelab.geometry.shapes import box_cage
    >>> self_intersections(*box_cage())
    []
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    eps = _default_eps(V) if eps is None else eps
    T = V[F]
    cand = _box_candidates(T, T, eps, upper_only=True)
    found = []
    step = max(1, _CHUNK // 50)
    for s in range(0, len(cand), step):
        c = cand[s:s + step]
        sh = _shared_elements(F[c[:, 0]], F[c[:, 1]])
        n_shared = (sh >= 0).sum(axis=1)
        keep = n_shared < 3                                  # identical triangles: reported below
        S1 = np.where((n_shared >= 1)[:, None], V[sh[:, 0]], np.nan)
        S2 = np.where((n_shared == 2)[:, None], V[sh[:, 1]], S1)
        hit = _pair_hits(T[c[:, 0]], T[c[:, 1]], S1, S2, eps) | ~keep
        found.extend(map(tuple, c[hit].tolist()))
    return found


def mesh_intersections(VA, FA, VB, FB, eps=None):
    """Pairs (i, j) such that triangle FA[i] of mesh A meets triangle FB[j] of mesh B.

    Use it to check that a cage does not cross the shape it encloses.

    Parameters
    ----------
    VA : array_like (ma, 3), FA : array_like (ta, 3) of int
        First mesh.
    VB : array_like (mb, 3), FB : array_like (tb, 3) of int
        Second mesh.
    eps : float, optional
        Touching distance; default 1e-9 times the bounding-box diagonal of both.

    Returns
    -------
    pairs : list of (i, j), i into FA, j into FB.
    """
    VA, VB = np.asarray(VA, dtype=np.float64), np.asarray(VB, dtype=np.float64)
    TA = VA[np.asarray(FA, dtype=np.int64)]
    TB = VB[np.asarray(FB, dtype=np.int64)]
    eps = _default_eps(VA, VB) if eps is None else eps
    cand = _box_candidates(TA, TB, eps, upper_only=False)
    found = []
    step = max(1, _CHUNK // 50)
    for s in range(0, len(cand), step):
        c = cand[s:s + step]
        none = np.full((len(c), 3), np.nan)
        hit = _pair_hits(TA[c[:, 0]], TB[c[:, 1]], none, none, eps)
        found.extend(map(tuple, c[hit].tolist()))
    return found
