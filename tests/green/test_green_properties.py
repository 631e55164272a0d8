"""Chapter 4, exercise 4.4: the properties the lecture claims for Green coordinates,
checked on every course cage (convex, non-convex, the ant's) with the hard points.

Tolerances are absolute for quantities without a unit (phi, the solid angles) and
relative to the cage's size for positions.
"""
import numpy as np
import pytest

from cagelab.grading.checks import PropertyFailure, call, check_all, check_close, check_shape
from cagelab.geometry.validate import CageError

from ..conftest import CAGES, each_cage, face_normals, inside_points, outside_points
from .exact import green_exact
from .quadrature import green_by_quadrature

ex = pytest.mark.exercise
TOL = 1e-10


def gc(impl, P, V, F):
    phi, psi = call(impl.green.green_coordinates, P, V, F)
    shape = f"green_coordinates(P {np.shape(P)}, V {V.shape}, F {F.shape})"
    check_shape(f"{shape}: phi", phi, (len(P), len(V)))
    check_shape(f"{shape}: psi", psi, (len(P), len(F)))
    return phi, psi


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


def reproduce(phi, psi, V, F):
    """sum_i phi_i v_i + sum_j psi_j n_j with the tests' own unit outward normals."""
    return phi @ V + psi @ face_normals(V, F)


@ex("4.4", points=0.5)
def test_partition_of_unity_and_positive_psi(impl):
    """Inside every cage sum_i phi_i = 1 (1e-10) and psi_j > 0 (psi do not sum to anything)."""
    def test(name, V, F):
        P = inside_points(V, F, 150)
        phi, psi = gc(impl, P, V, F)
        check_close("partition of unity inside: sum_i phi_i = 1", phi.sum(axis=1), 1.0, TOL, points=P)
        check_all("psi > 0 inside", psi > 0, psi.min(axis=1), points=P,
                  hint="psi is the integral of 1 / (4 pi |x - eta|) over the face")
    each_cage(test)


@ex("4.4", points=1)
def test_linear_reproduction_with_normals(impl):
    """Inside every cage sum_i phi_i v_i + sum_j psi_j n_j = p (1e-10 of the cage size),
    n_j the unit outward normals."""
    def test(name, V, F):
        P = inside_points(V, F, 200, seed=2)
        phi, psi = gc(impl, P, V, F)
        check_close("linear reproduction phi V + psi N = p", reproduce(phi, psi, V, F) / size(V), P / size(V),
                    TOL, points=P)
    each_cage(test)


@ex("4.4", points=1)
def test_agrees_with_quadrature(impl):
    """The closed form equals a Gauss quadrature of the defining integrals (1e-11), inside
    the box, the L and the notched box, and outside them."""
    for name in ["box", "L", "notched"]:
        V, F = CAGES[name]
        P = np.vstack([inside_points(V, F, 3, seed=5, gap=0.08), outside_points(V, F, 2, seed=6, gap=0.1)])
        phi, psi = gc(impl, P, V, F)
        want = [green_by_quadrature(p, V, F) for p in P]
        check_close(f"[{name} cage] phi = quadrature", phi, np.array([w[0] for w in want]), 1e-11, points=P)
        check_close(f"[{name} cage] psi = quadrature (relative to the size)", psi / size(V),
                    np.array([w[1] for w in want]) / size(V), 1e-11, points=P)


def laplacian(impl, P, V, F, h):
    """Fourth-order finite-difference Laplacian of (phi, psi) at P: (n, m + t)."""
    f = lambda X: np.hstack(gc(impl, X, V, F))
    centre = f(P)
    total = 0.0
    for e in np.eye(3):
        total = total + (-f(P + 2 * h * e) + 16 * f(P + h * e) - 30 * centre + 16 * f(P - h * e)
                         - f(P - 2 * h * e)) / (12 * h * h)
    return total


