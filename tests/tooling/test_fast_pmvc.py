"""The numba fast path ``cagelab.fast.pmvc`` against the reference ``solutions/pmvc.py``.

Same rays (bit for bit), same hit test and tolerance, same order of the sums: the two
agree to 1e-12 (max abs difference of the weights) on every course cage, at resolutions
from 1 to 16, at random interior points, at points from 1e-3 to 1e-12 of the size from
the faces, where rays run exactly through edges (the box's centre, the L's cube centres),
and on hypothesis-generated star-shaped cages; so does the corrected method
(``corrected_positive_mean_value_coordinates_fast``, chapter 1's closed form minus the
crossings after the first hit), and so does the exact method
(``exact_positive_mean_value_coordinates_fast``: the front triangles minus the back
triangles' shadows, clipped on the sphere, no sampling), which also equals MVC on convex
cages to 1e-12 and the cube map at resolution 256 within that map's own error. The
cube-map fast path also skips the triangles a
point sees from their back and tests only the pixels inside each triangle's projection:
these tests are what show that neither loses a hit.
"""

import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cagelab import CageError, box_cage, icosphere_cage
from cagelab.fast import pmvc as fast_pmvc
from cagelab.fast.mvc import mean_value_coordinates_fast
from cagelab.geometry.inside import winding_number
from cagelab.fast.pmvc import (corrected_positive_mean_value_coordinates_fast,
                               exact_positive_mean_value_coordinates_fast, positive_mean_value_coordinates_fast)

from ..conftest import (
    BAD_CAGES,
    BAD_POINTS,
    CAGES,
    ROOT,
    face_normals,
    inside_points,
    load_reference,
)

TOL = 1e-12


@pytest.fixture(scope="module")
def ref():
    """solutions/pmvc.py, loaded from its file (it imports its chapter 1, solutions/mvc.py,
    by name)."""
    if str(ROOT / "solutions") not in sys.path:
        sys.path.insert(0, str(ROOT / "solutions"))
    return load_reference("pmvc")


def hard_points(V, F):
    """Interior points, points 1e-3 to 1e-12 of the size inside the faces (at their
    centres and near an edge) and the cage's centre of symmetry when it has one."""
    s = np.linalg.norm(V.max(0) - V.min(0))
    N = face_normals(V, F)
    centre, near_edge = V[F].mean(1), np.einsum("k,tkx->tx", [0.49, 0.49, 0.02], V[F])
    P = [inside_points(V, F, 10, seed=71)]
    for delta in (1e-3, 1e-6, 1e-9, 1e-12):
        P += [centre - delta * s * N, near_edge - delta * s * N]
    return np.vstack(P)


def test_constants_are_the_reference(ref):
    assert fast_pmvc.RESOLUTION == ref.RESOLUTION and fast_pmvc.HIT_EPS == ref.HIT_EPS


@pytest.mark.parametrize("r", [1, 2, 3, 8, 32])
def test_same_rays(ref, r):
    D, A = fast_pmvc.cube_map_directions(r)
    D_ref, A_ref = ref.cube_map_directions(r)
    assert np.array_equal(D, D_ref) and np.array_equal(A, A_ref)


@pytest.mark.parametrize("name", list(CAGES))
def test_equal_to_the_reference(ref, name):
    V, F = CAGES[name]
    P = hard_points(V, F)
    for r in (1, 2, 5, 8) if name != "ant" else (2, 5):
        W = positive_mean_value_coordinates_fast(P, V, F, resolution=r)
        assert np.abs(W - ref.positive_mean_value_coordinates(P, V, F, resolution=r)).max() < TOL, r


