"""A compiled fast path for chapter 1's mean value coordinates.

Read this beside ``solutions/mvc.py``: :func:`mean_value_coordinates_fast` computes the
same numbers (to 1e-12, see ``tests/tooling/test_fast_mvc.py``) with the same formulas, the same
thresholds and the same order of special cases:

1. on a cage vertex (``d_i < ON_VERTEX_EPS * cage_scale(V)``): the unit row ``e_i``;
2. on a cage triangle (``|det| <= IN_PLANE_EPS`` and ``pi - h < ON_TRIANGLE_EPS``):
   that triangle's barycentric coordinates, nothing from the others;
3. everywhere else: per triangle, a Gauss rule if it looks small (longest edge below
   ``FAR_RATIO`` times its nearest corner's distance; its order by that ratio from
   ``FAR_ORDERS``), else the numerically stable form
   of Ju et al.'s weights, where a triangle whose plane holds the point (``|det| <=
   IN_PLANE_EPS``) contributes nothing; summed per cage vertex and normalised.

The reference is vectorised over (points, triangles, corners): clear, but it builds
arrays of about 200 bytes per point-triangle pair and evaluates both sides of every
``np.where``. Here numba compiles one plain loop per point, arranged so that nothing is
computed twice or in vain:

* the distances ``d_v`` and unit vectors ``u_v`` to the cage vertices are computed once
  per vertex (m per point), not once per triangle corner (3 t per point);
* what a point sees of an edge (the angle ``theta`` it subtends, its sine, the normal of
  its great circle) depends on the edge only, so it is computed once per edge: a closed
  cage has 3 t / 2 edges, half of the reference's 3 t ``atan2`` calls; the determinant
  ``u_0 . (u_1 x u_2)`` of a triangle reuses the normal of the edge opposite corner 0
  (the same products as the reference's ``np.cross``, up to an exact change of sign);
* of the two ways to get ``D_i = theta_{i+1} + theta_{i-1} - theta_i`` the reference
  computes both and keeps one; here the ``asin`` (and ``sin h``) is evaluated only when
  the plain subtraction is not accurate enough (``D_i < 0.1``).

Why not more shortcuts, such as reciprocals instead of divisions? They change the last
bits of intermediate values, and some regimes of the formula magnify last-bit changes (far
outside the cage, close to a face's plane and an edge's line). So the arithmetic here is
the reference's, in its order, down to the order in which ``np.einsum`` and ``np.sum``
add. (Measured: one reciprocal per vertex, per ``q_i`` and per ``det`` instead of 12
divisions a triangle gained 2-5% and moved the worst difference from the reference at the
tests' hard points from 4.6e-13 to 6.3e-13, too close to 1e-12 for that gain.)

One function differs in its last bits from the reference's: ``asin`` (numpy's vectorised
``arcsin`` and the C library's disagree in the last bit for about one argument in ten).
The quadrature adds its nodes in the reference's order. ``sin theta`` comes from the chords
``l = |a - b|``, ``k = |a + b|`` that give ``theta``, as in the reference:
``2 l k / (l^2 + k^2)``, accurate near pi.

The triangles that look small (all of them from far away, 58% of the pairs from the
ant's vertices inside its cage, at ratios 0.15 to 0.5: orders 9 and 10) are integrated
after the closed forms, band by band of FAR_ORDERS, all of a band's triangles together:
the loop over them is the innermost, and LLVM vectorises it (:func:`_band_quadrature`),
while each triangle adds its own nodes in the reference's order: about ten times cheaper
per node than one triangle at a time. The rest of the time goes to the edges (two
``sqrt`` and the C library's ``atan2``), the vertices and the closed form of the near
triangles: see ``benchmarks/bench_mvc.py``.

Memory: the output (n, m) and, per thread, scratch of O(m + t) numbers. The threads
(``prange``) share the points out; every point is computed by the same operations
whatever the thread, so the result does not depend on the number of threads, bit for bit.

The first call compiles the kernels (several seconds); ``cache=True`` stores the machine
code in ``__pycache__``, and later processes load it in a fraction of a second.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from cagelab.fast.threads import numba_threads
from cagelab.geometry.validate import as_cage, as_points, cage_scale

__all__ = ["mean_value_coordinates_fast", "cage_edges", "collapsed_gauss_rule",
           "ON_TRIANGLE_EPS", "IN_PLANE_EPS", "ON_VERTEX_EPS", "FAR_RATIO", "FAR_ORDERS"]

#: The reference's thresholds, repeated here (cagelab does not import solutions/);
#: ``tests/tooling/test_fast_mvc.py`` checks that they are the same as in ``solutions/mvc.py``.
ON_TRIANGLE_EPS = 1e-12
IN_PLANE_EPS = 1e-15
ON_VERTEX_EPS = 1e-12

#: Below this value ``D_i`` is recomputed from the sine formula (the reference's choice).
SMALL_ANGLE_SUM = 0.1

#: The reference's far field: a triangle whose longest edge is below FAR_RATIO times its
#: nearest corner's distance is integrated by a Gauss rule (:func:`_far_weights`)
#: instead of the closed form, whatever the point; its order is that of the first bound
#: of FAR_ORDERS its ratio longest edge / nearest distance is below (fewer nodes for the
#: triangles that look smaller, whose integrand is smoother).
FAR_RATIO = 0.5
FAR_ORDERS = ((0.01, 4), (0.02, 5), (0.1, 6), (0.15, 7), (0.4, 9), (FAR_RATIO, 10))

#: Options of every compiled function: machine code cached on disk; no fast-math (it would
#: reorder and fuse operations and break the equality with the reference); the numpy error
#: model (a division by zero gives inf or nan, as in numpy, instead of raising).
_JIT = dict(cache=True, fastmath=False, error_model="numpy")


@njit(**_JIT)
def _distances_and_directions(px, py, pz, V, E, d, U):
    """``E[v] = V[v] - p``, ``d[v] = |E[v]|`` and ``U[v] = E[v] / d[v]`` for every cage
    vertex, with the operations in the reference's order (``sqrt(einsum)``, see
    :func:`_dot`), so the values are bit-identical to the reference's per-corner ones.
    Returns the smallest distance (for the vertex test)."""
    d_min = np.inf
    for v in range(V.shape[0]):
        ex, ey, ez = V[v, 0] - px, V[v, 1] - py, V[v, 2] - pz
        dv = math.sqrt((ex * ex + ez * ez) + ey * ey)
        E[v, 0], E[v, 1], E[v, 2] = ex, ey, ez
        d[v] = dv
        U[v, 0], U[v, 1], U[v, 2] = ex / dv, ey / dv, ez / dv
        if dv < d_min:
            d_min = dv
    return d_min


@njit(**_JIT)
def _edge_quantities(U, edges, theta, sin_t, normal):
    """What the point sees of every cage edge (a, b): the angle ``theta`` it subtends, its
    sine, and the normal ``u_a x u_b`` of the edge's great circle.

    ``theta = 2 atan2(|u_a - u_b|, |u_a + u_b|)`` as in the reference's
    ``triangle_angles``, accurate at every angle (``2 asin(l / 2)`` is not near pi). The
    reference evaluates each of these three times per triangle corner; they depend on the
    edge only, so here they are evaluated once per edge: a cage has 3 t / 2 edges.
    Swapping a and b changes no bit of ``theta`` or ``sin_t`` (the squares are the same)
    and flips the sign of the normal exactly (``x y - y x`` is antisymmetric in floating
    point too), which ``tri_sign`` records per triangle corner."""
    for e in range(edges.shape[0]):
        a, b = edges[e, 0], edges[e, 1]
        ax, ay, az = U[a, 0], U[a, 1], U[a, 2]
        bx, by, bz = U[b, 0], U[b, 1], U[b, 2]
        mx, my, mz = ax - bx, ay - by, az - bz
        px, py, pz = ax + bx, ay + by, az + bz
        chord = math.sqrt((mx * mx + mz * mz) + my * my)          # |a - b| = 2 sin(theta / 2)
        cochord = math.sqrt((px * px + pz * pz) + py * py)        # |a + b| = 2 cos(theta / 2)
        th = 2.0 * math.atan2(chord, cochord)
        theta[e] = th
        # sin(theta) from the chords, as the reference does: 2 l k / (l^2 + k^2) is
        # 2 sin(theta/2) cos(theta/2) with l^2 + k^2 = 4, and unlike sin of the rounded theta
        # it keeps its digits close to pi (a point near an edge).
        sin_t[e] = 2.0 * chord * cochord / (chord * chord + cochord * cochord)
        normal[e, 0] = ay * bz - az * by                          # np.cross's formulas
        normal[e, 1] = az * bx - ax * bz
        normal[e, 2] = ax * by - ay * bx


@njit(**_JIT)
def _dot(A, i, B, j):
    """``A[i] . B[j]`` for 3-vectors. numpy's ``einsum("...k,...k->...")`` (which the
    reference uses for norms, determinants and dots) adds the three products as
    ``(x + z) + y`` (numpy 2.4 on x86-64: it works on pairs of numbers); the same order
    here makes the results identical to the last bit (``tests/tooling/test_fast_mvc.py`` checks
    it), which matters where the reference itself is sensitive, as close to an edge, and
    for the in-plane tests."""
    return (A[i, 0] * B[j, 0] + A[i, 2] * B[j, 2]) + A[i, 1] * B[j, 1]


@njit(**_JIT)
def _small_angle_sum(D, q, c, s, sin_h):
    """``D_i = theta_{i+1} + theta_{i-1} - theta_i`` when the subtraction ``D`` would lose
    digits (``D < 0.1``): from ``sin(D_i / 2) = q_i (1 + c_i) / (2 sin h)``, with
    ``1 + c = s^2 / (1 - c)`` when ``c < 0`` (no cancellation), clipped to [0, 1]."""
    if not D < SMALL_ANGLE_SUM:                  # also NaN, which np.where keeps as it is
        return D
    one_plus_c = s * s / (1.0 - c) if c < 0.0 else 1.0 + c
    x = q * one_plus_c / (2.0 * sin_h)
    if x < 0.0:
        x = 0.0
    elif x > 1.0:
        x = 1.0
    return 2.0 * math.asin(x)


@njit(**_JIT)
def _pick(sigma_next, sigma_prev, D_i, D_prev, D_next, h):
    """``theta_i - sigma_{i+1} theta_{i-1} - sigma_{i-1} theta_{i+1}``, with sigma the signs
    of the corner cosines, is one of ``-D_i``, ``D_{i-1}``, ``D_{i+1}``, ``2 h``."""
    if sigma_next > 0.0:
        return -D_i if sigma_prev > 0.0 else D_prev
    return D_next if sigma_prev > 0.0 else 2.0 * h


@njit(**_JIT)
def _closed_form_weights(U, d, th0, th1, th2, st0, st1, st2, det, h, i0, i1, i2,
                         normal, e0, e1, e2, sign0, sign1, sign2):
    """Case 3, the general weights of one triangle (solutions/mvc.py, triangle_weights),
    for a point off the triangle's plane. Returns (w0, w1, w2)."""
    # q_i = sin(theta_{i+1}) sin(theta_{i-1}): the sines of the two sides at corner i.
    q0, q1, q2 = st1 * st2, st2 * st0, st0 * st1
    # Cosine of the corner angle i between the great circles of the sides i+1 and i-1,
    # whose normals are n_k = u_{k+1} x u_{k-1} = sign_k * (the edge's normal):
    # c_i = -n_{i+1} . n_{i-1} / q_i (no cancellation for small triangles, unlike the
    # cosine law).
    c0 = -(sign1 * sign2 * _dot(normal, e1, normal, e2)) / q0
    c1 = -(sign2 * sign0 * _dot(normal, e2, normal, e0)) / q1
    c2 = -(sign0 * sign1 * _dot(normal, e0, normal, e1)) / q2
    # Signed sines of the corner angles (law of sines), and g_i = 1 - |c_i| = s_i^2 /
    # (1 + |c_i|) without cancellation.
    s0, s1, s2 = det / q0, det / q1, det / q2
    g0 = s0 * s0 / (1.0 + abs(c0))
    g1 = s1 * s1 / (1.0 + abs(c1))
    g2 = s2 * s2 / (1.0 + abs(c2))
    D0 = th1 + th2 - th0
    D1 = th2 + th0 - th1
    D2 = th0 + th1 - th2
    if D0 < SMALL_ANGLE_SUM or D1 < SMALL_ANGLE_SUM or D2 < SMALL_ANGLE_SUM:
        sin_h = math.sin(h)                      # needed by the small angle sums only
        D0 = _small_angle_sum(D0, q0, c0, s0, sin_h)
        D1 = _small_angle_sum(D1, q1, c1, s1, sin_h)
        D2 = _small_angle_sum(D2, q2, c2, s2, sin_h)
    # The numerator theta_i - c_{i+1} theta_{i-1} - c_{i-1} theta_{i+1}, with
    # c = sigma (1 - g): the part with the signs sigma only, plus small positive terms.
    sg0 = -1.0 if c0 < 0.0 else 1.0
    sg1 = -1.0 if c1 < 0.0 else 1.0
    sg2 = -1.0 if c2 < 0.0 else 1.0
    N0 = _pick(sg1, sg2, D0, D2, D1, h) + sg1 * g1 * th2 + sg2 * g2 * th1
    N1 = _pick(sg2, sg0, D1, D0, D2, h) + sg2 * g2 * th0 + sg0 * g0 * th2
    N2 = _pick(sg0, sg1, D2, D1, D0, h) + sg0 * g0 * th1 + sg1 * g1 * th0
    # 1 / (d_i sin(theta_{i+1}) s_{i-1}) = sin(theta_i) / (d_i det): the sign of det makes
    # a triangle seen from its back count negatively.
    return (N0 * st0 / (d[i0] * det), N1 * st1 / (d[i1] * det), N2 * st2 / (d[i2] * det))


