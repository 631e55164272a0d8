"""The per-frame fast path ``cagelab.fast.vhm`` against the reference ``solutions/vhm.py``.

The fast path runs the alternation in the space of the rotations, with matrices
precomputed from the reference's Cholesky factor, and its own compiled closest rotation;
mathematically it is the same map. Checked here: the map (A, B) equals the reference's
``solve`` to 1e-10 of the cage size, and the returned rotations the reference's
``rotations_of`` to 1e-10, on the L, the subdivided bar and the ant's cage, for several
target sets (the rest handles, a rigid motion, random moves), iteration counts, warm-started
rotations and ``as_similar``; the closest rotation equals the reference's to 1e-12 on
random matrices, reflections and rank-2 ones included (det +1), and is as near as the
reference's where the nearest rotation is not unique (rank 0 and 1).

The constraints use the reference's default smoothness points (one per cage face): with
only a few, the ant's normal matrix has a condition number near 1e12, and the reference
itself then moves by 1e-9 for a one-ulp change of the targets, more than any tolerance
could tell apart from a wrong answer.
"""
import sys

import numpy as np
import pytest

from cagelab import CageError
from cagelab.fast import vhm as fast_vhm

from ..conftest import CAGES, ROOT, inside_points, load_reference
from ..vhm.helpers import constraint_points, rigid_motion, size
from ..vhm.test_vhm_rotation import matrices, random_rotations

TOL_MAP = 1e-10
TOL_ROTATION = 1e-12
#: (handles, rigidity points) per cage.
CONSTRAINTS = {"L": (4, 25), "bar": (6, 40), "ant": (8, 100)}


@pytest.fixture(scope="module")
def ref():
    """solutions/vhm.py, loaded from its file. It imports ``green`` from beside itself: for
    the load, solutions/ goes first on sys.path and no other ``green`` is in sys.modules;
    both are put back afterwards, so that an implementation loaded later in the same
    session still finds its own chapter 4."""
    solutions = str(ROOT / "solutions")
    saved_path, saved_green = list(sys.path), sys.modules.pop("green", None)
    sys.path.insert(0, solutions)
    try:
        return load_reference("vhm")
    finally:
        sys.path[:] = saved_path
        sys.modules.pop("green", None)
        if saved_green is not None:
            sys.modules["green"] = saved_green


@pytest.fixture(scope="module")
def systems(ref):
    """{cage name: (state, prepared)}, built once."""
    out = {}
    for name, (h, r) in CONSTRAINTS.items():
        V, F = CAGES[name]
        handles, rigid, _ = constraint_points(V, F, seed=0, handles=h, rigid=r, smooth=1)
        state = ref.precompute(V, F, handles, rigid)
        out[name] = state, fast_vhm.prepare(state)
    return out


def target_sets(handles, seed):
    """{name: (h, 3) targets}: the rest handles, a rigid motion, random moves of 5% and 30%
    of the spread of the handles."""
    R, t = rigid_motion(seed)
    spread = np.ptp(handles, axis=0).max()
    rng = np.random.default_rng(seed)
    return {"rest": handles.copy(), "rigid": handles @ R.T + t,
            "small": handles + 0.05 * spread * rng.normal(size=handles.shape),
            "large": handles + 0.3 * spread * rng.normal(size=handles.shape)}


def assert_same_frame(ref, state, prepared, targets, **kwargs):
    A_ref, B_ref, _ = ref.solve(state, targets, **kwargs)
    A, B, R = fast_vhm.solve_fast(prepared, targets, **kwargs)
    L = size(state["V"])
    error = max(np.abs(A - A_ref).max(), np.abs(B - B_ref).max()) / L
    assert error <= TOL_MAP, f"map differs from the reference's by {error:.2e} of the cage size ({kwargs})"
    R_ref = ref.rotations_of(state, A_ref, B_ref, as_similar=kwargs.get("as_similar", False))
    error = np.abs(R - R_ref).max(initial=0)
    assert error <= TOL_MAP, f"rotations differ from the reference's by {error:.2e} ({kwargs})"
    return R


@pytest.mark.parametrize("name", list(CONSTRAINTS))
@pytest.mark.parametrize("as_similar", [False, True])
def test_same_map_as_the_reference(ref, systems, name, as_similar):
    state, prepared = systems[name]
    for targets in target_sets(state["handles"], 1).values():
        for iterations in (1, 4, 15):
            assert_same_frame(ref, state, prepared, targets, iterations=iterations, as_similar=as_similar)


@pytest.mark.parametrize("name", list(CONSTRAINTS))
def test_warm_started_frames(ref, systems, name):
    """A drag of the handles over five frames, each started from the previous frame's
    rotations, and random rotations as a start."""
    state, prepared = systems[name]
    handles = state["handles"]
    final = target_sets(handles, 2)["large"]
    rotations = None
    for frame in range(1, 6):
        targets = handles + frame / 5 * (final - handles)
        rotations = assert_same_frame(ref, state, prepared, targets, iterations=3, rotations=rotations)
    start = random_rotations(np.random.default_rng(3), len(state["rigid_points"]))
    assert_same_frame(ref, state, prepared, final, iterations=5, rotations=start)


