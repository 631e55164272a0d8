"""Named meshes and cages of the course, and reading / writing mesh files.

Everything here works offline: the ant, the nut and the sphere are the example files that
ship inside pyvista (pyvista never downloads them), the bar and the creatures of chapter 6
("dog", "dachshund", "giraffe", "ring_dog", "merged_dog", :mod:`cagelab.geometry.creatures`)
are generated, and the ant's and the creatures' cages are data files of this package made by
:mod:`cagelab.geometry.autocage`.

Every function returns ``(V, F)``: vertices (m, 3) float64 and triangles (t, 3) int64,
counter-clockwise seen from outside.

Examples
--------
>>> V, F = load_mesh("ant")
>>> Vc, Fc = load_cage("ant")
>>> V.shape, F.shape
((486, 3), (912, 3))
"""
from __future__ import annotations

import os
from importlib import resources

import numpy as np

from cagelab.geometry.shapes import (box_cage, grid_box_cage, icosphere_cage, icosphere_inradius,
                            l_cage, notched_box_cage)
from cagelab.geometry.validate import CageError

__all__ = ["MeshError", "list_meshes", "load_mesh", "list_cages", "load_cage",
           "read_mesh", "write_mesh"]


class MeshError(CageError):
    """Raised when a mesh file or a mesh name cannot be used (a ``ValueError``)."""


# --- named meshes -------------------------------------------------------------------------

_PYVISTA_FILES = {"ant": "ant.ply", "nut": "nut.ply", "sphere": "sphere.ply"}

BAR_LO, BAR_HI, BAR_DIVISIONS = (-2.0, -0.5, -0.5), (2.0, 0.5, 0.5), (48, 8, 8)


def _pyvista_example_path(name):
    """Path of pyvista's bundled example file for ``name``, or None when it is not there
    (found without importing pyvista)."""
    import importlib.util

    spec = importlib.util.find_spec("pyvista")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = os.path.join(list(spec.submodule_search_locations)[0], "examples", _PYVISTA_FILES[name])
    return path if os.path.isfile(path) else None


def _pyvista_example(name):
    """Read one of pyvista's bundled example files (never downloads), triangulated and
    cleaned, as float64 / int64 arrays."""
    import pyvista as pv

    path = _pyvista_example_path(name)
    if path is None:
        raise MeshError(f"pyvista's example file {_PYVISTA_FILES[name]} is not installed: "
                        "install pyvista, which bundles it.")
    mesh = pv.read(path).triangulate().clean()
    F = mesh.faces.reshape(-1, 4)[:, 1:]
    return np.asarray(mesh.points, dtype=np.float64), np.asarray(F, dtype=np.int64)


def _bar():
    """A 4 x 1 x 1 bar along x, its faces fine grids (3328 triangles)."""
    return grid_box_cage(BAR_LO, BAR_HI, BAR_DIVISIONS)


_MESHES = {
    "ant": ("pyvista's ant: 486 vertices, 912 triangles, 15 overlapping closed parts",
            lambda: _pyvista_example("ant")),
    "nut": ("pyvista's nut: 523 vertices, 1046 triangles, one closed part",
            lambda: _pyvista_example("nut")),
    "sphere": ("pyvista's sphere: 422 vertices, 840 triangles, radius about 126",
               lambda: _pyvista_example("sphere")),
    "bar": ("a generated 4 x 1 x 1 bar along x: 1666 vertices, 3328 triangles", _bar),
}


def _creature_mesh(name):
    from cagelab.geometry.creatures import creature

    c = creature(name)
    return c["V"], c["F"]


def _creature_cage(name):
    from cagelab.geometry.creatures import creature_cage

    return creature_cage(name)


_CREATURES = {  # the names of cagelab.geometry.creatures.CREATURES (not imported: it needs libigl)
    "dog": "reference proportions",
    "dachshund": "long body, short legs",
    "giraffe": "long neck and legs",
    "ring_dog": "the dog with its tail fused to its back (genus 1)",
    "merged_dog": "the dog with its front legs merged into one",
}
_MESHES.update({name: (f"generated quadruped of chapter 6: {doc}",
                       lambda name=name: _creature_mesh(name))
                for name, doc in _CREATURES.items()})


def _available(name):
    return name not in _PYVISTA_FILES or _pyvista_example_path(name) is not None


def list_meshes():
    """Names accepted by :func:`load_mesh`, each with a one-line description (dict). The
    pyvista examples are listed only when their files are installed."""
    return {name: doc for name, (doc, _) in _MESHES.items() if _available(name)}