@ex("4.4", points=0.5)
def test_harmonic(impl):
    """phi and psi are harmonic inside: a fourth-order finite-difference Laplacian (step
    2e-3 of the size) vanishes to 1e-6 of the coordinates' second derivatives."""
    def test(name, V, F):
        P = inside_points(V, F, 12, seed=3, gap=0.08)
        h = 2e-3 * size(V)
        lap = laplacian(impl, P, V, F, h)
        # the scale: the largest one-directional second difference of each coordinate
        f = lambda X: np.hstack(gc(impl, X, V, F))
        second = max(np.abs(f(P + h * e) + f(P - h * e) - 2 * f(P)).max() for e in np.eye(3)) / h ** 2
        check_close("Laplacian of phi and psi / their largest second derivative", lap / second, 0.0, 1e-6,
                    points=P)
    each_cage(test, ["box", "L", "notched"])


def inward_directions(V, F):
    """Per edge (a, b) of F: its midpoint region's inward direction, -(n_1 + n_2) of its two
    faces (inside for convex, flat and reflex edges alike)."""
    N = face_normals(V, F)
    ends = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    edges, inverse = np.unique(ends, axis=0, return_inverse=True)
    total = np.zeros((len(edges), 3))
    np.add.at(total, inverse.ravel(), np.tile(N, (3, 1)))
    return edges, -total / np.linalg.norm(total, axis=1, keepdims=True)


def hard_points(V, F):
    """{kind: points inside} near faces, edges and vertices, and the points outside in a
    face's plane."""
    s = size(V)
    N = face_normals(V, F)
    edges, inward = inward_directions(V, F)
    mid = 0.35 * V[edges[:, 0]] + 0.65 * V[edges[:, 1]]
    vertex_in = np.zeros_like(V)
    np.add.at(vertex_in, F.ravel(), -np.repeat(N, 3, axis=0))
    vertex_in /= np.linalg.norm(vertex_in, axis=1, keepdims=True)
    points = {}
    for delta in (1e-4, 1e-7, 1e-10, 1e-12):
        points[f"{delta:g} inside the faces"] = V[F].mean(1) - delta * s * N
    for delta in (1e-4, 1e-6):
        points[f"{delta:g} inside the edges"] = mid + delta * s * inward
    for delta in (1e-4, 1e-8, 1e-12):
        points[f"{delta:g} inside the vertices"] = V + delta * s * vertex_in
    return points


def in_plane_outside_points(V, F):
    """Points exactly in a face's plane (a combination of its corners) but outside it and
    outside the cage."""
    rng = np.random.default_rng(9)
    A = rng.dirichlet([1, 1, 1], size=len(F))
    A[:, 0] -= 2.0
    A /= A.sum(axis=1, keepdims=True)
    P = np.einsum("tk,tkx->tx", A, V[F])
    from cagelab.geometry.inside import winding_number
    return P[np.abs(winding_number(P, V, F)) < 1e-9]


