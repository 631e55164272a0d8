"""The chapter 5 reference beyond what students are graded on: the constraint points it
makes, the quality of an edit against chapters 1 and 4, harmonicity of the map, handle
errors that the weights explain, and bad input. (Run on solutions/ only.)"""
import sys

import numpy as np
import pytest

from cagelab import CageError
from cagelab.geometry import shapes
from cagelab.geometry.inside import winding_number
from cagelab.geometry.meshes import load_mesh
from cagelab.geometry.validate import signed_volume

from ..conftest import BAD_CAGES, ROOT, load_reference

HANDLES = np.array([[x, y, z] for x in (-1.9, 1.9) for y, z in ((0.0, 0.3), (0.3, -0.2), (-0.3, -0.2))])


@pytest.fixture(scope="module")
def ref():
    """solutions/vhm.py (it imports its chapter 4, solutions/green.py, by name)."""
    if str(ROOT / "solutions") not in sys.path:
        sys.path.insert(0, str(ROOT / "solutions"))
    return load_reference("vhm")


@pytest.fixture(scope="module")
def bent_bar(ref):
    """The bar in its 208-triangle cage, bent a quarter circle by its six handles."""
    green, mvc = load_reference("green"), load_reference("mvc")
    V, F = load_mesh("bar")
    Vc, Fc = shapes.grid_box_cage((-2.2, -0.7, -0.7), (2.2, 0.7, 0.7), (12, 2, 2))

    def bend(X, radius=4.4 / (np.pi / 2)):
        X = np.array(X, dtype=float) + [2.2, 0, 0]
        a = X[:, 0] / radius
        out = X.copy()
        out[:, 0] = (radius - X[:, 2]) * np.sin(a)
        out[:, 2] = radius - (radius - X[:, 2]) * np.cos(a)
        return out - [2.2, 0, 0]

    state = ref.precompute(Vc, Fc, HANDLES, ref.medial_points(V, F, 60))
    A, B, energies = ref.solve(state, bend(HANDLES), iterations=50)
    phi, psi = green.green_coordinates(V, Vc, Fc)
    return {"ref": ref, "green": green, "mvc": mvc, "V": V, "F": F, "Vc": Vc, "Fc": Fc, "state": state,
            "A": A, "B": B, "energies": energies, "phi": phi, "psi": psi, "Vc_bent": bend(Vc), "bend": bend}


def test_medial_points_inside_deterministic_and_central(ref):
    V, F = load_mesh("bar")
    M = ref.medial_points(V, F, 40)
    assert M.shape == (40, 3)
    assert np.array_equal(M, ref.medial_points(V, F, 40)), "not deterministic"
    assert (np.abs(winding_number(M, V, F) - 1) < 1e-6).all(), "a medial point outside the mesh"
    # The bar's medial axis: the segment |x| <= 1.5 on the axis, and sheets towards the ends'
    # edges; ridge voxels of the distance transform lie within a voxel (1/12) of it.
    middle = np.abs(M[:, 0]) < 1.4
    assert middle.sum() > 20 and np.abs(M[middle, 1:]).max() < 0.1


def test_medial_points_of_the_ant(ref):
    V, F = load_mesh("ant")
    M = ref.medial_points(V, F, 30)
    assert M.shape == (30, 3) and (np.abs(winding_number(M, V, F)) > 0.5).all()


def test_cage_points_are_inside(ref):
    V, F = shapes.l_cage()
    S = ref.cage_points(V, F)
    assert len(S) == len(F) and (np.abs(winding_number(S, V, F) - 1) < 1e-6).all()


def test_bend_keeps_volume_better_than_cage_edits(bent_bar):
    """The same quarter-circle bend: VHM from six handles keeps the bar's volume closer to
    the rest volume than Green coordinates and MVC given the whole bent cage."""
    b = bent_bar
    rest = signed_volume(b["V"], b["F"])
    vhm_volume = signed_volume(b["ref"].deform(b["phi"], b["psi"], b["A"], b["B"]), b["F"])
    gc_volume = signed_volume(b["green"].deform(b["phi"], b["psi"], b["Vc"], b["Fc"], b["Vc_bent"]), b["F"])
    mvc_volume = signed_volume(b["mvc"].deform(b["mvc"].mean_value_coordinates(b["V"], b["Vc"], b["Fc"]),
                                               b["Vc_bent"]), b["F"])
    assert abs(vhm_volume - rest) < abs(gc_volume - rest) and abs(vhm_volume - rest) < abs(mvc_volume - rest)
    assert abs(vhm_volume - rest) < 0.02 * rest


def test_energy_converges(bent_bar):
    E = bent_bar["energies"]
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    assert E[-1] < 0.05 * E[0] and (E[-2] - E[-1]) < 1e-2 * E[-1]


def test_map_is_harmonic(bent_bar):
    """A fourth-order finite-difference Laplacian of the edited map vanishes inside (below
    1e-6 of the second derivatives' size): the map is harmonic whatever A and B are."""
    b = bent_bar
    P = np.array([[0.3, 0.1, -0.2], [-1.2, 0.2, 0.1], [1.5, -0.1, 0.2]])
    h = 5e-3

    def f(X):
        phi, psi = b["green"].green_coordinates(X, b["Vc"], b["Fc"])
        return b["ref"].deform(phi, psi, b["A"], b["B"])

    centre, laplacian, largest = f(P), 0.0, 0.0
    for e in np.eye(3):
        second = (-f(P + 2 * h * e) + 16 * f(P + h * e) - 30 * centre + 16 * f(P - h * e) - f(P - 2 * h * e)) \
            / (12 * h * h)
        laplacian = laplacian + second
        largest = max(largest, np.abs(second).max())
    assert np.abs(laplacian).max() < 1e-6 * max(largest, 1.0)


def test_handle_errors_follow_the_weight(ref):
    """Handles are soft constraints: their error shrinks in proportion to 1 / w_position."""
    V, F = load_mesh("bar")
    Vc, Fc = shapes.grid_box_cage((-2.2, -0.7, -0.7), (2.2, 0.7, 0.7), (12, 2, 2))
    rigid = ref.medial_points(V, F, 30)
    targets = HANDLES + [[0, 0, 0.8 * (x > 0)] for x in HANDLES[:, 0]]
    errors = []
    for w in (1e2, 1e4):
        state = ref.precompute(Vc, Fc, HANDLES, rigid, weights={"position": w})
        A, B, _ = ref.solve(state, targets, iterations=20)
        errors.append(np.abs(state["values"] @ np.vstack([A, B]) - targets).max())
    assert 30 < errors[0] / errors[1] < 300, errors


@pytest.mark.parametrize("problem", ["not closed", "not consistently oriented", "degenerate triangle", "NaN vertex"])
def test_bad_cages_are_named(ref, problem):
    edit, message = BAD_CAGES[problem]
    V, F = edit(*shapes.box_cage())
    with pytest.raises(CageError, match=message):
        ref.precompute(V, F, np.zeros((4, 3)), np.zeros((1, 3)))


def test_points_on_the_cage_are_refused(ref):
    V, F = shapes.box_cage()
    with pytest.raises(CageError, match="on the cage"):
        ref.green_gradients([[1.0, 0.2, 0.3]], V, F)
    with pytest.raises(CageError, match="on the cage"):
        ref.green_hessians([[1.0, 1.0, 0.3]], V, F)
