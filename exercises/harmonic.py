# Generated from solutions/ by `cagelab sync`: do not edit by hand.
# Fill in the stubs (search for NotImplementedError), then run `cagelab check`.
"""Chapter 2: harmonic coordinates on a voxel grid.

Joshi, Meyer, DeRose, Green and Sanocki (2007) define the coordinate ``lambda_i`` of cage vertex
``i`` as the solution of Laplace's equation inside the cage whose value on the cage is the
hat function of vertex ``i`` (1 at the vertex, 0 at the others, linear on each triangle).
There is no closed form; we solve on a regular grid of nodes, spacing ``h``:

1. lay a grid over the cage's bounding box, with a margin, and label every node INSIDE
   (an unknown), BOUNDARY (outside or on the cage, but within one cell diagonal of it: a
   known value) or OUTSIDE (unused), see :func:`classify_nodes`;
2. write the discrete Laplace equation at every INSIDE node, "each node is the average of
   its six neighbours", with the values next to the cage given in one of two ways:

   * first order (:func:`laplace_system`, :func:`boundary_values`): every BOUNDARY node
     carries the hat functions of the cage point closest to it;
   * second order, the default (:func:`shortley_weller_system`): the BOUNDARY neighbour is
     replaced by the point where the grid edge crosses the cage (:func:`grid_cuts`), at
     its true distance, carrying the hat functions there (Shortley and Weller 1938);

3. solve it for all cage vertices at once, slowly by iterative averaging
   (:func:`iterative_averaging`, one of the lecture's two ways, the other being a linear
   solve) or fast with conjugate gradients preconditioned by one multigrid cycle
   (:func:`multigrid_solve`);
4. interpolate the node values at the query points: trilinearly (:func:`trilinear_weights`)
   in the first-order scheme, with the matching cut-cell weights (:func:`cut_cell_weights`)
   in the second-order one.

The result (:func:`harmonic_coordinates`) is, up to the discretisation, non-negative (the
discrete maximum principle), a partition of unity (the system is linear, its solution unique,
and the boundary values sum to one), equal to the hat functions on the cage and more local
than mean value coordinates. In the first-order scheme a BOUNDARY node carries the value of
a cage point up to ``sqrt(3) h`` away, so the coordinates and linear reproduction converge
like ``h``; the second-order stencil and its interpolation are exact for linear functions,
so linear reproduction holds to the solver's tolerance, and the coordinates converge like
``h^2`` (slower near a concave edge of the cage, where they are singular). Harmonic
coordinates are defined inside the cage only.

Conventions: ``V`` (m, 3) cage vertices, ``F`` (t, 3) cage triangles counter-clockwise seen
from outside, ``P`` (n, 3) query points. Grid nodes are numbered in C order: node
``(i, j, k)`` of a grid of ``shape`` (nx, ny, nz) is number ``(i * ny + j) * nz + k`` and sits
at ``origin + h * (i, j, k)``.

Library calls you may not use in these exercises: ``igl.harmonic``, ``igl.harmonic_weights``
or any other ready-made harmonic-coordinate or Laplace solver (``pyamg`` included);
``scipy.sparse`` and ``scipy.sparse.linalg`` building blocks are fine.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as la
import scipy.ndimage as ndi
import scipy.sparse as sp
from tqdm.auto import tqdm

from cagelab.geometry.inside import winding_number
from cagelab.geometry.validate import CageError, as_cage, as_points, cage_scale

#: Node labels of :func:`classify_nodes`.
OUTSIDE, INSIDE, BOUNDARY = 0, 1, 2

#: A point this close to the cage (relative to the cage's bounding-box diagonal) is on it:
#: it gets the hat functions exactly.
ON_CAGE_EPS = 1e-12

#: Point-triangle pairs handled at once by the closest-point search: bounds the
#: temporary memory (a few hundred bytes a pair).
PAIRS_PER_CHUNK = 1 << 16

#: Largest number of entries (rows x columns) of the arrays of one block of columns in
#: :func:`multigrid_solve` (2^19 float64: 4 MB).
BLOCK_ENTRIES = 1 << 19

#: Smallest distance of a cut point from its INSIDE node, in cells (:func:`grid_cuts`): a
#: floor that only guards the division by it (an INSIDE node is off the cage).
MIN_CUT = 1e-12

#: Segments meet triangles whose barycentric coordinates at the crossing are down to
#: -CROSSING_SLACK (and at parameters up to 1 + CROSSING_SLACK): a segment through an edge or
#: a corner shared by two triangles must not slip between them (both give the same point).
CROSSING_SLACK = 1e-10

#: Segment-triangle pairs whose bounding boxes are compared at once when segments are
#: intersected with the cage (a few bytes a pair).
CANDIDATES_PER_CHUNK = 1 << 20

#: The six axis directions of a node's neighbours.
NEIGHBOURS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])


def make_grid(V, resolution, margin=2):
    """The grid of chapter 2 over the bounding box of the cage vertices ``V``.

    The cells are cubes: ``resolution`` of them along the longest side of the bounding box,
    as many as needed along the others, plus ``margin`` cells on every side, so that the
    outermost nodes are outside the cage and every node next to the cage has neighbours.

    Parameters
    ----------
    V : (m, 3) float64
        Cage vertices.
    resolution : int
        Cells along the longest side of the bounding box (at least 2).
    margin : int
        Extra cells on each side (at least 1).

    Returns
    -------
    origin : (3,) float64
        Position of node (0, 0, 0).
    h : float
        The cells' side.
    shape : tuple of 3 ints
        Nodes along x, y and z.
    """
    if int(resolution) != resolution or resolution < 2:
        raise CageError(f"resolution must be an integer >= 2, got {resolution!r}.")
    if int(margin) != margin or margin < 1:
        raise CageError(f"margin must be an integer >= 1, got {margin!r}.")
    lo, hi = V.min(axis=0), V.max(axis=0)
    h = float((hi - lo).max()) / int(resolution)
    cells = np.ceil((hi - lo) / h - 1e-9).astype(int)
    shape = tuple(int(c) + 1 + 2 * int(margin) for c in cells)
    return lo - margin * h, h, shape


def node_positions(origin, h, shape, index=None):
    """Positions of grid nodes: (N, 3) for all N = nx ny nz nodes in C order, or (k, 3) for
    the flat node numbers ``index`` (k,)."""
    if index is None:
        index = np.arange(int(np.prod(shape)))
    ijk = np.stack(np.unravel_index(index, shape), axis=1)
    return np.asarray(origin) + h * ijk


# Exercise 2.1 (3 points): the grid's nodes inside, outside and next to the cage
def classify_nodes(V, F, origin, h, shape):
    """Label every node of the grid INSIDE, BOUNDARY or OUTSIDE the cage.

    * BOUNDARY: nodes outside the cage or on it, at most one cell diagonal (``sqrt(3) h``)
      away from it. They carry known values (the hat functions).
    * INSIDE: nodes strictly inside the cage (generalised winding number 1): the unknowns.
    * OUTSIDE: all other nodes; they are not used.

    Every cell the cage passes through has its corners within ``sqrt(3) h`` of the cage,
    so no cell has both an INSIDE and an OUTSIDE corner: the six neighbours of an INSIDE
    node are INSIDE or BOUNDARY, and a point inside the cage always lies in a cell whose
    eight corners have values.

    Parameters
    ----------
    V : (m, 3) float64, F : (t, 3) int
        A closed cage, faces counter-clockwise seen from outside.
    origin : (3,) float64, h : float, shape : tuple of 3 ints
        The grid of :func:`make_grid`.

    Returns
    -------
    labels : (nx, ny, nz) int8
        OUTSIDE (0), INSIDE (1) or BOUNDARY (2) per node.

    Hint: the winding number (``cagelab.geometry.winding_number``) of every node costs
    nodes x triangles work; it is only needed near the cage. Away from it, nodes that are
    6-connected without coming near the cage are all inside or all outside: label the
    connected regions (``scipy.ndimage.label``) and take one winding number per region.
    The nodes near one triangle lie in its bounding box grown by ``sqrt(3) h``: measure
    their distances (:func:`closest_points`) triangle by triangle.
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 2.1 (classify_nodes): the grid's nodes inside, outside and next to the cage")


