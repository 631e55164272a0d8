"""Throughput and memory of the mean value coordinates implementations, in one run.

    python benchmarks/bench_mvc.py [--quick]

Compares, in point-triangle pairs per second,

(a) the lecture's C++ listing ported to Python (``benchmarks/lecture_listing.py``), on a
    subset of the points (it is slow) and scaled to pairs per second,
(b) the numpy reference ``solutions/mvc.py``,
(c) the numba fast path ``cagelab.fast.mvc`` with 1 and with 2 threads,

for 20,000 points inside a 1,280-triangle icosphere cage and for the ant's vertices inside
the ant's cage (when ``cagelab.geometry.meshes`` provides them). It also reports the numba compile
time (a fresh cache) and the time to load the compiled code from the cache, and the peak
resident memory of a run of 100,000 points against a 972-triangle cage for the reference
and for the fast path, each in a child process of its own.

Times are wall-clock times of one call (the best of a few for the fast path); the machine
may be shared, so the load average is printed before and after. ``--quick`` uses fewer
points everywhere (a smoke test of the script, not a measurement).
"""
from __future__ import annotations

import os

# Neither implementation calls BLAS in the measured work, but numpy's Gauss-Legendre nodes
# (computed when solutions/mvc.py and cagelab.fast.mvc are imported) wake OpenBLAS's
# thread pool, whose idle threads spin for a while and compete with numba's threads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import importlib.util
import json
import platform
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import numba                                                  # noqa: E402

from cagelab import icosphere_cage, icosphere_inradius   # noqa: E402
from cagelab.fast.mvc import mean_value_coordinates_fast    # noqa: E402
from lecture_listing import listing_mvc                       # noqa: E402


