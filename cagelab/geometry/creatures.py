"""Generated quadrupeds with skeletons: the shapes of chapter 6 (spatial deformation transfer).

Every creature is built the same way, so that corresponding points come from the
construction rather than from a matching algorithm:

1. a **skeleton**: the same 19 joints and the same tree in every creature (:data:`JOINT_NAMES`,
   :data:`PARENTS`), placed by a few proportions (body length, leg length, neck length, ...);
2. an **implicit surface**: one rounded cone (a capsule whose radius changes linearly from
   one end to the other) around each bone, plus a few extra ones (paws), joined by the smooth
   minimum ``f = -k log sum_i exp(-d_i / k)`` of their distance-like functions ``d_i``, with
   blend radius ``k = BLEND`` (0.04; the dog's body is 1.1 long). Inside is ``f < 0``;
3. **marching cubes** (``igl.marching_cubes``) of ``f`` on a regular grid that has
   ``resolution`` cells along the creature's longest side, then cleaned: the largest
   connected piece, outward oriented. The result is a closed, manifold, non-self-intersecting
   triangle surface; the grid is fixed by the proportions, so every run gives the same arrays.

Conventions: the creature faces **+x**, up is **+z**, its **left is +y** (so "front_left_foot"
has y > 0) and its right is -y. The pelvis is the origin; the feet are below it (z = -0.44
for the dachshund, -0.93 for the dog, -1.3 for the giraffe).

The joints (parents in brackets): pelvis (root), chest (pelvis), neck (chest: the base of the
neck), head (neck: the top of the neck, where the skull sits), nose (head: the snout's tip),
tail (pelvis: the base of the tail), tail_tip (tail), and for each leg ``front_left``,
``front_right``, ``hind_left``, ``hind_right``: ``*_shoulder`` (front) or ``*_hip`` (hind),
child of chest (front) or pelvis (hind), where the leg leaves the body; ``*_knee`` (shoulder or
hip); ``*_foot`` (knee). Bone ``b`` joins joint ``PARENTS[b + 1]`` to joint ``b + 1``: one bone
per joint but the root, in joint order.

Creatures (:data:`CREATURES`):

* ``dog``: the reference proportions;
* ``dachshund``: long body, short legs, long snout;
* ``giraffe``: long steep neck, long legs, short tail;
* ``ring_dog``: the dog whose tail bends back and fuses with its back: a handle (genus 1);
* ``merged_dog``: the dog whose two front legs are one blob (both leg bones are still there).

Poses (:data:`POSES`) are linear blend skinning along the skeleton (:func:`pose`), so a posed
surface keeps the rest surface's triangles.

Examples
--------
>>> c = creature("dog")
>>> c["joint_names"][:3]
('pelvis', 'chest', 'neck')
>>> P = pose(c, "gallop")
>>> P.shape == c["V"].shape
True
"""
from __future__ import annotations

import functools
import os
import sys
import time

import numpy as np

from cagelab.geometry.autocage import largest_component
from cagelab.geometry.validate import CageError, as_points, signed_volume

__all__ = ["CREATURES", "POSES", "JOINT_NAMES", "PARENTS", "BONES", "BLEND", "DEFAULT_RESOLUTION",
           "creature", "resolution_for", "creature_volume", "creature_points", "creature_cage", "pose",
           "pose_rotations", "skinning_weights", "bone_samples", "at_labels", "implicit_field"]

CREATURES = ("dog", "dachshund", "giraffe", "ring_dog", "merged_dog")
POSES = ("rest", "bent_legs", "raised_neck", "gallop")

LEGS = ("front_left", "front_right", "hind_left", "hind_right")
JOINT_NAMES = ("pelvis", "chest", "neck", "head", "nose", "tail", "tail_tip") + tuple(
    f"{leg}_{part}" for leg in LEGS
    for part in (("shoulder" if leg.startswith("front") else "hip"), "knee", "foot"))
_INDEX = {name: j for j, name in enumerate(JOINT_NAMES)}


