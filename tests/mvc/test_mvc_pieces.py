"""Chapter 1, exercises 1.1, 1.2, 1.3 and 1.5: the pieces of mean value coordinates.

Each test states the property it checks and its tolerance; the reference passes them all.
"""
import numpy as np
import pytest

from cagelab.grading.checks import call, check_close, check_shape

from .quadrature import triangle_weight_integrals

ex = pytest.mark.exercise
RNG = np.random.default_rng(2026)


def unit(X):
    return X / np.linalg.norm(X, axis=-1, keepdims=True)


def triangle_view(eta, corners):
    """(d (1, 3), U (1, 3, 3)) of one point and one triangle, computed independently."""
    E = corners[None] - eta
    d = np.linalg.norm(E, axis=-1)
    return d, E / d[..., None]


def angles(U):
    """The test's own theta (..., 3), so that exercises 1.2 and 1.3 are graded on their own."""
    a, b = U[..., [1, 2, 0], :], U[..., [2, 0, 1], :]
    return 2 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


# ---------------------------------------------------------------- Exercise 1.1: angles

@ex("1.1", points=1)
def test_angles_match_arccos(impl):
    """theta_i is the angle between u_{i+1} and u_{i-1} (1e-12, well-conditioned angles)."""
    U = unit(RNG.normal(size=(500, 3, 3)))
    theta = call(impl.mvc.triangle_angles, U)
    check_shape("triangle_angles(U) for U (500, 3, 3)", theta, (500, 3))
    cos = np.einsum("nik,nik->ni", U[:, [1, 2, 0]], U[:, [2, 0, 1]])
    expected = np.arccos(np.clip(cos, -1, 1))
    good = np.abs(cos) < 0.99                      # arccos is accurate away from +-1
    check_close("theta_i = angle(u_{i+1}, u_{i-1})", np.where(good, theta, expected), expected, 1e-12)


@ex("1.1", points=1)
def test_angles_accurate_near_pi(impl):
    """Edges seen under nearly 180 degrees: theta = pi - 2e-9 exactly (1e-13).

    2 asin(l/2) loses half of the digits there; see the hint of the exercise.
    """
    alpha = np.array([1e-3, 1e-6, 1e-9, 1e-12])          # half of pi - theta
    a = np.stack([np.cos(alpha), np.sin(alpha), 0 * alpha], 1)
    b = a * np.array([-1, 1, 1])                              # mirror image across x = 0
    c = np.tile([0.0, 0.0, 1.0], (len(alpha), 1))
    U = np.stack([c, a, b], axis=1)                           # theta_0 = angle(a, b)
    theta = call(impl.mvc.triangle_angles, U)
    check_close("theta_0 of an edge seen under pi - 2 alpha", theta[:, 0], np.pi - 2 * alpha, 1e-13,
                hint="use theta = 2 atan2(|a - b|, |a + b|)")


# ------------------------------------------------------- Exercise 1.2: triangle weights

TRIANGLES = [np.array([[0.0, 0, 0], [1, 0, 0], [0.2, 1.1, 0.3]]),
             np.array([[0.3, -0.5, 1.0], [-0.7, 0.4, 0.2], [0.9, 0.8, -0.4]])]


def _off_triangle_points(corners, n, seed):
    """Points at least 0.3 away from the triangle's plane, on both sides."""
    rng = np.random.default_rng(seed)
    normal = unit(np.cross(corners[1] - corners[0], corners[2] - corners[0]))
    P = corners.mean(0) + rng.uniform(-1.5, 1.5, size=(4 * n, 3))
    dist = (P - corners[0]) @ normal
    return P[np.abs(dist) > 0.3][:n]


@ex("1.2", points=1)
@pytest.mark.parametrize("k", range(len(TRIANGLES)))
def test_triangle_weights_match_quadrature(impl, k):
    """w_i is twice the integral of Gamma_i / |x - eta| over the spherical triangle
    (relative 1e-9 against an independent Gauss quadrature on the flat triangle)."""
    corners = TRIANGLES[k]
    P = _off_triangle_points(corners, 12, seed=k)
    got, want = [], []
    for eta in P:
        d, U = triangle_view(eta, corners)
        theta = angles(U)
        got.append(call(impl.mvc.triangle_weights, d, U, theta)[0])
        want.append(2 * triangle_weight_integrals(eta, corners))
    got, want = np.array(got), np.array(want)
    scale = np.abs(want).max(axis=1, keepdims=True)
    check_close("per-triangle weight = 2 * quadrature (relative)", got / scale, want / scale, 1e-9, points=P)


