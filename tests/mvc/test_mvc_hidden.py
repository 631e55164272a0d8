"""Chapter 1, hidden tests (run at grading, shown after the grades are published):
random cages a student has never seen."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from cagelab.grading.checks import call, check_close

from ..conftest import convex_hull_cage, inside_points, outside_points


@pytest.mark.exercise("1.4", points=1)
@settings(max_examples=15, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), n=st.integers(5, 40))
def test_random_convex_cages(impl, seed, n):
    """Random convex cages: partition of unity and linear reproduction inside and outside
    (1e-10), positivity inside."""
    V, F = convex_hull_cage(seed, n)
    P = np.vstack([inside_points(V, F, 40, seed), outside_points(V, F, 40, seed + 1)])
    W = call(impl.mvc.mean_value_coordinates, P, V, F)
    size = np.linalg.norm(V.max(0) - V.min(0))
    check_close(f"partition of unity (random cage, seed {seed}, {n} points)", W.sum(1), 1.0, 1e-10, points=P)
    check_close(f"linear reproduction (random cage, seed {seed}, {n} points)", W @ V / size, P / size, 1e-10, points=P)
    check_close("positivity inside a convex cage", np.minimum(W[:40].min(1), 0), 0.0, 0.0, points=P[:40])
