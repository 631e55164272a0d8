"""The chapter 1 reference beyond what students are graded on: its accuracy at the
extremes, its errors on bad input, and its bounded memory. (Run on solutions/ only.)"""
import tracemalloc

import numpy as np
import pytest

from cagelab import CageError, box_cage, icosphere_cage, l_cage

from ..conftest import BAD_CAGES, BAD_POINTS, CAGES, face_normals



def reproduction_error(ref, P, V, F):
    W = ref.mean_value_coordinates(P, V, F)
    scale = np.maximum(np.linalg.norm(V.max(0) - V.min(0)), np.linalg.norm(P - V.mean(0), axis=1))
    return max(np.abs(W.sum(1) - 1).max(), (np.linalg.norm(W @ V - P, axis=1) / scale).max())


@pytest.mark.parametrize("name", list(CAGES))
def test_far_away(ref, name):
    """3 to 1e6 cage sizes away: partition of unity and relative reproduction within
    3e-15 times the distance in cage sizes (the coordinates themselves grow like it).

    That is the rounding floor's tail, not a margin: over 300 directions at 1e3, 1e4 and
    1e6 sizes the notched box's worst point is at 1.3e-15 (a fixed order-10 Gauss rule far
    away) or 1.6e-15 (FAR_ORDERS' order 4), the medians 2.3e-16 to 2.7e-16 for both, and
    one of the 30 points below reaches 1.1e-15 with order 10, 2.1e-15 with order 4."""
    V, F = CAGES[name]
    D = np.random.default_rng(0).normal(size=(30, 3))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    s = np.linalg.norm(V.max(0) - V.min(0))
    for r in (3, 10, 100, 1e3, 1e4, 1e5, 1e6):
        P = V.mean(0) + r * s * D
        assert reproduction_error(ref, P, V, F) < max(1e-13, 3e-15 * r), r


@pytest.mark.parametrize("name", list(CAGES))
def test_near_faces_and_face_planes(ref, name):
    """From 1e-3 to 1e-14 of the size, on both sides: above the faces' centres, and near
    the faces' planes outside the faces: reproduction 1e-13."""
    V, F = CAGES[name]
    s = np.linalg.norm(V.max(0) - V.min(0))
    N = face_normals(V, F)
    P = [base + sign * delta * s * N
         for delta in 10.0 ** -np.arange(3, 15) for sign in (1, -1)
         for base in (V[F].mean(1), np.einsum("k,tkx->tx", [-0.6, 0.8, 0.8], V[F]))]
    assert reproduction_error(ref, np.vstack(P), V, F) < 1e-13


@pytest.mark.parametrize("name", list(CAGES))
def test_near_edges(ref, name):
    """1e-3 to 1e-14 of the size inside, near every edge (between coplanar triangles too):
    reproduction 1e-12. (Near an edge's line outside the face and near the face's plane at
    once, the corner angles of a needle-thin spherical triangle are ill-conditioned and
    digits are lost: see the chapter.)"""
    V, F = CAGES[name]
    s = np.linalg.norm(V.max(0) - V.min(0))
    a, b = V[F[:, 0]], V[F[:, 1]]
    toward = V.mean(0) - (0.4 * a + 0.6 * b)
    toward /= np.linalg.norm(toward, axis=1, keepdims=True)
    P = [0.4 * a + 0.6 * b + delta * s * toward for delta in 10.0 ** -np.arange(3, 15)]
    assert reproduction_error(ref, np.vstack(P), V, F) < 1e-12


@pytest.mark.parametrize("problem", list(BAD_CAGES))
def test_bad_cages_are_named(ref, problem):
    edit, message = BAD_CAGES[problem]
    V, F = edit(*box_cage())
    with pytest.raises(CageError, match=message):
        ref.mean_value_coordinates(np.zeros((2, 3)), V, F)


@pytest.mark.parametrize("problem", list(BAD_POINTS))
def test_bad_points_are_named(ref, problem):
    P, message = BAD_POINTS[problem]
    with pytest.raises(CageError, match=message):
        ref.mean_value_coordinates(P, *box_cage())


def test_inward_faces_are_fine_for_mvc(ref):
    V, F = l_cage()
    P = np.array([[0.5, 0.5, 0.5], [3.0, 3.0, 3.0]])
    np.testing.assert_allclose(ref.mean_value_coordinates(P, V, F[:, ::-1]),
                               ref.mean_value_coordinates(P, V, F), atol=1e-14)


def test_memory_is_bounded(ref):
    """20,000 points against a 1,280-triangle cage: the temporaries stay far below the
    (n x m) output (the points are processed in chunks)."""
    V, F = icosphere_cage(3)
    P = np.random.default_rng(1).uniform(-0.5, 0.5, size=(20000, 3))
    tracemalloc.start()
    W = ref.mean_value_coordinates(P, V, F)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak - W.nbytes < 400e6, f"temporary memory {(peak - W.nbytes) / 1e6:.0f} MB"
