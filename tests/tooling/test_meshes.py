"""Tests of the course's meshes, cages, file reading, geometric checks and plotting."""
from __future__ import annotations

import sys

import numpy as np
import pytest

from cagelab.geometry import inside as geometry, meshes, shapes
from cagelab.geometry.validate import CageError, as_cage

MESH_NAMES = sorted(meshes.list_meshes())
CAGE_NAMES = sorted(meshes.list_cages())


def crossing_boxes():
    """Two unit-ish boxes overlapping in a corner, merged into one (self-intersecting) mesh;
    also returns the number of triangles of the first box."""
    V1, F1 = shapes.box_cage((0, 0, 0), (1, 1, 1))
    V2, F2 = shapes.box_cage((0.5, 0.4, 0.3), (1.5, 1.6, 1.7))
    return np.vstack([V1, V2]), np.vstack([F1, F2 + len(V1)]), len(F1)


# --- named meshes and cages -----------------------------------------------------------------

@pytest.mark.parametrize("name", MESH_NAMES)
def test_named_mesh_loads_closed_and_outward(name):
    V, F = meshes.load_mesh(name)
    assert V.dtype == np.float64 and V.ndim == 2 and V.shape[1] == 3
    assert F.dtype == np.int64 and F.ndim == 2 and F.shape[1] == 3
    as_cage(V, F)                          # every course mesh is closed and outward


@pytest.mark.parametrize("name", CAGE_NAMES)
def test_named_cage_is_valid(name):
    V, F = meshes.load_cage(name)
    assert V.dtype == np.float64 and F.dtype == np.int64
    as_cage(V, F)
    assert geometry.self_intersections(V, F) == [], f"cage {name!r} intersects itself"


def test_unknown_names_are_refused():
    with pytest.raises(meshes.MeshError, match="choose one of"):
        meshes.load_mesh("dragon")
    with pytest.raises(meshes.MeshError, match="choose one of"):
        meshes.load_cage("dragon")


def test_bar_mesh_is_fine_enough():
    V, F = meshes.load_mesh("bar")
    assert 2000 <= len(F) <= 5000


@pytest.mark.parametrize("name", ["ant", "bar", "sphere"])
def test_cage_encloses_its_mesh_without_crossing(name):
    V, F = meshes.load_mesh(name)
    Vc, Fc = meshes.load_cage(name)
    w = geometry.winding_number(V, Vc, Fc)
    worst = int(np.argmax(np.abs(w - 1)))
    assert abs(w[worst] - 1) < 1e-6, (f"{name} vertex {worst} is not inside its cage: "
                                      f"winding number {w[worst]}")
    crossings = geometry.mesh_intersections(V, F, Vc, Fc)
    assert crossings == [], f"{len(crossings)} {name}/cage triangle pairs meet, e.g. {crossings[0]}"


def test_ant_cage_is_small_and_in_one_piece():
    from cagelab.geometry.autocage import largest_component

    Vc, Fc = meshes.load_cage("ant")
    assert 100 <= len(Fc) <= 300
    assert len(largest_component(Vc, Fc)[1]) == len(Fc)


def test_ant_cage_loads_without_libigl(monkeypatch):
    monkeypatch.setitem(sys.modules, "igl", None)          # any `import igl` now fails
    V, F = meshes.load_cage("ant")
    assert len(F) > 0


def test_automatic_cage_reproduces_the_shipped_ant_cage():
    pytest.importorskip("igl")
    from cagelab.geometry.autocage import automatic_cage

    V, F = meshes.load_mesh("ant")
    Vc, Fc, offset = automatic_cage(V, F, target_faces=200)
    V0, F0 = meshes.load_cage("ant")
    assert np.array_equal(Fc, F0) and np.allclose(Vc, V0, atol=1e-9), (
        "cagelab/data/ant_cage.obj is stale: regenerate it with `python -m cagelab.geometry.autocage`")


def test_automatic_cage_reports_why_it_failed():
    pytest.importorskip("igl")
    from cagelab.geometry.autocage import automatic_cage

    V, F = meshes.load_mesh("ant")
    with pytest.raises(CageError, match="not inside"):
        automatic_cage(V, F, offsets=(0.05,), grid=40)


# --- icosphere ----------------------------------------------------------------------------

