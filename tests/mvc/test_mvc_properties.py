"""Chapter 1, exercise 1.4: the properties the lecture claims for mean value coordinates,
checked on every course cage (convex, non-convex, the ant's) with the hard points.

Tolerances are absolute, for cages of size about one (the ant's cage is scaled down by its
size where lengths are compared).
"""
import numpy as np
import pytest

from cagelab.grading.checks import call, check_all, check_close, check_shape

from ..conftest import CAGES, each_cage, face_normals, inside_points, outside_points
from .quadrature import mvc_by_quadrature

ex = pytest.mark.exercise
TOL = 1e-10


def mvc(impl, P, V, F):
    W = call(impl.mvc.mean_value_coordinates, P, V, F)
    check_shape(f"mean_value_coordinates(P {np.shape(P)}, V {V.shape}, F {F.shape})", W, (len(P), len(V)))
    return W


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


@ex("1.4", points=1)
def test_partition_of_unity(impl):
    """sum_i lambda_i(p) = 1 inside and outside every cage (1e-10)."""
    def test(name, V, F):
        P = np.vstack([inside_points(V, F, 150), outside_points(V, F, 150)])
        W = mvc(impl, P, V, F)
        check_close("partition of unity", W.sum(axis=1), 1.0, TOL, points=P)
    each_cage(test)


def check_reproduction(impl, where, sample):
    """Linear reproduction at 200 points from ``sample(V, F, n)`` on every cage."""
    def test(name, V, F):
        P = sample(V, F, 200)
        W = mvc(impl, P, V, F)
        check_close(f"linear reproduction {where}", (W @ V) / size(V), P / size(V), TOL, points=P)
    each_cage(test)


@ex("1.4", points=1)
def test_linear_reproduction_inside(impl):
    """sum_i lambda_i(p) v_i = p inside every cage (1e-10 of the cage size)."""
    check_reproduction(impl, "inside", inside_points)


@ex("1.4", points=1)
def test_linear_reproduction_outside(impl):
    """MVC are defined everywhere: linear reproduction holds outside too (1e-10)."""
    check_reproduction(impl, "outside", outside_points)


@ex("1.4", points=1)
def test_interpolation_on_the_cage(impl):
    """On the cage the coordinates are the hat functions: the unit row e_i on vertex i, the
    linear interpolation of its ends on an edge, the barycentric coordinates on a face (1e-12)."""
    def test(name, V, F):
        W = mvc(impl, V, V, F)
        check_close("interpolation at the cage vertices (lambda = e_i)", W, np.eye(len(V)), 1e-12, points=V)
        rng = np.random.default_rng(3)
        B = rng.dirichlet([1, 1, 1], size=len(F))
        B[::3] = [0.6, 0.3, 0.1]
        P = np.einsum("tk,tkx->tx", B, V[F])
        expected = np.zeros((len(F), len(V)))
        np.add.at(expected, (np.arange(len(F))[:, None], F), B)
        check_close("interpolation on the faces (barycentric)", mvc(impl, P, V, F), expected, 1e-12, points=P)
        s = rng.uniform(0.05, 0.95, size=len(F))
        P = (1 - s)[:, None] * V[F[:, 0]] + s[:, None] * V[F[:, 1]]
        expected = np.zeros((len(F), len(V)))
        expected[np.arange(len(F)), F[:, 0]] = 1 - s
        expected[np.arange(len(F)), F[:, 1]] = s
        check_close("interpolation on the edges (linear)", mvc(impl, P, V, F), expected, 1e-12, points=P)
    each_cage(test)


@ex("1.4", points=1)
def test_agrees_with_quadrature_of_the_integral(impl):
    """The closed form equals a numerical quadrature of the defining integral (1e-9),
    inside and outside, on the box, the L and the notched box."""
    for name in ["box", "L", "notched"]:
        V, F = CAGES[name]
        P = np.vstack([inside_points(V, F, 3, seed=5, gap=0.08), outside_points(V, F, 2, seed=6, gap=0.1)])
        W = mvc(impl, P, V, F)
        Q = np.array([mvc_by_quadrature(p, V, F, order=10, levels=3) for p in P])
        check_close(f"[{name} cage] MVC = quadrature of the MVC integral", W, Q, 1e-9, points=P)