@njit(**_JIT)
def _far_band(E, d, i0, i1, i2, bounds):
    """The reference's test for a small-looking triangle and its band (far_band): -1 unless
    the longest edge (from the corner vectors E, as the reference subtracts them) is below
    FAR_RATIO times the nearest corner's distance, else the first b with the longest edge
    below ``bounds[b]`` (FAR_ORDERS' bounds, the last one FAR_RATIO) times that distance."""
    l0 = math.sqrt(((E[i1, 0] - E[i2, 0]) ** 2 + (E[i1, 2] - E[i2, 2]) ** 2) + (E[i1, 1] - E[i2, 1]) ** 2)
    l1 = math.sqrt(((E[i2, 0] - E[i0, 0]) ** 2 + (E[i2, 2] - E[i0, 2]) ** 2) + (E[i2, 1] - E[i0, 1]) ** 2)
    l2 = math.sqrt(((E[i0, 0] - E[i1, 0]) ** 2 + (E[i0, 2] - E[i1, 2]) ** 2) + (E[i0, 1] - E[i1, 1]) ** 2)
    longest, nearest = max(l0, l1, l2), min(d[i0], d[i1], d[i2])
    if not longest < FAR_RATIO * nearest:
        return -1
    for b in range(bounds.shape[0]):
        if longest < bounds[b] * nearest:
            return b
    return bounds.shape[0] - 1


