"""Shared test data: the course's cages and their hard points.

The implementation under test comes from the ``impl`` fixture of the autograder plugin
(``--impl DIR``); nothing here imports solutions/ or exercises/ directly.
"""
from __future__ import annotations

import importlib
import importlib.util

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from cagelab.geometry import shapes
from cagelab.grading.exercises import ROOT
from cagelab.geometry.inside import winding_number
from cagelab.geometry.meshes import load_cage
from cagelab.geometry.validate import CageError
from cagelab.grading.checks import PropertyFailure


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


def each_cage(test, names=None, cages=None):
    """Run ``test(name, V, F)`` on every cage of ``cages`` (default the course cages
    ``CAGES``), or on those named; name the cage in a failure."""
    cages = CAGES if cages is None else cages
    for name in names or cages:
        V, F = cages[name]
        try:
            test(name, V, F)
        except PropertyFailure as e:
            raise PropertyFailure(f"[{name} cage] {e}") from None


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
    for _ in _attempts(out, n, "inside", gap):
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
    for _ in _attempts(out, n, "outside", gap):
        P = rng.uniform(lo - size, hi + size, size=(4 * n, 3))
        keep = (np.abs(winding_number(P, V, F)) < 1e-6) & (distance_to_planes(P, V, F) > gap * np.linalg.norm(size))
        out.append(P[keep])
    return np.concatenate(out)[:n]


def _attempts(found, n, where, gap, candidates=200_000):
    """Rounds of rejection sampling (4 n candidates each) until ``found`` (a list of arrays)
    holds n points; a clear error instead of an endless loop when the gap leaves no room
    (after about ``candidates`` candidates, at least 200 rounds)."""
    for _ in range(max(200, candidates // (4 * n))):
        if sum(len(f) for f in found) >= n:
            return
        yield
    if sum(len(f) for f in found) >= n:
        return
    raise RuntimeError(f"found only {sum(len(f) for f in found)} of {n} points {where} the cage "
                       f"at {gap:g} of its size from every face's plane: choose a smaller gap")


def distance_to_planes(P, V, F):
    """(n,) distance from each point to the nearest plane of a cage face."""
    N = face_normals(V, F)
    return np.abs(np.einsum("ntk,tk->nt", P[:, None, :] - V[F[:, 0]][None], N)).min(axis=1)


def compiled(module, function):
    """``cagelab.fast.<module>.<function>``, the course's compiled reference, for tests that
    compare with another chapter's coordinates. The students' copy of the course leaves
    ``cagelab/fast/`` out: there the test is skipped, saying it runs at grading."""
    try:
        loaded = importlib.import_module(f"cagelab.fast.{module}")
    except ImportError:
        pytest.skip(f"compares with the course's compiled {module} (cagelab.fast), which your copy "
                    "of the course leaves out: this check runs when your work is graded")
    return getattr(loaded, function)


def mean_value_coordinates_fast(P, V, F):
    """Chapter 1's compiled MVC (see :func:`compiled`)."""
    return compiled("mvc", "mean_value_coordinates_fast")(P, V, F)


def positive_mean_value_coordinates_fast(P, V, F, **kwargs):
    """Chapter 3's compiled cube-map PMVC (see :func:`compiled`)."""
    return compiled("pmvc", "positive_mean_value_coordinates_fast")(P, V, F, **kwargs)


def load_reference(module):
    """The reference ``solutions/<module>.py``, loaded from its file (as ``reference_<module>``):
    for the tests of the course's own code (fast paths, the reference's accuracy), never
    for grading."""
    spec = importlib.util.spec_from_file_location(f"reference_{module}", ROOT / "solutions" / f"{module}.py")
    loaded = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(loaded)
    return loaded


@pytest.fixture(scope="session")
def ref():
    """The chapter 1 reference (a test module of another chapter overrides this fixture)."""
    return load_reference("mvc")


#: Bad cages, each an edit of a valid (V, F), with a fragment of the error that names it.
BAD_CAGES = {
    "not closed": (lambda V, F: (V, F[1:]), "not closed"),
    "not manifold": (lambda V, F: (V, np.vstack([F, F[:2]])), "not manifold"),
    "not consistently oriented": (lambda V, F: (V, np.vstack([F[:1, ::-1], F[1:]])),
                                  "not consistently oriented"),
    "degenerate triangle": (lambda V, F: (np.vstack([V, V[F[0, 0]]]), np.vstack(
        [F[1:], [[F[0, 0], F[0, 1], len(V)], [len(V), F[0, 1], F[0, 2]]]])), "degenerate"),
    "2-D vertices": (lambda V, F: (V[:, :2], F), "must have shape"),
    "float faces": (lambda V, F: (V, F.astype(float)), "integer array"),
    "NaN vertex": (lambda V, F: (np.where(np.arange(len(V))[:, None] == 3, np.nan, V), F), "NaN"),
    "index out of range": (lambda V, F: (V, np.where(F == 0, len(V) + 5, F)), "indexes vertices"),
    "unused vertex": (lambda V, F: (np.vstack([V, [9.0, 9, 9]]), F), "belongs to no triangle"),
    "too small": (lambda V, F: (V[:3], F[:1]), "at least 4"),
}

def cage_error_of(function, *args):
    """The message of the CageError that ``function(*args)`` must raise."""
    with pytest.raises(CageError) as info:
        function(*args)
    return str(info.value)


#: Bad query points, with a fragment of the error that names the problem.
BAD_POINTS = {
    "wrong shape": (np.zeros((4, 2)), "must have shape"),
    "1-D": (np.zeros(3), "must have shape"),
    "NaN": (np.array([[0.0, np.nan, 0]]), "NaN"),
    "infinity": (np.array([[0.0, np.inf, 0]]), "infinity"),
    "strings": (np.array([["a", "b", "c"]]), "real numbers"),
}


def convex_hull_cage(seed, n, stretch=False):
    """The convex hull of n random points as a cage (V, F), faces turned outward; with
    ``stretch`` the points lie near an ellipsoid of random axes (thin hulls, slivers)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    if stretch:
        X = X / np.linalg.norm(X, axis=1, keepdims=True) * rng.uniform(0.7, 1.0, size=(n, 1)) \
            * rng.uniform(0.3, 3.0, size=3)
    hull = ConvexHull(X)
    used = np.unique(hull.simplices)
    remap = np.full(n, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    V, F = X[used], remap[hull.simplices]
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(B - A, C - A), A - V.mean(0)) < 0
    F[inward] = F[inward][:, ::-1]
    return V, F