@pytest.mark.parametrize("s", [0, 1, 2, 3])
def test_icosphere_cage(s):
    V, F = shapes.icosphere_cage(s, radius=2.0, center=(1, 0, 0))
    assert F.shape == (20 * 4**s, 3) and V.shape == (10 * 4**s + 2, 3)
    as_cage(V, F)
    assert np.allclose(np.linalg.norm(V - [1, 0, 0], axis=1), 2.0)
    r = shapes.icosphere_inradius(s)
    assert geometry.winding_number([[1 + 1.999 * r, 0, 0]], V, F)[0] == pytest.approx(1)


# --- files -------------------------------------------------------------------------------

@pytest.mark.parametrize("ext", ["obj", "off", "ply"])
def test_write_read_round_trip_is_exact(tmp_path, ext):
    V, F = shapes.l_cage(scale=0.7)
    V = V + 1e-3 * np.sin(np.arange(V.size)).reshape(V.shape)   # digits that need float64
    path = tmp_path / f"cage.{ext}"
    meshes.write_mesh(path, V, F)
    V2, F2 = meshes.read_mesh(path)
    assert V2.dtype == np.float64 and F2.dtype == np.int64
    assert np.array_equal(V2, V) and np.array_equal(F2, F)


def test_write_read_round_trip_stl(tmp_path):
    V, F = shapes.l_cage(scale=0.7)
    path = tmp_path / "cage.stl"
    meshes.write_mesh(path, V, F)
    V2, F2 = meshes.read_mesh(path)          # STL is a float32 triangle soup, welded on read
    assert len(V2) == len(V) and len(F2) == len(F)
    assert np.allclose(V2[F2], V[F], atol=1e-6)
    as_cage(V2, F2)


def test_read_missing_file(tmp_path):
    with pytest.raises(meshes.MeshError, match="no such mesh file"):
        meshes.read_mesh(tmp_path / "missing.obj")


def test_read_unknown_extension(tmp_path):
    with pytest.raises(meshes.MeshError, match="extension"):
        meshes.read_mesh(tmp_path / "cage.vtk")


QUAD_FILES = {
    "obj": "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
    "off": "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
    "ply": ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
            "end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"),
}


@pytest.mark.parametrize("ext", sorted(QUAD_FILES))
def test_read_refuses_quads(tmp_path, ext):
    path = tmp_path / f"quad.{ext}"
    path.write_text(QUAD_FILES[ext])
    with pytest.raises(meshes.MeshError, match="not triangles"):
        meshes.read_mesh(path)
    V, F = meshes.read_mesh(path, triangulate=True)
    assert V.shape == (4, 3) and F.shape == (2, 3)


def test_read_refuses_a_file_without_triangles(tmp_path):
    path = tmp_path / "points.obj"
    path.write_text("v 0 0 0\nv 1 0 0\n")
    with pytest.raises(meshes.MeshError, match="no triangles"):
        meshes.read_mesh(path)


# --- winding number and intersections ------------------------------------------------------

def test_winding_number_is_one_inside_zero_outside_a_box():
    V, F = shapes.box_cage()
    rng = np.random.default_rng(1)
    P = rng.uniform(-2, 2, (500, 3))
    P = P[np.abs(np.abs(P).max(axis=1) - 1) > 1e-3]          # away from the surface
    inside = (np.abs(P) < 1).all(axis=1)
    w = geometry.winding_number(P, V, F)
    assert np.allclose(w[inside], 1, atol=1e-12) and np.allclose(w[~inside], 0, atol=1e-12)
    assert geometry.winding_number([[1, 0.2, 0.3]], V, F)[0] == pytest.approx(0.5)
    assert geometry.winding_number([[0, 0, 0]], V, F[:, ::-1])[0] == pytest.approx(-1)


def test_winding_number_on_a_nonconvex_cage():
    V, F = shapes.l_cage()
    w = geometry.winding_number([[0.5, 0.5, 0.5], [1.5, 1.5, 0.5], [1.5, 0.5, 0.5]], V, F)
    assert np.allclose(w, [1, 0, 1], atol=1e-12)


def test_check_encloses_names_the_worst_point():
    V, F = shapes.box_cage()
    geometry.check_encloses([[0, 0, 0], [0.9, 0.9, -0.9]], V, F)
    with pytest.raises(CageError, match="point 1"):
        geometry.check_encloses([[0, 0, 0], [3, 0, 0]], V, F)


def test_self_intersections_finds_two_crossing_boxes():
    V, F, t1 = crossing_boxes()
    pairs = geometry.self_intersections(V, F)
    assert pairs, "the two boxes cross but no intersecting pair was found"
    assert all(i < t1 <= j for i, j in pairs), "a box was reported to intersect itself"
    assert geometry.self_intersections(V[:8], F[:t1]) == []