def _parent_name(name):
    """The parent of joint ``name`` in the one skeleton tree shared by every creature."""
    fixed = {"pelvis": None, "chest": "pelvis", "neck": "chest", "head": "neck", "nose": "head",
             "tail": "pelvis", "tail_tip": "tail"}
    if name in fixed:
        return fixed[name]
    leg, part = name.rsplit("_", 1)
    if part in ("shoulder", "hip"):
        return "chest" if leg.startswith("front") else "pelvis"
    upper = "shoulder" if leg.startswith("front") else "hip"
    return f"{leg}_{upper}" if part == "knee" else f"{leg}_knee"


PARENTS = np.array([-1 if _parent_name(n) is None else _INDEX[_parent_name(n)]
                    for n in JOINT_NAMES], dtype=np.int64)
BONES = np.array([(PARENTS[j], j) for j in range(1, len(JOINT_NAMES))], dtype=np.int64)
PARENTS.setflags(write=False)
BONES.setflags(write=False)

BLEND = 0.04                 # blend radius k of the smooth minimum
DEFAULT_RESOLUTION = 88      # grid cells along the longest side at the default resolution
SKIN_SOFTNESS = 0.1          # width of the skinning weights' blend across a joint


# --- proportions ------------------------------------------------------------------------------

_DOG = dict(
    body_length=1.1, pelvis_radius=0.22, chest_radius=0.26,
    hip_width=0.16, hip_drop=0.06, leg_upper=0.45, leg_lower=0.42,
    leg_radius=(0.09, 0.07, 0.055), paw_radius=0.065,
    neck_base=(0.12, 0.14), neck_length=0.45, neck_angle=50.0, neck_radius=(0.15, 0.11),
    head_length=0.34, head_angle=-20.0, head_radius=(0.14, 0.07),
    tail_base=(-0.2, 0.1), tail_length=0.5, tail_angle=35.0, tail_radius=(0.06, 0.03),
    ring_tail=False, merged_front=False)

_PROPORTIONS = {
    "dog": _DOG,
    "dachshund": {**_DOG, "body_length": 1.6, "leg_upper": 0.2, "leg_lower": 0.18,
                  "leg_radius": (0.085, 0.07, 0.06), "neck_length": 0.32, "neck_angle": 40.0,
                  "head_length": 0.44, "head_radius": (0.13, 0.06), "tail_length": 0.45,
                  "tail_angle": 20.0},
    "giraffe": {**_DOG, "body_length": 1.0, "pelvis_radius": 0.2, "chest_radius": 0.25,
                "leg_upper": 0.62, "leg_lower": 0.62, "leg_radius": (0.09, 0.065, 0.05),
                "paw_radius": 0.055, "neck_length": 1.2, "neck_angle": 65.0,
                "neck_radius": (0.14, 0.07), "head_length": 0.3, "head_angle": -35.0,
                "head_radius": (0.1, 0.06), "tail_length": 0.4, "tail_angle": -60.0,
                "tail_radius": (0.035, 0.025)},
    "ring_dog": {**_DOG, "ring_tail": True},
    "merged_dog": {**_DOG, "merged_front": True},
}


def _direction(angle_degrees):
    """Unit vector in the x-z plane, ``angle_degrees`` above +x."""
    a = np.radians(angle_degrees)
    return np.array([np.cos(a), 0.0, np.sin(a)])


