"""Pictures of meshes, cages and weight fields with pyvista.

Each function returns a ``pyvista.Plotter``: call ``pl.show()`` in a notebook, or pass
``screenshot="file.png"`` to save an image. Without a display (CI, the book build) or with
``pyvista.OFF_SCREEN = True`` the plotter renders off-screen.

In notebooks, ``set_backend("static")`` (the default, used by the book) shows still images
and ``set_backend("trame")`` interactive views in a live Jupyter session.

The built book gets two kinds of files from the notebooks, written under ``_build/book_files/``
(copied to the root of ``_build/html`` by ``html_extra_path`` in ``_config.yml``):

* :func:`interactive_scene` exports a plotter as a self-contained vtk.js page
  (``scenes/NAME.html``, rotate and zoom it in the browser, no network) and shows it in the
  page in an iframe, under the static picture, which stays for print;
* :func:`save_figure` saves a figure as ``figures/NAME.png`` for the lecture decks
  (``lectures/*.md`` show ``![alt](../figures/NAME.png)``).

Examples
--------
>>> from cagelab.geometry.meshes import load_mesh, load_cage
>>> pl = plot_cage(*load_mesh("ant"), *load_cage("ant"), screenshot="ant.png")  # doctest: +SKIP
"""
from __future__ import annotations

import contextlib
import html
import os
import re
import sys
import warnings
from pathlib import Path

import numpy as np

from cagelab.grading.exercises import ROOT

__all__ = ["set_backend", "to_polydata", "plot_cage", "plot_weights", "plot_side_by_side",
           "book_files", "interactive_scene", "save_figure", "SCALAR_BAR", "SCALAR_BAR_BELOW"]

WINDOW_SIZE = (800, 600)
MESH_COLOR = "#d9c8a9"
CAGE_COLOR = "#1f4e9c"

#: The colour bar of a weight field: upright at the right edge, clear of the title (top
#: left) and of a mesh centred in the window.
SCALAR_BAR = {"title": "weight", "vertical": True, "position_x": 0.87, "position_y": 0.12,
              "width": 0.06, "height": 0.7, "fmt": "%.3g", "n_labels": 5}
#: The colour bar of a panel of a multi-panel plotter (``shape=(1, k)``): across the bottom
#: of the panel, where a long shape seen from the side leaves room.
SCALAR_BAR_BELOW = {"vertical": False, "position_x": 0.2, "position_y": 0.04, "width": 0.6,
                    "height": 0.08, "fmt": "%.3g", "n_labels": 4}

_backend = "static"


def set_backend(name="static"):
    """Choose how ``pl.show()`` displays in Jupyter: "static" (images) or "trame"
    (interactive, needs the trame packages; falls back to "static" with a message).

    Returns
    -------
    name : str, the backend in use.
    """
    global _backend
    import pyvista as pv

    if name not in ("static", "trame"):
        raise ValueError(f"backend must be 'static' or 'trame', got {name!r}.")
    if name == "trame":
        try:
            import trame  # noqa: F401
            import trame_vtk  # noqa: F401
        except ImportError:
            print("cagelab.book.plotting: trame is not installed, using static images "
                  "(pip install 'pyvista[jupyter]' for interactive views).", file=sys.stderr)
            name = "static"
    try:
        pv.set_jupyter_backend(name)
    except Exception as exc:                       # e.g. outside Jupyter, or trame broken
        if name != "static":
            print(f"cagelab.book.plotting: {exc}; using static images.", file=sys.stderr)
            name = "static"
            pv.set_jupyter_backend(name)
    _backend = name
    return name


def _headless():
    """True when nothing can open a window: no X or Wayland display on Linux."""
    return sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                     or os.environ.get("WAYLAND_DISPLAY"))


def _plotter(shape=(1, 1), window_size=WINDOW_SIZE, off_screen=None):
    import pyvista as pv

    if off_screen is None:
        off_screen = bool(pv.OFF_SCREEN) or _headless()
    return pv.Plotter(shape=shape, window_size=list(window_size), off_screen=off_screen)


def _finish(pl, screenshot):
    if screenshot is not None:
        pl.screenshot(os.fspath(screenshot))
    return pl


def to_polydata(V, F):
    """The triangle mesh ``(V, F)`` (V (m, 3), F (t, 3) int) as a ``pyvista.PolyData``."""
    import pyvista as pv

    F = np.asarray(F, dtype=np.int64)
    cells = np.hstack([np.full((len(F), 1), 3, dtype=np.int64), F]).ravel()
    return pv.PolyData(np.asarray(V, dtype=np.float64), cells)


def _add_cage(pl, V_cage, F_cage, color=CAGE_COLOR, vertices=True):
    cage = to_polydata(V_cage, F_cage)
    pl.add_mesh(cage, style="wireframe", color=color, line_width=2)
    if vertices:
        pl.add_points(np.asarray(V_cage, float), color=color, point_size=8,
                      render_points_as_spheres=True)


