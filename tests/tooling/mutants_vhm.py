"""Wrong implementations of chapter 5 (variational harmonic maps) the autograder must catch:
typical mistakes with the derivatives, the rotations, the energy's weights and the
alternation. Same format as tests/tooling/mutants.py: (name, module, edits, tests it must fail)."""

SIX_ENTRY_PACK = '''    H = 0.5 * (H + np.swapaxes(H, -1, -2))
    return np.stack([H[..., i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))], axis=-1)
'''

MUTANTS = [
    ("six-entry Hessian (zz kept)", "vhm", [
        ('''    H = 0.5 * (H + np.swapaxes(H, -1, -2))
    return np.stack([H[..., i, j] for i, j in PACKED], axis=-1)
''', SIX_ENTRY_PACK),
    ], ["test_hessians_exact", "test_hessian_identities"]),
    ("trace-carrying pack (zz stored instead of yz)", "vhm", [
        ("PACKED = ((0, 0), (1, 1), (0, 1), (0, 2), (1, 2))", "PACKED = ((0, 0), (1, 1), (0, 1), (0, 2), (2, 2))"),
    ], ["test_hessians_exact", "test_hessians_match_central_differences"]),
    ("Hessian of phi with the opposite sign", "vhm", [
        ("    hess_phi = -_cross_matrix(D) @ DQ[..., None, :, :]", "    hess_phi = _cross_matrix(D) @ DQ[..., None, :, :]"),
    ], ["test_hessians_exact", "test_hessian_identities"]),
    ("grad psi with its sign flipped", "vhm", [
        ("    return grad_phi, -Q\n", "    return grad_phi, Q\n"),
    ], ["test_triangle_gradient_of_psi", "test_gradient_identities"]),
    ("grad phi without the factor 1/2 of 1/(2A)", "vhm", [
        ("    grad_phi = np.cross(Q[..., None, :], D) / twice_area[..., None, None]\n",
         "    grad_phi = 2.0 * np.cross(Q[..., None, :], D) / twice_area[..., None, None]\n"),
    ], ["test_gradients_exact", "test_gradient_identities"]),
    ("solid-angle gradient with the opposite sign", "vhm", [
        ("    return -np.einsum(\"...k,...kx->...x\", factor, J)\n", "    return np.einsum(\"...k,...kx->...x\", factor, J)\n"),
    ], ["test_solid_angle_gradient", "test_hessians_exact"]),
    ("q from R^2 - d^2 (cancels near an edge)", "vhm", [
        ("    return length * (R + length) / np.expm1(L)\n", "    return 0.5 * (R * R - length * length)\n"),
    ], ["test_solid_angle_gradient"]),
    ("reflections accepted (U W^T without the det fix)", "vhm", [
        ("    U[..., :, 2] *= np.where(sign == 0, 1.0, sign)[..., None]\n", ""),
    ], ["test_rotations_are_rotations"]),
    ("det fix on the largest singular value's column", "vhm", [
        ("    U[..., :, 2] *= np.where(sign == 0, 1.0, sign)[..., None]\n",
         "    U[..., :, 0] *= np.where(sign == 0, 1.0, sign)[..., None]\n"),
    ], ["test_nearest"]),
    ("rigidity term summed over its points instead of averaged", "vhm", [
        ('    w_rigidity = w["rigidity"] / max(len(rigid_points), 1)\n', '    w_rigidity = w["rigidity"]\n'),
    ], ["test_normal_matrix"]),
    ("smoothness term dropped", "vhm", [
        ("        + w_smoothness * np.einsum(\"kue,fe,fg,kvg->uv\", hessians, W, W, hessians, optimize=True)\n", "\n"),
    ], ["test_normal_matrix"]),
    ("smoothness as the sum of squares of the 5 packed entries", "vhm", [
        ("    W = _frobenius_rows()\n    K = ", "    W = np.eye(5)\n    K = "),
    ], ["test_normal_matrix"]),
    ("regularisation towards zero instead of the rest map", "vhm", [
        ("    pull = _pull_matrix(V, F, np.diag(K).copy())\n", "    pull = np.diag(np.diag(K))\n"),
        ('    rest = position + state["rest_smoothness"]\n',
         '    rest = position + state["rest_smoothness"] - state["mu"] * state["pull"] @ X0\n'),
    ], ["test_underdetermined_system_keeps_the_identity", "test_identity"]),
    ("rotations transposed in the right-hand side", "vhm", [
        ('        rigidity = np.einsum("jua,jba->ub", state["gradients"], R - state["rest_jacobians"])\n',
         '        rigidity = np.einsum("jua,jab->ub", state["gradients"], R - state["rest_jacobians"])\n'),
    ], ["test_rigid_motions_and_similarities", "test_global_step_is_optimal"]),
    ("Jacobian transposed before projecting", "vhm", [
        ("            R = project(jacobians(state, X))\n", "            R = project(np.swapaxes(jacobians(state, X), 1, 2))\n"),
    ], ["test_energy_decreases_and_converges"]),
    ("rotations never updated after the first solve", "vhm", [
        ("            R = project(jacobians(state, X))\n", "            pass\n"),
    ], ["test_energy_decreases_and_converges"]),
    ("closest rotation even with as_similar", "vhm", [
        ("    project = closest_similarity if as_similar else closest_rotation\n", "    project = closest_rotation\n"),
    ], ["test_rigid_motions_and_similarities"]),
]
