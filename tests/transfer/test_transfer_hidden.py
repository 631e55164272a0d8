"""Chapter 6, hidden tests (run at grading, shown after the grades are published): shapes
and cages the visible tests do not use. Tolerances as in the visible tests."""
import numpy as np
import pytest

from cagelab.geometry.meshes import load_cage, load_mesh
from cagelab.geometry.validate import CageError, as_cage
from cagelab.grading.checks import PropertyFailure, call, check_close

from ..conftest import convex_hull_cage, inside_points
from .helpers import cached, fit, is_rotation_error, long_bar, long_bar_target, mapped, rigid_motion, size, transfer
from .test_transfer_cages import checks_named, independent_problems

ex = pytest.mark.exercise


def ant_source(impl):
    """The ant (486 vertices) in its cage, 13 points inside the ant's cage as rigid points."""
    V, _ = load_mesh("ant")
    Vc, Fc = load_cage("ant")
    points = inside_points(Vc, Fc, 13, seed=8, gap=0.01)
    return V, Vc, Fc, points, cached(impl, "ant source", lambda: call(impl.transfer.prepare_source, Vc, Fc, V, points))


@ex("6.1", points=0.5)
def test_random_convex_cages(impl):
    """Random convex hulls as cages of the same hull shrunk to half its size: no problem;
    the same cage turned inside out: the 'outward' problem alone."""
    for seed in (1, 2, 3):
        V, F = as_cage(*convex_hull_cage(seed, 20, stretch=True))
        shape = (0.5 * (V - V.mean(0)) + V.mean(0), F)
        problems = call(impl.transfer.cage_problems, V, F, *shape)
        if problems != []:
            raise PropertyFailure(f"a convex hull is a cage of its half-size copy (seed {seed}): got {problems}")
        named = checks_named(call(impl.transfer.cage_problems, V, F[:, ::-1], *shape))
        if named != {"outward"}:
            raise PropertyFailure(f"the inverted hull (seed {seed}) fails 'outward' alone, got {sorted(named)}")


@ex("6.2", points=0.5)
def test_automatic_cage_of_the_sphere(impl):
    """pyvista's sphere with an 80-triangle budget on a 30-cell grid: a cage that passes
    every check."""
    V, F = load_mesh("sphere")
    Vc, Fc, offset = call(impl.transfer.automatic_cage, V, F, target_faces=80, grid=30)
    failed = independent_problems(np.asarray(Vc), np.asarray(Fc), V, F)
    if failed or len(Fc) > 80:
        raise PropertyFailure(f"the sphere's automatic cage ({len(Fc)} triangles, offset {offset}) fails "
                              f"{sorted(failed)}")


@ex("6.3", points=0.5)
def test_the_ant_fits_rigid_motions_exactly(impl):
    """The ant moved rigidly: fitted exactly (1e-8 of its size) in its cage."""
    V, Vc, Fc, _, source = ant_source(impl)
    Q, c = rigid_motion(11)
    A, B, error = fit(impl, source, V @ Q.T + c)
    check_close("the ant's rigid motion is fitted exactly", mapped(impl, V, Vc, Fc, A, B) / size(V),
                (V @ Q.T + c) / size(V), 1e-8, points=V)
    with pytest.raises(CageError):
        call(impl.transfer.fit_source, source, np.vstack([V, V[:1]]))


@ex("6.4", points=0.5)
def test_the_ant_stretched_and_turned(impl):
    """The ant stretched then rotated, p -> Q S p: rotations Q at every rigid point (1e-9)."""
    V, Vc, Fc, points, source = ant_source(impl)
    Q, c = rigid_motion(12)
    S = np.array([[1.2, 0.1, 0.0], [0.1, 0.9, 0.0], [0.0, 0.0, 1.3]])
    R = call(impl.transfer.source_rotations, source, *fit(impl, source, V @ (Q @ S).T + c)[:2])
    check_close("rotations", is_rotation_error(R), 0.0, 1e-9, points=points)
    check_close("the rotation of Q S is Q", R, np.broadcast_to(Q, R.shape), 1e-9, points=points)


@ex("6.5", points=0.5)
def test_marks_at_large_and_small_scales(impl):
    """Exact at 12 random marks at the scales 1e-3 and 1e3 (1e-9 of the size)."""
    rng = np.random.default_rng(21)
    for scale in (1e-3, 1e3):
        S = scale * rng.uniform(-1, 1, size=(12, 3))
        T = S + 0.2 * scale * rng.normal(size=S.shape)
        carried = call(impl.transfer.correspondence, S, T, S)
        check_close(f"exact at the marks (scale {scale:g})", carried / size(T), T / size(T), 1e-9, points=S)


@ex("6.6", points=0.5)
def test_the_ant_moves_the_long_bar_rigidly(impl):
    """Source the ant, target the long bar (13 points each): a rigid motion of the ant moves
    the long bar by the same motion (1e-8 of its size)."""
    V, Vc, Fc, _, source = ant_source(impl)
    Vt, _, Vtc, Ftc, _ = long_bar()
    Q, c = rigid_motion(13)
    A, B, _ = fit(impl, source, V @ Q.T + c)
    At, Bt = transfer(impl, source, long_bar_target(impl), A, B)
    check_close("the ant's rigid motion moves the long bar the same way",
                mapped(impl, Vt, Vtc, Ftc, At, Bt) / size(Vt), (Vt @ Q.T + c) / size(Vt), 1e-8, points=Vt)
