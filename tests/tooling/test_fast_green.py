"""The compiled Green coordinates (cagelab.fast.green) equal the readable reference
(solutions/green.py): 1e-12 at random points inside and outside every course cage, near
faces and vertices; near edges within 1e-12 + 1e-16 size / distance, the condition of the
coordinates there (both are that close to the 40-digit values, see tests/green/); the same
errors; the same result whatever the number of threads."""
import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from cagelab import CageError, as_cage, box_cage, icosphere_cage, l_cage
from cagelab.fast import green as fast_green
from cagelab.fast.green import green_coordinates_fast

from ..conftest import (BAD_CAGES, BAD_POINTS, CAGES, cage_error_of, convex_hull_cage, face_normals,
                        load_reference)

TOL = 1e-12


@pytest.fixture(scope="module")
def ref():
    """solutions/green.py, loaded from its file."""
    return load_reference("green")


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


def unit(X):
    return X / np.linalg.norm(X, axis=-1, keepdims=True)


def assert_equal_to_reference(ref, P, V, F, tol):
    """phi to ``tol`` and psi to ``tol`` times the cage size; ``tol`` may be per point."""
    phi_ref, psi_ref = ref.green_coordinates(P, V, F)
    phi, psi = green_coordinates_fast(P, V, F)
    tol = np.broadcast_to(tol, (len(P),))
    err_phi = np.abs(phi - phi_ref).max(axis=1, initial=0)
    err_psi = np.abs(psi - psi_ref).max(axis=1, initial=0) / size(V)
    bad = (err_phi > tol) | (err_psi > tol)
    assert not bad.any(), (P[bad][:3], err_phi[bad][:3], err_psi[bad][:3])


def test_constants_are_the_reference(ref):
    assert fast_green.ON_CAGE_EPS == ref.ON_CAGE_EPS


@pytest.mark.parametrize("name", list(CAGES))
def test_random_points_inside_and_outside(ref, name):
    V, F = CAGES[name]
    P = V.mean(0) + np.random.default_rng(0).uniform(-1.0, 1.0, size=(400, 3)) * size(V)
    P = P[~ref.on_cage(P, V, F)]
    assert_equal_to_reference(ref, P, V, F, TOL)


@pytest.mark.parametrize("name", list(CAGES))
def test_hard_points(ref, name):
    """Near faces (1e-3 .. 1e-12 of the size, both sides, and in their planes outside
    them), near vertices, near edges (relative to the distance), far away."""
    V, F = CAGES[name]
    s = size(V)
    rng = np.random.default_rng(1)
    N = face_normals(V, F)
    centre = V[F].mean(1)
    P, tol = [], []
    for delta in (1e-3, 1e-6, 1e-9, 1e-12):
        P += [centre + delta * s * N, centre - delta * s * N, V + delta * s * unit(rng.normal(size=V.shape))]
        tol += [TOL] * (2 * len(F) + len(V))
        mid = 0.3 * V[F[:, 0]] + 0.7 * V[F[:, 1]]
        P += [mid + delta * s * unit(rng.normal(size=mid.shape))]
        tol += [TOL + 1e-16 / delta] * len(F)
    A = rng.dirichlet([1, 1, 1], size=len(F))
    A[:, 0] -= 1.5
    P += [np.einsum("tk,tkx->tx", A / A.sum(1, keepdims=True), V[F])]          # in face planes, outside
    tol += [TOL] * len(F)
    P += [V.mean(0) + r * s * unit(rng.normal(size=(20, 3))) for r in (3, 100)]
    tol += [TOL] * 40
    P, tol = np.vstack(P), np.array(tol)
    keep = ~ref.on_cage(P, V, F)
    assert_equal_to_reference(ref, P[keep], V, F, tol[keep])


def convex_cage(seed, n):
    try:
        return as_cage(*convex_hull_cage(seed, n, stretch=True), require_outward=True)
    except CageError:
        return None


@settings(deadline=None, max_examples=30, derandomize=True, suppress_health_check=[HealthCheck.filter_too_much])
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 40),
       points=st.lists(st.tuples(*[st.floats(-3.0, 3.0)] * 3), min_size=1, max_size=20))
def test_random_convex_cages(ref, seed, n, points):
    cage = convex_cage(seed, n)
    assume(cage is not None)
    V, F = cage
    P = np.array(points) * size(V) / 3
    P = P[~ref.on_cage(P, V, F)]
    assert_equal_to_reference(ref, P, V, F, TOL)


@pytest.mark.parametrize("problem", list(BAD_CAGES))
def test_same_error_for_a_bad_cage(ref, problem):
    V, F = BAD_CAGES[problem][0](*box_cage())
    P = np.zeros((2, 3))
    assert cage_error_of(green_coordinates_fast, P, V, F) == cage_error_of(ref.green_coordinates, P, V, F)


@pytest.mark.parametrize("problem", list(BAD_POINTS))
def test_same_error_for_bad_points(ref, problem):
    P = BAD_POINTS[problem][0]
    assert cage_error_of(green_coordinates_fast, P, *box_cage()) == cage_error_of(ref.green_coordinates, P, *box_cage())


def test_same_error_inward_and_on_the_cage(ref):
    V, F = l_cage()
    P = np.array([[0.5, 0.5, 0.5]])
    assert cage_error_of(green_coordinates_fast, P, V, F[:, ::-1]) == cage_error_of(ref.green_coordinates, P, V, F[:, ::-1])
    for on in (V[:2], V[F[:1, :2]].mean(1), V[F[:1]].mean(1)):
        Q = np.vstack([P, on])
        assert cage_error_of(green_coordinates_fast, Q, V, F) == cage_error_of(ref.green_coordinates, Q, V, F)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has a single thread")
def test_one_thread_equals_two_threads_bitwise():
    V, F = icosphere_cage(2)
    P = np.random.default_rng(2).uniform(-0.9, 0.9, size=(301, 3))
    one = green_coordinates_fast(P, V, F, threads=1)
    two = green_coordinates_fast(P, V, F, threads=2)
    assert all(np.array_equal(a, b) for a, b in zip(one, two))
    assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS


@pytest.mark.parametrize("threads", [0, -1, 10**6])
def test_threads_out_of_range(threads):
    with pytest.raises(ValueError, match="threads"):
        green_coordinates_fast(np.zeros((1, 3)), *box_cage(), threads=threads)


def test_shapes_and_input_types(ref):
    V, F = box_cage()
    phi, psi = green_coordinates_fast(np.zeros((0, 3)), V, F)
    assert phi.shape == (0, len(V)) and psi.shape == (0, len(F))
    P = [[0, 0, 0], [1, 2, 3]]                                   # a list of integers
    phi, psi = green_coordinates_fast(P, V.tolist(), F.astype(np.int32))
    assert phi.dtype == np.float64 and phi.shape == (2, len(V)) and psi.shape == (2, len(F))
    assert_equal_to_reference(ref, np.array(P, dtype=float), V, F, TOL)
