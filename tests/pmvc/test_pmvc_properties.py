"""Chapter 3, exercise 3.5: the properties of positive mean value coordinates, checked on
the course cages (convex: box, bar, tetrahedron; non-convex: L, notched box, the ant's
cage) and at the hard points (rays through edges, points close to the faces).

What is exact and what is approximate. The cube map's rays come in opposite pairs of equal
solid angle, so sum_k A_k omega_k = 0 and the discrete sum reproduces linear functions to
rounding at every resolution (1e-12); partition of unity and non-negativity hold by
construction. Closeness to the integral (MVC itself on convex cages) is an approximation
whose error falls with the resolution: about 0.13 / r^2 on the course's convex cages.
MVC come from the course's compiled chapter 1 (cagelab.fast.mvc), the fine reference of
the convergence test from the course's compiled chapter 3 (cagelab.fast.pmvc). The
comparison with an independent brute force at the same resolution is a hidden test.
"""
import numpy as np
import pytest

from cagelab.grading.checks import PropertyFailure, call, check_all, check_close, check_shape

from ..conftest import (CAGES, convex_hull_cage, face_normals, inside_points,
                       mean_value_coordinates_fast, positive_mean_value_coordinates_fast)


ex = pytest.mark.exercise
CONVEX = ["box", "bar", "tetrahedron"]
NONCONVEX = ["L", "notched", "ant"]


def pmvc(impl, P, V, F, r):
    W = call(impl.pmvc.positive_mean_value_coordinates, P, V, F, resolution=r)
    check_shape(f"positive_mean_value_coordinates(P {np.shape(P)}, V {V.shape}, F {F.shape})", W,
                (len(P), len(V)))
    return W


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


def each_cage(names, test):
    """Run ``test(name, V, F)`` on the named cages; name the cage in a failure."""
    for name in names:
        V, F = CAGES[name]
        try:
            test(name, V, F)
        except PropertyFailure as e:
            raise PropertyFailure(f"[{name} cage] {e}") from None


@ex("3.5", points=0.5)
def test_partition_of_unity(impl):
    """sum_i lambda_i(p) = 1 inside every cage (1e-13), at resolutions 3 and 8."""
    def test(name, V, F):
        P = inside_points(V, F, 20, seed=51)
        for r in (3, 8):
            check_close(f"partition of unity (resolution {r})", pmvc(impl, P, V, F, r).sum(1), 1.0, 1e-13,
                        points=P, hint="divide each point's weights by their sum")
    each_cage(CONVEX + NONCONVEX, test)


@ex("3.5", points=0.5)
def test_linear_reproduction(impl):
    """sum_i lambda_i(p) v_i = p inside every cage, to rounding (1e-12 of the size) at
    resolutions 3 and 8: the rays come in opposite pairs, and each contributes
    A_k (x_k - p) / |x_k - p| = A_k omega_k to sum_i lambda_i v_i - p (before normalising)."""
    def test(name, V, F):
        P = inside_points(V, F, 20, seed=52)
        for r in (3, 8):
            W = pmvc(impl, P, V, F, r)
            check_close(f"linear reproduction (resolution {r})", W @ V / size(V), P / size(V), 1e-12, points=P,
                        hint="only the first hit of each ray counts, weighted by 1 / distance")
    each_cage(CONVEX + NONCONVEX, test)


@ex("3.5", points=1)
def test_non_negative_where_mvc_are_negative(impl):
    """Inside the non-convex cages MVC take negative values (below -1e-3 somewhere), PMVC
    never do, not even at those points (exact: every sample adds a non-negative amount)."""
    def test(name, V, F):
        P = inside_points(V, F, 300, seed=53)
        M = mean_value_coordinates_fast(P, V, F)
        check_all("MVC are negative somewhere inside (min < -1e-3)", [M.min() < -1e-3], [M.min()])
        negative = M.min(axis=1) < 0
        P = P[negative][:25]
        W = pmvc(impl, P, V, F, 6)
        check_all("PMVC >= 0 where MVC are negative", W >= 0, W.min(axis=1), points=P,
                  hint="a weight can only grow: distances and solid angles are positive, "
                       "barycentric coordinates of a hit are >= 0")
    each_cage(NONCONVEX, test)


@ex("3.5", points=0.5)
def test_interpolation_near_the_cage(impl):
    """Approaching a face from inside, the coordinates tend to its barycentric coordinates:
    at distances 1e-4, 1e-6 and 1e-9 of the size the error is below 20 times the distance
    (measured: 1.3 on the box, 2.8 on the L, 9 on the ant's cage)."""
    def test(name, V, F):
        N = face_normals(V, F)
        B = np.tile([0.2, 0.3, 0.5], (len(F), 1))
        on_face = np.einsum("tk,tkx->tx", B, V[F])
        expected = np.zeros((len(F), len(V)))
        np.add.at(expected, (np.arange(len(F))[:, None], F), B)
        for delta in (1e-4, 1e-6, 1e-9):
            P = on_face - delta * size(V) * N
            check_close(f"interpolation at {delta:g} of the size from the faces", pmvc(impl, P, V, F, 4),
                        expected, 20 * delta, points=P)
    each_cage(["box", "L", "ant"], test)


@ex("3.5", points=1)
def test_equals_mvc_on_convex_cages(impl):
    """From inside a convex cage every face is visible: PMVC approximate MVC, within
    0.25 / r^2 at resolutions r = 4, 8, 16 (measured: 0.06 / r^2 on the box, 0.13 / r^2 on
    the bar), on the box, the bar, the tetrahedron and a random convex hull."""
    cages = {name: CAGES[name] for name in CONVEX}
    cages["convex hull"] = convex_hull_cage(7, 30)
    for name, (V, F) in cages.items():
        P = inside_points(V, F, 12, seed=54, gap=0.05)
        M = mean_value_coordinates_fast(P, V, F)
        for r in (4, 8, 16):
            check_close(f"[{name} cage] PMVC = MVC within 0.25 / r^2 (r = {r})", pmvc(impl, P, V, F, r), M,
                        0.25 / r**2, points=P, hint="check the solid angles (exercise 3.1) and the "
                                                    "1 / distance factor (exercise 3.3)")


@ex("3.5", points=0.5)
def test_converges_with_resolution(impl):
    """On the non-convex L and ant's cage the error against a fine computation (resolution
    128, the course's compiled version) falls as the resolution grows: r = 16 is at least
    twice as close as r = 4, and within 5e-3."""
    def test(name, V, F):
        P = inside_points(V, F, 6, seed=55, gap=0.02)
        fine = positive_mean_value_coordinates_fast(P, V, F, resolution=128)
        errors = {r: np.abs(pmvc(impl, P, V, F, r) - fine).max() for r in (4, 8, 16)}
        summary = ", ".join(f"r = {r}: {e:.2e}" for r, e in errors.items())
        check_all(f"error halves from r = 4 to r = 16 ({summary})", [errors[16] <= errors[4] / 2],
                  [errors[16]], hint="a sampler that is not uniform converges to the wrong integral")
        check_close(f"error at resolution 16 ({summary})", pmvc(impl, P, V, F, 16), fine, 5e-3, points=P)
    each_cage(["L", "ant"], test)
