"""Wrong implementations of chapter 4 (Green coordinates) the autograder must catch: the
bugs of the lecture's listing and of public code named in MATH.md, and typical mistakes.
Same format as tests/tooling/mutants.py: (name, module, edits, tests it must fail)."""

NAIVE_EDGE_LOGS = '''    e1, e2 = E[..., NEXT, :], E[..., PREV, :]
    R = _norm(e1) + _norm(e2)
    length = _norm(e1 - e2)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log((R + length) / (R - length))
'''

AREA_RATIO_STRETCH = '''    _, area = face_normals(V, F)
    _, area_deformed = face_normals(V_deformed, F)
    return np.sqrt(area_deformed / area)
'''

MUTANTS = [
    ("degenerate solid angle returns 2/pi (the listing's M_2_PI)", "green", [
        ("    return 2.0 * np.arctan2(det, denominator)\n",
         "    flat = np.abs(det / (la * lb * lc)) < 1e-10\n"
         "    return np.where(flat, 2.0 / np.pi, 2.0 * np.arctan2(det, denominator))\n"),
    ], ["test_solid_angle_sign_and_plane", "test_triangle_terms_in_plane", "test_hard_points"]),
    ("solid angle with arctan instead of arctan2", "green", [
        ("    return 2.0 * np.arctan2(det, denominator)\n", "    return 2.0 * np.arctan(det / denominator)\n"),
    ], ["test_solid_angle_closed_cage", "test_partition_of_unity_and_positive_psi"]),
    ("unsigned solid angle", "green", [
        ("    return 2.0 * np.arctan2(det, denominator)\n", "    return 2.0 * np.abs(np.arctan2(det, denominator))\n"),
    ], ["test_solid_angle_sign_and_plane", "test_agrees_with_quadrature"]),
    ("area from a misplaced norm (the listing's typo)", "green", [
        ("    twice_area = _norm(twice_area_normal)\n    N = twice_area_normal / twice_area[..., None]\n",
         "    N = twice_area_normal / _norm(twice_area_normal)[..., None]\n"
         "    twice_area = _norm(np.cross(E[..., 1, :] - E[..., 0, :], E[..., 2, :] - _norm(E[..., 0, :])[..., None]))\n"),
    ], ["test_triangle_terms_match_quadrature", "test_linear_reproduction_with_normals"]),
    ("absolute threshold on |w| drops phi (a public version's 0.01)", "green", [
        ("    phi = _dot(Q[..., None, :], J) / twice_area[..., None]\n",
         "    phi = _dot(Q[..., None, :], J) / twice_area[..., None]\n"
         "    phi = np.where((np.sqrt(0.5 * twice_area) * _norm(Q) < 0.01)[..., None], 0.0, phi)\n"),
    ], ["test_units_and_orientation", "test_triangle_terms_units"]),
    ("psi's sign flipped", "green", [
        ("    psi = -omega * _dot(E[..., 0, :], N) - np.einsum(",
         "    psi = omega * _dot(E[..., 0, :], N) + np.einsum("),
    ], ["test_triangle_terms_match_quadrature", "test_linear_reproduction_with_normals"]),
    ("solid angle not divided by 4 pi", "green", [
        ("    omega = solid_angle(E) / FOUR_PI\n", "    omega = solid_angle(E)\n"),
    ], ["test_triangle_terms_match_quadrature", "test_partition_of_unity_and_positive_psi"]),
    ("naive edge logarithm ln((R + d) / (R - d))", "green", [
        ("REPLACE_BODY:edge_logs", NAIVE_EDGE_LOGS),
    ], ["test_triangle_terms_near_edges_and_corners", "test_hard_points"]),
    ("stretch factor sqrt(area ratio)", "green", [
        ("REPLACE_BODY:stretch_factors", AREA_RATIO_STRETCH),
    ], ["test_stretch_anisotropic", "test_stretch_matches_singular_values"]),
    ("normals taken inward in the deformation", "green", [
        ("    N_deformed, _ = face_normals(V_deformed, F)\n", "    N_deformed, _ = face_normals(V_deformed, F[:, ::-1])\n"),
    ], ["test_deform_formula", "test_deform_rest_and_similarity"]),
    ("stretch factors left out of the deformation", "green", [
        ("    s = stretch_factors(V, F, V_deformed)\n", "    s = np.ones(len(F))\n"),
    ], ["test_deform_formula", "test_deform_rest_and_similarity"]),
    ("inward cage accepted", "green", [
        ("    V, F = as_cage(V, F, require_outward=True)\n    touching",
         "    V, F = as_cage(V, F, require_outward=False)\n    touching"),
    ], ["test_units_and_orientation"]),
]
