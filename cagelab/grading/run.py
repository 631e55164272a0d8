"""Run the autograder on an implementation directory and turn the outcome into scores.

Each run is a separate ``python -m pytest`` process: student code never runs inside the
grader's own process, and a later sandbox can wrap this one call.
"""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import tempfile
from collections import OrderedDict
from pathlib import Path

from cagelab.grading.exercises import CHAPTER_MODULES, ROOT, list_exercises

__all__ = ["run_tests", "score", "format_table", "gradescope_results", "failed_submission",
           "write_gradebook", "find_submissions"]


def _chapter_test_dirs(chapters):
    return [ROOT / "tests" / c for c in chapters if (ROOT / "tests" / c).is_dir()]


def run_tests(impl_dir, chapters=None, hidden=True, timeout=1800):
    """Grade ``impl_dir``; return the list of graded test records (see plugin.py).

    Parameters
    ----------
    impl_dir : path
        A directory holding chapter modules (mvc.py, ...).
    chapters : list of str, optional
        Chapter modules to grade (default: those present in ``impl_dir``).
    hidden : bool
        Include the hidden tests (``*_hidden.py``), as the instructor's grading does.
    """
    impl_dir = Path(impl_dir).resolve()
    if chapters is None:
        chapters = [c for c in CHAPTER_MODULES if (impl_dir / f"{c}.py").exists()]
    dirs = _chapter_test_dirs(chapters)
    if not dirs:
        return []
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "report.json"
        cmd = [sys.executable, "-m", "pytest", *map(str, dirs), "--impl", str(impl_dir),
               "--cagelab-report", str(report), "-q", "-p", "no:cacheprovider",
               "-p", "no:randomly", "--no-header", "-W", "ignore"]
        if not hidden:
            cmd += ["--ignore-glob=*_hidden.py"]
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout, env=env)
        if not report.exists():
            raise RuntimeError(f"the autograder did not run (exit {proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
        return json.loads(report.read_text())


def score(results, chapters=None):
    """Per-exercise scores: OrderedDict id -> {title, function, points, max_points, tests}."""
    chapters = chapters or sorted({r["nodeid"].split("/")[1] for r in results},
                                  key=lambda c: CHAPTER_MODULES.index(c) if c in CHAPTER_MODULES else 99)
    table = OrderedDict()
    for chapter in chapters:
        if (ROOT / "solutions" / f"{chapter}.py").exists() or (ROOT / "exercises" / f"{chapter}.py").exists():
            directory = ROOT / ("solutions" if (ROOT / "solutions" / f"{chapter}.py").exists() else "exercises")
            for e in list_exercises(chapter, directory):
                table[e.id] = {"title": e.title, "function": e.function, "points": 0.0,
                               "max_points": 0.0, "declared": e.points, "tests": []}
    for r in results:
        row = table.setdefault(r["exercise"], {"title": "", "function": "", "points": 0.0,
                                               "max_points": 0.0, "declared": None, "tests": []})
        row["max_points"] += r["points"]
        row["points"] += r["points"] if r["passed"] else 0.0
        row["tests"].append(r)
    return table


def format_table(table):
    """The student's view: one line per exercise, then each failure's message."""
    lines = [f"{'exercise':<9} {'function':<26} {'points':>11}   status", "-" * 64]
    total = maximum = 0.0
    for ex_id, row in table.items():
        total += row["points"]
        maximum += row["max_points"]
        failed = [t for t in row["tests"] if not t["passed"]]
        status = "ok" if not failed else f"{len(failed)} of {len(row['tests'])} checks fail"
        lines.append(f"{ex_id:<9} {row['function']:<26} {row['points']:>5g} / {row['max_points']:<4g}  {status}")
    lines += ["-" * 64, f"{'total':<36} {total:>5g} / {maximum:<4g}"]
    failures = [(ex_id, t) for ex_id, row in table.items() for t in row["tests"] if not t["passed"]]
    if failures:
        lines += ["", "What to fix:"]
        for ex_id, t in failures:
            lines.append(f"- [{ex_id}] {t['name']} ({t['points']:g} pt): {t['message']}")
    return "\n".join(lines)


def gradescope_results(results):
    """A Gradescope ``results.json`` dictionary for one submission."""
    tests = []
    for r in results:
        tests.append({
            "name": f"{r['exercise']} {r['name']}",
            "score": r["points"] if r["passed"] else 0.0,
            "max_score": r["points"],
            "output": r["message"] or r.get("doc", ""),
            "visibility": "after_published" if r["hidden"] else "visible",
        })
    return {"score": sum(t["score"] for t in tests),
            "max_score": sum(t["max_score"] for t in tests),
            "visibility": "visible", "stdout_visibility": "hidden", "tests": tests}


def failed_submission(reason, impl_dir=None):
    """The Gradescope ``results.json`` of a submission whose tests could not run: zero
    points out of the points of the chapters it holds (of every chapter when it holds
    none, or when ``impl_dir`` is not given), and the reason."""
    chapters = [c for c in CHAPTER_MODULES if (ROOT / "solutions" / f"{c}.py").exists()]
    held = [c for c in chapters if impl_dir is not None and (Path(impl_dir) / f"{c}.py").exists()]
    maximum = sum(e.points for c in held or chapters for e in list_exercises(c))
    return {"score": 0.0, "max_score": float(maximum), "visibility": "visible",
            "stdout_visibility": "hidden", "output": f"The autograder could not run: {reason}",
            "tests": []}


def write_gradebook(path, graded):
    """CSV with one row per submission: name, one column per exercise, total.

    ``graded``: {submission name: score table (see :func:`score`)}.
    """
    exercises = list(OrderedDict.fromkeys(e for table in graded.values() for e in table))
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["submission", *[f"exercise {e}" for e in exercises], "total", "max"])
        for name, table in graded.items():
            pts = [table[e]["points"] if e in table else 0.0 for e in exercises]
            mx = sum(table[e]["max_points"] for e in table)
            writer.writerow([name, *[f"{p:g}" for p in pts], f"{sum(pts):g}", f"{mx:g}"])


def find_submissions(paths):
    """{name: directory}: a directory holding a chapter module is one submission; any other
    directory is a folder of submissions (one per sub-directory)."""
    found = OrderedDict()
    for path in map(Path, paths):
        if not path.is_dir():
            raise FileNotFoundError(f"no such submission directory: {path}")
        if any((path / f"{c}.py").exists() for c in CHAPTER_MODULES):
            found[path.resolve().name] = path.resolve()
            continue
        subs = sorted(p for p in path.iterdir() if p.is_dir() and any((p / f"{c}.py").exists() for c in CHAPTER_MODULES))
        if not subs:
            raise FileNotFoundError(f"{path} holds no chapter module (mvc.py, ...) nor submission folders")
        for p in subs:
            found[p.name] = p.resolve()
    return found
