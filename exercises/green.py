# Generated from solutions/ by `cagelab sync`: do not edit by hand.
# Fill in the stubs (search for NotImplementedError), then run `cagelab check`.
"""Chapter 4: Green coordinates for closed triangle cages.

Lipman, Levin and Cohen-Or (2008) start from Green's third identity: a function ``f``
harmonic inside the cage is known everywhere inside once its values and its normal
derivatives on the cage are known. With the identity map ``f(x) = x`` (harmonic), values
interpolated linearly on each face and one normal per face, a point ``eta`` inside is

    eta = sum_i phi_i(eta) v_i + sum_j psi_j(eta) n_j,

``phi_i`` the integral of the hat function of vertex i against the normal derivative of
the fundamental solution (a double layer), ``psi_j`` the integral of the fundamental
solution over face j (a single layer). Deforming the cage replaces ``v_i`` by the moved
vertices and ``n_j`` by the moved faces' normals, scaled by each face's stretch factor.
The resulting coordinates

* sum to one (``phi`` only) and reproduce ``eta`` with the normals, inside the cage,
* are harmonic (so the deformation is smooth inside, with no guarantee against fold-overs
  under large edits), and the deformation is quasi-conformal (its distortion stays bounded;
  in 2D the same construction is exactly conformal): a similarity of the cage moves the
  points by the same similarity (affine maps are not reproduced),
* are not positive (``phi`` can be negative; ``psi > 0`` inside).

Outside the cage the same integrals give ``sum phi = 0`` and reproduce 0, not the point:
:func:`green_coordinates` returns them as they are (they are harmonic there too), and
:func:`extend_across_face` continues the inside coordinates across a face for points
that left the cage through it (as Lipman et al. propose). Points on the cage itself
are rejected.

Conventions: ``V`` (m, 3) cage vertices, ``F`` (t, 3) cage triangles counter-clockwise
seen from outside (outward normals; the orientation matters here, unlike for MVC),
``P`` (n, 3) query points. Arrays of one triangle's corners put the corner on the
last-but-one axis: ``E[..., k, :] = v_k - eta``. Corner indices are cyclic: ``k + 1`` and
``k - 1`` are taken mod 3, and edge ``k`` is the edge opposite corner ``k``, joining corners
``k + 1`` and ``k - 1``.

Library calls you may not use in these exercises: any ready-made Green coordinates
implementation, and ``cagelab.fast.green`` (the course's compiled version of this file).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from cagelab.geometry.validate import as_cage, as_points, cage_scale, CageError

# Cyclic neighbours of corner k: NEXT[k] = k + 1, PREV[k] = k - 1 (mod 3).
NEXT = np.array([1, 2, 0])
PREV = np.array([2, 0, 1])

FOUR_PI = 4.0 * np.pi

#: A query point closer to the cage than ON_CAGE_EPS times the cage's bounding-box
#: diagonal is "on the cage", where the coordinates are not defined (see on_cage).
ON_CAGE_EPS = 1e-13

#: Point-triangle pairs processed at once: bounds the temporary memory (about 800 bytes
#: a pair) whatever the number of points.
PAIRS_PER_CHUNK = 1 << 16


def _dot(X, Y):
    """Dot product along the last axis: (..., 3), (..., 3) -> (...)."""
    return np.einsum("...k,...k->...", X, Y)


def _norm(X):
    """Euclidean norm along the last axis: (..., 3) -> (...)."""
    return np.sqrt(_dot(X, X))


# Exercise 4.1 (3 points): the signed solid angle of a triangle
def solid_angle(E):
    """Signed solid angle under which a point sees a triangle.

    Van Oosterom and Strackee (1983): with ``e_0, e_1, e_2`` the vectors from the point to
    the corners, ``tan(Omega / 2) = det[e_0, e_1, e_2] / (|e_0||e_1||e_2| + (e_0.e_1)|e_2|
    + (e_0.e_2)|e_1| + (e_1.e_2)|e_0|)``.

    Parameters
    ----------
    E : (..., 3, 3) float64
        Corners minus the point, ``E[..., k, :] = v_k - eta`` (need not be unit vectors).

    Returns
    -------
    omega : (...) float64
        The solid angle in [-2 pi, 2 pi]: positive when the point is on the inner side of
        the triangle (the side its counter-clockwise normal points away from), negative
        on the outer side, and 0 in the triangle's plane outside the triangle. On the
        triangle itself the point is on the cage: the limits from the two sides are
        +2 pi and -2 pi.

    Examples
    --------
    >>> E = np.eye(3)[None]          # the corners on the three axes: an eighth of the sphere
    >>> np.allclose(solid_angle(E), 4 * np.pi / 8)
    True

    Hint: ``arctan`` of the quotient loses the quadrant (the denominator is negative for
    solid angles beyond pi, close to the triangle): use ``arctan2(det, denominator)``,
    which also gives 0, not a special value, when ``det`` vanishes in the plane.
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 4.1 (solid_angle): the signed solid angle of a triangle")


