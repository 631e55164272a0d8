"""Chapter 3, exercises 3.1 to 3.4: the pieces of positive mean value coordinates (the
rays and their solid angles, the first hit of a ray, one sample's contribution, the sum
per cage vertex). Each test states the property it checks and its tolerance.
"""
import itertools

import numpy as np
import pytest

from cagelab.grading.checks import call, check_all, check_close, check_shape
from cagelab.geometry.inside import winding_number

from ..conftest import CAGES, face_normals, inside_points
from . import helpers

ex = pytest.mark.exercise


def size(V):
    return float(np.linalg.norm(V.max(0) - V.min(0)))


def directions(impl, r):
    D, A = call(impl.pmvc.cube_map_directions, r)
    check_shape(f"cube_map_directions({r})[0] (directions)", D, (6 * r * r, 3))
    check_shape(f"cube_map_directions({r})[1] (solid angles)", A, (6 * r * r,))
    return D, A


# ------------------------------------------------- Exercise 3.1: the cube map's rays

@ex("3.1", points=1)
def test_directions_are_the_pixel_centres(impl):
    """The directions are the unit vectors through the centres of the r x r pixels of
    each face of the cube [-1, 1]^3, each once (pixel indices integers to 1e-12, in any
    order; r = 1, 3, 8)."""
    for r in (1, 3, 8):
        D, _ = directions(impl, r)
        check_close(f"|D| = 1 (r = {r})", np.linalg.norm(D, axis=1), 1.0, 1e-14)
        axis, sign, i, j = helpers.pixels_of(D, r)
        index = np.stack([i, j], axis=1)
        check_close(f"each direction goes through a pixel centre (r = {r})", index, np.round(index), 1e-12,
                    points=D, hint="centres at c_i = (2 i + 1 - r) / r on each face, then normalised")
        cells = {(a, s, int(round(x)), int(round(y))) for a, s, x, y in zip(axis, sign, i, j)
                 if 0 <= round(x) < r and 0 <= round(y) < r}
        check_all(f"every pixel of the 6 faces has its direction, once (r = {r})",
                  [len(cells) == 6 * r * r], [len(cells)])


@ex("3.1", points=1)
def test_solid_angles_of_the_pixels(impl):
    """Each direction's weight is the solid angle of its pixel, computed independently as
    two flat triangles (1e-14), and they add up to 4 pi (1e-12); r = 1, 2, 7, 16."""
    for r in (1, 2, 7, 16):
        D, A = directions(impl, r)
        axis, sign, i, j = helpers.pixels_of(D, r)
        expected = helpers.pixel_solid_angles(axis, sign, np.round(i), np.round(j), r)
        check_close(f"sum of the solid angles = 4 pi (r = {r})", np.array([A.sum()]), 4 * np.pi, 1e-12)
        check_close(f"solid angle of each pixel (r = {r})", A, expected, 1e-14, points=D,
                    hint="pixels near a cube corner subtend less than those at a face's centre: "
                         "use the exact solid angle of the pixel, not 4 pi / (6 r^2)")


@ex("3.1", points=1)
def test_directions_spread_evenly(impl):
    """The weighted rays integrate over the sphere like the uniform measure: the mean
    direction vanishes (1e-14), the second moments are 4 pi / 3 I (1e-12), the fourth moment
    of each coordinate is 4 pi / 5 (within 1 / r^2 at r = 16; equal weights miss it by 0.25)
    and random caps get their area (within 20 pixels' worth; the pixels on a cap's rim are
    in or out whole)."""
    r = 16
    D, A = directions(impl, r)
    check_close("sum_k A_k omega_k = 0 (opposite directions pair up)", (A @ D)[None], 0.0, 1e-14)
    check_close("sum_k A_k omega_k omega_k^T = 4 pi / 3 I", (D.T * A) @ D, 4 * np.pi / 3 * np.eye(3), 1e-12)
    check_close("sum_k A_k omega_x^4 = 4 pi / 5", (A @ D**4)[None], 4 * np.pi / 5, 1.0 / r**2,
                hint="the solid angles must make the sum a quadrature of the uniform measure")
    rng = np.random.default_rng(5)
    axes = rng.normal(size=(20, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angle = rng.uniform(0.3, 2.0, size=20)
    caps = (D @ axes.T > np.cos(angle)) * A[:, None]                  # (k, 20)
    pixel = 4 * np.pi / (6 * r * r)
    check_close("solid angle of random caps", caps.sum(0), 2 * np.pi * (1 - np.cos(angle)), 20 * pixel,
                points=axes)


# ------------------------------------------------ Exercise 3.2: the first hit of a ray

def rays(r=8):
    D = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))       # a test's own rays:
    D = np.vstack([D, np.random.default_rng(r).normal(size=(6 * r * r, 3))])   # diagonals, random
    return D / np.linalg.norm(D, axis=1, keepdims=True)