def _skeleton(p):
    """Rest joints (19, 3) and per-bone end radii (18, 2) from a proportions dict ``p``."""
    J = {"pelvis": np.zeros(3), "chest": np.array([p["body_length"], 0.0, 0.0])}
    J["neck"] = J["chest"] + np.array([p["neck_base"][0], 0.0, p["neck_base"][1]])
    J["head"] = J["neck"] + p["neck_length"] * _direction(p["neck_angle"])
    J["nose"] = J["head"] + p["head_length"] * _direction(p["head_angle"])
    J["tail"] = J["pelvis"] + np.array([p["tail_base"][0], 0.0, p["tail_base"][1]])
    if p["ring_tail"]:
        # up and over: the tip sinks into the back 40% of the way to the chest
        J["tail"] = np.array([-0.3, 0.0, 0.85])
        J["tail_tip"] = np.array([0.42 * p["body_length"], 0.0, 0.12])
    else:
        J["tail_tip"] = J["tail"] + p["tail_length"] * _direction(180.0 - p["tail_angle"])
    radii = {"chest": (p["pelvis_radius"], p["chest_radius"]),
             "neck": (p["chest_radius"] * 0.8, p["neck_radius"][0]),
             "head": p["neck_radius"], "nose": p["head_radius"],
             "tail": (p["tail_radius"][0] * 1.5, p["tail_radius"][0]),
             "tail_tip": p["tail_radius"]}
    if p["ring_tail"]:
        radii["tail"] = radii["tail_tip"] = (0.06, 0.06)
    r_top, r_knee, r_foot = p["leg_radius"]
    for leg in LEGS:
        front = leg.startswith("front")
        side = 1.0 if leg.endswith("left") else -1.0
        upper = f"{leg}_{'shoulder' if front else 'hip'}"
        width = 0.6 * p["hip_width"] if (front and p["merged_front"]) else p["hip_width"]
        top = J["chest" if front else "pelvis"] + np.array([0.0, side * width, -p["hip_drop"]])
        J[upper] = top
        J[f"{leg}_knee"] = top + np.array([0.0, 0.0, -p["leg_upper"]])
        J[f"{leg}_foot"] = J[f"{leg}_knee"] + np.array([0.0, 0.0, -p["leg_lower"]])
        radii[upper] = (r_top, r_top)
        radii[f"{leg}_knee"] = (r_top, r_knee)
        radii[f"{leg}_foot"] = (r_knee, r_foot)
    joints = np.array([J[n] for n in JOINT_NAMES], dtype=np.float64)
    bone_radii = np.array([radii[JOINT_NAMES[j]] for j in BONES[:, 1]], dtype=np.float64)
    return joints, bone_radii


def _primitives(p, joints, bone_radii):
    """Rounded cones of the implicit surface: ends A, B (q, 3) and radii (q, 2).

    One per bone, plus a paw at each foot (pointing forward), plus for the merged dog a
    thick cone between the two front legs that fuses them."""
    A, B, R = list(joints[BONES[:, 0]]), list(joints[BONES[:, 1]]), list(bone_radii)
    for leg in LEGS:
        foot = joints[_INDEX[f"{leg}_foot"]]
        A.append(foot)
        B.append(foot + np.array([0.08, 0.0, -0.01]))
        R.append((p["paw_radius"], p["paw_radius"] * 0.9))
    if p["merged_front"]:
        left, right = _INDEX["front_left_knee"], _INDEX["front_right_knee"]
        middle = 0.5 * (joints[left] + joints[right])
        A.append(middle + np.array([0.0, 0.0, p["leg_upper"] * 0.6]))
        B.append(middle - np.array([0.0, 0.0, p["leg_lower"] * 0.6]))
        R.append((p["leg_radius"][0] * 1.2, p["leg_radius"][2] * 1.2))
    return np.array(A), np.array(B), np.array(R, dtype=np.float64)


def _segment_parameters(P, A, B):
    """For points P (n, 3) and segments A, B (q, 3): the clamped parameter t (n, q) of the
    closest point on each segment and the distance (n, q) to it.

    Written with two matrix products (|x - a|^2 and (x - a) . (b - a) for all pairs), which is
    many times faster than forming the (n, q, 3) differences."""
    AB = B - A                                                   # (q, 3)
    length2 = np.maximum(np.einsum("ij,ij->i", AB, AB), 1e-300)
    # each value depends on its own point only (not on the chunk), so results never depend
    # on how the points were batched; coordinates are O(1), so the cancellation costs ~1e-15
    along = P @ AB.T - np.einsum("ij,ij->i", A, AB)              # (x - a) . (b - a)
    dist2 = (np.einsum("ij,ij->i", P, P)[:, None] - 2.0 * P @ A.T
             + np.einsum("ij,ij->i", A, A))                      # |x - a|^2
    t = np.clip(along / length2, 0.0, 1.0)
    closest2 = dist2 - 2.0 * t * along + t * t * length2         # |x - a - t (b - a)|^2
    return t, np.sqrt(np.maximum(closest2, 0.0))


def _field(P, A, B, R, chunk=200_000):
    """The smooth-minimum implicit function (n,) at points P (n, 3); negative inside."""
    f = np.empty(len(P))
    for s in range(0, len(P), chunk):
        t, dist = _segment_parameters(P[s:s + chunk], A, B)
        d = dist - (R[:, 0] + t * (R[:, 1] - R[:, 0]))           # rounded-cone distances (n, q)
        m = d.min(axis=1)
        # -k log sum exp(-d/k), shifted by the minimum so that nothing overflows
        f[s:s + chunk] = m - BLEND * np.log(np.exp(-(d - m[:, None]) / BLEND).sum(axis=1))
    return f