# Exercise 4.2 (6 points): one triangle's contribution to phi and psi
def triangle_terms(E):
    """One cage triangle's contribution to the Green coordinates of a point.

    The closed form of Ben-Chen, Weber and Gotsman (2009, appendix). Per triangle, with
    ``e_k = v_k - eta``, ``d_k = v_{k+1} - v_{k-1}`` (edge k), ``N`` the unit normal, ``A`` the
    area, ``Omega`` the signed solid angle divided by 4 pi, ``z = e_0 . N`` the height of
    the triangle's plane above the point,

    * ``C_k = L_k / (4 pi |d_k|)`` with ``L_k`` the edge logarithm of :func:`edge_logs`
      (write it too: it is where the digits are lost near an edge),
    * ``J_k = e_{k-1} x e_{k+1}`` and ``Q = -Omega N + sum_k C_k (N x d_k)``,
    * ``phi_k = Q . J_k / (2 A)`` (added to the coordinate of the triangle's corner k),
    * ``psi = -Omega z - sum_k C_k (J_k . N)``
      (the appendix writes the first term as ``-3 Omega Vol / A``, with
      ``Vol = det[e_0, e_1, e_2] / 6 = A z / 3``).

    Summed over the three corners, ``phi_0 + phi_1 + phi_2 = Omega`` whatever the edge
    terms ``C_k`` are (the ``J_k`` sum to ``-2 A N`` and every ``N x d_k`` is orthogonal to
    ``N``): the partition of unity cannot see an error in the edge logarithms; the
    coordinates themselves and linear reproduction can.

    ``phi_k`` is the integral over the triangle of the hat function of corner k times
    ``(x - eta) . N / (4 pi |x - eta|^3)`` and ``psi`` that of ``1 / (4 pi |x - eta|)``.

    Parameters
    ----------
    E : (..., 3, 3) float64
        Corners minus the point, ``E[..., k, :] = v_k - eta``, counter-clockwise seen from
        outside the cage. The point must not lie on the triangle.

    Returns
    -------
    phi : (..., 3) float64
        The triangle's share of the coordinates of its three corners.
    psi : (...) float64
        The coordinate of the triangle (positive; it grows with the triangle's size).

    Hints: compute the area and the normal from ``E`` itself (``e_1 - e_0`` and
    ``e_2 - e_0`` are edges), with no threshold on any quantity that has a unit: a cage
    in millimetres must give the same ``phi`` as in metres. In the triangle's plane
    ``Omega = 0`` and ``z = 0`` come out of the formulas, with no special case.
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 4.2 (triangle_terms): one triangle's contribution to phi and psi")


def edge_logs(E):
    """``ln((R_k + |d_k|) / (R_k - |d_k|))`` for the three edges of a triangle, computed
    without cancellation (part of exercise 4.2).

    ``R_k = |e_{k+1}| + |e_{k-1}|`` is the sum of the distances from the point to the ends
    of edge k and ``|d_k|`` the edge's length. Close to the edge ``R_k - |d_k|`` is a
    difference of nearly equal numbers: the naive quotient loses about two digits of
    ``R_k - |d_k|`` per decade of distance, keeps only about four digits of the logarithm
    (relative error about 1e-4) at 1e-7 of the size from the edge, and is infinite at
    1e-10. Instead, with
    ``r_1, r_2`` the distances and ``e_1, e_2`` the vectors to the ends,
    ``R^2 - d^2 = 2 q`` with ``q = r_1 r_2 + e_1 . e_2``, and when ``e_1 . e_2 < 0`` (the
    point sees the edge under more than 90 degrees)
    ``q = |e_1 x e_2|^2 / (r_1 r_2 - e_1 . e_2)``, a quotient of accurate numbers. Then
    ``(R + d) / (R - d) = 1 + d (R + d) / q``, and ``log1p`` keeps the digits far away too,
    where the quotient is close to 1.

    Parameters
    ----------
    E : (..., 3, 3) float64
        Corners minus the point.

    Returns
    -------
    L : (..., 3) float64
        ``L[..., k]`` for the edge opposite corner k; infinite for a point on the edge.
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 4.2 (edge_logs, part of it): one triangle's contribution to phi and psi")


