"""Chapter 5, exercise 5.3: the closest rotation.

Tolerances: 1e-12 for orthonormality, det = +1 and agreement with the tests' own SVD
construction; nearness is checked against 2,000 random rotations (none may be nearer).
"""
import numpy as np
import pytest

from cagelab.grading.checks import call, check_all, check_close, check_shape
from cagelab.geometry.validate import CageError

ex = pytest.mark.exercise


def random_rotations(rng, k):
    """k uniformly random rotations (k, 3, 3) from unit quaternions."""
    q = rng.normal(size=(k, 4))
    w, x, y, z = (q / np.linalg.norm(q, axis=1, keepdims=True)).T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def matrices(seed=0):
    """Random matrices, half with negative determinant, some near rotations, some
    rank-deficient (rank 2, 1 and 0)."""
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(40, 3, 3))
    J[:10] = random_rotations(rng, 10) + 0.05 * rng.normal(size=(10, 3, 3))
    J[10:15] *= -1                                           # reflections of near-rotations
    u, v = rng.normal(size=(2, 3))
    J[15] = np.outer(u, v)                                   # rank 1
    J[16] = np.outer(u, v) + np.outer(v, u[::-1])            # rank 2
    J[17] = 0.0                                              # rank 0
    J[18] = np.diag([2.0, 1.0, -0.5])                        # det < 0, smallest value flips
    return J


def nearest_rotation_by_svd(J):
    """The tests' own construction: U diag(1, 1, det(U W^T)) W^T."""
    U, _, Wt = np.linalg.svd(J)
    D = np.broadcast_to(np.eye(3), J.shape).copy()
    D[:, 2, 2] = np.sign(np.linalg.det(U @ Wt))
    return U @ D @ Wt


def rotations(impl, J):
    R = call(impl.vhm.closest_rotation, J)
    check_shape(f"closest_rotation(J {J.shape})", R, J.shape)
    return R


@ex("5.3", points=1)
def test_rotations_are_rotations(impl):
    """For any input (reflections and rank-deficient ones included) R^T R = I and det R = +1
    (1e-12)."""
    J = matrices()
    R = rotations(impl, J)
    check_close("orthonormal: R^T R = I", np.swapaxes(R, 1, 2) @ R, np.eye(3), 1e-12)
    det = np.linalg.det(R)
    check_all("a rotation, det R = +1 (not a reflection, det -1)", np.abs(det - 1) < 1e-12, det,
              hint="when det(U W^T) < 0 flip the last column of U (the smallest singular value)")


@ex("5.3", points=1)
def test_nearest(impl):
    """No rotation is nearer: equal to U diag(1, 1, det(U W^T)) W^T (1e-12) for inputs of
    distinct singular values, and never farther than any of 2,000 random rotations."""
    J = matrices(1)
    R = rotations(impl, J)
    distinct = np.ones(len(J), bool)
    distinct[15:18] = False                                  # rank-deficient: ties
    check_close("R = U diag(1, 1, det(U W^T)) W^T", R[distinct], nearest_rotation_by_svd(J[distinct]), 1e-12)
    trials = random_rotations(np.random.default_rng(2), 2000)
    mine = np.linalg.norm(J - R, axis=(1, 2))
    best = np.linalg.norm(J[:, None] - trials[None], axis=(2, 3)).min(axis=1)
    check_all("no random rotation is nearer to J than R", mine <= best + 1e-12, np.stack([mine, best], 1))


@ex("5.3", points=1)
def test_rotations_kept_and_bad_input(impl):
    """A rotation is its own closest rotation (1e-12); a positive multiple of one gives it
    back; integer input works; a (k, 3) array or NaN raises CageError."""
    R0 = random_rotations(np.random.default_rng(3), 20)
    check_close("closest_rotation(R) = R", rotations(impl, R0), R0, 1e-12)
    check_close("closest_rotation(2.5 R) = R", rotations(impl, 2.5 * R0), R0, 1e-12)
    check_close("closest_rotation of the integer identity", rotations(impl, np.eye(3, dtype=int)[None]),
                np.eye(3)[None], 1e-15)
    for bad, why in [(np.zeros((4, 3)), "shape"), (np.full((2, 3, 3), np.nan), "NaN")]:
        with pytest.raises(CageError):
            impl.vhm.closest_rotation(bad)