def load_reference():
    """solutions/mvc.py as a module (it is not a package)."""
    spec = importlib.util.spec_from_file_location("reference_mvc", ROOT / "solutions" / "mvc.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def ball_points(n, radius, seed):
    """n points uniformly distributed in the ball of the given radius around the origin."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    X /= np.linalg.norm(X, axis=1, keepdims=True)
    return X * radius * rng.uniform(0.0, 1.0, size=(n, 1)) ** (1.0 / 3.0)


def timed(function, repeat=1, min_time=0.0):
    """(result, best time of one call) over ``repeat`` calls, and more calls until their
    total reaches ``min_time`` seconds (for calls too short to time once)."""
    best, total, calls = np.inf, 0.0, 0
    while calls < repeat or total < min_time:
        start = time.perf_counter()
        result = function()
        elapsed = time.perf_counter() - start
        best, total, calls = min(best, elapsed), total + elapsed, calls + 1
    return result, best


def load_average():
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


# --- the measured cases ---------------------------------------------------------------

def measure_case(name, P, V, F, n_listing, ref, quick):
    """Rows of the table for one (points, cage) case, and the fast-vs-reference check."""
    t = len(F)
    rows = []
    P_listing = P[:n_listing]
    W_listing, time_listing = timed(lambda: listing_mvc(P_listing, V, F))
    rows.append((name, "(a) listing port, Python", len(P_listing), len(P_listing) * t, time_listing))
    W_ref, time_ref = timed(lambda: ref.mean_value_coordinates(P, V, F))
    rows.append((name, "(b) numpy reference", len(P), len(P) * t, time_ref))
    fast_times = {}
    W_fast = {}
    for threads in (1, 2):
        if threads > numba.config.NUMBA_NUM_THREADS:
            continue
        W_fast[threads], fast_times[threads] = timed(
            lambda: mean_value_coordinates_fast(P, V, F, threads=threads),
            repeat=2 if quick else 3, min_time=0.5)
        rows.append((name, f"(c) numba fast, {threads} thread{'s' if threads > 1 else ''}",
                     len(P), len(P) * t, fast_times[threads]))
    check = {
        "fast - reference": float(np.abs(W_fast[1] - W_ref).max()),
        "threads 1 == 2": bool(2 not in W_fast or np.array_equal(W_fast[1], W_fast[2])),
        "listing - reference": float(np.abs(W_listing - W_ref[:n_listing]).max()),
    }
    return rows, check


# --- child processes: compile time and peak memory ----------------------------------------

COMPILE_CHILD = """
import time
start = time.perf_counter()
import numpy as np
from cagelab import box_cage
from cagelab.fast.mvc import mean_value_coordinates_fast
imported = time.perf_counter()
V, F = box_cage()
mean_value_coordinates_fast(np.zeros((4, 3)), V, F, threads=1)
first = time.perf_counter()
mean_value_coordinates_fast(np.zeros((4, 3)), V, F, threads=1)
second = time.perf_counter()
print(imported - start, first - imported, second - first)
"""

MEMORY_CHILD = """
import json, sys, time, importlib.util
import numpy as np
from cagelab import grid_box_cage

def vm(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024.0         # kB -> MB
    return float("nan")

which, n = sys.argv[1], int(sys.argv[2])
V, F = grid_box_cage((0, 0, 0), (1, 1, 1), (9, 9, 9))
P = np.random.default_rng(3).uniform(0.05, 0.95, size=(n, 3))
if which == "fast":
    from cagelab.fast.mvc import mean_value_coordinates_fast as mvc
    mvc(P[:2], V, F)                                      # load the compiled code first
else:
    spec = importlib.util.spec_from_file_location("reference_mvc", sys.argv[3])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    mvc = module.mean_value_coordinates
before = vm("VmRSS")
start = time.perf_counter()
W = mvc(P, V, F)
elapsed = time.perf_counter() - start
print(json.dumps(dict(m=len(V), t=len(F), n=n, before_mb=before, peak_mb=vm("VmHWM"),
                      output_mb=W.nbytes / 2**20, seconds=elapsed)))
"""


def run_child(code, *args, env=None):
    out = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True,
                         text=True, env=env, cwd=ROOT, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"child process failed ({out.returncode}):\n{out.stderr[-2000:]}")
    return out.stdout.strip().splitlines()[-1]


def compile_times():
    """(import s, compile s, call s) with an empty numba cache, then (import s, cache load s,
    call s) with the cache the first child filled."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = [float(x) for x in run_child(COMPILE_CHILD, env=env).split()]
        warm = [float(x) for x in run_child(COMPILE_CHILD, env=env).split()]
    return cold, warm


# --- main -----------------------------------------------------------------------------

def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer points (a smoke test)")
    args = parser.parse_args(argv)
    quick = args.quick

    n_ico, n_ico_listing = (2_000, 20) if quick else (20_000, 200)
    n_ant_listing = 50 if quick else 486
    n_memory = 20_000 if quick else 100_000

    print("Mean value coordinates: throughput and memory")
    print(f"command : {shlex.join([sys.executable] + sys.argv)}")
    print(f"machine : nproc {os.cpu_count()}, {cpu_model()}, {platform.system()} {platform.release()}")
    load_at_start = load_average()
    cold, warm = compile_times()
    ref = load_reference()
    mean_value_coordinates_fast(np.zeros((2, 3)), *icosphere_cage(0))    # compiled code in
    print(f"software: Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__} "
          f"(threading layer {numba.threading_layer()}, NUMBA_NUM_THREADS "
          f"{numba.config.NUMBA_NUM_THREADS}), OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    print(f"load average at start: {load_at_start}" + ("   [--quick: fewer points]" if quick else ""))
    print()
    print(f"numba compile time (empty cache, child process): {cold[1]:.2f} s; "
          f"loading it from the cache instead: {warm[1]:.2f} s "
          f"(import of cagelab.fast.mvc: {cold[0]:.2f} s)")
    print()

    cases = []
    V, F = icosphere_cage(3)
    P = ball_points(n_ico, 0.95 * icosphere_inradius(3), seed=0)
    cases.append((f"icosphere {len(F)} tri, inside", P, V, F, n_ico_listing))
    ant_note = None
    try:
        from cagelab.geometry.meshes import load_cage, load_mesh
        Va, _ = load_mesh("ant")
        Vc, Fc = load_cage("ant")
        cases.append((f"ant cage {len(Fc)} tri, ant verts", Va, Vc, Fc, n_ant_listing))
    except ImportError as error:
        ant_note = f"ant: skipped (cagelab.geometry.meshes not available: {error})"
    except Exception as error:                     # the mesh library is still being written
        ant_note = f"ant: skipped ({type(error).__name__}: {error})"

    header = f"{'case':<30} {'method':<27} {'points':>7} {'pairs':>11} {'time [s]':>9} {'M pairs/s':>10}"
    print(header)
    print("-" * len(header))
    summaries = []
    for name, P, V, F, n_listing in cases:
        rows, check = measure_case(name, P, V, F, n_listing, ref, quick)
        rate = {}
        for case, method, n, pairs, seconds in rows:
            rate[method] = pairs / seconds
            print(f"{case:<30} {method:<27} {n:>7,} {pairs:>11,} {seconds:>9.3f} {pairs / seconds / 1e6:>10.3f}")
        best_fast = max(v for k, v in rate.items() if k.startswith("(c)"))
        fast1 = rate["(c) numba fast, 1 thread"]
        summaries.append(
            f"{name}: fast/numpy {fast1 / rate['(b) numpy reference']:.1f}x (1 thread), "
            f"{best_fast / rate['(b) numpy reference']:.1f}x (best); "
            f"fast/listing {best_fast / rate['(a) listing port, Python']:.0f}x; "
            f"2 threads/1 thread {rate.get('(c) numba fast, 2 threads', fast1) / fast1:.2f}; "
            f"max|fast - reference| {check['fast - reference']:.1e}, threads 1 == 2 bitwise: "
            f"{check['threads 1 == 2']}, max|listing - reference| {check['listing - reference']:.1e}")
    if ant_note:
        print(f"{'ant':<30} {ant_note}")
    print()
    for line in summaries:
        print(line)
    print()

    print(f"peak memory, {n_memory:,} points inside a 9 x 9 x 9 grid box cage (child processes):")
    for which in ("reference", "fast"):
        result = json.loads(run_child(MEMORY_CHILD, which, n_memory, ROOT / "solutions" / "mvc.py"))
        label = "(b) numpy reference" if which == "reference" else "(c) numba fast, default threads"
        print(f"  {label:<32} m {result['m']}, t {result['t']}: peak RSS {result['peak_mb']:7.0f} MB "
              f"(output W {result['output_mb']:.0f} MB, RSS before the call {result['before_mb']:.0f} MB), "
              f"{result['seconds']:.1f} s = {result['n'] * result['t'] / result['seconds'] / 1e6:.2f} M pairs/s")
    print()
    print(f"load average at end: {load_average()}")


if __name__ == "__main__":
    main()
