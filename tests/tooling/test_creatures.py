"""Tests of the generated creatures of chapter 6 (cagelab.geometry.creatures)."""
from __future__ import annotations

import numpy as np
import pytest

from cagelab.geometry import creatures as C
from cagelab.geometry import meshes
from cagelab.geometry.autocage import cage_problems, largest_component
from cagelab.geometry.inside import self_intersections, winding_number
from cagelab.geometry.validate import CageError, as_cage, cage_scale, signed_volume

pytest.importorskip("igl")

NAMES = list(C.CREATURES)


def euler_characteristic(V, F):
    edges = np.unique(np.sort(np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    return len(V) - len(edges) + len(F)


def intersecting_pairs(V, F):
    """Number of self-intersecting triangle pairs. CGAL's exact test (libigl) when it is there:
    the course's own test takes seconds on 10,000 triangles, and every pose needs one."""
    try:
        import igl.copyleft.cgal as cgal
    except ImportError:
        return len(self_intersections(V, F))
    return len(cgal.remesh_self_intersections(V, F, detect_only=True)[2])


# --- surfaces -------------------------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_surface_is_closed_manifold_outward_one_piece_without_self_intersection(name):
    c = C.creature(name)
    V, F = c["V"], c["F"]
    assert V.dtype == np.float64 and F.dtype == np.int64 and V.shape[1] == F.shape[1] == 3
    assert 3000 <= len(V) <= 8000
    as_cage(V, F)                                   # closed, manifold, oriented, outward
    assert signed_volume(V, F) > 0
    assert len(largest_component(V, F)[1]) == len(F)          # one piece
    assert intersecting_pairs(V, F) == 0


def test_the_course_self_intersection_test_agrees():
    # seconds per creature, so one of them here (all five gave [] when they were made)
    c = C.creature("dachshund")
    assert self_intersections(c["V"], c["F"]) == []


@pytest.mark.parametrize("name", NAMES)
def test_genus(name):
    c = C.creature(name)
    expected = 0 if name == "ring_dog" else 2       # chi = 2 - 2 genus
    assert euler_characteristic(c["V"], c["F"]) == expected


def test_skeleton_is_shared_and_left_is_plus_y():
    first = C.creature(NAMES[0])
    for name in NAMES:
        c = C.creature(name)
        assert c["joint_names"] == first["joint_names"] == C.JOINT_NAMES
        assert np.array_equal(c["parents"], first["parents"])
        assert np.array_equal(c["bones"], first["bones"])
        assert c["joints"].shape == (len(C.JOINT_NAMES), 3) and c["radii"].shape == (len(c["bones"]), 2)
        J = dict(zip(c["joint_names"], c["joints"]))
        for leg in ("front_left", "hind_left"):
            assert J[f"{leg}_foot"][1] > 0 and J[f"{leg}_foot"][1] == -J[leg.replace("left", "right") + "_foot"][1]
        assert J["nose"][0] > J["chest"][0] > J["pelvis"][0]          # faces +x
        assert J["head"][2] > J["pelvis"][2] > J["front_left_foot"][2]  # up is +z


def test_resolution_refines_and_bad_names_are_refused():
    coarse, fine = C.creature("dog", resolution=40), C.creature("dog")
    assert len(coarse["V"]) < len(fine["V"]) / 3
    assert 150 < C.resolution_for("dog", 30_000) < 260
    with pytest.raises(CageError, match="choose one of"):
        C.creature("cat")
    with pytest.raises(CageError, match="resolution"):
        C.creature("dog", resolution=2.5)


def test_creatures_are_deterministic_and_copies():
    a = C.creature("giraffe")
    fresh = C._build.__wrapped__("giraffe", C.DEFAULT_RESOLUTION)     # not from the cache
    for key in ("V", "F", "joints", "radii"):
        assert np.array_equal(a[key], fresh[key])
    a["V"][:] = 0                                                     # callers get copies
    assert np.array_equal(C.creature("giraffe")["V"], fresh["V"])


@pytest.mark.parametrize("name", ["dog", "ring_dog"])
def test_coarse_to_fine_field_gives_the_same_surface(name):
    A, B, R = C.creature(name)["primitives"]
    full = C._marching_cubes(A, B, R, 60, coarse_from=None)
    fast = C._marching_cubes(A, B, R, 60, coarse_from=0)
    assert np.array_equal(full[0], fast[0]) and np.array_equal(full[1], fast[1])


def test_load_mesh_and_load_cage_know_the_creatures():
    V, F = meshes.load_mesh("dog")
    assert np.array_equal(V, C.creature("dog")["V"]) and np.array_equal(F, C.creature("dog")["F"])
    assert np.array_equal(meshes.load_cage("ring_dog")[0], C.creature_cage("ring_dog")[0])


# --- volumes and points ---------------------------------------------------------------------

@pytest.mark.parametrize("name", ["dog", "ring_dog"])
def test_tet_volume_fills_the_surface(name):
    c = C.creature(name)
    V, T = C.creature_volume(name)
    assert V.shape[1] == 3 and T.shape[1] == 4 and T.dtype == np.int64
    assert np.array_equal(V[:len(c["V"])], c["V"])
    vol = C.tet_volumes(V, T)
    assert vol.min() > 0
    assert abs(vol.sum() - signed_volume(c["V"], c["F"])) < 0.02 * signed_volume(c["V"], c["F"])
    w = winding_number(V[T].mean(axis=1)[::50], c["V"], c["F"])
    assert np.abs(w - 1).max() < 1e-6


@pytest.mark.parametrize("name", NAMES)
def test_points_are_inside_and_seeded(name):
    c = C.creature(name)
    P = C.creature_points(name, 400, seed=3)
    assert P.shape == (400, 3)
    assert np.abs(winding_number(P, c["V"], c["F"]) - 1).max() < 1e-6
    assert np.array_equal(P, C.creature_points(name, 400, seed=3))
    assert not np.array_equal(P, C.creature_points(name, 400, seed=4))


# --- skinning -------------------------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_poses_keep_connectivity_and_do_not_self_intersect(name):
    c = C.creature(name)
    scale = cage_scale(c["V"])
    assert np.abs(C.pose(c, "rest") - c["V"]).max() < 1e-12 * scale
    for p in C.POSES[1:]:
        P = C.pose(c, p)
        assert P.shape == c["V"].shape
        moved = np.linalg.norm(P - c["V"], axis=1).max()
        assert moved > 0.02 * scale, f"{p} barely moves {name}"
        as_cage(P, c["F"])
        assert intersecting_pairs(P, c["F"]) == 0, f"{name} in pose {p} intersects itself"


def test_posed_volume_hardly_folds():
    c = C.creature("dog")
    V, T = C.creature_volume("dog")
    for p in C.POSES[1:]:
        inverted = (C.tet_volumes(C.pose(c, p, points=V), T) <= 0).sum()
        assert inverted <= 1e-3 * len(T), f"{inverted} of {len(T)} tetrahedra turn over in {p}"


def test_poses_do_what_they_say():
    c = C.creature("dog")
    J = dict(zip(C.JOINT_NAMES, c["joints"]))
    for p, joint, axis, sign in [("gallop", "front_left_foot", 0, 1), ("gallop", "hind_right_foot", 0, -1),
                                 ("raised_neck", "head", 2, 1), ("bent_legs", "front_left_foot", 2, 1)]:
        _, _, posed = C.bone_transforms(c, C.pose_rotations(p))
        moved = posed[C.JOINT_NAMES.index(joint)] - J[joint]
        assert sign * moved[axis] > 0.05, (p, joint)


def test_rigid_motion_of_the_skeleton_is_that_rigid_motion():
    c = C.creature("merged_dog")
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R = Q * np.sign(np.linalg.det(Q))
    t = np.array([0.3, -1.0, 2.0])
    root = c["joints"][0]
    expected = (c["V"] - root) @ R.T + root + t
    assert np.abs(C.pose(c, {"pelvis": R}, translation=t) - expected).max() < 1e-12
    X = C.creature_points("merged_dog", 200)
    assert np.abs(C.pose(c, {"pelvis": R}, points=X, translation=t)
                  - ((X - root) @ R.T + root + t)).max() < 1e-12


def test_skinning_weights_are_a_partition_of_unity():
    c = C.creature("dog")
    W = C.skinning_weights(c, c["V"])
    assert W.shape == (len(c["V"]), len(c["bones"])) and W.min() >= 0
    assert np.abs(W.sum(axis=1) - 1).max() < 1e-12
    feet = c["V"][:, 2] < c["V"][:, 2].min() + 0.05
    lower_legs = [b for b, (_, j) in enumerate(c["bones"]) if C.JOINT_NAMES[j].endswith("_foot")]
    assert W[feet][:, lower_legs].sum(axis=1).min() > 0.9


def test_bad_poses_are_refused():
    c = C.creature("dog")
    with pytest.raises(CageError, match="no pose named"):
        C.pose(c, "sit")
    with pytest.raises(CageError, match="unknown joint"):
        C.pose(c, {"left_wing": np.eye(3)})
    with pytest.raises(CageError, match="not a rotation"):
        C.pose(c, {"neck": 2 * np.eye(3)})


# --- bones, labels, cages --------------------------------------------------------------------

def test_bone_samples_and_labels_round_trip_and_lie_inside():
    source = C.creature("dog")
    P, labels = C.bone_samples(source, 5)
    assert P.shape == (5 * len(source["bones"]), 3) and labels.shape == (len(P), 2)
    assert 0 < labels[:, 1].min() and labels[:, 1].max() < 1
    assert np.array_equal(C.at_labels(source, labels), P)
    for name in NAMES:
        target = C.creature(name)
        Q = C.at_labels(target, labels)
        assert np.abs(winding_number(Q, target["V"], target["F"]) - 1).max() < 1e-6, name
        left = [i for i, (b, _) in enumerate(labels) if "left" in C.JOINT_NAMES[C.BONES[int(b), 1]]]
        assert (Q[left, 1] > 0).all()
    with pytest.raises(ValueError, match="bones must be integers"):
        C.at_labels(source, [[len(source["bones"]), 0.5]])


@pytest.mark.parametrize("name", NAMES)
def test_shipped_cage_is_a_cage_of_the_creature(name):
    c = C.creature(name)
    Vc, Fc = C.creature_cage(name)
    assert 100 <= len(Fc) <= 300
    assert cage_problems(Vc, Fc, c["V"], c["F"]) == []