# --- meshing --------------------------------------------------------------------------------

def _grid(lo, hi, resolution):
    """Grid corners (nx*ny*nz, 3) with x fastest (igl's order), the counts and the spacing."""
    h = float((hi - lo).max()) / resolution
    counts = np.ceil((hi - lo) / h).astype(int) + 3            # a spare cell on every side
    start = 0.5 * (lo + hi) - 0.5 * h * (counts - 1)
    x, y, z = (start[i] + h * np.arange(counts[i]) for i in range(3))
    Z, Y, X = np.meshgrid(z, y, x, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel(), Z.ravel()]), counts, h


def _clean(V, F):
    """The largest connected piece of (V, F), unused vertices dropped, faces outward."""
    V, F = largest_component(V, F)
    if signed_volume(V, F) < 0:
        F = F[:, ::-1]
    return np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.int64)


def _field_on_grid(G, counts, h, A, B, R, stride=4):
    """The implicit function at the grid corners G (nx*ny*nz, 3), coarse to fine.

    The function changes by at most about |x - y| between two points (it is a smooth
    minimum of distance-like functions whose slopes stay below 1.1), so a corner whose
    nearest corner of the ``stride`` times coarser grid has a value farther than ``2 stride h``
    from 0 has that value's sign, and only the sign matters there: marching cubes interpolates
    along the edges where the sign changes, and both ends of such an edge lie within h of the
    surface, where every value is computed exactly. The surface is the same as from the
    full evaluation (the tests compare them), a few times faster on fine grids."""
    nx, ny, nz = (int(n) for n in counts)
    grid = G.reshape(nz, ny, nx, 3)
    pick = [np.unique(np.r_[np.arange(0, n, stride), n - 1]) for n in (nz, ny, nx)]
    coarse = _field(grid[np.ix_(*pick)].reshape(-1, 3), A, B, R).reshape([len(p) for p in pick])
    # index of the nearest coarse sample along each axis, for every fine index
    nearest = [np.abs(np.arange(n)[:, None] - p[None, :]).argmin(axis=1) for n, p in zip((nz, ny, nx), pick)]
    S = coarse[np.ix_(*nearest)].ravel()
    near = np.abs(S) <= 2 * stride * h
    S[near] = _field(G[near], A, B, R)
    return S


def _marching_cubes(A, B, R, resolution, coarse_from=50_000):
    """Closed triangle surface of {f = 0}: V (n, 3) float64, F (k, 3) int64, and spacing h.

    Grids of at least ``coarse_from`` corners are evaluated coarse to fine (None: never)."""
    import igl

    pad = R.max() + 2 * BLEND
    lo = np.minimum(A, B).min(axis=0) - pad
    hi = np.maximum(A, B).max(axis=0) + pad
    G, counts, h = _grid(lo, hi, resolution)
    coarse = coarse_from is not None and len(G) >= coarse_from
    S = _field_on_grid(G, counts, h, A, B, R) if coarse else _field(G, A, B, R)
    # a grid value of exactly 0 (or nearly) would put a vertex on a grid corner shared by
    # several cubes and make zero-area triangles: keep every value at least 1e-3 h from 0
    tiny = 1e-3 * h
    S = np.where(np.abs(S) < tiny, np.where(S < 0, -tiny, tiny), S)
    V, F, _ = igl.marching_cubes(S, G, int(counts[0]), int(counts[1]), int(counts[2]), 0.0)
    return V, F, h


@functools.lru_cache(maxsize=32)
def _build(name, resolution):
    """Everything about one creature, computed once per (name, resolution)."""
    if name not in _PROPORTIONS:
        raise CageError(f"no creature named {name!r}; choose one of {list(CREATURES)}.")
    if not isinstance(resolution, (int, np.integer)) or not 16 <= resolution <= 1000:
        raise CageError(f"resolution must be an integer from 16 to 1000 (grid cells along the "
                        f"longest side), got {resolution!r}.")
    p = _PROPORTIONS[name]
    joints, bone_radii = _skeleton(p)
    A, B, R = _primitives(p, joints, bone_radii)
    V, F, h = _marching_cubes(A, B, R, int(resolution))
    V, F = _clean(V, F)
    data = dict(name=name, V=V, F=F, joints=joints, parents=np.array(PARENTS),
                joint_names=JOINT_NAMES, bones=np.array(BONES), radii=bone_radii,
                primitives=(A, B, R), blend=BLEND, spacing=h, resolution=int(resolution))
    for value in data.values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return data


