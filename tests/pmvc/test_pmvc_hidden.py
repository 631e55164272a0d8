"""Chapter 3, hidden tests (run at grading, shown after the grades are published): the
comparison with an independent brute force, and random cages a student has never seen."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from cagelab import icosphere_cage
from cagelab.grading.checks import PropertyFailure, call, check_all, check_close
from cagelab.fast.mvc import mean_value_coordinates_fast

from ..conftest import CAGES, convex_hull_cage, inside_points
from . import brute_force_hidden as brute_force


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


@pytest.mark.exercise("3.5", points=1)
def test_agrees_with_brute_force(impl):
    """At the same resolution (6) the coordinates equal those of an independent brute-force
    computation (its own rays, intersections and sums) to 1e-12, inside the non-convex
    cages, and at the box's centre, where rays run exactly through edges."""
    def test(name, V, F):
        P = inside_points(V, F, 3, seed=56)
        if name == "L":
            P = np.vstack([P, [[0.5, 0.5, 0.5], [1.5, 0.5, 0.5]]])
        W = call(impl.pmvc.positive_mean_value_coordinates, P, V, F, resolution=6)
        check_close("PMVC = brute force at resolution 6", W, brute_force.pmvc(P, V, F, 6), 1e-12, points=P,
                    hint="first hit only, A / distance times the hit's barycentric coordinates")
    for name in ["L", "notched", "ant"]:
        V, F = CAGES[name]
        try:
            test(name, V, F)
        except PropertyFailure as e:
            raise PropertyFailure(f"[{name} cage] {e}") from None
    V, F = CAGES["box"]
    P = np.array([[0.0, 0.0, 0.0]])
    W = call(impl.pmvc.positive_mean_value_coordinates, P, V, F, resolution=6)
    check_close("[box cage] PMVC = brute force at the centre (rays through edges)", W,
                brute_force.pmvc(P, V, F, 6), 1e-12, points=P)