def face_normals(V, F):
    """Unit normals and areas of the triangles F (t, 3) of V (m, 3).

    Returns
    -------
    N : (t, 3) float64
        Unit normals, outward for triangles counter-clockwise seen from outside.
    A : (t,) float64
        Areas.
    """
    twice_area_normal = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    twice_area = _norm(twice_area_normal)
    return twice_area_normal / twice_area[:, None], 0.5 * twice_area


# Exercise 4.3 (3 points): the stretch factor of a deformed triangle
def stretch_factors(V, F, V_deformed):
    """How much each cage triangle is stretched by a deformation of the cage.

    The linear map ``T`` that takes a rest triangle (edges ``a = v_1 - v_0``,
    ``b = v_2 - v_0``) to its deformed version (``a'``, ``b'``) has singular values
    ``sigma_1, sigma_2``; the stretch factor is their quadratic mean,
    ``s = sqrt((sigma_1^2 + sigma_2^2) / 2)``. Without an SVD:
    ``s = sqrt(|a'|^2 |b|^2 - 2 (a' . b') (a . b) + |b'|^2 |a|^2) / (sqrt(8) A)``, A the rest
    area. It scales the deformed unit normal: a face that grows pushes the space beyond it
    proportionally, as a similarity must. (In 2D the analogous factor, the ratio of an
    edge's lengths, makes the Green deformation exactly conformal; in 3D, where by
    Liouville's theorem only Moebius maps are conformal, this choice gives quasi-conformal
    maps: bounded distortion.)

    Parameters
    ----------
    V : (m, 3) float64
        Rest cage vertices.
    F : (t, 3) int
        Cage triangles.
    V_deformed : (m, 3) float64
        Deformed cage vertices (same triangles).

    Returns
    -------
    s : (t,) float64
        Positive stretch factors; 1 for a rigid motion, ``mu`` for a uniform scaling by
        ``mu``. (Not ``sqrt(A' / A)``: that is the geometric mean ``sqrt(sigma_1 sigma_2)``.)
    """
    V = as_points(V, name="V")
    V_deformed = as_points(V_deformed, name="V_deformed")
    if V_deformed.shape != V.shape:
        raise CageError(f"V_deformed has shape {V_deformed.shape} but V has shape {V.shape}: "
                        "the deformed cage must have the rest cage's vertices, moved.")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 4.3 (stretch_factors): the stretch factor of a deformed triangle")


