"""Chapter 4, exercises 4.1, 4.2, 4.3 and 4.5: the pieces of Green coordinates.

Each test states the property it checks and its tolerance; the reference passes them all.
The expected values come from routes of the tests' own: the corner angles of the
spherical triangle (Girard), a Gauss quadrature of the defining integrals, the closed
form in 40-digit arithmetic, and an SVD.
"""
import numpy as np
import pytest

from cagelab.grading.checks import call, check_all, check_close, check_shape

from ..conftest import CAGES, inside_points, outside_points
from .exact import triangle_terms_exact
from .quadrature import green_by_quadrature, triangle_integrals

ex = pytest.mark.exercise
RNG = np.random.default_rng(2026)


def unit(X):
    return X / np.linalg.norm(X, axis=-1, keepdims=True)


def normal(corners):
    return unit(np.cross(corners[1] - corners[0], corners[2] - corners[0]))


TRIANGLES = [np.array([[0.0, 0, 0], [1, 0, 0], [0.2, 1.1, 0.3]]),
             np.array([[0.3, -0.5, 1.0], [-0.7, 0.4, 0.2], [0.9, 0.8, -0.4]])]


def off_triangle_points(corners, n, seed, gap=0.3):
    """Points at least ``gap`` away from the triangle's plane, on both sides."""
    rng = np.random.default_rng(seed)
    P = corners.mean(0) + rng.uniform(-1.5, 1.5, size=(6 * n, 3))
    return P[np.abs((P - corners[0]) @ normal(corners)) > gap][:n]


# ---------------------------------------------------------- Exercise 4.1: solid angle

def girard(E):
    """Solid angle (...,) from the corner angles of the spherical triangle (Girard's
    theorem: area = A + B + C - pi), signed by det: an independent, well-conditioned route
    for triangles that are not thin."""
    U = unit(E)
    angles = []
    for k in range(3):
        a, b, c = U[..., k, :], U[..., (k + 1) % 3, :], U[..., (k + 2) % 3, :]
        tb = unit(b - np.sum(a * b, -1, keepdims=True) * a)         # tangents at a
        tc = unit(c - np.sum(a * c, -1, keepdims=True) * a)
        angles.append(np.arccos(np.clip(np.sum(tb * tc, -1), -1, 1)))
    det = np.einsum("...k,...k->...", U[..., 0, :], np.cross(U[..., 1, :], U[..., 2, :]))
    return np.sign(det) * (sum(angles) - np.pi)


@ex("4.1", points=1)
def test_solid_angle_matches_girard(impl):
    """Omega equals the spherical excess A + B + C - pi of the projected triangle, signed
    (1e-12); the corners on the three axes give an octant, 4 pi / 8."""
    E = RNG.normal(size=(400, 3, 3)) * RNG.uniform(0.5, 2.0, size=(400, 1, 1))
    omega = call(impl.green.solid_angle, E)
    check_shape("solid_angle(E) for E (400, 3, 3)", omega, (400,))
    expected = girard(E)
    good = np.abs(np.abs(expected) - np.pi) < 0.9 * np.pi           # arccos is fine here
    check_close("Omega = A + B + C - pi (Girard)", np.where(good, omega, expected), expected, 1e-12)
    check_close("solid angle of an octant", call(impl.green.solid_angle, np.eye(3)[None]), [np.pi / 2], 1e-14)


@ex("4.1", points=1)
def test_solid_angle_sign_and_plane(impl):
    """Seen from the mirror image through the triangle's plane the solid angle changes
    sign (1e-13); in the plane, outside the triangle, it is 0 (1e-15), not a special value."""
    corners = TRIANGLES[1]
    n = normal(corners)
    P = off_triangle_points(corners, 30, seed=3)
    mirrored = P - 2 * ((P - corners[0]) @ n)[:, None] * n
    omega = call(impl.green.solid_angle, corners[None] - P[:, None])
    omega_m = call(impl.green.solid_angle, corners[None] - mirrored[:, None])
    check_close("Omega(mirrored point) = -Omega(point)", omega_m, -omega, 1e-13, points=P)
    check_all("Omega > 0 on the inner side (corners counter-clockwise seen from outside)",
              omega * np.sign((corners[0] - P) @ n) > 0, omega, points=P)
    A = RNG.dirichlet([1, 1, 1], size=40)
    A[:, 0] -= 1.5                                   # barycentric (negative, ., .): outside
    A /= A.sum(axis=1, keepdims=True)
    Q = A @ corners
    check_close("Omega in the triangle's plane, outside the triangle", call(
        impl.green.solid_angle, corners[None] - Q[:, None]), 0.0, 1e-15, points=Q,
        hint="arctan2(det, denominator) is 0 there; no special case (the listing's returns 2/pi)")


