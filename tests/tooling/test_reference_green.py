"""The chapter 4 reference beyond what students are graded on: its errors on bad input,
points on the cage, the continuation across a face outside the cage, its accuracy far
away, and its bounded memory. (Run on solutions/ only.)"""
import tracemalloc

import numpy as np
import pytest

from cagelab import CageError, box_cage, icosphere_cage, l_cage

from ..conftest import (
    BAD_CAGES,
    BAD_POINTS,
    CAGES,
    face_normals,
    inside_points,
    load_reference,
)


@pytest.fixture(scope="module")
def ref():
    """solutions/green.py, loaded from its file."""
    return load_reference("green")


@pytest.mark.parametrize("problem", list(BAD_CAGES))
def test_bad_cages_are_named(ref, problem):
    edit, message = BAD_CAGES[problem]
    V, F = edit(*box_cage())
    with pytest.raises(CageError, match=message):
        ref.green_coordinates(np.zeros((2, 3)), V, F)


@pytest.mark.parametrize("problem", list(BAD_POINTS))
def test_bad_points_are_named(ref, problem):
    P, message = BAD_POINTS[problem]
    with pytest.raises(CageError, match=message):
        ref.green_coordinates(P, *box_cage())


def test_inward_cage_is_refused(ref):
    V, F = l_cage()
    with pytest.raises(CageError, match="inward"):
        ref.green_coordinates([[0.5, 0.5, 0.5]], V, F[:, ::-1])
    with pytest.raises(CageError, match="inward"):
        ref.deform(np.zeros((1, len(V))), np.zeros((1, len(F))), V, F[:, ::-1], V)


def test_points_on_the_cage_are_refused(ref):
    """Vertices, edge points and face points (and 1e-14 of the size away) raise; 1e-12
    away they do not."""
    V, F = box_cage()
    s = np.linalg.norm(V.max(0) - V.min(0))
    N = face_normals(V, F)
    on = [V[:1], V[F[:1, :2]].mean(1), V[F[:1]].mean(1), V[F[:1]].mean(1) - 1e-14 * s * N[:1]]
    for P in on:
        with pytest.raises(CageError, match="on the cage"):
            ref.green_coordinates(P, V, F)
    phi, _ = ref.green_coordinates(V[F[:1]].mean(1) - 1e-12 * s * N[:1], V, F)
    assert abs(phi.sum() - 1) < 1e-12


def test_deform_refuses_mismatched_shapes_and_degenerate_edits(ref):
    V, F = box_cage()
    phi, psi = ref.green_coordinates([[0.1, 0.2, 0.3]], V, F)
    with pytest.raises(CageError, match="phi has shape"):
        ref.deform(phi[:, :-1], psi, V, F, V)
    with pytest.raises(CageError, match="degenerate"):
        ref.deform(phi, psi, V, F, np.zeros_like(V))
    with pytest.raises(CageError, match="V_deformed"):
        ref.stretch_factors(V, F, V[:-1])


@pytest.mark.parametrize("name", ["box", "L", "ant"])
def test_extension_across_a_face_is_continuous(ref, name):
    """Above the middle of every face, from 1e-3 to 1e-9 of the face's size (the square
    root of its area) on both sides: the continued outside coordinates approach the
    inside ones (difference <= 10 x the relative distance), reproduce the point and sum to
    one (1e-10); the raw ones sum to 0."""
    V, F = CAGES[name]
    s = np.linalg.norm(V.max(0) - V.min(0))
    N = face_normals(V, F)
    centre = V[F].mean(1)
    faces = np.arange(len(F))
    _, area = ref.face_normals(V, F)
    for delta in (1e-3, 1e-6, 1e-9):
        step = delta * np.sqrt(area)[:, None] * N
        inside = ref.green_coordinates(centre - step, V, F)
        P = centre + step
        raw = ref.green_coordinates(P, V, F)
        outside = ref.extend_across_face(P, faces, *raw, V, F)
        assert np.abs(raw[0].sum(1)).max() < 1e-10
        assert np.abs(outside[0].sum(1) - 1).max() < 1e-10
        assert np.abs(outside[0] @ V + outside[1] @ N - P).max() / s < 1e-10
        for a, b in zip(inside, outside):
            assert np.abs(a - b).max() <= 10 * delta + 1e-9, (delta, np.abs(a - b).max())


def test_extension_leaves_unmarked_rows(ref):
    V, F = box_cage()
    P = np.array([[0.0, 0.0, 1.5], [0.0, 0.0, 3.0]])
    phi, psi = ref.green_coordinates(P, V, F)
    top = int(np.argmax(face_normals(V, F)[:, 2] * (np.abs(V[F].mean(1)[:, :2]) < 0.5).all(1)))
    phi2, psi2 = ref.extend_across_face(P, [top, -1], phi, psi, V, F)
    np.testing.assert_array_equal(phi2[1], phi[1])
    np.testing.assert_array_equal(psi2[1], psi[1])
    with pytest.raises(CageError, match="faces must be"):
        ref.extend_across_face(P, [0], phi, psi, V, F)


@pytest.mark.parametrize("name", ["box", "L", "notched"])
def test_far_away(ref, name):
    """3 to 1000 cage sizes away the raw coordinates cancel: |sum phi| and the reproduced
    point stay within 1e-13 of the cage's size."""
    V, F = CAGES[name]
    s = np.linalg.norm(V.max(0) - V.min(0))
    D = np.random.default_rng(0).normal(size=(30, 3))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    N = face_normals(V, F)
    for r in (3, 10, 100, 1000):
        P = V.mean(0) + r * s * D
        phi, psi = ref.green_coordinates(P, V, F)
        assert np.abs(phi.sum(1)).max() < 1e-13, r
        assert np.abs(phi @ V + psi @ N).max() / s < 1e-13, r


def test_not_affine_invariant(ref):
    """An affine edit that is not a similarity is not reproduced (the lecture: GC are
    quasi-conformal, not affine invariant)."""
    V, F = CAGES["box"]
    P = inside_points(V, F, 50)
    phi, psi = ref.green_coordinates(P, V, F)
    A = np.diag([2.0, 1.0, 0.5])
    error = np.abs(ref.deform(phi, psi, V, F, V @ A.T) - P @ A.T).max()
    assert error > 1e-3


def test_memory_is_bounded(ref):
    """2,000 points against a 1,280-triangle cage: the temporaries stay far below the
    memory of all point-triangle pairs at once (about 1.3 GB)."""
    V, F = icosphere_cage(3)
    P = np.random.default_rng(1).uniform(-0.5, 0.5, size=(2000, 3))
    tracemalloc.start()
    phi, psi = ref.green_coordinates(P, V, F)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak - phi.nbytes - psi.nbytes < 200e6, f"temporary memory {(peak - phi.nbytes - psi.nbytes) / 1e6:.0f} MB"