def on_cage(P, V, F):
    """Which points lie on the cage (within ``ON_CAGE_EPS`` times its size).

    A point is on the cage when its distance to some triangle (the closed triangle: its
    face, edges and corners) is at most the tolerance.

    Parameters
    ----------
    P : (n, 3) float64
    V : (m, 3) float64
    F : (t, 3) int

    Returns
    -------
    mask : (n,) bool
    """
    tol = ON_CAGE_EPS * cage_scale(V)
    N, _ = face_normals(V, F)
    T = V[F]                                                   # (t, 3, 3)
    edge = T[:, PREV] - T[:, NEXT]                             # edge k: from corner k+1 to k-1
    mask = np.zeros(len(P), dtype=bool)
    chunk = max(1, PAIRS_PER_CHUNK // len(F))
    for start in range(0, len(P), chunk):
        X = P[start:start + chunk, None, None, :] - T[None, :, NEXT]        # (k, t, 3, 3)
        # Nearest point of each edge segment, then of the face (inside all three edges).
        s = np.clip(_dot(X, edge) / _dot(edge, edge), 0.0, 1.0)
        near_edge = (_norm(X - s[..., None] * edge) <= tol).any(axis=(1, 2))
        height = _dot(X[..., 0, :], N)                                      # (k, t)
        inside = (_dot(np.cross(edge, X), N[:, None, :]) >= 0).all(axis=-1)
        near_face = ((np.abs(height) <= tol) & inside).any(axis=1)
        mask[start:start + chunk] = near_edge | near_face
    return mask


def check_points_and_cage(P, V, F):
    """The checked inputs of :func:`green_coordinates` (and of chapter 5's derivatives):
    points as an (n, 3) float64 array, a closed, manifold, outward cage, no point on it.

    Returns
    -------
    P : (n, 3) float64, V : (m, 3) float64, F : (t, 3) int64

    Raises
    ------
    CageError
        Wrong shapes or dtypes, NaN, a bad or inward cage, or points on the cage (where the
        coordinates and their derivatives are not defined).
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=True)
    touching = on_cage(P, V, F)
    if touching.any():
        raise CageError(f"{touching.sum()} query point(s) lie on the cage, where Green "
                        f"coordinates are not defined, first {P[np.argmax(touching)].tolist()}; "
                        "move them inside.")
    return P, V, F


def _vertex_incidence(F, m):
    """Sparse (3t, m) matrix that adds the value of corner k of triangle j, stored at
    row 3 j + k, to the cage vertex F[j, k]."""
    t = len(F)
    return sp.csr_matrix((np.ones(3 * t), (np.arange(3 * t), F.ravel())), shape=(3 * t, m))


# Exercise 4.4 (6 points): assembling the coordinates of many points
def green_coordinates(P, V, F):
    """Green coordinates of query points with respect to a closed, outward-oriented cage.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, not on the cage. Inside the cage the coordinates reproduce the
        point; outside they are the same integrals (``sum phi = 0``, and they reproduce
        0): continue the inside coordinates with :func:`extend_across_face` there.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles, counter-clockwise seen from outside (closed, manifold).

    Returns
    -------
    phi : (n, m) float64
        Vertex coordinates; inside, each row sums to one.
    psi : (n, t) float64
        Face coordinates; inside, ``phi @ V + psi @ N = P`` with N the unit outward normals
        of :func:`face_normals`.

    Raises
    ------
    CageError
        For a cage whose faces point inward (Green coordinates depend on the orientation:
        an inward cage would give ``sum phi = -1``), open, non-manifold or degenerate; for
        points on the cage; for arrays of the wrong shape or dtype or holding NaN.

    Examples
    --------
    >>> from cagelab import box_cage
    >>> V, F = box_cage()
    >>> phi, psi = green_coordinates([[0.2, 0.3, 0.4]], V, F)
    >>> N, _ = face_normals(V, F)
    >>> np.allclose(phi @ V + psi @ N, [[0.2, 0.3, 0.4]])
    True

    Hints: add each triangle's ``phi`` (from :func:`triangle_terms`) to its three corners'
    columns (a sparse incidence matrix, or ``np.add.at``); ``psi`` needs no summing.
    Process the points in chunks so that memory stays bounded.
    """
    P, V, F = check_points_and_cage(P, V, F)
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 4.4 (green_coordinates): assembling the coordinates of many points")


def extend_across_face(P, faces, phi, psi, V, F):
    """Continue the Green coordinates of the inside across a face, for points outside.

    Outside the cage the integrals of :func:`green_coordinates` no longer reproduce the
    point. Lipman et al. continue the inside coordinates across the face ``k`` through
    which the point left the cage: write ``eta = sum_l alpha_l v_{k_l} + beta n_k``
    (``sum alpha = 1``: the point's barycentric coordinates in the face's plane and its
    height above it), add ``alpha_l`` to the coordinates of the face's corners and ``beta``
    to ``psi_k``. The continuation is harmonic and smooth across face ``k``, reproduces the
    point, and deforms it with the cage; it is meant for points beyond the face itself,
    not far away from it.

    Parameters
    ----------
    P : (n, 3) array_like
        The points.
    faces : (n,) array_like of int
        The face each point left through, or -1 to leave its row unchanged.
    phi, psi : (n, m), (n, t) float64
        Their coordinates from :func:`green_coordinates`.
    V, F : the cage.

    Returns
    -------
    phi, psi : (n, m), (n, t) float64
        New arrays.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=True)
    faces = np.asarray(faces)
    if faces.shape != (len(P),) or not np.issubdtype(faces.dtype, np.integer) \
            or (faces < -1).any() or (faces >= len(F)).any():
        raise CageError(f"faces must be (n,) = ({len(P)},) integers in -1 .. {len(F) - 1}.")
    phi, psi = np.array(phi, dtype=np.float64), np.array(psi, dtype=np.float64)
    rows = np.flatnonzero(faces >= 0)
    k = faces[rows]
    N, _ = face_normals(V, F)
    A = V[F[k]]                                                  # (r, 3, 3) the faces' corners
    frame = np.stack([A[:, 1] - A[:, 0], A[:, 2] - A[:, 0], N[k]], axis=-1)   # (r, 3, 3)
    a1, a2, beta = np.linalg.solve(frame, (P[rows] - A[:, 0])[..., None])[..., 0].T
    phi[rows[:, None], F[k]] += np.stack([1.0 - a1 - a2, a1, a2], axis=1)
    psi[rows, k] += beta
    return phi, psi


