"""Chapter 2, exercises 2.3, 2.4 and 2.5: the two solvers of the grid's Laplace equation and
trilinear interpolation.

The systems are built by the test from its own labels (winding numbers) and its own
boundary values (libigl's closest points), with the given ``laplace_system``, so that each
exercise is graded on its own.
"""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cagelab.grading.checks import call, check_all, check_close, check_shape

from .helpers import TEST_CAGES, grid_nodes, hat_functions, reference_labels

ex = pytest.mark.exercise
_SYSTEMS = {}


def system(impl, name, resolution):
    """(A, B, labels, U exact by sparse LU) for the named cage: B = C G, G the hat functions."""
    key = (id(impl), name, resolution)
    if key not in _SYSTEMS:
        V, F = TEST_CAGES[name]
        origin, h, shape, X = grid_nodes(impl, V, resolution)
        labels, _, _ = reference_labels(V, F, X, h, shape)
        A, C, inside, boundary = impl.harmonic.laplace_system(labels)
        B = C @ hat_functions(X[boundary], V, F)
        U = spla.splu(sp.csc_matrix(A)).solve(B)
        _SYSTEMS[key] = (A, B, labels, U)
    return _SYSTEMS[key]


def averaging(impl, A, B, **options):
    U = call(impl.harmonic.iterative_averaging, A, B, **options)
    check_shape(f"iterative_averaging(A {A.shape}, B {B.shape})", U, B.shape)
    return U


def multigrid(impl, A, B, labels, **options):
    U = call(impl.harmonic.multigrid_solve, A, B, labels, **options)
    check_shape(f"multigrid_solve(A {A.shape}, B {B.shape}, labels)", U, B.shape)
    return U


# ------------------------------------------------ Exercise 2.3: iterative averaging

@ex("2.3", points=1)
def test_averaging_steps_are_jacobi_steps(impl):
    """Starting from U = 0, k steps of iterative averaging are k Jacobi steps
    U <- U + D^-1 (B - A U): k = 1, 2, 7 with tol = 0 (1e-13)."""
    A, B, labels, _ = system(impl, "rotated L", 8)
    inv_diag = 1.0 / A.diagonal()[:, None]
    U = np.zeros_like(B)
    for k in range(1, 8):
        U = U + inv_diag * (B - A @ U)
        if k in (1, 2, 7):
            got = averaging(impl, A, B, tol=0.0, max_iterations=k)
            check_close(f"{k} step(s) of iterative averaging from U = 0", got, U, 1e-13,
                        hint="every node becomes the average of its neighbours' current values")


@ex("2.3", points=1)
def test_averaging_converges_to_the_solution(impl):
    """With tol = 1e-10 the last change is small, the residual max |D^-1 (B - A U)| <= 1e-10,
    and U is the exact solution within 1e-7 (ant's cage and rotated L, resolution 10)."""
    for name in ["ant", "rotated L"]:
        A, B, labels, exact = system(impl, name, 10)
        U = averaging(impl, A, B, tol=1e-10)
        residual = (B - A @ U) / A.diagonal()[:, None]
        check_close(f"[{name} cage] residual of the converged averaging", residual, 0.0, 1e-10,
                    hint="iterate until the change of a step is at most tol")
        check_close(f"[{name} cage] converged averaging = direct solution", U, exact, 1e-7)


@ex("2.3", points=1)
def test_averaging_keeps_the_maximum_principle(impl):
    """Every iterate lies in [0, 1] (averages of values in [0, 1]), and the converged rows sum
    to one (1e-7): after 5, 50 and all steps, rotated notched box, resolution 10."""
    A, B, labels, _ = system(impl, "rotated notched", 10)
    for k in (5, 50, 100_000):
        U = averaging(impl, A, B, tol=1e-10, max_iterations=k)
        check_all(f"iterate {k} within [0, 1]", (U >= -1e-14) & (U <= 1 + 1e-14), U.min(axis=1))
    check_close("partition of unity of the converged solution", U.sum(axis=1), 1.0, 1e-7)


# ---------------------------------------------------- Exercise 2.4: the fast solver

@ex("2.4", points=1)
def test_multigrid_reaches_the_tolerance(impl):
    """|B_j - A U_j| <= tol |B_j| for every column j, tol = 1e-10 (ant's cage, resolution 24,
    102 columns) and tol = 1e-6 (rotated L, resolution 16)."""
    for name, resolution, tol in [("ant", 24, 1e-10), ("rotated L", 16, 1e-6)]:
        A, B, labels, _ = system(impl, name, resolution)
        U = multigrid(impl, A, B, labels, tol=tol)
        ratio = np.linalg.norm(B - A @ U, axis=0) / np.linalg.norm(B, axis=0)
        check_all(f"[{name} cage] relative residual of every column <= {tol:g}", ratio <= tol,
                  ratio, hint="iterate until every column's residual is small, not only the first")


