"""Automatic cages: the primitives of chapter 6's "cheap algorithm", and the script that
regenerates the cages the course ships.

The algorithm itself (MATH.md section 7: offset, largest component, decimate, check, grow
the offset) is taught in chapter 6 (``transfer.cage_problems`` and
``transfer.automatic_cage``, exercises 6.1 and 6.2). This module keeps what the chapter
builds on: libigl's offset surface and decimation behind plain wrappers (with the array
layouts libigl wants), and :func:`largest_component`. :func:`automatic_cage` and
:func:`cage_problems` remain here for the code that used them before the chapter existed;
they call the chapter through :func:`cagelab.book.course.chapter` (the reference in the
course's repository).

Needs libigl (``pip install libigl``) for :func:`offset_surface` and :func:`decimate`; the
cages made with them ship as OBJ files that :func:`cagelab.geometry.meshes.load_cage` reads
without it.

Run ``python -m cagelab.geometry.autocage`` to regenerate ``cagelab/data/ant_cage.obj``.
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np
import scipy.sparse as sparse
from scipy.sparse.csgraph import connected_components

from cagelab.geometry.inside import winding_number

__all__ = ["automatic_cage", "cage_problems", "largest_component", "offset_surface", "decimate",
           "DEFAULT_OFFSETS"]

#: Offsets tried in turn, as fractions of the shape's bounding-box diagonal.
DEFAULT_OFFSETS = (0.05, 0.075, 0.1, 0.125, 0.15, 0.2, 0.25)


def largest_component(V, F):
    """The connected piece of ``(V, F)`` with the most triangles, unused vertices removed.

    Parameters
    ----------
    V : (m, 3) float, F : (t, 3) int

    Returns
    -------
    V : (m', 3) float64, F : (t', 3) int64
    """
    F = np.asarray(F, dtype=np.int64)
    m = len(V)
    rows = F[:, [0, 1, 2]].ravel()
    cols = F[:, [1, 2, 0]].ravel()
    A = sparse.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(m, m))
    _, label = connected_components(A, directed=False)
    face_label = label[F[:, 0]]
    keep = F[face_label == np.bincount(face_label).argmax()]
    used = np.unique(keep)
    new_index = np.full(m, -1, dtype=np.int64)
    new_index[used] = np.arange(len(used))
    return np.asarray(V, dtype=np.float64)[used], new_index[keep]


def offset_surface(V, F, distance, grid=60):
    """The surface at ``distance`` outside the shape ``(V, F)``: marching cubes on a signed
    distance (sign from the fast winding number) sampled on ``grid`` cells along the longest
    side (``igl.offset_surface``).

    Parameters
    ----------
    V : (n, 3) float, F : (s, 3) int
        The shape (closed parts, outward).
    distance : float
        Offset, in the shape's units (> 0: outside).
    grid : int

    Returns
    -------
    SV : (k, 3) float64, SF : (l, 3) int64
        Thousands of triangles, possibly in several pieces.
    """
    import igl

    SV, SF, *_ = igl.offset_surface(np.ascontiguousarray(V, dtype=np.float64),
                                    np.ascontiguousarray(F, dtype=np.int64), float(distance), int(grid),
                                    igl.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER)
    return np.asarray(SV, dtype=np.float64), np.asarray(SF, dtype=np.int64)


def decimate(V, F, max_faces):
    """``(V, F)`` collapsed edge by edge down to at most ``max_faces`` triangles
    (``igl.decimate``, shortest edge first, no check of what it crosses).

    Returns
    -------
    U : (k, 3) float64, G : (l, 3) int64
    """
    import igl

    # decimate wants Fortran-ordered float64 / int32 (C-ordered int64 raises TypeError)
    U, G, *_ = igl.decimate(np.asfortranarray(V, dtype=np.float64),
                            np.asfortranarray(F, dtype=np.int32), int(max_faces), False)
    return np.ascontiguousarray(U, dtype=np.float64), np.ascontiguousarray(G, dtype=np.int64)


def _chapter():
    from cagelab.book.course import chapter

    return chapter("transfer")


def cage_problems(V_cage, F_cage, V, F, tol=1e-6):
    """Chapter 6's ``transfer.cage_problems`` (exercise 6.1): what keeps ``(V_cage, F_cage)``
    from being a cage of ``(V, F)``, as a list of str (empty when it is one)."""
    return _chapter().cage_problems(V_cage, F_cage, V, F, tol=tol)


def automatic_cage(V, F, target_faces=200, offsets=DEFAULT_OFFSETS, grid=60, verbose=False):
    """Chapter 6's ``transfer.automatic_cage`` (exercise 6.2): a coarse cage of ``(V, F)``.

    Returns ``(V_cage (m, 3) float64, F_cage (t, 3) int64, offset)``; raises
    :class:`cagelab.geometry.validate.CageError` listing what failed at each offset.
    """
    return _chapter().automatic_cage(V, F, target_faces=target_faces, offsets=offsets, grid=grid,
                                     verbose=verbose)


def main(argv=None):
    """Regenerate the shipped cages (today: the ant's) into cagelab/data/."""
    from cagelab.geometry.meshes import load_mesh, write_mesh

    out_dir = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    os.makedirs(out_dir, exist_ok=True)
    V, F = load_mesh("ant")
    start = time.perf_counter()
    Vc, Fc, offset = automatic_cage(V, F, target_faces=200, verbose=True)
    seconds = time.perf_counter() - start
    w = winding_number(V, Vc, Fc)
    path = os.path.join(out_dir, "ant_cage.obj")
    write_mesh(path, Vc, Fc,
               comment=f"Cage of pyvista's ant, made by `python -m cagelab.geometry.autocage`\n"
                       f"automatic_cage(target_faces=200, grid=60): offset {offset} of the diagonal\n"
                       f"{len(Vc)} vertices, {len(Fc)} triangles")
    print(f"wrote {path}: {len(Fc)} triangles, offset {offset}, "
          f"max |winding number - 1| over the ant's vertices {np.abs(w - 1).max():.2e}, "
          f"{seconds:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
