"""Chapter 3's wrong implementations (see ``mutants.py`` for the format): the mistakes the
issue names (every hit along a ray counted, the 1 / distance factor dropped, weights not
normalised, a sampler that is not uniform over the sphere) and a few more that are easy to
make in a ray caster; for the corrected method (exercise 3.6), the first hit subtracted
too, samples spread over the whole sphere instead of the back triangles' directions, a sign
error on the back triangles, the pieces' solid angle as their weight, no subdivision."""

ALL_HITS_COUNTED = '''    D, A = cube_map_directions(resolution)
    W = np.zeros((len(P), len(V)))
    for p, eta in enumerate(P):
        for j in range(len(F)):                # every triangle a ray crosses counts
            tri, dist, B = first_hit(eta, D, V, F[j:j + 1])
            W[p] += accumulate(np.where(tri >= 0, j, -1), sample_weights(dist, B, A), F, len(V))
        W[p] /= W[p].sum()
    return W
'''

UNIFORM_EXITS = '''    # samples over the whole sphere (the cube map), kept where they cross a back triangle
    D, A = cube_map_directions(resolution)
    fronts = np.flatnonzero(facing > 0)
    X = np.zeros(len(V))
    for b in np.flatnonzero(facing < 0):
        tri, dist, _ = first_hit(eta, D, V, F[[b]])
        for k in np.flatnonzero(tri >= 0):
            start = dist[k] * (1.0 + BEYOND)
            t2, d2, B = first_hit(eta + start * D[k], D[k:k + 1], V, F[fronts])
            if t2[0] >= 0:
                X[F[fronts[t2[0]]]] += 2.0 * A[k] / (start + d2[0]) * B[0]
    return X
'''

MUTANTS = [
    ("all hits along a ray counted instead of the first", "pmvc", [
        ("REPLACE_BODY:positive_mean_value_coordinates", ALL_HITS_COUNTED),
    ], ["test_linear_reproduction"]),
    ("the 1 / distance factor dropped", "pmvc", [
        ("    return (A / dist)[:, None] * B", "    return A[:, None] * np.where(np.isinf(dist), 0.0, 1.0)[:, None] * B"),
    ], ["test_sample_weight_is_hat_over_distance_times_solid_angle", "test_equals_mvc_on_convex_cages",
        "test_linear_reproduction"]),
    ("weights not normalised", "pmvc", [
        ("        W[p] = w / w.sum()", "        W[p] = w"),
    ], ["test_partition_of_unity", "test_linear_reproduction"]),
    ("biased sampler: every pixel weighted 4 pi / (6 r^2)", "pmvc", [
        ("    return D, np.tile(pixel, 6)", "    return D, np.full(len(D), 4 * np.pi / len(D))"),
    ], ["test_solid_angles_of_the_pixels", "test_directions_spread_evenly", "test_equals_mvc_on_convex_cages"]),
    ("biased sampler: directions left unnormalised (the cube's points)", "pmvc", [
        ('    D /= np.sqrt(np.einsum("kx,kx->k", D, D))[:, None]\n', ""),
    ], ["test_directions_are_the_pixel_centres", "test_equals_mvc_on_convex_cages"]),
    ("hits behind the point accepted", "pmvc", [
        (" & (s > 0.0)", ""),
    ], ["test_first_hit_is_the_nearest"]),
    ("the last hit along a ray instead of the first", "pmvc", [
        ("        nearest = s.argmin(axis=1)", "        nearest = np.where(np.isfinite(s), s, -np.inf).argmax(axis=1)"),
    ], ["test_first_hit_is_the_nearest"]),
    ("strict hit test: rays through shared edges slip through", "pmvc", [
        ("hit = (u >= -HIT_EPS) & (v >= -HIT_EPS) & (u + v <= 1.0 + HIT_EPS)", "hit = (u > 0.0) & (v > 0.0) & (u + v < 1.0)"),
    ], ["test_no_cracks_through_edges_and_vertices"]),
    ("barycentric coordinates given to the wrong corners", "pmvc", [
        ("np.stack([1.0 - uu - vv, uu, vv], axis=1)", "np.stack([uu, vv, 1.0 - uu - vv], axis=1)"),
    ], ["test_hits_lie_on_their_triangle", "test_linear_reproduction"]),
    ("rays without a hit added to the last triangle (F[-1])", "pmvc", [
        ("    seen = tri >= 0 ", "    seen = tri >= -1 "),
    ], ["test_accumulate_ignores_rays_without_hit"]),
    ("corrected: the correction also subtracts the first hit", "pmvc", [
        ("    start = h_b / (d @ n_b) * (1.0 + BEYOND)", "    start = 0.0"),
    ], ["test_close_to_a_converged_reference"]),
    ("corrected: exit samples drawn over the whole sphere, not where needed", "pmvc", [
        ("REPLACE_BODY:hidden_exits", UNIFORM_EXITS),
    ], ["test_hidden_exits_carry_the_mean_vectors"]),
    ("corrected: sign error on the back triangles", "pmvc", [
        ("        correction = entries + hidden_exits(", "        correction = -entries + hidden_exits("),
    ], ["test_close_to_a_converged_reference"]),
    ("corrected: a piece's sample weighted by its solid angle instead of |m|", "pmvc", [
        ("    weight = np.linalg.norm(m)\n    d = m / weight\n",
         "    weight = _solid_angle(C)\n    d = m / np.linalg.norm(m)\n"),
    ], ["test_hidden_exits_carry_the_mean_vectors"]),
    ("corrected: back triangles never subdivided (one sample each)", "pmvc", [
        ("            if len(candidates) > 1 and depth < MAX_DEPTH", "            if False and depth < MAX_DEPTH"),
    ], ["test_close_to_a_converged_reference"]),
]
