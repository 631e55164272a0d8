"""Chapter 5: variational harmonic maps in the Green basis.

Ben-Chen, Weber and Gotsman (2009) free the coefficients of chapter 4's Green coordinates:
instead of the deformed cage's vertices and scaled normals, any ``a_v, b_t`` in R^3 give a
map

    f(p) = sum_v phi_v(p) a_v + sum_t psi_t(p) b_t = phi(p) @ A + psi(p) @ B,

harmonic inside the cage whatever ``A`` (m, 3) and ``B`` (t, 3) are. The rest map
``A = V, B = N`` (the unit outward normals) is the identity. An edit is the map of this
space that best meets three kinds of constraints, each a least-squares term:

* positional: ``f(h_i)`` at the handles ``h_i`` should reach their targets,
* rigidity: the Jacobian ``J_f`` at points near the medial axis should be a rotation,
* smoothness: the Hessian ``H_f`` at points near the cage should vanish.

The first and third are linear in ``X = [A; B]`` ((m + t), 3). The rotations of the second
are unknown too: the solver alternates between the linear least-squares problem for ``X``
with the rotations fixed (one factorisation serves every iteration and every frame, since
only the right-hand side changes) and the closest rotation of each Jacobian with ``X``
fixed. Neither step can raise the energy.

Everything the solver needs comes from derivatives of the Green coordinates in closed
form: their gradients (for ``J_f``) and Hessians (for ``H_f``). Both reuse chapter 4's
pieces, imported from ``green.py`` beside this file (your own chapter 4).

Conventions as in chapter 4: ``V`` (m, 3), ``F`` (t, 3) a closed cage with outward faces,
``P`` (n, 3) query points; for one triangle ``E[..., k, :] = v_k - eta``, edge ``k`` joins
corners ``k + 1`` and ``k - 1`` with ``d_k = v_{k+1} - v_{k-1}``. A symmetric traceless
3 x 3 matrix is packed as its 5 entries ``(xx, yy, xy, xz, yz)``; ``zz = -xx - yy``.

Library calls you may not use in these exercises: ``igl.arap_precomputation``,
``igl.arap_solve``, ``igl.fit_rotations``, ``igl.polar_svd``, ``igl.polar_svd3x3`` (or any
ready-made ARAP or polar decomposition), and ``cagelab.fast`` (the course's compiled paths).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy import ndimage

from cagelab.geometry.inside import require_inside, winding_number
from cagelab.geometry.validate import CageError, as_cage, as_points, cage_scale

from green import (FOUR_PI, NEXT, PAIRS_PER_CHUNK, PREV, _dot, _norm, _vertex_incidence,
                   check_points_and_cage, edge_logs, face_normals, green_coordinates,
                   solid_angle)

#: Entries ``(row, column)`` of the packed Hessian, in order: xx, yy, xy, xz, yz.
PACKED = ((0, 0), (1, 1), (0, 1), (0, 2), (1, 2))

#: Default weights of the three terms of the energy (see :func:`precompute`).
WEIGHTS = {"position": 1e3, "rigidity": 1.0, "smoothness": 1e-3}

#: Weight of the pull towards the rest map's affine images, relative to the normal matrix's
#: diagonal: enough to make the system definite where the constraints leave a map
#: undetermined, too small to move visibly a solution the constraints do determine.
REGULARISATION = 1e-6


def _cross_matrix(d):
    """``[d]_x`` (..., 3, 3), the matrix of ``x -> d x x``, for vectors d (..., 3)."""
    z = np.zeros(d.shape[:-1])
    return np.stack([np.stack([z, -d[..., 2], d[..., 1]], -1),
                     np.stack([d[..., 2], z, -d[..., 0]], -1),
                     np.stack([-d[..., 1], d[..., 0], z], -1)], -2)


def _triangle_frame(E):
    """Shared quantities of one triangle seen from a point.

    Returns ``N`` (..., 3) unit normal, ``twice_area`` (...), ``D`` (..., 3, 3) edge vectors
    ``d_k``, ``Q`` (..., 3) with ``Q = -Omega N + sum_k C_k (N x d_k)`` (chapter 4), and the
    edge logarithms ``L`` (..., 3).
    """
    twice_area_normal = np.cross(E[..., 1, :] - E[..., 0, :], E[..., 2, :] - E[..., 0, :])
    twice_area = _norm(twice_area_normal)
    N = twice_area_normal / twice_area[..., None]
    D = E[..., NEXT, :] - E[..., PREV, :]
    L = edge_logs(E)
    C = L / (FOUR_PI * _norm(D))
    omega = solid_angle(E) / FOUR_PI
    Q = -omega[..., None] * N + np.einsum("...k,...kx->...x", C, np.cross(N[..., None, :], D))
    return N, twice_area, D, Q, L


# Exercise 5.1 (4 points): gradients of the Green coordinates
def triangle_gradient_terms(E):
    """One triangle's contribution to the gradients of the Green coordinates.

    Differentiating ``psi = integral of 1 / (4 pi |x - eta|)`` under the integral gives
    ``grad psi = -Q``, with chapter 4's ``Q = -Omega N + sum_k C_k (N x d_k)`` (the integral of
    ``(x - eta) / (4 pi |x - eta|^3)`` over the triangle). For ``phi`` the hat functions'
    surface gradients enter: the triangle contributes ``Q x d_k / (2 A)`` to the gradient of
    the coordinate of its corner k.

    This is *not* the gradient of the triangle's own term ``phi_k`` of chapter 4: that one
    has an extra edge term, because a hat function cut off at the triangle's border jumps
    there. The hat functions are continuous over a closed cage, and the edge terms of the
    two triangles along each edge cancel, so the sums over a vertex's triangles are the
    gradients of the assembled ``phi_i`` (a vector form of Stokes' theorem).

    Parameters
    ----------
    E : (..., 3, 3) float64
        Corners minus the point, ``E[..., k, :] = v_k - eta`` (not on the triangle).

    Returns
    -------
    grad_phi : (..., 3, 3) float64
        ``grad_phi[..., k, :]``: the contribution to the gradient of corner k's coordinate.
    grad_psi : (..., 3) float64
        The gradient of the triangle's ``psi``.
    """
    ### BEGIN SOLUTION
    _, twice_area, D, Q, _ = _triangle_frame(E)
    grad_phi = np.cross(Q[..., None, :], D) / twice_area[..., None, None]
    return grad_phi, -Q
    ### END SOLUTION


def _chunks(n, t):
    """Slices of at most PAIRS_PER_CHUNK / t points: bounded memory whatever n."""
    chunk = max(1, PAIRS_PER_CHUNK // t)
    return [slice(start, min(start + chunk, n)) for start in range(0, n, chunk)]


def green_gradients(P, V, F):
    """Gradients of the Green coordinates at query points, in closed form.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, not on the cage.
    V : (m, 3) array_like
    F : (t, 3) array_like of int
        A closed cage, faces counter-clockwise seen from outside.

    Returns
    -------
    grad_phi : (n, m, 3) float64
        ``grad_phi[p, i]`` is the gradient of ``phi_i`` at ``P[p]``; inside,
        ``sum_i grad_phi_i = 0``.
    grad_psi : (n, t, 3) float64
        Inside, ``sum_i v_i grad_phi_i^T + sum_j n_j grad_psi_j^T = I`` (the identity map's
        Jacobian).

    Hint: add each triangle's ``grad_phi`` to its corners as chapter 4 added ``phi``.
    """
    P, V, F = check_points_and_cage(P, V, F)
    ### BEGIN SOLUTION
    n, m, t = len(P), len(V), len(F)
    grad_phi, grad_psi = np.empty((n, m, 3)), np.empty((n, t, 3))
    S = _vertex_incidence(F, m)
    for rows in _chunks(n, t):
        E = V[F][None] - P[rows, None, None, :]                  # (k, t, 3, 3)
        g_phi, grad_psi[rows] = triangle_gradient_terms(E)
        grad_phi[rows] = _sum_per_vertex(S, g_phi)
    return grad_phi, grad_psi
    ### END SOLUTION


### BEGIN SOLUTION
def _sum_per_vertex(S, terms):
    """Add each triangle's corner terms (k, t, 3, ...) to the cage vertices with the (3t, m)
    incidence matrix S: (k, m, ...)."""
    k, t = terms.shape[:2]
    tail = terms.shape[3:]
    width = int(np.prod(tail, dtype=int))
    columns = terms.reshape(k, 3 * t, width).transpose(1, 0, 2).reshape(3 * t, k * width)
    summed = (S.T @ columns).reshape(S.shape[1], k, width).transpose(1, 0, 2)
    return summed.reshape(k, S.shape[1], *tail)
### END SOLUTION


# Exercise 5.2 (4 points): Hessians of the Green coordinates, packed
def triangle_hessian_terms(E):
    """One triangle's contribution to the Hessians of the Green coordinates (full 3 x 3).

    With ``Q`` as in :func:`triangle_gradient_terms`, its Jacobian (``dQ_a / deta_b``) is

        ``DQ = -N grad_Omega^T + sum_k (N x d_k) grad_C_k^T``,  ``grad_C_k = (u_{k+1} + u_{k-1}) / (4 pi q_k)``,

    ``u`` the unit vectors from the point to the corners (``C_k`` depends on the point
    through ``R_k`` only). Then ``H psi = -DQ`` and corner k's term is
    ``H phi_k = -[d_k]_x DQ / (2 A)``, ``[d]_x`` the matrix of the cross product with d.

    Parameters
    ----------
    E : (..., 3, 3) float64
        Corners minus the point.

    Returns
    -------
    hess_phi : (..., 3, 3, 3) float64
        ``hess_phi[..., k, :, :]``: the contribution to the Hessian of corner k's coordinate
        (not symmetric alone; the sum over a vertex's triangles is).
    hess_psi : (..., 3, 3) float64
        The Hessian of the triangle's ``psi`` (symmetric, trace 0).
    """
    ### BEGIN SOLUTION
    N, twice_area, D, _, L = _triangle_frame(E)
    q = _edge_q(E, L)
    U = E / _norm(E)[..., None]
    grad_C = (U[..., NEXT, :] + U[..., PREV, :]) / (FOUR_PI * q[..., None])
    ND = np.cross(N[..., None, :], D)                                       # (..., 3, 3)
    DQ = -N[..., :, None] * solid_angle_gradient(E)[..., None, :] \
        + np.einsum("...ka,...kb->...ab", ND, grad_C)
    hess_phi = -_cross_matrix(D) @ DQ[..., None, :, :] / twice_area[..., None, None, None]
    return hess_phi, -DQ
    ### END SOLUTION


def solid_angle_gradient(E):
    """Gradient, with respect to the point, of ``Omega`` = the triangle's signed solid angle
    divided by 4 pi (part of exercise 5.2).

    Each edge contributes along ``J_k = e_{k-1} x e_{k+1}``:
    ``grad Omega = -sum_k (1 / r_{k+1} + 1 / r_{k-1}) J_k / (4 pi q_k)``, with ``r`` the
    distances to the corners and ``q_k = r_{k+1} r_{k-1} + e_{k+1} . e_{k-1} = (R_k^2 - |d_k|^2) / 2``.
    Near an edge ``q_k`` is a difference of nearly equal numbers; recover it without
    cancellation from the stable edge logarithm, ``L_k = log1p(|d_k| (R_k + |d_k|) / q_k)``.

    Parameters
    ----------
    E : (..., 3, 3) float64
        Corners minus the point.

    Returns
    -------
    grad_omega : (..., 3) float64
    """
    ### BEGIN SOLUTION
    q = _edge_q(E, edge_logs(E))
    r = _norm(E)
    J = np.cross(E[..., PREV, :], E[..., NEXT, :])
    factor = (1.0 / r[..., NEXT] + 1.0 / r[..., PREV]) / (FOUR_PI * q)
    return -np.einsum("...k,...kx->...x", factor, J)
    ### END SOLUTION


### BEGIN SOLUTION
def _edge_q(E, L):
    """``q_k = (R_k^2 - |d_k|^2) / 2`` (..., 3) from the edge logarithms ``L`` (..., 3):
    ``q = |d| (R + |d|) / expm1(L)``, accurate where the direct difference is not."""
    length = _norm(E[..., NEXT, :] - E[..., PREV, :])
    R = _norm(E[..., NEXT, :]) + _norm(E[..., PREV, :])
    return length * (R + length) / np.expm1(L)
### END SOLUTION


def pack_hessian(H):
    """Pack symmetric traceless matrices (..., 3, 3) into (..., 5): ``(xx, yy, xy, xz, yz)``.

    The symmetric part is packed (``xy = (H_xy + H_yx) / 2``): for a harmonic function's
    Hessian the two are equal and ``zz = -xx - yy``.
    """
    H = 0.5 * (H + np.swapaxes(H, -1, -2))
    return np.stack([H[..., i, j] for i, j in PACKED], axis=-1)


def unpack_hessian(H5):
    """The full symmetric traceless matrices (..., 3, 3) of packed Hessians (..., 5).

    Why 5 and not 9: a Hessian is symmetric (6 entries), and a harmonic function's has
    trace 0 (its Laplacian), which fixes ``zz = -xx - yy``.
    """
    H5 = np.asarray(H5, dtype=np.float64)
    xx, yy, xy, xz, yz = np.moveaxis(H5, -1, 0)
    return np.stack([np.stack([xx, xy, xz], -1),
                     np.stack([xy, yy, yz], -1),
                     np.stack([xz, yz, -xx - yy], -1)], -2)


def green_hessians(P, V, F):
    """Hessians of the Green coordinates at query points, packed.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, not on the cage.
    V : (m, 3) array_like
    F : (t, 3) array_like of int

    Returns
    -------
    hess_phi : (n, m, 5) float64
    hess_psi : (n, t, 5) float64
        Packed ``(xx, yy, xy, xz, yz)`` (see :func:`unpack_hessian`). Inside,
        ``sum_i v_i (x) H phi_i + sum_j n_j (x) H psi_j = 0`` (the identity has no curvature).

    Hint: a triangle's share of a vertex's Hessian is not symmetric on its own (only the
    sum over the vertex's triangles is): sum the full matrices, then pack.
    """
    P, V, F = check_points_and_cage(P, V, F)
    ### BEGIN SOLUTION
    n, m, t = len(P), len(V), len(F)
    hess_phi, hess_psi = np.empty((n, m, 5)), np.empty((n, t, 5))
    S = _vertex_incidence(F, m)
    for rows in _chunks(n, t):
        E = V[F][None] - P[rows, None, None, :]
        h_phi, h_psi = triangle_hessian_terms(E)
        hess_phi[rows] = pack_hessian(_sum_per_vertex(S, h_phi))
        hess_psi[rows] = pack_hessian(h_psi)
    return hess_phi, hess_psi
    ### END SOLUTION


def _as_matrices(J):
    """Check a stack of 3 x 3 matrices (k, 3, 3)."""
    J = np.asarray(J)
    if J.dtype == object or not (np.issubdtype(J.dtype, np.floating) or np.issubdtype(J.dtype, np.integer)):
        raise CageError(f"J must hold real numbers, got dtype {J.dtype}.")
    if J.ndim != 3 or J.shape[1:] != (3, 3):
        raise CageError(f"J must have shape (k, 3, 3), got {J.shape}.")
    J = np.asarray(J, dtype=np.float64)
    if not np.isfinite(J).all():
        raise CageError("J holds NaN or infinity.")
    return J


# Exercise 5.3 (3 points): the closest rotation
def closest_rotation(J):
    """The rotation nearest to each matrix in the Frobenius norm.

    With the singular value decomposition ``J = U S W^T``, the nearest orthogonal matrix is
    ``U W^T``; when ``det(U W^T) = -1`` it is a reflection, and the nearest rotation flips
    the direction of the smallest singular value: ``R = U diag(1, 1, det(U W^T)) W^T``.

    Parameters
    ----------
    J : (k, 3, 3) array_like
        Matrices, any rank (for a rank-deficient one any of the equally near rotations).

    Returns
    -------
    R : (k, 3, 3) float64
        Rotations: ``R^T R = I`` and ``det R = +1``, even where ``det J <= 0``.

    Hint: ``np.linalg.svd`` works on stacks; its singular values come in decreasing order.
    """
    J = _as_matrices(J)
    ### BEGIN SOLUTION
    U, _, Wt = np.linalg.svd(J)
    sign = np.sign(np.linalg.det(U @ Wt))
    U = U.copy()
    U[..., :, 2] *= np.where(sign == 0, 1.0, sign)[..., None]
    return U @ Wt
    ### END SOLUTION


def closest_similarity(J):
    """``s R`` nearest to each matrix: R as in :func:`closest_rotation`, and the scale
    ``s = max(0, trace(R^T J) / 3)`` that minimises ``|J - s R|_F`` for that R.

    Parameters
    ----------
    J : (k, 3, 3) array_like

    Returns
    -------
    S : (k, 3, 3) float64
    """
    J = _as_matrices(J)
    R = closest_rotation(J)
    s = np.maximum(0.0, np.einsum("kab,kab->k", R, J) / 3.0)
    return s[:, None, None] * R


def _frobenius_rows():
    """(6, 5) matrix W with ``|W h|^2 = |unpack_hessian(h)|_F^2``: the rows give xx, yy, zz
    and sqrt(2) times xy, xz, yz."""
    r2 = np.sqrt(2.0)
    return np.array([[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [-1, -1, 0, 0, 0],
                     [0, 0, r2, 0, 0], [0, 0, 0, r2, 0], [0, 0, 0, 0, r2]], dtype=np.float64)


def _basis_rows(P, V, F):
    """Values ``[phi, psi]`` (n, m + t) of the basis at points P."""
    phi, psi = green_coordinates(P, V, F)
    return np.hstack([phi, psi])


def _gradient_rows(P, V, F):
    """Gradients ``[grad phi; grad psi]`` (n, m + t, 3): ``J_f(p)^T = G[p]^T X``."""
    grad_phi, grad_psi = green_gradients(P, V, F)
    return np.concatenate([grad_phi, grad_psi], axis=1)


def _hessian_rows(P, V, F):
    """Packed Hessians ``[H phi; H psi]`` (n, m + t, 5)."""
    hess_phi, hess_psi = green_hessians(P, V, F)
    return np.concatenate([hess_phi, hess_psi], axis=1)


def rest_map(V, F):
    """The coefficients of the identity map, ``X0 = [V; N]`` ((m + t), 3), N the unit
    outward normals."""
    N, _ = face_normals(V, F)
    return np.vstack([V, N])


def _check_weights(weights):
    """The three weights, defaults filled in; each finite and >= 0, position > 0."""
    unknown = set(weights or {}) - set(WEIGHTS)
    if unknown:
        raise CageError(f"unknown weight(s) {sorted(unknown)}; the terms are {sorted(WEIGHTS)}.")
    w = dict(WEIGHTS, **(weights or {}))
    for name, value in w.items():
        if not np.isfinite(value) or value < 0:
            raise CageError(f"weight {name!r} must be finite and >= 0, got {value!r}.")
    if w["position"] <= 0:
        raise CageError("weight 'position' must be > 0: without handles nothing moves.")
    return w


def cage_points(V, F, offset=0.02):
    """Points just inside the cage, one per face: its centroid moved inward by ``offset``
    times the cage's size, kept where it is still inside (deterministic). For the
    smoothness term.

    Returns
    -------
    S : (s, 3) float64
    """
    V, F = as_cage(V, F, require_outward=True)
    N, _ = face_normals(V, F)
    S = V[F].mean(axis=1) - offset * cage_scale(V) * N
    return S[np.abs(winding_number(S, V, F) - 1.0) < 1e-6]


def _constraint_points(name, P, V, F, at_least):
    P = as_points(P, name=name)
    if len(P) < at_least:
        raise CageError(f"{name} must hold at least {at_least} point(s), got {len(P)}.")
    require_inside(P, V, F, f"the {name} of a variational harmonic map")
    return P


def _pull_matrix(V, F, weight):
    """The pull towards the rest map and its affine images, as a quadratic form.

    With ``Y = [X0, e]`` ((m + t), 4), ``e`` one on A's rows and zero on B's, the maps
    ``X0 M^T + e t^T`` are the affine maps ``p -> M p + t`` (linear reproduction). The pull
    is the squared distance from X to that span in the metric ``S = diag(weight)``:
    ``X^T P X`` with ``P = S - S Y (Y^T S Y)^-1 Y^T S``. It vanishes on the identity and on
    every rigid motion or similarity, so those stay exact solutions, and it settles every
    direction the constraints leave free except the affine ones. With the normal matrix's
    own diagonal as ``weight`` it is equally small against every row of the system, A's
    (in units of length) and B's (without unit) alike, which keeps the system as well
    conditioned as the pull allows.

    Parameters
    ----------
    V : (m, 3), F : (t, 3)
        The cage.
    weight : (m + t,) float64
        Positive metric, one entry per row of X.

    Returns
    -------
    P : ((m + t), (m + t)) float64
    """
    m, t = len(V), len(F)
    Y = np.column_stack([rest_map(V, F), np.r_[np.ones(m), np.zeros(t)]])
    SY = weight[:, None] * Y
    return np.diag(weight) - SY @ np.linalg.solve(Y.T @ SY, SY.T)


# Exercise 5.4 (4 points): assembling and factorising the least-squares system
def precompute(V, F, handles, rigid_points, smooth_points=None, weights=None):
    """Assemble the normal equations of the energy and factorise them, once per set of
    constraint points.

    With ``L`` the cage's size (bounding-box diagonal), ``h``, ``r``, ``s`` the numbers of
    handles, rigidity and smoothness points, the energy of ``X = [A; B]`` and rotations
    ``R_j`` is

        E = w_position / (h L^2) sum_i |f(h_i) - target_i|^2
          + w_rigidity / r       sum_j |J_f(r_j) - R_j|_F^2
          + w_smoothness L^2 / s sum_k |H_f(s_k)|_F^2
          + mu X^T P X,

    each term a mean over its points, scaled so that the weights have no unit. The last
    term, with ``mu = REGULARISATION`` and P from :func:`_pull_matrix` (its metric the
    diagonal of the normal matrix of the first three terms), pulls towards the rest map and
    its affine images (never towards zero): the identity, rigid motions and similarities stay
    exact solutions, and the system is definite as soon as the constraints fix an affine map (one
    handle and one rigidity point, or four handles not in a plane). ``|H|_F^2`` is the full Frobenius norm of
    the 3 x 3 Hessians of the three components of f (not the sum of squares of the 5
    packed entries). The same ((m + t), (m + t)) normal matrix ``K`` serves the x, y and z
    columns of X.

    Parameters
    ----------
    V : (m, 3), F : (t, 3)
        The cage.
    handles : (h, 3) array_like
        Rest positions of the positional constraints, inside the cage (h >= 1).
    rigid_points : (r, 3) array_like
        Points where the Jacobian should be a rotation (near the medial axis), inside.
    smooth_points : (s, 3) array_like, optional
        Points where the Hessian should vanish (near the cage); default :func:`cage_points`.
    weights : dict, optional
        ``{"position": ..., "rigidity": ..., "smoothness": ...}``, defaults ``WEIGHTS``.

    Returns
    -------
    state : dict of plain arrays and numbers
        ``"V", "F", "handles", "rigid_points", "smooth_points"``; ``"values"`` (h, m + t)
        the basis at the handles; ``"gradients"`` (r, m + t, 3) at the rigidity points;
        ``"hessians"`` (s, m + t, 5) at the smoothness points; ``"w_position"``,
        ``"w_rigidity"``, ``"w_smoothness"`` (the coefficients in front of each sum above,
        units and means included), ``"mu"`` and ``"pull"`` ((m + t), (m + t)) the pull's
        weight and matrix P, ``"X0"`` ((m + t), 3) the rest map, ``"K"`` the normal matrix
        (pull included) and ``"cholesky"`` its lower Cholesky factor;
        ``"rest_jacobians"`` (r, 3, 3) and ``"rest_smoothness"`` ((m + t), 3), the rest
        map's Jacobians and its smoothness term's gradient (rounding noise around I and 0),
        from which :func:`solve` builds its right-hand sides.

    Raises
    ------
    CageError
        Bad cage, points not inside, no handle, bad weights, or a system that cannot be
        factorised.
    """
    V, F = as_cage(V, F, require_outward=True)
    handles = _constraint_points("handles", handles, V, F, 1)
    rigid_points = _constraint_points("rigid_points", rigid_points, V, F, 0)
    smooth_points = cage_points(V, F) if smooth_points is None else \
        _constraint_points("smooth_points", smooth_points, V, F, 0)
    w = _check_weights(weights)
    L = cage_scale(V)
    if len(rigid_points) == 0 and np.linalg.matrix_rank(handles - handles.mean(0), tol=1e-9 * L) < 3:
        raise CageError("the system cannot be regularised: with no rigidity point the handles "
                        "must fix an affine map (at least four, not in one plane).")
    ### BEGIN SOLUTION
    values = _basis_rows(handles, V, F)
    gradients = _gradient_rows(rigid_points, V, F)
    hessians = _hessian_rows(smooth_points, V, F)
    w_position = w["position"] / (len(handles) * L ** 2)
    w_rigidity = w["rigidity"] / max(len(rigid_points), 1)
    w_smoothness = w["smoothness"] * L ** 2 / max(len(smooth_points), 1)
    W = _frobenius_rows()
    K = w_position * values.T @ values \
        + w_rigidity * np.einsum("jua,jva->uv", gradients, gradients) \
        + w_smoothness * np.einsum("kue,fe,fg,kvg->uv", hessians, W, W, hessians, optimize=True)
    mu = REGULARISATION
    pull = _pull_matrix(V, F, np.diag(K).copy())
    K = K + mu * pull
    try:
        cholesky = scipy.linalg.cholesky(K, lower=True)
    except np.linalg.LinAlgError:
        raise CageError("the normal matrix is not positive definite even with the pull "
                        "towards the rest map: check the constraint points and weights.") from None
    X0 = rest_map(V, F)
    state = {"V": V, "F": F, "handles": handles, "rigid_points": rigid_points,
             "smooth_points": smooth_points, "values": values, "gradients": gradients,
             "hessians": hessians, "w_position": w_position, "w_rigidity": w_rigidity,
             "w_smoothness": w_smoothness, "mu": mu, "pull": pull, "X0": X0,
             "K": K, "cholesky": cholesky}
    # The rest map's own residuals (rounding noise: it is the identity), for solve().
    state["rest_jacobians"] = jacobians(state, X0)
    H0 = np.einsum("kue,ua->kae", hessians, X0) @ (W.T @ W)                  # (s, 3, 5)
    state["rest_smoothness"] = -w_smoothness * np.einsum("kue,kae->ua", hessians, H0)
    return state
    ### END SOLUTION


def _check_targets(state, targets):
    targets = as_points(targets, name="targets")
    if targets.shape != state["handles"].shape:
        raise CageError(f"targets must have the handles' shape {state['handles'].shape}, "
                        f"got {targets.shape}: one target per handle.")
    return targets


def _check_rotations(state, rotations):
    r = len(state["rigid_points"])
    if rotations is None:
        return np.broadcast_to(np.eye(3), (r, 3, 3)).copy()
    rotations = _as_matrices(rotations)
    if rotations.shape != (r, 3, 3):
        raise CageError(f"rotations must have shape ({r}, 3, 3), one per rigidity point, "
                        f"got {rotations.shape}.")
    return rotations


def energy_terms(state, X, rotations, targets):
    """The four terms of the energy of :func:`precompute`, as a dict of floats.

    Parameters
    ----------
    state : dict from :func:`precompute`
    X : ((m + t), 3) float64
        ``[A; B]``.
    rotations : (r, 3, 3) float64
    targets : (h, 3) float64

    Returns
    -------
    terms : dict
        ``"position"``, ``"rigidity"``, ``"smoothness"``, ``"regularisation"``.
    """
    J = jacobians(state, X)
    H = np.einsum("kue,ua->kae", state["hessians"], X)                     # (s, 3, 5)
    return {
        "position": state["w_position"] * float(np.sum((state["values"] @ X - targets) ** 2)),
        "rigidity": state["w_rigidity"] * float(np.sum((J - rotations) ** 2)),
        "smoothness": state["w_smoothness"] * float(np.sum((H @ _frobenius_rows().T) ** 2)),
        "regularisation": state["mu"] * float(np.sum(X * (state["pull"] @ X))),
    }


def jacobians(state, X):
    """Jacobians of the map ``X`` at the rigidity points: ``J_j = X^T G_j`` (r, 3, 3)."""
    return np.einsum("jua,ub->jba", state["gradients"], X)


def split(state, X):
    """``A`` (m, 3) and ``B`` (t, 3) of ``X = [A; B]``."""
    m = len(state["V"])
    return X[:m], X[m:]


# Exercise 5.5 (5 points): the local/global alternation
def solve(state, targets, iterations=10, rotations=None, as_similar=False):
    """The variational harmonic map that moves the handles to their targets.

    Alternate, ``iterations`` times:

    1. global step: with the rotations fixed, solve the normal equations
       ``K X = w_position Phi^T targets + w_rigidity sum_j G_j R_j^T`` (one triangular
       solve each way with the stored Cholesky factor: nothing is factorised here),
       ``Phi`` (h, m + t) the basis at the handles, ``G_j`` (m + t, 3) the gradients at
       rigidity point j (the smoothness term and the pull have no right-hand side);
    2. local step: replace each ``R_j`` by the closest rotation (or, with ``as_similar``,
       similarity) to the Jacobian ``J_f(r_j)``.

    Each step minimises the energy over its own variables, so the energy cannot rise.

    Parameters
    ----------
    state : dict from :func:`precompute`
    targets : (h, 3) array_like
        Where the handles should go.
    iterations : int >= 1
    rotations : (r, 3, 3) array_like, optional
        Starting rotations (default the identity); pass the previous frame's
        (:func:`rotations_of`) to warm-start an interactive edit.
    as_similar : bool
        Rigidity targets ``s_j R_j`` (rotation times one scale) instead of rotations.

    Returns
    -------
    A : (m, 3) float64
    B : (t, 3) float64
        The map ``f = phi @ A + psi @ B``.
    energies : (iterations,) float64
        ``energies[k]``: the energy after the k-th global step, with the rotations that
        step used (non-increasing).
    """
    targets = _check_targets(state, targets)
    R = _check_rotations(state, rotations)
    if int(iterations) != iterations or iterations < 1:
        raise CageError(f"iterations must be an integer >= 1, got {iterations!r}.")
    ### BEGIN SOLUTION
    X0 = state["X0"]
    # Solve for the change from the rest map, X = X0 + Delta, with right-hand sides built
    # from the constraints' residuals at X0. They lie in the range of the constraints,
    # where K is large, so rounding is not amplified in the directions only the tiny pull
    # towards X0 controls: the identity comes out exact even when the system is nearly
    # singular. (Building K X = b directly would lose up to 1/mu of the digits there.)
    position = state["w_position"] * state["values"].T @ (targets - state["values"] @ X0)
    rest = position + state["rest_smoothness"]
    project = closest_similarity if as_similar else closest_rotation
    energies = []
    for _ in range(int(iterations)):
        rigidity = np.einsum("jua,jba->ub", state["gradients"], R - state["rest_jacobians"])
        X = X0 + scipy.linalg.cho_solve((state["cholesky"], True), rest + state["w_rigidity"] * rigidity)
        energies.append(sum(energy_terms(state, X, R, targets).values()))
        if len(R):
            R = project(jacobians(state, X))
    A, B = split(state, X)
    return A, B, np.array(energies)
    ### END SOLUTION


def rotations_of(state, A, B, as_similar=False):
    """The rotations (r, 3, 3) of the map ``(A, B)`` at the rigidity points: the closest
    rotations (or similarities) to its Jacobians, to warm-start the next frame."""
    J = jacobians(state, np.vstack([A, B]))
    return closest_similarity(J) if as_similar else closest_rotation(J)


def deform(phi, psi, A, B):
    """Points moved by the map: ``phi @ A + psi @ B`` (n, 3), with chapter 4's coordinates
    ``phi`` (n, m) and ``psi`` (n, t) of the points."""
    return np.asarray(phi) @ A + np.asarray(psi) @ B


def medial_points(V_mesh, F_mesh, count, resolution=48):
    """Points near the medial axis of a closed mesh, for the rigidity constraints.

    Voxelise the inside (generalised winding number at voxel centres), take the Euclidean
    distance transform, keep the ridge voxels (local maxima of the distance among their 26
    neighbours, the discrete medial axis), and thin them to ``count`` by farthest-point
    sampling from the deepest one. Deterministic.

    Parameters
    ----------
    V_mesh : (n, 3), F_mesh : (k, 3)
        A closed triangle mesh (the shape, not the cage).
    count : int
        How many points.
    resolution : int
        Voxels along the longest side of the bounding box.

    Returns
    -------
    M : (count, 3) float64
        Points inside the mesh (fewer when the ridge has fewer voxels).
    """
    V_mesh = as_points(V_mesh, name="V_mesh")
    F_mesh = np.asarray(F_mesh)
    lo, hi = V_mesh.min(0), V_mesh.max(0)
    step = (hi - lo).max() / resolution
    shape = np.maximum(np.ceil((hi - lo) / step).astype(int), 1) + 2
    axes = [lo[a] + step * (np.arange(shape[a]) - 0.5) for a in range(3)]
    centres = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    inside = (np.abs(winding_number(centres, V_mesh, F_mesh)) > 0.5).reshape(shape)
    if not inside.any():
        raise CageError("medial_points: no voxel centre is inside the mesh; raise the resolution.")
    depth = ndimage.distance_transform_edt(inside)
    ridge = inside & (depth >= ndimage.maximum_filter(depth, size=3)) & (depth >= 1.0)
    candidates = np.argwhere(ridge)
    if len(candidates) < count:
        candidates = np.argwhere(inside)
    points = np.stack([axes[a][candidates[:, a]] for a in range(3)], -1)
    order = [int(np.argmax(depth[tuple(candidates.T)]))]
    distance = np.linalg.norm(points - points[order[0]], axis=1)
    while len(order) < min(count, len(points)):
        order.append(int(np.argmax(distance)))
        distance = np.minimum(distance, np.linalg.norm(points - points[order[-1]], axis=1))
    return points[order]
