"""Automatic cages: offset the shape, decimate, check, and grow the offset until it works.

The "cheap algorithm" (MATH.md section 7): the iso-surface at distance ``offset`` outside the
shape (marching cubes on a signed distance grid) encloses the shape but has thousands of
triangles; decimation brings it down to a cage's budget but pulls it towards the shape,
so every check runs after decimation, and a failed check means: try a larger offset.

Needs libigl (``pip install libigl``). Only :func:`automatic_cage` does; the cages it made
for the course ship as OBJ files that :func:`cagelab.geometry.meshes.load_cage` reads without it.

Run ``python -m cagelab.geometry.autocage`` to regenerate ``cagelab/data/ant_cage.obj``.
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np
import scipy.sparse as sparse
from scipy.sparse.csgraph import connected_components

from cagelab.geometry.inside import mesh_intersections, self_intersections, winding_number
from cagelab.geometry.validate import CageError, as_cage, cage_scale

__all__ = ["automatic_cage", "cage_problems", "largest_component"]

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


def cage_problems(V_cage, F_cage, V, F, tol=1e-6):
    """Everything that keeps ``(V_cage, F_cage)`` from being a cage of the shape ``(V, F)``.

    Checks: a valid closed, manifold, outward cage (:func:`cagelab.geometry.validate.as_cage`), in
    one piece, without self-intersection, every shape vertex inside (winding number within
    ``tol`` of 1), no shape triangle meeting a cage triangle.

    Parameters
    ----------
    V_cage : (m, 3) float, F_cage : (t, 3) int
        Candidate cage.
    V : (n, 3) float, F : (s, 3) int
        The shape.
    tol : float
        Allowed deviation of the winding numbers from 1.

    Returns
    -------
    problems : list of str, empty when the cage is good.
    """
    try:
        V_cage, F_cage = as_cage(V_cage, F_cage)
    except CageError as exc:
        return [str(exc)]
    problems = []
    if len(largest_component(V_cage, F_cage)[1]) != len(F_cage):
        problems.append("the cage has several connected components")
    if pairs := self_intersections(V_cage, F_cage):
        problems.append(f"{len(pairs)} pair(s) of cage triangles intersect, e.g. {pairs[0]}")
    w = winding_number(V, V_cage, F_cage)
    if (bad := np.abs(w - 1) > tol).any():
        problems.append(f"{bad.sum()} shape vertices are not inside (winding number "
                        f"{w[np.argmax(np.abs(w - 1))]:.3g})")
    if pairs := mesh_intersections(V, F, V_cage, F_cage):
        problems.append(f"{len(pairs)} shape/cage triangle pair(s) intersect")
    return problems


def automatic_cage(V, F, target_faces=200, offsets=DEFAULT_OFFSETS, grid=60, verbose=False):
    """A coarse cage around the shape ``(V, F)`` by offset surface and decimation.

    For each offset in turn (a fraction of the bounding-box diagonal): the offset surface
    (``igl.offset_surface``, marching cubes on a ``grid``-cell fast-winding-number signed
    distance), its largest component, decimated to ``target_faces`` triangles
    (``igl.decimate``), then :func:`cage_problems`. The first cage without problems wins.

    Parameters
    ----------
    V : array_like (n, 3)
        Shape vertices.
    F : array_like (s, 3) of int
        Shape triangles (closed parts, outward, as for a winding number).
    target_faces : int
        Triangle budget of the cage.
    offsets : sequence of float
        Offsets to try, in increasing order, as fractions of the bounding-box diagonal.
    grid : int
        Grid cells along the longest side for the signed distance.
    verbose : bool
        Print each attempt and what failed.

    Returns
    -------
    V_cage : (m, 3) float64, F_cage : (t, 3) int64
        Outward cage with at most ``target_faces`` triangles.
    offset : float
        The offset (fraction of the diagonal) that worked.

    Raises
    ------
    CageError
        When no offset gives a valid cage; the message lists what failed for each.
    """
    import igl

    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    diagonal = cage_scale(V)
    report = []
    for offset in offsets:
        SV, SF, *_ = igl.offset_surface(V, F, float(offset * diagonal), int(grid),
                                        igl.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER)
        SV, SF = largest_component(SV, SF)
        # decimate wants Fortran-ordered float64 / int32 (C-ordered int64 raises TypeError)
        U, G, *_ = igl.decimate(np.asfortranarray(SV, dtype=np.float64),
                                np.asfortranarray(SF, dtype=np.int32), int(target_faces), False)
        U, G = largest_component(U, G)
        problems = cage_problems(U, G, V, F)
        if verbose:
            print(f"offset {offset:.3f}: {len(G)} triangles, "
                  f"{'; '.join(problems) if problems else 'valid'}")
        if not problems:
            return np.ascontiguousarray(U), np.ascontiguousarray(G), float(offset)
        report.append(f"offset {offset}: {'; '.join(problems)}")
    raise CageError("no offset gave a valid cage:\n  " + "\n  ".join(report)
                    + "\nTry larger offsets, a finer grid or more target faces.")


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