def test_identity_and_no_rigidity_points(ref):
    """Rest targets give the rest map; with no rigidity point (handles fixing an affine
    map) the fast path is the reference's single linear solve."""
    V, F = CAGES["L"]
    handles = inside_points(V, F, 8, seed=4, gap=0.002)
    state = ref.precompute(V, F, handles, np.zeros((0, 3)))
    prepared = fast_vhm.prepare(state)
    A, B, R = fast_vhm.solve_fast(prepared, handles, iterations=2)
    assert R.shape == (0, 3, 3)
    assert np.abs(np.vstack([A, B]) - state["X0"]).max() <= TOL_MAP * size(V)
    assert_same_frame(ref, state, prepared, target_sets(handles, 5)["large"], iterations=2)


def test_mesh_deformation(ref, systems):
    """The float32 products (full and reduced) against the reference's deform in float64,
    to 1e-6 of the cage size."""
    state, prepared = systems["bar"]
    V, F = state["V"], state["F"]
    P = inside_points(V, F, 301, seed=6)                    # odd: the product's last row alone
    phi, psi = ref.green_coordinates(P, V, F)
    targets = target_sets(state["handles"], 7)["large"]
    A_ref, B_ref, _ = ref.solve(state, targets, iterations=6)
    want = ref.deform(phi, psi, A_ref, B_ref)
    A, B, _ = fast_vhm.solve_fast(prepared, targets, iterations=6)
    full = fast_vhm.deform_fast(fast_vhm.mesh_matrix(phi, psi), A, B)
    y, _ = fast_vhm.solve_coefficients(prepared, targets, iterations=6)
    rest, C = fast_vhm.reduced_mesh(prepared, phi, psi)
    assert C.shape == (len(P), len(targets) + 3 * len(state["rigid_points"]))
    reduced = fast_vhm.deform_reduced(rest, C, y)
    for got in (full, reduced):
        assert np.abs(got - want).max() <= 1e-6 * size(V)


def test_closest_rotation_equals_the_reference(ref):
    """Random matrices (reflections, near-rotations, rank 2) to 1e-12; det +1."""
    rng = np.random.default_rng(8)
    J = np.concatenate([matrices(0), rng.normal(size=(500, 3, 3)),
                        rng.normal(size=(100, 3, 3)) * np.array([1.0, 1.0, -1.0])])
    u, v, w, z = rng.normal(size=(4, 50, 3))
    J = np.concatenate([J, np.einsum("ka,kb->kab", u, v) + np.einsum("ka,kb->kab", w, z)])  # rank 2
    unique = np.linalg.matrix_rank(J) >= 2
    R = fast_vhm.closest_rotations_fast(J)
    assert np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max() <= TOL_ROTATION
    assert np.abs(np.linalg.det(R) - 1).max() <= TOL_ROTATION
    assert np.abs(R[unique] - ref.closest_rotation(J[unique])).max() <= TOL_ROTATION
    S = fast_vhm.closest_rotations_fast(J, as_similar=True)
    assert np.abs(S[unique] - ref.closest_similarity(J[unique])).max() <= TOL_ROTATION


def test_closest_rotation_where_not_unique(ref):
    """Rank 0 and 1: any of the nearest rotations, as near as the reference's (1e-12)."""
    rng = np.random.default_rng(9)
    J = np.concatenate([np.zeros((1, 3, 3)), np.einsum("ka,kb->kab", *rng.normal(size=(2, 30, 3)))])
    R = fast_vhm.closest_rotations_fast(J)
    assert np.abs(np.linalg.det(R) - 1).max() <= TOL_ROTATION
    distance = lambda R: np.linalg.norm(J - R, axis=(1, 2))
    assert np.abs(distance(R) - distance(ref.closest_rotation(J))).max() <= TOL_ROTATION
    S = fast_vhm.closest_rotations_fast(J, as_similar=True)
    assert np.abs(distance(S) - distance(ref.closest_similarity(J))).max() <= TOL_ROTATION
    assert not S[0].any()                                    # J = 0: scale 0


def test_bad_arguments(systems):
    state, prepared = systems["L"]
    h, r = len(state["handles"]), len(state["rigid_points"])
    for kwargs in ({"targets": np.zeros((h + 1, 3))}, {"iterations": 0}, {"iterations": 1.5},
                   {"rotations": np.zeros((r + 1, 3, 3))}):
        call = dict({"targets": state["handles"], "iterations": 2}, **kwargs)
        with pytest.raises(CageError):
            fast_vhm.solve_fast(prepared, **call)
    with pytest.raises(CageError):
        fast_vhm.closest_rotations_fast(np.zeros((2, 3, 2)))