@ex("4.4", points=1)
def test_hard_points(impl):
    """Inside, 1e-4 to 1e-12 of the size from the faces, 1e-4 and 1e-6 from the edges and
    1e-4 to 1e-12 from the vertices: finite, partition of unity and linear reproduction
    (1e-10). Outside, in the plane of a face: sum phi = 0 and the reproduction gives 0
    (1e-10): the integrals of a closed surface seen from outside cancel. 1e-6 and 1e-10 of
    the size from edges of the box and the L: phi and psi equal the 40-digit closed form
    within 1e-12 + 1e-16 / distance (the point itself is known to 1e-16 of the size, and
    one face's coordinates turn by O(1) within the distance: that is their condition)."""
    def test(name, V, F):
        from cagelab.geometry.inside import winding_number
        for kind, P in hard_points(V, F).items():
            P = P[np.abs(winding_number(P, V, F) - 1) < 1e-6]         # (saddle vertices: stay inside)
            phi, psi = gc(impl, P, V, F)
            check_close(f"partition of unity {kind}", phi.sum(axis=1), 1.0, TOL, points=P)
            check_close(f"linear reproduction {kind}", reproduce(phi, psi, V, F) / size(V), P / size(V), TOL,
                        points=P, hint="near an edge, see edge_logs; near a face, the solid angle needs arctan2")
        P = in_plane_outside_points(V, F)
        phi, psi = gc(impl, P, V, F)
        check_close("outside in a face's plane: sum phi = 0", phi.sum(axis=1), 0.0, TOL, points=P,
                    hint="in the plane of a triangle, outside it, its solid angle is 0")
        check_close("outside in a face's plane: phi V + psi N = 0", reproduce(phi, psi, V, F) / size(V), 0.0,
                    TOL, points=P)
    each_cage(test)
    # The sums above are blind to errors in the edge terms (they cancel between the two faces
    # of an edge): the coordinates themselves, near edges, against 40-digit arithmetic.
    for name in ["box", "L"]:
        V, F = CAGES[name]
        edges, inward = inward_directions(V, F)
        pick = np.random.default_rng(1).choice(len(edges), 4, replace=False)
        mid = 0.35 * V[edges[pick, 0]] + 0.65 * V[edges[pick, 1]]
        for delta in (1e-6, 1e-10):
            P = mid + delta * size(V) * inward[pick]
            phi, psi = gc(impl, P, V, F)
            exact = [green_exact(p, V, F) for p in P]
            tol = 1e-12 + 1e-16 / delta
            check_close(f"[{name} cage] phi at {delta:g} from edges = 40-digit value", phi,
                        np.array([e[0] for e in exact]), tol, points=P,
                        hint="the naive ln((R + d) / (R - d)) cancels near an edge: see edge_logs")
            check_close(f"[{name} cage] psi at {delta:g} from edges = 40-digit value", psi / size(V),
                        np.array([e[1] for e in exact]) / size(V), tol, points=P)


@ex("4.4", points=0.5)
def test_units_and_orientation(impl):
    """Relative thresholds only: the box scaled by 1e-3 and by 1e3 and the ant's cage
    (about 40 across) keep partition of unity and reproduction (1e-10). A cage whose
    faces point inward is refused with a CageError (it would give sum phi = -1)."""
    V0, F0 = CAGES["box"]
    for c in (1e-3, 1e3):
        V, F = c * V0, F0
        P = inside_points(V, F, 60, seed=4)
        phi, psi = gc(impl, P, V, F)
        check_close(f"partition of unity in the box scaled by {c:g}", phi.sum(axis=1), 1.0, TOL, points=P,
                    hint="a threshold with a unit (an absolute epsilon) drops terms at other scales")
        check_close(f"reproduction in the box scaled by {c:g}", reproduce(phi, psi, V, F) / size(V), P / size(V),
                    TOL, points=P)
    V, F = CAGES["ant"]
    P = inside_points(V, F, 60, seed=4)
    phi, psi = gc(impl, P, V, F)
    check_close("partition of unity in the ant's cage", phi.sum(axis=1), 1.0, TOL, points=P)
    try:
        call(impl.green.green_coordinates, P[:3], V, F[:, ::-1])
    except CageError:
        pass
    else:
        raise PropertyFailure("an inward cage (F[:, ::-1]) is accepted; it must raise CageError "
                              "(use as_cage(V, F, require_outward=True))")


@ex("4.4", points=0.5)
def test_similarity_invariance(impl):
    """Rotating, scaling (0.6) and moving the cage moves the points by the same similarity:
    phi V' + psi s n' = similarity(p) (1e-10 of the size), with the tests' own stretch
    factor (0.6) and normals. (An affine map that is not a similarity is not reproduced.)"""
    rng = np.random.default_rng(4)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Q *= np.sign(np.linalg.det(Q))
    move = lambda X: 0.6 * X @ Q.T + np.array([3.0, -1.0, 0.5])
    for name in ["box", "L", "notched", "ant"]:
        V, F = CAGES[name]
        P = inside_points(V, F, 60, seed=7)
        phi, psi = gc(impl, P, V, F)
        moved = phi @ move(V) + psi @ (0.6 * face_normals(move(V), F))
        check_close(f"[{name} cage] similarity invariance of the deformation", moved / size(V), move(P) / size(V),
                    TOL, points=P)
