"""Chapter 5, exercises 5.1 and 5.2: gradients and Hessians of the Green coordinates,
against 40-digit derivatives, against central differences of chapter 4's coordinates, and
the exact identities they inherit from linear reproduction.

Tolerances: 1e-12 (relative to the largest entry) against the 40-digit derivatives away
from the cage, 1e-9 near edges and corners (1e-6 of the size away); 1e-6 against central
differences of double-precision values (their own truncation and rounding error); 1e-9 for
the identities (sum_i grad phi_i = 0, the identity's Jacobian I and Hessian 0).
"""
import numpy as np
import pytest

from cagelab.grading.checks import PropertyFailure, call, check_close, check_shape

from ..conftest import CAGES, each_cage, face_normals, inside_points, outside_points
from .exact import derivatives_exact

ex = pytest.mark.exercise


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


def unpack(H5):
    """Full symmetric matrices (..., 3, 3) of packed (xx, yy, xy, xz, yz), zz = -xx - yy: the
    tests' own copy of the packing the chapter specifies."""
    xx, yy, xy, xz, yz = np.moveaxis(np.asarray(H5, dtype=float), -1, 0)
    return np.stack([np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1),
                     np.stack([xz, yz, -xx - yy], -1)], -2)


def gradients(impl, P, V, F):
    g_phi, g_psi = call(impl.vhm.green_gradients, P, V, F)
    what = f"green_gradients(P {np.shape(P)}, V {V.shape}, F {F.shape})"
    check_shape(f"{what}: grad_phi", g_phi, (len(P), len(V), 3))
    check_shape(f"{what}: grad_psi", g_psi, (len(P), len(F), 3))
    return g_phi, g_psi


def hessians(impl, P, V, F):
    h_phi, h_psi = call(impl.vhm.green_hessians, P, V, F)
    what = f"green_hessians(P {np.shape(P)}, V {V.shape}, F {F.shape})"
    check_shape(f"{what}: hess_phi (packed xx, yy, xy, xz, yz)", h_phi, (len(P), len(V), 5))
    check_shape(f"{what}: hess_psi (packed xx, yy, xy, xz, yz)", h_psi, (len(P), len(F), 5))
    return h_phi, h_psi


def near_edges_and_corners(V, F):
    """Points 1e-6 of the size inside the box cage [-1, 1]^3: next to an edge, next to a
    corner, and next to a face's diagonal (an edge between two coplanar triangles)."""
    assert np.allclose(V.min(0), -1) and np.allclose(V.max(0), 1), "the box cage [-1, 1]^3"
    d = 1.0 - 1e-6 * size(V)
    return np.array([[d, d, 0.2], [d, d, d], [0.1, 0.1, d]])


def exact_at(P, V, F):
    return [derivatives_exact(p, V, F) for p in P]


def exact_from_corners(E):
    """40-digit derivatives for the corners E (k, 3, 3) as given (already minus the point),
    so that the rounding of V - P is not counted against the code under test."""
    return [derivatives_exact(np.zeros(3), e, np.array([[0, 1, 2]])) for e in E]


def relative(x, scale):
    return np.asarray(x) / scale


# --- Exercise 5.1: gradients ----------------------------------------------------------------

@ex("5.1", points=1)
def test_triangle_gradient_of_psi(impl):
    """One triangle's grad psi equals the 40-digit derivative of its psi (1e-12 relative),
    on both sides of the triangle and in its plane; grad_phi has shape (..., 3, 3)."""
    V = np.array([[0.0, 0, 0], [1.0, 0.1, 0], [0.2, 0.9, 0.1]])
    F = np.array([[0, 1, 2]])
    P = np.array([[0.3, 0.3, 0.4], [0.2, 0.1, -0.6], [1.4, 1.2, 0.0], [-0.5, 0.4, 0.05]])
    E = V[None] - P[:, None, :]
    g_phi, g_psi = call(impl.vhm.triangle_gradient_terms, E)
    check_shape("triangle_gradient_terms(E (4, 3, 3)): grad_phi", g_phi, (4, 3, 3))
    check_shape("triangle_gradient_terms(E (4, 3, 3)): grad_psi", g_psi, (4, 3))
    want = np.array([d["grad_psi"][0] for d in exact_from_corners(E)])
    scale = np.abs(want).max()
    check_close("one triangle: grad psi = the derivative of psi (40 digits)", g_psi / scale, want / scale,
                1e-12, points=P, hint="grad psi is -Q, chapter 4's Q = -Omega N + sum_k C_k (N x d_k)")


