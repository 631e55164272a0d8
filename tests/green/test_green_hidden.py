"""Chapter 4, hidden tests (run at grading, shown after the grades are published):
random cages a student has never seen."""
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from cagelab.grading.checks import call, check_all, check_close
from cagelab.geometry.validate import CageError, as_cage

from ..conftest import convex_hull_cage, face_normals, inside_points


@pytest.mark.exercise("4.4", points=1)
@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(seed=st.integers(0, 10**6), n=st.integers(5, 40), scale=st.sampled_from([1e-2, 1.0, 50.0]))
def test_random_convex_cages(impl, seed, n, scale):
    """Random convex cages (possibly thin) at three scales: partition of unity and linear
    reproduction with the normals inside (1e-10), psi > 0."""
    try:
        V, F = as_cage(*convex_hull_cage(seed, n, stretch=True), require_outward=True)
    except CageError:
        assume(False)
    V = V * scale
    try:
        P = inside_points(V, F, 40, seed)
    except RuntimeError:        # a hull too thin for points 1e-3 of its size from every plane
        assume(False)
    phi, psi = call(impl.green.green_coordinates, P, V, F)
    size = np.linalg.norm(V.max(0) - V.min(0))
    check_close(f"partition of unity (random cage, seed {seed}, {n} points, scale {scale:g})", phi.sum(1), 1.0,
                1e-10, points=P)
    check_close(f"linear reproduction (random cage, seed {seed}, {n} points, scale {scale:g})",
                (phi @ V + psi @ face_normals(V, F)) / size, P / size, 1e-10, points=P)
    check_all("psi > 0 inside", psi > 0, psi.min(1), points=P)
