# Generated from solutions/ by `cagelab sync`: do not edit by hand.
# Fill in the stubs (search for NotImplementedError), then run `cagelab check`.
"""Chapter 1: mean value coordinates for closed triangle cages.

The closed form of Ju, Schaefer and Warren (2005). For a query point ``eta`` every cage
triangle is projected onto the unit sphere around ``eta``; the weight of a cage vertex
is the integral, over that spherical triangle, of the vertex's hat function divided by
the distance to the cage. Summing the triangles and normalising gives coordinates that

* sum to one and reproduce linear functions, inside and outside the cage,
* interpolate the hat functions on the cage (barycentric coordinates on each face),
* are smooth away from the cage, but can be negative inside a non-convex cage.

Conventions: ``V`` (m, 3) cage vertices, ``F`` (t, 3) cage triangles (the orientation does
not matter for MVC), ``P`` (n, 3) query points. Arrays of one triangle's corners put the
corner on the last-but-one axis: ``U[..., i, :]`` is the unit vector towards corner ``i``.
Corner indices are cyclic: ``i + 1`` and ``i - 1`` are taken mod 3.

Library calls you may not use in these exercises: ``igl.mean_value_coordinates`` or any
other ready-made MVC implementation.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from cagelab.geometry.validate import as_cage, as_points, cage_scale, CageError

# Cyclic neighbours of corner i: NEXT[i] = i + 1, PREV[i] = i - 1 (mod 3).
NEXT = np.array([1, 2, 0])
PREV = np.array([2, 0, 1])

#: Thresholds of the degenerate cases. The angles are dimensionless; the vertex
#: tolerance is relative to the cage's bounding-box diagonal.
ON_TRIANGLE_EPS = 1e-12
IN_PLANE_EPS = 1e-15
ON_VERTEX_EPS = 1e-12
#: The far field: a triangle whose longest edge is below FAR_RATIO times the distance to
#: its nearest corner (seen under less than about 30 degrees) is integrated with a Gauss
#: rule instead of the closed form (see _mvc_chunk). The test is geometric on purpose: far
#: away the closed form is too inaccurate to tell, from its own weights, where it is
#: inaccurate.
FAR_RATIO = 0.5
#: The Gauss rule's order (order x order nodes) by the same ratio, longest edge / nearest
#: corner's distance: a triangle takes the order of the first bound its ratio is below.
#: The smaller the triangle looks, the smoother its integrand and the fewer nodes it needs:
#: each order is the lowest whose error just below its bound is at the rounding floor
#: (that of orders 10 and 12). Order 8 is skipped: numpy's Gauss-Legendre nodes give its
#: rule a first moment 2.2e-16 off 1/3, about twice the others' median error at any ratio.
#: Measured on 300 random triangles per ratio against Ju et al.'s closed form in 60-digit
#: arithmetic (mpmath); relative error max|w - exact| / max|exact|, median / 99th percentile,
#: this table then the former fixed order 10:
#:   ratio 0.5 (order 10)  4.2e-16 / 3.6e-15    4.2e-16 / 3.8e-15
#:   ratio 0.4 (order 9)   4.3e-16 / 2.3e-15    4.6e-16 / 2.9e-15
#:   ratio 0.25 (order 9)  4.2e-16 / 2.4e-15    4.5e-16 / 2.0e-15
#:   ratio 0.15 (order 7)  3.4e-16 / 2.6e-15    4.9e-16 / 2.8e-15
#:   ratio 0.1 (order 6)   2.9e-16 / 4.0e-15    4.3e-16 / 2.1e-15
#:   ratio 0.02 (order 5)  3.3e-16 / 2.8e-15    4.4e-16 / 3.0e-15
#:   ratio 0.01 (order 4)  4.5e-16 / 4.9e-15    4.5e-16 / 3.3e-15
#:   ratio 1e-6 (order 4)  4.2e-16 / 6.9e-15    4.9e-16 / 5.9e-15
#: (1e-3, 1e-4, 1e-5 alike). One order less is worse just below each bound: 3 to 100 times
#: in the median (order 6 at 0.15: 1.5e-15, order 4 at 0.02: 7.0e-15, order 5 at 0.1:
#: 4.7e-14), and order 9 at 0.5 in the tail (99th percentile 3.4e-15 and 7.1e-15 in two
#: samples, order 12 2.1e-15 and 4.2e-15).
FAR_ORDERS = ((0.01, 4), (0.02, 5), (0.1, 6), (0.15, 7), (0.4, 9), (FAR_RATIO, 10))

#: Point-triangle pairs processed at once: bounds the temporary memory (about 200 bytes
#: a pair) whatever the number of points.
PAIRS_PER_CHUNK = 1 << 17


def _norm(X):
    """Euclidean norm along the last axis: (..., 3) -> (...)."""
    return np.sqrt(np.einsum("...k,...k->...", X, X))


def spherical_determinant(U):
    """``det[u_0, u_1, u_2] = u_0 . (u_1 x u_2)`` for U (..., 3, 3) -> (...).

    Positive when the point is on the inner side of the triangle (the side its outward
    normal points away from, for corners counter-clockwise seen from outside), negative
    on the outer side, zero in the triangle's plane."""
    return np.einsum("...k,...k->...", U[..., 0, :], np.cross(U[..., 1, :], U[..., 2, :]))