def load_mesh(name):
    """A named shape of the course.

    Parameters
    ----------
    name : str
        One of ``list_meshes()``: "ant", "nut", "sphere" (pyvista's bundled examples, in their
        own units), "bar" (generated, from (-2, -0.5, -0.5) to (2, 0.5, 0.5)) or a creature
        of :mod:`cagelab.geometry.creatures` ("dog", ...; generated, needs libigl).

    Returns
    -------
    V : (m, 3) float64, F : (t, 3) int64
    """
    if name not in _MESHES or not _available(name):
        raise MeshError(f"no mesh named {name!r}; choose one of {sorted(list_meshes())}.")
    return _MESHES[name][1]()


# --- named cages ----------------------------------------------------------------------------

def _data_path(filename):
    return str(resources.files("cagelab").joinpath("data", filename))


def _ant_cage():
    return read_mesh(_data_path("ant_cage.obj"))


def _bar_cage():
    """Eight cells along the bar, two across: 144 triangles, 0.2 away from the bar."""
    pad = 0.2
    lo, hi = np.asarray(BAR_LO) - pad, np.asarray(BAR_HI) + pad
    return grid_box_cage(lo, hi, (8, 2, 2))


def _sphere_cage():
    """An 80-triangle icosphere whose faces stay 10% of the radius away from the sphere."""
    V, _ = load_mesh("sphere")
    center = 0.5 * (V.min(axis=0) + V.max(axis=0))
    r = np.linalg.norm(V - center, axis=1).max()
    return icosphere_cage(1, radius=1.1 * r / icosphere_inradius(1), center=center)


_CAGES = {
    "ant": ("automatic cage of the ant (offset surface + decimation, cagelab.geometry.autocage)", _ant_cage),
    "bar": ("8 x 2 x 2 subdivided box around the bar mesh (144 triangles)", _bar_cage),
    "box": ("the 12-triangle box from (-1, -1, -1) to (1, 1, 1)", box_cage),
    "l": ("L-shaped prism of three unit cubes (non-convex)", l_cage),
    "notched": ("3 x 3 x 1 block with a notch (non-convex)", notched_box_cage),
    "sphere": ("80-triangle icosphere around the sphere mesh", _sphere_cage),
}
_CAGES.update({name: (f"automatic cage of the {name.replace('_', ' ')} (cagelab.geometry.creatures)",
                      lambda name=name: _creature_cage(name))
               for name in _CREATURES})


def list_cages():
    """Names accepted by :func:`load_cage`, each with a one-line description (dict)."""
    return {name: doc for name, (doc, _) in _CAGES.items()}


def load_cage(name):
    """A named cage of the course.

    "ant", "bar", "sphere" and the creatures ("dog", ...) enclose the mesh of the same name; "box", "l" and "notched" are
    the hand-made cages of :mod:`cagelab.geometry.shapes`.

    Parameters
    ----------
    name : str
        One of ``list_cages()``.

    Returns
    -------
    V : (m, 3) float64, F : (t, 3) int64, outward oriented.
    """
    if name not in _CAGES:
        raise MeshError(f"no cage named {name!r}; choose one of {sorted(_CAGES)}.")
    return _CAGES[name][1]()


# --- files --------------------------------------------------------------------------------

_FORMATS = ("obj", "off", "ply", "stl")


def _extension(path):
    ext = os.path.splitext(str(path))[1].lower().lstrip(".")
    if ext not in _FORMATS:
        raise MeshError(f"cannot read or write {path!r}: the extension must be one of "
                        f"{', '.join('.' + e for e in _FORMATS)}.")
    return ext


def _non_triangles(path, ext, mesh):
    """How many faces of the file are not triangles (trimesh triangulates them silently)."""
    if ext == "stl":
        return 0
    if ext == "ply":                               # compare the face records with the triangles
        stored = mesh.metadata.get("_ply_raw", {}).get("face", {}).get("length", len(mesh.faces))
        return len(mesh.faces) - int(stored)     # triangles added: one per quad
    with open(path, encoding="utf-8", errors="replace") as fh:
        if ext == "obj":
            sizes = [len(line.split()) - 1 for line in fh if line.startswith("f ")]
        else:                                      # OFF: header, counts, vertices, faces
            lines = [ln.split("#")[0].split() for ln in fh]
            lines = [ln for ln in lines if ln]
            if lines[0][0].endswith("OFF"):
                lines[0] = lines[0][1:]
                if not lines[0]:
                    lines = lines[1:]
            nv, nf = int(lines[0][0]), int(lines[0][1])
            sizes = [int(ln[0]) for ln in lines[1 + nv:1 + nv + nf]]
    return sum(1 for k in sizes if k != 3)