@ex("1.2", points=1)
def test_triangle_weights_sign(impl):
    """Seen from behind, a triangle counts negatively: mirroring the point through the
    triangle's plane flips the sign of every weight (relative 1e-12)."""
    corners = TRIANGLES[1]
    normal = unit(np.cross(corners[1] - corners[0], corners[2] - corners[0]))
    P = _off_triangle_points(corners, 20, seed=7)
    mirrored = P - 2 * ((P - corners[0]) @ normal)[:, None] * normal
    w = []
    for Q in (P, mirrored):
        E = corners[None] - Q[:, None]
        d = np.linalg.norm(E, axis=-1)
        U = E / d[..., None]
        w.append(call(impl.mvc.triangle_weights, d, U, angles(U)))
    scale = np.abs(w[0]).max(axis=1, keepdims=True)
    check_close("w(mirrored point) = -w(point)", w[1] / scale, -w[0] / scale, 1e-12, points=P,
                hint="the weights carry the sign of det[u_0, u_1, u_2]")


@ex("1.2", points=1)
def test_triangle_weights_zero_in_plane(impl):
    """A point in the triangle's plane, outside the triangle, gets exactly zero weights
    (the spherical triangle is flat), never NaN."""
    corners = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    P = np.array([[1.3, 0.8, 0], [-0.5, 0.3, 0], [2.0, 0.0, 0], [0.7, -0.2, 0], [-1, -1, 0]])
    E = corners[None] - P[:, None]
    d = np.linalg.norm(E, axis=-1)
    U = E / d[..., None]
    w = call(impl.mvc.triangle_weights, d, U, angles(U))
    check_close("weights of a point in the plane, outside the triangle", w, 0.0, 0.0, points=P,
                hint="skip the triangle when det[u_0, u_1, u_2] vanishes")


# --------------------------------------------------- Exercise 1.3: on-triangle weights

@ex("1.3", points=1)
def test_on_triangle_barycentric(impl):
    """On the triangle the weights are its barycentric coordinates (1e-13); for example
    (0.6, 0.3, 0.1), where chord lengths instead of distances would give (0.570, 0.363, 0.067)."""
    corners = np.array([[0.0, 0, 0], [2, 0, 0], [0.5, 1.5, 0.2]])
    B = np.vstack([[0.6, 0.3, 0.1], RNG.dirichlet([1, 1, 1], size=50)])
    P = B @ corners
    E = corners[None] - P[:, None]
    d = np.linalg.norm(E, axis=-1)
    U = E / d[..., None]
    theta = angles(U)
    b = call(impl.mvc.on_triangle_weights, d, theta)
    check_close("on-triangle weights = barycentric coordinates", b, B, 1e-13, points=P,
                hint="w_i = sin(theta_i) d_{i-1} d_{i+1}: distances, not chords")


@ex("1.3", points=1)
def test_on_triangle_edge(impl):
    """On an edge the opposite corner gets 0 and the two ends interpolate linearly (1e-13)."""
    corners = np.array([[0.0, 0, 0], [1, 0, 0], [0.3, 0.9, 0]])
    s = np.linspace(0.05, 0.95, 7)
    P = (1 - s)[:, None] * corners[1] + s[:, None] * corners[2]   # on the edge opposite corner 0
    E = corners[None] - P[:, None]
    d = np.linalg.norm(E, axis=-1)
    U = E / d[..., None]
    b = call(impl.mvc.on_triangle_weights, d, angles(U))
    check_close("on-edge weights", b, np.stack([0 * s, 1 - s, s], 1), 1e-13, points=P)


# ----------------------------------------------------------- Exercise 1.5: deformation

@ex("1.5", points=1)
def test_deform_identity(impl):
    """Deforming with the rest cage moves nothing: deform(W, V) = W @ V (1e-15 relative)."""
    W = RNG.dirichlet(np.ones(8), size=30)
    V = RNG.normal(size=(8, 3))
    out = call(impl.mvc.deform, W, V)
    check_shape("deform(W (30, 8), V (8, 3))", out, (30, 3))
    check_close("deform(W, V) = sum_i W[:, i] V[i]", out, W @ V, 1e-14)


@ex("1.5", points=1)
def test_deform_affine(impl):
    """An affine edit of the cage moves the points by the same affine map, for weights that
    sum to one (1e-13)."""
    W = RNG.dirichlet(np.ones(8), size=30)
    V = RNG.normal(size=(8, 3))
    A, t = RNG.normal(size=(3, 3)), RNG.normal(size=3)
    out = call(impl.mvc.deform, W, V @ A.T + t)
    check_close("deform(W, A V + t) = A (W V) + t", out, (W @ V) @ A.T + t, 1e-13)