def test_equal_where_rays_run_through_edges(ref):
    for (V, F), P in [(CAGES["box"], [[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]]),
                      (CAGES["L"], [[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [0.5, 1.5, 0.5], [1.0, 1.0, 0.5]])]:
        for r in (2, 4, 16):
            W = positive_mean_value_coordinates_fast(P, V, F, resolution=r)
            assert np.abs(W - ref.positive_mean_value_coordinates(P, V, F, resolution=r)).max() < TOL


def test_equal_at_the_default_resolution(ref):
    V, F = CAGES["ant"]
    P = inside_points(V, F, 3, seed=72)
    assert np.abs(positive_mean_value_coordinates_fast(P, V, F)
                  - ref.positive_mean_value_coordinates(P, V, F)).max() < TOL


@settings(max_examples=10, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), r=st.integers(1, 9))
def test_equal_on_random_star_shaped_cages(ref, seed, r):
    V, F = icosphere_cage(1)
    V = V * np.random.default_rng(seed).uniform(0.4, 1.6, size=(len(V), 1))
    P = inside_points(V, F, 6, seed)
    W = positive_mean_value_coordinates_fast(P, V, F, resolution=r)
    assert np.abs(W - ref.positive_mean_value_coordinates(P, V, F, resolution=r)).max() < TOL


def test_threads_do_not_change_the_result():
    V, F = CAGES["ant"]
    P = inside_points(V, F, 40, seed=73)
    W1 = positive_mean_value_coordinates_fast(P, V, F, resolution=8, threads=1)
    W2 = positive_mean_value_coordinates_fast(P, V, F, resolution=8, threads=2)
    assert np.array_equal(W1, W2)


def test_inward_cage_and_no_points():
    V, F = CAGES["L"]
    P = inside_points(V, F, 5, seed=74)
    np.testing.assert_allclose(positive_mean_value_coordinates_fast(P, V, F[:, ::-1], resolution=6),
                               positive_mean_value_coordinates_fast(P, V, F, resolution=6), atol=TOL)
    assert positive_mean_value_coordinates_fast(np.zeros((0, 3)), V, F).shape == (0, len(V))


@pytest.mark.parametrize("problem", list(BAD_CAGES))
def test_bad_cages_are_named(problem):
    edit, message = BAD_CAGES[problem]
    V, F = edit(*box_cage())
    with pytest.raises(CageError, match=message):
        positive_mean_value_coordinates_fast(np.zeros((2, 3)), V, F, resolution=2)


@pytest.mark.parametrize("problem", list(BAD_POINTS))
def test_bad_points_are_named(problem):
    P, message = BAD_POINTS[problem]
    with pytest.raises(CageError, match=message):
        positive_mean_value_coordinates_fast(P, *box_cage(), resolution=2)


def test_bad_arguments_are_named():
    V, F = box_cage()
    with pytest.raises(CageError, match="not inside the cage"):
        positive_mean_value_coordinates_fast([[2.0, 0, 0]], V, F)
    with pytest.raises(CageError, match="resolution must be a positive integer"):
        positive_mean_value_coordinates_fast([[0.0, 0, 0]], V, F, resolution=0)
    with pytest.raises(ValueError, match="threads must be between"):
        positive_mean_value_coordinates_fast([[0.0, 0, 0]], V, F, threads=0)


# ------------------------------------------------------- the corrected method (exercise 3.6)

def test_corrected_constants_are_the_reference(ref):
    for name in ("CORRECTION_RESOLUTION", "MAX_DEPTH", "BEYOND", "SEPARATION_EPS"):
        assert getattr(fast_pmvc, name) == getattr(ref, name), name
    assert fast_pmvc.IN_PLANE_EPS == ref.IN_PLANE_EPS


@pytest.mark.parametrize("name", list(CAGES))
def test_corrected_equal_to_the_reference(ref, name):
    """Same pieces, same candidates, same samples: 1e-12 at resolutions 4 and 16 (the
    mean-vector form of the back triangles' weights against chapter 1's closed form costs
    about 1e-15), at interior points and points 1e-3 to 1e-6 of the size from the faces."""
    V, F = CAGES[name]
    P = hard_points(V, F)[:10 + 4 * (name != "ant")]
    for r in (4, 16):
        W = corrected_positive_mean_value_coordinates_fast(P, V, F, resolution=r)
        assert np.abs(W - ref.corrected_positive_mean_value_coordinates(P, V, F, resolution=r)).max() < TOL, r


