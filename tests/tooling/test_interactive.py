"""Chapter 5's demo callback, headless: a moved handle gives the warm-started solve's mesh,
reset gives the rest pose, bad moves are refused, and the widget scene builds off screen."""
import numpy as np
import pytest

from cagelab.book.interactive import HandleEditor
from cagelab.geometry.meshes import load_cage, load_mesh

from ..conftest import load_reference, ROOT


@pytest.fixture(scope="module")
def bar():
    import sys
    sys.path.insert(0, str(ROOT / "solutions"))       # vhm.py imports its chapter 4, green.py
    vhm, green = load_reference("vhm"), load_reference("green")
    V, F = load_mesh("bar")
    Vc, Fc = load_cage("bar")
    handles = np.array([[-1.9, 0, 0.3], [-1.9, 0.3, -0.2], [1.9, 0, 0.3], [1.9, 0.3, -0.2]])
    rigid = vhm.medial_points(V, F, 20)
    state = vhm.precompute(Vc, Fc, handles, rigid)
    phi, psi = green.green_coordinates(V, Vc, Fc)
    return vhm, state, phi, psi, V, F


def test_warm_start_sequence_is_reproduced(bar):
    vhm, state, phi, psi, V, F = bar
    editor = HandleEditor(vhm, state, phi, psi, iterations=2)
    goal = state["handles"].copy()
    goal[3] += [0.0, 0.0, 0.5]
    got = editor.move(3, goal[3])
    A, B, _ = vhm.solve(state, goal, iterations=2)
    assert np.abs(got - vhm.deform(phi, psi, A, B)).max() < 1e-12
    goal[2] += [0.0, 0.0, 0.5]
    got = editor.move(2, goal[2])
    A, B, _ = vhm.solve(state, goal, iterations=2, rotations=vhm.rotations_of(state, A, B))
    assert np.abs(got - vhm.deform(phi, psi, A, B)).max() < 1e-12
    assert got[:, 2].max() > V[:, 2].max() + 0.3          # the right end went up
    assert np.abs(editor.reset() - V).max() < 1e-9        # and back to rest


def test_bad_moves(bar):
    vhm, state, phi, psi, V, F = bar
    editor = HandleEditor(vhm, state, phi, psi)
    with pytest.raises(IndexError, match="does not exist"):
        editor.move(7, [0, 0, 0])
    with pytest.raises(ValueError, match="3 finite numbers"):
        editor.move(0, [0, np.nan, 0])


def test_widget_scene_builds_off_screen(bar):
    vhm, state, phi, psi, V, F = bar
    pl = HandleEditor(vhm, state, phi, psi).show(V, F, off_screen=True)
    assert len(pl.widgets.sphere_widgets) == len(state["handles"])
    pl.close()
