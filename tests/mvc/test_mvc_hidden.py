"""Chapter 1, hidden tests (run at grading, shown after the grades are published):
random cages a student has never seen."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from scipy.spatial import ConvexHull

from cagelab.autograder.checks import call, check_close
from cagelab.validate import signed_volume

from ..conftest import inside_points, outside_points


def random_convex_cage(seed, n):
    """The convex hull of n random points, faces turned outward."""
    X = np.random.default_rng(seed).normal(size=(n, 3))
    hull = ConvexHull(X)
    used = np.unique(hull.simplices)
    remap = -np.ones(n, dtype=np.int64)
    remap[used] = np.arange(len(used))
    V, F = X[used], remap[hull.simplices]
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    outward = np.einsum("ij,ij->i", np.cross(B - A, C - A), A - V.mean(0)) > 0
    F[~outward] = F[~outward][:, ::-1]
    assert signed_volume(V, F) > 0
    return V, F


@pytest.mark.exercise("1.4", points=1)
@settings(max_examples=15, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), n=st.integers(5, 40))
def test_random_convex_cages(impl, seed, n):
    """Random convex cages: partition of unity and linear reproduction inside and outside
    (1e-10), positivity inside."""
    V, F = random_convex_cage(seed, n)
    P = np.vstack([inside_points(V, F, 40, seed), outside_points(V, F, 40, seed + 1)])
    W = call(impl.mvc.mean_value_coordinates, P, V, F)
    size = np.linalg.norm(V.max(0) - V.min(0))
    check_close(f"partition of unity (random cage, seed {seed}, {n} points)", W.sum(1), 1.0, 1e-10, points=P)
    check_close(f"linear reproduction (random cage, seed {seed}, {n} points)", W @ V / size, P / size, 1e-10, points=P)
    check_close("positivity inside a convex cage", np.minimum(W[:40].min(1), 0), 0.0, 0.0, points=P[:40])
