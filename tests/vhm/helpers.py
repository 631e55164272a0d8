"""What the chapter 5 solver tests share: constraint points, the energy as the chapter
specifies it (assembled here from the implementation's own basis values and derivatives,
so that a wrong weight or term in the solver shows), and rigid motions."""
from __future__ import annotations

import numpy as np

from cagelab.grading.checks import call, check_shape

from ..conftest import face_normals, inside_points
from .test_vhm_rotation import random_rotations

#: The chapter's default weights (solutions/README.md).
WEIGHTS = {"position": 1e3, "rigidity": 1.0, "smoothness": 1e-3}


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


def constraint_points(V, F, seed=0, handles=4, rigid=25, smooth=20):
    """Handles, rigidity points and smoothness points, all inside (deterministic)."""
    P = inside_points(V, F, handles + rigid, seed=seed, gap=0.002)
    S = inside_points(V, F, smooth, seed=seed + 1, gap=0.001)
    return P[:handles], P[handles:], S


def frobenius(H5):
    """|H|_F^2 of packed (xx, yy, xy, xz, yz) Hessians (...,) : xx^2 + yy^2 + zz^2 + 2(xy^2 +
    xz^2 + yz^2), zz = -xx - yy."""
    xx, yy, xy, xz, yz = np.moveaxis(H5, -1, 0)
    return xx ** 2 + yy ** 2 + (xx + yy) ** 2 + 2 * (xy ** 2 + xz ** 2 + yz ** 2)


class Energy:
    """The chapter's energy at the constraint points, from the implementation's basis."""

    def __init__(self, impl, V, F, handles, rigid, smooth, weights=None):
        w = dict(WEIGHTS, **(weights or {}))
        phi, psi = call(impl.green.green_coordinates, handles, V, F)
        g_phi, g_psi = call(impl.vhm.green_gradients, rigid, V, F)
        h_phi, h_psi = call(impl.vhm.green_hessians, smooth, V, F)
        self.values = np.hstack([phi, psi])                                 # (h, m + t)
        self.G = np.concatenate([g_phi, g_psi], 1)                           # (r, m + t, 3)
        self.H = np.concatenate([h_phi, h_psi], 1)                           # (s, m + t, 5)
        L = size(V)
        self.L, self.m = L, len(V)
        self.w_position = w["position"] / (len(handles) * L ** 2)
        self.w_rigidity = w["rigidity"] / max(len(rigid), 1)
        self.w_smoothness = w["smoothness"] * L ** 2 / max(len(smooth), 1)
        self.X0 = np.vstack([V, face_normals(V, F)])

    def normal_matrix(self):
        """K without the pull towards the rest map ((m + t), (m + t))."""
        K = self.w_position * self.values.T @ self.values
        K += self.w_rigidity * np.einsum("jua,jva->uv", self.G, self.G)
        # |H|_F^2 as a quadratic form of the packed entries.
        Q = np.array([[2, 1, 0, 0, 0], [1, 2, 0, 0, 0], [0, 0, 2, 0, 0], [0, 0, 0, 2, 0], [0, 0, 0, 0, 2.0]])
        K += self.w_smoothness * np.einsum("kue,ef,kvf->uv", self.H, Q, self.H)
        return K

    def pull(self, mu):
        """mu P ((m + t), (m + t)): the squared distance to the affine maps X0 M^T + e t^T in
        the metric S = diag(K) (K without the pull)."""
        S = np.diag(self.normal_matrix()).copy()
        Y = np.column_stack([self.X0, np.r_[np.ones(self.m), np.zeros(len(self.X0) - self.m)]])
        # P = S - S Y (Y^T S Y)^-1 Y^T S, written as S^1/2 (I - projector) S^1/2.
        root = np.sqrt(S)[:, None]
        Qy, _ = np.linalg.qr(root * Y)
        return mu * (np.diag(S) - (root * Qy) @ (root * Qy).T)

    def jacobians(self, X):
        return np.einsum("jua,ub->jba", self.G, X)

    def __call__(self, X, R, targets, mu=0.0):
        H = np.einsum("kue,ua->kae", self.H, X)
        return (self.w_position * np.sum((self.values @ X - targets) ** 2)
                + self.w_rigidity * np.sum((self.jacobians(X) - R) ** 2)
                + self.w_smoothness * np.sum(frobenius(H))
                + np.sum(X * (self.pull(mu) @ X)))

    def gradient(self, X, R, targets, mu):
        """d(energy)/dX / 2 ((m + t), 3): zero at the minimiser for fixed R."""
        K = self.normal_matrix() + self.pull(mu)
        rhs = self.w_position * self.values.T @ targets + self.w_rigidity * np.einsum("jua,jba->ub", self.G, R)
        return K @ X - rhs


def solve(impl, state, targets, **kwargs):
    A, B, energies = call(impl.vhm.solve, state, targets, **kwargs)
    m, t = len(state["V"]), len(state["F"])
    check_shape("solve(...): A", A, (m, 3))
    check_shape("solve(...): B", B, (t, 3))
    check_shape("solve(...): energies", energies, (kwargs.get("iterations", 10),))
    return A, B, energies


def rigid_motion(seed):
    """A rotation (3, 3) by a sizeable angle and a translation (3,)."""
    rng = np.random.default_rng(seed)
    return random_rotations(rng, 1)[0], rng.normal(size=3)