@ex("1.4", points=0.5)
def test_negative_inside_nonconvex_not_clamped(impl):
    """Inside a non-convex cage MVC take negative values (they are not clamped, and linear
    reproduction still holds there); inside the convex box they are all positive."""
    V, F = CAGES["L"]
    P = inside_points(V, F, 400, seed=11)
    W = mvc(impl, P, V, F)
    check_all("some weight is negative inside the L cage (min < -1e-3)", [W.min() < -1e-3], [W.min()],
              hint="do not clamp negative weights: they are what makes linear reproduction hold")
    neg = W.min(axis=1) < 0
    check_close("linear reproduction where weights are negative", (W @ V)[neg], P[neg], TOL, points=P[neg])
    V, F = CAGES["box"]
    P = inside_points(V, F, 200, seed=12)
    W = mvc(impl, P, V, F)
    check_all("positivity inside a convex cage", W > 0, W.min(axis=1), points=P)


@ex("1.4", points=0.5)
def test_similarity_invariance_and_orientation(impl):
    """Rotating, scaling and moving cage and points together leaves the coordinates
    unchanged (1e-12); so does reversing every triangle (MVC ignore orientation). The
    weights must first reproduce the inside points (1e-10 of the size)."""
    rng = np.random.default_rng(4)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    for name in ["box", "L", "notched"]:
        V, F = CAGES[name]
        P = np.vstack([inside_points(V, F, 60), outside_points(V, F, 60)])
        W = mvc(impl, P, V, F)
        # Invariance is only worth checking for weights that are coordinates: zero or
        # constant weights would be invariant too.
        check_close(f"[{name} cage] linear reproduction (before invariance)",
                    (W[:60] @ V) / size(V), P[:60] / size(V), TOL, points=P[:60])
        moved = lambda X: 2.5 * X @ Q.T + np.array([3.0, -1.0, 0.5])
        check_close(f"[{name} cage] similarity invariance", mvc(impl, moved(P), moved(V), F), W, 1e-12, points=P)
        check_close(f"[{name} cage] orientation independence", mvc(impl, P, V, F[:, ::-1]), W, 1e-12, points=P)


def _hard_points(V, F):
    """Points in face planes outside the faces, near faces, near edges (inside), far away."""
    N = face_normals(V, F)
    centre = V[F].mean(axis=1)
    s = size(V)
    P = []
    for delta in [1e-4, 1e-7, 1e-10, 1e-13]:
        P.append(centre - delta * s * N)                      # just inside each face
        P.append(centre + delta * s * N)                      # just outside
    mid = 0.4 * V[F[:, 0]] + 0.6 * V[F[:, 1]]
    toward = V.mean(0) - mid
    toward /= np.linalg.norm(toward, axis=1, keepdims=True)
    for delta in [1e-3, 1e-6]:
        P.append(mid + delta * s * toward)                    # near an edge, inside
    return np.vstack(P)


def _far_points(V, n=20, distance=3.0):
    """Points ``distance`` cage sizes away from the cage's centre, in random directions."""
    D = np.random.default_rng(10).normal(size=(n, 3))
    return V.mean(0) + distance * size(V) * D / np.linalg.norm(D, axis=1, keepdims=True)


def _in_plane_outside_points(V, F):
    """Points exactly in a face's plane (a combination of its corners) but outside it."""
    rng = np.random.default_rng(9)
    A = rng.dirichlet([1, 1, 1], size=len(F))
    A[:, 0] -= 1.5                              # barycentric (negative, ., .): outside
    A /= A.sum(axis=1, keepdims=True)
    return np.einsum("tk,tkx->tx", A, V[F])


@ex("1.4", points=0.5)
def test_hard_points(impl):
    """Near faces (1e-4 to 1e-13 of the size, both sides), near edges, in a face's plane
    outside it: finite, partition of unity and linear reproduction (1e-10); three cage sizes
    away: linear reproduction to 1e-8."""
    def test(name, V, F):
        P = np.vstack([_hard_points(V, F), _in_plane_outside_points(V, F)])
        W = mvc(impl, P, V, F)
        check_close("partition of unity at hard points", W.sum(axis=1), 1.0, TOL, points=P)
        scale = np.maximum(size(V), np.linalg.norm(P - V.mean(0), axis=1, keepdims=True))
        check_close("linear reproduction at hard points", (W @ V) / scale, P / scale, TOL, points=P)
        # Far away the coordinates cancel (a closed surface seen from outside) and each
        # small spherical triangle costs digits: the chapter states the measured 1e-8.
        P = _far_points(V)
        W = mvc(impl, P, V, F)
        check_close("linear reproduction 3 cage sizes away", (W @ V) / (3 * size(V)), P / (3 * size(V)), 1e-8, points=P)
    each_cage(test)


