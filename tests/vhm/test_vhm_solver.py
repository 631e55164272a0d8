"""Chapter 5, exercises 5.4 and 5.5: the least-squares system and the local/global
alternation, on the box, the L, the subdivided bar and the ant's cage.

Tolerances: the normal matrix and its Cholesky factor to 1e-10 of its largest entry; the
identity and rigid motions to 1e-9 and 1e-8 of the cage's size (the pull towards the rest
map's affine images does not move rigid motions and similarities); the global
step's optimality to 1e-9 of the right-hand side; energies non-increasing to 1e-12 of the
first.
"""
import numpy as np
import pytest

from cagelab.grading.checks import PropertyFailure, call, check_all, check_close
from cagelab.geometry.validate import CageError

from ..conftest import CAGES, each_cage, inside_points, outside_points
from .helpers import Energy, constraint_points, rigid_motion, size, solve
from .test_vhm_rotation import random_rotations

ex = pytest.mark.exercise
SOLVER_CAGES = ["box", "L", "bar", "ant"]


def setup(impl, V, F, seed=0, **weights):
    handles, rigid, smooth = constraint_points(V, F, seed)
    state = call(impl.vhm.precompute, V, F, handles, rigid, smooth, weights or None)
    return state, Energy(impl, V, F, handles, rigid, smooth, weights or None)


def mapped(impl, P, V, F, A, B):
    phi, psi = call(impl.green.green_coordinates, P, V, F)
    return phi @ A + psi @ B


# --- Exercise 5.4: the system ---------------------------------------------------------------

@ex("5.4", points=1.5)
def test_normal_matrix(impl):
    """state["K"] is the normal matrix of the specified energy (each term a mean over its
    points, the Hessian's full Frobenius norm) plus the pull mu P towards the affine images of
    the rest map, to 1e-10 of its largest entry, with other weights too."""
    def test(name, V, F):
        for weights in ({}, {"position": 10.0, "rigidity": 2.0, "smoothness": 0.1}):
            state, energy = setup(impl, V, F, **weights)
            want = energy.normal_matrix() + energy.pull(state["mu"])
            scale = np.abs(want).max()
            check_close(f"normal matrix K of the energy (weights {weights or 'default'})", state["K"] / scale,
                        want / scale, 1e-10, hint="each term is a mean over its points; |H|_F^2 counts xy twice "
                        "and zz = -xx - yy")
            pull = state["mu"] * np.abs(energy.pull(1.0)).max()
            check_all("the pull mu P is positive and small (<= 1e-5 of K)", np.array([0 < pull <= 1e-5 * scale]),
                      np.array([state["mu"]]))
    each_cage(test, ["L", "ant"])


@ex("5.4", points=1)
def test_cholesky_factor(impl):
    """state["cholesky"] is a lower-triangular L with L L^T = K (1e-10 of K's largest entry)."""
    def test(name, V, F):
        state, _ = setup(impl, V, F)
        C, K = np.asarray(state["cholesky"]), state["K"]
        check_close("lower triangular: entries above the diagonal are zero", np.triu(C, 1), 0.0, 0.0)
        check_close("L L^T = K", C @ C.T / np.abs(K).max(), K / np.abs(K).max(), 1e-10)
    each_cage(test, ["box", "ant"])


@ex("5.4", points=1)
def test_underdetermined_system_keeps_the_identity(impl):
    """One handle and one rigidity point leave most of the map free: the pull towards the
    rest map's affine images (not towards zero) keeps the identity exact (1e-9 of the size)
    when the handle stays put, and a rotation about the handle exact (1e-8) when the
    rigidity point is turned by it."""
    def test(name, V, F):
        P = inside_points(V, F, 52, seed=5)
        handle, rigid, P = P[:1], P[1:2], P[2:]
        state = call(impl.vhm.precompute, V, F, handle, rigid, np.zeros((0, 3)))
        A, B, _ = solve(impl, state, handle, iterations=1)
        check_close("identity with a single handle kept in place", mapped(impl, P, V, F, A, B) / size(V),
                    P / size(V), 1e-9, points=P, hint="regularise towards X0 = [V; N], never towards 0")
        Q, _ = rigid_motion(10)
        A, B, _ = solve(impl, state, handle, iterations=1, rotations=Q[None])
        turned = (P - handle) @ Q.T + handle
        check_close("a rotation about the single handle", mapped(impl, P, V, F, A, B) / size(V),
                    turned / size(V), 1e-8, points=P)
    each_cage(test, ["L", "ant"])


