"""Time and memory of harmonic coordinates (chapter 2), in one run.

    python benchmarks/bench_harmonic.py [--quick]

(a) All coordinates of the ant's 486 vertices with respect to its cage (102 vertices, 200
    triangles) with the reference ``solutions/harmonic.py`` and its fast solver, at 64 and
    128 cells along the cage's longest side (targets: 10 s and 2 minutes), with the
    second-order scheme (order 2, the default: the Shortley-Weller system and the cut-cell
    interpolation) and the first-order one (order 1: BOUNDARY nodes carry their closest cage
    point's hat functions) side by side, split into the steps (labels, boundary values or
    cuts, solve, interpolation), with the peak resident memory of each run and the largest
    linear reproduction error ``|W V - P|`` in units of the cage's size. Each resolution runs in a child process of its own, so that its peak memory
    is its own; the same computation is then timed again, end to end, in that process (the
    first run pays for the fresh memory pages of a new process, which on a loaded machine
    costs seconds).
(b) The teaching solver (iterative averaging) against the fast solver on the same system,
    at a resolution where both finish, with the ratio of their times and their difference.

The lecture's slide reports 333.61 s for HC at 64^3 on 2007 hardware. Times are wall-clock
times of one run; the machine may be shared, so the load average is printed before and
after. ``--quick`` uses 16 and 24 (a smoke test of the script, not a measurement).
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import platform
import shlex
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from bench_mvc import cpu_model, load_average             # noqa: E402

CHILD = r"""
import json, sys, time, importlib.util
import numpy as np
import scipy.sparse as sp
from cagelab.geometry.meshes import load_cage, load_mesh

def vm(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024.0           # kB -> MB
    return float("nan")

spec = importlib.util.spec_from_file_location("reference_harmonic", sys.argv[1])
hc = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hc)
resolution, teaching, order = int(sys.argv[2]), sys.argv[3] == "teaching", int(sys.argv[4])
P, _ = load_mesh("ant")
V, F = load_cage("ant")
before = vm("VmRSS")
t = [time.perf_counter()]
origin, h, shape = hc.make_grid(V, resolution)
labels = hc.classify_nodes(V, F, origin, h, shape)
t.append(time.perf_counter())
if order == 2:
    A, B, scale = hc.unit_diagonal(*hc.shortley_weller_system(V, F, origin, h, labels)[:2])
else:
    A, C, inside, boundary = hc.laplace_system(labels)
    G = hc.boundary_values(hc.node_positions(origin, h, shape, boundary), V, F)
    B = C @ G
B = B.toarray()
t.append(time.perf_counter())
U = hc.multigrid_solve(A, B, labels)
t.append(time.perf_counter())
if order == 2:
    T, H = hc.cut_cell_weights(P, V, F, origin, h, labels)
    W = (T @ sp.diags(scale)) @ U + H.toarray()
else:
    T = hc.trilinear_weights(P, origin, h, shape)
    W = T[:, inside] @ U + (T[:, boundary] @ G).toarray()
t.append(time.perf_counter())
result = dict(shape=shape, unknowns=int(A.shape[0]),
              labels=t[1] - t[0], values=t[2] - t[1], solve=t[3] - t[2], interpolate=t[4] - t[3],
              total=t[4] - t[0], peak_mb=vm("VmHWM"), before_mb=before,
              unity=float(np.abs(W.sum(1) - 1).max()), minimum=float(W.min()),
              linear=float(np.abs(W @ V - P).max() / np.linalg.norm(V.max(0) - V.min(0))),
              residual=float((np.linalg.norm(B - A @ U, axis=0) / np.linalg.norm(B, axis=0)).max()))
