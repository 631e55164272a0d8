"""Chapter 6, exercises 6.1 and 6.2: what makes a cage a cage, and the cheap algorithm.

Each wrong cage below is built to fail one check only (verified here with the course's own
geometry, independently of the implementation): the implementation must report that check,
by the name it starts its message with, and no other. Automatic cages are checked
independently too: a valid closed outward cage (``as_cage``), one piece, no
self-intersection, every shape vertex at winding number 1 (1e-6), no shape/cage crossing,
within the face budget.
"""
import numpy as np
import pytest

from cagelab.geometry import shapes
from cagelab.geometry.autocage import largest_component
from cagelab.geometry.inside import mesh_intersections, self_intersections, winding_number
from cagelab.geometry.meshes import load_cage, load_mesh
from cagelab.geometry.validate import CageError, as_cage
from cagelab.grading.checks import PropertyFailure, call

from .helpers import box_mesh

ex = pytest.mark.exercise
CHECKS = ("valid", "outward", "one component", "self-intersection", "inside", "crossing")


def merge(*meshes):
    """One (V, F) of several meshes."""
    Vs, Fs, offset = [], [], 0
    for V, F in meshes:
        Vs.append(V)
        Fs.append(np.asarray(F) + offset)
        offset += len(V)
    return np.vstack(Vs), np.vstack(Fs)


def tetrahedron(points):
    """A closed outward tetrahedron on 4 points (4, 3)."""
    P = np.asarray(points, dtype=float)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    if np.dot(np.cross(P[1] - P[0], P[2] - P[0]), P[3] - P[0]) < 0:
        F = F[:, ::-1]
    return P, F


def wrong_cages():
    """{check: (V_cage, F_cage, V, F)}: a cage and a shape failing that check alone."""
    shape = box_mesh((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5))
    Vb, Fb = shapes.box_cage()
    cases = {
        "valid": (Vb, Fb[1:], *shape),                                     # a hole
        "outward": (Vb, Fb[:, ::-1], *shape),
        "one component": (*merge((Vb, Fb), shapes.box_cage((3, 3, 3), (4, 4, 4))), *shape),
        "inside": (Vb, Fb, *merge(shape, box_mesh((2, 2, 2), (2.5, 2.5, 2.5)))),
    }
    # A bar cage one of whose top vertices is pushed through the bottom face, far from the
    # shape: its fan of triangles crosses the bottom.
    Vc, Fc = shapes.grid_box_cage((-2.2, -0.7, -0.7), (2.2, 0.7, 0.7), (8, 2, 2))
    Vc = Vc.copy()
    Vc[np.argmin(np.linalg.norm(Vc - [1.65, 0.0, 0.7], axis=1)), 2] = -0.9
    cases["self-intersection"] = (Vc, Fc, *box_mesh((-1.9, -0.3, -0.3), (-1.5, 0.3, 0.3)))
    # The L-shaped cage and a thin tetrahedron from one arm to the other: its vertices are
    # inside, its long edges cut across the missing corner.
    cases["crossing"] = (*shapes.l_cage(), *tetrahedron([[1.8, 0.5, 0.3], [0.5, 1.8, 0.3],
                                                         [1.7, 0.5, 0.7], [0.5, 1.7, 0.6]]))
    return cases


def independent_problems(V_cage, F_cage, V, F):
    """The checks a cage fails, by the course's own geometry."""
    try:
        V_cage, F_cage = as_cage(V_cage, F_cage, require_outward=False)
    except CageError:
        return {"valid"}
    failed = set()
    try:
        as_cage(V_cage, F_cage)
    except CageError:
        failed.add("outward")
    if len(largest_component(V_cage, F_cage)[1]) != len(F_cage):
        failed.add("one component")
    if self_intersections(V_cage, F_cage):
        failed.add("self-intersection")
    if (np.abs(np.abs(winding_number(V, V_cage, F_cage)) - 1) > 1e-6).any():
        failed.add("inside")
    if mesh_intersections(V, F, V_cage, F_cage):
        failed.add("crossing")
    return failed


def checks_named(problems):
    """The check names the problems start with."""
    if not isinstance(problems, list) or not all(isinstance(p, str) for p in problems):
        raise PropertyFailure(f"cage_problems must return a list of str, got {problems!r}")
    return {p.split(":")[0].strip() for p in problems}


def expect_only(impl, check):
    V_cage, F_cage, V, F = wrong_cages()[check]
    assert independent_problems(V_cage, F_cage, V, F) == {check}, "test case broken"
    problems = call(impl.transfer.cage_problems, V_cage, F_cage, V, F)
    named = checks_named(problems)
    if named != {check}:
        raise PropertyFailure(f"a cage that fails the {check!r} check only: cage_problems reports "
                              f"{sorted(named) or 'nothing'} ({problems}); each problem starts with "
                              f"its check's name, one of {CHECKS}")


# --- Exercise 6.1 ---------------------------------------------------------------------------

