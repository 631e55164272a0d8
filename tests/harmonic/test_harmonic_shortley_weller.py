"""Chapter 2, exercise 2.7: the Shortley-Weller system, second order near the cage.

The system is built from the test's own labels (winding numbers); the test finds the cut
points itself (every grid edge from an INSIDE to a BOUNDARY node against every triangle).
"""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cagelab.grading.checks import PropertyFailure, call, check_all, check_close, check_shape

from .helpers import INSIDE, TEST_CAGES, cut_edges, each_cage, grid_nodes, reference_labels, size

ex = pytest.mark.exercise
_SYSTEMS = {}


def system(impl, name, resolution):
    """(A, B as dense arrays' sparse originals, labels, X, h) for the named cage."""
    key = (id(impl), name, resolution)
    if key not in _SYSTEMS:
        V, F = TEST_CAGES[name]
        origin, h, shape, X = grid_nodes(impl, V, resolution)
        labels, _, _ = reference_labels(V, F, X, h, shape)
        out = call(impl.harmonic.shortley_weller_system, V, F, origin, h, labels)
        if not (isinstance(out, tuple) and len(out) == 3):
            raise PropertyFailure("shortley_weller_system must return (A, B, inside)")
        A, B, inside = sp.csr_matrix(out[0]), sp.csr_matrix(out[1]), np.asarray(out[2])
        n = int((labels == INSIDE).sum())
        check_shape("shortley_weller_system(...): A", A.toarray(), (n, n))
        check_shape("shortley_weller_system(...): B", B.toarray(), (n, len(V)))
        check_close("shortley_weller_system(...): inside = the INSIDE nodes in C order", inside,
                    np.flatnonzero(labels == INSIDE), 0)
        _SYSTEMS[key] = (A, B, labels, X, origin, h)
    return _SYSTEMS[key]


@ex("2.7", points=0.5)
def test_shortley_weller_matrix(impl):
    """A is symmetric, -1 between neighbouring INSIDE nodes, and its diagonal is the sum over
    the six directions of 1 / theta, theta the distance (in cells) to the neighbour or to the
    cut point where the grid edge meets the cage (relative 1e-9); rotated L and the ant's
    cage, resolution 10."""
    def test(name, V, F):
        A, B, labels, X, origin, h = system(impl, name, 10)
        check_close("A symmetric", (A - A.T).toarray(), 0.0, 1e-12 * abs(A).max(),
                    hint="write every axis as (u0 - u+)/a + (u0 - u-)/b: no 2 / (a + b) factor")
        off = A - sp.diags(A.diagonal())
        row, theta, _ = cut_edges(V, F, labels, origin, h)
        inside_neighbours = -np.asarray(off.sum(axis=1)).ravel()
        expected = inside_neighbours + np.bincount(row, 1.0 / theta, A.shape[0])
        check_all("off-diagonal entries are 0 or -1", np.isin(off.data, [0.0, -1.0]), off.data)
        inside = np.flatnonzero(labels == INSIDE)
        check_close("diagonal = sum over the 6 directions of 1 / theta", A.diagonal() / expected, 1.0, 1e-9,
                    points=X[inside], hint="a cut at theta cells replaces the 1 of a missing neighbour by 1 / theta")
    each_cage(["rotated L", "ant"], test)


@ex("2.7", points=0.5)
def test_shortley_weller_right_hand_side(impl):
    """Row r of B is the sum over the node's cuts of (1 / theta) times the hat functions at
    the cut point (1e-9 of the row's largest entry); rotated notched box and the ant's cage,
    resolution 10."""
    def test(name, V, F):
        A, B, labels, X, origin, h = system(impl, name, 10)
        row, theta, H = cut_edges(V, F, labels, origin, h)
        expected = sp.csr_matrix((1.0 / theta, (row, np.arange(len(row)))), shape=(A.shape[0], len(row))) @ H
        scale = np.maximum(np.abs(expected).max(axis=1), 1.0)[:, None]
        inside = np.flatnonzero(labels == INSIDE)
        check_close("B = sum over the cuts of hat functions at the cut / theta", B.toarray() / scale,
                    expected / scale, 1e-9, points=X[inside],
                    hint="the hat functions of the point where the grid edge crosses the cage, "
                         "not of a cage vertex or of the closest point")
    each_cage(["rotated notched", "ant"], test)


@ex("2.7", points=0.5)
def test_shortley_weller_exact_for_linear_functions(impl):
    """The stencil is exact for linear functions: A f(nodes) = B f(cage vertices) for
    f = 1, x, y, z and a random linear function (1e-9 of the cage's size times the row's
    diagonal); rotated L, rotated notched box and the ant's cage, resolution 12."""
    def test(name, V, F):
        A, B, labels, X, origin, h = system(impl, name, 12)
        inside = np.flatnonzero(labels == INSIDE)
        a = np.random.default_rng(5).normal(size=3)
        for what, f in {"1": lambda Y: np.ones(len(Y)), "x": lambda Y: Y[:, 0], "y": lambda Y: Y[:, 1],
                        "z": lambda Y: Y[:, 2], "a.x + 1": lambda Y: Y @ a + 1}.items():
            residual = (A @ f(X[inside]) - B @ f(V)) / A.diagonal()
            check_close(f"A f(nodes) = B f(cage vertices) for f = {what}", residual / size(V), 0.0, 1e-9,
                        points=X[inside], hint="the true distance theta h to the cut, and the hat "
                        "functions at the cut point")
    each_cage(["rotated L", "rotated notched", "ant"], test)


@ex("2.7", points=0.5)
def test_shortley_weller_maximum_principle(impl):
    """The system's solution (a sparse LU) lies in [0, 1] (1e-9), its rows sum to one (1e-9)
    and it reproduces the nodes' positions (1e-9 of the size); rotated notched box and the
    ant's cage, resolution 10."""
    def test(name, V, F):
        A, B, labels, X, origin, h = system(impl, name, 10)
        U = spla.splu(sp.csc_matrix(A)).solve(B.toarray())
        inside = np.flatnonzero(labels == INSIDE)
        check_all("0 <= U <= 1", (U >= -1e-9) & (U <= 1 + 1e-9), U.min(axis=1), points=X[inside],
                  hint="an M-matrix (positive diagonal, non-positive couplings, diagonally "
                       "dominant) and a non-negative B keep the maximum principle")
        check_close("partition of unity", U.sum(axis=1), 1.0, 1e-9, points=X[inside])
        check_close("linear reproduction at the nodes", (U @ V - X[inside]) / size(V), 0.0, 1e-9,
                    points=X[inside])
    each_cage(["rotated notched", "ant"], test)