@ex("4.1", points=1)
def test_solid_angle_closed_cage(impl):
    """Summed over a closed cage's triangles, the solid angle is 4 pi inside and 0 outside
    (1e-12), also 1e-13 of the size from the faces, where each face covers nearly a
    hemisphere, and on the ant's cage (about 40 units across)."""
    for name in ["box", "L", "ant"]:
        V, F = CAGES[name]
        s = np.linalg.norm(V.max(0) - V.min(0))
        n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        n = unit(n)
        near = V[F].mean(1) - 1e-13 * s * n                             # just inside each face
        P = np.vstack([inside_points(V, F, 50), near])
        total = call(impl.green.solid_angle, V[F][None] - P[:, None, None]).sum(axis=1)
        check_close(f"[{name} cage] sum of the solid angles inside = 4 pi", total, 4 * np.pi, 1e-12 * 4 * np.pi,
                    points=P, hint="close to a face the denominator is negative: use arctan2")
        P = outside_points(V, F, 50)
        total = call(impl.green.solid_angle, V[F][None] - P[:, None, None]).sum(axis=1)
        check_close(f"[{name} cage] sum of the solid angles outside = 0", total, 0.0, 1e-12 * 4 * np.pi, points=P)


# ---------------------------------------------------- Exercise 4.2: triangle terms

def terms(impl, corners, P):
    """phi (n, 3), psi (n,) of one triangle for the points P (n, 3)."""
    phi, psi = call(impl.green.triangle_terms, corners[None] - P[:, None])
    check_shape(f"triangle_terms(E) phi for E ({len(P)}, 3, 3)", phi, (len(P), 3))
    check_shape(f"triangle_terms(E) psi for E ({len(P)}, 3, 3)", psi, (len(P),))
    return phi, psi


@ex("4.2", points=1)
@pytest.mark.parametrize("k", range(len(TRIANGLES)))
def test_triangle_terms_match_quadrature(impl, k):
    """phi_k and psi are the integrals of Gamma_k (x - eta).n / (4 pi |x - eta|^3) and of
    1 / (4 pi |x - eta|) over the triangle (1e-12, relative to the largest, against an
    independent Gauss quadrature), on both sides of the triangle."""
    corners = TRIANGLES[k]
    P = off_triangle_points(corners, 16, seed=k)
    phi, psi = terms(impl, corners, P)
    want = [triangle_integrals(p, corners) for p in P]
    want_phi, want_psi = np.array([w[0] for w in want]), np.array([w[1] for w in want])
    scale = np.abs(want_phi).max()
    check_close("phi of one triangle = quadrature", phi / scale, want_phi / scale, 1e-12, points=P)
    check_close("psi of one triangle = quadrature", psi / want_psi.max(), want_psi / want_psi.max(), 1e-12,
                points=P, hint="psi = -Omega h - sum_k C_k (J_k . N): mind both signs")


@ex("4.2", points=1)
def test_triangle_terms_in_plane(impl):
    """In the triangle's plane, outside it (also on the line of an edge, beyond its ends),
    phi = 0 (the double layer vanishes there, 1e-14) and psi is the quadrature's (1e-12)."""
    corners = TRIANGLES[0] * 1.7
    A = RNG.dirichlet([1, 1, 1], size=12)
    A[:, 1] -= 1.2
    A /= A.sum(axis=1, keepdims=True)
    line = np.array([[1.8, -0.8, 0.0], [-0.6, 0.0, 1.6]])          # on the lines of two edges
    P = np.vstack([A, line]) @ corners
    phi, psi = terms(impl, corners, P)
    check_close("phi in the triangle's plane, outside it", phi, 0.0, 1e-14, points=P,
                hint="no special value for the solid angle in the plane: it is 0")
    want = np.array([triangle_integrals(p, corners)[1] for p in P])
    check_close("psi in the triangle's plane = quadrature", psi, want, 1e-12, points=P)