# Exercise 2.2 (3 points): the point of the cage closest to each point
def closest_points(X, V, F):
    """The point of the cage closest to each of the points X.

    Parameters
    ----------
    X : (k, 3) float64
    V : (m, 3) float64, F : (t, 3) int

    Returns
    -------
    face : (k,) int64
        The triangle that holds the closest point.
    bary : (k, 3) float64
        Its barycentric coordinates in that triangle (non-negative, summing to one).
    distance : (k,) float64

    Hint: the closest point of one triangle is the orthogonal projection onto its plane
    when that falls inside the triangle, and otherwise the nearest of the closest points of
    its three edges (segments, ends included). Find the nearest triangle of each point on
    (points x triangles) arrays, in chunks of points so that memory stays bounded, then the
    barycentric coordinates in that triangle only.
    Not the nearest cage vertex: its hat functions are 1 at one vertex and break linear
    reproduction.
    """
    X = as_points(X, name="X")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 2.2 (closest_points): the point of the cage closest to each point")


def _hat_matrix(face, bary, F, m):
    """Sparse (k, m): row r holds bary[r] at the corners of triangle face[r]."""
    k = len(face)
    rows = np.repeat(np.arange(k), 3)
    return sp.csr_matrix((bary.ravel(), (rows, F[face].ravel())), shape=(k, m))


