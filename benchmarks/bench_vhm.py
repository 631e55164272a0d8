"""Variational harmonic maps per frame, beside the paper's table, and libigl's ARAP, in one run.

    python benchmarks/bench_vhm.py [--quick]

Per row of Ben-Chen, Weber and Gotsman's (2009) real-time table, a stand-in built from the
course's shapes at the paper's sizes (the bar is the paper's own; the others are a refined
bar or the ant subdivided, said in the row), with the paper's numbers of cage faces (or
the nearest a subdivided box allows), handles and iterations:

* precomputation, timed apart: Green coordinates of the mesh vertices (compiled, 2
  threads), the reference's ``precompute`` (derivatives at the constraint points, the
  normal matrix and its Cholesky factor; the factorisation is also timed alone), the fast
  path's ``prepare`` and the float32 mesh matrices;
* per frame (``cagelab.fast.vhm``): the solve (the alternation in the space of the rotations,
  one thread), and the mesh deformation on 1 and 2 threads, either as the product of the
  (n, m + t) float32 matrix ``[phi, psi]`` with ``X = [A; B]`` ("full"), or with the
  (n, h + 3 r) matrix of the map's affine space ("reduced", the same map);
* the total per frame (solve + the faster thread count), the paper's total and the ratio
  paper / ours; the float32 error against float64 (which must stay below 1e-6 of the mesh
  size).

Then libigl's surface ARAP (``igl.arap_precomputation`` / ``igl.arap_solve``) on the bar mesh
of the first row with the same handles and targets: time per frame, and the shape figures
of both (the Jacobian's sigma_max / sigma_min at interior points and at the rigidity points
for VHM, per-triangle surface stretch and the volume change of the bent bar for both).

Times are wall-clock, the best of several repeats; the machine may be shared (the load
average is printed before and after), so the best is the figure to compare. ``--quick``
builds smaller meshes (a smoke test of the script, not a measurement).
"""
from __future__ import annotations

import os

# numpy's own BLAS threads would compete with numba's; the per-frame products are numba's.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import importlib.util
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

import igl                                                          # noqa: E402
import numba                                                        # noqa: E402

from cagelab import grid_box_cage, load_cage, load_mesh, signed_volume   # noqa: E402
from cagelab.fast import vhm as fast_vhm                            # noqa: E402
from cagelab.fast.green import green_coordinates_fast               # noqa: E402
from cagelab.geometry import meshes                                 # noqa: E402
from cagelab.geometry.distortion import jacobian_condition, triangle_stretch  # noqa: E402
from bench_mvc import cpu_model, load_average, timed                # noqa: E402  (chapter 1's helpers)

#: The paper's table (MATH.md section 5): vertices, cage faces, handles, iterations, solve,
#: deformation and total ms per frame.
PAPER = {
    "Bar": (32_908, 208, 6, 15, 0.27, 1.84, 5.89),
    "Tet Hand": (28_796, 288, 28, 9, 0.43, 2.27, 6.14),
    "Giraffe": (79_226, 204, 27, 33, 0.37, 3.08, 15.29),
    "Beast": (32_311, 226, 50, 10, 0.53, 2.60, 7.90),
    "Arma leg": (28_829, 68, 6, 26, 0.27, 1.87, 8.89),
    "Arma": (173_101, 250, 88, 13, 0.69, 10.60, 19.57),
}

#: The course's 4 x 1 x 1 bar (load_mesh("bar"), centred at the origin), refined here; its
#: cages are PAD larger on every side.
BAR_LO, BAR_HI, PAD = np.array(meshes.BAR_LO), np.array(meshes.BAR_HI), 0.1
BEND_DEGREES = 60.0


