# Generated from solutions/ by `cagelab sync`: do not edit by hand.
# Fill in the stubs (search for NotImplementedError), then run `cagelab check`.
"""Chapter 6: spatial deformation transfer, with automatic cages.

Ben-Chen, Weber and Gotsman (2009) carry a deformation from a source shape to a target
shape of another size, topology or meshing, through space rather than through the meshes:

1. fit a harmonic map ``f = phi @ A + psi @ B`` of chapter 5's space (the Green basis of
   the *source's* cage) to the deformed source: a linear least-squares problem;
2. read its Jacobians at points near the source's medial axis and project them to the
   closest rotations;
3. carry those rotations to corresponding points inside the *target* (from the shapes'
   skeletons, or from a few marked points);
4. solve chapter 5's variational harmonic map on the *target's* cage with those rotations
   as rigidity targets and a single positional constraint: one global step, linear.

The target's mesh never enters the computation, only its cage and the corresponding
points: a surface, a tetrahedral volume and a point set inside the same cage get the same
map, evaluated at different points. What the method needs is a cage around each shape,
so the chapter starts with the "cheap algorithm" that makes one (MATH.md section 7):
offset surface, largest component, decimation to a face budget, checks, and a larger
offset when a check fails.

Chapters 4 and 5 are imported from ``green.py`` and ``vhm.py`` beside this file (your own).

Conventions: ``(V_cage, F_cage)`` a closed outward cage; ``(V, F)`` a shape's triangle
mesh; ``X = [A; B]`` ((m + t), 3) the coefficients of a map in the cage's Green basis;
points as (n, 3) arrays.

Library calls you may not use in these exercises: ``cagelab.geometry.autocage``'s
``automatic_cage`` and ``cage_problems`` (they call this chapter), ``scipy.interpolate``'s
radial basis functions (``RBFInterpolator``, ``Rbf``), ready-made ARAP or polar
decompositions (``igl.arap_*``, ``igl.polar_svd``, ``scipy.linalg.polar``), and
``cagelab.fast`` (the course's compiled paths).
"""
from __future__ import annotations

import numpy as np

from cagelab.geometry.autocage import DEFAULT_OFFSETS, decimate, largest_component, offset_surface
from cagelab.geometry.inside import mesh_intersections, self_intersections, winding_number
from cagelab.geometry.validate import CageError, as_cage, as_points, cage_scale, signed_volume

from green import green_coordinates
from vhm import closest_rotation, jacobians, precompute, solve

#: The checks of :func:`cage_problems`, in the order they run; each problem it reports
#: starts with the name of its check and a colon (``"inside: 3 shape vertices ..."``).
CHECKS = ("valid", "outward", "one component", "self-intersection", "inside", "crossing")

#: How many of the source's rest vertices the fit uses at most (evenly spaced indices).
FIT_SAMPLES = 2000


def _shape(V, F, name="the shape"):
    """Check a shape's triangle mesh: V (n, 3) float64, F (s, 3) int64 indexing V."""
    V = as_points(V, name=f"V ({name}'s vertices)")
    F = np.asarray(F)
    if F.ndim != 2 or F.shape[1] != 3 or not np.issubdtype(F.dtype, np.integer):
        raise CageError(f"F ({name}'s triangles) must be an integer array of shape (s, 3), got "
                        f"{F.dtype} {F.shape}.")
    if len(F) == 0 or F.min() < 0 or F.max() >= len(V):
        raise CageError(f"F ({name}'s triangles) must index its {len(V)} vertices.")
    return V, np.ascontiguousarray(F, dtype=np.int64)


