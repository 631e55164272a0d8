"""Chapter 2, exercise 2.6: the properties of harmonic coordinates, measured on the course
cages (convex, non-convex, rotated so that the faces do not line up with the grid, the ant's).

Tolerances follow from the grid: the solver's tolerance for the partition of unity and the
discrete Laplace equation, and sqrt(3) h for linear reproduction (a BOUNDARY node is at most
one cell diagonal from the cage point whose value it carries, and the discrete maximum
principle carries that bound inside).
"""
import numpy as np
import pytest

from cagelab import CageError
from cagelab.grading.checks import PropertyFailure, call, check_all, check_close
from cagelab.geometry.inside import winding_number

from ..conftest import inside_points, mean_value_coordinates_fast, outside_points
from .helpers import (SQRT3, TEST_CAGES, distances, each_cage, grid_nodes, hat_functions, hc,
                      on_cage_points, size)

ex = pytest.mark.exercise
PROPERTY_CAGES = ["box", "L", "rotated notched", "ant"]
RESOLUTION = 16


def sample(name, n=150):
    V, F = TEST_CAGES[name]
    return inside_points(V, F, n, seed=31)


def cached(impl, name):
    return hc(impl, name, sample(name), RESOLUTION, key="sample")


@ex("2.6", points=0.5)
def test_values_between_zero_and_one(impl):
    """Maximum principle: 0 <= h_i(p) <= 1 inside every cage (1e-9), at resolution 16."""
    def test(name, V, F):
        W = cached(impl, name)
        check_all("0 <= h_i <= 1", (W >= -1e-9) & (W <= 1 + 1e-9), W.min(axis=1), points=sample(name),
                  hint="the values shown are each row's minimum")
    each_cage(PROPERTY_CAGES, test)


@ex("2.6", points=0.5)
def test_partition_of_unity(impl):
    """sum_i h_i(p) = 1 inside every cage (1e-8, the solver's tolerance), resolution 16."""
    def test(name, V, F):
        W = cached(impl, name)
        check_close("partition of unity", W.sum(axis=1), 1.0, 1e-8, points=sample(name))
    each_cage(PROPERTY_CAGES, test)


@ex("2.6", points=0.5)
def test_linear_reproduction_converges(impl):
    """Both schemes (order=2, the default, and order=1): |sum_i h_i(p) v_i - p| <= sqrt(3) h
    per coordinate at resolutions 8, 16 and 32, and the largest error shrinks with an
    observed order of at least 0.6 (about 1 for order 1, whose boundary nodes copy their
    closest cage point) unless it is already at the solver's tolerance (1e-8 of the cage's
    size, as order 2 gives: its stencil and interpolation are exact for linear functions);
    ant's cage, rotated L."""
    resolutions = np.array([8, 16, 32])
    def test(name, V, F):
        P = sample(name, 100)
        for order in (2, 1):
            errors = []
            for r in resolutions:
                W = hc(impl, name, P, int(r), key="convergence", order=order)
                _, h, _, _ = grid_nodes(impl, V, int(r))
                error = np.abs(W @ V - P)
                check_close(f"order {order}: linear reproduction within sqrt(3) h at resolution {r}",
                            error / h, 0.0, SQRT3, points=P, hint="values in units of h: are the "
                            "boundary values the hat functions of the closest cage point (order 1), "
                            "of the cut points (order 2)?")
                errors.append(error.max())
            if max(errors) <= 1e-8 * size(V):
                continue
            observed = -np.polyfit(np.log(resolutions), np.log(errors), 1)[0]
            check_all(f"order {order}: observed order of linear reproduction >= 0.6 (errors "
                      f"{np.array(errors)})", [observed >= 0.6], [observed])
    each_cage(["ant", "rotated L"], test)


@ex("2.6", points=0.5)
def test_interpolates_the_hat_functions_on_the_cage(impl):
    """On the cage (vertices, edges, faces) the coordinates are the hat functions (1e-12);
    resolution 8."""
    def test(name, V, F):
        X = on_cage_points(V, F)
        W = hc(impl, name, X, 8)
        check_close("h_i = hat function on the cage", W, hat_functions(X, V, F), 1e-12, points=X)
    each_cage(["L", "ant"], test)


@ex("2.6", points=0.5)
def test_discrete_laplacian_vanishes(impl):
    """At the grid's nodes deep inside (the node and its six neighbours inside, off the cage),
    6 h(x) - sum of h at the neighbours = 0 (1e-8): the coordinates solve the discrete Laplace
    equation (rotated notched box and the ant's cage, resolution 12)."""
    def test(name, V, F):
        origin, h, shape, X = grid_nodes(impl, V, 12)
        ok = (winding_number(X, V, F) > 0.5) & (distances(X, V, F)[0] > 1e-9 * size(V))
        ok = ok.reshape(shape)
        centre = ok.copy()
        for axis in range(3):
            for shift in (1, -1):
                centre &= np.roll(ok, shift, axis=axis)
        idx = np.argwhere(centre)[:150]
        steps = np.vstack([np.zeros(3, int), np.eye(3, dtype=int), -np.eye(3, dtype=int)])
        P = (origin + h * (idx[:, None, :] + steps[None])).reshape(-1, 3)
        W = hc(impl, name, P, 12).reshape(len(idx), 7, -1)
        residual = 6 * W[:, 0] - W[:, 1:].sum(axis=1)
        check_close("discrete Laplacian of h_i at interior nodes", residual, 0.0, 1e-8, points=P[::7],
                    hint="is the solver stopped too early?")
    each_cage(["rotated notched", "ant"], test)


@ex("2.6", points=0.5)
def test_more_local_than_mvc(impl):
    """Locality: for every point, the total weight of the cage vertices farther than half the
    cage's size is smaller under HC than under MVC (bar, L and the ant's cage, resolution 16)."""
    def test(name, V, F):
        P = sample(name)
        W = cached(impl, name) if name in PROPERTY_CAGES else hc(impl, name, P, RESOLUTION)
        M = mean_value_coordinates_fast(P, V, F)
        far = np.linalg.norm(P[:, None] - V[None], axis=2) > 0.5 * size(V)
        rows = far.any(axis=1)
        hc_far, mvc_far = (np.abs(W) * far).sum(axis=1)[rows], (np.abs(M) * far).sum(axis=1)[rows]
        check_all("far vertices weigh less under HC than under MVC", hc_far < mvc_far,
                  np.stack([hc_far, mvc_far], axis=1), points=P[rows], hint="values: (HC, MVC)")
    each_cage(["bar", "L", "ant"], test)


@ex("2.6", points=0.5)
def test_points_outside_raise(impl):
    """Harmonic coordinates are defined inside only: points outside raise CageError, whose
    message says "outside" (inside points, computed first, must work)."""
    def test(name, V, F):
        P_in = inside_points(V, F, 5, seed=41)
        hc(impl, name, P_in, 8)
        for k, p in enumerate(outside_points(V, F, 3, seed=42, gap=0.02)):
            P = np.vstack([P_in, p])
            try:
                call(impl.harmonic.harmonic_coordinates, P, V, F, resolution=8)
            except CageError as error:
                if "outside" not in str(error):
                    raise PropertyFailure(f"the error for a point outside does not say 'outside': {error}")
                continue
            raise PropertyFailure(f"no CageError for the point {p.tolist()} outside the cage")
    each_cage(["L", "ant"], test)
