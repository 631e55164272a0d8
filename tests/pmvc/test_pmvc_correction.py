"""Chapter 3, exercise 3.6: PMVC as chapter 1's closed form minus a correction, the crossings
after the first hit, sampled only over the directions of the back triangles.

What is exact and what is sampled. From inside a convex cage no triangle is seen from its
back: the correction is empty and the result is MVC to rounding (1e-12). Each sample of an
exit carries the mean vector of its piece of a back triangle exactly, so linear
reproduction holds to rounding (1e-12) whatever the sampling; partition of unity and
non-negativity hold by construction. Closeness to the integral is the sampled part: on the
ant's cage about 2e-4 at resolution 32 (the worst of 300 points, against a cube map at
resolution 512, itself within 7e-5 of resolution 256). MVC come from the course's compiled
chapter 1, the fine cube map from the course's compiled chapter 3.
"""
import numpy as np
import pytest

from cagelab.grading.checks import PropertyFailure, call, check_all, check_close, check_shape

from ..conftest import (CAGES, convex_hull_cage, face_normals, inside_points,
                       mean_value_coordinates_fast, positive_mean_value_coordinates_fast)


ex = pytest.mark.exercise
RESOLUTION = 16          # the tests' own, coarser than the default: the properties hold at any


def corrected(impl, P, V, F, r=RESOLUTION):
    W = call(impl.pmvc.corrected_positive_mean_value_coordinates, P, V, F, resolution=r)
    check_shape(f"corrected_positive_mean_value_coordinates(P {np.shape(P)}, V {V.shape}, F {F.shape})", W,
                (len(P), len(V)))
    return W


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


def facing(eta, V, F):
    """+1 / -1 per triangle: the point on the inner / outer side of its plane (an
    independent computation from the outward normals)."""
    side = np.einsum("tx,tx->t", face_normals(V, F), V[F[:, 0]] - eta)
    return np.where(side > 0, 1, -1)


@ex("3.6", points=0.5)
def test_equals_mvc_on_convex_cages(impl):
    """From inside a convex cage nothing is hidden: the corrected coordinates are MVC to
    rounding (1e-12), on the box, the bar, the tetrahedron and a random convex hull."""
    cages = {name: CAGES[name] for name in ["box", "bar", "tetrahedron"]}
    cages["convex hull"] = convex_hull_cage(7, 30)
    for name, (V, F) in cages.items():
        P = inside_points(V, F, 10, seed=81, gap=0.02)
        check_close(f"[{name} cage] corrected PMVC = MVC", corrected(impl, P, V, F),
                    mean_value_coordinates_fast(P, V, F), 1e-12, points=P,
                    hint="with no back triangle, the correction must be exactly zero")


@ex("3.6", points=0.5)
def test_properties_on_non_convex_cages(impl):
    """Inside the L, the notched box and the ant's cage: W >= 0, rows sum to one (1e-12) and
    W @ V = P (1e-12 of the size)."""
    for name in ["L", "notched", "ant"]:
        V, F = CAGES[name]
        P = inside_points(V, F, 6 if name == "ant" else 12, seed=82)
        W = corrected(impl, P, V, F)
        check_all(f"[{name} cage] corrected PMVC >= 0", W >= 0, W.min(axis=1), points=P,
                  hint="a hidden vertex may come out a little below zero: set it to zero and "
                       "restore linear reproduction")
        check_close(f"[{name} cage] partition of unity", W.sum(1), 1.0, 1e-12, points=P)
        check_close(f"[{name} cage] linear reproduction", W @ V / size(V), P / size(V), 1e-12, points=P,
                    hint="each exit sample must carry its piece's mean vector")


@ex("3.6", points=0.5)
def test_hidden_exits_carry_the_mean_vectors(impl):
    """hidden_exits: X >= 0, X = 0 where no triangle is seen from its back (the box), and
    sum_i X_i (v_i - eta) = 2 sum_b m_b (1e-12 relative), m_b = integral of omega over the
    directions of back triangle b (computed here from each back triangle's
    edges, m = 1/2 sum_e theta_e n_e, n_e the unit normal of the edge's great circle turned
    towards the triangle). The tolerance, 1e-9, allows for arccos's rounding."""
    V, F = CAGES["box"]
    eta = np.array([0.1, -0.2, 0.3])
    X = call(impl.pmvc.hidden_exits, eta, V, F, facing(eta, V, F), RESOLUTION)
    check_shape("hidden_exits (box)", X, (len(V),))
    check_close("[box cage] no back triangle, no hidden exit", X, 0.0, 0.0)
    for name in ["L", "ant"]:
        V, F = CAGES[name]
        P = inside_points(V, F, 12, seed=83)
        P = [eta for eta in P if (facing(eta, V, F) < 0).any()][:2]      # some triangle hidden
        for eta in P:
            side = facing(eta, V, F)
            X = call(impl.pmvc.hidden_exits, eta, V, F, side, RESOLUTION)
            check_all(f"[{name} cage] hidden exits >= 0", [X.min() >= 0], [X.min()], points=eta[None])
            E = V[F[side < 0]] - eta                                          # (b, 3, 3)
            U = E / np.linalg.norm(E, axis=-1, keepdims=True)
            a, b = U, np.roll(U, -1, axis=1)
            theta = np.arccos(np.clip(np.einsum("bkx,bkx->bk", a, b), -1, 1))
            n = np.cross(a, b)
            n /= np.linalg.norm(n, axis=-1, keepdims=True)
            m = 0.5 * np.einsum("bk,bkx->bx", theta, n)
            m *= np.sign(np.einsum("bx,bx->b", m, U.sum(axis=1)))[:, None]     # towards the triangle
            moment = X @ (V - eta)
            check_close(f"[{name} cage] sum_i X_i (v_i - eta) = 2 sum_b m_b", moment[None] / np.abs(m).sum(),
                        2 * m.sum(0)[None] / np.abs(m).sum(), 1e-9, points=eta[None],
                        hint="the weight of a piece's sample is |m| of the piece, along m")


@ex("3.6", points=0.5)
def test_close_to_a_converged_reference(impl):
    """On the L and the ant's cage, at resolution 32, within 5e-4 of a fine cube map
    (resolution 256, the course's compiled chapter 3; measured against resolution 512: 1.9e-4
    at the worst of 300 points inside the ant's cage)."""
    for name in ["L", "ant"]:
        V, F = CAGES[name]
        P = inside_points(V, F, 4, seed=84, gap=0.02)
        fine = positive_mean_value_coordinates_fast(P, V, F, resolution=256)
        try:
            check_close("corrected PMVC against a fine cube map (resolution 256)", corrected(impl, P, V, F, 32),
                        fine, 5e-4, points=P, hint="only the crossings after the first hit are subtracted: "
                                                   "the back triangles' entries and the exits beyond them")
        except PropertyFailure as e:
            raise PropertyFailure(f"[{name} cage] {e}") from None