def plot_cage(V_mesh, F_mesh, V_cage, F_cage, title=None, mesh_color=MESH_COLOR,
              cage_color=CAGE_COLOR, screenshot=None, window_size=WINDOW_SIZE, off_screen=None):
    """A mesh (shaded) inside its cage (wireframe and vertices).

    Parameters
    ----------
    V_mesh : (n, 3) float, F_mesh : (s, 3) int
        The shape.
    V_cage : (m, 3) float, F_cage : (t, 3) int
        The cage.
    title : str, optional
    screenshot : path, optional
        Save the picture there.
    window_size : (width, height)
    off_screen : bool, optional
        Default: off-screen when there is no display or ``pyvista.OFF_SCREEN`` is set.

    Returns
    -------
    pl : pyvista.Plotter
    """
    pl = _plotter(window_size=window_size, off_screen=off_screen)
    pl.add_mesh(to_polydata(V_mesh, F_mesh), color=mesh_color, smooth_shading=False)
    _add_cage(pl, V_cage, F_cage, cage_color)
    if title:
        pl.add_text(title, font_size=12)
    return _finish(pl, screenshot)


def plot_weights(V, F, values, V_cage=None, F_cage=None, highlight_vertex=None, cmap=None,
                 symmetric=None, title=None, screenshot=None, window_size=WINDOW_SIZE, off_screen=None):
    """A scalar field on a mesh, with the cage and one highlighted cage vertex if given.
    Values with a negative part get a diverging map centred at 0 (so negative weights stand
    out); values that are all >= 0 a sequential one from 0 to their maximum.

    Parameters
    ----------
    V : (n, 3) float, F : (s, 3) int
        The mesh that carries the values.
    values : (n,) float, or (n, m) float
        One value per mesh vertex; a weight matrix (n, m) is allowed together with
        ``highlight_vertex``, whose column is shown.
    V_cage : (m, 3) float, F_cage : (t, 3) int, optional
        Drawn as a wireframe.
    highlight_vertex : int, optional
        Cage vertex to mark (for example the one whose weight is shown).
    cmap : str, optional
        A matplotlib colormap; default "RdBu_r" (diverging) when some value is negative,
        else "Reds" (sequential, white at 0).
    symmetric : bool, optional
        Colour range [-max|v|, max|v|] (True) or [0, max v] (False); default: True when some
        value is negative. Give True to compare a positive field with a signed one.

    Returns
    -------
    pl : pyvista.Plotter
    """
    values = np.asarray(values, dtype=np.float64)
    if values.ndim == 2:
        if highlight_vertex is None:
            raise ValueError("values is a (n, m) matrix: give highlight_vertex to pick a column.")
        values = values[:, highlight_vertex]
    if values.shape != (len(V),):
        raise ValueError(f"values must have one entry per mesh vertex ({len(V)}), "
                         f"got shape {values.shape}.")
    limit = float(np.abs(values).max()) or 1.0
    signed = bool((values < 0).any()) if symmetric is None else bool(symmetric)
    if cmap is None:
        cmap = "RdBu_r" if signed else "Reds"
    pl = _plotter(window_size=window_size, off_screen=off_screen)
    mesh = to_polydata(V, F)
    mesh.point_data["weight"] = values
    pl.add_mesh(mesh, scalars="weight", cmap=cmap, clim=[-limit, limit] if signed else [0.0, limit],
                scalar_bar_args=SCALAR_BAR)
    if V_cage is not None and F_cage is not None:
        _add_cage(pl, V_cage, F_cage, color="#444444", vertices=False)
    if highlight_vertex is not None and V_cage is not None:
        pl.add_points(np.asarray(V_cage, float)[[highlight_vertex]], color="gold",
                      point_size=16, render_points_as_spheres=True)
    if title:
        pl.add_text(title, font_size=12)
    return _finish(pl, screenshot)


def plot_side_by_side(panels, link_views=True, mesh_color=MESH_COLOR, cage_color=CAGE_COLOR,
                      screenshot=None, window_size=None, off_screen=None):
    """Several meshes with their cages in a row, e.g. rest pose beside deformed pose.

    Parameters
    ----------
    panels : list of (title, V, F, V_cage, F_cage)
        One panel each: mesh ``V`` (n, 3), ``F`` (s, 3) and cage ``V_cage`` (m, 3),
        ``F_cage`` (t, 3); the cage may be ``None``.
    link_views : bool
        Rotate all panels together.

    Returns
    -------
    pl : pyvista.Plotter
    """
    panels = list(panels)
    if window_size is None:
        window_size = (400 * len(panels), 400)
    pl = _plotter(shape=(1, len(panels)), window_size=window_size, off_screen=off_screen)
    for k, (title, V, F, V_cage, F_cage) in enumerate(panels):
        pl.subplot(0, k)
        pl.add_mesh(to_polydata(V, F), color=mesh_color)
        if V_cage is not None and F_cage is not None:
            _add_cage(pl, V_cage, F_cage, cage_color)
        if title:
            pl.add_text(title, font_size=12)
    if link_views and len(panels) > 1:
        pl.link_views()
    return _finish(pl, screenshot)


