"""Throughput of the Green coordinates implementations, in one run.

    python benchmarks/bench_green.py [--quick]

Compares, in point-triangle pairs per second (one pair: one point's phi and psi terms of
one cage triangle),

(a) the lecture's C++ listing ported to Python (``benchmarks/green_listing.py``), on a
    subset of the points (it is slow), scaled to pairs per second,
(b) the numpy reference ``solutions/green.py``, on a subset of the points,
(c) the numba fast path ``cagelab.fast.green`` with 1 and with 2 threads, on all points,

for 20,000 points inside the 1,280-triangle icosphere cage and for the ant's vertices
inside the ant's cage. The goal is 13 M pairs/s on 2 threads (a compiled single-threaded
C++ implementation runs at about 6.7 M pairs/s on this machine). It also checks, in the
same run, that the fast path equals the reference on the common points and that 1 and 2
threads give the same bits.

Times are wall-clock times of one call, the best of a few for the fast path; the machine
may be shared, so the load average is printed before and after. ``--quick`` uses fewer
points (a smoke test of the script, not a measurement).
"""
from __future__ import annotations

import os

# Nothing measured calls BLAS, but idle OpenBLAS threads (woken by numpy at import) spin
# and compete with numba's threads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import importlib.util
import platform
import shlex
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import numba                                                      # noqa: E402

from cagelab import icosphere_cage, icosphere_inradius, load_cage, load_mesh   # noqa: E402
from cagelab.fast.green import green_coordinates_fast            # noqa: E402
from green_listing import listing_green                           # noqa: E402
from bench_mvc import ball_points, cpu_model, load_average, timed  # noqa: E402  (chapter 1's helpers)

GOAL = 13e6          # pairs/s on 2 threads (the issue)
CPP = 6.7e6          # pairs/s, a compiled single-threaded C++ code on this machine (the issue)


def load_reference():
    spec = importlib.util.spec_from_file_location("reference_green", ROOT / "solutions" / "green.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def measure_case(name, P, V, F, n_listing, n_reference, ref, quick):
    """Table rows (case, method, points, pairs, seconds) and the equality checks."""
    t = len(F)
    rows = []
    listing, time_listing = timed(lambda: listing_green(P[:n_listing], V, F))
    rows.append((name, "(a) listing port, Python", n_listing, n_listing * t, time_listing))
    reference, time_ref = timed(lambda: ref.green_coordinates(P[:n_reference], V, F))
    rows.append((name, "(b) numpy reference", n_reference, n_reference * t, time_ref))
    fast = {}
    for threads in (1, 2):
        if threads > numba.config.NUMBA_NUM_THREADS:
            continue
        fast[threads], seconds = timed(lambda: green_coordinates_fast(P, V, F, threads=threads),
                                       repeat=2 if quick else 3, min_time=0.5)
        rows.append((name, f"(c) numba fast, {threads} thread{'s' if threads > 1 else ''}", len(P),
                     len(P) * t, seconds))
    size = np.linalg.norm(V.max(0) - V.min(0))
    difference = lambda a, b: max(np.abs(a[0] - b[0][:len(a[0])]).max(),
                                  np.abs(a[1] - b[1][:len(a[1])]).max() / size)
    check = {
        "fast - reference": difference(reference, fast[1]),
        "threads 1 == 2": 2 not in fast or all(np.array_equal(a, b) for a, b in zip(fast[1], fast[2])),
        "listing - reference": difference(listing, reference),
    }
    return rows, check


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer points (a smoke test)")
    quick = parser.parse_args(argv).quick
    n_ico, n_ico_listing, n_ico_reference = (2_000, 10, 200) if quick else (20_000, 100, 2_000)

    print("Green coordinates: throughput")
    print(f"command : {shlex.join([sys.executable] + sys.argv)}")
    print(f"machine : nproc {os.cpu_count()}, {cpu_model()}, {platform.system()} {platform.release()}")
    load_at_start = load_average()
    ref = load_reference()
    start = time.perf_counter()
    green_coordinates_fast(np.zeros((2, 3)), *icosphere_cage(0))          # compile or load the cache
    first_call = time.perf_counter() - start
    print(f"software: Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__} "
          f"(threading layer {numba.threading_layer()}, NUMBA_NUM_THREADS {numba.config.NUMBA_NUM_THREADS}), "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    print(f"load average at start: {load_at_start}" + ("   [--quick: fewer points]" if quick else ""))
    print(f"first call of the fast path (compile, or load from numba's cache): {first_call:.2f} s")
    print()

    V, F = icosphere_cage(3)
    cases = [(f"icosphere {len(F)} tri, inside", ball_points(n_ico, 0.95 * icosphere_inradius(3), 0), V, F,
              n_ico_listing, n_ico_reference)]
    Va, _ = load_mesh("ant")
    Vc, Fc = load_cage("ant")
    cases.append((f"ant cage {len(Fc)} tri, ant verts", Va, Vc, Fc, 50 if quick else len(Va), len(Va)))

    header = f"{'case':<30} {'method':<27} {'points':>7} {'pairs':>11} {'time [s]':>9} {'M pairs/s':>10}"
    print(header)
    print("-" * len(header))
    summaries = []
    for name, P, V, F, n_listing, n_reference in cases:
        rows, check = measure_case(name, P, V, F, n_listing, n_reference, ref, quick)
        rate = {}
        for case, method, n, pairs, seconds in rows:
            rate[method] = pairs / seconds
            print(f"{case:<30} {method:<27} {n:>7,} {pairs:>11,} {seconds:>9.3f} {pairs / seconds / 1e6:>10.3f}")
        fast1 = rate["(c) numba fast, 1 thread"]
        fast2 = rate.get("(c) numba fast, 2 threads", fast1)
        summaries.append(
            f"{name}: fast {fast1 / 1e6:.1f} M pairs/s on 1 thread, {fast2 / 1e6:.1f} M on 2 threads "
            f"({fast2 / GOAL:.2f} x the goal of 13 M on 2 threads; the C++ code's 6.7 M on 1 thread: "
            f"{fast1 / CPP:.2f} x); fast/numpy {fast1 / rate['(b) numpy reference']:.0f}x (1 thread), "
            f"fast/listing {fast2 / rate['(a) listing port, Python']:.0f}x; 2 threads/1 thread {fast2 / fast1:.2f}; "
            f"max|fast - reference| {check['fast - reference']:.1e}, threads 1 == 2 bitwise: "
            f"{check['threads 1 == 2']}, max|listing - reference| {check['listing - reference']:.1e}")
    print()
    for line in summaries:
        print(line)
    print()
    print(f"load average at end: {load_average()}")


if __name__ == "__main__":
    main()
