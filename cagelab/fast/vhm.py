"""A fast per-frame path for chapter 5's variational harmonic maps.

Read this beside ``solutions/vhm.py``. The reference's :func:`solve` alternates, per frame,
between a back-substitution with the Cholesky factor of the ((m + t) x (m + t)) normal
matrix and an SVD of every Jacobian at the rigidity points. Both steps are linear algebra
on quantities that only the targets and the rotations change, so almost all of it can be
done once, in :func:`prepare`:

* The change from the rest map is affine in the targets and the rotations. With
  ``d = T - Phi X0`` (h, 3) the handles' residuals at the rest map and ``D`` (3 r, 3) the
  rotations' residuals (block j is ``(R_j - J0_j)^T``, ``J0`` the rest map's Jacobians),

      X = X0 + K^-1 rest_smoothness + P_T d + M D,   P_T = w_position K^-1 Phi^T,  M = w_rigidity K^-1 G,

  ``G`` ((m + t), 3 r) the gradients at the rigidity points side by side. The three
  matrices come from one triangular solve with many right-hand sides.
* The Jacobians (transposed, block j is ``J_j^T = G_j^T X``) are then
  ``c + Z D`` with ``c = G^T (X0 + K^-1 rest_smoothness) + (G^T P_T) d`` and the small dense
  ``Z = G^T M`` (3 r x 3 r): the alternation runs in the space of the rotations alone, and
  only the final X needs the long product ``[P_T, M] [d; D]``.
* The closest rotation of a 3 x 3 matrix is compiled (:func:`closest_rotations_fast`):
  a one-sided Jacobi SVD (accurate to the last bits, rank-deficient matrices included), then
  ``R = u1 w1^T + u2 w2^T + (u1 x u2)(w1 x w2)^T`` from the two largest singular pairs. That
  is the reference's ``U diag(1, 1, det(U W^T)) W^T``: both factors are rotations, and where
  ``det J < 0`` the smallest singular direction is the one flipped. From the second
  iteration on, each Jacobi starts from the previous iteration's right singular vectors.

Mesh deformation is one product with a float32 matrix streamed once per frame
(:func:`mesh_matrix` and :func:`deform_fast`, the (n, m + t) matrix ``[phi, psi]``), or, shorter,
with the (n, h + 3 r) matrix ``[phi, psi] [P_T, M]`` of the same affine space
(:func:`reduced_mesh` and :func:`deform_reduced`): the deformed mesh is the rest mesh plus
that matrix times the frame's coefficients ``[d; D]`` of :func:`solve_coefficients`. Both
accumulate in float64; only the matrix is rounded to float32.

Everything is tested equal to the reference (``tests/tooling/test_fast_vhm.py``): the maps
to 1e-10 of the cage size, the rotations to 1e-12.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from numba import njit, prange

from cagelab.fast.threads import numba_threads
from cagelab.geometry.validate import CageError

__all__ = ["prepare", "solve_coefficients", "solve_fast", "closest_rotations_fast", "mesh_matrix",
           "deform_fast", "reduced_mesh", "deform_reduced"]

#: Compiled without fast-math (no reordering of the solver's operations), machine code
#: cached on disk.
_JIT = dict(cache=True, fastmath=False, error_model="numpy")

#: One-sided Jacobi stops rotating a pair of columns once their cosine is below this.
_ORTHOGONAL = 2.0 ** -53

#: Sweeps of the Jacobi SVD; 3 x 3 matrices converge (quadratically) in about five.
_SWEEPS = 30


def prepare(state):
    """The per-frame solver's precomputed arrays, from the reference's ``precompute``.

    Parameters
    ----------
    state : dict
        From ``solutions/vhm.py``'s ``precompute``: uses ``"V"`` (m, 3), ``"values"``
        (h, m + t), ``"gradients"`` (r, m + t, 3), ``"cholesky"`` ((m + t), (m + t)),
        ``"X0"`` ((m + t), 3), ``"rest_jacobians"`` (r, 3, 3), ``"rest_smoothness"``
        ((m + t), 3), ``"w_position"``, ``"w_rigidity"``.

    Returns
    -------
    prepared : dict of plain arrays
        ``"m"`` and ``"r"`` (ints); ``"base"`` ((m + t), 3) the map for zero residuals,
        ``X0 + K^-1 rest_smoothness``; ``"basis"`` ((m + t), h + 3 r) ``[P_T, M]``;
        ``"rest_handles"`` (h, 3) ``Phi X0``; ``"c0"`` (3 r, 3) and ``"ZT"`` (3 r, h) with
        ``c = c0 + ZT d``; ``"Z"`` (3 r, 3 r); ``"J0T"`` (3 r, 3) the rest Jacobians,
        transposed and stacked.
    """
    values, gradients = state["values"], state["gradients"]
    h, (r, N, _) = len(values), gradients.shape
    # G[:, 3 j + a] = gradient of the basis at rigidity point j, component a.
    G = np.ascontiguousarray(gradients.transpose(1, 0, 2).reshape(N, 3 * r))
    rhs = np.hstack([values.T, G, state["rest_smoothness"]])
    solved = scipy.linalg.cho_solve((state["cholesky"], True), rhs)
    P_T = state["w_position"] * solved[:, :h]
    M = state["w_rigidity"] * solved[:, h:h + 3 * r]
    base = state["X0"] + solved[:, h + 3 * r:]
    J0T = np.ascontiguousarray(state["rest_jacobians"].transpose(0, 2, 1).reshape(3 * r, 3))
    return {"m": len(state["V"]), "r": r, "base": base,
            "basis": np.ascontiguousarray(np.hstack([P_T, M])),
            "rest_handles": values @ state["X0"], "c0": G.T @ base,
            "ZT": np.ascontiguousarray(G.T @ P_T), "Z": np.ascontiguousarray(G.T @ M), "J0T": J0T}


@njit(**_JIT)
def _rotate_columns(A, p, q, c, s):
    """Columns p, q of A (3, 3) replaced by ``c a_p - s a_q`` and ``s a_p + c a_q``."""
    for i in range(3):
        ap, aq = A[i, p], A[i, q]
        A[i, p] = c * ap - s * aq
        A[i, q] = s * ap + c * aq


@njit(**_JIT)
def _jacobi_svd(A, W):
    """One-sided Jacobi: rotate the columns of A (3, 3), in place, until they are mutually
    orthogonal; W (3, 3), a rotation on entry, accumulates the rotations. Then the columns
    of A are ``sigma_i u_i`` and those of W the ``w_i``, for the SVD of ``A_entry W_entry^T``."""
    for _ in range(_SWEEPS):
        rotated = False
        for p, q in ((0, 1), (0, 2), (1, 2)):
            alpha = A[0, p] ** 2 + A[1, p] ** 2 + A[2, p] ** 2
            beta = A[0, q] ** 2 + A[1, q] ** 2 + A[2, q] ** 2
            gamma = A[0, p] * A[0, q] + A[1, p] * A[1, q] + A[2, p] * A[2, q]
            if gamma == 0.0 or abs(gamma) <= _ORTHOGONAL * math.sqrt(alpha * beta):
                continue
            rotated = True
            zeta = (beta - alpha) / (2.0 * gamma)
            # the smaller root of t^2 + 2 zeta t - 1 = 0 (an angle below 45 degrees)
            t = math.copysign(1.0, zeta) / (abs(zeta) + math.hypot(1.0, zeta))
            c = 1.0 / math.sqrt(1.0 + t * t)
            _rotate_columns(A, p, q, c, c * t)
            _rotate_columns(W, p, q, c, c * t)
        if not rotated:
            break


@njit(**_JIT)
def _cross(ax, ay, az, bx, by, bz):
    """a x b, as three numbers."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(**_JIT)