# Exercise 6.1 (3 points): what makes a cage a cage
def cage_problems(V_cage, F_cage, V, F, tol=1e-6):
    """Everything that keeps ``(V_cage, F_cage)`` from being a cage of the shape ``(V, F)``.

    The checks, in the order of ``CHECKS``, each reported as ``"name: what is wrong"``:

    * ``valid``: closed, manifold, consistently oriented, no degenerate triangle or unused
      vertex (:func:`cagelab.geometry.validate.as_cage` with ``require_outward=False``);
      when this fails the others are meaningless: return this one problem alone;
    * ``outward``: the faces point outward (positive enclosed volume);
    * ``one component``: the cage is in one connected piece;
    * ``self-intersection``: no two cage triangles meet other than along what they share;
    * ``inside``: every shape vertex is inside, ``| |winding number| - 1 | <= tol`` (the
      absolute value: an inward cage is the ``outward`` check's business, not this one's);
    * ``crossing``: no shape triangle meets a cage triangle (vertices inside are not
      enough: an edge of the shape can still leave a non-convex cage).

    Parameters
    ----------
    V_cage : (m, 3) array_like, F_cage : (t, 3) array_like of int
        Candidate cage.
    V : (n, 3) array_like, F : (s, 3) array_like of int
        The shape.
    tol : float
        Allowed deviation of the winding numbers' size from 1.

    Returns
    -------
    problems : list of str
        Empty when the cage is good; otherwise one entry per failed check.

    Hint: :func:`cagelab.geometry.autocage.largest_component`,
    :func:`cagelab.geometry.inside.self_intersections`, ``winding_number`` and
    ``mesh_intersections`` do the geometry.
    """
    V, F = _shape(V, F)
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 6.1 (cage_problems): what makes a cage a cage")


# Exercise 6.2 (3 points): the cheap algorithm
def automatic_cage(V, F, target_faces=200, offsets=DEFAULT_OFFSETS, grid=60, verbose=False):
    """A coarse cage around the shape ``(V, F)``: offset, decimate, check, grow the offset.

    For each offset in turn (a fraction of the shape's bounding-box diagonal): the offset
    surface at that distance (``offset_surface(V, F, offset * diagonal, grid)``), its
    largest component, decimated to ``target_faces`` triangles (``decimate``), its largest
    component again (decimation can pinch off pieces), then :func:`cage_problems` on the
    decimated cage. Decimation pulls the surface towards the shape, so the checks must run
    after it. The first cage without problems wins.

    Parameters
    ----------
    V : (n, 3) array_like, F : (s, 3) array_like of int
        The shape (closed parts, outward, as for a winding number).
    target_faces : int >= 4
        Triangle budget of the cage.
    offsets : sequence of float > 0
        Offsets to try, in increasing order, as fractions of the bounding-box diagonal.
    grid : int
        Grid cells along the longest side for the signed distance.
    verbose : bool
        Print each attempt and what failed.

    Returns
    -------
    V_cage : (m, 3) float64, F_cage : (t, 3) int64
        A cage without problems, at most ``target_faces`` triangles.
    offset : float
        The offset (fraction of the diagonal) that worked.

    Raises
    ------
    CageError
        When no offset gives a cage: "no offset gave a valid cage", then one line per
        offset, ``"offset 0.05: inside: ...; crossing: ..."``.

    Hint: ``offset_surface``, ``decimate`` and ``largest_component`` come from
    :mod:`cagelab.geometry.autocage`.
    """
    V, F = _shape(V, F)
    offsets = [float(o) for o in np.atleast_1d(offsets)]
    if not offsets or not all(np.isfinite(o) and o > 0 for o in offsets):
        raise CageError(f"offsets must be positive fractions of the diagonal, got {offsets}.")
    if int(target_faces) != target_faces or target_faces < 4:
        raise CageError(f"target_faces must be an integer >= 4, got {target_faces!r}.")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 6.2 (automatic_cage): the cheap algorithm")


def _fit_samples(n, samples):
    """Evenly spaced indices (k,) of at most ``samples`` of n vertices (deterministic)."""
    return np.unique(np.linspace(0, n - 1, min(n, int(samples))).round().astype(np.int64))