def boundary_values(X, V, F):
    """The hat functions of every cage vertex at the cage point closest to each point X.

    For a point on the cage these are its barycentric coordinates in its triangle (1 on a
    vertex, linear along an edge); for a point off the cage, those of its closest point
    (the value a BOUNDARY node receives).

    Parameters
    ----------
    X : (k, 3) array_like
        Points (BOUNDARY nodes, or points on the cage).
    V : (m, 3) float64, F : (t, 3) int
        The cage.

    Returns
    -------
    G : (k, m) scipy.sparse.csr_matrix
        ``G[r, i] = Gamma_i(closest point of X[r])``: at most three non-zero entries per
        row, non-negative, summing to one.

    """
    face, bary, _ = closest_points(X, V, F)
    return _hat_matrix(face, bary, F, len(V))


def laplace_system(labels):
    """The discrete Laplace equation at the INSIDE nodes of a labelled grid (the first-order
    scheme; :func:`shortley_weller_system` builds the second-order one from it).

    At an INSIDE node with value ``u_0`` and neighbours ``u_1 .. u_6`` (one cell away along
    +-x, +-y, +-z), the second differences give ``6 u_0 - (u_1 + ... + u_6) = 0`` (times
    ``1/h^2``): every node is the average of its six neighbours. Neighbours that are INSIDE
    are unknowns (matrix ``A``); BOUNDARY neighbours are known and move to the right-hand
    side (matrix ``C``). For the cage vertices' boundary values ``G`` the equations read
    ``A U = C G``.

    Parameters
    ----------
    labels : (nx, ny, nz) int8
        The labels of :func:`classify_nodes` (no INSIDE node on the grid's border and no
        INSIDE node next to an OUTSIDE one).

    Returns
    -------
    A : (n_in, n_in) scipy.sparse.csr_matrix
        6 on the diagonal, -1 between neighbouring INSIDE nodes: symmetric positive definite.
    C : (n_in, n_bd) scipy.sparse.csr_matrix
        1 where an INSIDE node has a BOUNDARY neighbour.
    inside, boundary : (n_in,), (n_bd,) int64
        The flat node numbers of the INSIDE and BOUNDARY nodes, in increasing order: row
        and column ``r`` of ``A`` is node ``inside[r]``, column ``c`` of ``C`` node
        ``boundary[c]``.
    """
    labels = np.asarray(labels)
    shape = labels.shape
    inside = np.flatnonzero(labels == INSIDE)
    boundary = np.flatnonzero(labels == BOUNDARY)
    number = np.full(labels.size, -1, dtype=np.int64)       # row (INSIDE) or column (BOUNDARY)
    number[inside] = np.arange(len(inside))
    number[boundary] = np.arange(len(boundary))
    ijk = np.stack(np.unravel_index(inside, shape), axis=1)
    A_rows, A_cols, C_rows, C_cols = [np.arange(len(inside))], [np.arange(len(inside))], [], []
    A_vals = [np.full(len(inside), 6.0)]
    for step in NEIGHBOURS:
        nb = np.ravel_multi_index((ijk + step).T, shape)
        kind = labels.flat[nb]
        if (kind == OUTSIDE).any():
            raise CageError("an INSIDE node has an OUTSIDE neighbour: the labels leave a gap "
                            "between the inside and the outside (see classify_nodes).")
        to_inside = kind == INSIDE
        A_rows.append(np.flatnonzero(to_inside))
        A_cols.append(number[nb[to_inside]])
        A_vals.append(np.full(to_inside.sum(), -1.0))
        C_rows.append(np.flatnonzero(~to_inside))
        C_cols.append(number[nb[~to_inside]])
    n_in, n_bd = len(inside), len(boundary)
    A = sp.csr_matrix((np.concatenate(A_vals), (np.concatenate(A_rows), np.concatenate(A_cols))),
                      shape=(n_in, n_in))
    C_rows = np.concatenate(C_rows)
    C = sp.csr_matrix((np.ones(len(C_rows)), (C_rows, np.concatenate(C_cols))), shape=(n_in, n_bd))
    return A, C, inside, boundary


