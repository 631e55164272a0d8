"""Wrong implementations of chapter 2 the autograder must catch (see mutants.py for the
format): the mistakes the issue names, and a few typical ones."""

NEAREST_VERTEX_AT_CUTS = (
    "    row, _, theta, G = grid_cuts(V, F, origin, h, labels)\n"
    "    G = sp.csr_matrix((np.ones(G.shape[0]), (np.arange(G.shape[0]), np.asarray(G.argmax(axis=1)).ravel())),\n"
    "                      shape=G.shape)\n")

NEAREST_VERTEX = '''    d = np.linalg.norm(X[:, None, :] - V[None], axis=2)
    nearest = d.argmin(axis=1)
    face = (F[None] == nearest[:, None, None]).any(axis=2).argmax(axis=1)
    bary = (F[face] == nearest[:, None]).astype(float)
    return face, bary, d.min(axis=1)
'''

MUTANTS = [
    ("boundary values of the nearest cage vertex instead of the hat functions", "harmonic", [
        ("REPLACE_BODY:closest_points", NEAREST_VERTEX),
    ], ["test_closest_points_off_the_cage", "test_boundary_values_are_the_hat_functions",
        "test_linear_reproduction_converges"]),
    ("inside and outside swapped", "harmonic", [
        ("    inside = winding_number(node_positions(origin, h, shape, band), V, F) > 0.5",
         "    inside = winding_number(node_positions(origin, h, shape, band), V, F) < 0.5"),
        ("    region_inside = winding_number(node_positions(origin, h, shape, first), V, F) > 0.5",
         "    region_inside = winding_number(node_positions(origin, h, shape, first), V, F) < 0.5"),
    ], ["test_inside_nodes_have_winding_number_one", "test_values_between_zero_and_one"]),
    ("boundary band one cell wide instead of one cell diagonal", "harmonic", [
        ("np.sqrt(3.0) * h * (1 + 1e-9))", "h * (1 + 1e-9))"),
    ], ["test_boundary_nodes_are_outside_and_near", "test_cells_of_inside_points_have_values"]),
    ("fast solver stopped after three iterations", "harmonic", [
        ("    for _ in range(max_iterations):\n        if (np.linalg.norm(R, axis=0) <= goal).all():",
         "    for _ in range(min(max_iterations, 3)):\n        if (np.linalg.norm(R, axis=0) <= goal).all():"),
    ], ["test_multigrid_reaches_the_tolerance", "test_partition_of_unity"]),
    ("iterative averaging stopped at a change of 1000 tol", "harmonic", [
        ("        if largest <= tol:", "        if largest <= 1e3 * tol:"),
    ], ["test_averaging_converges_to_the_solution"]),
    ("interpolation from the nearest node of the cell instead of trilinear", "harmonic", [
        ("        weight = np.prod(np.where(c == 1, frac, 1.0 - frac), axis=1)",
         "        weight = np.all(c == (frac >= 0.5), axis=1).astype(float)"),
    ], ["test_trilinear_reproduces_trilinear_functions", "test_trilinear_on_nodes_faces_and_border"]),
    ("barycentric coordinates not normalised (twice the sub-triangle areas)", "harmonic", [
        ("    bary, dist2 = _closest_on_triangles(X, T[face, 0], T[face, 1], T[face, 2])\n",
         "    bary, dist2 = _closest_on_triangles(X, T[face, 0], T[face, 1], T[face, 2])\n"
         "    bary = bary * np.linalg.norm(np.cross(T[face, 1] - T[face, 0], T[face, 2] - T[face, 0]), axis=1)[:, None]\n"),
    ], ["test_closest_points_on_the_cage", "test_interpolates_the_hat_functions_on_the_cage"]),
    ("points outside the cage not rejected", "harmonic", [
        ("    if outside.any():\n        j = int(np.flatnonzero(outside)[0])",
         "    if False:\n        j = int(np.flatnonzero(outside)[0])"),
    ], ["test_points_outside_raise"]),
    ("Shortley-Weller cut distance taken as h (theta = 1)", "harmonic", [
        ("    weight = 1.0 / theta\n", "    weight = np.ones_like(theta)\n"),
    ], ["test_shortley_weller_matrix", "test_shortley_weller_exact_for_linear_functions"]),
    ("cut point's value taken from the nearest cage vertex", "harmonic", [
        ("    row, _, theta, G = grid_cuts(V, F, origin, h, labels)\n", NEAREST_VERTEX_AT_CUTS),
    ], ["test_shortley_weller_right_hand_side", "test_shortley_weller_exact_for_linear_functions"]),
    ("Shortley-Weller rows scaled like the textbook's 2 / (a + b): A not symmetric", "harmonic", [
        ("    return A, (to_row @ G).tocsr(), inside\n",
         "    scale = sp.diags(6.0 / A.diagonal())\n    return (scale @ A).tocsr(), (scale @ to_row @ G).tocsr(), inside\n"),
    ], ["test_shortley_weller_matrix"]),
    ("a cut adds 1 / theta to the diagonal but keeps the missing neighbour's 1", "harmonic", [
        ("np.bincount(row, weight - 1.0, len(inside))", "np.bincount(row, weight, len(inside))"),
    ], ["test_shortley_weller_matrix", "test_shortley_weller_maximum_principle"]),
    ("a cut's 1 / theta subtracted from the diagonal: no longer an M-matrix", "harmonic", [
        ("np.bincount(row, weight - 1.0, len(inside))", "np.bincount(row, 1.0 - weight, len(inside))"),
    ], ["test_shortley_weller_matrix", "test_shortley_weller_maximum_principle"]),
]
