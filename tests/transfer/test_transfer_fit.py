"""Chapter 6, exercises 6.3 and 6.4: the harmonic map that fits a deformed source, and its
rotations on the source's medial axis. Source: the bar (1666 vertices, all fitted) in its
144-triangle cage, rigid points on its axis.

Tolerances: affine maps (rigid motions, stretches) are in the map space and are fitted
exactly, to 1e-8 of the size; the bend of curvature 0.6 is fitted to 1e-2 of the size (seen
6.2e-3) and its rotations on the axis match the bend's within 0.06 (largest entry, seen 0.033);
the fit solves its normal equations to 1e-9 of the right-hand side; rotations are rotations
to 1e-9.
"""
import numpy as np
import pytest

from cagelab.geometry.validate import CageError
from cagelab.grading.checks import call, check_close

from ..vhm.helpers import Energy
from .helpers import (CURVATURE, axis_points, bar, bar_source, bend, bend_rotation, fit, is_rotation_error, mapped,
                      rigid_motion, size)

ex = pytest.mark.exercise



# --- Exercise 6.3 ---------------------------------------------------------------------------

@ex("6.3", points=0.75)
def test_affine_poses_are_fitted_exactly(impl):
    """A rigid motion and an anisotropic stretch of the bar are affine maps, which the map
    space holds and the pull does not resist: the fitted map moves every bar vertex where the
    pose put it (1e-8 of the size) and the error it reports is as small."""
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    Q, c = rigid_motion(1)
    M = Q @ np.diag([1.3, 0.8, 1.1])
    for what, V_posed in (("rigid motion", V @ Q.T + c), ("stretch", V @ M.T + c)):
        A, B, error = fit(impl, source, V_posed)
        check_close(f"the fit of a {what} moves the vertices as the pose does",
                    mapped(impl, V, Vc, Fc, A, B) / size(V), V_posed / size(V), 1e-8, points=V)
        check_close(f"the fitting error reported for a {what}", np.array([error / size(V)]), 0.0, 1e-8)


@ex("6.3", points=1)
def test_fitting_error_is_what_it_says(impl):
    """The bend of curvature 0.6: the error returned is the largest distance between the
    fitted map and the pose over the fitted vertices (all 1666 here, fewer than 2000; 1e-9 of the size), and
    the fit is good (below 1e-2 of the size)."""
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    V_posed = bend(V, CURVATURE)
    A, B, error = fit(impl, source, V_posed)
    index = np.asarray(source["index"])
    check_close("the fitted vertices are all the bar's 1666 (fewer than FIT_SAMPLES)", index, np.arange(len(V)), 0)
    worst = np.linalg.norm(mapped(impl, V, Vc, Fc, A, B) - V_posed, axis=1).max()
    check_close("error = max |f(v_i) - posed v_i| over the fitted vertices",
                np.array([error / size(V)]), worst / size(V), 1e-9)
    check_close("the bend is fitted within 1e-2 of the size", np.array([worst / size(V)]), 0.0, 1e-2)


@ex("6.3", points=0.75)
def test_fit_solves_the_least_squares_problem(impl):
    """The fit is chapter 5's global step with the rest vertices as handles and the rigidity
    term switched off (weight 0): the gradient of that energy (the vhm tests' own assembly)
    vanishes at the result, to 1e-9 of the right-hand side, with chapter 5's weights and
    with a smoothness weight of 1e-5 given to prepare_source; a subsample of 500 vertices
    uses the evenly spaced indices of the docstring."""
    V, F, Vc, Fc = bar()
    V_posed = bend(V, CURVATURE)
    R = np.broadcast_to(np.eye(3), (len(axis_points()), 3, 3))
    for weights in (None, {"smoothness": 1e-5}):
        source = bar_source(impl) if weights is None else \
            call(impl.transfer.prepare_source, Vc, Fc, V, axis_points(), weights=weights)
        state = source["vhm"]
        A, B, _ = fit(impl, source, V_posed)
        X = np.vstack([A, B])
        energy = Energy(impl, Vc, Fc, V, axis_points(), state["smooth_points"],
                        {**(weights or {}), "rigidity": 0.0})
        g = energy.gradient(X, R, V_posed, state["mu"])
        rhs = energy.gradient(np.zeros_like(X), R, V_posed, state["mu"])
        check_close(f"the fit solves the normal equations (gradient 0), weights {weights}",
                    g / np.abs(rhs).max(), 0.0, 1e-9,
                    hint="handles: the rest vertices; weights: chapter 5's (or those given) "
                         "with rigidity 0")
    small = call(impl.transfer.prepare_source, Vc, Fc, V, axis_points(), samples=500)
    want = np.unique(np.linspace(0, len(V) - 1, 500).round().astype(int))
    check_close("prepare_source(..., samples=500)['index']", np.asarray(small["index"]), want, 0)


@ex("6.3", points=0.5)
def test_different_connectivity_is_an_error(impl):
    """A deformed source with another vertex count than the rest source: CageError naming
    the connectivity."""
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    with pytest.raises(CageError, match="connectivity"):
        call(impl.transfer.fit_source, source, V[:-1])


# --- Exercise 6.4 ---------------------------------------------------------------------------

@ex("6.4", points=1)
def test_rotations_of_rigid_motions_and_of_a_bend(impl):
    """A rigid motion's rotation at every axis point (1e-9); the bend's rotations about y by
    curvature times x (0.06, seen 0.033: the fit's error)."""
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    Q, c = rigid_motion(2)
    R = call(impl.transfer.source_rotations, source, *fit(impl, source, V @ Q.T + c)[:2])
    P = axis_points()
    check_close("the rotations of a rigid motion p -> Q p + c are Q", R, np.broadcast_to(Q, R.shape), 1e-9,
                points=P)
    R = call(impl.transfer.source_rotations, source, *fit(impl, source, bend(V, CURVATURE))[:2])
    check_close("the bend's rotations on the axis", R, bend_rotation(CURVATURE * P[:, 0]), 0.06, points=P)


@ex("6.4", points=0.5)
def test_stretches_give_their_rotations(impl):
    """A stretch followed by a rotation Q, p -> Q S p: the Jacobians are Q S, and what the
    source gives are rotations (R^T R = I, det R = 1 to 1e-9), Q itself (the closest
    rotation of Q S for S symmetric positive definite), not the stretched Jacobians."""
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    Q, c = rigid_motion(3)
    S = np.array([[1.4, 0.2, 0.0], [0.2, 0.7, 0.1], [0.0, 0.1, 1.2]])
    R = call(impl.transfer.source_rotations, source, *fit(impl, source, V @ (Q @ S).T + c)[:2])
    check_close("source_rotations are rotations", is_rotation_error(R), 0.0, 1e-9, points=axis_points(),
                hint="project each Jacobian with vhm.closest_rotation")
    check_close("the rotation of Q S is Q", R, np.broadcast_to(Q, R.shape), 1e-9, points=axis_points())