@ex("5.1", points=0.5)
def test_gradients_exact(impl):
    """Inside the box and the L, and outside them, the assembled gradients equal the
    40-digit derivatives (1e-12 relative to the largest entry)."""
    def test(name, V, F):
        P = np.vstack([inside_points(V, F, 2, seed=11, gap=0.05), outside_points(V, F, 1, seed=12, gap=0.1)])
        g_phi, g_psi = gradients(impl, P, V, F)
        for p, gp, gs, d in zip(P, g_phi, g_psi, exact_at(P, V, F)):
            scale = max(np.abs(d["grad_phi"]).max(), np.abs(d["grad_psi"]).max())
            check_close(f"grad phi = the derivative of phi (40 digits) at {p}", gp / scale, d["grad_phi"] / scale, 1e-12,
                        hint="grad phi_i sums, over the triangles around vertex i, Q x d_k / (2 A)")
            check_close(f"grad psi = the derivative of psi (40 digits) at {p}", gs / scale, d["grad_psi"] / scale, 1e-12)
    each_cage(test, ["box", "L"])


@ex("5.1", points=0.5)
def test_gradients_match_central_differences(impl):
    """On every cage, inside: the gradients equal central differences (step 1e-5 of the
    size) of chapter 4's green_coordinates (1e-6 relative)."""
    def test(name, V, F):
        P = inside_points(V, F, 6, seed=13, gap=0.01)
        g_phi, g_psi = gradients(impl, P, V, F)
        h = 1e-5 * size(V)
        diff = [[call(impl.green.green_coordinates, P + s * h * e, V, F) for s in (1, -1)] for e in np.eye(3)]
        fd_phi = np.stack([(plus[0] - minus[0]) / (2 * h) for plus, minus in diff], -1)
        fd_psi = np.stack([(plus[1] - minus[1]) / (2 * h) for plus, minus in diff], -1)
        scale = max(np.abs(fd_phi).max(), np.abs(fd_psi).max())
        check_close("grad phi = central differences of phi", g_phi / scale, fd_phi / scale, 1e-6, points=P)
        check_close("grad psi = central differences of psi", g_psi / scale, fd_psi / scale, 1e-6, points=P)
    each_cage(test)


@ex("5.1", points=0.5)
def test_gradients_near_edges_and_corners(impl):
    """1e-6 of the size from an edge, a corner and a face of the box: the 40-digit
    derivatives (1e-9 relative to the largest entry)."""
    V, F = CAGES["box"]
    P = near_edges_and_corners(V, F)
    g_phi, g_psi = gradients(impl, P, V, F)
    for p, gp, gs, d in zip(P, g_phi, g_psi, exact_at(P, V, F)):
        scale = max(np.abs(d["grad_phi"]).max(), np.abs(d["grad_psi"]).max())
        check_close(f"grad phi near the cage at {p} (40 digits)", gp / scale, d["grad_phi"] / scale, 1e-9)
        check_close(f"grad psi near the cage at {p} (40 digits)", gs / scale, d["grad_psi"] / scale, 1e-9)


@ex("5.1", points=0.5)
def test_gradient_identities(impl):
    """Inside every cage: sum_i grad phi_i = 0 and sum_i v_i grad phi_i^T + sum_j n_j
    grad psi_j^T = I (the identity's Jacobian), 1e-9."""
    def test(name, V, F):
        P = inside_points(V, F, 60, seed=14)
        g_phi, g_psi = gradients(impl, P, V, F)
        check_close("sum_i grad phi_i = 0 (phi sum to one)", g_phi.sum(1) * size(V), 0.0, 1e-9, points=P)
        J = np.einsum("im,pib->pmb", V, g_phi) + np.einsum("jm,pjb->pmb", face_normals(V, F), g_psi)
        check_close("sum_i v_i grad phi_i^T + sum_j n_j grad psi_j^T = I", J, np.eye(3), 1e-9, points=P)
    each_cage(test)


# --- Exercise 5.2: Hessians -----------------------------------------------------------------