def hits(impl, origin, D, V, F):
    tri, dist, B = call(impl.pmvc.first_hit, origin, D, V, F)
    check_shape("first_hit: tri", tri, (len(D),))
    check_shape("first_hit: dist", dist, (len(D),))
    check_shape("first_hit: B", B, (len(D), 3))
    check_all("first_hit: tri holds integers", [np.issubdtype(tri.dtype, np.integer)], [str(tri.dtype)])
    return tri, dist, B


@ex("3.2", points=1)
def test_hits_lie_on_their_triangle(impl):
    """From points inside the L and the ant's cage, every ray hits; B is non-negative and
    sums to one (1e-14), and B @ corners is the point origin + dist D (1e-12 of the size)."""
    D = rays()
    for name in ["L", "ant"]:
        V, F = CAGES[name]
        for origin in inside_points(V, F, 4, seed=21):
            tri, dist, B = hits(impl, origin, D, V, F)
            check_all(f"[{name} cage] every ray from inside hits the cage (tri >= 0)", tri >= 0, tri, points=D)
            check_all(f"[{name} cage] barycentric coordinates >= 0", B >= 0, B, points=D)
            check_close(f"[{name} cage] barycentric coordinates sum to one", B.sum(1), 1.0, 1e-14, points=D)
            X = np.einsum("kc,kcx->kx", B, V[F[tri]])
            check_close(f"[{name} cage] B @ V[F[tri]] = origin + dist D", X / size(V),
                        (origin + dist[:, None] * D) / size(V), 1e-12, points=D,
                        hint="B[k, j] is the weight of corner F[tri[k], j]")


@ex("3.2", points=2)
def test_first_hit_is_the_nearest(impl):
    """Inside non-convex cages (L, notched box, the ant's) a ray may cross the cage three
    times or more; the hit returned must be the first: in front of the point (dist > 0),
    leaving the cage there (the ray crosses its triangle from the inside, D . n > 0), and
    with the whole way to it inside the cage (winding number > 1/2 at 19 points along it)."""
    D = rays()
    for name in ["L", "notched", "ant"]:
        V, F = CAGES[name]
        N = face_normals(V, F)
        for origin in inside_points(V, F, 3, seed=22):
            tri, dist, _ = hits(impl, origin, D, V, F)
            check_all(f"[{name} cage] the hit lies in front of the point (dist > 0)", dist > 0, dist, points=D,
                      hint="ignore intersections behind the point (s <= 0)")
            check_all(f"[{name} cage] the ray leaves the cage at its first hit (D . n > 0)",
                      np.einsum("kx,kx->k", D, N[tri]) > 0, tri, points=D)
            fractions = np.linspace(0.05, 0.95, 19)
            X = origin + (fractions[None, :, None] * dist[:, None, None]) * D[:, None, :]   # (k, 19, 3)
            inside = (winding_number(X.reshape(-1, 3), V, F) > 0.5).reshape(len(D), -1)
            check_all(f"[{name} cage] the way to the hit stays inside the cage (no nearer crossing)",
                      inside, inside.mean(axis=1), points=D,
                      hint="keep the smallest positive distance per ray, over all triangles")


@ex("3.2", points=1)
def test_no_cracks_through_edges_and_vertices(impl):
    """Rays that pass exactly through a cage edge or vertex hit: from the box's centre
    (rays through the faces' diagonals, the edges and the corners, at the distance to the
    box's surface, 1e-12) and from the centres of the L's cubes."""
    D = helpers.edge_rays(20)
    V, F = CAGES["box"]
    tri, dist, _ = hits(impl, np.zeros(3), D, V, F)
    check_all("[box cage] rays through edges and corners hit (tri >= 0)", tri >= 0, tri, points=D,
              hint="accept barycentric coordinates down to -HIT_EPS")
    check_close("[box cage] distance along rays through edges", dist, helpers.box_hit_distance(np.zeros(3), D),
                1e-12, points=D)
    V, F = CAGES["L"]
    for origin in np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [0.5, 1.5, 0.5]]):
        tri, _, _ = hits(impl, origin, D, V, F)
        check_all(f"[L cage] rays through edges hit from {origin.tolist()} (tri >= 0)", tri >= 0, tri, points=D)


