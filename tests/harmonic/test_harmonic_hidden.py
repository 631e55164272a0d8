"""Chapter 2, hidden tests (run at grading, shown after the grades are published): random
convex cages a student has never seen."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from cagelab.grading.checks import call, check_all, check_close

from ..conftest import convex_hull_cage, inside_points
from .helpers import SQRT3, grid_nodes, hat_functions, reference_labels

SETTINGS = settings(max_examples=6, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@pytest.mark.exercise("2.4", points=0.5)
@SETTINGS
@given(seed=st.integers(0, 10**6), n=st.integers(6, 30), resolution=st.integers(8, 20),
       tol=st.sampled_from([1e-6, 1e-9, 1e-11]))
def test_random_cages_fast_solver(impl, seed, n, resolution, tol):
    """Random convex cages: the fast solver reaches the asked relative residual per column
    and agrees with a direct solve within 1e4 tol."""
    V, F = convex_hull_cage(seed, n, stretch=True)
    origin, h, shape, X = grid_nodes(impl, V, resolution)
    labels, _, _ = reference_labels(V, F, X, h, shape)
    A, C, inside, boundary = impl.harmonic.laplace_system(labels)
    B = C @ hat_functions(X[boundary], V, F)
    U = call(impl.harmonic.multigrid_solve, A, B, labels, tol=tol)
    ratio = np.linalg.norm(B - A @ U, axis=0) / np.linalg.norm(B, axis=0)
    check_all(f"relative residual <= {tol:g} (random cage, seed {seed}, resolution {resolution})",
              ratio <= tol, ratio)
    exact = spla.splu(sp.csc_matrix(A)).solve(B)
    check_close("fast solution = direct solution", U, exact, 1e4 * tol)


@pytest.mark.exercise("2.6", points=0.5)
@SETTINGS
@given(seed=st.integers(0, 10**6), n=st.integers(5, 30), resolution=st.integers(6, 16))
def test_random_cages_properties(impl, seed, n, resolution):
    """Random convex cages: values in [0, 1] (1e-9), partition of unity (1e-8) and linear
    reproduction within sqrt(3) h per coordinate."""
    V, F = convex_hull_cage(seed, n, stretch=True)
    try:
        P = inside_points(V, F, 60, seed)
    except RuntimeError:        # a hull too thin for points 1e-3 of its size from every plane
        assume(False)
    W = call(impl.harmonic.harmonic_coordinates, P, V, F, resolution=resolution)
    _, h, _, _ = grid_nodes(impl, V, resolution)
    where = f"(random cage, seed {seed}, {n} points, resolution {resolution})"
    check_all(f"0 <= h_i <= 1 {where}", (W >= -1e-9) & (W <= 1 + 1e-9), W.min(axis=1), points=P)
    check_close(f"partition of unity {where}", W.sum(axis=1), 1.0, 1e-8, points=P)
    check_close(f"linear reproduction within sqrt(3) h {where}", np.abs(W @ V - P) / h, 0.0, SQRT3, points=P)