def _project_block(T, row, out, as_similar, A, W, warm):
    """The closest rotation (or similarity) of the 3 x 3 block ``T[row:row + 3]`` into
    ``out[row:row + 3]``. Scratch A (3, 3); W (3, 3) its right singular vectors on return.
    With ``warm``, W holds on entry those of a nearby matrix (the previous iteration's
    Jacobian): Jacobi then starts from ``T W`` and needs a sweep or two instead of five.
    Scalars only otherwise: no allocation per matrix."""
    for i in range(3):
        for k in range(3):
            if warm:
                A[i, k] = T[row + i, 0] * W[0, k] + T[row + i, 1] * W[1, k] + T[row + i, 2] * W[2, k]
            else:
                A[i, k] = T[row + i, k]
                W[i, k] = 1.0 if i == k else 0.0
    _jacobi_svd(A, W)
    sigma = (math.sqrt(A[0, 0] ** 2 + A[1, 0] ** 2 + A[2, 0] ** 2),
             math.sqrt(A[0, 1] ** 2 + A[1, 1] ** 2 + A[2, 1] ** 2),
             math.sqrt(A[0, 2] ** 2 + A[1, 2] ** 2 + A[2, 2] ** 2))
    # the two largest singular values, first and second
    smallest = 2 if sigma[2] <= sigma[0] and sigma[2] <= sigma[1] else (1 if sigma[1] <= sigma[0] else 0)
    first, second = (1, 2) if smallest == 0 else ((0, 2) if smallest == 1 else (0, 1))
    if sigma[second] > sigma[first]:
        first, second = second, first
    if sigma[first] == 0.0:             # J = 0: every rotation is as near; the reference's is I
        for i in range(3):
            for k in range(3):
                out[row + i, k] = 1.0 if i == k and not as_similar else 0.0
        return
    u1x, u1y, u1z = A[0, first] / sigma[first], A[1, first] / sigma[first], A[2, first] / sigma[first]
    if sigma[second] > 0.0:
        u2x, u2y, u2z = A[0, second] / sigma[second], A[1, second] / sigma[second], A[2, second] / sigma[second]
    else:                                                     # rank 1: any unit vector normal to u1
        if abs(u1x) <= abs(u1y) and abs(u1x) <= abs(u1z):
            u2x, u2y, u2z = _cross(u1x, u1y, u1z, 1.0, 0.0, 0.0)
        elif abs(u1y) <= abs(u1z):
            u2x, u2y, u2z = _cross(u1x, u1y, u1z, 0.0, 1.0, 0.0)
        else:
            u2x, u2y, u2z = _cross(u1x, u1y, u1z, 0.0, 0.0, 1.0)
        length = math.sqrt(u2x * u2x + u2y * u2y + u2z * u2z)
        u2x, u2y, u2z = u2x / length, u2y / length, u2z / length
    u3x, u3y, u3z = _cross(u1x, u1y, u1z, u2x, u2y, u2z)
    w1x, w1y, w1z = W[0, first], W[1, first], W[2, first]
    w2x, w2y, w2z = W[0, second], W[1, second], W[2, second]
    w3x, w3y, w3z = _cross(w1x, w1y, w1z, w2x, w2y, w2z)
    u1, u2, u3 = (u1x, u1y, u1z), (u2x, u2y, u2z), (u3x, u3y, u3z)
    w1, w2, w3 = (w1x, w1y, w1z), (w2x, w2y, w2z), (w3x, w3y, w3z)
    for i in range(3):
        for k in range(3):
            out[row + i, k] = u1[i] * w1[k] + u2[i] * w2[k] + u3[i] * w3[k]
    if as_similar:
        trace = 0.0
        for i in range(3):
            for k in range(3):
                trace += out[row + i, k] * T[row + i, k]
        scale = max(0.0, trace / 3.0)
        for i in range(3):
            for k in range(3):
                out[row + i, k] *= scale