@ex("5.4", points=0.5)
def test_precompute_bad_input(impl):
    """CageError for handles outside the cage, no handle, handles of the wrong shape or
    holding NaN, a negative weight and an unknown one, and a system no pull can make
    definite (three handles and no rigidity point)."""
    V, F = CAGES["L"]
    handles, rigid, smooth = constraint_points(V, F)
    state = call(impl.vhm.precompute, V, F, handles, rigid, smooth)  # good input first
    C, K = np.asarray(state["cholesky"]), np.asarray(state["K"])
    check_all("for good input: a positive definite K with L L^T = K",
              np.array([np.all(np.diag(K) > 0) and np.allclose(C @ C.T, K, rtol=1e-10, atol=1e-12 * np.abs(K).max())]))
    bad = {
        "a handle outside the cage": (outside_points(V, F, 1), rigid, None),
        "no handle": (np.zeros((0, 3)), rigid, None),
        "handles of shape (4, 2)": (handles[:, :2], rigid, None),
        "a NaN handle": (np.where(np.arange(4)[:, None] == 1, np.nan, handles), rigid, None),
        "a rigidity point outside": (handles, np.vstack([rigid, outside_points(V, F, 1)]), None),
        "a negative weight": (handles, rigid, {"rigidity": -1.0}),
        "no rigidity point and three handles (no affine map fixed)": (handles[:3], np.zeros((0, 3)), None),
        "an unknown weight": (handles, rigid, {"stiffness": 1.0}),
    }
    for what, (h, r, w) in bad.items():
        try:
            impl.vhm.precompute(V, F, h, r, smooth, w)
        except CageError:
            continue
        except NotImplementedError as e:
            raise PropertyFailure(f"not implemented yet: {e}") from None
        raise PropertyFailure(f"precompute accepted {what}: it must raise CageError naming the problem")


# --- Exercise 5.5: the alternation ----------------------------------------------------------

@ex("5.5", points=1)
def test_identity(impl):
    """Targets at the handles' rest positions give the identity: points inside every cage
    reproduced to 1e-9 of its size, every energy below 1e-18."""
    def test(name, V, F):
        state, _ = setup(impl, V, F)
        A, B, energies = solve(impl, state, state["handles"], iterations=3)
        P = inside_points(V, F, 80, seed=6)
        check_close("targets at rest give the identity", mapped(impl, P, V, F, A, B) / size(V), P / size(V),
                    1e-9, points=P)
        check_all("the identity has zero energy (below 1e-18)", energies < 1e-18, energies)
    each_cage(test, SOLVER_CAGES)


@ex("5.5", points=1)
def test_rigid_motions_and_similarities(impl):
    """A rigid motion of all handles, started from its rotation, gives that rigid motion
    everywhere (1e-8 of the size) and returns the rotation at every rigidity point (1e-8);
    with as_similar=True a similarity (rotation, scale 1.7, translation) gives that
    similarity."""
    def test(name, V, F):
        state, _ = setup(impl, V, F)
        P = inside_points(V, F, 60, seed=7)
        for scale, similar in ((1.0, False), (1.7, True)):
            Q, shift = rigid_motion(8)
            targets = scale * state["handles"] @ Q.T + shift
            start = np.repeat(scale * Q[None], len(state["rigid_points"]), axis=0)
            A, B, _ = solve(impl, state, targets, iterations=2, rotations=start, as_similar=similar)
            what = "similarity (as_similar)" if similar else "rigid motion"
            check_close(f"a {what} of the handles moves every point the same way", mapped(impl, P, V, F, A, B) / size(V),
                        (scale * P @ Q.T + shift) / size(V), 1e-8, points=P)
            J = np.einsum("jua,ub->jba", state["gradients"], np.vstack([A, B]))
            check_close(f"the {what}'s Jacobian at the rigidity points", J / scale, Q, 1e-8,
                        hint="J_f = X^T G: row a of J is the gradient of component a")
    each_cage(test, ["L", "bar", "ant"])