@njit(**_JIT)
def _scaled_corners(E, d, i0, i1, i2, C, jj):
    """Column ``jj`` of C (12, t): a small-looking triangle's corners ``E_k`` (x0, y0, z0,
    x1, ..., z2) and ``N = (E_1 - E_0) x (E_2 - E_0)`` (nx, ny, nz), all scaled, as in the
    reference's far_triangle_weights, by the power of two that brings the nearest corner to
    [1/2, 1) (exact, so neighbouring triangles keep sharing their corners, and no power of
    the distance overflows). Returns the exponent e (the weights scale back by 2^-e)."""
    _, e = math.frexp(min(d[i0], d[i1], d[i2]))
    for c in range(3):
        C[c, jj] = math.ldexp(E[i0, c], -e)
        C[3 + c, jj] = math.ldexp(E[i1, c], -e)
        C[6 + c, jj] = math.ldexp(E[i2, c], -e)
    ax, ay, az = C[3, jj] - C[0, jj], C[4, jj] - C[1, jj], C[5, jj] - C[2, jj]
    bx, by, bz = C[6, jj] - C[0, jj], C[7, jj] - C[1, jj], C[8, jj] - C[2, jj]
    C[9, jj], C[10, jj], C[11, jj] = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    return e


@njit(**_JIT)
def _band_quadrature(C, acc, bary, omega, first, stop, count):
    """Add to ``acc[:, jj]`` (3, t) ``sum_q omega_q b_{q,i} (X_q . N) / |X_q|^4`` over the
    nodes ``first:stop`` of ``bary`` (q, 3), ``omega`` (q,), for the ``count`` triangles of
    C (12, t) (:func:`_scaled_corners`), ``X_q = sum_k b_{q,k} E_k`` the point to the node.

    The loop over the triangles is the inner one: its iterations are independent, so LLVM
    vectorises it (4 triangles at a time in 256-bit registers, without fusing a multiply
    and an add), while each triangle still adds its nodes one after the other in the
    reference's order, with the reference's operations: the bits are the reference's.
    (Measured alone on 120 triangles, 100 nodes: 1.1 ns per node and triangle, against
    10.9 ns with the loop over the nodes inside, one triangle at a time.)"""
    for k in range(first, stop):
        b0, b1, b2, om = bary[k, 0], bary[k, 1], bary[k, 2], omega[k]
        for jj in range(count):
            x = b0 * C[0, jj] + b1 * C[3, jj] + b2 * C[6, jj]
            y = b0 * C[1, jj] + b1 * C[4, jj] + b2 * C[7, jj]
            z = b0 * C[2, jj] + b1 * C[5, jj] + b2 * C[8, jj]
            r2 = (x * x + z * z) + y * y                      # np.einsum's order (_dot)
            kernel = om * ((x * C[9, jj] + z * C[11, jj]) + y * C[10, jj]) / (r2 * r2)
            acc[0, jj] += kernel * b0
            acc[1, jj] += kernel * b1
            acc[2, jj] += kernel * b2