@pytest.mark.parametrize("name", ["box", "l", "notched"])
def test_self_intersections_ignores_neighbours(name):
    V, F = meshes.load_cage(name)
    assert geometry.self_intersections(V, F) == []


def test_self_intersections_finds_a_fold():
    V, F = shapes.grid_box_cage((0, 0, 0), (2, 1, 1), (2, 1, 1))
    top_middle = np.flatnonzero((V[:, 0] == 1) & (V[:, 2] == 1))
    V = V.copy()
    V[top_middle, 2] = -0.5                    # push the top's middle edge through the bottom
    assert geometry.self_intersections(V, F)


def test_mesh_intersections_between_crossing_boxes():
    V, F, t1 = crossing_boxes()
    pairs = geometry.mesh_intersections(V[:8], F[:t1], V[8:], F[t1:] - 8)
    assert set(pairs) == {(i, j - t1) for i, j in geometry.self_intersections(V, F)}
    inner = shapes.box_cage((0.2, 0.2, 0.2), (0.8, 0.8, 0.8))
    assert geometry.mesh_intersections(*inner, V[:8], F[:t1]) == []


def test_intersections_agree_with_cgal_on_random_triangles():
    cgal = pytest.importorskip("igl.copyleft.cgal")
    rng = np.random.default_rng(7)
    for _ in range(10):
        VA, VB = rng.random((30, 3)), rng.random((30, 3))
        FA = np.array([rng.choice(30, 3, replace=False) for _ in range(15)])
        FB = np.array([rng.choice(30, 3, replace=False) for _ in range(15)])
        mine = set(geometry.mesh_intersections(VA, FA, VB, FB))
        result = cgal.intersect_other(VA, FA, VB, FB, detect_only=True)
        ref = {tuple(p) for p in np.asarray(result[0]).tolist()}
        assert mine == ref


# --- plotting -----------------------------------------------------------------------------

@pytest.fixture
def offscreen(monkeypatch):
    pv = pytest.importorskip("pyvista")
    monkeypatch.setattr(pv, "OFF_SCREEN", True)
    return pv


def assert_picture(path):
    import matplotlib.image

    assert path.exists() and path.stat().st_size > 0
    image = matplotlib.image.imread(path)
    assert image.std() > 0.01, f"{path.name} is blank"


def test_plotting_makes_pictures_off_screen(offscreen, tmp_path):
    from cagelab.book import plotting

    V, F = meshes.load_mesh("ant")
    Vc, Fc = meshes.load_cage("ant")
    size = (160, 120)
    pl = plotting.plot_cage(V, F, Vc, Fc, screenshot=tmp_path / "cage.png", window_size=size)
    assert pl.off_screen
    pl.close()
    values = np.linspace(-1, 1, len(V))
    plotting.plot_weights(V, F, values, Vc, Fc, highlight_vertex=0,
                          screenshot=tmp_path / "weights.png", window_size=size).close()
    plotting.plot_side_by_side([("rest", V, F, Vc, Fc), ("moved", V + 1, F, None, None)],
                               screenshot=tmp_path / "pair.png", window_size=(320, 120)).close()
    for name in ("cage.png", "weights.png", "pair.png"):
        assert_picture(tmp_path / name)


def test_plot_weights_refuses_wrong_lengths(offscreen):
    from cagelab.book import plotting

    V, F = shapes.box_cage()
    with pytest.raises(ValueError, match="one entry per mesh vertex"):
        plotting.plot_weights(V, F, np.zeros(3))


def test_to_polydata_keeps_the_mesh():
    from cagelab.book.plotting import to_polydata

    V, F = shapes.l_cage()
    mesh = to_polydata(V, F)
    assert mesh.n_points == len(V) and mesh.n_cells == len(F)
    assert np.array_equal(mesh.faces.reshape(-1, 4)[:, 1:], F)


def test_set_backend_trame_when_installed():
    from cagelab.book import plotting

    assert plotting.set_backend("trame") == "trame"      # pinned in requirements.txt
    assert plotting.set_backend("static") == "static"


def test_set_backend_falls_back_to_static_without_trame(capsys, monkeypatch):
    from cagelab.book import plotting

    monkeypatch.setitem(sys.modules, "trame", None)         # as if it were not installed
    assert plotting.set_backend("trame") == "static"
    assert "trame" in capsys.readouterr().err
    assert plotting.set_backend("static") == "static"
