"""Chapter 6, exercise 6.5: corresponding points from a few marks (a radial basis warp with
an affine part, exact at the marks).

Tolerances: exactness at the marks and affine reproduction to 1e-9 of the size; the ant
carried to a smoothly warped ant through 8 marks stays on its own side (left/right, the
ant's x), every vertex more than 1/20 of the size from the mid-plane keeping its sign.
"""
import numpy as np
import pytest

from cagelab.geometry.meshes import load_mesh
from cagelab.geometry.validate import CageError
from cagelab.grading.checks import PropertyFailure, call, check_close, check_shape

from .helpers import rigid_motion, size

ex = pytest.mark.exercise


def carry(impl, S, T, P):
    out = call(impl.transfer.correspondence, S, T, P)
    check_shape("correspondence(...)", out, (len(P), 3))
    return out


def random_marks(seed, k):
    rng = np.random.default_rng(seed)
    S = rng.uniform(-1, 1, size=(k, 3))
    return S, S + 0.3 * rng.normal(size=(k, 3)), rng.uniform(-1.2, 1.2, size=(50, 3))


def ant_marks():
    """The ant's extreme vertices along each axis, and two more: 8 marks, some on the left
    (x > 0), some on the right."""
    V, _ = load_mesh("ant")
    picks = [f(V[:, a]) for a in range(3) for f in (np.argmin, np.argmax)]
    picks += [int(np.argmax(V[:, 0] + V[:, 2])), int(np.argmax(V[:, 2] - V[:, 0]))]
    return V, V[picks]


def warp(P):
    """A smooth non-affine warp of the ant that keeps the sign of x: longer (z), the legs
    (x) splayed towards the back, the back (y) arched."""
    x, y, z = np.asarray(P, dtype=float).T
    return np.column_stack([x * (1.0 + 0.2 * z / 17.0), y + 2.0 * np.sin(z / 10.0), 1.2 * z])


@ex("6.5", points=1)
def test_exact_at_the_marks(impl):
    """Mark k of the source goes to mark k of the target (1e-9 of the size), for 5, 8 and 20
    random marks."""
    for k in (5, 8, 20):
        S, T, _ = random_marks(k, k)
        check_close(f"the marks go to their partners ({k} marks)", carry(impl, S, T, S) / size(T),
                    T / size(T), 1e-9, points=S, hint="mark k of the source pairs with mark k of the target")


@ex("6.5", points=0.5)
def test_affine_maps_are_reproduced(impl):
    """When the target marks are an affine image M s + c of the source marks, every point is
    carried by that affine map (1e-9 of the size): the radial part vanishes."""
    Q, c = rigid_motion(4)
    M = Q @ np.diag([1.5, 0.7, 1.0])
    S, _, P = random_marks(1, 9)
    check_close("affine marks carry every point affinely", carry(impl, S, S @ M.T + c, P) / size(S),
                (P @ M.T + c) / size(S), 1e-9, points=P, hint="add the affine part [p, 1] @ C and its side "
                "conditions sum_k w_k = 0, sum_k w_k s_k^T = 0")


@ex("6.5", points=0.25)
def test_the_ant_keeps_left_and_right(impl):
    """The ant carried to a warped ant through 8 marks: every vertex more than 1/20 of the size
    from the mid-plane x = 0 stays on its side."""
    V, S = ant_marks()
    carried = carry(impl, S, warp(S), V)
    far = np.abs(V[:, 0]) > size(V) / 20
    swapped = far & (np.sign(carried[:, 0]) != np.sign(V[:, 0]))
    if swapped.any():
        j = int(np.flatnonzero(swapped)[0])
        raise PropertyFailure(f"{swapped.sum()} ant vertices change sides (left/right swapped), e.g. "
                              f"{V[j].tolist()} carried to {carried[j].tolist()}")


@ex("6.5", points=0.25)
def test_bad_marks(impl):
    """Marks that cannot fix a map are CageErrors: fewer than 4, in one plane, two equal, or
    source and target marks of different counts."""
    S, T, P = random_marks(2, 6)
    check_close("the marks go to their partners", carry(impl, S, T, S), T, 1e-9 * size(T), points=S)
    flat = S.copy()
    flat[:, 2] = 0.0
    for name, args in {"3 marks": (S[:3], T[:3], P), "marks in a plane": (flat, T, P),
                       "a repeated mark": (np.vstack([S, S[:1]]), np.vstack([T, T[:1]]), P),
                       "6 source marks, 5 target marks": (S, T[:5], P)}.items():
        with pytest.raises(CageError):
            call(impl.transfer.correspondence, *args)