def load_reference():
    """solutions/vhm.py as a module; it imports ``green`` from beside itself."""
    sys.path.insert(0, str(ROOT / "solutions"))
    spec = importlib.util.spec_from_file_location("reference_vhm", ROOT / "solutions" / "vhm.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# --- the stand-ins -------------------------------------------------------------------------

def bar_mesh(divisions):
    """The 4 x 1 x 1 bar, its faces grids of ``divisions`` (3 ints) cells."""
    return grid_box_cage(BAR_LO, BAR_HI, divisions)


def bar_divisions(vertices):
    """Cells (a, b, b) of a bar mesh with about ``vertices`` vertices and square-ish cells."""
    b = max(2, int(round(np.sqrt(vertices / 18.6))))
    count = lambda a: (a + 1) * (b + 1) ** 2 - (a - 1) * (b - 1) ** 2
    a = min(range(2, 40 * b), key=lambda a: abs(count(a) - vertices))
    return a, b, b


def bar_cage(divisions):
    """A subdivided box ``PAD`` larger than the bar on every side."""
    return grid_box_cage(BAR_LO - PAD, BAR_HI + PAD, divisions)


def ant_subdivided(times):
    """The ant, midpoint-subdivided ``times`` times (vertices on the original surface)."""
    V, F = load_mesh("ant")
    for _ in range(times):
        V, F = igl.upsample(V, F)
    return V, F


def stand_ins(quick):
    """Rows: (paper name, stand-in description, mesh (V, F), coarse mesh for the medial
    points (V, F), cage (V, F), handles, rigidity points, iterations).

    The paper does not give its numbers of rigidity points r; here they are chosen so that
    h + 3 r stays well below m + t, which makes the reduced product the shorter one."""
    shrink = 8 if quick else 1
    rows = []
    for name, cells, cage_cells, rigid in (("Bar", (186, 40, 40), (12, 2, 2), 40),
                                            ("Giraffe", None, (12, 2, 2), 40),
                                            ("Arma leg", None, (3, 2, 2), 20),
                                            ("Arma", None, (9, 3, 3), 30)):
        vertices, _, handles, iterations = PAPER[name][:4]
        cells = bar_divisions(vertices // shrink) if cells is None or quick else cells
        cage = bar_cage(cage_cells)
        rows.append((name, f"bar {cells[0]}x{cells[1]}x{cells[2]} cells, {cage_cells[0]}x{cage_cells[1]}x"
                           f"{cage_cells[2]} box cage", bar_mesh(cells), load_mesh("bar"), cage, handles,
                     rigid, iterations))
    ant = ant_subdivided(1 if quick else 3)
    for name, rigid in (("Tet Hand", 40), ("Beast", 40)):
        _, _, handles, iterations = PAPER[name][:4]
        rows.append((name, f"ant subdivided {1 if quick else 3}x, ant's cage", ant, load_mesh("ant"),
                     load_cage("ant"), handles, rigid, iterations))
    order = list(PAPER)
    return sorted(rows, key=lambda row: order.index(row[0]))


def handle_vertices(V, count):
    """Indices of ``count`` mesh vertices spread over the two ends along x (a bar: half at
    each end face) by farthest-point sampling, deterministic."""
    x = V[:, 0]
    span = x.max() - x.min()
    ends = [np.flatnonzero(x <= x.min() + 0.02 * span), np.flatnonzero(x >= x.max() - 0.02 * span)]
    chosen = []
    for end, k in zip(ends, (count // 2, count - count // 2)):
        P = V[end]
        order = [int(np.argmin(np.linalg.norm(P - P.mean(0), axis=1)))]
        distance = np.linalg.norm(P - P[order[0]], axis=1)
        while len(order) < k:
            order.append(int(np.argmax(distance)))
            distance = np.minimum(distance, np.linalg.norm(P - P[order[-1]], axis=1))
        chosen += list(end[order])
    return np.array(chosen)


def bend(V, points):
    """Targets of a bend: each point turned about the z axis through the centre of V's
    bounding box by BEND_DEGREES times its position along x (0 at one end, 1 at the other):
    one end stays, the other is turned."""
    lo, hi = V.min(0), V.max(0)
    centre = (lo + hi) / 2
    angle = np.radians(BEND_DEGREES) * (points[:, 0] - lo[0]) / (hi[0] - lo[0])
    c, s = np.cos(angle), np.sin(angle)
    d = points - centre
    return centre + np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1], d[:, 2]], -1)


# --- measurements --------------------------------------------------------------------------

def stopwatch(function):
    """(result, seconds) of one call."""
    start = time.perf_counter()
    result = function()
    return result, time.perf_counter() - start


def measure_row(ref, row, quick):
    """Precomputation and per-frame times of one row, and its float32 errors."""
    name, description, (Vm, Fm), coarse, (Vc, Fc), h, r, iterations = row
    repeat = 3 if quick else 9
    out = {"name": name, "description": description, "n": len(Vm), "t": len(Fc), "h": h, "r": r,
           "iterations": iterations}
    (phi, psi), out["coordinates"] = stopwatch(lambda: green_coordinates_fast(Vm, Vc, Fc, threads=2))
    index = handle_vertices(Vm, h)
    handles = Vm[index]
    rigid = ref.medial_points(*coarse, r)
    state, out["precompute"] = stopwatch(lambda: ref.precompute(Vc, Fc, handles, rigid))
    _, out["derivatives"] = stopwatch(lambda: (ref.green_gradients(rigid, Vc, Fc),
                                               ref.green_hessians(state["smooth_points"], Vc, Fc)))
    _, out["factorisation"] = timed(lambda: scipy.linalg.cholesky(state["K"], lower=True), repeat=3)
    prepared, out["prepare"] = stopwatch(lambda: fast_vhm.prepare(state))
    (W, (rest, C)), out["matrices"] = stopwatch(lambda: (fast_vhm.mesh_matrix(phi, psi),
                                                         fast_vhm.reduced_mesh(prepared, phi, psi)))
    targets = bend(Vm, handles)
    frame = lambda: fast_vhm.solve_fast(prepared, targets, iterations)
    (A, B, _), out["solve"] = timed(frame, repeat=repeat, min_time=0.2)
    (y, _), out["solve reduced"] = timed(lambda: fast_vhm.solve_coefficients(prepared, targets, iterations),
                                         repeat=repeat, min_time=0.2)
    for threads in (1, 2):
        # more repeats than the solve: the products are bound by memory, which the machine shares
        full, out[f"full {threads}"] = timed(lambda: fast_vhm.deform_fast(W, A, B, threads=threads),
                                            repeat=repeat, min_time=0.1 if quick else 0.5)
        reduced, out[f"reduced {threads}"] = timed(lambda: fast_vhm.deform_reduced(rest, C, y, threads=threads),
                                                   repeat=repeat, min_time=0.1 if quick else 0.5)
    exact = ref.deform(phi, psi, A, B)                                  # float64
    size = np.linalg.norm(Vm.max(0) - Vm.min(0))
    out["error full"] = np.abs(full - exact).max() / size
    out["error reduced"] = np.abs(reduced - exact).max() / size
    if name == "Bar":
        A_ref, B_ref, _ = ref.solve(state, targets, iterations)
        out["fast - reference"] = max(np.abs(A - A_ref).max(), np.abs(B - B_ref).max()) / size
        out["bar"] = dict(V=Vm, F=Fm, cage=(Vc, Fc), state=state, prepared=prepared, handles=handles,
                          index=index, targets=targets, deformed=exact, A=A, B=B,
                          iterations=iterations, frame=out["solve"] + min(out["full 1"], out["full 2"]))
    return out


def percentiles(x):
    return f"median {np.median(x):.3f}, 95% {np.percentile(x, 95):.3f}, max {x.max():.3f}"


def compare_arap(ref, bar, quick):
    """libigl's ARAP on the bar mesh with the same handles and targets; shape figures."""
    V, F, index, targets = bar["V"], bar["F"], bar["index"], bar["targets"]
    data = igl.ARAPData()
    data.max_iter = bar["iterations"]
    _, precomputation = stopwatch(lambda: igl.arap_precomputation(V, F, 3, index.astype(np.int32), data))
    U, per_frame = timed(lambda: igl.arap_solve(targets, data, V), repeat=2 if quick else 3)
    data.max_iter = 100
    converged, _ = stopwatch(lambda: igl.arap_solve(targets, data, V))
    Vc, Fc = bar["cage"]
    rng = np.random.default_rng(0)
    inside = BAR_LO + 0.02 + rng.uniform(size=(2000, 3)) * (BAR_HI - BAR_LO - 0.04)
    X = np.vstack([bar["A"], bar["B"]])
    gradients = np.concatenate(ref.green_gradients(inside, Vc, Fc), axis=1)      # (k, m + t, 3)
    J_inside = ref.jacobians({"gradients": gradients}, X)
    J_rigid = ref.jacobians(bar["state"], X)
    volume = signed_volume(V, F)
    size = np.linalg.norm(V.max(0) - V.min(0))
    handle_error = lambda U: np.abs(U[index] - targets).max() / size
    figures = {
        "VHM": (bar["frame"], triangle_stretch(V, F, bar["deformed"]), signed_volume(bar["deformed"], F) / volume - 1,
                handle_error(bar["deformed"])),
        f"ARAP {bar['iterations']} it": (per_frame, triangle_stretch(V, F, U), signed_volume(U, F) / volume - 1,
                                         handle_error(U)),
        "ARAP 100 it": (None, triangle_stretch(V, F, converged), signed_volume(converged, F) / volume - 1,
                        handle_error(converged)),
    }
    print(f"libigl surface ARAP on the Bar row's mesh ({len(V):,} vertices, {len(F):,} triangles), "
          f"the same {len(index)} handles (mesh vertices) and targets (a {BEND_DEGREES:.0f} degree bend), "
          f"started from the rest mesh each frame:")
    print(f"  ARAP precomputation {precomputation * 1e3:.0f} ms (VHM's: coordinates + precompute + prepare, "
          f"in the table above)")
    for method, (seconds, s, dv, err) in figures.items():
        timing = f"{seconds * 1e3:8.2f} ms/frame" if seconds is not None else " " * 17
        print(f"  {method:<12} {timing}  triangle stretch {percentiles(s)}; volume change {dv * 100:+.2f}%; "
              f"handle error {err:.1e} of the size")
    print(f"  VHM Jacobians sigma_max/sigma_min: at {len(inside)} interior points {percentiles(jacobian_condition(J_inside))}; "
          f"at the {len(J_rigid)} rigidity points {percentiles(jacobian_condition(J_rigid))}")
    return figures


def print_verdict(figures):
    vhm, arap = figures["VHM"], figures[[k for k in figures if k.startswith("ARAP") and "100" not in k][0]]
    faster = "VHM" if vhm[0] < arap[0] else "ARAP"
    print(f"  time per frame: {faster} wins ({vhm[0] * 1e3:.2f} ms VHM, {arap[0] * 1e3:.2f} ms ARAP, "
          f"{max(vhm[0], arap[0]) / min(vhm[0], arap[0]):.0f}x)")
    for label, k, better in (("volume change", 2, lambda a, b: abs(a) < abs(b)),
                             ("median triangle stretch", 1, lambda a, b: np.median(a) < np.median(b)),
                             ("handle error", 3, lambda a, b: a < b)):
        winner = "VHM" if better(vhm[k], arap[k]) else "ARAP"
        print(f"  {label}: {winner} wins")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller meshes (a smoke test)")
    quick = parser.parse_args(argv).quick

    print("Variational harmonic maps: per-frame time beside the paper's table")
    print(f"command : {shlex.join([sys.executable] + sys.argv)}")
    print(f"machine : nproc {os.cpu_count()}, {cpu_model()}, {platform.system()} {platform.release()}")
    print(f"software: Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__} "
          f"(NUMBA_NUM_THREADS {numba.config.NUMBA_NUM_THREADS}), OPENBLAS_NUM_THREADS="
          f"{os.environ.get('OPENBLAS_NUM_THREADS')}")
    print(f"load average at start: {load_average()}" + ("   [--quick: smaller meshes]" if quick else ""))
    ref = load_reference()
    rows = stand_ins(quick)
    results = []
    for row in rows:
        results.append(measure_row(ref, row, quick))
        print(f"  measured {row[0]} ({row[1]}, {results[-1]['n']:,} vertices)", flush=True)
    print()
    ms = lambda s: f"{s * 1e3:.2f}"
    header = (f"{'row':<9} {'verts':>8} {'faces':>5} {'hdl':>4} {'it':>3} {'rig':>4} | {'solve':>6} "
              f"{'full 1t':>7} {'full 2t':>7} {'red 1t':>7} {'red 2t':>7} | {'total':>6} {'tot red':>7} | "
              f"{'paper':>6} {'ratio':>6} {'r. red':>6}")
    print("per frame, ms (best of repeats): solve = alternation + final X (1 thread); full = [phi psi] (n, m+t)"
          " float32 product, red = reduced (n, h+3r) product; total = solve + faster deformation")
    print(header)
    print("-" * len(header))
    for res in results:
        total = res["solve"] + min(res["full 1"], res["full 2"])
        total_reduced = res["solve reduced"] + min(res["reduced 1"], res["reduced 2"])
        paper = PAPER[res["name"]][6]
        res["total"], res["total reduced"] = total, total_reduced
        print(f"{res['name']:<9} {res['n']:>8,} {res['t']:>5} {res['h']:>4} {res['iterations']:>3} {res['r']:>4} | "
              f"{ms(res['solve']):>6} {ms(res['full 1']):>7} {ms(res['full 2']):>7} {ms(res['reduced 1']):>7} "
              f"{ms(res['reduced 2']):>7} | {ms(total):>6} {ms(total_reduced):>7} | {paper:>6.2f} "
              f"{paper / (total * 1e3):>6.2f} {paper / (total_reduced * 1e3):>6.2f}")
    print()
    print("stand-ins, precomputation (s) and float32 error (of the mesh size):")
    for res in results:
        paper = PAPER[res["name"]]
        print(f"  {res['name']:<9} {res['description']} (paper: {paper[0]:,} vertices, {paper[1]} faces; "
              f"solve {paper[4]}, deformation {paper[5]} ms), {res['r']} rigidity points: coordinates "
              f"{res['coordinates']:.2f}, precompute {res['precompute']:.2f} (derivatives {res['derivatives']:.2f}, "
              f"Cholesky {res['factorisation']:.3f}), prepare {res['prepare']:.3f}, matrices {res['matrices']:.2f}; "
              f"error full {res['error full']:.1e}, reduced {res['error reduced']:.1e}")
    bar = next(res for res in results if res["name"] == "Bar")
    print(f"  Bar: fast path - reference solve: {bar['fast - reference']:.1e} of the mesh size")
    print()
    for kind, key in (("full", "total"), ("reduced", "total reduced")):
        slower = [res["name"] for res in results if res[key] * 1e3 >= PAPER[res["name"]][6]]
        print(f"goal, every row faster than the paper's total ({kind} product): "
              + ("met" if not slower else f"NOT met for {', '.join(slower)}"))
    print()
    figures = compare_arap(ref, bar["bar"], quick)
    print_verdict(figures)
    print()
    print(f"load average at end: {load_average()}")


if __name__ == "__main__":
    main()