def book_files(kind):
    """The directory ``_build/book_files/<kind>`` (created), copied into the built book as
    ``<kind>/`` (``html_extra_path`` in ``_config.yml``)."""
    folder = ROOT / "_build" / "book_files" / kind
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _check_name(name):
    if not re.fullmatch(r"[a-z0-9][a-z0-9-]*", str(name)):
        raise ValueError(f"name must be lower-case letters, digits and '-' (a file name), got {name!r}.")
    return str(name)


#: The icons vtk.js's viewer links from its web site (a request off the machine).
_VTKJS_ICON = re.compile(r"https://kitware\.github\.io/vtk-js/icon/favicon-\$\{\w+\}x\$\{\w+\}\.png")


@contextlib.contextmanager
def _without_vtk_wasm():
    """Make the optional import of ``trame.widgets.vtklocal`` fail while a scene is exported.

    The export starts trame-pyvista's trame server, which loads trame-vtklocal when it is
    installed, and that downloads VTK's WebAssembly build from gitlab.kitware.com (a request
    off the machine, and an error printed in the page when there is no network). The export
    needs none of it: vtk.js is inlined in the scene.
    """
    name = "trame.widgets.vtklocal"
    missing = object()
    saved = sys.modules.get(name, missing)
    if saved is missing:
        sys.modules[name] = None                    # `import` now raises ImportError
    try:
        yield
    finally:
        if saved is missing and sys.modules.get(name, missing) is None:
            del sys.modules[name]


def interactive_scene(pl, name, alt, height=420):
    """Export the plotter ``pl`` as an interactive vtk.js scene for the book and show it.

    The scene is one self-contained HTML file (pyvista's trame export: vtk.js inlined, no
    network), written to ``_build/book_files/scenes/<name>.html``; the built page shows it in
    an iframe (``../scenes/<name>.html``): drag to rotate, scroll to zoom. Show the static
    picture too (``pl.show()`` after this call): it is what a printed page keeps.

    Parameters
    ----------
    pl : pyvista.Plotter, the scene, with its camera set.
    name : str, file name without extension (lower case, digits, '-').
    alt : str, what the scene shows (the iframe's title, read by screen readers).
    height : int, the iframe's height in CSS pixels.

    Returns
    -------
    IPython.display.HTML, the iframe (displayed when it is a cell's last value).
    """
    from IPython.display import HTML

    path = book_files("scenes") / f"{_check_name(name)}.html"
    with warnings.catch_warnings(), _without_vtk_wasm():   # Plotter.export_html: deprecated in 0.49
        warnings.simplefilter("ignore")
        if hasattr(pl, "trame") and hasattr(pl.trame, "export_html"):
            pl.trame.export_html(path)
        else:                                       # pyvista < 0.49
            pl.export_html(path)
    # vtk.js adds favicons from kitware.github.io to the page: the book's own icon instead
    path.write_text(_VTKJS_ICON.sub("../favicon.ico", path.read_text(encoding="utf-8")),
                    encoding="utf-8")
    size = path.stat().st_size
    src = f"../scenes/{path.name}"
    return HTML(f'<div class="cagelab-scene"><iframe src="{src}" title="{html.escape(alt)}" '
                f'style="width: 100%; height: {int(height)}px; border: 1px solid #ccc;" '
                f'loading="eager"></iframe><p class="cagelab-scene-note">Interactive: drag to '
                f'rotate, scroll to zoom, shift-drag to pan ({size / 1e6:.1f} MB, '
                f'<a href="{src}">full window</a>).</p></div>')


def save_figure(figure, name, dpi=110):
    """Save a figure for the lecture decks as ``_build/book_files/figures/<name>.png`` (shown in
    a deck as ``![alt](../figures/<name>.png)``).

    Parameters
    ----------
    figure : pyvista.Plotter or matplotlib.figure.Figure
    name : str, file name without extension (lower case, digits, '-').
    dpi : int, resolution of a matplotlib figure.

    Returns
    -------
    path : pathlib.Path of the PNG.
    """
    path = book_files("figures") / f"{_check_name(name)}.png"
    if hasattr(figure, "savefig"):
        figure.savefig(path, dpi=dpi, bbox_inches="tight")
    elif hasattr(figure, "screenshot"):
        figure.screenshot(os.fspath(path))
    else:
        raise ValueError(f"save_figure needs a pyvista Plotter or a matplotlib Figure, "
                         f"got {type(figure).__name__}.")
    return Path(path)