# Exercise 6.3 (4 points): fitting a harmonic map to the deformed source
def prepare_source(V_cage, F_cage, V_rest, rigid_points, samples=FIT_SAMPLES, weights=None):
    """Everything the fit of any pose of the source needs, computed once.

    The fit is chapter 5's variational harmonic map with the rest vertices as handles: at
    most ``samples`` of them, evenly spaced indices ``np.linspace(0, n - 1, k).round()``
    (``k = min(n, samples)``, duplicates removed). The source's ``rigid_points`` enter as
    rigidity points of weight 0: they do not change the fit, but their basis gradients are
    computed once, for :func:`source_rotations`. So the state is exactly
    ``vhm.precompute(V_cage, F_cage, V_rest[index], rigid_points,
    weights={**weights, "rigidity": 0.0})``: the positional term is the least-squares fit,
    and chapter 5's smoothness term and pull towards the rest map's affine images
    regularise it (rigid motions and affine maps of the source are fitted exactly).

    Parameters
    ----------
    V_cage : (m, 3), F_cage : (t, 3)
        The source's cage.
    V_rest : (n, 3) array_like
        The source's rest vertices (or any points of the shape), inside the cage.
    rigid_points : (r, 3) array_like
        Points near the source's medial axis (r >= 1), inside the cage. The first one is the
        anchor of :func:`transfer`: choose a deep one (``vhm.medial_points`` puts the
        deepest first).
    samples : int >= 4
        How many rest vertices the fit uses at most.
    weights : dict, optional
        ``{"position": ..., "smoothness": ...}``, chapter 5's defaults where missing. A
        smaller smoothness weight lets the fit follow the pose more closely (its rotations
        at the joints less smoothed); the rigidity weight is always 0 here.

    Returns
    -------
    source : dict
        ``"vhm"``: the chapter 5 state above; ``"index"`` (k,) the fitted vertices;
        ``"n"`` the number of rest vertices; ``"anchor"`` (3,) ``rigid_points[0]`` and
        ``"anchor_values"`` (1, m + t) the basis ``[phi, psi]`` there.
    """
    V_rest = as_points(V_rest, name="V_rest")
    rigid_points = as_points(rigid_points, name="rigid_points")
    if len(rigid_points) < 1:
        raise CageError("the source needs at least one rigid point (the first is the anchor).")
    if int(samples) != samples or samples < 4:
        raise CageError(f"samples must be an integer >= 4, got {samples!r}.")
    weights = dict(weights or {})
    if "rigidity" in weights:
        raise CageError("the fit has no rigidity term (its weight is 0): give only 'position' "
                        "and 'smoothness' weights.")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 6.3 (prepare_source): fitting a harmonic map to the deformed source")


def fit_source(source, V_posed):
    """The harmonic map of the source's cage that best fits one pose of the source.

    One global step of chapter 5 (``vhm.solve(source["vhm"], V_posed[index],
    iterations=1)``): only the right-hand side depends on the pose, so this is cheap.

    Parameters
    ----------
    source : dict from :func:`prepare_source`
    V_posed : (n, 3) array_like
        The deformed source: the rest mesh's vertices moved, same connectivity (same n).

    Returns
    -------
    A : (m, 3) float64
    B : (t, 3) float64
        The map ``f = phi @ A + psi @ B``.
    error : float
        Its fitting error: ``max_i |f(v_i) - V_posed[i]|`` over the fitted vertices (in
        the shape's units).

    Raises
    ------
    CageError
        When ``V_posed`` does not have the rest mesh's shape ("different connectivity").
    """
    V_posed = as_points(V_posed, name="V_posed")
    if len(V_posed) != source["n"]:
        raise CageError(f"V_posed has {len(V_posed)} vertices, the rest source {source['n']}: a "
                        "deformed source must keep the rest mesh's connectivity (different "
                        "connectivity cannot be fitted vertex by vertex).")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 6.3 (fit_source, part of it): fitting a harmonic map to the deformed source")


