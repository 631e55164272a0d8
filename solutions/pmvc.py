"""Chapter 3: positive mean value coordinates for closed triangle cages.

Lipman, Kopf, Cohen-Or and Levin (2007) keep the mean value integral of chapter 1 but let
each direction see only the *first* piece of cage along it:

    lambda_i(eta) = integral over S^2 of Gamma_i(x(omega)) / |x(omega) - eta| d omega,

normalised to sum to one, where ``x(omega)`` is the first point of the cage hit by the ray
from ``eta`` in the direction ``omega`` and ``Gamma_i`` is the hat function of cage vertex
``i``. The integrand is never negative, so neither are the coordinates; parts of the cage
hidden from ``eta`` get no weight at all, and a cage vertex gets zero exactly when all its
triangles are hidden (on a convex cage nothing is hidden: PMVC equal MVC, as global as they
are). There is no closed form: the integral is
approximated here by casting one ray through the centre of every pixel of a cube map
around ``eta`` and weighting each hit by the pixel's exact solid angle.

What ``resolution`` means: the cube map has ``resolution x resolution`` pixels on each of
its six faces, ``6 resolution**2`` rays per point. The error falls roughly like
``1 / resolution**2`` on convex cages and a little more slowly where the cage hides parts of
itself (the chapter measures both). The pixel centres come in opposite pairs, so the rays'
directions average to zero exactly; that is what makes linear reproduction hold to rounding
at every resolution (chapter 3 explains why).

The corrected method (:func:`corrected_positive_mean_value_coordinates`, exercise 3.6 is
its :func:`hidden_exits`) spends no ray where nothing is hidden: PMVC = MVC minus the
crossings after the first hit, which exist only in directions through a triangle seen from
its back; chapter 1's closed form gives MVC and the back triangles' entries exactly, and
only the exits beyond them are sampled, on pieces of the back triangles refined where the
exit may change. It equals MVC on convex cages to rounding and reproduces linear functions
to rounding at any resolution.

The exact method (:func:`exact_positive_mean_value_coordinates`, reference code at the end
of the module, not an exercise) samples nothing: each back triangle's shadow on a front
triangle is a convex spherical polygon, and the weights of any spherical polygon inside a
front triangle have chapter 1's closed form, so each front triangle's visible part is
weighted exactly.

Conventions: ``V`` (m, 3) cage vertices, ``F`` (t, 3) cage triangles (either orientation),
``P`` (n, 3) query points, strictly inside the cage. ``D`` (k, 3) are unit ray directions and
``A`` (k,) their solid angles.

Library calls you may not use in these exercises: ready-made ray casters or
intersectors (``trimesh.ray``, ``pyvista``'s ``ray_trace``, ``igl``'s ray functions, embree),
any ready-made mean value coordinates, and ``cagelab.fast.pmvc`` (the course's compiled
version of this module).
"""
from __future__ import annotations

import numpy as np

from cagelab.geometry.inside import require_inside
from cagelab.geometry.validate import CageError, as_cage, as_points, cage_scale, signed_volume

# Chapter 1's closed form, from the same implementation directory (yours, in exercises/).
from mvc import IN_PLANE_EPS, mean_value_coordinates, spherical_determinant, triangle_angles, triangle_weights

#: Default cube-map resolution: 32 x 32 pixels per face, 6144 rays per point.
RESOLUTION = 32

#: A ray hits a triangle when its barycentric coordinates are all >= -HIT_EPS: the small
#: margin makes a ray through an edge shared by two triangles hit at least one of them
#: (without it, rounding can let the ray slip through the crack between them).
HIT_EPS = 1e-12

#: Ray-triangle pairs tested at once: bounds the temporary memory (about 150 bytes a pair)
#: whatever the resolution and the size of the cage.
PAIRS_PER_CHUNK = 1 << 16


def _rectangle_solid_angle(x, y):
    """Signed solid angle, seen from the origin, of the rectangle [0, x] x [0, y] in the
    plane z = 1: ``atan(x y / sqrt(1 + x^2 + y^2))``. Arrays broadcast."""
    return np.arctan2(x * y, np.sqrt(1.0 + x * x + y * y))


def _check_resolution(resolution):
    """Raise :class:`CageError` unless ``resolution`` is a positive integer."""
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or resolution < 1:
        raise CageError(f"resolution must be a positive integer (pixels per side of a cube-map "
                        f"face), got {resolution!r}.")