@ex("2.4", points=1)
def test_multigrid_agrees_with_a_direct_solve(impl):
    """The fast solver's U equals a sparse LU solution within 1e-8 (ant's cage and rotated
    notched box, resolution 12)."""
    for name in ["ant", "rotated notched"]:
        A, B, labels, exact = system(impl, name, 12)
        U = multigrid(impl, A, B, labels)
        check_close(f"[{name} cage] fast solution = direct solution", U, exact, 1e-8)


@ex("2.4", points=0.5)
def test_multigrid_partition_of_unity_and_bounds(impl):
    """Rows of U sum to one (1e-8) and lie in [0, 1] (1e-9): the discrete maximum principle,
    L cage at resolution 20 and the box at 16."""
    for name, resolution in [("L", 20), ("box", 16)]:
        A, B, labels, _ = system(impl, name, resolution)
        U = multigrid(impl, A, B, labels)
        check_close(f"[{name} cage] partition of unity", U.sum(axis=1), 1.0, 1e-8)
        check_all(f"[{name} cage] values within [0, 1]", (U >= -1e-9) & (U <= 1 + 1e-9), U.min(axis=1))


# --------------------------------------------- Exercise 2.5: trilinear interpolation

def trilinear(impl, P, origin, h, shape):
    T = call(impl.harmonic.trilinear_weights, P, origin, h, shape)
    T = sp.csr_matrix(T)
    check_shape(f"trilinear_weights(P {P.shape}, ...)", T.toarray(), (len(P), int(np.prod(shape))))
    return T


FUNCTIONS = {"1": lambda X: np.ones(len(X)), "x": lambda X: X[:, 0], "y - 2z": lambda X: X[:, 1] - 2 * X[:, 2],
             "xy": lambda X: X[:, 0] * X[:, 1], "xyz + yz": lambda X: X[:, 0] * X[:, 1] * X[:, 2] + X[:, 1] * X[:, 2]}


@ex("2.5", points=1)
def test_trilinear_reproduces_trilinear_functions(impl):
    """Interpolating 1, x, y - 2z, xy and xyz + yz from the nodes gives them back exactly
    (1e-12) at random points; weights non-negative, at most 8 per row."""
    V, _ = TEST_CAGES["ant"]
    origin, h, shape, X = grid_nodes(impl, V, 10)
    rng = np.random.default_rng(8)
    P = origin + rng.uniform(0, 1, size=(500, 3)) * h * (np.array(shape) - 1)
    T = trilinear(impl, P, origin, h, shape)
    scale = np.abs(X).max()
    for name, f in FUNCTIONS.items():
        check_close(f"trilinear interpolation of {name}", T @ f(X / scale), f(P / scale), 1e-12, points=P,
                    hint="weights (1 - s or s)(1 - t or t)(1 - u or u) on the cell's 8 corners")
    check_all("weights >= 0", T.toarray() >= 0, T.toarray().min(axis=1), points=P)
    check_all("at most 8 weights per row", np.diff(T.indptr) <= 8, np.diff(T.indptr), points=P)


@ex("2.5", points=1)
def test_trilinear_on_nodes_faces_and_border(impl):
    """On a node the weight is 1 there; on cell faces and on the grid's last node planes the
    interpolation still reproduces x + 2y - z and xyz (1e-12)."""
    V, _ = TEST_CAGES["L"]
    origin, h, shape, X = grid_nodes(impl, V, 8)
    rng = np.random.default_rng(9)
    nodes = rng.choice(len(X), 50, replace=False)
    T = trilinear(impl, X[nodes], origin, h, shape)
    expected = np.zeros((50, len(X)))
    expected[np.arange(50), nodes] = 1.0
    check_close("weight 1 on the node itself", T.toarray(), expected, 1e-12, points=X[nodes])
    top = origin + h * (np.array(shape) - 1)
    P = origin + rng.uniform(0, 1, size=(60, 3)) * (top - origin)
    P[:20, 0] = top[0]                                   # on the last node plane along x
    P[20:40, 1] = origin[1] + h * rng.integers(0, shape[1], 20)   # on cell faces
    P[40:, 2] = top[2]
    T = trilinear(impl, P, origin, h, shape)
    for name, f in {"x + 2y - z": lambda Y: Y[:, 0] + 2 * Y[:, 1] - Y[:, 2],
                    "xyz": lambda Y: Y[:, 0] * Y[:, 1] * Y[:, 2]}.items():
        check_close(f"interpolation of {name} on faces and the border", T @ f(X), f(P), 1e-12 * np.abs(f(X)).max(),
                    points=P)
