"""What the chapter 6 tests share: the bar and its cage as source, a longer bar and the ant
as targets, analytic poses (rigid motions, stretches, a bend whose rotations are known), and
a cache of the implementation's precomputations (they cost a second; each test that needs
one computes it inside its own body, so a missing exercise fails that test, not a fixture).
"""
from __future__ import annotations

import numpy as np

from cagelab.geometry import shapes
from cagelab.geometry.meshes import load_cage, load_mesh
from cagelab.grading.checks import call, check_shape

from ..conftest import inside_points
from ..vhm.test_vhm_rotation import random_rotations

#: The target bar is the source bar stretched along x by this factor (a "dachshund").
STRETCH = np.array([1.6, 1.0, 1.0])

#: The bend of the tests.
CURVATURE = 0.6


def size(V):
    return float(np.linalg.norm(np.max(V, 0) - np.min(V, 0)))


def bar():
    """The bar mesh (1666 vertices) and its 144-triangle cage."""
    V, F = load_mesh("bar")
    Vc, Fc = load_cage("bar")
    return V, F, Vc, Fc


def axis_points(count=13, half_length=1.8):
    """Points on the bar's axis (y = z = 0), the centre first (the anchor), then outwards."""
    x = np.linspace(-half_length, half_length, count)
    x = x[np.argsort(np.abs(x), kind="stable")]
    return np.column_stack([x, np.zeros(count), np.zeros(count)])


def bend(P, curvature):
    """The bar bent in the x-z plane around the y axis: the axis (y = z = 0) onto a circle of
    radius 1 / curvature, cross-sections kept rigid. At axis point x the map's Jacobian is the
    rotation :func:`bend_rotation` (curvature x); off the axis it also stretches by
    ``1 + curvature z`` along the circle."""
    x, y, z = np.asarray(P, dtype=float).T
    rho = 1.0 / curvature
    angle = curvature * x
    return np.column_stack([(rho + z) * np.sin(angle), y, (rho + z) * np.cos(angle) - rho])


def bend_rotation(angle):
    """Rotations (k, 3, 3) about y by the angles (k,): x towards -z for positive angles."""
    c, s = np.cos(angle), np.sin(angle)
    z, o = np.zeros_like(angle), np.ones_like(angle)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def rigid_motion(seed):
    """A rotation (3, 3) by a sizeable angle and a translation (3,)."""
    rng = np.random.default_rng(seed)
    return random_rotations(rng, 1)[0], rng.normal(size=3)


def is_rotation_error(R):
    """max over k of |R^T R - I| and |det R - 1| (k,)."""
    RtR = np.einsum("kba,kbc->kac", R, R)
    return np.maximum(np.abs(RtR - np.eye(3)).reshape(len(R), -1).max(1), np.abs(np.linalg.det(R) - 1))


_CACHE = {}


def cached(impl, key, make):
    """``make()`` once per implementation and key (the same worker serves every test)."""
    k = (id(impl), key)
    if k not in _CACHE:
        _CACHE[k] = make()
    return _CACHE[k]


def bar_source(impl):
    """``prepare_source`` of the bar with its axis points as rigid points."""
    V, F, Vc, Fc = bar()
    return cached(impl, "bar source", lambda: call(impl.transfer.prepare_source, Vc, Fc, V, axis_points()))


def long_bar():
    """The target: the bar and its cage stretched by STRETCH, and the axis points that
    correspond to the source's."""
    V, F, Vc, Fc = bar()
    return V * STRETCH, F, Vc * STRETCH, Fc, axis_points() * STRETCH


def long_bar_target(impl):
    _, _, Vc, Fc, points = long_bar()
    return cached(impl, "long bar target", lambda: call(impl.transfer.prepare_target, Vc, Fc, points))


def ant_target(impl, offset=(0.0, 0.0, 0.0)):
    """The ant's cage (moved by ``offset``) with 13 points inside it as the corresponding
    points (any points inside serve the identity and rigid motions)."""
    Vc, Fc = load_cage("ant")
    Vc = Vc + np.asarray(offset)
    points = inside_points(Vc, Fc, 13, seed=3, gap=0.01)
    target = cached(impl, ("ant target", tuple(offset)), lambda: call(impl.transfer.prepare_target, Vc, Fc, points))
    return target, Vc, Fc, points


def fit(impl, source, V_posed):
    A, B, error = call(impl.transfer.fit_source, source, V_posed)
    state = source["vhm"]
    check_shape("fit_source(...): A", A, (len(state["V"]), 3))
    check_shape("fit_source(...): B", B, (len(state["F"]), 3))
    return A, B, float(error)


def transfer(impl, source, target, A, B):
    At, Bt = call(impl.transfer.transfer, source, target, A, B)
    state = target["vhm"]
    check_shape("transfer(...): A_target", At, (len(state["V"]), 3))
    check_shape("transfer(...): B_target", Bt, (len(state["F"]), 3))
    return At, Bt


def mapped(impl, P, V, F, A, B):
    """Points P moved by the map (A, B) of the cage (V, F), with the implementation's own
    chapter 4 coordinates."""
    phi, psi = call(impl.green.green_coordinates, P, V, F)
    return phi @ A + psi @ B


def box_mesh(lo, hi):
    """A closed outward box surface, as a shape."""
    return shapes.box_cage(lo, hi)