# the same entry point, end to end (input checks included)
start = time.perf_counter()
W2 = hc.harmonic_coordinates(P, V, F, resolution=resolution, order=order)
result["entry_point"] = time.perf_counter() - start
result["entry_point_same"] = bool(np.abs(W2 - W).max() < 1e-12)
if teaching:
    start = time.perf_counter()
    U_slow = hc.iterative_averaging(A, B, tol=1e-8)
    result["teaching"] = time.perf_counter() - start
    result["teaching_difference"] = float(np.abs(U_slow - U).max())
    result["teaching_residual"] = float(np.abs((B - A @ U_slow) / A.diagonal()[:, None]).max())
print(json.dumps(result))
"""


def run_child(resolution, teaching=False, order=2):
    out = subprocess.run([sys.executable, "-c", CHILD, str(ROOT / "solutions" / "harmonic.py"),
                          str(resolution), "teaching" if teaching else "fast", str(order)],
                         capture_output=True, text=True, cwd=ROOT, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"child process failed ({out.returncode}):\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="small resolutions (a smoke test)")
    args = parser.parse_args(argv)
    resolutions, teaching_resolution = ((16, 24), 12) if args.quick else ((64, 128), 48)
    targets = {64: 10.0, 128: 120.0}

    import numpy as np
    import scipy
    print("Harmonic coordinates: time and memory (the ant's 486 vertices, its 102-vertex cage)")
    print(f"command : {shlex.join([sys.executable] + sys.argv)}")
    print(f"machine : nproc {os.cpu_count()}, {cpu_model()}, {platform.system()} {platform.release()}")
    print(f"software: Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    print(f"load average at start: {load_average()}" + ("   [--quick]" if args.quick else ""))
    print()
    header = (f"{'resolution':>10} {'order':>5} {'grid nodes':>16} {'unknowns':>9} {'labels':>7} {'values':>7} "
              f"{'solve':>7} {'interp':>7} {'total s':>8} {'target':>7} {'peak MB':>8} "
              f"{'|sum-1|':>8} {'min W':>9} {'residual':>9} {'|WV-P|':>8}")
    print("(a) reference with the fast solver, one child process per resolution; times in seconds")
    print(header)
    print("-" * len(header))
    for r in resolutions:
        for order in (2, 1):
            res = run_child(r, order=order)
            target = targets.get(r)
            verdict = "" if target is None else ("ok" if res["total"] <= target else "MISSED")
            print(f"{r:>10} {order:>5} {'x'.join(map(str, res['shape'])):>16} {res['unknowns']:>9,} "
                  f"{res['labels']:>7.2f} {res['values']:>7.2f} {res['solve']:>7.2f} {res['interpolate']:>7.3f} "
                  f"{res['total']:>8.2f} {(f'{target:.0f} {verdict}' if target else ''):>7} "
                  f"{res['peak_mb']:>8.0f} {res['unity']:>8.1e} {res['minimum']:>9.1e} {res['residual']:>9.1e} "
                  f"{res['linear']:>8.1e}")
            again = "" if target is None else (" ok" if res["entry_point"] <= target else " MISSED")
            print(f"{'':>16} again, harmonic_coordinates(..., order={order}) end to end in the same process: "
                  f"{res['entry_point']:.2f} s{again} (same result: {res['entry_point_same']})"
                  + (f"; lecture: 333.61 s at 64^3 on 2007 hardware, {333.61 / res['entry_point']:.0f}x"
                     if r == 64 and order == 2 else ""))
    print()
    res = run_child(teaching_resolution, teaching=True)
    print(f"(b) teaching solver against fast solver, same (second-order) system (resolution {teaching_resolution}, "
          f"{res['unknowns']:,} unknowns x 102 columns)")
    print(f"    iterative averaging (tol 1e-8): {res['teaching']:8.2f} s   largest scaled residual "
          f"{res['teaching_residual']:.1e}")
    print(f"    multigrid CG (tol 1e-10):       {res['solve']:8.2f} s   relative residual {res['residual']:.1e}")
    print(f"    ratio {res['teaching'] / res['solve']:.0f}x; largest difference of the two solutions "
          f"{res['teaching_difference']:.1e}")
    print()
    print(f"load average at end: {load_average()}")


if __name__ == "__main__":
    main()