def _as_dense_columns(B):
    """Right-hand sides (n, m) as a dense float64 array (they may come sparse)."""
    return B.toarray() if sp.issparse(B) else np.asarray(B, dtype=np.float64)


# Exercise 2.3 (3 points): the teaching solver, iterative averaging
def iterative_averaging(A, B, tol=1e-8, max_iterations=100_000, progress=False):
    """Solve ``A U = B`` by Jacobi iteration, all columns at once: the lecture's
    "iterative averaging".

    Starting from ``U = 0``, each step replaces every unknown by the value its equation
    gives when the other unknowns keep their current values,
    ``U <- U + D^{-1} (B - A U)`` with ``D`` the diagonal of ``A``; for the grid Laplacian
    this sets every INSIDE node to the average of its six neighbours. Stop after the first
    step whose change ``max |D^{-1} (B - A U)|`` (over all entries, measured before the
    step) is at most ``tol``, or after ``max_iterations`` steps.

    Parameters
    ----------
    A : (n, n) scipy.sparse matrix
        Diagonally dominant with a positive diagonal (the matrix of :func:`laplace_system`).
    B : (n, m) ndarray or scipy.sparse matrix
        Right-hand sides, one column per cage vertex.
    tol : float
        Largest change of an entry in the last step.
    max_iterations : int
    progress : bool
        Show a tqdm progress bar (with the current change).

    Returns
    -------
    U : (n, m) float64

    Hint: slow. The error of the smooth modes falls by about ``1 - (pi / N)^2 / 2`` per
    step on a grid of N cells across: thousands of steps at 32^3.
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 2.3 (iterative_averaging): the teaching solver, iterative averaging")


# Exercise 2.4 (3 points): the fast solver, one multigrid preconditioner for every column
def multigrid_solve(A, B, labels, tol=1e-10, max_iterations=200, progress=False):
    """Solve ``A U = B`` for all columns at once, to a relative residual of ``tol``.

    The reference runs conjugate gradients on every column simultaneously, preconditioned
    by one multigrid V-cycle built once for all of them: coarse grids of every other node,
    trilinear interpolation ``P`` between levels, coarse matrices ``P^T A P``, two damped
    Jacobi sweeps before and after each coarse correction, a dense Cholesky solve on the
    coarsest grid. Its iteration count does not grow with the resolution.

    Parameters
    ----------
    A : (n, n) scipy.sparse matrix
        The symmetric positive definite matrix of :func:`laplace_system`.
    B : (n, m) ndarray or scipy.sparse matrix
        Right-hand sides, one column per cage vertex.
    labels : (nx, ny, nz) int8
        The grid's labels: row ``r`` of ``A`` is the r-th INSIDE node in C order (for
        building the coarse grids; a solver that does not need them may ignore them).
    tol : float
        Stop when ``|B_j - A U_j| <= tol |B_j|`` (Euclidean norms) for every column j.
    max_iterations : int
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    U : (n, m) float64

    Hint: any method that factorises or preconditions once and serves every column is
    accepted and graded by the residual it reaches. A sparse LU (``scipy.sparse.linalg.splu``)
    is the shortest, but at 64^3 its factorisation takes minutes and gigabytes; conjugate
    gradients on the columns of a block are plain array arithmetic (``alpha`` and ``beta``
    become one value per column).
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 2.4 (multigrid_solve): the fast solver, one multigrid preconditioner for every column")


