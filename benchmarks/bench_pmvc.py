"""Speed and accuracy of positive mean value coordinates, in one run.

    python benchmarks/bench_pmvc.py [--quick]

Input: 30,000 points inside the ant's cage (``load_cage("ant")``, 102 vertices, 200
triangles): the ant's 486 vertices and interior points drawn uniformly in the cage's
bounding box and kept when their winding number is 1. It prints

(a) the time of the compiled fast path ``cagelab.fast.pmvc`` at the default resolution
    (32: 6144 rays per point) with 1 and 2 threads (best of a few calls),
(b) the time of the compiled MVC ``cagelab.fast.mvc`` on the same points and the PMVC/MVC
    time ratio (the paper's GPU approach gave 18.5 s / 13.5 s = 1.37),
(c) the error of the default resolution against a much finer one (128: 98,304 rays per
    point) on a subset of the points: largest, 99th percentile and median over the points
    of max_i |W_32[p, i] - W_128[p, i]|, and the same for resolutions 16, 48 and 64,
(d) the numpy reference ``solutions/pmvc.py`` on a few points, scaled to points per
    second, against the fast path,
(e) the compile time (fresh cache) or the time to load the compiled code,
(f) the corrected method (chapter 1's closed form minus the crossings after the first hit,
    ``corrected_positive_mean_value_coordinates_fast``) at its default resolution: its time
    with 1 and 2 threads and against the compiled MVC, and the worst error of it and of the
    cube map (default resolution) against a converged reference: the cube map at resolution
    512 (1.57 million rays per point) on a subset of the points, whose own convergence is
    shown by its distance to resolution 256; and the error of the corrected method at
    other resolutions,
(g) the exact method (no sampling: the front triangles minus the back triangles' shadows,
    clipped on the sphere, ``exact_positive_mean_value_coordinates_fast``): its time with
    1 and 2 threads and against the compiled MVC, its largest, 99th-percentile and median
    error against the same converged reference (which bounds the reference's own error
    too: the exact method's distance to resolutions 128, 256 and 512 is printed, and
    should fall with the resolution like the cube map's error), its properties, and how
    many points needed no clipping at all (no back triangle).

The machine may be shared: the load average is printed before and after, and every time
comes with the process's CPU time (on a busy machine, CPU time / threads is the better
estimate of the time on free cores). ``--quick`` uses
fewer points everywhere (a smoke test of the script, not a measurement).
"""
from __future__ import annotations

import os

# The measured work calls no BLAS; an idle OpenBLAS thread pool would only compete with
# numba's threads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import importlib.util
import platform
import shlex
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

import numba                                                   # noqa: E402

from cagelab.fast.mvc import mean_value_coordinates_fast       # noqa: E402
from cagelab.fast.pmvc import (CORRECTION_RESOLUTION, RESOLUTION,                # noqa: E402
                               corrected_positive_mean_value_coordinates_fast,
                               exact_positive_mean_value_coordinates_fast,
                               positive_mean_value_coordinates_fast)
from cagelab.geometry.inside import winding_number                    # noqa: E402
from cagelab.geometry.meshes import load_cage, load_mesh                # noqa: E402