@ex("1.4", points=0.5)
def test_continuity_and_smoothness(impl):
    """Continuity: approaching a face, the coordinates tend to the face's barycentric
    coordinates (error <= 10 * distance). Smoothness inside: central-difference gradients
    with steps 1e-3 and 1e-4 agree (1e-5) and stay bounded (|grad| < 100 / size)."""
    V, F = CAGES["L"]
    N = face_normals(V, F)
    B = np.tile([0.2, 0.3, 0.5], (len(F), 1))
    on_face = np.einsum("tk,tkx->tx", B, V[F])
    expected = np.zeros((len(F), len(V)))
    np.add.at(expected, (np.arange(len(F))[:, None], F), B)
    for delta in [1e-3, 1e-6, 1e-9, 1e-12]:
        P = on_face - delta * N
        check_close(f"continuity at distance {delta:g} from the faces", mvc(impl, P, V, F), expected,
                    10 * delta + 1e-13, points=P)
    P = inside_points(V, F, 20, seed=13, gap=0.05)
    grads = []
    for h in [1e-3, 1e-4]:
        g = np.stack([(mvc(impl, P + h * e, V, F) - mvc(impl, P - h * e, V, F)) / (2 * h) for e in np.eye(3)], -1)
        grads.append(g)
    check_close("finite-difference gradients agree (steps 1e-3, 1e-4)", grads[1], grads[0], 1e-5, points=P)
    check_all("bounded gradient inside", np.abs(grads[1]) < 100 / size(V), np.abs(grads[1]).max(axis=(1, 2)), points=P)


@ex("1.4", points=1)
def test_accurate_near_face_planes(impl):
    """The challenge: within 1e-5 to 1e-10 of a face's plane, outside the face (away from
    its edges' lines), linear reproduction still holds to 1e-10. The textbook formula
    loses half of the digits here (see the hint of exercise 1.2)."""
    def test(name, V, F):
        N = face_normals(V, F)
        A = np.tile([-0.6, 0.8, 0.8], (len(F), 1))          # outside the face, off its edge lines
        base = np.einsum("tk,tkx->tx", A, V[F])
        s = size(V)
        P = np.vstack([base + sign * delta * s * N for delta in [1e-5, 1e-7, 1e-8, 1e-9, 1e-10] for sign in (1, -1)])
        W = mvc(impl, P, V, F)
        check_close("linear reproduction near face planes", (W @ V) / s, P / s, TOL, points=P)
    each_cage(test)


#: Far field: the coordinates grow like the distance r (in cage sizes) and so does their
#: rounding; the tolerance is FAR_TOL * r, 1e-10 at 1e3 cage sizes. (The reference is
#: within 1e-15 r on the box, the L and the ant's cage; no float64 computation can be within
#: a fixed 1e-10 at 1e6 sizes, where one coordinate's last bit is already 1e-10.)
FAR_TOL = 1e-13


@ex("1.4", points=1)
def test_far_field(impl):
    """1e3 to 1e6 cage sizes away from the box, the L and the ant's cage: partition of unity
    and linear reproduction (relative to the distance) within 1e-13 times the distance in
    cage sizes. The closed form alone loses digits there (see the hints of exercise 1.4)."""
    D = np.random.default_rng(14).normal(size=(50, 3))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    for name in ["box", "L", "ant"]:
        V, F = CAGES[name]
        for r in [1e3, 1e4, 1e5, 1e6]:
            distance = r * size(V)
            P = V.mean(0) + distance * D
            W = mvc(impl, P, V, F)
            where = f"[{name} cage] {r:g} cage sizes away:"
            check_close(f"{where} partition of unity", W.sum(axis=1), 1.0, FAR_TOL * r, points=P)
            check_close(f"{where} linear reproduction (relative to the distance)", (W @ V - P) / distance, 0.0,
                        FAR_TOL * r, points=P)