@ex("3.2", points=1)
def test_rays_that_miss(impl):
    """From outside the box, rays that point away from it hit nothing: tri = -1,
    dist = inf and B = 0; the others hit the box's near side (1e-12)."""
    V, F = CAGES["box"]
    origin = np.array([3.0, 0.2, -0.1])
    D = rays()
    tri, dist, B = hits(impl, origin, D, V, F)
    expected = helpers.box_hit_distance(origin, D)
    away = ~np.isfinite(expected)
    check_all("rays that miss the cage: tri = -1", tri[away] == -1, tri[away], points=D[away])
    check_all("rays that miss the cage: dist = inf", np.isinf(dist[away]), dist[away], points=D[away])
    check_close("rays that miss the cage: B = 0", B[away], 0.0, 0.0, points=D[away])
    check_close("distance to the box's near side", dist[~away], expected[~away], 1e-12, points=D[~away])


# ------------------------------------------------ Exercise 3.3: one sample's contribution

@ex("3.3", points=1)
def test_sample_weight_is_hat_over_distance_times_solid_angle(impl):
    """C[k, j] = A[k] B[k, j] / dist[k] (relative 1e-15)."""
    rng = np.random.default_rng(31)
    dist = rng.uniform(0.01, 30.0, 200)
    B = rng.dirichlet([1, 1, 1], 200)
    A = rng.uniform(1e-4, 1e-2, 200)
    C = call(impl.pmvc.sample_weights, dist, B, A)
    check_shape("sample_weights(dist (200,), B (200, 3), A (200,))", C, (200, 3))
    expected = A[:, None] * B / dist[:, None]
    check_close("C = A B / dist (relative)", C / expected.max(1, keepdims=True),
                expected / expected.max(1, keepdims=True), 1e-15,
                hint="the hat functions at the hit divided by the distance, times the solid angle")


@ex("3.3", points=1)
def test_samples_without_hit_add_nothing(impl):
    """A ray that hits nothing (dist = inf, B = 0) contributes exactly 0, never NaN."""
    dist = np.array([1.0, np.inf, 2.0, np.inf])
    B = np.array([[0.2, 0.3, 0.5], [0, 0, 0], [1, 0, 0], [0, 0, 0]], dtype=float)
    A = np.full(4, 0.01)
    C = call(impl.pmvc.sample_weights, dist, B, A)
    check_close("contribution of rays without a hit", C[[1, 3]], 0.0, 0.0)
    check_close("contribution of rays with a hit", C[[0, 2]], 0.01 * B[[0, 2]] / dist[[0, 2], None], 1e-17)


# ------------------------------------------------ Exercise 3.4: the sum per cage vertex

@ex("3.4", points=1)
def test_accumulate_adds_per_vertex(impl):
    """w[i] is the sum of the contributions of every sample to corner i, over all the
    triangles around i (1e-13 against np.add.at); the total is kept (1e-13)."""
    V, F = CAGES["ant"]
    rng = np.random.default_rng(41)
    tri = rng.integers(0, len(F), 3000)
    C = rng.uniform(0.0, 1.0, (3000, 3))
    w = call(impl.pmvc.accumulate, tri, C, F, len(V))
    check_shape(f"accumulate(tri, C, F, m = {len(V)})", w, (len(V),))
    expected = np.zeros(len(V))
    np.add.at(expected, F[tri], C)
    check_close("sum per cage vertex", w[:, None], expected[:, None], 1e-13, points=V,
                hint="C[k, j] belongs to vertex F[tri[k], j]")
    check_close("total weight kept", np.array([w.sum()]), C.sum(), 1e-10)


@ex("3.4", points=1)
def test_accumulate_ignores_rays_without_hit(impl):
    """Samples with tri = -1 are ignored (they must not land on the last triangle's
    corners), and vertices that no sample sees get exactly 0."""
    V, F = CAGES["box"]
    tri = np.array([0, -1, 0, -1])
    C = np.array([[0.1, 0.2, 0.3], [5.0, 5.0, 5.0], [0.1, 0.1, 0.1], [7.0, 7.0, 7.0]])
    w = call(impl.pmvc.accumulate, tri, C, F, len(V))
    expected = np.zeros(len(V))
    np.add.at(expected, F[[0, 0]], C[[0, 2]])
    check_close("weights with rays that missed", w, expected, 1e-15,
                hint="F[-1] is the last triangle: skip tri < 0")