def near_points(corners, seed):
    """{kind: (points (k, 3), distances (k,))} close to the triangle's edges and corners."""
    rng = np.random.default_rng(seed)
    n = normal(corners)
    out = {}
    for k in range(3):
        a, b = corners[(k + 1) % 3], corners[(k + 2) % 3]
        mid = a + rng.uniform(0.2, 0.8) * (b - a)
        across = unit(np.cross(n, b - a))                       # in the plane, into the triangle
        for delta in (1e-5, 1e-6, 1e-7):
            for kind, direction in [("above an edge", n), ("below an edge", -n), ("over the triangle, near an edge", unit(n + across)),
                                    ("in the plane beyond an edge", -across),
                                    ("near an edge, slanted", unit(n - 2 * across))]:
                X, d = out.setdefault(kind, ([], []))
                X.append(mid + delta * direction)
                d.append(delta)
        for delta in (1e-4, 1e-8, 1e-12):
            X, d = out.setdefault("near a corner", ([], []))
            X.append(corners[k] + delta * unit(rng.normal(size=3)))
            d.append(delta)
    return {kind: (np.array(X), np.array(d)) for kind, (X, d) in out.items()}


@ex("4.2", points=1)
@pytest.mark.parametrize("k", range(len(TRIANGLES)))
def test_triangle_terms_near_edges_and_corners(impl, k):
    """1e-5 to 1e-7 of the size from an edge (above, below, beyond it in the plane, slanted)
    and 1e-4 to 1e-12 from a corner: phi and psi equal the closed form evaluated in 40
    digits, within 1e-12 + 2e-17 / distance (a point near an edge is itself only known to
    1e-16, and the coordinates turn by O(1) within the distance)."""
    corners = TRIANGLES[k]
    for kind, (P, dist) in near_points(corners, seed=k).items():
        phi, psi = terms(impl, corners, P)
        exact = [triangle_terms_exact(p, corners) for p in P]
        tol = 1e-12 + 2e-17 / dist
        err_phi = np.abs(phi - np.array([e[0] for e in exact])).max(axis=1)
        err_psi = np.abs(psi - np.array([e[1] for e in exact]))
        check_close(f"phi {kind} (error / tolerance)", err_phi / tol, 0.0, 1.0, points=P,
                    hint="the naive ln((R + d) / (R - d)) cancels near an edge: see edge_logs")
        check_close(f"psi {kind} (error / tolerance)", err_psi / tol, 0.0, 1.0, points=P)


@ex("4.2", points=1)
def test_triangle_terms_units(impl):
    """No unit hides in the formulas: scaling the triangle and the point by c (1e-4, 1e4)
    leaves phi unchanged and multiplies psi by c; moving and rotating both changes nothing
    (relative 1e-12)."""
    corners = TRIANGLES[1]
    P = off_triangle_points(corners, 20, seed=5, gap=0.05)
    phi, psi = terms(impl, corners, P)
    Q, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    Q *= np.sign(np.linalg.det(Q))
    for c in (1e-4, 1e4):
        phi_c, psi_c = terms(impl, c * corners @ Q.T + 3 * c, c * P @ Q.T + 3 * c)
        check_close(f"phi of the triangle scaled by {c:g}", phi_c, phi, 1e-12 * np.abs(phi).max(), points=P,
                    hint="a threshold with a unit (an absolute epsilon) breaks this")
        check_close(f"psi of the triangle scaled by {c:g}, divided by {c:g}", psi_c / c, psi, 1e-12 * psi.max(),
                    points=P)


# ---------------------------------------------------- Exercise 4.3: stretch factors

def stretch(impl, V, F, V_deformed):
    s = call(impl.green.stretch_factors, V, F, V_deformed)
    check_shape(f"stretch_factors for {len(F)} triangles", s, (len(F),))
    return s


def stretch_svd(V, F, V_deformed):
    """The tests' own stretch factors, by SVD."""
    out = []
    for tri in F:
        B = np.stack([V[tri[1]] - V[tri[0]], V[tri[2]] - V[tri[0]]], 1)
        B2 = np.stack([V_deformed[tri[1]] - V_deformed[tri[0]], V_deformed[tri[2]] - V_deformed[tri[0]]], 1)
        sigma = np.linalg.svd(B2 @ np.linalg.pinv(B), compute_uv=False)[:2]
        out.append(np.sqrt((sigma ** 2).sum() / 2))
    return np.array(out)


def random_triangles(n, seed):
    """n separate random triangles as a (V (3n, 3), F (n, 3)) soup."""
    rng = np.random.default_rng(seed)
    return rng.normal(size=(3 * n, 3)), np.arange(3 * n).reshape(n, 3)


