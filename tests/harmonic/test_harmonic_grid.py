"""Chapter 2, exercises 2.1 and 2.2: the grid's labels and the closest points of the cage.

Each test states the property and its tolerance. The test computes its own view of the
grid the slow way (winding number and libigl's distance at every node).
"""
import numpy as np
import pytest

from cagelab.grading.checks import PropertyFailure, call, check_all, check_close, check_shape

from ..conftest import inside_points, outside_points
from .helpers import (BOUNDARY, INSIDE, OUTSIDE, SQRT3, distances, each_cage, grid_nodes,
                      hat_functions, on_cage_points, reference_labels, size)

ex = pytest.mark.exercise
GRID_CAGES = ["box", "L", "rotated notched", "ant"]


def labels_of(impl, V, F, resolution):
    """(labels, the test's labels, winding numbers, distances, h, node positions)."""
    origin, h, shape, X = grid_nodes(impl, V, resolution)
    labels = call(impl.harmonic.classify_nodes, V, F, origin, h, shape)
    check_shape(f"classify_nodes(...) on a grid of shape {shape}", labels, shape)
    expected, w, d = reference_labels(V, F, X, h, shape)
    return np.asarray(labels), expected, w, d, h, X


# --------------------------------------------------- Exercise 2.1: classifying the nodes

@ex("2.1", points=0.75)
def test_inside_nodes_have_winding_number_one(impl):
    """A node is INSIDE exactly when its winding number is 1 (> 0.5) and it is not on the
    cage; box, L, rotated notched box and the ant's cage at resolution 12."""
    def test(name, V, F):
        labels, expected, w, d, h, X = labels_of(impl, V, F, 12)
        got, want = (labels == INSIDE).ravel(), (expected == INSIDE).ravel()
        check_all("INSIDE <=> winding number 1 and off the cage", got == want, w.ravel(), points=X,
                  hint="label by the generalised winding number: 1 inside, 0 outside (are "
                       "inside and outside swapped?)")
    each_cage(GRID_CAGES, test)


@ex("2.1", points=0.75)
def test_boundary_nodes_are_outside_and_near(impl):
    """BOUNDARY nodes are outside the cage or on it, within sqrt(3) h of it; every such node
    is BOUNDARY, not OUTSIDE (distances relative 1e-9; nodes within 1e-6 h of the limit are
    not judged)."""
    def test(name, V, F):
        labels, expected, w, d, h, X = labels_of(impl, V, F, 12)
        labels, d = labels.ravel(), d.ravel()
        sharp = np.abs(d - SQRT3 * h) > 1e-6 * h
        got, want = labels == BOUNDARY, expected.ravel() == BOUNDARY
        check_all("BOUNDARY <=> outside or on the cage, within sqrt(3) h of it",
                  (got == want) | ~sharp, d / h, points=X,
                  hint="the values shown are the node's distance to the cage in cells")
        check_all("labels are 0 (OUTSIDE), 1 (INSIDE) or 2 (BOUNDARY)",
                  np.isin(labels, [OUTSIDE, INSIDE, BOUNDARY]), labels, points=X)
    each_cage(GRID_CAGES, test)


def _cells_with(labels, kind):
    """(nx-1, ny-1, nz-1) bool: cells with at least one corner of the given kind."""
    k = labels == kind
    return np.any([k[a:k.shape[0] - 1 + a, b:k.shape[1] - 1 + b, c:k.shape[2] - 1 + c]
                   for a in (0, 1) for b in (0, 1) for c in (0, 1)], axis=0)


@ex("2.1", points=0.75)
def test_no_cell_touches_inside_and_outside(impl):
    """No cell has both an INSIDE and an OUTSIDE corner (so the six neighbours of an INSIDE
    node have values), and the nodes on the grid's border are OUTSIDE; resolutions 8 and 16."""
    def test(name, V, F):
        for resolution in (8, 16):
            origin, h, shape, X = grid_nodes(impl, V, resolution)
            labels = np.asarray(call(impl.harmonic.classify_nodes, V, F, origin, h, shape))
            check_shape("classify_nodes(...)", labels, shape)
            mixed = _cells_with(labels, INSIDE) & _cells_with(labels, OUTSIDE)
            lowest = origin + h * np.argwhere(mixed)
            check_all(f"no cell with an INSIDE and an OUTSIDE corner (resolution {resolution})",
                      [not mixed.any()], [int(mixed.sum())], points=lowest[:1] if len(lowest) else None,
                      hint="a cell the cage passes through needs all its outside corners BOUNDARY")
            border = np.ones(shape, dtype=bool)
            border[1:-1, 1:-1, 1:-1] = False
            check_all("nodes on the grid's border are OUTSIDE", labels[border] == OUTSIDE,
                      labels[border], points=X[border.ravel()])
    each_cage(GRID_CAGES, test)


