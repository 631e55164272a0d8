"""Wrong implementations the autograder must catch: typical student mistakes and the bugs
of the lecture's listing, each written as edits of the reference.

A mutant is (name, module, edits, tests it must fail). An edit is (old, new): ``old``
must occur exactly once in the reference, so that a mutant cannot silently stop applying
when the reference changes; ``("REPLACE_BODY:function", body)`` replaces a function's whole
solution block. Chapter 1's mutants are here; each later chapter keeps its own list in
``mutants_<module>.py`` (a ``MUTANTS`` list of the same form), collected by
:func:`all_mutants`.
"""
import importlib
from pathlib import Path

from cagelab.grading.exercises import CHAPTER_MODULES

TEXTBOOK_TRIANGLE_WEIGHTS = '''    h = 0.5 * theta.sum(axis=-1, keepdims=True)
    sin_t = np.sin(theta)
    det = spherical_determinant(U)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = 2.0 * np.sin(h) * np.sin(h - theta) / (sin_t[..., NEXT] * sin_t[..., PREV]) - 1.0
        s = np.sign(det)[..., None] * np.sqrt(np.maximum(0.0, 1.0 - c * c))
        w = (theta - c[..., NEXT] * theta[..., PREV] - c[..., PREV] * theta[..., NEXT]) / (
            d * sin_t[..., NEXT] * s[..., PREV])
    flat = (np.abs(s) <= 1e-8).any(axis=-1) | (np.abs(det) <= IN_PLANE_EPS)
    return np.where(flat[..., None], 0.0, w)
'''

MVC_MUTANTS = [
    ("determinant sign dropped", "mvc", [
        ("        s = det / q ", "        s = np.abs(det) / q "),
        ("w = numerator * sin_t / (d * det)", "w = numerator * sin_t / (d * np.abs(det))"),
    ], ["test_triangle_weights_sign", "test_linear_reproduction_outside"]),
    ("on-face branch with chord lengths (the listing's bug)", "mvc", [
        ("    w = np.sin(theta) * d[..., PREV] * d[..., NEXT]",
         "    chord = 2.0 * np.sin(theta / 2)\n    w = np.sin(theta) * chord[..., PREV] * chord[..., NEXT]"),
    ], ["test_on_triangle_barycentric", "test_interpolation_on_the_cage"]),
    ("triangles in the point's plane not skipped", "mvc", [
        ("    det = np.where(flat, 1.0, det)[..., None]", "    det = det[..., None]"),
        ("    return np.where(flat[..., None], 0.0, w)\n", "    return w\n"),
    ], ["test_triangle_weights_zero_in_plane", "test_hard_points"]),
    ("weights not normalised", "mvc", [
        ("    W /= W.sum(axis=1, keepdims=True)\n", "    pass  # (normalisation forgotten)\n"),
    ], ["test_partition_of_unity", "test_linear_reproduction_inside"]),
    ("negative weights clamped to zero", "mvc", [
        ("    W /= W.sum(axis=1, keepdims=True)\n",
         "    W = np.maximum(W, 0.0)\n    W /= W.sum(axis=1, keepdims=True)\n"),
    ], ["test_negative_inside_nonconvex_not_clamped", "test_linear_reproduction_inside"]),
    ("no special case at cage vertices", "mvc", [
        ("    rows = np.flatnonzero(near.any(axis=(1, 2)))", "    rows = np.flatnonzero(near.any(axis=(1, 2)) & False)"),
    ], ["test_interpolation_on_the_cage"]),
    ("theta taken as the chord length", "mvc", [
        ("    return 2.0 * np.arctan2(chord, cochord)", "    return chord"),
    ], ["test_angles_match_arccos", "test_linear_reproduction_inside"]),
    ("single precision arithmetic", "mvc", [
        ("    V, F = as_cage(V, F, require_outward=False)\n",
         "    V, F = as_cage(V, F, require_outward=False)\n    P, V = P.astype(np.float32), V.astype(np.float32)\n"),
    ], ["test_linear_reproduction_inside"]),
    ("theta = 2 asin(l / 2) (the listing's angle, inaccurate near pi)", "mvc", [
        ("    return 2.0 * np.arctan2(chord, cochord)", "    return 2.0 * np.arcsin(np.minimum(chord / 2.0, 1.0))"),
    ], ["test_angles_accurate_near_pi"]),
    ("textbook Ju et al. weights (unstable near face planes)", "mvc", [
        ("REPLACE_BODY:triangle_weights", TEXTBOOK_TRIANGLE_WEIGHTS),
    ], ["test_accurate_near_face_planes"]),
    ("closed form only, no quadrature far away", "mvc", [
        ("    w[far] = far_triangle_weights(E[far])\n", ""),
    ], ["test_far_field"]),
    ("quadrature only where the closed form's weights cancel (the earlier reference)", "mvc", [
        ("    w[far] = far_triangle_weights(E[far])\n",
         "    far &= (np.abs(w).sum(axis=(1, 2)) > 2.0 * np.abs(w.sum(axis=(1, 2))))[:, None]\n"
         "    w[far] = far_triangle_weights(E[far])\n"),
    ], ["test_far_field"]),
    ("all-zero weights (a stub that returns the right shape)", "mvc", [
        ("REPLACE_BODY:mean_value_coordinates", "    return np.zeros((len(P), len(V)))\n"),
    ], ["test_partition_of_unity", "test_similarity_invariance_and_orientation"]),
]


def apply_edits(source, edits):
    """Return ``source`` with the edits applied; raise if an edit no longer applies."""
    for old, new in edits:
        if old.startswith("REPLACE_BODY:"):
            source = replace_solution_body(source, old.split(":", 1)[1], new)
            continue
        count = source.count(old)
        if count != 1:
            raise ValueError(f"mutant edit applies {count} times instead of once: {old!r}")
        source = source.replace(old, new)
    return source


def replace_solution_body(source, function, body):
    """Replace the solution block of ``function`` by ``body``."""
    start = source.index(f"def {function}(")
    begin = source.index("### BEGIN SOLUTION\n", start) + len("### BEGIN SOLUTION\n")
    end = source.index("    ### END SOLUTION", begin)
    return source[:begin] + body + source[end:]


def all_mutants():
    """Chapter 1's mutants, then those of every ``mutants_<module>.py`` beside this file."""
    mutants = list(MVC_MUTANTS)
    for module in CHAPTER_MODULES:
        if (Path(__file__).parent / f"mutants_{module}.py").exists():
            mutants += importlib.import_module(f"{__package__}.mutants_{module}").MUTANTS
    return mutants


MUTANTS = all_mutants()
