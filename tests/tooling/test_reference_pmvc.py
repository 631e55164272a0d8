"""The chapter 3 reference beyond what students are graded on: its errors on bad input
(points outside or on the cage, bad cages, bad resolutions), its independence of the
cage's orientation and its similarity invariance. (Run on solutions/ only.)"""

import sys

import numpy as np
import pytest

from cagelab import CageError, box_cage, l_cage

from ..conftest import BAD_CAGES, BAD_POINTS, CAGES, ROOT, inside_points, load_reference


@pytest.fixture(scope="module")
def ref():
    """solutions/pmvc.py, loaded from its file (it imports solutions/mvc.py by name)."""
    if str(ROOT / "solutions") not in sys.path:
        sys.path.insert(0, str(ROOT / "solutions"))
    return load_reference("pmvc")


@pytest.mark.parametrize("problem", list(BAD_CAGES))
def test_bad_cages_are_named(ref, problem):
    edit, message = BAD_CAGES[problem]
    V, F = edit(*box_cage())
    with pytest.raises(CageError, match=message):
        ref.positive_mean_value_coordinates(np.zeros((2, 3)), V, F, resolution=2)


@pytest.mark.parametrize("problem", list(BAD_POINTS))
def test_bad_points_are_named(ref, problem):
    P, message = BAD_POINTS[problem]
    with pytest.raises(CageError, match=message):
        ref.positive_mean_value_coordinates(P, *box_cage(), resolution=2)


@pytest.mark.parametrize("where, point", [("outside", [3.0, 0.0, 0.0]), ("on a face", [1.0, 0.2, 0.3]),
                                          ("on a vertex", [1.0, 1.0, 1.0]), ("in the L's notch", [1.5, 1.5, 0.5])])
def test_points_not_inside_are_refused(ref, where, point):
    """PMVC are defined inside only: the error names the point and its winding number."""
    V, F = l_cage() if "L" in where else box_cage()
    P = np.array([[0.5, 0.5, 0.5], point])
    with pytest.raises(CageError, match=r"1 of 2 point\(s\) are not inside the cage, first point 1"):
        ref.positive_mean_value_coordinates(P, V, F, resolution=2)


@pytest.mark.parametrize("resolution", [0, -3, 2.5, True, "8", None])
def test_bad_resolutions_are_named(ref, resolution):
    with pytest.raises(CageError, match="resolution must be a positive integer"):
        ref.positive_mean_value_coordinates(np.zeros((1, 3)), *box_cage(), resolution=resolution)
    with pytest.raises(CageError, match="resolution must be a positive integer"):
        ref.cube_map_directions(resolution)


@pytest.mark.parametrize("name", list(CAGES))
def test_orientation_and_similarity(ref, name):
    """Reversing every triangle, or moving cage and points by a translation, a scaling and
    a symmetry of the cube (a signed permutation of the axes), leaves the coordinates
    unchanged (1e-12): the first hit does not care about orientation, and these maps carry
    the cube map's rays onto themselves. (A general rotation does not: the rays are fixed
    to the axes, so it changes the coordinates by the sampling error.)"""
    V, F = CAGES[name]
    P = inside_points(V, F, 5, seed=61)
    W = ref.positive_mean_value_coordinates(P, V, F, resolution=6)
    np.testing.assert_allclose(ref.positive_mean_value_coordinates(P, V, F[:, ::-1], resolution=6), W, atol=1e-12)
    Q = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
    moved = lambda X: 0.25 * X @ Q.T + np.array([5.0, -2.0, 1.0])
    np.testing.assert_allclose(ref.positive_mean_value_coordinates(moved(P), moved(V), F, resolution=6), W,
                               atol=1e-12)


def test_default_resolution(ref):
    """The default is 32 pixels per side of a face (6144 rays), documented in the chapter."""
    D, A = ref.cube_map_directions()
    assert ref.RESOLUTION == 32 and D.shape == (6144, 3)
    np.testing.assert_allclose(A.sum(), 4 * np.pi, rtol=1e-14)


@pytest.mark.parametrize("where, point", [("outside", [3.0, 0.0, 0.0]), ("in the L's notch", [1.5, 1.5, 0.5])])
def test_corrected_refuses_points_not_inside(ref, where, point):
    V, F = l_cage() if "L" in where else box_cage()
    with pytest.raises(CageError, match=r"1 of 2 point\(s\) are not inside the cage"):
        ref.corrected_positive_mean_value_coordinates(np.array([[0.5, 0.5, 0.5], point]), V, F, resolution=4)
    with pytest.raises(CageError, match="resolution must be a positive integer"):
        ref.corrected_positive_mean_value_coordinates(np.zeros((1, 3)) + 0.5, V, F, resolution=0)


@pytest.mark.parametrize("name", ["L", "notched", "ant"])
def test_corrected_orientation_and_similarity(ref, name):
    """Reversing every triangle, or moving cage and points by a similarity, leaves the
    corrected coordinates unchanged (1e-12): the pieces, candidates and samples are the
    same; unlike the cube map, any rotation will do (nothing is tied to the axes)."""
    V, F = CAGES[name]
    P = inside_points(V, F, 3, seed=62)
    W = ref.corrected_positive_mean_value_coordinates(P, V, F, resolution=8)
    np.testing.assert_allclose(ref.corrected_positive_mean_value_coordinates(P, V, F[:, ::-1], resolution=8), W,
                               atol=1e-12)
    Q, _ = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))
    moved = lambda X: 2.5 * X @ Q.T + np.array([5.0, -2.0, 1.0])
    np.testing.assert_allclose(ref.corrected_positive_mean_value_coordinates(moved(P), moved(V), F, resolution=8),
                               W, atol=1e-12)


def test_corrected_converges_to_the_cube_map(ref):
    """On the ant's cage the corrected method at resolutions 8, 16, 32 approaches the fine
    cube map (resolution 256): the error falls at least by half from 8 to 32."""
    from cagelab.fast.pmvc import corrected_positive_mean_value_coordinates_fast, positive_mean_value_coordinates_fast
    V, F = CAGES["ant"]
    P = inside_points(V, F, 12, seed=63, gap=0.01)
    fine = positive_mean_value_coordinates_fast(P, V, F, resolution=256)
    errors = [np.abs(corrected_positive_mean_value_coordinates_fast(P, V, F, resolution=r) - fine).max()
              for r in (8, 16, 32)]
    assert errors[2] <= errors[0] / 2, errors