@njit(**_JIT)
def _far_weights(E, d, F, band_of, start, bary, omega, C, acc, index, expo, w):
    """The weights ``w[j]`` (t, 3) of the small-looking triangles by quadrature
    (solutions/mvc.py, far_triangle_weights), band by band: ``band_of[j]`` (t,) is the
    triangle's band (:func:`_far_band`, -1 for the others), and band b's rule is the nodes
    ``start[b]:start[b + 1]`` of ``bary``, ``omega``. Scratch: C (12, t), acc (3, t),
    index and expo (t,)."""
    for b in range(start.shape[0] - 1):
        count = 0
        for j in range(F.shape[0]):
            if band_of[j] == b:
                expo[count] = _scaled_corners(E, d, F[j, 0], F[j, 1], F[j, 2], C, count)
                index[count] = j
                count += 1
        for c in range(3):
            for jj in range(count):
                acc[c, jj] = 0.0
        _band_quadrature(C, acc, bary, omega, start[b], start[b + 1], count)
        for jj in range(count):
            for c in range(3):
                w[index[jj], c] = math.ldexp(acc[c, jj], -expo[jj])


@njit(**_JIT)
def _one_point(px, py, pz, V, F, F_flat, edges, tri_edges, tri_sign, vertex_tol, bounds, start, bary,
               omega, E, d, U, theta, sin_t, normal, w, band_of, C, acc, index, expo, row):
    """Mean value coordinates of the point (px, py, pz) into ``row`` (m,). Scratch:
    E, U (m, 3), d (m,) per vertex; theta, sin_t (e,), normal (e, 3) per edge; w (t, 3) per
    triangle corner; band_of, index, expo (t,), C (12, t), acc (3, t) for the quadrature
    (:func:`_far_weights`)."""
    d_min = _distances_and_directions(px, py, pz, V, E, d, U)
    for v in range(row.shape[0]):
        row[v] = 0.0

    # Case 1, on a cage vertex. Like the reference, take the first corner in triangle order
    # closer than the tolerance (the scan runs only for points on the cage's vertices).
    if d_min < vertex_tol:
        for k in range(F_flat.shape[0]):
            if d[F_flat[k]] < vertex_tol:
                row[F_flat[k]] = 1.0
                return

    _edge_quantities(U, edges, theta, sin_t, normal)
    for j in range(F.shape[0]):
        i0, i1, i2 = F[j, 0], F[j, 1], F[j, 2]
        # A triangle that looks small (it cannot hold the point): the Gauss rule, as the
        # reference does, which computes the closed form too and then overwrites it. Those
        # triangles are integrated after this loop, all of a band together (vectorised).
        band_of[j] = _far_band(E, d, i0, i1, i2, bounds)
        if band_of[j] >= 0:
            continue
        e0, e1, e2 = tri_edges[j, 0], tri_edges[j, 1], tri_edges[j, 2]   # edge opposite corner i
        th0, th1, th2 = theta[e0], theta[e1], theta[e2]
        st0, st1, st2 = sin_t[e0], sin_t[e1], sin_t[e2]
        # det[u0, u1, u2] = u0 . (u1 x u2), and u1 x u2 is the normal of the edge opposite
        # corner 0 times its sign: the same products as the reference's np.cross, already
        # computed per edge (a change of sign is exact, so the bits are the reference's).
        det = tri_sign[j, 0] * _dot(U, i0, normal, e0)
        h = 0.5 * (th0 + th1 + th2)
        if abs(det) <= IN_PLANE_EPS:
            if math.pi - h < ON_TRIANGLE_EPS:
                # Case 2, on this triangle: sin(theta_i) d_{i-1} d_{i+1} is twice the area of
                # the sub-triangle opposite corner i, i.e. the barycentric coordinates. The
                # first such triangle wins (a point on an edge lies on two) over the rest.
                # (np.sin(theta) as in the reference's on_triangle_weights: here only the
                # absolute error matters, and it is tiny.)
                b0 = math.sin(th0) * d[i2] * d[i1]
                b1 = math.sin(th1) * d[i0] * d[i2]
                b2 = math.sin(th2) * d[i1] * d[i0]
                total = b0 + b1 + b2
                row[i0], row[i1], row[i2] = b0 / total, b1 / total, b2 / total
                return
            w[j, 0] = w[j, 1] = w[j, 2] = 0.0   # in the triangle's plane, outside it
            continue
        w0, w1, w2 = _closed_form_weights(U, d, th0, th1, th2, st0, st1, st2, det, h,
                                          i0, i1, i2, normal, e0, e1, e2,
                                          tri_sign[j, 0], tri_sign[j, 1], tri_sign[j, 2])
        w[j, 0], w[j, 1], w[j, 2] = w0, w1, w2
    _far_weights(E, d, F, band_of, start, bary, omega, C, acc, index, expo, w)

    # Sum per cage vertex in triangle order, as the reference's sparse product does, then
    # normalise.
    for j in range(F.shape[0]):
        row[F[j, 0]] += w[j, 0]
        row[F[j, 1]] += w[j, 1]
        row[F[j, 2]] += w[j, 2]
    total = _pairwise_sum(row)
    for v in range(row.shape[0]):
        row[v] /= total