def _copy(value):
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, tuple):
        return tuple(_copy(v) for v in value)
    return value


def _as_creature(c):
    """A creature dict (as returned by :func:`creature`) from a dict or a name."""
    if isinstance(c, str):
        return creature(c)
    if not isinstance(c, dict) or not {"joints", "bones", "radii", "V"} <= set(c):
        raise CageError("expected a creature: a name from CREATURES or the dict creature(name) "
                        f"returns, got {type(c).__name__}.")
    return c


# --- the creatures ----------------------------------------------------------------------------

def creature(name, resolution=DEFAULT_RESOLUTION):
    """One generated quadruped: its surface, skeleton and radii.

    Parameters
    ----------
    name : str
        One of :data:`CREATURES`.
    resolution : int
        Grid cells of the marching cubes along the creature's longest side. The default (88)
        gives 3,000-8,000 vertices; the vertex count grows like ``resolution**2``
        (:func:`resolution_for`; 205 gives 30,000 on the dog).

    Returns
    -------
    dict with
        "name" : str
        "V" : (n, 3) float64, "F" : (k, 3) int64
            Closed, manifold, outward, one piece, no self-intersection.
        "joints" : (19, 3) float64
            Rest joint positions, in the order of :data:`JOINT_NAMES`.
        "parents" : (19,) int64
            Parent joint of each joint, -1 for the root (the pelvis).
        "joint_names" : tuple of 19 str, the same in every creature.
        "bones" : (18, 2) int64
            (parent joint, child joint) of each bone, the same in every creature.
        "radii" : (18, 2) float64
            Radius of the bone's rounded cone at its parent end and at its child end.
        "primitives" : tuple (A (q, 3), B (q, 3), R (q, 2))
            Every rounded cone of the implicit surface (the bones', then paws, ...).
        "blend" : float
            Blend radius of the smooth minimum.
        "spacing" : float
            Grid spacing of the marching cubes.
        "resolution" : int

    Every array is a fresh copy (the cached originals stay untouched).
    """
    return {key: _copy(value) for key, value in _build(name, resolution).items()}


def resolution_for(name, vertices):
    """The resolution (int) that gives about ``vertices`` surface vertices for creature
    ``name``: the count grows like the square of the resolution, measured from the default.

    >>> creature("dog", resolution=resolution_for("dog", 30_000))["V"].shape[0] // 1000
    30
    """
    if not vertices > 0:
        raise ValueError(f"vertices must be positive, got {vertices!r}.")
    default = len(_build(name, DEFAULT_RESOLUTION)["V"])
    return int(round(DEFAULT_RESOLUTION * np.sqrt(vertices / default)))


def implicit_field(c, P):
    """The creature's implicit function at points P (n, 3): (n,) float64, negative inside.

    It is the smooth minimum, with blend radius :data:`BLEND`, of the rounded cones'
    distance-like functions ``|x - closest point on the axis| - radius there``."""
    A, B, R = _as_creature(c)["primitives"]
    return _field(as_points(P), A, B, R)


def creature_volume(name, resolution=DEFAULT_RESOLUTION):
    """The creature as a tetrahedral mesh of the inside of its surface.

    Made by TetGen (``igl.copyleft.tetgen.tetrahedralize``, flags ``pq1.5YQ``): a constrained
    tetrahedralisation that keeps the surface's triangles as faces (``Y``), with a radius-edge
    quality bound of 1.5 (``q1.5``) that adds points inside. Its boundary is the surface of
    :func:`creature`, so both enclose the same volume up to rounding; its first ``len(V)``
    vertices are the surface's vertices.

    Returns
    -------
    V : (n, 3) float64, T : (k, 4) int64
        Every tetrahedron has a positive volume ``det[b - a, c - a, d - a] / 6``.
    """
    return _copy(_volume(name, resolution))