# Exercise 3.1 (3 points): the directions and solid angles of a cube map
def cube_map_directions(resolution=RESOLUTION):
    """Ray directions through the pixel centres of a cube map, with each pixel's solid angle.

    The cube [-1, 1]^3 around the point has six faces; each is cut into ``r x r`` square
    pixels (``r = resolution``). Pixel ``(i, j)`` of the face ``x_a = +1`` or ``x_a = -1``
    (axis ``a``) has its centre at ``x_a = +-1``, ``x_{a+1} = g_i``, ``x_{a+2} = g_j``
    with ``g_i = (2 i + 1 - r) / r`` (axes cyclic). Its direction is that centre, normalised;
    its weight is the exact solid angle the pixel subtends at the cube's centre. Pixels near
    the cube's corners are seen obliquely and from farther away, so they subtend less than
    those at the faces' centres: equal weights would over-count the corners' directions.

    Parameters
    ----------
    resolution : int
        Pixels along each side of a face (>= 1).

    Returns
    -------
    D : (6 r^2, 3) float64
        Unit directions, face by face (axis 0, 1, 2, sign + then -), pixel ``(i, j)`` at
        row ``i r + j`` of its face.
    A : (6 r^2,) float64
        Solid angles of the pixels; they sum to 4 pi.

    Examples
    --------
    >>> D, A = cube_map_directions(1)          # one pixel per face: the six axis directions
    >>> D.shape, np.allclose(A, 4 * np.pi / 6)
    ((6, 3), True)

    Hint: the rectangle [0, x] x [0, y] of the plane z = 1 subtends the solid angle
    ``atan(x y / sqrt(1 + x^2 + y^2))`` at the origin (:func:`_rectangle_solid_angle`);
    a pixel's solid angle is a signed combination of its four corners' values.
    """
    _check_resolution(resolution)
    ### BEGIN SOLUTION
    r = int(resolution)
    # Integer numerators first: g_{r-1-i} = -g_i exactly, so every direction's opposite is
    # in the set, bit for bit.
    edges = (2.0 * np.arange(r + 1) - r) / r                 # pixel borders, -1 .. 1
    centres = (2.0 * np.arange(r) + 1 - r) / r
    x0, x1 = edges[:-1, None], edges[1:, None]
    y0, y1 = edges[None, :-1], edges[None, 1:]
    pixel = (_rectangle_solid_angle(x1, y1) - _rectangle_solid_angle(x0, y1)
             - _rectangle_solid_angle(x1, y0) + _rectangle_solid_angle(x0, y0)).ravel()
    X, Y = (a.ravel() for a in np.meshgrid(centres, centres, indexing="ij"))
    D = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            face = np.empty((r * r, 3))
            face[:, axis] = sign
            face[:, (axis + 1) % 3] = X
            face[:, (axis + 2) % 3] = Y
            D.append(face)
    D = np.concatenate(D)
    D /= np.sqrt(np.einsum("kx,kx->k", D, D))[:, None]
    return D, np.tile(pixel, 6)
    ### END SOLUTION