@njit(**_JIT)
def _project_all(T, out, as_similar, W, warm):
    """Closest rotations (similarities) of the stacked 3 x 3 blocks of T (3 k, 3) into out;
    W (k, 3, 3) the right singular vectors (see :func:`_project_block`)."""
    A = np.empty((3, 3))
    for j in range(T.shape[0] // 3):
        _project_block(T, 3 * j, out, as_similar, A, W[j], warm)


def closest_rotations_fast(J, as_similar=False):
    """The closest rotations (or, with ``as_similar``, similarities ``s R``) of 3 x 3
    matrices, compiled; equal to the reference's ``closest_rotation`` (``closest_similarity``).

    Parameters
    ----------
    J : (k, 3, 3) array_like of float

    Returns
    -------
    R : (k, 3, 3) float64
        Rotations, det +1 also where det J <= 0 (times the scale ``max(0, trace(R^T J) / 3)``
        with ``as_similar``).
    """
    J = np.asarray(J, dtype=np.float64)
    if J.ndim != 3 or J.shape[1:] != (3, 3):
        raise CageError(f"J must have shape (k, 3, 3), got {J.shape}.")
    if not np.isfinite(J).all():
        raise CageError("J holds NaN or infinity.")
    T = np.ascontiguousarray(J.reshape(-1, 3))
    out = np.empty_like(T)
    _project_all(T, out, bool(as_similar), np.empty((len(J), 3, 3)), False)
    return out.reshape(J.shape)


@njit(**_JIT)
def _alternate(c, Z, J0T, Q, iterations, as_similar):
    """The local/global alternation in the space of the rotations.

    c (3 r, 3): the Jacobians (transposed, stacked) for rotations equal to the rest
    Jacobians; Z (3 r, 3 r); J0T (3 r, 3); Q (3 r, 3) the starting rotations (transposed,
    stacked), overwritten by the final ones. Returns D (3 r, 3), ``Q - J0T`` for the
    rotations the last global step used.
    """
    D = Q - J0T
    W = np.empty((Q.shape[0] // 3, 3, 3))
    for iteration in range(iterations):
        D = Q - J0T
        T = c + np.dot(Z, D)                       # the global step's Jacobians, transposed
        _project_all(T, Q, as_similar, W, iteration > 0)    # the local step
    return D


def _check_frame(prepared, targets, iterations, rotations):
    targets = np.asarray(targets, dtype=np.float64)
    if targets.shape != prepared["rest_handles"].shape:
        raise CageError(f"targets must have shape {prepared['rest_handles'].shape}, got {targets.shape}.")
    if int(iterations) != iterations or iterations < 1:
        raise CageError(f"iterations must be an integer >= 1, got {iterations!r}.")
    r = prepared["r"]
    if rotations is None:
        rotations = np.broadcast_to(np.eye(3), (r, 3, 3))
    rotations = np.asarray(rotations, dtype=np.float64)
    if rotations.shape != (r, 3, 3):
        raise CageError(f"rotations must have shape ({r}, 3, 3), got {rotations.shape}.")
    return targets, int(iterations), rotations


def solve_coefficients(prepared, targets, iterations=10, rotations=None, as_similar=False):
    """One frame of the alternation, in the coordinates of the map's affine space.

    Parameters
    ----------
    prepared : dict from :func:`prepare`
    targets : (h, 3) array_like
    iterations : int >= 1
    rotations : (r, 3, 3) array_like, optional
        Starting rotations (default the identity), e.g. the previous frame's.
    as_similar : bool

    Returns
    -------
    y : (h + 3 r, 3) float64
        ``[d; D]``: the map is ``X = base + basis @ y`` (see :func:`prepare`).
    rotations : (r, 3, 3) float64
        The closest rotations (similarities) to the final map's Jacobians: the reference's
        ``rotations_of(state, A, B)``, to warm-start the next frame.
    """
    targets, iterations, rotations = _check_frame(prepared, targets, iterations, rotations)
    d = targets - prepared["rest_handles"]
    r = prepared["r"]
    Q = np.ascontiguousarray(rotations.transpose(0, 2, 1).reshape(3 * r, 3))
    if r:
        c = prepared["c0"] + prepared["ZT"] @ d
        D = _alternate(c, prepared["Z"], prepared["J0T"], Q, iterations, bool(as_similar))
    else:
        D = Q
    return np.vstack([d, D]), Q.reshape(r, 3, 3).transpose(0, 2, 1).copy()


def solve_fast(prepared, targets, iterations=10, rotations=None, as_similar=False):
    """The reference's ``solve``, per frame: the same map for the same arguments.

    Parameters as :func:`solve_coefficients`.

    Returns
    -------
    A : (m, 3) float64
    B : (t, 3) float64
    rotations : (r, 3, 3) float64
        The closest rotations to the final map's Jacobians (for the next frame), instead of
        the reference's energies.
    """
    y, rotations = solve_coefficients(prepared, targets, iterations, rotations, as_similar)
    X = prepared["base"] + prepared["basis"] @ y
    m = prepared["m"]
    return X[:m], X[m:], rotations


def mesh_matrix(phi, psi):
    """``[phi, psi]`` (n, m + t) as float32, for :func:`deform_fast`.

    Parameters
    ----------
    phi : (n, m), psi : (n, t)
        Chapter 4's coordinates of the mesh vertices.
    """
    return np.ascontiguousarray(np.hstack([phi, psi]), dtype=np.float32)


#: Fast-math lets each row's sums be vectorised: their order does not matter at float32
#: precision. Not used for the solver, whose operations follow the reference's.
_JIT_PRODUCT = dict(cache=True, fastmath=True, error_model="numpy")


@njit(**_JIT_PRODUCT)
def _row_sums(W, i, Xt):
    """``W[i] @ Xt.T`` (three numbers), the sums in float64."""
    a0, a1, a2 = 0.0, 0.0, 0.0
    for u in range(W.shape[1]):
        w = np.float64(W[i, u])
        a0 += w * Xt[0, u]
        a1 += w * Xt[1, u]
        a2 += w * Xt[2, u]
    return a0, a1, a2


@njit(**_JIT_PRODUCT)
def _pair_sums(W, i, Xt):
    """Rows i and i + 1 of ``W @ Xt.T`` (six numbers): each entry of Xt is loaded once for
    both rows, which keeps the loop bound by reading W."""
    a0, a1, a2, b0, b1, b2 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for u in range(W.shape[1]):
        x0, x1, x2 = Xt[0, u], Xt[1, u], Xt[2, u]
        w, v = np.float64(W[i, u]), np.float64(W[i + 1, u])
        a0 += w * x0
        a1 += w * x1
        a2 += w * x2
        b0 += v * x0
        b1 += v * x1
        b2 += v * x2
    return a0, a1, a2, b0, b1, b2


@njit(parallel=True, **_JIT_PRODUCT)
def _affine_product(W, Xt, offset, out):
    """``out = offset + W @ Xt.T``: W (n, k) float32, Xt (3, k) and offset, out (n, 3)
    float64, the sums in float64, two rows at a time."""
    n = W.shape[0]
    for pair in prange((n + 1) // 2):
        i = 2 * pair
        if i + 1 < n:
            a0, a1, a2, b0, b1, b2 = _pair_sums(W, i, Xt)
            out[i + 1, 0] = offset[i + 1, 0] + b0
            out[i + 1, 1] = offset[i + 1, 1] + b1
            out[i + 1, 2] = offset[i + 1, 2] + b2
        else:
            a0, a1, a2 = _row_sums(W, i, Xt)
        out[i, 0] = offset[i, 0] + a0
        out[i, 1] = offset[i, 1] + a1
        out[i, 2] = offset[i, 2] + a2


def _product(W, y, offset, threads):
    out = np.empty((len(W), 3))
    with numba_threads(threads):
        _affine_product(W, np.ascontiguousarray(np.asarray(y, dtype=np.float64).T), offset, out)
    return out


def deform_fast(W, A, B, threads=None):
    """Points moved by the map (A, B): ``W @ [A; B]`` (n, 3) float64, W from :func:`mesh_matrix`."""
    return _product(W, np.vstack([A, B]), np.zeros((len(W), 3)), threads)


def reduced_mesh(prepared, phi, psi):
    """The mesh in the map's affine space: its position for zero coefficients and the
    matrix of the coefficients ``y`` of :func:`solve_coefficients`.

    Parameters
    ----------
    prepared : dict from :func:`prepare`
    phi : (n, m), psi : (n, t)

    Returns
    -------
    rest : (n, 3) float64
        ``[phi, psi] @ base``.
    C : (n, h + 3 r) float32
        ``[phi, psi] @ basis``: fewer columns than ``[phi, psi]`` when h + 3 r < m + t.
    """
    W = np.hstack([phi, psi])
    return W @ prepared["base"], np.ascontiguousarray(W @ prepared["basis"], dtype=np.float32)


def deform_reduced(rest, C, y, threads=None):
    """Points moved by the map of coefficients ``y`` (h + 3 r, 3): ``rest + C @ y`` (n, 3)."""
    return _product(C, y, rest, threads)