@ex("5.2", points=1)
def test_solid_angle_gradient(impl):
    """grad Omega (the solid angle / 4 pi) equals its 40-digit derivative (1e-12 relative),
    far away, close to the triangle and on both sides; 1e-9 at 1e-7 of its size from an
    edge."""
    V = np.array([[0.0, 0, 0], [1.0, 0.1, 0], [0.2, 0.9, 0.1]])
    F = np.array([[0, 1, 2]])
    P = np.array([[0.3, 0.3, 0.4], [0.2, 0.1, -0.6], [1.4, 1.2, 0.0], [5.0, -3.0, 2.0],
                  [0.5, 0.05, 1e-7], [0.4, 0.35, -0.02]])
    E = V[None] - P[:, None, :]
    g = call(impl.vhm.solid_angle_gradient, E)
    check_shape("solid_angle_gradient(E (6, 3, 3))", g, (6, 3))
    want = np.array([d["grad_omega"][0] for d in exact_from_corners(E)])
    scale = np.abs(want).max(axis=1, keepdims=True)
    # 1e-7 from an edge the cross products J_k of nearly opposite vectors keep only about
    # 1e-16 / 1e-7 of their digits (the input's condition): 1e-9 there, 1e-12 elsewhere.
    far, near = [0, 1, 2, 3, 5], [4]
    check_close("grad Omega = the derivative of Omega (40 digits)", g[far] / scale[far], want[far] / scale[far],
                1e-12, points=P[far])
    check_close("grad Omega = the derivative of Omega (40 digits), 1e-7 from an edge", g[near] / scale[near],
                want[near] / scale[near], 1e-9, points=P[near],
                hint="near an edge take q from the stable edge logarithm, not from R^2 - d^2")


@ex("5.2", points=1)
def test_hessians_exact(impl):
    """Inside the box and the L, outside them, and 1e-6 of the size from an edge, a corner
    and a face: the unpacked Hessians equal the 40-digit second derivatives (1e-9 relative
    near the cage, 1e-10 elsewhere)."""
    def test(name, V, F):
        P = np.vstack([inside_points(V, F, 2, seed=15, gap=0.05), outside_points(V, F, 1, seed=16, gap=0.1)])
        near = near_edges_and_corners(V, F) if name == "box" else np.zeros((0, 3))
        P = np.vstack([P, near])
        h_phi, h_psi = hessians(impl, P, V, F)
        for k, (p, hp, hs, d) in enumerate(zip(P, h_phi, h_psi, exact_at(P, V, F))):
            tol = 1e-9 if k >= len(P) - len(near) else 1e-10
            scale = max(np.abs(d["hess_phi"]).max(), np.abs(d["hess_psi"]).max())
            check_close(f"Hessian of phi = the second derivatives (40 digits) at {p}", unpack(hp) / scale,
                        d["hess_phi"] / scale, tol, hint="pack (xx, yy, xy, xz, yz) of the summed, symmetric matrices")
            check_close(f"Hessian of psi = the second derivatives (40 digits) at {p}", unpack(hs) / scale,
                        d["hess_psi"] / scale, tol)
    each_cage(test, ["box", "L"])


@ex("5.2", points=1)
def test_hessians_match_central_differences(impl):
    """On every cage, inside: the unpacked Hessians equal central differences (step 1e-5 of
    the size) of the gradients (1e-6 relative): symmetric, with trace 0."""
    def test(name, V, F):
        P = inside_points(V, F, 6, seed=17, gap=0.01)
        h_phi, h_psi = hessians(impl, P, V, F)
        h = 1e-5 * size(V)
        diff = [[gradients(impl, P + s * h * e, V, F) for s in (1, -1)] for e in np.eye(3)]
        fd_phi = np.stack([(plus[0] - minus[0]) / (2 * h) for plus, minus in diff], -1)
        fd_psi = np.stack([(plus[1] - minus[1]) / (2 * h) for plus, minus in diff], -1)
        scale = max(np.abs(fd_phi).max(), np.abs(fd_psi).max())
        check_close("Hessian of phi = central differences of grad phi", unpack(h_phi) / scale, fd_phi / scale, 1e-6,
                    points=P)
        check_close("Hessian of psi = central differences of grad psi", unpack(h_psi) / scale, fd_psi / scale, 1e-6,
                    points=P)
    each_cage(test)


@ex("5.2", points=1)
def test_hessian_identities(impl):
    """Inside every cage: sum_i H phi_i = 0 and sum_i v_i (x) H phi_i + sum_j n_j (x) H psi_j
    = 0 (the identity map has no curvature), 1e-9 relative."""
    def test(name, V, F):
        P = inside_points(V, F, 60, seed=18)
        h_phi, h_psi = hessians(impl, P, V, F)
        L = size(V)
        check_close("sum_i H phi_i = 0", h_phi.sum(1) * L ** 2, 0.0, 1e-9, points=P)
        Z = np.einsum("im,pie->pme", V, h_phi) + np.einsum("jm,pje->pme", face_normals(V, F), h_psi)
        check_close("sum_i v_i (x) H phi_i + sum_j n_j (x) H psi_j = 0", Z * L, 0.0, 1e-9, points=P)
    each_cage(test)
