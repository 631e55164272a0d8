"""The chapter 2 reference beyond what students are graded on: its errors on bad input, the
two solvers against each other and against a direct solve, the given laplace_system, the
grid's convention, and the second-order scheme (its convergence order against the first
order's, exact linear reproduction, the given cut_cell_weights). (Run on solutions/ only.)"""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cagelab import CageError, box_cage, l_cage

from ..conftest import BAD_CAGES, BAD_POINTS, CAGES, inside_points, load_reference


@pytest.fixture(scope="module")
def ref():
    """solutions/harmonic.py, loaded from its file."""
    return load_reference("harmonic")


@pytest.mark.parametrize("problem", list(BAD_CAGES))
def test_bad_cages_are_named(ref, problem):
    edit, message = BAD_CAGES[problem]
    V, F = edit(*box_cage())
    with pytest.raises(CageError, match=message):
        ref.harmonic_coordinates(np.zeros((2, 3)), V, F, resolution=4)


@pytest.mark.parametrize("problem", list(BAD_POINTS))
def test_bad_points_are_named(ref, problem):
    P, message = BAD_POINTS[problem]
    with pytest.raises(CageError, match=message):
        ref.harmonic_coordinates(P, *box_cage(), resolution=4)


def test_inward_cage_is_refused(ref):
    V, F = l_cage()
    with pytest.raises(CageError, match="inward"):
        ref.harmonic_coordinates([[0.5, 0.5, 0.5]], V, F[:, ::-1], resolution=4)


@pytest.mark.parametrize("option, value", [("resolution", 1), ("resolution", 2.5), ("margin", 0),
                                           ("solver", "splu"), ("order", 3)])
def test_bad_options_are_named(ref, option, value):
    with pytest.raises(CageError, match=option):
        ref.harmonic_coordinates([[0.0, 0, 0]], *box_cage(), **{option: value})


def test_outside_error_names_the_first_point(ref):
    P = np.array([[0.0, 0, 0], [0.5, 0.5, 0.5], [3.0, 0, 0], [0, 5.0, 0]])
    with pytest.raises(CageError, match=r"2 of 4 point\(s\) are outside the cage, first point 2"):
        ref.harmonic_coordinates(P, *box_cage(), resolution=4)


def test_grid_convention(ref):
    """resolution cells along the longest side, cubic cells, the margin on every side."""
    V, _ = CAGES["ant"]
    origin, h, shape = ref.make_grid(V, 32, margin=2)
    lo, hi = V.min(0), V.max(0)
    assert h == pytest.approx((hi - lo).max() / 32, rel=1e-15)
    assert np.allclose(origin, lo - 2 * h)
    top = origin + h * (np.array(shape) - 1)
    assert (top - hi >= 2 * h - 1e-9).all() and (top - hi < 3 * h).all()
    assert max(shape) == 32 + 1 + 4


def test_laplace_system_reproduces_linear_functions(ref):
    """A U = C G holds exactly for G, U the node coordinates (the 7-point Laplacian of a
    linear function vanishes); A is symmetric with 6 on the diagonal."""
    V, F = CAGES["notched"]
    origin, h, shape = ref.make_grid(V, 10)
    labels = ref.classify_nodes(V, F, origin, h, shape)
    A, C, inside, boundary = ref.laplace_system(labels)
    X = ref.node_positions(origin, h, shape)
    assert abs(A - A.T).max() == 0 and (A.diagonal() == 6).all()
    assert np.abs(A @ X[inside] - C @ X[boundary]).max() < 1e-12


def test_the_two_solvers_agree(ref):
    """Iterative averaging (tol 1e-12) and the multigrid solver agree within 1e-9 and with
    a sparse LU within 1e-9 (rotated cage, a grid with several multigrid levels)."""
    V, F = CAGES["ant"]
    origin, h, shape = ref.make_grid(V, 20)
    labels = ref.classify_nodes(V, F, origin, h, shape)
    A, C, inside, boundary = ref.laplace_system(labels)
    B = (C @ ref.boundary_values(ref.node_positions(origin, h, shape, boundary), V, F)).toarray()
    exact = spla.splu(sp.csc_matrix(A)).solve(B)
    fast = ref.multigrid_solve(A, B, labels)
    slow = ref.iterative_averaging(A, B, tol=1e-13)
    assert np.abs(fast - exact).max() < 1e-9
    assert np.abs(slow - exact).max() < 1e-9


def test_multigrid_iterations_do_not_grow(ref, monkeypatch):
    """The preconditioned CG needs about as many iterations at resolution 48 as at 24."""
    counts = {}
    V, F = CAGES["ant"]
    for resolution in (24, 48):
        origin, h, shape = ref.make_grid(V, resolution)
        labels = ref.classify_nodes(V, F, origin, h, shape)
        A, C, inside, boundary = ref.laplace_system(labels)
        B = (C @ ref.boundary_values(ref.node_positions(origin, h, shape, boundary), V, F)).toarray()[:, :4]
        calls = []
        original = ref._v_cycle
        # count the top-level cycles (one per CG iteration), not the recursive calls
        monkeypatch.setattr(ref, "_v_cycle", lambda *a, **k: calls.append(len(a) < 4) or original(*a, **k))
        ref.multigrid_solve(A, B, labels)
        monkeypatch.setattr(ref, "_v_cycle", original)
        counts[resolution] = sum(calls)
    assert counts[48] <= counts[24] + 4, counts