# Exercise 4.5 (2 points): deforming points with their coordinates
def deform(phi, psi, V, F, V_deformed):
    """Move points with the cage: ``f(eta) = sum_i phi_i v'_i + sum_j psi_j s_j n'_j``, with
    ``v'`` the deformed vertices, ``n'_j`` the deformed faces' unit outward normals and
    ``s_j`` their stretch factors (:func:`stretch_factors`).

    Parameters
    ----------
    phi : (n, m) float64
    psi : (n, t) float64
        Coordinates from :func:`green_coordinates`.
    V : (m, 3) array_like
        The rest cage's vertices (the stretch factors compare the two cages).
    F : (t, 3) array_like of int
        Cage triangles.
    V_deformed : (m, 3) array_like
        The cage's vertices after the edit.

    Returns
    -------
    P_deformed : (n, 3) float64
    """
    V, F = as_cage(V, F, require_outward=True)
    V_deformed, _ = as_cage(V_deformed, F, require_outward=False)
    phi, psi = np.asarray(phi, dtype=np.float64), np.asarray(psi, dtype=np.float64)
    if phi.ndim != 2 or psi.ndim != 2 or phi.shape[1] != len(V) or psi.shape != (len(phi), len(F)):
        raise CageError(f"phi has shape {phi.shape} and psi {psi.shape}, but the cage has "
                        f"{len(V)} vertices and {len(F)} triangles: they must be (n, m) and (n, t).")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 4.5 (deform): deforming points with their coordinates")