@ex("2.1", points=0.75)
def test_cells_of_inside_points_have_values(impl):
    """Every cell holding a point inside the cage has its eight corners INSIDE or BOUNDARY,
    also where the ant's legs are thinner than a cell (resolution 6 to 16)."""
    def test(name, V, F):
        P = inside_points(V, F, 400, seed=21)
        for resolution in (6, 10, 16):
            origin, h, shape, _ = grid_nodes(impl, V, resolution)
            labels = np.asarray(call(impl.harmonic.classify_nodes, V, F, origin, h, shape))
            check_shape("classify_nodes(...)", labels, shape)
            cell = np.floor((P - origin) / h).astype(int)
            corners = np.stack([labels[tuple((cell + c).T)] for c in np.ndindex(2, 2, 2)], axis=1)
            check_all(f"the corners of the cells of inside points have values (resolution {resolution})",
                      corners != OUTSIDE, corners, points=P)
    each_cage(["ant", "rotated L"], test)


# ------------------------------------------------ Exercise 2.2: the closest cage points

def closest(impl, X, V, F):
    out = call(impl.harmonic.closest_points, X, V, F)
    if not (isinstance(out, tuple) and len(out) == 3):
        raise PropertyFailure("closest_points must return (face, bary, distance)")
    face, bary, dist = out
    check_shape("closest_points(X): face", np.asarray(face), (len(X),))
    check_shape("closest_points(X): bary", np.asarray(bary), (len(X), 3))
    check_shape("closest_points(X): distance", np.asarray(dist), (len(X),))
    face = np.asarray(face)
    if not np.issubdtype(face.dtype, np.integer) or face.min() < 0 or face.max() >= len(F):
        raise PropertyFailure("closest_points(X): face must hold triangle indices 0..t-1")
    return face, np.asarray(bary, float), np.asarray(dist, float)


def check_closest(X, face, bary, dist, V, F, where):
    d, Y = distances(X, V, F)
    s = size(V)
    check_close(f"distance to the cage {where}", dist / s, d / s, 1e-12, points=X)
    check_all(f"barycentric coordinates >= 0 {where}", bary >= -1e-14, bary, points=X)
    check_close(f"barycentric coordinates sum to one {where}", bary.sum(axis=1), 1.0, 1e-13, points=X)
    found = np.einsum("nk,nkx->nx", bary, V[F[face]])
    check_close(f"|X - closest point| = distance {where}", np.linalg.norm(X - found, axis=1) / s,
                d / s, 1e-12, points=X, hint="the closest point may lie inside a face or on an "
                "edge, not only at a vertex")


@ex("2.2", points=1)
def test_closest_points_on_the_cage(impl):
    """Points on the cage (vertices, edges, faces) are their own closest points: distance 0
    and barycentric coordinates that give the point back (1e-12 of the size)."""
    def test(name, V, F):
        X = on_cage_points(V, F)
        face, bary, dist = closest(impl, X, V, F)
        check_closest(X, face, bary, dist, V, F, "on the cage")
    each_cage(["box", "L", "ant"], test)


@ex("2.2", points=1)
def test_closest_points_off_the_cage(impl):
    """Points inside and outside, near and far: the distance and the closest point agree with
    libigl's (1e-12 of the size); the closest point lies on a face, an edge or a vertex."""
    def test(name, V, F):
        X = np.vstack([inside_points(V, F, 150, seed=4), outside_points(V, F, 150, seed=5)])
        face, bary, dist = closest(impl, X, V, F)
        check_closest(X, face, bary, dist, V, F, "off the cage")
    each_cage(["box", "rotated notched", "ant"], test)


@ex("2.2", points=1)
def test_boundary_values_are_the_hat_functions(impl):
    """boundary_values (given, built on closest_points): the hat functions of the closest
    point, at most three non-zero entries per row on one face's corners (1e-12)."""
    def test(name, V, F):
        X = np.vstack([outside_points(V, F, 200, seed=6, gap=1e-3), on_cage_points(V, F, seed=7)])
        G = call(impl.harmonic.boundary_values, X, V, F)
        G = G.toarray() if hasattr(G, "toarray") else np.asarray(G)
        check_shape("boundary_values(X, V, F)", G, (len(X), len(V)))
        check_close("hat functions of the closest cage point", G, hat_functions(X, V, F), 1e-12,
                    points=X, hint="not the nearest cage vertex: the closest point of the cage")
    each_cage(["L", "rotated notched", "ant"], test)