# Exercise 1.1 (2 points): the angles a triangle subtends at the query point
def triangle_angles(U):
    """Angles subtended at the query point by the three edges of a triangle.

    ``theta[..., i]`` is the angle between the directions towards corners ``i + 1`` and
    ``i - 1``: the length of the arc opposite corner ``i`` of the spherical triangle.
    In the lecture, ``theta_i = 2 asin(l_i / 2)`` with the chord ``l_i = |u_{i+1} - u_{i-1}|``.

    Parameters
    ----------
    U : (..., 3, 3) float64
        Unit vectors from the query point towards the triangle's corners
        (axis -2: corner, axis -1: x, y, z).

    Returns
    -------
    theta : (..., 3) float64
        Angles in [0, pi].

    Examples
    --------
    >>> U = np.eye(3)[None]          # corners along the three axes
    >>> np.allclose(triangle_angles(U), np.pi / 2)
    True

    Hint: ``asin`` is badly conditioned near 1, so ``2 asin(l/2)`` loses half the digits
    when an edge is seen under nearly 180 degrees. With ``l = |a - b| = 2 sin(theta/2)``
    and ``|a + b| = 2 cos(theta/2)``, ``theta = 2 atan2(|a - b|, |a + b|)`` is accurate
    everywhere.
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 1.1 (triangle_angles): the angles a triangle subtends at the query point")


# Exercise 1.2 (4 points): one triangle's weights for a point off the triangle
def triangle_weights(d, U, theta):
    """Unnormalised mean value weights of one triangle's corners (point off the triangle).

    Ju et al. give, for corner ``i``,
    ``w_i = (theta_i - cos(alpha_{i+1}) theta_{i-1} - cos(alpha_{i-1}) theta_{i+1}) / (d_i sin(theta_{i+1}) sin(alpha_{i-1}))``
    with the half perimeter ``tau = (theta_0 + theta_1 + theta_2) / 2``,
    ``cos(alpha_i) = 2 sin(tau) sin(tau - theta_i) / (sin(theta_{i+1}) sin(theta_{i-1})) - 1`` and
    ``sin(alpha_i) = sign(det[u_0, u_1, u_2]) sqrt(1 - cos(alpha_i)^2)``. ``alpha_i`` is the
    spherical triangle's angle at corner ``i``, taken with the sign of the determinant, so
    that its sine is negative for a triangle seen from its back. (Ju et al. and the
    lecture's listing write ``h`` for ``tau``, ``c_i`` for ``cos(alpha_i)`` and ``s_i`` for
    ``sin(alpha_i)``; the course keeps ``c_i`` for cage vertices and ``h`` for a grid step.)

    When the query point lies in the triangle's plane but outside it, the spherical
    triangle is flat and contributes nothing: return zeros for that triangle (detect it
    by a vanishing determinant ``|det[u_0, u_1, u_2]| <= IN_PLANE_EPS``). The caller handles
    points on the triangle and on its corners.

    Parameters
    ----------
    d : (..., 3) float64
        Distances from the query point to the corners (all > 0).
    U : (..., 3, 3) float64
        Unit vectors from the query point to the corners.
    theta : (..., 3) float64
        The angles of :func:`triangle_angles`.

    Returns
    -------
    w : (..., 3) float64
        Weights of the three corners; they carry the sign of ``det[u_0, u_1, u_2]``, so a
        triangle seen from its back counts negatively. ``w_i`` is twice the integral of
        ``Gamma_i(x) / |x - eta|`` over the spherical triangle (the constant cancels when
        the coordinates are normalised).

    Hint (a challenge, worth one point of exercise 1.4): close to the triangle's plane,
    ``cos(alpha_i)`` tends to +-1 and the numerator to zero, and the formula above loses up
    to half of the digits (errors near 1e-8 at 1e-8 from the plane). Stable ingredients:
    ``sin(alpha_i) = det / (sin(theta_{i+1}) sin(theta_{i-1}))`` (the spherical law of sines),
    ``cos(alpha_i)`` from the normals of the sides' great circles,
    ``1 - |cos(alpha_i)| = sin(alpha_i)^2 / (1 + |cos(alpha_i)|)``, and the small angle sums
    ``theta_{i+1} + theta_{i-1} - theta_i`` from
    ``sin(tau - theta_i) = sin(theta_{i+1}) sin(theta_{i-1}) (1 + cos(alpha_i)) / (2 sin tau)``.
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 1.2 (triangle_weights): one triangle's weights for a point off the triangle")


