"""Chapter 6, exercise 6.6: the transfer. Source: the bar in its cage, rigid points on its
axis. Targets: the bar stretched 1.6 times along x in its stretched cage (corresponding
points: the stretched axis points), the ant's cage with 13 points inside it (any points
serve the identity and rigid motions), moved far away, and the bar itself.

Tolerances: the identity to 1e-9 of the size, rigid motions to 1e-8 (both exact in the map
space, the single handle chosen so that a rigid motion of the source is the same rigid
motion of the target); the bar transferred to itself recovers the bend within 5 times the
fitting error measured over all its vertices (seen 3.5 times: the rotations carry the
fit's error and the map integrates them along the bar); after the solve, the rotations of the
long bar's Jacobians at its points are the transferred ones within 0.06 (largest entry,
seen 0.033) and the Jacobians are near-rigid, sigma_max / sigma_min <= 1.05 (seen 1.016).
"""
import numpy as np
import pytest

from cagelab.geometry.meshes import load_mesh
from cagelab.geometry.validate import CageError
from cagelab.grading.checks import call, check_all, check_close

from .helpers import (CURVATURE, axis_points, ant_target, bar, bar_source, bend, fit, long_bar,
                      long_bar_target, mapped, rigid_motion, size, transfer)

ex = pytest.mark.exercise


def targets(impl):
    """(name, target state, cage V, cage F, points to move): the long bar (its mesh's
    vertices), the ant's cage at the origin and 30 units away (the ant's vertices, moved)."""
    Vt, _, Vtc, Ftc, _ = long_bar()
    out = [("long bar", long_bar_target(impl), Vtc, Ftc, Vt)]
    V_ant, _ = load_mesh("ant")
    for offset in ((0.0, 0.0, 0.0), (30.0, 0.0, 0.0)):
        target, Vc, Fc, _ = ant_target(impl, offset)
        out.append((f"ant at {offset}", target, Vc, Fc, V_ant + np.asarray(offset)))
    return out


@ex("6.6", points=0.75)
def test_identity_transfers_to_the_identity(impl):
    """The source at rest: every target stays where it is (1e-9 of its size)."""
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    A, B, _ = fit(impl, source, V)
    for name, target, V_cage, F_cage, P in targets(impl):
        At, Bt = transfer(impl, source, target, A, B)
        check_close(f"the identity moves nothing ({name})", mapped(impl, P, V_cage, F_cage, At, Bt) / size(P),
                    P / size(P), 1e-9, points=P)


@ex("6.6", points=0.75)
def test_rigid_motions_transfer_to_the_same_rigid_motion(impl):
    """A rigid motion p -> Q p + c of the source moves every target by the same Q and c
    (1e-8 of its size), wherever the target stands: the handle goes to
    f(a_s) + R_0 (a_t - a_s) and the rotations are the source's, not their transposes."""
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    for seed in (5, 6):
        Q, c = rigid_motion(seed)
        A, B, _ = fit(impl, source, V @ Q.T + c)
        for name, target, V_cage, F_cage, P in targets(impl):
            At, Bt = transfer(impl, source, target, A, B)
            check_close(f"the source's rigid motion moves the {name} the same way",
                        mapped(impl, P, V_cage, F_cage, At, Bt) / size(P), (P @ Q.T + c) / size(P), 1e-8,
                        points=P, hint="the handle's target is f(a_s) + R_0 (a_t - a_s)")


@ex("6.6", points=0.75)
def test_the_bar_transferred_to_itself_recovers_the_bend(impl):
    """Source and target the same bar (same cage, same points): the transferred map puts the
    bar's vertices within 5 times the fitting error of the bend (measured here over all
    vertices) from the bent bar."""
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    V_posed = bend(V, CURVATURE)
    A, B, _ = fit(impl, source, V_posed)
    fitting = np.linalg.norm(mapped(impl, V, Vc, Fc, A, B) - V_posed, axis=1).max()
    target = call(impl.transfer.prepare_target, Vc, Fc, axis_points())
    At, Bt = transfer(impl, source, target, A, B)
    moved = mapped(impl, V, Vc, Fc, At, Bt)
    check_close(f"the bar onto itself: the bent bar within 5 x the fitting error {fitting:.3g}",
                moved / size(V), V_posed / size(V), 5 * fitting / size(V), points=V)


def rotation_of(J):
    """Closest rotations of (k, 3, 3) matrices, and their singular values (k, 3)."""
    U, s, Wt = np.linalg.svd(J)
    D = np.ones((len(J), 3))
    D[:, 2] = np.sign(np.linalg.det(U @ Wt))
    return np.einsum("kab,kb,kbc->kac", U, D, Wt), s


@ex("6.6", points=0.75)
def test_target_takes_the_transferred_rotations(impl):
    """The bend carried to the long bar: at the target's points, the rotations of the
    solved map's Jacobians (from the implementation's chapter 5 gradients) are the
    transferred ones within 0.06 (largest entry), and the Jacobians are near-rigid (sigma_max / sigma_min
    <= 1.05)."""
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    A, B, _ = fit(impl, source, bend(V, CURVATURE))
    R = call(impl.transfer.source_rotations, source, A, B)
    _, _, Vtc, Ftc, points = long_bar()
    At, Bt = transfer(impl, source, long_bar_target(impl), A, B)
    g_phi, g_psi = call(impl.vhm.green_gradients, points, Vtc, Ftc)
    J = np.einsum("ia,pib->pab", At, g_phi) + np.einsum("ja,pjb->pab", Bt, g_psi)
    rotations, s = rotation_of(J)
    check_close("the target's rotations are the transferred ones", rotations, R, 0.06, points=points,
                hint="pass the source's rotations to vhm.solve as rotations=")
    ratio = s[:, 0] / s[:, 2]
    check_all("near-rigid Jacobians: sigma_max / sigma_min <= 1.05", ratio <= 1.05, ratio, points=points)


@ex("6.6", points=0.5)
def test_bad_correspondences(impl):
    """Corresponding points outside the target's cage, and source and target with different
    numbers of points: CageErrors."""
    _, _, Vtc, Ftc, points = long_bar()
    outside = points.copy()
    outside[-1, 0] += 10.0
    with pytest.raises(CageError, match="outside"):
        call(impl.transfer.prepare_target, Vtc, Ftc, outside)
    V, F, Vc, Fc = bar()
    source = bar_source(impl)
    A, B, _ = fit(impl, source, V)
    fewer = call(impl.transfer.prepare_target, Vtc, Ftc, points[:-1])
    with pytest.raises(CageError):
        call(impl.transfer.transfer, source, fewer, A, B)