@functools.lru_cache(maxsize=8)
def _volume(name, resolution):
    import igl.copyleft.tetgen

    c = _build(name, resolution)
    out = igl.copyleft.tetgen.tetrahedralize(c["V"], c["F"], flags="pq1.5YQ")
    TV, TT = np.asarray(out[0], dtype=np.float64), np.asarray(out[1], dtype=np.int64)
    if len(TT) == 0 or not np.array_equal(TV[:len(c["V"])], c["V"]):
        raise CageError(f"TetGen could not mesh the inside of {name!r}.")
    negative = tet_volumes(TV, TT) < 0
    TT[negative] = TT[negative][:, [0, 2, 1, 3]]
    TV.setflags(write=False)
    TT.setflags(write=False)
    return TV, TT


def tet_volumes(V, T):
    """Signed volumes (k,) of tetrahedra T (k, 4) over vertices V (n, 3)."""
    a, b, c, d = (V[T[:, i]] for i in range(4))
    return np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) / 6.0


def creature_points(name, count, seed=0):
    """``count`` points inside the creature, uniform in its volume: (count, 3) float64.

    Rejection sampling in the bounding box (``numpy.random.default_rng(seed)``), keeping the
    points where the implicit function is below ``-spacing`` (one grid cell inside its zero
    level, so that they are inside the marching-cubes surface too). The same seed gives the
    same points."""
    if not isinstance(count, (int, np.integer)) or count < 0:
        raise ValueError(f"count must be a non-negative integer, got {count!r}.")
    c = _build(name, DEFAULT_RESOLUTION)
    lo, hi = c["V"].min(axis=0), c["V"].max(axis=0)
    rng = np.random.default_rng(seed)
    found, total = [], 0
    while total < count:
        X = lo + (hi - lo) * rng.random((max(4 * count, 1000), 3))
        X = X[implicit_field(c, X) < -c["spacing"]]
        found.append(X)
        total += len(X)
    return np.concatenate(found)[:count] if count else np.zeros((0, 3))


# --- skinning -------------------------------------------------------------------------------

def skinning_weights(c, P):
    """Linear-blend-skinning weights (n, b) of points P (n, 3) on the creature's bones.

    A softmax of the distances to the bones' rounded cones:
    ``w_b(x) ~ exp(-(d_b(x) - r_b(x)) / SKIN_SOFTNESS)``, normalised to sum 1, where ``d_b``
    is the distance from ``x`` to bone ``b`` (a segment) and ``r_b`` the cone's radius at the
    closest point, so ``d_b - r_b`` is about the distance to that bone's part of the surface
    (negative inside it). Smooth in ``x``, near 1 inside one limb, half and half across a
    joint, and the blend is ``SKIN_SOFTNESS`` = 0.1 wide: sharper weights fold the inside
    of a bent limb (tetrahedra of :func:`creature_volume` turn inside out), softer ones let a
    short leg's foot follow the body."""
    c = _as_creature(c)
    P = as_points(P)
    A, B = c["joints"][c["bones"][:, 0]], c["joints"][c["bones"][:, 1]]
    R = c["radii"]
    W = np.empty((len(P), len(A)))
    for s in range(0, len(P), 100_000):
        t, dist = _segment_parameters(P[s:s + 100_000], A, B)
        score = -(dist - (R[:, 0] + t * (R[:, 1] - R[:, 0]))) / SKIN_SOFTNESS
        w = np.exp(score - score.max(axis=1, keepdims=True))
        W[s:s + 100_000] = w / w.sum(axis=1, keepdims=True)
    return W


def _rotation(R, joint):
    R = np.asarray(R, dtype=np.float64)
    if R.shape != (3, 3) or not np.isfinite(R).all():
        raise CageError(f"the rotation of joint {joint!r} must be a finite (3, 3) array, "
                        f"got shape {R.shape}.")
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
        raise CageError(f"the matrix given for joint {joint!r} is not a rotation "
                        "(R^T R = I, det R = 1).")
    return R