# Exercise 3.2 (5 points): the first triangle a ray hits
def first_hit(origin, D, V, F):
    """The visibility of the cage from ``origin``: the first triangle along each ray.

    Along the ray ``origin + rho D[k]`` (``rho > 0``) find the nearest intersection with a cage
    triangle. A triangle counts as hit when all three barycentric coordinates of the
    intersection are ``>= -HIT_EPS``, so that a ray through a shared edge or vertex always
    hits; among equally near hits (an edge, a vertex) any one will do, since they are the
    same point. Rays parallel to a triangle's plane do not hit it.

    Parameters
    ----------
    origin : (3,) float64
        Where the rays start (a query point).
    D : (k, 3) float64
        Unit ray directions.
    V : (m, 3) float64
        Cage vertices.
    F : (t, 3) int64
        Cage triangles.

    Returns
    -------
    tri : (k,) int64
        Index into ``F`` of the first triangle hit, -1 where the ray hits nothing.
    dist : (k,) float64
        Distance from ``origin`` to the hit, ``inf`` where nothing is hit.
    B : (k, 3) float64
        Barycentric coordinates of the hit with respect to the corners ``F[tri]``:
        non-negative, summing to one, ``B[k] @ V[F[tri[k]]] = origin + dist[k] D[k]``;
        zeros where nothing is hit.

    Hint: Moller and Trumbore's test solves
    ``origin + rho d = v_0 + beta_1 (v_1 - v_0) + beta_2 (v_2 - v_0)`` (``d = D[k]``, the
    triangle's corners ``v_0, v_1, v_2``) for ``(rho, beta_1, beta_2)`` by Cramer's rule, with
    ``e1 = v_1 - v_0``, ``e2 = v_2 - v_0``, ``q = (origin - v_0) x e1``: ``det = (d x e2) . e1``,
    ``beta_1 = (d x e2) . (origin - v_0) / det``, ``beta_2 = d . q / det``,
    ``rho = e2 . q / det``; the hit's barycentric coordinates are
    ``(1 - beta_1 - beta_2, beta_1, beta_2)``. Test all rays against all triangles at once in
    chunks of rays (broadcasting (k, 1, 3) against (1, t, 3)), keep the smallest ``rho > 0``
    per ray. Clip the tolerated tiny negative coordinates to zero and renormalise.
    """
    ### BEGIN SOLUTION
    a = V[F[:, 0]]
    e1, e2 = V[F[:, 1]] - a, V[F[:, 2]] - a                # (t, 3)
    s0 = origin - a                                        # (t, 3)
    q = np.cross(s0, e1)                                   # (t, 3), the same for every ray
    e2_q = np.einsum("tx,tx->t", e2, q)
    k = len(D)
    tri = np.full(k, -1, dtype=np.int64)
    dist = np.full(k, np.inf)
    B = np.zeros((k, 3))
    step = max(1, PAIRS_PER_CHUNK // len(F))
    for start in range(0, k, step):
        rays = slice(start, min(start + step, k))
        d = D[rays]
        p = np.cross(d[:, None, :], e2[None, :, :])           # (c, t, 3)
        det = np.einsum("ctx,tx->ct", p, e1)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.einsum("ctx,tx->ct", p, s0) / det
            v = (d @ q.T) / det
            s = e2_q / det
            # (NaN and inf from det = 0, a ray parallel to the plane, fail every comparison.)
            hit = (u >= -HIT_EPS) & (v >= -HIT_EPS) & (u + v <= 1.0 + HIT_EPS) & (s > 0.0)
        s = np.where(hit, s, np.inf)
        nearest = s.argmin(axis=1)                           # the first of equal distances
        rows = np.arange(len(d))
        found = np.isfinite(s[rows, nearest])
        uu, vv = u[rows, nearest], v[rows, nearest]
        b = np.clip(np.stack([1.0 - uu - vv, uu, vv], axis=1), 0.0, None)
        tri[rays] = np.where(found, nearest, -1)
        dist[rays] = s[rows, nearest]
        B[rays] = np.where(found[:, None], b / b.sum(axis=1, keepdims=True), 0.0)
    return tri, dist, B
    ### END SOLUTION


# Exercise 3.3 (2 points): what one visible sample contributes
def sample_weights(dist, B, A):
    """The integrand of each sample, times its solid angle, for the hit triangle's corners.

    A sample is a ray of solid angle ``A[k]`` whose first hit lies at distance ``dist[k]``
    with barycentric coordinates ``B[k]``. The hat functions at the hit are ``B[k]`` on the
    hit triangle's three corners (and zero on every other cage vertex), so the sample adds
    ``A[k] B[k, j] / dist[k]`` to the integral of corner ``j``. A ray that hits nothing
    (``dist = inf``, ``B = 0``) adds nothing.

    Parameters
    ----------
    dist : (k,) float64
        Distances to the first hits (> 0, ``inf`` for no hit).
    B : (k, 3) float64
        Barycentric coordinates of the hits.
    A : (k,) float64
        Solid angles of the samples.

    Returns
    -------
    C : (k, 3) float64
        Contribution of each sample to each corner of its triangle (never negative, never
        NaN).
    """
    ### BEGIN SOLUTION
    return (A / dist)[:, None] * B
    ### END SOLUTION


# Exercise 3.4 (2 points): adding the samples up per cage vertex
def accumulate(tri, C, F, m):
    """Sum the samples' corner contributions per cage vertex.

    Parameters
    ----------
    tri : (k,) int64
        The triangle each sample hit (-1 for none: such samples are ignored).
    C : (k, 3) float64
        Their contributions to the corners ``F[tri]`` (:func:`sample_weights`).
    F : (t, 3) int64
        Cage triangles.
    m : int
        Number of cage vertices.

    Returns
    -------
    w : (m,) float64
        ``w[i]`` = sum of the contributions of every sample whose hit triangle has ``i``
        as a corner; zero for the vertices no ray sees.

    Hint: ``np.bincount`` with ``weights`` and ``minlength`` adds up values per index.
    """
    ### BEGIN SOLUTION
    seen = tri >= 0                               # F[-1] would be the last triangle
    corners = F[tri[seen]].ravel()                # (3 k',) vertex of each contribution
    return np.bincount(corners, weights=C[seen].ravel(), minlength=m).astype(np.float64)
    ### END SOLUTION


# Exercise 3.5 (6 points): the coordinates of many points
def positive_mean_value_coordinates(P, V, F, resolution=RESOLUTION):
    """Positive mean value coordinates of points inside a closed triangle cage.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, strictly inside the cage.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles (closed, manifold, consistently oriented; either orientation).
    resolution : int
        Pixels per side of each cube-map face (:func:`cube_map_directions`): ``6
        resolution**2`` rays per point. At the default, 32, the weights of points inside
        the ant's cage are within 1e-4 (median) to 1.6e-3 (worst of 3000 points) of a
        computation at resolution 128 (``benchmarks/bench_pmvc.py``).

    Returns
    -------
    W : (n, m) float64
        ``W[p, i] >= 0`` is the coordinate of point ``p`` for cage vertex ``i``; each row
        sums to one and ``W @ V`` reproduces ``P`` to rounding.

    Raises
    ------
    CageError
        For a point that is not inside the cage, a bad cage (open, non-manifold,
        inconsistently oriented, degenerate), arrays of the wrong shape or dtype or holding
        NaN, and a resolution that is not a positive integer.

    Examples
    --------
    >>> from cagelab import box_cage
    >>> V, F = box_cage()
    >>> W = positive_mean_value_coordinates([[0.2, 0.3, 0.4]], V, F, resolution=8)
    >>> bool((W >= 0).all()), np.allclose(W @ V, [[0.2, 0.3, 0.4]])
    (True, True)

    Hint: the same rays serve every point: build them once. Per point, the first hits give
    the samples, the samples' weights are added per vertex, and the sum is normalised.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=False)
    _check_resolution(resolution)
    # PMVC are defined inside only: a ray from outside may miss the cage, and a point on
    # the cage would see its own face at distance zero.
    require_inside(P, V, F, "Positive mean value coordinates")
    ### BEGIN SOLUTION
    D, A = cube_map_directions(resolution)
    W = np.empty((len(P), len(V)))
    for p, eta in enumerate(P):
        tri, dist, B = first_hit(eta, D, V, F)
        w = accumulate(tri, sample_weights(dist, B, A), F, len(V))
        W[p] = w / w.sum()
    return W
    ### END SOLUTION


# ----------------------------------------------------------------------------------------
# Exact where nothing is hidden: chapter 1's closed form minus a sampled correction.
#
# Along a ray from a point inside a closed cage the crossings alternate: leave (the first
# hit), enter, leave, ... MVC add them all with their signs (+ leaving through a triangle
# seen from its inner side, - entering through one seen from its outer, "back", side);
# PMVC keep the first. So PMVC = MVC - correction, the correction being the crossings after
# the first. Each of them is either an entry through a back triangle b (the whole of b's
# closed-form weight: every ray through b enters there) or the exit that follows such an
# entry: the nearest front triangle beyond b along the ray. Only those exits are sampled,
# and only over the back triangles' directions.

#: Default of the corrected method: the directions of the back triangles are cut into
#: spherical triangles no larger than a pixel of a cube map at this resolution, but only
#: where the exit beyond them may change (more than one candidate triangle).
CORRECTION_RESOLUTION = 64

#: Deepest subdivision of a back triangle (4**MAX_DEPTH pieces at most).
MAX_DEPTH = 12

#: An exit must lie beyond the back triangle's plane by this fraction of the distance (it
#: keeps the back triangle itself and its neighbours, met at the same point, out).
BEYOND = 1e-9

#: Margin of the test that a front triangle cannot be seen through a piece (radians).
SEPARATION_EPS = 1e-12


def spherical_mean_vector(C):
    """The integral of the unit vector omega over the spherical triangle that the corners
    C subtend at the origin: ``m = sign(det) / 2 sum_j theta_j n_j``, with ``theta_j`` the
    angle between corners j and j + 1 and ``n_j`` the unit normal of their great circle.

    Parameters
    ----------
    C : (..., 3, 3) float64
        Corners relative to the origin (axis -2: corner), any lengths.

    Returns
    -------
    m : (..., 3) float64
        Points into the spherical triangle; ``|m|`` is a little less than its solid angle.
    """
    U = C / np.sqrt(np.einsum("...kx,...kx->...k", C, C))[..., None]
    a, b = U, np.roll(U, -1, axis=-2)                                   # edges j -> j + 1
    theta = 2.0 * np.arctan2(np.sqrt(np.einsum("...kx,...kx->...k", a - b, a - b)),
                             np.sqrt(np.einsum("...kx,...kx->...k", a + b, a + b)))
    n = np.cross(a, b)
    n /= np.sqrt(np.einsum("...kx,...kx->...k", n, n))[..., None]
    det = np.einsum("...x,...x->...", U[..., 0, :], np.cross(U[..., 1, :], U[..., 2, :]))
    return 0.5 * np.sign(det)[..., None] * np.einsum("...k,...kx->...x", theta, n)


def _solid_angle(C):
    """Unsigned solid angle (van Oosterom and Strackee) of the triangle C (3, 3) seen from
    the origin."""
    a, b, c = C
    la, lb, lc = np.linalg.norm(C, axis=1)
    det = a @ np.cross(b, c)
    return abs(2.0 * np.arctan2(det, la * lb * lc + (a @ b) * lc + (b @ c) * la + (c @ a) * lb))


def _separated(C, G):
    """True when the cones from the origin through the triangles C (3, 3) and G (3, 3) do
    not overlap: all corners of one lie outside an edge plane of the other, by more than
    SEPARATION_EPS (in angle). Touching cones (a shared edge) are not separated, so that
    rounding cannot decide."""
    for X, Y in ((C, G), (G, C)):
        inner = np.sign(Y[0] @ np.cross(Y[1], Y[2]))
        X = X / np.linalg.norm(X, axis=1, keepdims=True)
        for j in range(3):
            g = np.cross(Y[j], Y[(j + 1) % 3]) * inner            # points into Y's cone
            if (X @ (g / np.linalg.norm(g)) < -SEPARATION_EPS).all():
                return True
    return False


def _split(C):
    """The four halves-of-edges children of the triangle C (3, 3): (4, 3, 3)."""
    a, b, c = C
    ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
    return np.array([[a, ab, ca], [ab, b, bc], [ca, bc, c], [bc, ca, ab]])


def _exit_sample(C, n_b, h_b, E_front):
    """One sample of the exit beyond a back triangle, through the piece C (3, 3) of it.

    The ray goes along the piece's mean vector m, the sample weighs |m|: for a piece whose
    rays all leave through one front triangle f this is exact, since then
    ``sum_i (integral of Gamma_i / rho) (v_i - eta) = integral of omega = m`` has the
    solution ``|m| Gamma(x) / rho`` (x the hit). n_b (3,), h_b: the back triangle's plane
    ``x . n_b = h_b``. E_front (c, 3, 3): the candidate front triangles (corners minus the
    point). Returns (index into E_front or -1, the three corner weights (3,))."""
    m = spherical_mean_vector(C)
    weight = np.linalg.norm(m)
    d = m / weight
    start = h_b / (d @ n_b) * (1.0 + BEYOND)                 # past the back triangle
    a, e1, e2 = E_front[:, 0], E_front[:, 1] - E_front[:, 0], E_front[:, 2] - E_front[:, 0]
    p = np.cross(d, e2)                                       # Moller-Trumbore, as first_hit
    det = np.einsum("cx,cx->c", p, e1)
    q = np.cross(-a, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.einsum("cx,cx->c", p, -a) / det
        v = (q @ d) / det
        s = np.einsum("cx,cx->c", e2, q) / det
        through = (u >= -HIT_EPS) & (v >= -HIT_EPS) & (u + v <= 1.0 + HIT_EPS) & (s > start)
    if not through.any():
        return -1, np.zeros(3)
    s = np.where(through, s, np.inf)
    k = int(s.argmin())
    b = np.clip([1.0 - u[k] - v[k], u[k], v[k]], 0.0, None)
    return k, 2.0 * weight / s[k] * b / b.sum()       # 2: chapter 1's weights are twice the integral


# Exercise 3.6 (2 points): the exits hidden behind the back triangles
def hidden_exits(eta, V, F, facing, resolution=CORRECTION_RESOLUTION):
    """The weight of every exit that follows a re-entry, per cage vertex, in chapter 1's
    scale (twice the integral of ``Gamma_i / rho`` over the directions).

    For each back triangle b (``facing == -1``), every direction through it enters the cage
    at b and leaves again at the nearest front triangle beyond b. Cut b into pieces, four
    at a time (halving its edges), while more than one front triangle beyond b may be seen
    through the piece and the piece is larger than a pixel of a cube map of ``resolution``
    (solid angle ``4 pi / (6 resolution^2)``); then take one sample per piece
    (:func:`_exit_sample`). Where a single front triangle lies behind a piece the sample is
    exact, so the samples gather along the edges and the hidden parts of the cage.

    Parameters
    ----------
    eta : (3,) float64
        The point, inside the cage.
    V : (m, 3) float64
        Cage vertices.
    F : (t, 3) int64
        Cage triangles.
    facing : (t,) int
        +1 for the triangles whose inner side faces ``eta`` (front), -1 for those seen from
        their outer side (back), 0 for those whose plane holds ``eta``.
    resolution : int
        The smallest pieces are about a cube-map pixel of this resolution.

    Returns
    -------
    X : (m,) float64
        Non-negative; ``sum_i X_i (v_i - eta)`` is twice the sum of the back triangles'
        mean vectors (each piece's sample carries its mean vector exactly).
    """
    _check_resolution(resolution)
    ### BEGIN SOLUTION
    E = V[F] - eta                                            # (t, 3, 3)
    cell = 4.0 * np.pi / (6.0 * resolution**2)
    fronts = np.flatnonzero(facing > 0)
    X = np.zeros(len(V))
    for b in np.flatnonzero(facing < 0):
        n_b = np.cross(E[b, 1] - E[b, 0], E[b, 2] - E[b, 0])
        h_b = E[b, 0] @ n_b                                   # the plane x . n_b = h_b
        # A front triangle wholly on the point's side of b's plane is in front of b.
        beyond = fronts[((E[fronts] @ n_b) / h_b > 1.0 + BEYOND).any(axis=1)]
        stack = [(E[b], beyond, 0)]
        while stack:
            C, candidates, depth = stack.pop()
            candidates = np.array([f for f in candidates if not _separated(C, E[f])], dtype=np.int64)
            if len(candidates) == 0:
                continue
            if len(candidates) > 1 and depth < MAX_DEPTH and _solid_angle(C) > cell:
                stack += [(child, candidates, depth + 1) for child in _split(C)]
                continue
            k, w = _exit_sample(C, n_b, h_b, E[candidates])
            if k >= 0:
                X[F[candidates[k]]] += w
    return X
    ### END SOLUTION


def _restore_linear_precision(w, X):
    """Scale the non-negative weights w (m,) by ``exp(lambda . X_i)`` so that
    ``sum_i w_i X_i = 0`` again (X (m, 3): the vertices minus the point, over the cage's
    size); Newton's method on the convex function ``sum_i w_i exp(lambda . X_i)``. Zeros stay
    zero and nothing turns negative. Returns (m,)."""
    lam = np.zeros(3)
    for _ in range(30):
        e = w * np.exp(X @ lam)
        g = e @ X
        if np.abs(g).max() <= 1e-15 * e.sum():
            break
        lam -= np.linalg.solve((X.T * e) @ X, g)
    return w * np.exp(X @ lam)


def corrected_positive_mean_value_coordinates(P, V, F, resolution=CORRECTION_RESOLUTION):
    """Positive mean value coordinates as chapter 1's closed form minus a correction.

    Per point: the closed-form weights of every triangle (chapter 1); the correction is the
    crossings after the first hit, that is the back triangles' own (negative) weights plus
    the exits beyond them (:func:`hidden_exits`, the only sampled part). Where the sampling
    leaves a hidden vertex a little below zero it is set to zero, and the weights are then
    tilted back to reproduce linear functions exactly (:func:`_restore_linear_precision`);
    last, they are normalised. From inside a convex cage there is no back triangle: the
    result is MVC, to rounding.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, strictly inside the cage.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles (closed, manifold, consistently oriented; either orientation).
    resolution : int
        Finest pieces of the back triangles: about a cube-map pixel of this resolution
        (default 64; on the ant's cage the worst error against a converged reference is
        measured by ``benchmarks/bench_pmvc.py``).

    Returns
    -------
    W : (n, m) float64
        Non-negative, rows summing to one, ``W @ V = P`` to rounding.

    Raises
    ------
    CageError
        As :func:`positive_mean_value_coordinates`.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=False)
    _check_resolution(resolution)
    require_inside(P, V, F, "Positive mean value coordinates")
    orientation = 1.0 if signed_volume(V, F) > 0 else -1.0
    size = cage_scale(V)
    W = np.empty((len(P), len(V)))
    for p, eta in enumerate(P):
        E = V[F] - eta                                            # (t, 3, 3)
        d = np.sqrt(np.einsum("tkx,tkx->tk", E, E))
        U = E / d[..., None]
        # chapter 1's signed weights, in an outward cage's convention (front triangles > 0)
        w = orientation * triangle_weights(d, U, triangle_angles(U))     # (t, 3)
        det = orientation * spherical_determinant(U)
        facing = np.where(det > IN_PLANE_EPS, 1, np.where(det < -IN_PLANE_EPS, -1, 0))
        closed_form = np.bincount(F.ravel(), weights=w.ravel(), minlength=len(V))
        back = facing < 0
        entries = np.bincount(F[back].ravel(), weights=w[back].ravel(), minlength=len(V))
        correction = entries + hidden_exits(eta, V, F, facing, resolution)
        row = closed_form - correction
        if (row < 0.0).any():
            row = _restore_linear_precision(np.maximum(row, 0.0), (V - eta) / size)
        W[p] = row / row.sum()
    return W


# ----------------------------------------------------------------------------------------
# Exact, with no sampling at all (reference code, not an exercise).
#
# A front triangle f is hidden in the direction omega exactly when some back triangle b
# is nearer along omega (the crossing just before a hidden exit is an entry). Where the
# cones of b and f overlap, "b nearer" is one great circle's half-space: on a plane with
# unit normal n at signed distance d from the point, 1 / rho = omega . n / d, so b is
# nearer where omega . g > 0 with g = n_b / d_b - n_f / d_f. Each b's shadow on f is then
# a convex spherical polygon (f's cone cut by b's three edge planes and by g). Taking the
# shadows away from f one after the other (Sutherland-Hodgman, keeping what lies outside
# each) leaves convex pieces. The weights of any region R of f's cone are exactly
# M_f^-T m(R), where M_f has the rows v_i - eta and m(R) is the integral of omega over R
# (sum_i w_i (v_i - eta) = m(R), the mean-vector form of chapter 1), and for a spherical
# polygon m(R) = 1/2 sum over its edges of angle times unit great-circle normal: the same
# edge formula as chapter 1's triangles. So PMVC come out in closed form: each front
# triangle's weights M_f^-T (m(f) - m(hidden part of f)).

#: A piece whose corners all lie within CLIP_EPS of a great circle, on one side, is not
#: split by it (slivers of that angular width change no weight measurably).
CLIP_EPS = 1e-14


def polygon_mean_vector(C, sign):
    """The integral of omega over the convex spherical polygon with corners C (k, 3)
    (directions, any lengths, in order): ``sign / 2 sum_j theta_j n_j``, theta_j the angle
    from corner j to j + 1 and n_j the unit normal of their great circle; ``sign`` is the
    sign of the polygon's orientation (+1 when ``det[c_0, c_1, c_2] > 0``). Edges of zero
    length add nothing. Returns (3,)."""
    a, b = C, np.roll(C, -1, axis=0)
    n = np.cross(a, b)
    length = np.sqrt(np.einsum("kx,kx->k", n, n))
    keep = length > 0.0
    theta = np.arctan2(length[keep], np.einsum("kx,kx->k", a[keep], b[keep]))
    return 0.5 * sign * ((theta / length[keep]) @ n[keep])


def split_by_great_circle(C, h):
    """Cut the convex spherical polygon C (k, 3) by the great circle of normal h (3,):
    (inner, outer), the corners of its parts with omega . h >= 0 and < 0 (None for an
    empty part), the orientation kept. A polygon within CLIP_EPS of one side is not cut."""
    f = C @ h
    if f.min() >= -CLIP_EPS:
        return C, None
    if f.max() <= CLIP_EPS:
        return None, C
    inner, outer = [], []
    for j in range(len(C)):
        a, b, fa, fb = C[j - 1], C[j], f[j - 1], f[j]           # the edge from j - 1 to j
        if (fa >= 0.0) != (fb >= 0.0):
            x = a + fa / (fa - fb) * (b - a)                     # on the great circle
            inner.append(x)
            outer.append(x)
        (inner if fb >= 0.0 else outer).append(b)
    return np.array(inner), np.array(outer)


def hidden_mean_vector(f, backs, U, nd, sign):
    """The integral of omega over the part of the front triangle f that the back
    triangles ``backs`` hide, and the number of visible pieces left (0: f is wholly
    hidden). U (t, 3, 3): the triangles' corner directions; nd (t, 3): their plane normals
    over their signed distances (``1 / rho = omega . nd``); sign: the orientation of the
    fronts' corners. Returns ((3,), int)."""
    pieces, hidden = [U[f]], np.zeros(3)
    for b in backs:
        g = nd[b] - nd[f]
        if not np.any(g):
            continue
        # b's shadow: b nearer (g), inside b's three edge planes (inward unit normals)
        edges = np.cross(U[b], np.roll(U[b], -1, axis=0))
        edges *= np.sign(np.linalg.det(U[b])) / np.linalg.norm(edges, axis=1, keepdims=True)
        circles = [g / np.linalg.norm(g), *edges]
        kept = []
        for piece in pieces:
            rest, outside = piece, []
            for h in circles:
                rest, out = split_by_great_circle(rest, h)
                if out is not None:
                    outside.append(out)
                if rest is None:
                    break
            if rest is None:
                kept.append(piece)                 # outside the shadow: stays whole
            else:
                kept += outside                    # what lies outside the shadow stays
                hidden += polygon_mean_vector(rest, sign)
        pieces = kept
        if not pieces:
            break
    return hidden, len(pieces)


#: A point whose unit directions to a triangle's corners have a triple product below this
#: (about its distance to the plane over theirs), with the triangle around it, lies on the
#: triangle: rounding alone puts a face's centroid 1e-15 off its plane.
ON_TRIANGLE_DET = 1e-14


def _on_triangle(det, U):
    """The first triangle the point lies on, or -1: the triple product det (t,) of its unit
    directions U (t, 3, 3) to the corners about 0 and the triangle around the point (the
    solid-angle formula's denominator, 1 plus the corners' cosines, not positive; a
    corner at the point makes both NaN)."""
    den = 1.0 + np.einsum("tx,tx->t", U[:, 0], U[:, 1]) + np.einsum("tx,tx->t", U[:, 1], U[:, 2]) \
        + np.einsum("tx,tx->t", U[:, 2], U[:, 0])
    on = np.flatnonzero(~((np.abs(det) > ON_TRIANGLE_DET) | (den > 0.0)))
    return int(on[0]) if len(on) else -1


def exact_positive_mean_value_coordinates(P, V, F):
    """Positive mean value coordinates in closed form: every front triangle's weights for
    the directions in which it is the first hit, with no sampling.

    Per point: the triangles seen from their inner side (front) and from their outer side
    (back); each front triangle's visible part is its spherical triangle minus the
    shadows of the back triangles nearer than it (:func:`hidden_mean_vector`), and its
    weights are ``M_f^-T m(visible part)``. Weights that rounding leaves a hair below zero
    are set to zero; where something is hidden the weights are tilted back to reproduce
    linear functions exactly (:func:`_restore_linear_precision`, a change of rounding size);
    last, they are normalised. From inside a convex cage nothing is hidden: MVC, to
    rounding. A point on a triangle or a vertex (that the inside check lets through by
    rounding) gets chapter 1's weights there, the interpolation that is PMVC's limit.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, strictly inside the cage.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles (closed, manifold, consistently oriented; either orientation).

    Returns
    -------
    W : (n, m) float64
        Non-negative, rows summing to one, ``W @ V = P`` to rounding.

    Raises
    ------
    CageError
        As :func:`positive_mean_value_coordinates`.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=False)
    require_inside(P, V, F, "Positive mean value coordinates")
    orientation = 1.0 if signed_volume(V, F) > 0 else -1.0
    N = orientation * np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N /= np.linalg.norm(N, axis=1, keepdims=True)                 # unit, outward
    size = cage_scale(V)
    W = np.empty((len(P), len(V)))
    for p, eta in enumerate(P):
        E = V[F] - eta                                            # (t, 3, 3)
        U = E / np.sqrt(np.einsum("tkx,tkx->tk", E, E))[..., None]
        dist = np.einsum("tx,tx->t", E[:, 0], N)                  # > 0: eta on the inner side
        det = orientation * spherical_determinant(U)
        on = _on_triangle(det, U)
        if on >= 0:                   # on the cage: chapter 1's interpolation, PMVC's limit
            W[p] = mean_value_coordinates(eta[None], V, F)[0]
            continue
        facing = np.where(det > IN_PLANE_EPS, 1, np.where(det < -IN_PLANE_EPS, -1, 0))
        facing[facing * dist <= 0.0] = 0                          # edge-on, up to rounding
        nd = N / np.where(facing != 0, dist, 1.0)[:, None]
        fronts, backs = np.flatnonzero(facing > 0), np.flatnonzero(facing < 0)
        # b may hide part of f only if "b nearer" holds at a corner of each (a cheap
        # necessary condition for all pairs at once; the clipping decides exactly).
        G = nd[backs][:, None, :] - nd[fronts][None, :, :]        # (backs, fronts, 3)
        on_f = np.einsum("bfx,fkx->bfk", G, U[fronts]).max(axis=2) > CLIP_EPS
        on_b = np.einsum("bfx,bkx->bfk", G, U[backs]).max(axis=2) > CLIP_EPS
        maybe = on_f & on_b
        row = np.zeros(len(V))
        for i, f in enumerate(fronts):
            m = spherical_mean_vector(E[f])
            hiders = [b for b in backs[maybe[:, i]] if not _separated(E[f], E[b])]
            if hiders:
                hidden, left = hidden_mean_vector(f, hiders, U, nd, orientation)
                if left == 0:
                    continue                                       # wholly hidden
                m = m - hidden
            row[F[f]] += np.maximum(np.linalg.solve(E[f].T, m), 0.0)   # M_f^T w = m
        if len(backs):
            row = _restore_linear_precision(row, (V - eta) / size)
        W[p] = row / row.sum()
    return W
