"""Shared pieces of chapter 2's tests: the test's own (slow, independent) view of the grid,
and a cache of harmonic coordinates so that several tests share one solve."""
from __future__ import annotations

import igl
import numpy as np

from cagelab.grading.checks import call, check_shape
from cagelab.geometry.inside import winding_number

from ..conftest import CAGES
from ..conftest import each_cage as shared_each_cage

OUTSIDE, INSIDE, BOUNDARY = 0, 1, 2
SQRT3 = np.sqrt(3.0)


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


def rotated(V, seed=4):
    """V turned by a fixed random rotation: a cage whose faces do not line up with the grid
    (on axis-aligned cages the grid's nodes fall on the faces and the discretisation error
    of linear reproduction vanishes)."""
    Q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return V @ Q.T


def _make_cages():
    """{name: (V, F)}: the course cages plus rotated copies of the L and the notched box."""
    cages = dict(CAGES)
    cages["rotated L"] = (rotated(CAGES["L"][0]), CAGES["L"][1])
    cages["rotated notched"] = (rotated(CAGES["notched"][0]), CAGES["notched"][1])
    return cages


TEST_CAGES = _make_cages()


def each_cage(names, test):
    """Run ``test(name, V, F)`` for the named cages of ``TEST_CAGES``; name the cage in a
    failure."""
    shared_each_cage(test, names, cages=TEST_CAGES)


def distances(X, V, F):
    """Distances (k,) of points X to the cage and the closest points (k, 3), by libigl
    (independent of the code under test)."""
    d2, _, Y = igl.point_mesh_squared_distance(np.asarray(X, float), V, F)
    return np.sqrt(d2), Y


def grid_nodes(impl, V, resolution, margin=2):
    """The grid of ``make_grid`` (given code) and the positions (N, 3) of its nodes."""
    origin, h, shape = impl.harmonic.make_grid(V, resolution, margin)
    ijk = np.stack(np.unravel_index(np.arange(int(np.prod(shape))), shape), axis=1)
    return origin, h, shape, origin + h * ijk


def reference_labels(V, F, X, h, shape):
    """The labels the spec defines, the slow way: winding number and distance of every node."""
    w = winding_number(X, V, F)
    d, _ = distances(X, V, F)
    on_cage = d <= 1e-12 * size(V)
    labels = np.full(len(X), OUTSIDE, dtype=np.int8)
    labels[(w > 0.5) & ~on_cage] = INSIDE
    labels[((w <= 0.5) | on_cage) & (d <= SQRT3 * h * (1 + 1e-9))] = BOUNDARY
    return labels.reshape(shape), w.reshape(shape), d.reshape(shape)


def hat_functions(X, V, F):
    """(k, m) hat functions of the cage at its closest points to X (libigl's closest point
    and face, then that face's barycentric coordinates)."""
    _, face, Y = igl.point_mesh_squared_distance(np.asarray(X, float), V, F)
    A, B, C = (V[F[face, k]] for k in range(3))
    b = igl.barycentric_coordinates(Y, A, B, C)
    H = np.zeros((len(X), len(V)))
    np.add.at(H, (np.arange(len(X))[:, None], F[face]), b)
    return H


def on_cage_points(V, F, seed=3):
    """Points on the cage: its vertices, points of its edges, points of its faces."""
    rng = np.random.default_rng(seed)
    s = rng.uniform(0.05, 0.95, size=len(F))
    edges = (1 - s)[:, None] * V[F[:, 0]] + s[:, None] * V[F[:, 1]]
    faces = np.einsum("tk,tkx->tx", rng.dirichlet([1, 1, 1], size=len(F)), V[F])
    return np.vstack([V, edges, faces])


_CACHE = {}


def hc(impl, name, P, resolution, key=None, **options):
    """harmonic_coordinates of P in the named cage (options: e.g. order), checked for shape,
    cached by key."""
    V, F = TEST_CAGES[name]
    cache_key = (id(impl), name, resolution, key, tuple(sorted(options.items())))
    if key is None or cache_key not in _CACHE:
        W = call(impl.harmonic.harmonic_coordinates, P, V, F, resolution=resolution, **options)
        check_shape(f"harmonic_coordinates(P {np.shape(P)}, V {V.shape}, F {F.shape})", W,
                    (len(P), len(V)))
        if key is None:
            return W
        _CACHE[cache_key] = W
    return _CACHE[cache_key]


def first_crossings(X0, X1, V, F):
    """The test's own segment-cage intersection, every segment against every triangle
    (Cramer's rule on [e1, e2, -d]): for segments X0 (k, 3) -> X1 (k, 3), the parameter
    tau (k,) of the crossing nearest X0 (infinity if none) and the hat functions (k, m)
    there."""
    T = V[F]
    A, e1, e2 = T[None, :, 0], T[None, :, 1] - T[None, :, 0], T[None, :, 2] - T[None, :, 0]
    d, o = (X1 - X0)[:, None], X0[:, None] - A
    M = np.stack(np.broadcast_arrays(e1, e2, -d), axis=-1)                # (k, t, 3, 3)
    det = np.linalg.det(M)
    ok = np.abs(det) > 1e-14
    sol = np.linalg.solve(np.where(ok[..., None, None], M, np.eye(3)), o[..., None])[..., 0]
    u, v, tau = sol[..., 0], sol[..., 1], sol[..., 2]
    slack = 1e-9
    hit = ok & (u >= -slack) & (v >= -slack) & (u + v <= 1 + slack) & (tau >= -slack) & (tau <= 1 + slack)
    tau = np.where(hit, tau, np.inf)
    face = tau.argmin(axis=1)
    rows = np.arange(len(X0))
    b = np.clip(np.stack([1 - u - v, u, v], -1)[rows, face], 0, None)
    b /= b.sum(axis=1, keepdims=True)
    H = np.zeros((len(X0), len(V)))
    np.add.at(H, (rows[:, None], F[face]), b)
    return tau[rows, face], H


def cut_edges(V, F, labels, origin, h):
    """The test's view of the Shortley-Weller cuts: for every grid edge from an INSIDE node
    to a BOUNDARY node, its row (the INSIDE node's rank), theta (cells) and the hat
    functions (k, m) at the crossing."""
    shape = labels.shape
    inside = np.flatnonzero(labels == INSIDE)
    ijk = np.stack(np.unravel_index(inside, shape), axis=1)
    rows, X0, X1 = [], [], []
    for step in np.vstack([np.eye(3, dtype=int), -np.eye(3, dtype=int)]):
        cut = labels[tuple((ijk + step).T)] == BOUNDARY
        rows.append(np.flatnonzero(cut))
        X0.append(origin + h * ijk[cut])
        X1.append(origin + h * (ijk[cut] + step))
    theta, H = first_crossings(np.vstack(X0), np.vstack(X1), V, F)
    return np.concatenate(rows), theta, H