def test_corrected_is_mvc_on_convex_cages():
    for name in ("box", "bar", "tetrahedron"):
        V, F = CAGES[name]
        P = inside_points(V, F, 20, seed=75)
        assert np.array_equal(corrected_positive_mean_value_coordinates_fast(P, V, F),
                              mean_value_coordinates_fast(P, V, F))


@settings(max_examples=6, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), r=st.integers(2, 12))
def test_corrected_equal_on_random_star_shaped_cages(ref, seed, r):
    V, F = icosphere_cage(1)
    V = V * np.random.default_rng(seed).uniform(0.4, 1.6, size=(len(V), 1))
    P = inside_points(V, F, 4, seed)
    W = corrected_positive_mean_value_coordinates_fast(P, V, F, resolution=r)
    assert np.abs(W - ref.corrected_positive_mean_value_coordinates(P, V, F, resolution=r)).max() < TOL


def test_corrected_threads_orientation_and_no_points():
    V, F = CAGES["ant"]
    P = inside_points(V, F, 30, seed=76)
    W1 = corrected_positive_mean_value_coordinates_fast(P, V, F, resolution=8, threads=1)
    assert np.array_equal(W1, corrected_positive_mean_value_coordinates_fast(P, V, F, resolution=8, threads=2))
    np.testing.assert_allclose(corrected_positive_mean_value_coordinates_fast(P, V, F[:, ::-1], resolution=8), W1,
                               atol=TOL)
    assert corrected_positive_mean_value_coordinates_fast(np.zeros((0, 3)), V, F).shape == (0, len(V))
    with pytest.raises(CageError, match="not inside the cage"):
        corrected_positive_mean_value_coordinates_fast([[50.0, 0, 0]], V, F)


# ------------------------------------------------------- the exact method (reference code)

EXACT_TOL = 1e-12


@pytest.mark.parametrize("name", list(CAGES))
def test_exact_equal_to_the_reference(ref, name):
    """The fast path sums the shadows where they cannot overlap and, where they can, each
    shadow minus the earlier ones; the reference subtracts every shadow from the whole
    front: the same regions, 1e-12, at interior points and points 1e-3 to 1e-12 of the
    size from the faces."""
    V, F = CAGES[name]
    P = hard_points(V, F)[:8 if name == "ant" else None]
    W = exact_positive_mean_value_coordinates_fast(P, V, F)
    assert np.abs(W - ref.exact_positive_mean_value_coordinates(P, V, F)).max() < EXACT_TOL


def test_exact_zero_where_the_reference_is(ref):
    """A vertex whose triangles are all hidden gets exactly 0, not the rounding left over
    by its shadows: the same zeros as the reference (up to fronts that the two see as
    hidden or as a sliver thinner than CLIP_EPS)."""
    V, F = CAGES["ant"]
    P = inside_points(V, F, 60, seed=82)
    W, R = exact_positive_mean_value_coordinates_fast(P, V, F), ref.exact_positive_mean_value_coordinates(P, V, F)
    assert (R == 0).mean() > 0.05
    assert ((W == 0) == (R == 0)).mean() > 0.995


def test_exact_is_mvc_on_convex_cages():
    for name in ("box", "bar", "tetrahedron"):
        V, F = CAGES[name]
        P = np.vstack([inside_points(V, F, 40, seed=77), hard_points(V, F)])
        assert np.abs(exact_positive_mean_value_coordinates_fast(P, V, F)
                      - mean_value_coordinates_fast(P, V, F)).max() < EXACT_TOL, name


@settings(max_examples=6, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6))
def test_exact_equal_on_random_star_shaped_cages(ref, seed):
    V, F = icosphere_cage(1)
    V = V * np.random.default_rng(seed).uniform(0.4, 1.6, size=(len(V), 1))
    P = inside_points(V, F, 4, seed)
    W = exact_positive_mean_value_coordinates_fast(P, V, F)
    assert np.abs(W - ref.exact_positive_mean_value_coordinates(P, V, F)).max() < EXACT_TOL