def _rot(axis, degrees):
    """Rotation by ``degrees`` about the coordinate axis "x", "y" or "z" (right-handed)."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def _legs(front_upper, front_knee, hind_upper, hind_knee):
    """Rotations about y of the four legs, the same on the left and the right (so the merged
    front legs move as one). Positive angles swing a foot backwards (-x)."""
    out = {}
    for side in ("left", "right"):
        out[f"front_{side}_shoulder"] = _rot("y", front_upper)
        out[f"front_{side}_knee"] = _rot("y", front_knee)
        out[f"hind_{side}_hip"] = _rot("y", hind_upper)
        out[f"hind_{side}_knee"] = _rot("y", hind_knee)
    return out


def pose_rotations(name):
    """The local joint rotations of the named pose: dict {joint name: (3, 3)}.

    Rotations about the y axis (the creature's left); a positive angle turns +x (forwards)
    towards -z (down), i.e. swings a hanging foot backwards:

    * "rest": none;
    * "bent_legs": front legs 25 degrees back at the shoulder and 50 degrees forward at the
      knee, hind legs 25 degrees forward at the hip and 50 degrees back at the knee (a crouch);
    * "raised_neck": the neck 30 degrees up, the head 20 degrees down (it keeps looking ahead);
    * "gallop": front legs 35 degrees forward, knees 15 degrees; hind legs 35 degrees back,
      knees 15 degrees; head 10 degrees down (stretched out, as in a gallop's flight).
    """
    if name == "rest":
        return {}
    if name == "bent_legs":
        return _legs(25.0, -50.0, -25.0, 50.0)
    if name == "raised_neck":
        return {"neck": _rot("y", -30.0), "head": _rot("y", 20.0)}
    if name == "gallop":
        return {**_legs(-35.0, 15.0, 35.0, -15.0), "head": _rot("y", 10.0)}
    raise CageError(f"no pose named {name!r}; choose one of {list(POSES)} or give a dict "
                    "{joint name: (3, 3) rotation}.")


def bone_transforms(c, rotations, translation=None):
    """Forward kinematics: the rigid motion of every bone, x -> M[b] x + t[b].

    Joint j's world rotation is its parent's times its local rotation, ``W_j = W_parent R_j``
    (R_j in the rest pose's axes, identity when not given); joint j moves to
    ``p_parent' + W_parent (p_j - p_parent)``. Bone (parent, child) moves with its parent
    joint's frame: ``x -> p_parent' + W_parent (x - p_parent)``. ``translation`` (3,) moves
    the root.

    Returns
    -------
    M : (b, 3, 3) float64, t : (b, 3) float64, joints : (j, 3) float64 posed joint positions.
    """
    c = _as_creature(c)
    unknown = sorted(set(rotations) - set(JOINT_NAMES))
    if unknown:
        raise CageError(f"unknown joint name(s) {unknown}; the joints are {list(JOINT_NAMES)}.")
    J, parents = c["joints"], c["parents"]
    W = np.empty((len(J), 3, 3))
    posed = np.empty_like(J)
    for j, name in enumerate(JOINT_NAMES):           # parents come before their children
        R = _rotation(rotations[name], name) if name in rotations else np.eye(3)
        p = parents[j]
        if p < 0:
            W[j] = R
            posed[j] = J[j] if translation is None else J[j] + as_points([translation])[0]
        else:
            W[j] = W[p] @ R
            posed[j] = posed[p] + W[p] @ (J[j] - J[p])
    top = c["bones"][:, 0]
    M = W[top]
    t = posed[top] - np.einsum("bij,bj->bi", M, J[top])
    return M, t, posed


def pose(c, pose, points=None, translation=None):
    """Linear blend skinning of the creature (or of given points) into a pose.

    ``x' = sum_b w_b(x) (M_b x + t_b)`` with the weights of :func:`skinning_weights` and the
    bone motions of :func:`bone_transforms`. The rest pose gives back the points (to
    rounding); a rotation of the root (and ``translation``) moves everything rigidly.

    Parameters
    ----------
    c : dict from :func:`creature`, or a creature name
    pose : str or dict
        A name from :data:`POSES`, or {joint name: (3, 3) local rotation}.
    points : array_like (n, 3), optional
        Points to move (e.g. the vertices of :func:`creature_volume`); default the surface's
        vertices ``c["V"]``, whose triangles ``c["F"]`` stay the same.
    translation : array_like (3,), optional
        Added to the root's position.

    Returns
    -------
    (n, 3) float64
    """
    c = _as_creature(c)
    rotations = pose_rotations(pose) if isinstance(pose, str) else pose
    if not isinstance(rotations, dict):
        raise CageError(f"pose must be a name from {list(POSES)} or a dict, got "
                        f"{type(pose).__name__}.")
    P = c["V"] if points is None else as_points(points, "points")
    M, t, _ = bone_transforms(c, rotations, translation)
    w = skinning_weights(c, P)
    blended = np.einsum("nb,bij->nij", w, M)
    return np.einsum("nij,nj->ni", blended, P) + w @ t


# --- points on the bones ----------------------------------------------------------------------

def bone_samples(c, per_bone):
    """Points on the creature's bones (near its medial axis), with their labels.

    Bone b gets the points at t = (i + 1/2) / per_bone, i = 0 .. per_bone - 1, between its
    parent joint (t = 0) and child joint (t = 1).

    Returns
    -------
    points : (b * per_bone, 3) float64
    labels : (b * per_bone, 2) float64, rows (bone index, t) with t in (0, 1).
    """
    if not isinstance(per_bone, (int, np.integer)) or per_bone < 1:
        raise ValueError(f"per_bone must be a positive integer, got {per_bone!r}.")
    c = _as_creature(c)
    t = (np.arange(per_bone) + 0.5) / per_bone
    labels = np.column_stack([np.repeat(np.arange(len(c["bones"])), per_bone),
                              np.tile(t, len(c["bones"]))]).astype(np.float64)
    return at_labels(c, labels), labels


def at_labels(c, labels):
    """The points (k, 3) with labels (k, 2) = (bone index, t) on creature c's bones:
    ``joints[parent] + t (joints[child] - joints[parent])``. Since every creature has the same
    bones, ``at_labels(target, bone_samples(source, n)[1])`` are the target's points that
    correspond to the source's samples (left is +y on both)."""
    c = _as_creature(c)
    labels = np.asarray(labels, dtype=np.float64)
    nb = len(c["bones"])
    if labels.ndim != 2 or labels.shape[1] != 2:
        raise ValueError(f"labels must have shape (k, 2) (bone, t), got {labels.shape}.")
    b = labels[:, 0]
    if not np.isfinite(labels).all() or (b != np.round(b)).any() or (b < 0).any() or (b >= nb).any():
        raise ValueError(f"label bones must be integers from 0 to {nb - 1}.")
    t = labels[:, 1:]
    if (t < 0).any() or (t > 1).any():
        raise ValueError("label parameters t must lie in [0, 1].")
    ends = c["joints"][c["bones"][b.astype(np.int64)]]          # (k, 2, 3)
    return ends[:, 0] + t * (ends[:, 1] - ends[:, 0])


# --- cages ----------------------------------------------------------------------------------

def _cage_path(name):
    return os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data",
                        f"{name}_cage.obj")


def creature_cage(name):
    """The shipped automatic cage of a creature (``cagelab/data/<name>_cage.obj``, made by
    ``python -m cagelab.geometry.creatures``): V_cage (m, 3) float64, F_cage (t, 3) int64."""
    from cagelab.geometry.meshes import read_mesh

    if name not in CREATURES:
        raise CageError(f"no creature named {name!r}; choose one of {list(CREATURES)}.")
    return read_mesh(_cage_path(name))


def main(argv=None):
    """Regenerate the creatures' cages into cagelab/data/ with autocage.automatic_cage."""
    from cagelab.geometry.autocage import automatic_cage
    from cagelab.geometry.meshes import write_mesh

    names = list(argv) if argv else list(CREATURES)
    for name in names:
        start = time.perf_counter()
        c = creature(name)
        built = time.perf_counter() - start
        start = time.perf_counter()
        Vc, Fc, offset = automatic_cage(c["V"], c["F"], target_faces=200, verbose=True)
        seconds = time.perf_counter() - start
        write_mesh(_cage_path(name), Vc, Fc,
                   comment=f"Cage of the creature {name!r}, made by "
                           f"`python -m cagelab.geometry.creatures`\n"
                           f"automatic_cage(target_faces=200, grid=60): offset {offset} of the "
                           f"diagonal\n{len(Vc)} vertices, {len(Fc)} triangles")
        print(f"{name}: {len(c['V'])} vertices, {len(c['F'])} triangles (built in {built:.2f} s); "
              f"cage {len(Fc)} triangles, offset {offset}, {seconds:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