def load_reference():
    """solutions/pmvc.py as a module (it is not a package; it imports solutions/mvc.py)."""
    if str(ROOT / "solutions") not in sys.path:
        sys.path.insert(0, str(ROOT / "solutions"))
    spec = importlib.util.spec_from_file_location("reference_pmvc", ROOT / "solutions" / "pmvc.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def ant_points(n, seed=0):
    """The ant's vertices, then interior points of its cage: (n, 3)."""
    V, F = load_cage("ant")
    ant, _ = load_mesh("ant")
    rng = np.random.default_rng(seed)
    chunks, count = [ant], len(ant)
    while count < n:
        X = rng.uniform(V.min(axis=0), V.max(axis=0), size=(2 * n, 3))
        X = X[winding_number(X, V, F) > 0.5]
        chunks.append(X)
        count += len(X)
    return np.vstack(chunks)[:n]


def timed(function, repeat=1):
    """(result, best wall-clock time of ``repeat`` calls, the process's CPU time of that
    call). On a shared machine the CPU time divided by the threads is what the wall-clock
    time would be if the cores were free."""
    best, cpu = np.inf, np.inf
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = function()
        elapsed = time.perf_counter() - start
        if elapsed < best:
            best, cpu = elapsed, time.process_time() - start_cpu
    return result, best, cpu


def error_summary(W, W_fine):
    per_point = np.abs(W - W_fine).max(axis=1)
    return per_point.max(), np.percentile(per_point, 99), np.median(per_point)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few points (a smoke test)")
    args = parser.parse_args()
    n = 2_000 if args.quick else 30_000
    n_error = 300 if args.quick else 3_000
    n_reference = 5 if args.quick else 40
    repeat = 1 if args.quick else 3

    print("command:", shlex.join([sys.executable, *sys.argv]))
    print(f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
          f"{os.cpu_count()} cores, numba threads {numba.get_num_threads()}")
    print("load average before:", " ".join(f"{x:.2f}" for x in os.getloadavg()))

    V, F = load_cage("ant")
    P = ant_points(n)
    print(f"input: {len(P)} points (the ant's 486 vertices + interior points) inside the ant's cage "
          f"({len(V)} vertices, {len(F)} triangles); default resolution {RESOLUTION} "
          f"({6 * RESOLUTION**2} rays per point)")

    _, first, _ = timed(lambda: positive_mean_value_coordinates_fast(P[:4], V, F))
    mean_value_coordinates_fast(P[:4], V, F)
    print(f"\n(e) first call (compile, or load from numba's cache): {first:.2f} s")

    print("\n(a) PMVC, compiled, default resolution")
    times, cpu = {}, {}
    for threads in (1, 2):
        _, times[threads], cpu[threads] = timed(
            lambda: positive_mean_value_coordinates_fast(P, V, F, threads=threads), repeat)
        print(f"    {threads} thread(s): {times[threads]:6.2f} s   {len(P) / times[threads]:9,.0f} points/s"
              f"   (CPU time {cpu[threads]:6.2f} s)")
    print(f"    target: {len(P)} points within 10 s on 2 cores -> "
          f"{'met' if times[2] <= 10 else 'NOT met'} ({times[2]:.2f} s wall-clock; CPU time / 2 = "
          f"{cpu[2] / 2:.2f} s)")

    print("\n(b) MVC, compiled (chapter 1), same points")
    _, t_mvc, cpu_mvc = timed(lambda: mean_value_coordinates_fast(P, V, F, threads=2), repeat)
    print(f"    2 threads: {t_mvc:6.2f} s   (CPU time {cpu_mvc:6.2f} s)")
    print(f"    PMVC / MVC time ratio: {times[2] / t_mvc:.1f} wall-clock, {cpu[2] / cpu_mvc:.1f} CPU time   "
          "(the paper's GPU approach: 18.5 / 13.5 = 1.37)")

    print(f"\n(c) error against resolution 128, on {n_error} of the points")
    Q = P[:: max(1, len(P) // n_error)][:n_error]
    W_fine = positive_mean_value_coordinates_fast(Q, V, F, resolution=128)
    for r in (16, RESOLUTION, 48, 64):
        worst, p99, median = error_summary(positive_mean_value_coordinates_fast(Q, V, F, resolution=r), W_fine)
        label = " (default)" if r == RESOLUTION else ""
        print(f"    resolution {r:3d}{label:10s}: largest {worst:.2e}, 99th percentile {p99:.2e}, "
              f"median {median:.2e}")

    print(f"\n(d) numpy reference (solutions/pmvc.py), default resolution, {n_reference} points")
    ref = load_reference()
    R = P[:n_reference]
    W_ref, t_ref, _ = timed(lambda: ref.positive_mean_value_coordinates(R, V, F))
    W_fast = positive_mean_value_coordinates_fast(R, V, F, threads=1)
    print(f"    reference: {n_reference / t_ref:9,.1f} points/s; fast path (1 thread) "
          f"{len(P) / times[1]:,.0f} points/s: {len(P) / times[1] / (n_reference / t_ref):,.0f}x")
    print(f"    largest difference between the two: {np.abs(W_ref - W_fast).max():.1e}")

    Q, W_512, W_256 = corrected_section(P, V, F, t_mvc, cpu_mvc, repeat, 60 if args.quick else 300)
    exact_section(P, V, F, t_mvc, cpu_mvc, repeat, Q, W_512, W_256)

    print("\nload average after:", " ".join(f"{x:.2f}" for x in os.getloadavg()))


def against_mvc(name, method, P, V, F, t_mvc, cpu_mvc, repeat):
    """Time ``method(P, V, F, threads=...)`` with 1 and 2 threads (after a call that
    compiles it or loads it) and print its ratio to MVC's wall-clock and CPU time."""
    method(P[:4], V, F)
    times, cpu = {}, {}
    for threads in (1, 2):
        _, times[threads], cpu[threads] = timed(lambda: method(P, V, F, threads=threads), repeat)
        print(f"    {threads} thread(s): {times[threads]:6.2f} s   (CPU time {cpu[threads]:6.2f} s)")
    print(f"    {name} / MVC time ratio: {times[2] / t_mvc:.1f} wall-clock, {cpu[2] / cpu_mvc:.1f} CPU time "
          f"(goal <= 3)")


def corrected_section(P, V, F, t_mvc, cpu_mvc, repeat, n_converged):
    """(f): the corrected method's time against MVC (``t_mvc``, ``cpu_mvc``: its wall-clock
    and CPU time with 2 threads) and its error against a converged reference."""
    print(f"\n(f) corrected PMVC (MVC minus the crossings after the first hit), compiled, "
          f"default resolution {CORRECTION_RESOLUTION}")
    against_mvc("corrected", corrected_positive_mean_value_coordinates_fast, P, V, F, t_mvc, cpu_mvc, repeat)
    Q = P[:: max(1, len(P) // n_converged)][:n_converged]
    W_512, t_512, _ = timed(lambda: positive_mean_value_coordinates_fast(Q, V, F, resolution=512))
    W_256 = positive_mean_value_coordinates_fast(Q, V, F, resolution=256)
    print(f"    converged reference: cube map at resolution 512 on {len(Q)} points ({t_512:.1f} s); "
          f"its distance to resolution 256: largest {np.abs(W_512 - W_256).max():.1e}, "
          f"median {np.median(np.abs(W_512 - W_256).max(axis=1)):.1e}")
    worst, p99, median = error_summary(positive_mean_value_coordinates_fast(Q, V, F), W_512)
    print(f"    cube map, resolution {RESOLUTION:3d} (default): largest {worst:.2e}, 99th percentile {p99:.2e}, "
          f"median {median:.2e}")
    for r in (16, 32, CORRECTION_RESOLUTION, 64):
        W = corrected_positive_mean_value_coordinates_fast(Q, V, F, resolution=r)
        worst, p99, median = error_summary(W, W_512)
        label = " (default)" if r == CORRECTION_RESOLUTION else ""
        print(f"    corrected, resolution {r:3d}{label:10s}: largest {worst:.2e}, 99th percentile {p99:.2e}, "
              f"median {median:.2e}")
    W = corrected_positive_mean_value_coordinates_fast(Q, V, F)
    M = mean_value_coordinates_fast(Q, V, F)
    print(f"    properties (default): min {W.min():.1e}, partition of unity {np.abs(W.sum(1) - 1).max():.1e}, "
          f"linear reproduction {np.abs(W @ V - Q).max():.1e}; MVC's min on these points {M.min():.2f}")
    return Q, W_512, W_256


def exact_section(P, V, F, t_mvc, cpu_mvc, repeat, Q, W_512, W_256):
    """(g): the exact method's time against MVC and its distance to the converged
    reference W_512 (and W_256) on the points Q."""
    print("\n(g) exact PMVC (front triangles minus the back triangles' shadows, clipped on the sphere; "
          "no sampling), compiled")
    against_mvc("exact", exact_positive_mean_value_coordinates_fast, P, V, F, t_mvc, cpu_mvc, repeat)
    W = exact_positive_mean_value_coordinates_fast(Q, V, F)
    worst, p99, median = error_summary(W, W_512)
    print(f"    against the converged reference (resolution 512, {len(Q)} points): largest {worst:.2e}, "
          f"99th percentile {p99:.2e}, median {median:.2e} (goal: largest <= 1e-4)")
    W_128 = positive_mean_value_coordinates_fast(Q, V, F, resolution=128)
    for r, W_r in ((128, W_128), (256, W_256), (512, W_512)):
        worst, p99, median = error_summary(W, W_r)
        print(f"    distance to the cube map at resolution {r:3d}: largest {worst:.2e}, 99th percentile {p99:.2e}, "
              f"median {median:.2e}")
    M = mean_value_coordinates_fast(Q, V, F)
    print(f"    properties: min {W.min():.1e}, partition of unity {np.abs(W.sum(1) - 1).max():.1e}, "
          f"linear reproduction {np.abs(W @ V - Q).max():.1e}; largest difference from MVC "
          f"{np.abs(W - M).max():.2e} (what is hidden)")


if __name__ == "__main__":
    main()
