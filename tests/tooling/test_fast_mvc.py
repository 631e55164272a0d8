"""The numba fast path ``cagelab.fast.mvc`` against the reference ``solutions/mvc.py``.

The fast path computes the reference's formulas in the reference's order (the C library's
asin differs in the last bit), so the two agree to 1e-12
(max abs difference of the weights) everywhere the reference's own rounding does not get
magnified: on every course cage, at the hard points (on and near vertices, edges
and faces, in a face's plane outside it, inside, outside, up to 50 cage diagonals away),
at hypothesis-generated points, and on random convex cages. Farther away (100 to 1e6
cage sizes, where every triangle is integrated by the same Gauss rule, of order 4) the
weights grow like the distance, and the check is 1e-12 of the largest weight.
"""
from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from cagelab import CageError, as_cage, box_cage, grid_box_cage, icosphere_cage, l_cage, notched_box_cage
from cagelab.fast import mvc as fast_mvc
from cagelab.fast.mvc import mean_value_coordinates_fast
from cagelab.geometry.meshes import load_cage

from ..conftest import BAD_CAGES, BAD_POINTS, cage_error_of, convex_hull_cage

TOL = 1e-12

CAGES = {
    "box": box_cage(),
    "grid box 3x2x4": grid_box_cage((0, 0, 0), (1.5, 1, 2), (3, 2, 4)),
    "bar 4x1x1": grid_box_cage((0, 0, 0), (4, 1, 1), (4, 1, 1)),
    "L": l_cage(),
    "notched box": notched_box_cage(),
    "icosphere 2": icosphere_cage(2),
}

#: The cages of the far field, the graded test's (box, L, ant) and the notched box.
FAR_CAGES = {"box": CAGES["box"], "L": CAGES["L"], "notched box": CAGES["notched box"],
             "ant": load_cage("ant")}


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


def unit(X):
    return X / np.linalg.norm(X, axis=-1, keepdims=True)


def hard_points(V, F, seed=0, faces=48):
    """{kind: points (k, 3)}: the places where MVC take special cases or lose digits, on
    (at most) ``faces`` of the cage's triangles."""
    rng = np.random.default_rng(seed)
    s = size(V)
    F = F[np.sort(rng.permutation(len(F))[:faces])]
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    N = unit(np.cross(B - A, C - A))
    across = unit(np.cross(N, B - A))              # in the face's plane, across the edge AB
    mid = 0.5 * (A + B)
    b = rng.dirichlet([1.0, 1.0, 1.0], len(F))
    on_face = b[:, :1] * A + b[:, 1:2] * B + b[:, 2:] * C
    lo, hi = V.min(0), V.max(0)
    points = {
        "vertices": V.copy(),
        "on faces": on_face,
        "face centres": (A + B + C) / 3,
        "on edges": A + rng.uniform(0, 1, (len(F), 1)) * (B - A),
        "edge midpoints": mid,
        "in a face's plane, outside": A + 3.0 * (B - A) + 2.0 * (C - A),
        "on an edge's line, outside": A + 2.5 * (B - A),
        "box around the cage": rng.uniform(lo - 0.3 * s, hi + 0.3 * s, (400, 3)),
    }
    for e in (1e-6, 1e-8, 1e-10, 1e-12, 1e-13, 1e-14):
        points[f"{e:g} from faces"] = np.vstack([on_face + e * s * N, on_face - e * s * N])
        points[f"{e:g} from edges"] = np.vstack([mid + e * s * N, mid - e * s * N, mid + e * s * across,
                                                 mid - e * s * across, mid - e * s * unit(N + across)])
        points[f"{e:g} from vertices"] = V + e * s * unit(rng.normal(size=V.shape))
    for r in (0.5, 1, 2, 5, 20, 50):                # every band of FAR_ORDERS
        points[f"{r:g} diagonals away"] = V.mean(0) + r * s * unit(rng.normal(size=(100, 3)))
    return points


def test_constants_and_quadrature_rule_are_the_reference(ref):
    for name in ("ON_TRIANGLE_EPS", "IN_PLANE_EPS", "ON_VERTEX_EPS", "FAR_RATIO", "FAR_ORDERS"):
        assert getattr(fast_mvc, name) == getattr(ref, name), name
    assert len(fast_mvc.FAR_RULES) == len(ref.FAR_RULES) == len(ref.FAR_ORDERS)
    for mine, theirs in zip(fast_mvc.FAR_RULES, ref.FAR_RULES):
        for mine_part, their_part in zip(mine, theirs):
            np.testing.assert_array_equal(mine_part, their_part)