def _collapsed_gauss_rule(order):
    """Gauss rule on the reference triangle: barycentric nodes (q, 3), weights (q,) summing
    to one. The square [0, 1]^2 collapsed onto the triangle (Duffy): exact for polynomials
    of degree 2 order - 2."""
    x, wx = np.polynomial.legendre.leggauss(order)
    x, wx = (x + 1) / 2, wx / 2
    s, t = (a.ravel() for a in np.meshgrid(x, x, indexing="ij"))
    weights = 2 * s * np.outer(wx, wx).ravel()           # Jacobian of the collapse
    return np.stack([1 - s, s * (1 - t), s * t], axis=1), weights


FAR_RULES = tuple(_collapsed_gauss_rule(order) for _, order in FAR_ORDERS)


def far_triangle_weights(E):
    """The weights of :func:`triangle_weights` by quadrature, for triangles that look small.

    The closed form computes a numerator of order theta^3 from terms of order theta, each
    with a rounding error of relative size 1e-16: Ju et al.'s formula as written keeps about
    16 - 2 |log10(theta)| digits for a triangle seen under the small angle theta (2 digits
    per decade of distance; chapter 1 measures it against 60-digit arithmetic), and the
    rewritten form of :func:`triangle_weights`, built for accuracy near the triangle's
    plane, keeps fewer still far away (3 digits per decade, chapter 1).
    Outside the cage the cancellation between the triangles of a closed surface magnifies
    what is lost by the distance over the cage's size, one more digit per decade. Seen
    from far away, the triangle is a smooth integrand and a Gauss rule is exact to rounding
    for a longest edge below FAR_RATIO times the nearest corner's distance, at any distance
    (chapter 1 measures it beside the closed forms), with fewer nodes the smaller the
    triangle looks: the order comes from FAR_ORDERS (:func:`far_band`), 10 down to 4.

    ``w_i = 2 * integral over the flat triangle of Gamma_i(x) (x - eta) . n / |x - eta|^4 dA``
    (the solid angle of dA is ``(x - eta) . n dA / |x - eta|^3``); with the corners' vectors
    ``E_k = v_k - eta`` and ``N = (E_1 - E_0) x (E_2 - E_0)`` (twice the area times n) this is
    ``sum_q omega_q b_{q,i} (X_q . N) / |X_q|^4`` over the nodes ``X_q = sum_k b_{q,k} E_k``.

    Parameters
    ----------
    E : (k, 3, 3) float64
        Corners minus the query point, for k triangles (no corner at the point).

    Returns
    -------
    w : (k, 3) float64
    """
    # The integrand scales like 1 / length: integrate the triangle scaled by a power of two
    # that brings its nearest corner to a distance in [1/2, 1), then scale back. |X|^4 then
    # neither overflows nor underflows, however far the point or small the cage, and the
    # scaling is exact: the corners shared by neighbouring triangles stay the same points,
    # so the cage stays closed and its triangles' weights cancel as they should. (Dividing
    # by the distance itself would round each triangle's corners differently, and that gap
    # between the triangles costs digits in proportion to the squared distance.)
    nearest = _norm(E).min(axis=-1)                           # (k,)
    band = far_band(_norm(E[:, NEXT] - E[:, PREV]).max(axis=-1), nearest)
    _, scale = np.frexp(nearest)                              # (k,) exponents
    E = np.ldexp(E, -scale[:, None, None])
    w = np.zeros((len(E), 3))
    # Each band of triangles with its own rule: the closer the triangle, the more nodes.
    for b, rule in enumerate(FAR_RULES):
        rows = np.flatnonzero(band == b)
        w[rows] = _gauss_rule_weights(E[rows], rule)
    return np.ldexp(w, -scale[:, None])


def far_band(longest_edge, nearest):
    """Index in FAR_ORDERS of the first bound that ``longest_edge / nearest`` is below (the
    last one for a triangle that does not look small): (...), (...) -> (...) int.

    Compared as ``longest_edge < bound * nearest``, the form of the far-field test."""
    bounds = np.array([bound for bound, _ in FAR_ORDERS])
    band = (longest_edge[..., None] >= bounds * nearest[..., None]).sum(axis=-1)
    return np.minimum(band, len(FAR_ORDERS) - 1)