@ex("5.5", points=0.5)
def test_global_step_is_optimal(impl):
    """With the rotations fixed (one iteration from given rotations), the result minimises the
    energy: its gradient vanishes (1e-9 of the right-hand side), and the energy returned is
    the specified energy of that result (1e-9 relative)."""
    def test(name, V, F):
        state, energy = setup(impl, V, F)
        rng = np.random.default_rng(9)
        R = random_rotations(rng, len(state["rigid_points"]))
        targets = state["handles"] + 0.05 * size(V) * rng.normal(size=state["handles"].shape)
        A, B, energies = solve(impl, state, targets, iterations=1, rotations=R)
        X = np.vstack([A, B])
        g = energy.gradient(X, R, targets, state["mu"])
        rhs = energy.gradient(np.zeros_like(X), R, targets, state["mu"])
        check_close("the global step solves the normal equations (gradient 0)", g / np.abs(rhs).max(), 0.0, 1e-9,
                    hint="the right-hand side holds G_j R_j^T for each rigidity point")
        want = energy(X, R, targets, state["mu"])
        check_close("energies[0] is the energy of the result", energies[:1] / want, 1.0, 1e-9)
    each_cage(test, ["L", "ant"])


@ex("5.5", points=1)
def test_energy_decreases_and_converges(impl):
    """Bending the bar (one end turned by 90 degrees): the energy never rises from one
    iteration to the next (1e-12 of the first), falls below half its first value, and the
    2nd iteration is the 1st one restarted from the closest rotations of its Jacobians
    (the rotations are updated)."""
    V, F = CAGES["bar"]
    state, energy = setup(impl, V, F, seed=2)
    h = state["handles"]
    c, s = 0.0, 1.0                                     # 90 degrees about y
    turn = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    targets = h.copy()
    far = h[:, 0] > 2.0
    targets[far] = (h[far] - [2.0, 0.5, 0.5]) @ turn.T + [2.0, 0.5, 0.5]
    A, B, energies = solve(impl, state, targets, iterations=12)
    rises = np.diff(energies) / energies[0]
    check_all("the energy never rises", rises <= 1e-12, rises,
              hint="each step minimises over its own variables: the global step with the rotations it was given")
    check_all("the energy falls below half its first value", np.array([energies[-1] < 0.5 * energies[0]]),
              np.array([[energies[0], energies[-1]]]))
    A1, B1, _ = solve(impl, state, targets, iterations=1)
    R1 = call(impl.vhm.closest_rotation, energy.jacobians(np.vstack([A1, B1])))
    A2, B2, _ = solve(impl, state, targets, iterations=2)
    A2r, B2r, _ = solve(impl, state, targets, iterations=1, rotations=R1)
    check_close("iteration 2 = iteration 1 restarted from its own closest rotations", np.vstack([A2, B2]) / size(V),
                np.vstack([A2r, B2r]) / size(V), 1e-9, hint="update the rotations after every global step")


@ex("5.5", points=0.5)
def test_solve_bad_input(impl):
    """CageError for targets of the wrong shape or holding NaN, rotations of the wrong shape,
    and iterations < 1."""
    V, F = CAGES["L"]
    state, _ = setup(impl, V, F)
    h = state["handles"]
    A, B, _ = solve(impl, state, h, iterations=1)                      # good input first
    check_close("for good input: targets at rest are met", state["values"] @ np.vstack([A, B]) / size(V),
                h / size(V), 1e-9)
    bad = {
        "targets of shape (h - 1, 3)": (h[1:], {}),
        "targets holding NaN": (np.where(np.arange(len(h))[:, None] == 0, np.nan, h), {}),
        "rotations of the wrong shape": (h, {"rotations": np.zeros((2, 3, 3))}),
        "iterations = 0": (h, {"iterations": 0}),
    }
    for what, (targets, kwargs) in bad.items():
        try:
            impl.vhm.solve(state, targets, **kwargs)
        except CageError:
            continue
        except NotImplementedError as e:
            raise PropertyFailure(f"not implemented yet: {e}") from None
        raise PropertyFailure(f"solve accepted {what}: it must raise CageError naming the problem")