def _weld_exact(V, F):
    """Merge vertices with identical coordinates (STL stores each triangle's corners),
    keeping first-appearance order."""
    _, first, inverse = np.unique(V, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return V[first[order]], rank[inverse.ravel()][F]


def read_mesh(path, triangulate=False):
    """Read a triangle mesh from an OBJ, OFF, PLY or STL file.

    Vertices keep the file's order (STL files, which repeat each corner, are welded in order
    of first appearance).

    Parameters
    ----------
    path : str or os.PathLike
        The file; its extension gives the format.
    triangulate : bool
        Accept quads and other polygons and split them into triangles. By default they are
        refused, since a cage's triangles are part of its definition.

    Returns
    -------
    V : (m, 3) float64, F : (t, 3) int64

    Raises
    ------
    MeshError
        Missing file, unknown extension, no triangles, or polygons other than triangles.
    """
    import trimesh

    path = os.fspath(path)
    ext = _extension(path)
    if not os.path.isfile(path):
        raise MeshError(f"no such mesh file: {path!r}.")
    try:
        mesh = trimesh.load(path, file_type=ext, process=False, force="mesh")
    except Exception as exc:                       # trimesh raises many kinds
        raise MeshError(f"cannot read {path!r} as {ext.upper()}: {exc}") from exc
    V = np.asarray(mesh.vertices, dtype=np.float64)
    F = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    if len(F) == 0:
        raise MeshError(f"{path!r} holds no triangles (points or lines only?).")
    if not triangulate and (bad := _non_triangles(path, ext, mesh)):
        raise MeshError(f"{path!r} holds {bad} face(s) that are not triangles (quads or polygons). "
                        "Triangulate the mesh first, or call read_mesh(path, triangulate=True).")
    if ext == "stl":
        V, F = _weld_exact(V, F)
    return np.ascontiguousarray(V), np.ascontiguousarray(F)


def write_mesh(path, V, F, comment=None):
    """Write the triangle mesh ``(V, F)`` to an OBJ, OFF, PLY (binary) or STL file.

    OBJ and OFF are written with 17 significant digits and PLY in float64, so that
    :func:`read_mesh` gives back the same arrays; STL stores float32 triangle soups.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; its extension gives the format.
    V : array_like (m, 3), F : array_like (t, 3) of int
    comment : str, optional
        Text (possibly several lines) stored as comments in OBJ, OFF and PLY files.
    """
    path = os.fspath(path)
    ext = _extension(path)
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3:
        raise MeshError(f"write_mesh needs V (m, 3) and F (t, 3), got {V.shape} and {F.shape}.")
    lines = comment.splitlines() if comment else []
    if ext == "stl":
        import trimesh

        trimesh.Trimesh(V, F, process=False).export(path, file_type="stl")
    elif ext == "ply":
        _write_ply(path, V, F, lines)
    else:
        with open(path, "w", encoding="utf-8") as fh:
            if ext == "off":
                fh.write("OFF\n")
            fh.writelines(f"# {line}\n" for line in lines)
            if ext == "off":
                fh.write(f"{len(V)} {len(F)} 0\n")
            prefix, first, corners = ("v ", 1, "f ") if ext == "obj" else ("", 0, "3 ")
            fh.writelines(f"{prefix}{x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in V.tolist())
            fh.writelines(f"{corners}{a} {b} {c}\n" for a, b, c in (F + first).tolist())


def _write_ply(path, V, F, comments=()):
    """Binary little-endian PLY with float64 vertices (trimesh writes float32)."""
    header = ("ply\nformat binary_little_endian 1.0\n"
              + "".join(f"comment {line}\n" for line in comments)
              + f"element vertex {len(V)}\n"
              + "property double x\nproperty double y\nproperty double z\n"
              + f"element face {len(F)}\nproperty list uchar int vertex_indices\nend_header\n")
    faces = np.zeros(len(F), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    faces["n"], faces["i"] = 3, F
    with open(path, "wb") as fh:
        fh.write(header.encode("ascii"))
        fh.write(np.ascontiguousarray(V, dtype="<f8").tobytes())
        fh.write(faces.tobytes())