def _gauss_rule_weights(E, rule):
    """``sum_q omega_q b_{q,i} (X_q . N) / |X_q|^4`` for corners E (k, 3, 3) (already scaled)
    and a rule (barycentric nodes (q, 3), weights (q,)): (k, 3)."""
    N = np.cross(E[:, 1] - E[:, 0], E[:, 2] - E[:, 0])       # (k, 3)
    w = np.zeros((len(E), 3))
    # One node at a time: the temporaries are (k, 3), not (k, q, 3).
    for b, omega in zip(*rule):
        X = b[0] * E[:, 0] + b[1] * E[:, 1] + b[2] * E[:, 2]  # (k, 3) node - eta
        r2 = np.einsum("kx,kx->k", X, X)
        w += (omega * np.einsum("kx,kx->k", X, N) / (r2 * r2))[:, None] * b
    return w


# Exercise 1.3 (2 points): the weights of a point lying on the triangle
def on_triangle_weights(d, theta):
    """Barycentric coordinates of a query point lying on a triangle.

    On the triangle the spherical triangle is a hemisphere and the general formula
    breaks down; the weights become the 2D barycentric coordinates,
    ``w_i = sin(theta_i) d_{i-1} d_{i+1}``, normalised to sum to one.

    Parameters
    ----------
    d : (..., 3) float64
        Distances from the point to the corners.
    theta : (..., 3) float64
        The angles of :func:`triangle_angles`.

    Returns
    -------
    b : (..., 3) float64
        Barycentric coordinates (non-negative, summing to one).
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 1.3 (on_triangle_weights): the weights of a point lying on the triangle")


def _vertex_incidence(F, m):
    """Sparse (3t, m) matrix that adds the weight of corner k of triangle j, stored at
    row 3 j + k, to the cage vertex F[j, k]."""
    t = len(F)
    return sp.csr_matrix((np.ones(3 * t), (np.arange(3 * t), F.ravel())), shape=(3 * t, m))


# Exercise 1.4 (10 points): assembling the coordinates of many points
def mean_value_coordinates(P, V, F):
    """Mean value coordinates of query points with respect to a closed triangle cage.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, anywhere in space (inside, outside or on the cage).
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles (closed, manifold, consistently oriented; either orientation).

    Returns
    -------
    W : (n, m) float64
        ``W[p, i]`` is the coordinate of point ``p`` for cage vertex ``i``; each row sums
        to one and ``W @ V`` reproduces ``P``.

    Raises
    ------
    CageError
        For a cage that is open, non-manifold, inconsistently oriented or degenerate, and
        for arrays of the wrong shape or dtype or holding NaN.

    Examples
    --------
    >>> from cagelab import box_cage
    >>> V, F = box_cage()
    >>> W = mean_value_coordinates([[0.2, 0.3, 0.4]], V, F)
    >>> np.allclose(W @ V, [[0.2, 0.3, 0.4]])
    True

    Hints: treat, per point, three cases in this order: on a cage vertex (the unit row
    ``e_i``), on a cage triangle (:func:`on_triangle_weights`, detected by a vanishing
    determinant and ``pi - tau < ON_TRIANGLE_EPS``, tau the half perimeter of
    :func:`triangle_weights`), and everywhere else
    (:func:`triangle_weights` summed per vertex, then normalised). Process the points in
    chunks so that memory stays bounded. Far from the cage the closed form loses digits
    and the weights of a point outside cancel (the graded tests go to 1e6 cage sizes):
    for every triangle whose longest edge is below ``FAR_RATIO`` times the distance to
    its nearest corner, use the given :func:`far_triangle_weights` instead. Decide this
    from the geometry, not from the closed form's weights: far away those are wrong.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=False)
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 1.4 (mean_value_coordinates): assembling the coordinates of many points")


# Exercise 1.5 (2 points): deforming points with their coordinates
def deform(W, V_deformed):
    """Move points with the cage: each point goes to the same combination of the
    deformed cage vertices, ``f(p) = sum_i W[p, i] V_deformed[i]``.

    Parameters
    ----------
    W : (n, m) float64
        Coordinates of n points with respect to a cage of m vertices.
    V_deformed : (m, 3) array_like
        The cage's vertices after the edit (same triangles).

    Returns
    -------
    P_deformed : (n, 3) float64
    """
    W = np.asarray(W, dtype=np.float64)
    V_deformed = as_points(V_deformed, name="V_deformed")
    if W.ndim != 2 or W.shape[1] != len(V_deformed):
        raise CageError(f"W has shape {W.shape} but the deformed cage has {len(V_deformed)} "
                        "vertices: W must be (n, m) for a cage of m vertices.")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 1.5 (deform): deforming points with their coordinates")
