"""Input checks shared by every chapter.

Each check raises :class:`CageError` (a ``ValueError``) whose message names the problem
and says how to fix it, so that bad input never turns into NaN or a silent wrong answer.
"""
from __future__ import annotations

import numpy as np

__all__ = ["CageError", "as_points", "as_cage", "cage_scale", "signed_volume"]


class CageError(ValueError):
    """Raised when query points or a cage ``(V, F)`` cannot be used."""


def _as_float_array(name, A, columns):
    """Return ``A`` as a C-contiguous float64 array of shape (k, columns), or raise."""
    A = np.asarray(A)
    if A.dtype == object or not (np.issubdtype(A.dtype, np.floating) or np.issubdtype(A.dtype, np.integer)):
        raise CageError(f"{name} must hold real numbers, got dtype {A.dtype}.")
    if A.ndim != 2 or A.shape[1] != columns:
        raise CageError(f"{name} must have shape (k, {columns}), got {A.shape}. "
                        f"Stack the {name} row-wise, one per row.")
    A = np.ascontiguousarray(A, dtype=np.float64)
    bad = ~np.isfinite(A).all(axis=1)
    if bad.any():
        raise CageError(f"{name} has {bad.sum()} row(s) with NaN or infinity, first at row "
                        f"{np.flatnonzero(bad)[0]}.")
    return A


def as_points(P, name="P"):
    """Check query points.

    Parameters
    ----------
    P : array_like (n, 3)
        Query points, any real dtype.

    Returns
    -------
    P : (n, 3) float64, C-contiguous.
    """
    return _as_float_array(name, P, 3)


def cage_scale(V):
    """Length of the bounding-box diagonal of ``V`` (m, 3): the unit for relative tolerances."""
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))


def signed_volume(V, F):
    """Volume enclosed by the closed triangle mesh (V (m, 3), F (t, 3)); positive when the
    faces are counter-clockwise seen from outside (outward normals)."""
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", A, np.cross(B, C)).sum() / 6.0)


def as_cage(V, F, require_outward=True, area_tol=1e-12):
    """Check a cage and return it as (float64 V, int64 F).

    A cage is a closed, manifold, consistently oriented triangle mesh without degenerate
    triangles or unused vertices. With ``require_outward`` its faces must be
    counter-clockwise seen from outside (positive enclosed volume).

    Parameters
    ----------
    V : array_like (m, 3)
        Cage vertices.
    F : array_like (t, 3) of integers
        Cage triangles, indices into ``V``.
    require_outward : bool
        Reject a cage whose faces point inward (MVC do not care, Green coordinates do).
    area_tol : float
        A triangle whose area is below ``area_tol * scale**2`` counts as degenerate,
        ``scale`` being the bounding-box diagonal.

    Returns
    -------
    V : (m, 3) float64
    F : (t, 3) int64
    """
    V = _as_float_array("V (cage vertices)", V, 3)
    F = np.asarray(F)
    if not np.issubdtype(F.dtype, np.integer):
        if np.issubdtype(F.dtype, np.floating) and F.size and np.all(F == np.round(F)):
            raise CageError(f"F (cage faces) must be an integer array, got dtype {F.dtype}. "
                            "Convert it with F.astype(int).")
        raise CageError(f"F (cage faces) must be an integer array, got dtype {F.dtype}.")
    if F.ndim != 2 or F.shape[1] != 3:
        raise CageError(f"F (cage faces) must have shape (t, 3): one triangle per row, got {F.shape}. "
                        "Triangulate quads or polygons first.")
    F = np.ascontiguousarray(F, dtype=np.int64)
    m, t = len(V), len(F)
    if t < 4 or m < 4:
        raise CageError(f"a closed cage needs at least 4 vertices and 4 triangles, got {m} and {t}.")
    if F.min() < 0 or F.max() >= m:
        raise CageError(f"F (cage faces) indexes vertices 0..{m - 1} but holds {F.min()}..{F.max()}.")
    unused = np.setdiff1d(np.arange(m), F.ravel())
    if unused.size:
        raise CageError(f"cage vertex {unused[0]} (and {unused.size - 1} more) belongs to no triangle; "
                        "remove unused vertices.")

    # Degenerate triangles: repeated corners or (near) zero area.
    scale = cage_scale(V)
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(B - A, C - A), axis=1)
    degenerate = area <= area_tol * scale**2
    if degenerate.any():
        j = int(np.flatnonzero(degenerate)[0])
        raise CageError(f"cage triangle {j} {F[j].tolist()} is degenerate (area {area[j]:.3g}); "
                        f"{degenerate.sum()} such triangle(s). Remove or re-triangulate them.")

    # Every directed edge must appear once, and its reverse once: the cage is then closed
    # (no boundary edge), manifold (no edge shared by three faces) and consistently oriented.
    directed = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    undirected = np.sort(directed, axis=1)
    _, counts = np.unique(undirected, axis=0, return_counts=True)
    if (counts == 1).any():
        raise CageError(f"the cage is not closed: {(counts == 1).sum()} edge(s) belong to a single "
                        "triangle (a hole). Close the holes; a cage must enclose a volume.")
    if (counts > 2).any():
        raise CageError(f"the cage is not manifold: {(counts > 2).sum()} edge(s) are shared by more "
                        "than two triangles.")
    _, dcounts = np.unique(directed, axis=0, return_counts=True)
    if (dcounts > 1).any():
        raise CageError("the cage's triangles are not consistently oriented: some edge is walked "
                        "the same way by both of its triangles. Flip the offending triangles so "
                        "that all are counter-clockwise seen from outside.")
    if require_outward and signed_volume(V, F) <= 0:
        raise CageError("the cage's faces point inward (the enclosed volume is negative). "
                        "Reverse every triangle, e.g. F = F[:, ::-1].")
    return V, F