@ex("6.1", points=1)
def test_course_cages_have_no_problems(impl):
    """The shipped cages of the ant, the bar and the sphere are cages of their meshes: no
    problem reported."""
    for name in ("ant", "bar", "sphere"):
        V, F = load_mesh(name)
        problems = call(impl.transfer.cage_problems, *load_cage(name), V, F)
        if problems != []:
            raise PropertyFailure(f"the {name}'s shipped cage is a valid cage of the {name}, "
                                  f"but cage_problems reports {problems!r}")


@ex("6.1", points=0.75)
def test_open_inward_and_split_cages(impl):
    """A cage with a hole ('valid', reported alone), an inward one ('outward': not 'inside',
    the winding numbers are -1) and one in two pieces ('one component')."""
    for check in ("valid", "outward", "one component"):
        expect_only(impl, check)


@ex("6.1", points=0.75)
def test_folded_cage_outside_vertex_and_crossing(impl):
    """A cage folded through itself ('self-intersection'), a shape with a part left outside
    ('inside'), and a shape whose vertices are all inside a non-convex cage but whose edges
    leave it ('crossing')."""
    for check in ("self-intersection", "inside", "crossing"):
        expect_only(impl, check)


# --- Exercise 6.2 ---------------------------------------------------------------------------

BAR_SETTINGS = {"target_faces": 60, "grid": 30, "offsets": (0.05, 0.075, 0.1, 0.125, 0.15, 0.2)}


def automatic(impl, V, F, **settings):
    result = call(impl.transfer.automatic_cage, V, F, **settings)
    if not (isinstance(result, (tuple, list)) and len(result) == 3):
        raise PropertyFailure(f"automatic_cage must return (V_cage, F_cage, offset), got {type(result)}")
    return result


@ex("6.2", points=1.5)
def test_automatic_cage_passes_every_check(impl):
    """The bar with a 60-triangle budget on a 30-cell grid: the cage returned passes every
    check (by the course's own geometry), has at most 60 triangles and used one of the offsets
    given. Decimation pulls the cage inwards, so checking the offset surface before
    decimating is not enough."""
    V, F = load_mesh("bar")
    Vc, Fc, offset = automatic(impl, V, F, **BAR_SETTINGS)
    failed = independent_problems(np.asarray(Vc), np.asarray(Fc), V, F)
    if failed:
        raise PropertyFailure(f"the automatic cage of the bar (offset {offset}) fails the checks "
                              f"{sorted(failed)}: run cage_problems on the decimated cage")
    if len(Fc) > BAR_SETTINGS["target_faces"]:
        raise PropertyFailure(f"{len(Fc)} triangles, more than the budget of 60")
    if not any(np.isclose(offset, o) for o in BAR_SETTINGS["offsets"]):
        raise PropertyFailure(f"offset {offset} is not one of the offsets tried {BAR_SETTINGS['offsets']}")


@ex("6.2", points=0.5)
def test_offset_grows_only_as_far_as_needed(impl):
    """The offset returned is the first that works: started at it, the algorithm returns the
    same cage at once; each smaller offset, tried alone, raises CageError."""
    V, F = load_mesh("bar")
    Vc, Fc, offset = automatic(impl, V, F, **BAR_SETTINGS)
    settings = dict(BAR_SETTINGS)
    settings["offsets"] = (offset,)
    Vc2, Fc2, offset2 = automatic(impl, V, F, **settings)
    if offset2 != offset or not np.array_equal(Fc2, Fc) or not np.allclose(Vc2, Vc, atol=1e-12):
        raise PropertyFailure(f"started at offset {offset} the algorithm gives another cage")
    for smaller in [o for o in BAR_SETTINGS["offsets"] if o < offset - 1e-12]:
        settings["offsets"] = (smaller,)
        try:
            call(impl.transfer.automatic_cage, V, F, **settings)
        except CageError:
            continue
        raise PropertyFailure(f"offset {smaller} alone gives a cage, yet offset {offset} was "
                              "returned: return the first offset whose cage passes the checks")


@ex("6.2", points=0.5)
def test_failure_says_what_failed_at_each_offset(impl):
    """When no offset works, a CageError names each offset tried and the checks that failed
    there; bad settings (no offsets, a negative one, a budget of 2) are CageErrors too."""
    V, F = load_mesh("bar")
    settings = dict(BAR_SETTINGS, offsets=(0.01, 0.02))
    with pytest.raises(CageError) as info:
        call(impl.transfer.automatic_cage, V, F, **settings)
    message = str(info.value)
    for wanted in ("0.01", "0.02", "inside"):
        if wanted not in message:
            raise PropertyFailure(f"the error should name each offset and the failed checks; "
                                  f"{wanted!r} is missing from: {message}")
    for bad in ({"offsets": ()}, {"offsets": (-0.1,)}, {"target_faces": 2}):
        with pytest.raises(CageError):
            call(impl.transfer.automatic_cage, V, F, **dict(BAR_SETTINGS, **bad))