# Exercise 2.5 (2 points): trilinear interpolation weights
def trilinear_weights(P, origin, h, shape):
    """Trilinear interpolation from the grid's nodes to the points P, as a sparse matrix.

    A point in the cell with lowest corner ``(i, j, k)``, at fractions ``(s, t, u)`` of the
    cell along x, y, z, gets weight ``(1 - s or s) (1 - t or t) (1 - u or u)`` on each of
    the cell's eight corners. A point on a cell's face belongs to either cell (the weights
    agree); a point on the grid's last node plane uses the last cell.

    Parameters
    ----------
    P : (n, 3) array_like
        Points inside the grid.
    origin : (3,) float64, h : float, shape : tuple of 3 ints
        The grid of :func:`make_grid`.

    Returns
    -------
    T : (n, N) scipy.sparse.csr_matrix, N = nx ny nz
        ``T @ values`` interpolates node values (N, ...) at the points. Every row holds
        non-negative weights summing to one, and reproduces linear functions.

    Not the value of the nearest node or of the cell's lowest corner: that is only first
    order and jumps from cell to cell.
    """
    P = as_points(P)
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 2.5 (trilinear_weights): trilinear interpolation weights")


# Exercise 2.6 (4 points): harmonic coordinates of query points
def harmonic_coordinates(P, V, F, resolution=32, solver="multigrid", margin=2, progress=False, order=2):
    """Harmonic coordinates of points inside a closed cage, computed on a voxel grid.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, inside the cage or on it.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles: closed, manifold, counter-clockwise seen from outside.
    resolution : int
        Grid cells along the longest side of the cage's bounding box (see :func:`make_grid`).
    solver : {"multigrid", "averaging"}
        :func:`multigrid_solve` (fast) or :func:`iterative_averaging` (the lecture's).
    margin : int
        Cells of the grid outside the bounding box on each side.
    progress : bool
        Show the solver's progress (tqdm).
    order : {2, 1}
        2 (the default): the Shortley-Weller system (:func:`shortley_weller_system`) and the
        cut-cell interpolation (:func:`cut_cell_weights`): the coordinates converge like
        ``h^2`` and reproduce linear functions exactly (to the solver's tolerance).
        1: BOUNDARY nodes carry the hat functions of their closest cage point
        (:func:`laplace_system`, :func:`boundary_values`) and the interpolation is
        trilinear: the coordinates and linear reproduction converge like ``h``.

    Returns
    -------
    W : (n, m) float64
        ``W[p, i]`` approximates the harmonic coordinate of cage vertex ``i`` at point ``p``:
        non-negative, rows summing to one (to the solver's tolerance), the hat functions
        exactly on the cage; ``W @ V`` reproduces P to the solver's tolerance (order 2) or
        up to an error of order ``h`` (order 1).

    Raises
    ------
    CageError
        For a bad cage (open, inward, degenerate...), bad arrays, and points outside the
        cage (harmonic coordinates are defined inside only).

    Examples
    --------
    >>> from cagelab import box_cage
    >>> V, F = box_cage()
    >>> W = harmonic_coordinates([[0.2, 0.3, 0.4]], V, F, resolution=16)
    >>> bool(abs(W.sum() - 1) < 1e-8 and W.min() >= 0)
    True

    Hint: first the points: those on the cage (within ``ON_CAGE_EPS`` times the cage's
    size, :func:`closest_points`) get :func:`boundary_values` directly; any other point whose
    winding number is below 1/2 is outside: raise a ``CageError`` that says so and names it.
    Then :func:`make_grid` and :func:`classify_nodes`; for order 2
    :func:`shortley_weller_system`, :func:`unit_diagonal`, a solver and
    :func:`cut_cell_weights`; for order 1
    :func:`boundary_values` at the BOUNDARY nodes, :func:`laplace_system`, a solver, and
    :func:`trilinear_weights` split into its INSIDE and BOUNDARY columns.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=True)
    if solver not in ("multigrid", "averaging"):
        raise CageError(f"solver must be 'multigrid' or 'averaging', got {solver!r}.")
    if order not in (1, 2):
        raise CageError(f"order must be 1 or 2, got {order!r}.")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 2.6 (harmonic_coordinates): harmonic coordinates of query points")


# ----------------------------------------------- the second-order solver (Shortley-Weller)

def _first_crossings(X0, X1, V, F):
    """Where each segment [X0, X1] first meets the cage, going from X0.

    Parameters
    ----------
    X0, X1 : (k, 3) float64
        The segments' ends.
    V : (m, 3) float64, F : (t, 3) int
        The cage.

    Returns
    -------
    tau : (k,) float64
        The crossing is ``X0 + tau (X1 - X0)``, tau in [0, 1]; infinity for a segment that
        does not meet the cage.
    face : (k,) int64
        The triangle crossed there (-1 where none).
    bary : (k, 3) float64
        The crossing's barycentric coordinates in that triangle (non-negative, summing to one).
    """
    T = V[F]                                                   # (t, 3 corners, 3)
    grow = CROSSING_SLACK * cage_scale(V)                      # the boxes, as slack as the test
    low, high = T.min(axis=1) - grow, T.max(axis=1) + grow
    k = len(X0)
    tau = np.full(k, np.inf)
    face = np.full(k, -1, dtype=np.int64)
    bary = np.zeros((k, 3))
    step = max(1, CANDIDATES_PER_CHUNK // max(1, len(F)))
    for s in range(0, k, step):
        a, b = X0[s:s + step], X1[s:s + step]
        # Candidate pairs first: only triangles whose bounding box meets the segment's.
        near = ((np.minimum(a, b)[:, None] <= high[None]) & (np.maximum(a, b)[:, None] >= low[None])).all(axis=2)
        seg, tri = np.nonzero(near)
        t, bc = _segment_triangle(a[seg], b[seg], T[tri])
        hit = np.isfinite(t)
        seg, tri, t, bc = seg[hit], tri[hit], t[hit], bc[hit]
        first = np.lexsort((t, seg))                           # by segment, then nearest first
        keep = first[np.r_[True, seg[first][1:] != seg[first][:-1]]] if len(first) else first
        tau[s + seg[keep]], face[s + seg[keep]], bary[s + seg[keep]] = t[keep], tri[keep], bc[keep]
    return tau, face, bary


def _segment_triangle(X0, X1, T, slack=CROSSING_SLACK):
    """Möller-Trumbore intersection of segments [X0, X1] (k, 3) with triangles T (k, 3, 3):
    parameters tau (k,) in [0, 1] (infinity where they miss, or are parallel) and the
    barycentric coordinates (k, 3) of the crossing, clipped to be non-negative."""
    d = X1 - X0
    e1, e2 = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    parallel = np.abs(det) <= 1e-14 * np.linalg.norm(d, axis=1) * np.linalg.norm(np.cross(e1, e2), axis=1)
    det = np.where(parallel, 1.0, det)
    o = X0 - T[:, 0]
    q = np.cross(o, e1)
    u, v, t = (np.einsum("ij,ij->i", X, Y) / det for X, Y in ((o, p), (d, q), (e2, q)))
    hit = ~parallel & (u >= -slack) & (v >= -slack) & (u + v <= 1 + slack) & (t >= -slack) & (t <= 1 + slack)
    bc = np.clip(np.stack([1.0 - u - v, u, v], axis=1), 0.0, None)
    bc /= np.where(hit, bc.sum(axis=1), 1.0)[:, None]
    return np.where(hit, np.clip(t, 0.0, 1.0), np.inf), bc


def _crossings_or_closest(X0, X1, V, F):
    """:func:`_first_crossings`, with the closest cage point of X1 (tau = 1) for a segment
    whose crossing was missed (X1 is then on the cage to rounding): tau (k,), face (k,),
    bary (k, 3)."""
    tau, face, bary = _first_crossings(X0, X1, V, F)
    missed = ~np.isfinite(tau)
    if missed.any():
        face[missed], bary[missed], _ = closest_points(X1[missed], V, F)
        tau[missed] = 1.0
    return tau, face, bary


def grid_cuts(V, F, origin, h, labels):
    """Where the grid's edges from INSIDE nodes to BOUNDARY nodes cross the cage.

    Every such edge crosses the cage (the INSIDE node is inside, the BOUNDARY node outside
    or on the cage): the cut point is the first crossing seen from the INSIDE node, at the
    distance ``theta h``, ``0 < theta <= 1``, and carries the hat functions of the cut point
    (the barycentric coordinates of the crossing in its triangle). The Shortley-Weller
    stencil of :func:`shortley_weller_system` uses it in place of the BOUNDARY node.

    Parameters
    ----------
    V : (m, 3) float64, F : (t, 3) int
        The cage.
    origin : (3,) float64, h : float
        The grid of :func:`make_grid`.
    labels : (nx, ny, nz) int8
        The labels of :func:`classify_nodes`.

    Returns
    -------
    row : (k,) int64
        The INSIDE node, as its row in the system (its rank among the INSIDE nodes in C order).
    direction : (k,) int64
        Which neighbour: ``NEIGHBOURS[direction]`` is the step from the INSIDE node.
    theta : (k,) float64
        The cut's distance from the INSIDE node in cells, in ``[MIN_CUT, 1]``.
    G : (k, m) scipy.sparse.csr_matrix
        The hat functions at the cut points (three non-zero entries a row, summing to one).

    An edge between two INSIDE nodes that crosses a sliver of the outside (thinner than a
    cell) is not cut: as in :func:`laplace_system`, the two nodes are neighbours.
    """
    shape = labels.shape
    inside = np.flatnonzero(labels == INSIDE)
    ijk = np.stack(np.unravel_index(inside, shape), axis=1)
    rows, dirs, starts, ends = [], [], [], []
    for d, step in enumerate(NEIGHBOURS):
        cut = labels[tuple((ijk + step).T)] == BOUNDARY
        rows.append(np.flatnonzero(cut))
        dirs.append(np.full(cut.sum(), d))
        starts.append(ijk[cut])
        ends.append(ijk[cut] + step)
    row, direction = np.concatenate(rows), np.concatenate(dirs)
    X0 = np.asarray(origin) + h * np.concatenate(starts)
    X1 = np.asarray(origin) + h * np.concatenate(ends)
    tau, face, bary = _crossings_or_closest(X0, X1, V, F)
    # An INSIDE node is off the cage, so tau > 0; MIN_CUT only guards the division by it.
    return row, direction, np.maximum(tau, MIN_CUT), _hat_matrix(face, bary, F, len(V))


def cut_cell_weights(P, V, F, origin, h, labels):
    """Interpolation from the INSIDE nodes and the cage to points inside the cage, exact for
    linear functions (the query points' counterpart of the Shortley-Weller stencil).

    A point ``p`` gets the trilinear weights ``w_c`` of its cell's corners
    (:func:`trilinear_weights`). An INSIDE corner keeps its weight. A BOUNDARY corner ``c``
    (outside the cage, where the harmonic function has no value) is replaced by the point
    ``q_c = p + tau_c (c - p)`` where the segment from ``p`` to ``c`` first meets the cage,
    with weight ``w_c / tau_c``; all weights are then divided by their sum. Since
    ``p = sum_c w_c c`` and ``c = p + (q_c - p) / tau_c``, ``p`` is the same weighted average of
    the INSIDE corners and the points ``q_c``: the weights are non-negative, sum to one, and
    reproduce linear functions, whose values at the ``q_c`` are those of the hat functions.

    Parameters
    ----------
    P : (n, 3) float64
        Points inside the cage (off it).
    V : (m, 3) float64, F : (t, 3) int
        The cage.
    origin : (3,) float64, h : float
        The grid of :func:`make_grid`.
    labels : (nx, ny, nz) int8
        The labels of :func:`classify_nodes`.

    Returns
    -------
    T : (n, n_in) scipy.sparse.csr_matrix
        Weights of the INSIDE nodes (columns in C order, as the rows of the systems).
    H : (n, m) scipy.sparse.csr_matrix
        Weights of the cage vertices (the hat functions at the points ``q_c``, weighted).
        The coordinates are ``T @ U + H`` for node values ``U`` (n_in, m).
    """
    labels = np.asarray(labels)
    shape = labels.shape
    trilinear = sp.coo_matrix(trilinear_weights(P, origin, h, shape))
    point, node, weight = trilinear.row, trilinear.col, trilinear.data
    corner_label = labels.flat[node]
    to_cage = (corner_label != INSIDE) & (weight > 0)
    keep = corner_label == INSIDE
    tau, face, bary = _crossings_or_closest(P[point[to_cage]], node_positions(origin, h, shape, node[to_cage]), V, F)
    # A point on the cage has tau = 0 there: the tiny floor gives that cage point all the weight.
    weight_cage = weight[to_cage] / np.maximum(tau, np.finfo(float).tiny)
    total = np.bincount(point[keep], weight[keep], len(P)) + np.bincount(point[to_cage], weight_cage, len(P))
    column = np.cumsum(labels.ravel() == INSIDE) - 1          # node number -> row of the systems
    n_in = int((labels == INSIDE).sum())
    T = sp.csr_matrix((weight[keep] / total[point[keep]], (point[keep], column[node[keep]])),
                      shape=(len(P), n_in))
    k = int(to_cage.sum())
    to_point = sp.csr_matrix((weight_cage / total[point[to_cage]], (point[to_cage], np.arange(k))),
                             shape=(len(P), k))
    H = (to_point @ _hat_matrix(face, bary, F, len(V))).tocsr()
    return T, H


# Exercise 2.7 (2 points): the second-order stencil, Shortley-Weller
def shortley_weller_system(V, F, origin, h, labels):
    """The discrete Laplace equation at the INSIDE nodes with the cage where it really is.

    :func:`laplace_system` gives an INSIDE node next to the cage the value of a BOUNDARY
    node, whose hat functions are those of a cage point up to ``sqrt(3) h`` away: an
    error of order ``h``. Here the neighbour across the cage is replaced by the cut point
    of :func:`grid_cuts`, at its true distance ``theta h``, carrying the hat functions there
    (Shortley and Weller 1938). Along one axis, with neighbours (or cut points) at distances
    ``a h`` and ``b h``, the equation of :func:`laplace_system` multiplied by ``h^2``,

        ``(u_0 - u_+) / a + (u_0 - u_-) / b``  (summed over the three axes) ``= 0``,

    is exact for linear functions whatever ``a`` and ``b``. Written this way (and not with the
    textbook's factor ``2 / (a + b)``) the coupling between two INSIDE nodes is -1 in both
    rows: ``A`` is symmetric, and a weakly diagonally dominant M-matrix (diagonal
    ``sum 1 / theta >= 6``), so the maximum principle still holds and the solutions stay in
    [0, 1]; the rows of ``A`` and ``B`` have equal sums, so the solutions sum to one.

    Parameters
    ----------
    V : (m, 3) float64, F : (t, 3) int
        The cage.
    origin : (3,) float64, h : float
        The grid of :func:`make_grid`.
    labels : (nx, ny, nz) int8
        The labels of :func:`classify_nodes`.

    Returns
    -------
    A : (n_in, n_in) scipy.sparse.csr_matrix
        Symmetric positive definite: -1 between neighbouring INSIDE nodes, on the diagonal
        the sum over the six directions of ``1 / theta`` (``theta = 1`` towards an INSIDE node).
    B : (n_in, m) scipy.sparse.csr_matrix
        Row ``r``: the sum over the node's cuts of ``(1 / theta)`` times the hat functions at
        the cut point. The harmonic coordinates at the INSIDE nodes solve ``A U = B``.
    inside : (n_in,) int64
        The flat node numbers of the INSIDE nodes (row ``r`` is node ``inside[r]``).

    Hint: start from :func:`laplace_system` (6 on the diagonal, -1 to every INSIDE
    neighbour: those couplings do not change) and correct the diagonal and the right-hand
    side for the cuts; ``scipy.sparse.diags`` and a sparse product put ``1 / theta`` on the
    rows of the cuts.
    """
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 2.7 (shortley_weller_system): the second-order stencil, Shortley-Weller")


def unit_diagonal(A, B):
    """The system ``A U = B`` scaled symmetrically to a unit diagonal: ``A_s Y = B_s`` with
    ``A_s = S A S``, ``B_s = S B``, ``S = diag(1 / sqrt(diag A))``, and ``U = S Y``.

    Next to the cage the Shortley-Weller rows have diagonals up to ``1 / theta`` (thousands
    of times 6), and their right-hand sides as large: a solver stopped at a relative residual
    ``|B_j - A U_j| <= tol |B_j|`` then leaves the other rows far less accurate than ``tol``
    (the partition of unity drifts to 1e-8 at resolution 128 on the ant's cage). Scaled,
    every row counts alike, the matrix stays symmetric positive definite, and the multigrid
    preconditioner needs no more cycles.

    Parameters
    ----------
    A : (n, n) scipy.sparse matrix
        Symmetric with a positive diagonal.
    B : (n, m) scipy.sparse matrix or ndarray

    Returns
    -------
    A_s : (n, n) scipy.sparse.csr_matrix
    B_s : (n, m) scipy.sparse.csr_matrix or ndarray (as B)
    scale : (n,) float64
        The diagonal of ``S``: the solution of the original system is ``scale[:, None] * Y``
        (for an interpolation ``T`` of it, ``(T @ S) @ Y`` spares a copy of Y).
    """
    scale = 1.0 / np.sqrt(A.diagonal())
    S = sp.diags(scale)
    B_s = (S @ B).tocsr() if sp.issparse(B) else scale[:, None] * np.asarray(B)
    return (S @ A @ S).tocsr(), B_s, scale
