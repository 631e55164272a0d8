"""How far a deformation is from a rigid motion or a similarity, measured the same way in the
chapters and the benchmarks."""
from __future__ import annotations

import numpy as np

__all__ = ["triangle_stretch", "jacobian_condition"]


def triangle_stretch(V, F, U):
    """``sigma_max / sigma_min`` of each triangle's linear map from its rest shape to its
    deformed one (1 for a similarity of the triangle).

    Parameters
    ----------
    V : (n, 3) float64
        Rest vertices.
    F : (k, 3) int
        Triangles.
    U : (n, 3) float64
        Deformed vertices.

    Returns
    -------
    ratio : (k,) float64
    """
    E = V[F[:, 1:]] - V[F[:, :1]]                                      # (k, 2, 3) rest edges
    _, R = np.linalg.qr(np.swapaxes(E, 1, 2))                          # the edges in a plane frame
    D = np.swapaxes(U[F[:, 1:]] - U[F[:, :1]], 1, 2)                    # (k, 3, 2) deformed edges
    S = np.linalg.svd(D @ np.linalg.inv(R), compute_uv=False)
    return S[:, 0] / S[:, 1]


def jacobian_condition(J):
    """``sigma_max / sigma_min`` (k,) of Jacobians J (k, 3, 3) (1 for a similarity)."""
    S = np.linalg.svd(J, compute_uv=False)
    return S[:, 0] / S[:, 2]