@pytest.mark.parametrize("name", list(CAGES))
def test_equals_reference_at_hard_points(ref, name):
    V, F = CAGES[name]
    worst = {}
    for kind, P in hard_points(V, F).items():
        W_ref = ref.mean_value_coordinates(P, V, F)
        W = mean_value_coordinates_fast(P, V, F)
        assert np.isfinite(W_ref).all(), kind          # (the comparison below needs numbers)
        worst[kind] = np.abs(W - W_ref).max()
    bad = {k: f"{v:.1e}" for k, v in worst.items() if not v <= TOL}
    assert not bad, f"fast - reference above {TOL:g} on the {name} cage: {bad}"


@pytest.mark.parametrize("name", list(FAR_CAGES))
def test_very_far_away(ref, name):
    """100 to 1e6 cage sizes away the weights grow like the distance and cancel: the two
    agree within 1e-12 of the largest weight. (They add the same numbers in the same
    order there: the difference measured is zero.)"""
    V, F = FAR_CAGES[name]
    D = unit(np.random.default_rng(4).normal(size=(100, 3)))
    for r in (100, 1e3, 1e4, 1e5, 1e6):
        P = V.mean(0) + r * size(V) * D
        W_ref = ref.mean_value_coordinates(P, V, F)
        difference = np.abs(mean_value_coordinates_fast(P, V, F) - W_ref).max()
        assert difference <= TOL * np.abs(W_ref).max(), (r, difference)


def test_special_cases_take_the_reference_branch(ref):
    """The exact hard points give the exact special answers, as in the reference."""
    V, F = box_cage()
    W = mean_value_coordinates_fast(V, V, F)                          # on the vertices
    np.testing.assert_array_equal(W, np.eye(len(V)))
    A, B, C = V[F[0, 0]], V[F[0, 1]], V[F[0, 2]]
    p = 0.25 * A + 0.25 * B + 0.5 * C                                 # on a face
    W = mean_value_coordinates_fast(p[None], V, F)[0]
    np.testing.assert_allclose(W[F[0]], [0.25, 0.25, 0.5], atol=1e-15)
    assert np.count_nonzero(W) == 3
    np.testing.assert_array_equal(W, ref.mean_value_coordinates(p[None], V, F)[0])


# --- hypothesis: random points, random cages ------------------------------------------------

coordinate = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coordinate, coordinate, coordinate)


@settings(deadline=None, max_examples=60, derandomize=True)
@given(name=st.sampled_from(list(CAGES)), points=st.lists(point, min_size=1, max_size=30))
def test_random_points(ref, name, points):
    V, F = CAGES[name]
    P = np.array(points) * size(V) / 3 + V.mean(0)
    np.testing.assert_allclose(mean_value_coordinates_fast(P, V, F), ref.mean_value_coordinates(P, V, F),
                               rtol=0, atol=TOL)


@settings(deadline=None, max_examples=60, derandomize=True)
@given(name=st.sampled_from(list(CAGES)), face=st.integers(0, 10**6),
       bary=st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1)),
       offset=st.sampled_from([0.0] + [sign * 10.0 ** -k for k in range(3, 17) for sign in (1, -1)]),
       along=st.sampled_from(["normal", "edge", "vertex"]))
def test_random_points_near_the_cage(ref, name, face, bary, offset, along):
    """A point of a face (or of one of its edges, or a vertex), moved by 1e-3 .. 1e-16 of
    the size along the normal."""
    V, F = CAGES[name]
    j = face % len(F)
    b = np.array(bary) + 1e-9
    if along == "edge":
        b[2] = 0.0
    elif along == "vertex":
        b[1:] = 0.0
    a, bb, c = V[F[j]]
    n = unit(np.cross(bb - a, c - a))
    p = (b[0] * a + b[1] * bb + b[2] * c) / b.sum() + offset * size(V) * n
    np.testing.assert_allclose(mean_value_coordinates_fast(p[None], V, F), ref.mean_value_coordinates(p[None], V, F),
                               rtol=0, atol=TOL)


def convex_cage(seed, n):
    """A stretched random convex hull, or None when it is not a valid cage."""
    try:
        return as_cage(*convex_hull_cage(seed, n, stretch=True), require_outward=True)
    except CageError:
        return None


@settings(deadline=None, max_examples=30, derandomize=True, suppress_health_check=[HealthCheck.filter_too_much])
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 40), points=st.lists(point, min_size=1, max_size=20))
def test_random_convex_cages(ref, seed, n, points):
    """Random hulls include slivers, next to which the weights reach tens and cancel: the
    tolerance is 1e-12 times the largest weight of the point (at least 1e-12). (Seen: a
    thin tetrahedron, weights up to 33, the reference 2e-12 from a 60-digit evaluation.)"""
    cage = convex_cage(seed, n)
    assume(cage is not None)
    V, F = cage
    P = np.vstack([np.array(points) * size(V) / 3, V[:3], V[F[:2]].mean(1)])
    W_ref = ref.mean_value_coordinates(P, V, F)
    difference = np.abs(mean_value_coordinates_fast(P, V, F) - W_ref).max(axis=1)
    scale = np.maximum(1.0, np.abs(W_ref).max(axis=1))
    assert (difference <= TOL * scale).all(), (difference / scale).max()