def test_averaging_solver_option(ref):
    V, F = CAGES["L"]
    P = inside_points(V, F, 30)
    W_fast = ref.harmonic_coordinates(P, V, F, resolution=8)
    W_slow = ref.harmonic_coordinates(P, V, F, resolution=8, solver="averaging")
    assert np.abs(W_fast - W_slow).max() < 1e-6


def test_points_on_the_cage_near_the_boundary_layer(ref):
    """Points a hair inside the faces stay within a few h of the hat functions (continuity)."""
    V, F = CAGES["ant"]
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    N = np.cross(B - A, C - A)
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    on = (A + B + C) / 3
    s = np.linalg.norm(V.max(0) - V.min(0))
    W_on = ref.harmonic_coordinates(on, V, F, resolution=16)
    W_in = ref.harmonic_coordinates(on - 1e-9 * s * N, V, F, resolution=16)
    _, h, _ = ref.make_grid(V, 16)
    assert np.abs(W_in - W_on).max() < 0.5
    assert np.abs(W_in @ V - W_on @ V).max() < np.sqrt(3) * h


def _rotated(V, seed=4):
    Q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return V @ Q.T


def _observed_order(ref, V, F, P, order):
    """Self-convergence at resolutions 16, 32, 64 (nested grids: no finer reference needed):
    log2 of max |W_16 - W_32| over max |W_32 - W_64|, and the two differences."""
    W = [ref.harmonic_coordinates(P, V, F, resolution=r, order=order) for r in (16, 32, 64)]
    coarse, fine = np.abs(W[0] - W[1]).max(), np.abs(W[1] - W[2]).max()
    return np.log2(coarse / fine), coarse, fine


def test_second_order_convergence_on_a_rotated_box(ref):
    """The coordinates themselves converge at order >= 1.8 with Shortley-Weller (16, 32, 64
    on a turned box; linear reproduction cannot show it, being exact), at order about 1 with
    closest-point boundary values. About 10 s."""
    V, F = box_cage()
    V = _rotated(V)
    P = inside_points(V, F, 200, seed=3)
    second, *d2 = _observed_order(ref, V, F, P, order=2)
    first, *d1 = _observed_order(ref, V, F, P, order=1)
    assert second >= 1.8, (second, d2)
    assert 0.6 <= first <= 1.5, (first, d1)
    assert d2[1] < 0.5 * d1[1], (d2, d1)


def test_shortley_weller_reproduces_linear_functions(ref):
    """With the default order 2, W V = P to the solver's tolerance (1e-8 of the size) on a
    turned L, where order 1 is off by a fraction of h; weights in [0, 1], rows sum to one."""
    V, F = l_cage()
    V = _rotated(V)
    P = inside_points(V, F, 300, seed=5)
    size = np.linalg.norm(V.max(0) - V.min(0))
    W2 = ref.harmonic_coordinates(P, V, F, resolution=16)
    W1 = ref.harmonic_coordinates(P, V, F, resolution=16, order=1)
    assert np.abs(W2 @ V - P).max() < 1e-8 * size
    assert np.abs(W1 @ V - P).max() > 1e-3 * size
    assert W2.min() >= -1e-12 and W2.max() <= 1 + 1e-12
    assert np.abs(W2.sum(1) - 1).max() < 1e-8


def test_cut_cell_weights_are_exact_and_convex(ref):
    """cut_cell_weights: non-negative, rows summing to one, exact for linear functions
    (1e-12), also for points a hair inside the faces, where they give the hat functions."""
    V, F = CAGES["ant"]
    origin, h, shape = ref.make_grid(V, 12)
    labels = ref.classify_nodes(V, F, origin, h, shape)
    X = ref.node_positions(origin, h, shape, np.flatnonzero(labels == ref.INSIDE))
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    N = np.cross(B - A, C - A)
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    size = np.linalg.norm(V.max(0) - V.min(0))
    faces = (A + B + C) / 3
    P = np.vstack([inside_points(V, F, 300, seed=6), faces - 1e-9 * size * N])
    T, H = ref.cut_cell_weights(P, V, F, origin, h, labels)
    T, H = T.toarray(), H.toarray()
    assert T.min() >= 0 and H.min() >= 0
    assert np.abs(T.sum(1) + H.sum(1) - 1).max() < 1e-12
    assert np.abs(T @ X + H @ V - P).max() < 1e-12 * size
    own = H[-len(F):][np.arange(len(F))[:, None], F]             # (t, 3): the face's corners
    assert np.abs(own.sum(axis=1) - 1).max() < 1e-6



def test_unit_diagonal_keeps_the_solution(ref):
    """unit_diagonal: S A S has a unit diagonal and stays symmetric; scale * (its solution)
    is the solution of A U = B (1e-12), for sparse and dense B."""
    V, F = _rotated(l_cage()[0]), l_cage()[1]
    origin, h, shape = ref.make_grid(V, 10)
    labels = ref.classify_nodes(V, F, origin, h, shape)
    A, B, _ = ref.shortley_weller_system(V, F, origin, h, labels)
    exact = spla.splu(sp.csc_matrix(A)).solve(B.toarray())
    for rhs in (B, B.toarray()):
        A_s, B_s, scale = ref.unit_diagonal(A, rhs)
        assert np.abs(A_s.diagonal() - 1).max() < 1e-14 and abs(A_s - A_s.T).max() < 1e-12
        B_s = B_s.toarray() if sp.issparse(B_s) else B_s
        Y = spla.splu(sp.csc_matrix(A_s)).solve(B_s)
        assert np.abs(scale[:, None] * Y - exact).max() < 1e-12
