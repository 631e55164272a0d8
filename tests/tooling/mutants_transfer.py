"""Wrong implementations of chapter 6 (deformation transfer, automatic cages) the autograder
must catch: each cage check skipped or run at the wrong time, the rotations mishandled, the
handle misplaced, the marks mispaired. Same format as tests/tooling/mutants.py: (name,
module, edits, tests it must fail)."""

VALID_CHECK = '''    try:
        V_cage, F_cage = as_cage(V_cage, F_cage, require_outward=False)
    except CageError as exc:
        return [f"valid: {exc}"]
'''
VALID_SKIPPED = '''    V_cage, F_cage = np.asarray(V_cage, dtype=np.float64), np.asarray(F_cage, dtype=np.int64)
'''

MUTANTS = [
    # --- 6.1: each check skipped ---
    ("validity check skipped (open cages accepted)", "transfer", [(VALID_CHECK, VALID_SKIPPED)],
     ["test_open_inward_and_split_cages"]),
    ("outward check skipped", "transfer", [
        ("    if signed_volume(V_cage, F_cage) <= 0:\n", "    if False:\n"),
    ], ["test_open_inward_and_split_cages"]),
    ("one-component check skipped", "transfer", [
        ("    if len(largest_component(V_cage, F_cage)[1]) != len(F_cage):\n", "    if False:\n"),
    ], ["test_open_inward_and_split_cages"]),
    ("self-intersection check skipped", "transfer", [
        ("    if pairs := self_intersections(V_cage, F_cage):\n", "    if False:\n"),
    ], ["test_folded_cage_outside_vertex_and_crossing"]),
    ("inside check skipped (vertices left outside)", "transfer", [
        ("    if (bad := np.abs(w - 1) > tol).any():\n", "    if False:\n"),
    ], ["test_folded_cage_outside_vertex_and_crossing"]),
    ("crossing check skipped", "transfer", [
        ("    if pairs := mesh_intersections(V, F, V_cage, F_cage):\n", "    if False:\n"),
    ], ["test_folded_cage_outside_vertex_and_crossing"]),
    ("inside check on signed winding numbers (inward cages also fail 'inside')", "transfer", [
        ("    w = np.abs(winding_number(V, V_cage, F_cage))\n", "    w = winding_number(V, V_cage, F_cage)\n"),
    ], ["test_open_inward_and_split_cages"]),
    # --- 6.2 ---
    ("cage checks run before decimation", "transfer", [
        ("        problems = cage_problems(U, G, V, F)\n", "        problems = cage_problems(SV, SF, V, F)\n"),
    ], ["test_automatic_cage_passes_every_check"]),
    ("offsets tried from the largest down", "transfer", [
        ("    for offset in offsets:\n", "    for offset in sorted(offsets, reverse=True):\n"),
    ], ["test_offset_grows_only_as_far_as_needed"]),
    # --- 6.3 ---
    ("fit without the smoothness term's regularisation (weight 0)", "transfer", [
        ('weights={**weights, "rigidity": 0.0})\n', 'weights={**weights, "rigidity": 0.0, "smoothness": 0.0})\n'),
    ], ["test_fit_solves_the_least_squares_problem"]),
    ("fit with the rigidity term on (rigid fit of a stretch)", "transfer", [
        ('weights={**weights, "rigidity": 0.0})\n', 'weights={**weights, "rigidity": 1.0})\n'),
    ], ["test_affine_poses_are_fitted_exactly"]),
    # --- 6.4 ---
    ("source Jacobians used unprojected", "transfer", [
        ("    return closest_rotation(jacobians(state, np.vstack([A, B])))\n",
         "    return jacobians(state, np.vstack([A, B]))\n"),
    ], ["test_stretches_give_their_rotations"]),
    ("Jacobians transposed before projecting", "transfer", [
        ("    return closest_rotation(jacobians(state, np.vstack([A, B])))\n",
         "    return closest_rotation(np.swapaxes(jacobians(state, np.vstack([A, B])), 1, 2))\n"),
    ], ["test_rotations_of_rigid_motions_and_of_a_bend"]),
    # --- 6.5 ---
    ("correspondences swapped left/right (marks paired in reverse order)", "transfer", [
        ("    rhs = np.vstack([target_marks, np.zeros((4, 3))])\n",
         "    rhs = np.vstack([target_marks[::-1], np.zeros((4, 3))])\n"),
    ], ["test_exact_at_the_marks", "test_the_ant_keeps_left_and_right"]),
    ("no affine part (radial basis alone)", "transfer", [
        ("    system[:k, k:] = P\n    system[k:, :k] = P.T\n",
         "    system[:k, k:] = 0.0\n    system[k:, :k] = 0.0\n    system[k:, k:] = np.eye(4)\n"),
    ], ["test_affine_maps_are_reproduced"]),
    # --- 6.6 ---
    ("rotations transposed on transfer", "transfer", [
        ("    A_target, B_target, _ = solve(target[\"vhm\"], handle, iterations=1, rotations=R)\n",
         "    A_target, B_target, _ = solve(target[\"vhm\"], handle, iterations=1, rotations=np.swapaxes(R, 1, 2))\n"),
    ], ["test_rigid_motions_transfer_to_the_same_rigid_motion"]),
    ("positional constraint dropped (the handle stays at rest: the target floats)", "transfer", [
        ("    handle = anchor_image + (R[0] @ (target[\"anchor\"] - source[\"anchor\"]))[None]\n",
         "    handle = target[\"anchor\"][None]\n"),
    ], ["test_rigid_motions_transfer_to_the_same_rigid_motion"]),
    ("handle moved by the anchor's translation only (no R_0)", "transfer", [
        ("    handle = anchor_image + (R[0] @ (target[\"anchor\"] - source[\"anchor\"]))[None]\n",
         "    handle = anchor_image + (target[\"anchor\"] - source[\"anchor\"])[None]\n"),
    ], ["test_rigid_motions_transfer_to_the_same_rigid_motion"]),
    ("rotations not passed to the target (identity rigidity targets)", "transfer", [
        ("    A_target, B_target, _ = solve(target[\"vhm\"], handle, iterations=1, rotations=R)\n",
         "    A_target, B_target, _ = solve(target[\"vhm\"], handle, iterations=1)\n"),
    ], ["test_rigid_motions_transfer_to_the_same_rigid_motion", "test_target_takes_the_transferred_rotations"]),
]