# --- errors, threads, shapes -------------------------------------------------------------------

@pytest.mark.parametrize("problem", list(BAD_CAGES))
def test_same_error_for_a_bad_cage(ref, problem):
    V, F = BAD_CAGES[problem][0](*box_cage())
    P = np.zeros((2, 3))
    assert cage_error_of(mean_value_coordinates_fast, P, V, F) == cage_error_of(ref.mean_value_coordinates, P, V, F)


@pytest.mark.parametrize("problem", list(BAD_POINTS))
def test_same_error_for_bad_points(ref, problem):
    V, F = box_cage()
    P = BAD_POINTS[problem][0]
    assert cage_error_of(mean_value_coordinates_fast, P, V, F) == cage_error_of(ref.mean_value_coordinates, P, V, F)


def test_inward_faces_give_the_same_coordinates():
    V, F = l_cage()
    P = np.array([[0.5, 0.5, 0.5], [3.0, 3.0, 3.0], [1.5, 0.5, 0.5]])
    np.testing.assert_allclose(mean_value_coordinates_fast(P, V, F[:, ::-1]), mean_value_coordinates_fast(P, V, F),
                               rtol=0, atol=1e-14)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has a single thread")
@pytest.mark.parametrize("name", ["L", "icosphere 2"])
def test_one_thread_equals_two_threads_bitwise(name):
    V, F = CAGES[name]
    P = np.vstack(list(hard_points(V, F, seed=2, faces=16).values()))
    W1 = mean_value_coordinates_fast(P, V, F, threads=1)
    W2 = mean_value_coordinates_fast(P, V, F, threads=2)
    assert np.array_equal(W1, W2)
    assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS     # setting restored


@pytest.mark.parametrize("threads", [0, -1, 10**6])
def test_threads_out_of_range(threads):
    V, F = box_cage()
    with pytest.raises(ValueError, match="threads"):
        mean_value_coordinates_fast(np.zeros((1, 3)), V, F, threads=threads)


def test_shapes_and_input_types(ref):
    V, F = box_cage()
    assert mean_value_coordinates_fast(np.zeros((0, 3)), V, F).shape == (0, len(V))
    P = [[0, 0, 0], [1, 2, 3]]                                   # a list of integers
    W = mean_value_coordinates_fast(P, V.tolist(), F.astype(np.int32))
    assert W.dtype == np.float64 and W.shape == (2, len(V))
    np.testing.assert_allclose(W, ref.mean_value_coordinates(P, V, F), rtol=0, atol=TOL)
    Pf = np.asfortranarray(np.random.default_rng(0).uniform(-1, 1, (50, 3)))[::2]   # not contiguous
    np.testing.assert_allclose(mean_value_coordinates_fast(Pf, V, F), ref.mean_value_coordinates(Pf, V, F),
                               rtol=0, atol=TOL)


# --- the building blocks that make the equality possible ---------------------------------------

def test_sums_in_numpy_order():
    """The fast path adds 3-vectors in np.einsum's order and normalises with numpy's
    pairwise sum, bit for bit (if numpy changes either, this says so first)."""
    rng = np.random.default_rng(0)
    for n in list(range(1, 40)) + [127, 128, 129, 255, 256, 257, 642, 1000, 4097]:
        a = rng.normal(size=n) * np.exp(rng.normal(size=n) * 5)
        assert fast_mvc._pairwise_sum(a) == a.sum(), n
    X, Y = rng.normal(size=(200, 3)), rng.normal(size=(200, 3))
    mine = np.array([fast_mvc._dot(X, i, Y, i) for i in range(len(X))])
    np.testing.assert_array_equal(mine, np.einsum("...k,...k->...", X, Y))


def test_edges_and_their_orientation():
    V, F = notched_box_cage()
    edges, tri_edges, tri_sign = fast_mvc.cage_edges(F)
    assert len(edges) == 3 * len(F) // 2                         # a closed manifold cage
    for i, (nxt, prv) in enumerate([(1, 2), (2, 0), (0, 1)]):
        ends = edges[tri_edges[:, i]]
        first = np.where(tri_sign[:, i] > 0, ends[:, 0], ends[:, 1])
        second = np.where(tri_sign[:, i] > 0, ends[:, 1], ends[:, 0])
        np.testing.assert_array_equal(first, F[:, nxt])
        np.testing.assert_array_equal(second, F[:, prv])
