"""Chapter 3, hidden tests (run at grading, shown after the grades are published):
random cages a student has never seen."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from cagelab import icosphere_cage
from cagelab.autograder.checks import call, check_all, check_close
from cagelab.fast_mvc import mean_value_coordinates_fast

from ..conftest import convex_hull_cage, inside_points
from . import brute_force


def star_cage(seed):
    """An icosphere (80 triangles) whose vertices are pushed to random radii in [0.5, 1.5]:
    star-shaped around the origin, non-convex."""
    V, F = icosphere_cage(1)
    return V * np.random.default_rng(seed).uniform(0.5, 1.5, size=(len(V), 1)), F


@pytest.mark.exercise("3.5", points=0.5)
@settings(max_examples=8, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), n=st.integers(5, 40))
def test_random_convex_cages(impl, seed, n):
    """Random convex cages: PMVC = MVC within 0.3 / r^2 (r = 8), partition of unity (1e-13),
    linear reproduction (1e-12), non-negativity."""
    V, F = convex_hull_cage(seed, n)
    # convex combinations of the corners, drawn halfway towards the centroid: well inside
    rng = np.random.default_rng(seed)
    centre = V.mean(0)
    P = centre + 0.5 * (rng.dirichlet(np.ones(len(V)), 10) @ V - centre)
    W = call(impl.pmvc.positive_mean_value_coordinates, P, V, F, resolution=8)
    size = np.linalg.norm(V.max(0) - V.min(0))
    check_close(f"PMVC = MVC on a random convex cage (seed {seed}, {n} points)", W,
                mean_value_coordinates_fast(P, V, F), 0.3 / 64, points=P)
    check_close("partition of unity (random convex cage)", W.sum(1), 1.0, 1e-13, points=P)
    check_close("linear reproduction (random convex cage)", W @ V / size, P / size, 1e-12, points=P)
    check_all("non-negativity (random convex cage)", W >= 0, W.min(1), points=P)


@pytest.mark.exercise("3.5", points=0.5)
@settings(max_examples=6, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6))
def test_random_star_shaped_cages(impl, seed):
    """Random non-convex (star-shaped) cages: equal to the brute force at resolution 5
    (1e-12), non-negative, partition of unity (1e-13), linear reproduction (1e-12)."""
    V, F = star_cage(seed)
    P = inside_points(V, F, 4, seed)
    W = call(impl.pmvc.positive_mean_value_coordinates, P, V, F, resolution=5)
    check_close(f"PMVC = brute force on a random star-shaped cage (seed {seed})", W,
                brute_force.pmvc(P, V, F, 5), 1e-12, points=P)
    check_all("non-negativity (random star-shaped cage)", W >= 0, W.min(1), points=P)
    check_close("partition of unity (random star-shaped cage)", W.sum(1), 1.0, 1e-13, points=P)
    check_close("linear reproduction (random star-shaped cage)", W @ V, P, 1e-12, points=P)