@pytest.mark.parametrize("name", list(CAGES))
def test_exact_properties(name):
    """>= 0, partition of unity and linear reproduction to 1e-12, hidden or not."""
    V, F = CAGES[name]
    P = np.vstack([inside_points(V, F, 300, seed=78), hard_points(V, F)])
    W = exact_positive_mean_value_coordinates_fast(P, V, F)
    assert W.min() >= 0.0
    assert np.abs(W.sum(axis=1) - 1).max() < EXACT_TOL
    assert np.abs(W @ V - P).max() < EXACT_TOL * max(1.0, np.abs(V).max())


def test_exact_agrees_with_a_fine_cube_map():
    """On the ant, within 1e-4 of the cube map at resolution 256 (whose own distance to
    resolution 512 is a few 1e-6 at these points): no sampling error left to speak of."""
    V, F = CAGES["ant"]
    P = inside_points(V, F, 12, seed=79)
    W = exact_positive_mean_value_coordinates_fast(P, V, F)
    assert np.abs(W - positive_mean_value_coordinates_fast(P, V, F, resolution=256)).max() < 1e-4


def test_exact_threads_orientation_and_errors():
    V, F = CAGES["ant"]
    P = inside_points(V, F, 30, seed=80)
    W1 = exact_positive_mean_value_coordinates_fast(P, V, F, threads=1)
    assert np.array_equal(W1, exact_positive_mean_value_coordinates_fast(P, V, F, threads=2))
    np.testing.assert_allclose(exact_positive_mean_value_coordinates_fast(P, V, F[:, ::-1]), W1, atol=EXACT_TOL)
    assert exact_positive_mean_value_coordinates_fast(np.zeros((0, 3)), V, F).shape == (0, len(V))
    with pytest.raises(CageError, match="not inside the cage"):
        exact_positive_mean_value_coordinates_fast([[50.0, 0, 0]], V, F)
    with pytest.raises(ValueError, match="threads must be between"):
        exact_positive_mean_value_coordinates_fast(P, V, F, threads=0)


@pytest.mark.parametrize("name", ["box", "L", "ant"])
def test_exact_points_on_or_outside_the_cage(ref, name):
    """The kernel checks the points by its own winding number; a point outside, on a
    vertex, an edge or a face goes to the full check (require_inside), whose message names
    the first bad point. A point on the cage that it accepts (its winding number is above
    1/2 by rounding, e.g. on the ant's tilted faces) gets the barycentric coordinates of
    its triangle, PMVC's limit there, as the cube map gives; and so does the reference."""
    V, F = CAGES[name]
    P = inside_points(V, F, 5, seed=81)
    a, b, c = F[7]
    for where, bad, weights in (("vertex", V[a], {a: 1.0}), ("edge", (V[a] + V[b]) / 2, {a: 0.5, b: 0.5}),
                                ("face", V[F[7]].mean(0), {a: 1 / 3, b: 1 / 3, c: 1 / 3}),
                                ("outside", V.max(0) + 1.0, None)):
        Q = np.vstack([P[:3], bad, P[3:]])
        if weights is None or winding_number(bad[None], V, F)[0] <= 0.5:
            with pytest.raises(CageError, match=r"1 of 6 point\(s\) are not inside the cage, first point 3 "):
                exact_positive_mean_value_coordinates_fast(Q, V, F)
        else:
            W = exact_positive_mean_value_coordinates_fast(Q, V, F)
            expected = np.zeros(len(V))
            expected[list(weights)] = list(weights.values())
            assert np.abs(W[3] - expected).max() < 1e-9, where
            assert np.abs(W[3] - positive_mean_value_coordinates_fast(bad[None], V, F)[0]).max() < 1e-9, where
            assert np.abs(W - ref.exact_positive_mean_value_coordinates(Q, V, F)).max() < EXACT_TOL, where
    assert fast_pmvc.ON_TRIANGLE_DET == ref.ON_TRIANGLE_DET


def test_triangle_neighbours():
    V, F = CAGES["ant"]
    A = fast_pmvc.triangle_neighbours(F)
    for j in range(len(F)):
        for e in range(3):
            edge = {F[j, e], F[j, (e + 1) % 3]}
            assert A[j, e] != j and edge <= set(F[A[j, e]])
