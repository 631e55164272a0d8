"""cagelab.book.plotting: the colour maps of weight fields, and the files the notebooks write
for the built book (interactive scenes, the decks' figures)."""
from __future__ import annotations

import sys

import numpy as np
import pytest

from cagelab.book import plotting


@pytest.fixture
def book_root(tmp_path, monkeypatch):
    monkeypatch.setattr(plotting, "ROOT", tmp_path)
    return tmp_path


def _bar_range(pl):
    mapper = pl.mapper
    return mapper.lookup_table.scalar_range if hasattr(mapper, "lookup_table") else mapper.scalar_range


def test_positive_weights_get_a_sequential_map_signed_ones_a_diverging_one():
    import pyvista as pv
    pv.OFF_SCREEN = True
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2]])
    positive = plotting.plot_weights(V, F, np.array([0.1, 0.5, 0.2]), off_screen=True)
    signed = plotting.plot_weights(V, F, np.array([-0.1, 0.5, 0.2]), off_screen=True)
    assert _bar_range(positive) == pytest.approx((0.0, 0.5))
    assert _bar_range(signed) == pytest.approx((-0.5, 0.5))
    both = plotting.plot_weights(V, F, np.array([0.1, 0.5, 0.2]), symmetric=True, off_screen=True)
    assert _bar_range(both) == pytest.approx((-0.5, 0.5))
    for pl in (positive, signed, both):
        pl.close()


def test_files_for_the_book_go_under_build_book_files(book_root):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = plotting.save_figure(fig, "a-line")
    plt.close(fig)
    assert path == book_root / "_build" / "book_files" / "figures" / "a-line.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="name must be"):
        plotting.save_figure(fig, "../escape")
    with pytest.raises(ValueError, match="pyvista Plotter or a matplotlib Figure"):
        plotting.save_figure(object(), "x")


def test_an_interactive_scene_is_one_offline_file_shown_in_an_iframe(book_root):
    pytest.importorskip("trame_vtk")
    import pyvista as pv
    pv.OFF_SCREEN = True
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    pl = plotting.plot_cage(V, F, V, F, off_screen=True)
    shown = plotting.interactive_scene(pl, "tetra", 'a "tetrahedron"')
    pl.close()
    path = book_root / "_build" / "book_files" / "scenes" / "tetra.html"
    text = path.read_text()
    assert "trame_vtklocal.module.wasm" not in sys.modules     # no WebAssembly download
    assert "<script" in text and 'src="http' not in text and "src='http" not in text
    assert "kitware.github.io/vtk-js/icon" not in text               # its icons: ours
    assert 'src="../scenes/tetra.html"' in shown.data and "&quot;tetrahedron&quot;" in shown.data