@njit(**_JIT)
def _block_sum(a, start, n):
    """numpy's sum of at most 128 numbers ``a[start:start + n]``: below 8 one accumulator,
    else 8 interleaved accumulators combined as a tree, then the leftovers."""
    if n < 8:
        s = 0.0
        for i in range(start, start + n):
            s += a[i]
        return s
    r0, r1, r2, r3 = a[start], a[start + 1], a[start + 2], a[start + 3]
    r4, r5, r6, r7 = a[start + 4], a[start + 5], a[start + 6], a[start + 7]
    i, stop = start + 8, start + n - n % 8
    while i < stop:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    s = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < start + n:
        s += a[i]
        i += 1
    return s


@njit(**_JIT)
def _pairwise_sum(a):
    """``a.sum()`` for a 1-D array, added in numpy's order, so that the normalisation
    divides by the same number as the reference's ``W.sum(axis=1)`` (the last bits of the
    sum matter where the weights nearly cancel, far outside the cage).

    numpy's pairwise summation splits a range of n > 128 numbers at
    ``n // 2 - (n // 2) % 8`` and adds the sums of the two halves; smaller ranges go to
    :func:`_block_sum`. numpy writes this recursively; numba cannot load a recursive
    function from its cache (the process crashes), so the same tree is walked here with an
    explicit stack: a range is pushed again, marked, under its two halves, and when it comes
    back its halves' sums are on top of the value stack. (For m > 8192 vertices numpy would
    sum in chunks of its buffer size; cages are far smaller.)"""
    task_start = np.empty(128, dtype=np.int64)
    task_size = np.empty(128, dtype=np.int64)
    task_merge = np.empty(128, dtype=np.bool_)
    values = np.empty(128)
    n_tasks, n_values = 1, 0
    task_start[0], task_size[0], task_merge[0] = 0, a.shape[0], False
    while n_tasks > 0:
        n_tasks -= 1
        start, size, merge = task_start[n_tasks], task_size[n_tasks], task_merge[n_tasks]
        if merge:                                   # both halves done: add them
            values[n_values - 2] = values[n_values - 2] + values[n_values - 1]
            n_values -= 1
        elif size <= 128:
            values[n_values] = _block_sum(a, start, size)
            n_values += 1
        else:
            half = size // 2
            half -= half % 8
            task_start[n_tasks], task_size[n_tasks], task_merge[n_tasks] = start, size, True
            task_start[n_tasks + 1], task_size[n_tasks + 1], task_merge[n_tasks + 1] = start + half, size - half, False
            task_start[n_tasks + 2], task_size[n_tasks + 2], task_merge[n_tasks + 2] = start, half, False
            n_tasks += 3                            # left half on top: it is summed first
    return values[0]