# Exercise 6.4 (2 points): the source's rotations on its medial axis
def source_rotations(source, A, B):
    """The rotations of the fitted map at the source's rigid points.

    The Jacobian ``J_j = X^T G_j`` of the map ``X = [A; B]`` at rigid point j (chapter 5's
    ``vhm.jacobians`` with the source state's gradients), projected to the closest rotation
    (``vhm.closest_rotation``): a posed shape is only near-rigid, and what is carried to the
    target is the rotation, not the stretch.

    Parameters
    ----------
    source : dict from :func:`prepare_source`
    A : (m, 3), B : (t, 3)
        A map of the source's cage (from :func:`fit_source`).

    Returns
    -------
    R : (r, 3, 3) float64
        Rotations (``R^T R = I``, ``det R = 1``), one per rigid point, in their order.
    """
    state = source["vhm"]
    A, B = np.asarray(A, dtype=np.float64), np.asarray(B, dtype=np.float64)
    if A.shape != (len(state["V"]), 3) or B.shape != (len(state["F"]), 3):
        raise CageError(f"A and B must have shapes ({len(state['V'])}, 3) and ({len(state['F'])}, 3) "
                        f"(the source cage's vertices and faces), got {A.shape} and {B.shape}.")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 6.4 (source_rotations): the source's rotations on its medial axis")


def _marks(source_marks, target_marks):
    source_marks = as_points(source_marks, name="source_marks")
    target_marks = as_points(target_marks, name="target_marks")
    if source_marks.shape != target_marks.shape:
        raise CageError(f"source_marks {source_marks.shape} and target_marks {target_marks.shape} "
                        "must pair up one to one.")
    if len(source_marks) < 4:
        raise CageError(f"a correspondence needs at least 4 marked pairs, got {len(source_marks)}.")
    spread = np.linalg.svd(source_marks - source_marks.mean(0), compute_uv=False)
    if spread[-1] <= 1e-9 * max(spread[0], 1e-300):
        raise CageError("the source marks lie in a plane (or on a line): they cannot fix a map "
                        "of space; mark at least 4 points not in one plane.")
    if len(np.unique(source_marks, axis=0)) != len(source_marks):
        raise CageError("two source marks coincide: each mark must be a different point.")
    return source_marks, target_marks


# Exercise 6.5 (3 points): corresponding points from a few marks
def correspondence(source_marks, target_marks, points):
    """Carry points of the source to the target through a few marked corresponding points.

    For shapes without a skeleton (the ant): the map of space ``g(p) = sum_k w_k |p - s_k|
    + C^T [p; 1]`` through the marks (the biharmonic radial basis in 3-D, ``|r|``, plus an
    affine part), exact at the marks, ``g(s_k) = t_k``, with ``sum_k w_k = 0`` and
    ``sum_k w_k s_k^T = 0`` (the radial part carries nothing affine). Solve the
    ((k + 4), (k + 4)) system

        [[Phi, P], [P^T, 0]] [W; C] = [T; 0],  Phi_kl = |s_k - s_l|,  P = [S, 1],

    for all three columns at once. An affine map of the marks is then reproduced exactly
    (W = 0), and the marks' order is the correspondence: mark k of the source goes to mark
    k of the target.

    Parameters
    ----------
    source_marks : (k, 3) array_like
        Marked points of the source (k >= 4, not in a plane).
    target_marks : (k, 3) array_like
        The corresponding points of the target, in the same order.
    points : (n, 3) array_like
        Points of the source to carry (e.g. its rigid points).

    Returns
    -------
    carried : (n, 3) float64
        ``g(points)``. Whether they fall inside the target's cage is checked where they
        are used (:func:`prepare_target`).
    """
    source_marks, target_marks = _marks(source_marks, target_marks)
    points = as_points(points, name="points")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 6.5 (correspondence): corresponding points from a few marks")


