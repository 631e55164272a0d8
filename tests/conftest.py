"""Shared test data: the course's cages and their hard points.

The implementation under test comes from the ``impl`` fixture of the autograder plugin
(``--impl DIR``); nothing here imports solutions/ or exercises/ directly.
"""
from __future__ import annotations

import numpy as np
import pytest

from cagelab import shapes
from cagelab.geometry import winding_number
from cagelab.meshes import load_cage


def course_cages():
    """{name: (V, F)}: convex (box, subdivided bar box, tetrahedron), non-convex (L, notched
    box) and the ant's cage."""
    cages = {
        "box": shapes.box_cage(),
        "bar": shapes.grid_box_cage((0, 0, 0), (4, 1, 1), (4, 1, 1)),
        "tetrahedron": shapes.tetrahedron_cage(),
        "L": shapes.l_cage(),
        "notched": shapes.notched_box_cage(),
        "ant": load_cage("ant"),
    }
    return cages


CAGES = course_cages()


def triangle_corners(V, F):
    """(t, 3, 3): the corners of every cage triangle."""
    return V[F]


def face_normals(V, F):
    """(t, 3) unit normals, outward for counter-clockwise faces."""
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    N = np.cross(B - A, C - A)
    return N / np.linalg.norm(N, axis=1, keepdims=True)


def inside_points(V, F, n, seed=0, gap=1e-3):
    """n points strictly inside the cage (rejection sampling with the generalised winding
    number, an independent solid-angle sum), at least ``gap`` times the size away from
    every face's plane."""
    rng = np.random.default_rng(seed)
    lo, hi = V.min(0), V.max(0)
    out = []
    while sum(len(o) for o in out) < n:
        P = rng.uniform(lo, hi, size=(4 * n, 3))
        keep = (np.abs(winding_number(P, V, F) - 1) < 1e-6) & (distance_to_planes(P, V, F) > gap * np.linalg.norm(hi - lo))
        out.append(P[keep])
    return np.concatenate(out)[:n]


def outside_points(V, F, n, seed=1, gap=1e-3):
    """n points outside the cage, up to one cage size away, at least ``gap`` times the size
    from every face's plane."""
    rng = np.random.default_rng(seed)
    lo, hi = V.min(0), V.max(0)
    size = hi - lo
    out = []
    while sum(len(o) for o in out) < n:
        P = rng.uniform(lo - size, hi + size, size=(4 * n, 3))
        keep = (np.abs(winding_number(P, V, F)) < 1e-6) & (distance_to_planes(P, V, F) > gap * np.linalg.norm(size))
        out.append(P[keep])
    return np.concatenate(out)[:n]


def distance_to_planes(P, V, F):
    """(n,) distance from each point to the nearest plane of a cage face."""
    N = face_normals(V, F)
    return np.abs(np.einsum("ntk,tk->nt", P[:, None, :] - V[F[:, 0]][None], N)).min(axis=1)


@pytest.fixture(params=list(CAGES), scope="module")
def cage(request):
    """(name, V, F) for every course cage."""
    V, F = CAGES[request.param]
    return request.param, V, F
