"""Spatial deformation transfer (chapter 6), per pair of shapes, and the interactive figure.

    python benchmarks/bench_transfer.py [--quick]

Per pair (source -> target), with the reference (``solutions/transfer.py``, plain numpy): the
bar bent onto itself, onto a longer bar and onto the ant; the dog's gallop onto every
creature of ``cagelab.geometry.creatures`` (itself, the dachshund, the giraffe, the ring dog
of genus 1, the merged dog), corresponding points two per bone from the shared skeleton:

* the automatic cage of the source's and the target's mesh (``transfer.automatic_cage``,
  200 faces, 60-cell grid), time, faces and offset (the transfer itself uses the shipped or
  constructed cages, so that every row is reproducible);
* precomputation: ``prepare_source`` (the fit's system, the basis at the fitted vertices
  and the rigid points) and ``prepare_target`` (the target's one-handle VHM);
* per pose: the fit (``fit_source``), the transfer (``source_rotations`` plus the handle),
  the solve (one global step of ``vhm.solve``) and the target's deformation
  (``phi @ A + psi @ B`` on its vertices); the fit's error and the distance from the
  transferred target to the target's own pose (the same bend, or the creature skinned with
  the same joint rotations; largest and mean), both in units of the size.

Then the interactive figure, twice: the bar's bends carried to a 30,000-vertex target (the
long bar's surface, refined), and the dog's four poses carried to the dachshund meshed at
30,000 vertices, after precomputation. The target's Green coordinates are computed
once with the course's compiled path (``cagelab.fast.green``); per pose the fit, the
rotations, the solve and the deformation run in plain numpy, the deformation either as the
(n, m + t) product with ``[A; B]`` ("full") or through the map's affine space (the target's
map is ``X = base + basis @ y`` with y (1 + 3 r, 3), so the vertices move by
``(C @ basis) @ y``, C = [phi, psi] precomputed: "reduced", the same map). The goal is under
50 ms per pose.

Times are wall-clock, the best of several repeats; the machine may be shared (the load
average is printed before and after). ``--quick`` builds a smaller target (a smoke test of
the script, not a measurement).
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import platform
import shlex
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "solutions"))

import green                                                        # noqa: E402  (the reference)
import transfer                                                     # noqa: E402
import vhm                                                          # noqa: E402

from cagelab import grid_box_cage, load_cage, load_mesh             # noqa: E402
from cagelab.fast.green import green_coordinates_fast               # noqa: E402
from cagelab.geometry import creatures                              # noqa: E402
from cagelab.geometry import meshes                                 # noqa: E402
from cagelab.geometry.validate import cage_scale                    # noqa: E402
from bench_mvc import cpu_model, load_average, timed                # noqa: E402

#: The long bar: the course's bar stretched along x (a "dachshund" of the bar).
STRETCH = np.array([1.6, 1.0, 1.0])
CURVATURE = 0.6
RIGID = 13


def bend(P, curvature):
    """The bar bent around the y axis, its axis onto a circle of radius 1 / curvature."""
    x, y, z = np.asarray(P, dtype=float).T
    rho = 1.0 / curvature
    return np.column_stack([(rho + z) * np.sin(curvature * x), y, (rho + z) * np.cos(curvature * x) - rho])


def axis_points(count=RIGID, half_length=1.8):
    x = np.linspace(-half_length, half_length, count)
    x = x[np.argsort(np.abs(x), kind="stable")]
    return np.column_stack([x, np.zeros(count), np.zeros(count)])


def inside_points(V, F, count, seed=0):
    """count points inside the closed mesh (V, F), rejection-sampled, deterministic."""
    from cagelab.geometry.inside import winding_number

    rng = np.random.default_rng(seed)
    found = []
    while sum(len(f) for f in found) < count:
        P = rng.uniform(V.min(0), V.max(0), size=(4 * count, 3))
        found.append(P[np.abs(winding_number(P, V, F) - 1) < 1e-6])
    return np.concatenate(found)[:count]


def pairs():
    """(name, source mesh (V, F), source cage, source rigid points, target mesh, target
    cage, target points, source pose, the target's own pose or None): the bar onto itself, a longer bar and the ant, and the
    dog's gallop onto every other creature (shipped cages, two samples per bone carried by
    the shared skeleton's labels)."""
    V, F = load_mesh("bar")
    Vc, Fc = load_cage("bar")
    V_ant, F_ant = load_mesh("ant")
    Vc_ant, Fc_ant = load_cage("ant")
    ant_points = vhm.medial_points(V_ant, F_ant, RIGID)
    pose = bend(V, CURVATURE)
    return [
        ("bar -> bar (itself)", (V, F), (Vc, Fc), axis_points(), (V, F), (Vc, Fc), axis_points(), pose, pose),
        ("bar -> long bar", (V, F), (Vc, Fc), axis_points(), (V * STRETCH, F), (Vc * STRETCH, Fc),
         axis_points() * STRETCH, pose, None),
        ("bar -> ant (medial points, timing only)", (V, F), (Vc, Fc), axis_points(), (V_ant, F_ant),
         (Vc_ant, Fc_ant), ant_points, pose, None),
        *creature_pairs("dog", "gallop"),
    ]


def creature_pairs(source_name, pose_name, per_bone=2):
    source = creatures.creature(source_name)
    samples, labels = creatures.bone_samples(source, per_bone)
    rows = []
    for name in creatures.CREATURES:
        target = source if name == source_name else creatures.creature(name)
        rows.append((f"{source_name} -> {name} ({pose_name})", (source["V"], source["F"]),
                     creatures.creature_cage(source_name), samples, (target["V"], target["F"]),
                     creatures.creature_cage(name), creatures.at_labels(target, labels),
                     creatures.pose(source, pose_name), creatures.pose(target, pose_name)))
    return rows


def automatic_cage_row(name, V, F):
    try:
        (Vc, Fc, offset), seconds = timed(lambda: transfer.automatic_cage(V, F, target_faces=200, grid=60))
        return f"{name}: {len(Fc)} faces, offset {offset:g}, {seconds:.2f} s"
    except Exception as exc:                                        # noqa: BLE001 - reported
        return f"{name}: no cage ({str(exc).splitlines()[0]})"


def per_pair(quick):
    print("\n## Per pair (reference, plain numpy; per-pose times the best of 5)\n")
    print("| pair | cage: source | cage: target | prepare source (s) | prepare target (s) | fit (ms) "
          "| transfer (ms) | solve (ms) | deform (ms) | fit error | to target's own pose (max, mean) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, (V, F), source_cage, rigid, (Vt, Ft), target_cage, points, pose, own in pairs():
        cages = [automatic_cage_row("", V, F)[2:], automatic_cage_row("", Vt, Ft)[2:]]
        source, t_source = timed(lambda: transfer.prepare_source(*source_cage, V, rigid))
        target, t_target = timed(lambda: transfer.prepare_target(*target_cage, points))
        phi, psi = green_coordinates_fast(Vt, *target_cage)
        (A, B, error), t_fit = timed(lambda: transfer.fit_source(source, pose), repeat=5)
        (R, handle), t_transfer = timed(lambda: rotations_and_handle(source, target, A, B), repeat=5)
        (At, Bt, _), t_solve = timed(lambda: vhm.solve(target["vhm"], handle, iterations=1, rotations=R),
                                     repeat=5)
        moved, t_deform = timed(lambda: phi @ At + psi @ Bt, repeat=5)
        size = cage_scale(V)
        gap = None if own is None else np.linalg.norm(moved - own, axis=1) / cage_scale(Vt)
        self_error = "-" if gap is None else f"{gap.max():.2e}, {gap.mean():.2e}"
        print(f"| {name} | {cages[0]} | {cages[1]} | {t_source:.2f} | {t_target:.2f} | {1e3 * t_fit:.2f} | "
              f"{1e3 * t_transfer:.2f} | {1e3 * t_solve:.2f} | {1e3 * t_deform:.2f} | {error / size:.2e} | "
              f"{self_error} |")


def rotations_and_handle(source, target, A, B):
    """What :func:`transfer.transfer` computes before its solve (timed apart)."""
    R = transfer.source_rotations(source, A, B)
    f_anchor = source["anchor_values"] @ np.vstack([A, B])
    return R, f_anchor + (R[0] @ (target["anchor"] - source["anchor"]))[None]


def refined_long_bar(vertices):
    """The long bar's surface with about ``vertices`` vertices (square-ish grid cells)."""
    b = max(2, int(round(np.sqrt(vertices / (18.6 * STRETCH[0])))))
    count = lambda a: (a + 1) * (b + 1) ** 2 - (a - 1) * (b - 1) ** 2
    a = min(range(2, 80 * b), key=lambda a: abs(count(a) - vertices))
    return grid_box_cage(np.array(meshes.BAR_LO) * STRETCH, np.array(meshes.BAR_HI) * STRETCH, (a, b, b))


def interactive_bar(quick):
    """The bar's bends onto the long bar's surface refined to 30,000 vertices."""
    V, F = load_mesh("bar")
    Vc, Fc = load_cage("bar")
    Vt, _ = refined_long_bar(3_000 if quick else 30_000)
    poses = [bend(V, c) for c in (0.2, 0.4, 0.6, 0.8, 1.0)]
    interactive(f"bends of the bar onto a {len(Vt):,}-vertex long bar", (Vc, Fc, V, axis_points()),
                (Vc * STRETCH, Fc, axis_points() * STRETCH), Vt, poses)


def interactive_dog(quick):
    """The dog's poses onto the dachshund at 30,000 vertices (the dog at its default size)."""
    vertices = 3_000 if quick else 30_000
    dog = creatures.creature("dog")
    samples, labels = creatures.bone_samples(dog, 2)
    dachshund = creatures.creature("dachshund", resolution=creatures.resolution_for("dachshund", vertices))
    poses = [creatures.pose(dog, p) for p in creatures.POSES]
    interactive(f"the dog's {len(poses)} poses onto a {len(dachshund['V']):,}-vertex dachshund",
                (*creatures.creature_cage("dog"), dog["V"], samples),
                (*creatures.creature_cage("dachshund"), creatures.at_labels(dachshund, labels)),
                dachshund["V"], poses)


def interactive(title, source_args, target_args, Vt, poses):
    """Precompute, then time whole poses: fit, rotations, solve, deformation of Vt (n, 3)."""
    Vtc, Ftc, points = target_args
    print(f"\n## Interactive: {title} (target cage {len(Ftc)} faces, {len(points)} rigid points)\n")
    source, t_source = timed(lambda: transfer.prepare_source(*source_args))
    target, t_target = timed(lambda: transfer.prepare_target(Vtc, Ftc, points))
    (phi, psi), t_green = timed(lambda: green_coordinates_fast(Vt, Vtc, Ftc))
    C = np.hstack([phi, psi])
    # The target's map in its affine space (as cagelab.fast.vhm.prepare): X = base + basis @ y,
    # y = [handle - rest handle; R_j^T - rest J_j^T stacked]; the vertices then move by
    # C @ base + (C @ basis) @ y.
    state = target["vhm"]
    h, (r, N, _) = len(state["values"]), state["gradients"].shape
    G = state["gradients"].transpose(1, 0, 2).reshape(N, 3 * r)
    solved = scipy.linalg.cho_solve((state["cholesky"], True),
                                    np.hstack([state["values"].T, G, state["rest_smoothness"]]))
    basis = np.hstack([state["w_position"] * solved[:, :h], state["w_rigidity"] * solved[:, h:h + 3 * r]])
    base = state["X0"] + solved[:, h + 3 * r:]
    (moved_base, reduced), t_reduce = timed(lambda: (C @ base, C @ basis))
    rest_handle = state["values"] @ state["X0"]
    rest_JT = state["rest_jacobians"].transpose(0, 2, 1).reshape(3 * r, 3)
    print(f"precomputation: prepare_source {t_source:.2f} s, prepare_target {t_target:.2f} s, target's "
          f"Green coordinates (compiled) {t_green:.2f} s, reduced matrix {t_reduce:.2f} s")

    def frame_full(pose):
        A, B, _ = transfer.fit_source(source, pose)
        At, Bt = transfer.transfer(source, target, A, B)
        return C @ np.vstack([At, Bt])

    def frame_reduced(pose):
        A, B, _ = transfer.fit_source(source, pose)
        R, handle = rotations_and_handle(source, target, A, B)
        y = np.vstack([handle - rest_handle, R.transpose(0, 2, 1).reshape(3 * r, 3) - rest_JT])
        return moved_base + reduced @ y

    rows = []
    for name, frame in (("full", frame_full), ("reduced", frame_reduced)):
        best = min(timed(lambda: frame(p), repeat=3)[1] for p in poses)
        rows.append((name, best))
    difference = max(np.abs(frame_full(p) - frame_reduced(p)).max() for p in poses) / cage_scale(Vt)
    parts = {}
    pose = poses[2]
    (A, B, _), parts["fit"] = timed(lambda: transfer.fit_source(source, pose), repeat=5)
    (R, handle), parts["transfer"] = timed(lambda: rotations_and_handle(source, target, A, B), repeat=5)
    (At, Bt, _), parts["solve"] = timed(lambda: vhm.solve(state, handle, iterations=1, rotations=R), repeat=5)
    _, parts["deform full"] = timed(lambda: C @ np.vstack([At, Bt]), repeat=5)
    y = np.vstack([handle - rest_handle, R.transpose(0, 2, 1).reshape(3 * r, 3) - rest_JT])
    _, parts["deform reduced"] = timed(lambda: moved_base + reduced @ y, repeat=5)
    print("per pose, ms: " + ", ".join(f"{k} {1e3 * v:.2f}" for k, v in parts.items()))
    for name, best in rows:
        verdict = "interactive" if best < 0.050 else "NOT interactive"
        print(f"per pose ({name} deformation): {1e3 * best:.1f} ms -> {verdict} (goal < 50 ms)")
    print(f"full and reduced agree to {difference:.1e} of the size")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small target (smoke test)")
    args = parser.parse_args(argv)
    print(f"# bench_transfer: {shlex.join(['python', 'benchmarks/bench_transfer.py', *sys.argv[1:]])}")
    print(f"{cpu_model()}, {os.cpu_count()} cores, numpy {np.__version__}, Python {platform.python_version()}; "
          f"load average {load_average()}")
    start = time.perf_counter()
    per_pair(args.quick)
    interactive_bar(args.quick)
    interactive_dog(args.quick)
    print(f"\nload average {load_average()}; {time.perf_counter() - start:.0f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