# Exercise 6.6 (5 points): the transfer
def prepare_target(V_cage, F_cage, target_points, weights=None):
    """The target's variational harmonic map, assembled and factorised once.

    ``vhm.precompute(V_cage, F_cage, target_points[:1], target_points, None, weights)``:
    one positional constraint, at ``target_points[0]`` (the anchor, which corresponds to
    the source's), and the rigidity points are the points corresponding to the source's
    rigid points, in the same order. The smoothness points are chapter 5's default.

    Parameters
    ----------
    V_cage : (m, 3), F_cage : (t, 3)
        The target's cage.
    target_points : (r, 3) array_like
        The points corresponding to the source's rigid points, inside the target's cage.
    weights : dict, optional
        Chapter 5's weights.

    Returns
    -------
    target : dict
        ``"vhm"``: the chapter 5 state; ``"anchor"`` (3,) ``target_points[0]``.

    Raises
    ------
    CageError
        When a corresponding point falls outside the target's cage (it has no map there).
    """
    V_cage, F_cage = as_cage(V_cage, F_cage)
    target_points = as_points(target_points, name="target_points")
    if len(target_points) < 1:
        raise CageError("the target needs at least one corresponding point.")
    w = np.abs(winding_number(target_points, V_cage, F_cage))
    if (outside := w < 0.5).any():
        j = int(np.flatnonzero(outside)[0])
        raise CageError(f"correspondence: {outside.sum()} of {len(target_points)} target point(s) "
                        f"fall outside the target's cage, first point {j} {target_points[j].tolist()}: "
                        "check the correspondence (or the marks) and the target's cage.")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 6.6 (prepare_target): the transfer")


def transfer(source, target, A, B):
    """Carry the source's fitted map ``(A, B)`` to the target: one global step of chapter 5.

    The rotations ``R`` of :func:`source_rotations` become the target's rigidity targets,
    rigid point j of the source giving rotation j of the target. The single handle, the
    target's anchor ``a_t``, goes to

        ``f(a_s) + R_0 (a_t - a_s)``,

    ``a_s`` the source's anchor, ``f(a_s) = anchor_values @ [A; B]`` where the source's
    map takes it, ``R_0`` the rotation there. With this choice a rigid motion
    ``p -> Q p + c`` of the source (``f(a_s) = Q a_s + c``, every ``R_j = Q``) sends the
    handle to ``Q a_t + c``: the target undergoes exactly the same rigid motion, wherever
    it stands, and the identity stays the identity. Then
    ``vhm.solve(target["vhm"], [handle], iterations=1, rotations=R)``: linear, with the
    factorisation of :func:`prepare_target`.

    Parameters
    ----------
    source : dict from :func:`prepare_source`
    target : dict from :func:`prepare_target`
    A : (m, 3), B : (t, 3)
        The source's map (from :func:`fit_source`).

    Returns
    -------
    A_target : (m', 3) float64
    B_target : (t', 3) float64
        The target's map in its own cage's basis: move any point set inside the target's
        cage with chapter 4's coordinates, ``phi @ A_target + psi @ B_target``.
    """
    r_source, r_target = len(source["vhm"]["rigid_points"]), len(target["vhm"]["rigid_points"])
    if r_source != r_target:
        raise CageError(f"the source has {r_source} rigid points and the target {r_target} "
                        "corresponding points: they must pair up one to one.")
    # YOUR CODE HERE
    raise NotImplementedError("Exercise 6.6 (transfer, part of it): the transfer")


def transfer_pose(source, target, V_posed):
    """Fit one pose of the source and carry it to the target (6.3, then :func:`transfer`).

    Returns ``A_target`` (m', 3), ``B_target`` (t', 3) and the fit's error (float).
    """
    A, B, error = fit_source(source, V_posed)
    A_target, B_target = transfer(source, target, A, B)
    return A_target, B_target, error
