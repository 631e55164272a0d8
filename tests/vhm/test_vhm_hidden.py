"""Chapter 5, hidden tests (run at grading, shown after the grades are published): random
cages a student has never seen."""
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from cagelab.grading.checks import call, check_close
from cagelab.geometry.validate import CageError, as_cage

from ..conftest import convex_hull_cage, face_normals, inside_points
from .helpers import rigid_motion, size

SETTINGS = settings(max_examples=8, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def random_cage(seed, n, scale):
    try:
        V, F = as_cage(*convex_hull_cage(seed, n, stretch=True), require_outward=True)
        V = V * scale
        return V, F, inside_points(V, F, 40, seed)
    except (CageError, RuntimeError):       # degenerate hull, or too thin to sample
        assume(False)


@pytest.mark.exercise("5.1", points=1)
@SETTINGS
@given(seed=st.integers(0, 10**6), n=st.integers(5, 30), scale=st.sampled_from([1e-2, 1.0, 50.0]))
def test_random_cages_gradients(impl, seed, n, scale):
    """Random convex cages at three scales: sum_i grad phi_i = 0 and the identity's
    Jacobian sum_i v_i grad phi_i^T + sum_j n_j grad psi_j^T = I (1e-9)."""
    V, F, P = random_cage(seed, n, scale)
    g_phi, g_psi = call(impl.vhm.green_gradients, P, V, F)
    what = f"(random cage, seed {seed}, {n} points, scale {scale:g})"
    check_close(f"sum_i grad phi_i = 0 {what}", g_phi.sum(1) * size(V), 0.0, 1e-9, points=P)
    J = np.einsum("im,pib->pmb", V, g_phi) + np.einsum("jm,pjb->pmb", face_normals(V, F), g_psi)
    check_close(f"the identity's Jacobian is I {what}", J, np.eye(3), 1e-9, points=P)


@pytest.mark.exercise("5.5", points=1)
@SETTINGS
@given(seed=st.integers(0, 10**6), n=st.integers(5, 30), scale=st.sampled_from([1e-2, 1.0, 50.0]))
def test_random_cages_rigid_motion(impl, seed, n, scale):
    """Random convex cages at three scales: targets at rest give the identity (1e-9 of the
    size) and a rigid motion started from its rotation gives that motion (1e-8)."""
    V, F, P = random_cage(seed, n, scale)
    handles, rigid, inside = P[:4], P[4:20], P[20:]
    state = call(impl.vhm.precompute, V, F, handles, rigid, None)
    phi, psi = call(impl.green.green_coordinates, inside, V, F)
    what = f"(random cage, seed {seed}, {n} points, scale {scale:g})"
    A, B, _ = call(impl.vhm.solve, state, handles, iterations=2)
    check_close(f"identity {what}", (phi @ A + psi @ B) / size(V), inside / size(V), 1e-9, points=inside)
    Q, shift = rigid_motion(seed)
    shift = shift * size(V)
    A, B, _ = call(impl.vhm.solve, state, handles @ Q.T + shift, iterations=1,
                   rotations=np.repeat(Q[None], len(rigid), axis=0))
    check_close(f"rigid motion {what}", (phi @ A + psi @ B) / size(V), (inside @ Q.T + shift) / size(V), 1e-8,
                points=inside)