@ex("4.3", points=1)
def test_stretch_matches_singular_values(impl):
    """s = sqrt((sigma_1^2 + sigma_2^2) / 2), sigma the singular values of the linear map
    between the rest and the deformed triangle (relative 1e-12, against an SVD)."""
    V, F = random_triangles(200, seed=1)
    V_deformed = RNG.normal(size=V.shape)
    s = stretch(impl, V, F, V_deformed)
    expected = stretch_svd(V, F, V_deformed)
    check_close("stretch factor = sqrt((sigma_1^2 + sigma_2^2) / 2) (relative)", s / expected, 1.0, 1e-12)


@ex("4.3", points=1)
def test_stretch_of_similarities(impl):
    """A rigid motion stretches nothing (s = 1) and a uniform scaling by c stretches every
    triangle by c (relative 1e-13), on the ant's cage."""
    V, F = CAGES["ant"]
    Q, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    Q *= np.sign(np.linalg.det(Q))
    check_close("stretch of a rigid motion", stretch(impl, V, F, V @ Q.T + [5.0, -2, 1]), 1.0, 1e-13)
    check_close("stretch of a scaling by 2.5, divided by 2.5", stretch(impl, V, F, 2.5 * V @ Q.T) / 2.5, 1.0, 1e-13)


@ex("4.3", points=1)
def test_stretch_anisotropic(impl):
    """Stretching a triangle by 2 along one direction of its plane gives s = sqrt(5/2),
    not sqrt(area ratio) = sqrt(2) (relative 1e-12)."""
    V, F = random_triangles(50, seed=2)
    V_deformed = V.copy()
    for tri in F:
        a = unit(V[tri[1]] - V[tri[0]])
        X = V[tri] - V[tri[0]]
        V_deformed[tri] = V[tri[0]] + X + np.outer(X @ a, a)          # doubles the component along a
    check_close("stretch of a 2 x 1 stretch (expected sqrt(5/2))", stretch(impl, V, F, V_deformed),
                np.sqrt(2.5), 1e-12 * np.sqrt(2.5),
                hint="s is the quadratic mean of the singular values, not sqrt(A' / A)")


# ----------------------------------------------------------- Exercise 4.5: deformation

def unit_normals(V, F):
    return unit(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]))


def deformed(impl, phi, psi, V, F, V_deformed):
    out = call(impl.green.deform, phi, psi, V, F, V_deformed)
    check_shape(f"deform(phi {phi.shape}, psi {psi.shape}, ...)", out, (len(phi), 3))
    return out


@ex("4.5", points=1)
def test_deform_formula(impl):
    """f = sum_i phi_i v'_i + sum_j psi_j s_j n'_j, n' the deformed unit outward normals and
    s the stretch factors (1e-12), for arbitrary coordinates and a random edit of the L."""
    V, F = CAGES["L"]
    phi = RNG.normal(size=(30, len(V)))
    psi = RNG.uniform(0, 1, size=(30, len(F)))
    V_deformed = V * [1.2, 0.9, 1.1] + 0.1 * RNG.normal(size=V.shape)
    expected = phi @ V_deformed + psi @ (stretch_svd(V, F, V_deformed)[:, None] * unit_normals(V_deformed, F))
    check_close("deform = phi V' + psi (s n')", deformed(impl, phi, psi, V, F, V_deformed), expected, 1e-12,
                hint="outward normals of the deformed cage, scaled by the stretch factors")


@ex("4.5", points=1)
def test_deform_rest_and_similarity(impl):
    """With coordinates from the tests' quadrature: the rest cage gives the identity, and a
    rotated, scaled (1.7) and moved cage moves the points by the same similarity (1e-10)."""
    V, F = CAGES["box"]
    P = inside_points(V, F, 5, seed=8, gap=0.1)
    coords = [green_by_quadrature(p, V, F) for p in P]
    phi, psi = np.array([c[0] for c in coords]), np.array([c[1] for c in coords])
    check_close("deform with the rest cage = identity", deformed(impl, phi, psi, V, F, V), P, 1e-10, points=P)
    Q, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    Q *= np.sign(np.linalg.det(Q))
    move = lambda X: 1.7 * X @ Q.T + [0.5, -2.0, 1.0]
    check_close("deform with a similar cage = the similarity of the points",
                deformed(impl, phi, psi, V, F, move(V)), move(P), 1e-10, points=P)