@njit(parallel=True, **_JIT)
def _mvc_kernel(P, V, F, edges, tri_edges, tri_sign, vertex_tol, bounds, start, bary, omega,
                workers, W):
    """Fill W (n, m) with the coordinates of the points P (n, 3). Each of the ``workers``
    threads takes a contiguous share of the points and allocates its scratch once; it
    writes only its points' rows, so the threads never write to the same memory."""
    n, m, t, n_edges = P.shape[0], V.shape[0], F.shape[0], edges.shape[0]
    F_flat = F.ravel()
    for k in prange(workers):
        E = np.empty((m, 3))
        d = np.empty(m)
        U = np.empty((m, 3))
        theta = np.empty(n_edges)
        sin_t = np.empty(n_edges)
        normal = np.empty((n_edges, 3))
        w = np.empty((t, 3))
        band_of = np.empty(t, dtype=np.int64)
        index = np.empty(t, dtype=np.int64)
        expo = np.empty(t, dtype=np.int64)
        C = np.empty((12, t))
        acc = np.empty((3, t))
        for p in range(k * n // workers, (k + 1) * n // workers):
            _one_point(P[p, 0], P[p, 1], P[p, 2], V, F, F_flat, edges, tri_edges, tri_sign,
                       vertex_tol, bounds, start, bary, omega, E, d, U, theta, sin_t, normal,
                       w, band_of, C, acc, index, expo, W[p])


def collapsed_gauss_rule(order):
    """Gauss rule on the reference triangle, as in the reference: barycentric nodes
    (order^2, 3) and weights (order^2,) summing to one; the square [0, 1]^2 collapsed onto
    the triangle (Duffy), exact for polynomials of degree 2 order - 2."""
    x, wx = np.polynomial.legendre.leggauss(order)
    x, wx = (x + 1) / 2, wx / 2
    s, t = (a.ravel() for a in np.meshgrid(x, x, indexing="ij"))
    weights = 2 * s * np.outer(wx, wx).ravel()           # Jacobian of the collapse
    return np.ascontiguousarray(np.stack([1 - s, s * (1 - t), s * t], axis=1)), weights


FAR_RULES = tuple(collapsed_gauss_rule(order) for _, order in FAR_ORDERS)


def packed_far_rules():
    """FAR_ORDERS and FAR_RULES as the kernel takes them: bounds (b,), ``start`` (b + 1,)
    such that band b's nodes are rows ``start[b]:start[b + 1]`` of the concatenated
    barycentric nodes (q, 3) and weights (q,)."""
    bounds = np.array([bound for bound, _ in FAR_ORDERS])
    start = np.cumsum([0] + [len(omega) for _, omega in FAR_RULES]).astype(np.int64)
    bary = np.ascontiguousarray(np.concatenate([nodes for nodes, _ in FAR_RULES]))
    return bounds, start, bary, np.concatenate([omega for _, omega in FAR_RULES])


def cage_edges(F):
    """Undirected edges of the triangles F (t, 3) and, per triangle corner, the edge
    opposite it.

    Returns
    -------
    edges : (e, 2) int64
        Each edge once, as (smaller index, larger index).
    tri_edges : (t, 3) int64
        ``edges[tri_edges[j, i]]`` joins corners ``i + 1`` and ``i - 1`` of triangle ``j``.
    tri_sign : (t, 3) float64
        +1 where corner ``i + 1`` is the edge's first end (smaller index), else -1: the
        reference's great-circle normal ``u_{i+1} x u_{i-1}`` is ``tri_sign`` times the
        edge's ``u_a x u_b``.
    """
    F = np.asarray(F, dtype=np.int64)
    first, second = F[:, [1, 2, 0]], F[:, [2, 0, 1]]          # corners i + 1 and i - 1
    ends = np.stack([np.minimum(first, second), np.maximum(first, second)], axis=-1)
    edges, inverse = np.unique(ends.reshape(-1, 2), axis=0, return_inverse=True)
    tri_sign = np.where(first < second, 1.0, -1.0)
    return (np.ascontiguousarray(edges), inverse.reshape(len(F), 3).astype(np.int64),
            np.ascontiguousarray(tri_sign))


def mean_value_coordinates_fast(P, V, F, threads=None):
    """Mean value coordinates of query points with respect to a closed triangle cage,
    compiled; same arguments, result and errors as ``solutions.mvc.mean_value_coordinates``.

    Parameters
    ----------
    P : (n, 3) array_like
        Query points, anywhere in space.
    V : (m, 3) array_like
        Cage vertices.
    F : (t, 3) array_like of int
        Cage triangles (closed, manifold, consistently oriented; either orientation).
    threads : int, optional
        Number of threads (1 .. ``numba.config.NUMBA_NUM_THREADS``); default: numba's
        current setting. The result does not depend on it.

    Returns
    -------
    W : (n, m) float64
        Rows sum to one and ``W @ V`` reproduces ``P``.

    Raises
    ------
    CageError
        For a bad cage or bad points (see :func:`cagelab.geometry.validate.as_cage`).
    ValueError
        For a number of threads out of range.
    """
    P = as_points(P)
    V, F = as_cage(V, F, require_outward=False)
    edges, tri_edges, tri_sign = cage_edges(F)
    vertex_tol = ON_VERTEX_EPS * cage_scale(V)
    bounds, start, bary, omega = packed_far_rules()
    W = np.empty((len(P), len(V)))
    with numba_threads(threads) as threads:
        _mvc_kernel(P, V, F, edges, tri_edges, tri_sign, vertex_tol, bounds, start, bary,
                    omega, min(threads, len(P)), W)
    return W
