"""Run the autograder on an implementation directory and turn the outcome into scores.

Each run is a separate ``python -m pytest`` process (the test process). When grading, that
process imports no student code: ``impl`` is a proxy into a sandboxed worker
(:mod:`cagelab.grading.remote`). The graded tests that should run are collected from the
test files beforehand, so that a run cut short cannot look complete.
"""
from __future__ import annotations

import csv
import functools
import io
import json
import os
import subprocess
import sys
import tempfile
from collections import OrderedDict
from pathlib import Path

from cagelab.grading.exercises import CHAPTER_MODULES, ROOT, list_exercises
from cagelab.grading.forbidden import charged_exercises
from cagelab.grading.sandbox import Limits

__all__ = ["run_tests", "grade_directory", "expected_tests", "collection_errors", "score", "format_table",
           "gradescope_results", "failed_submission", "write_gradebook", "find_submissions",
           "grade_submission", "write_atomically", "resumed_submission"]


def _chapter_test_dirs(chapters):
    return [ROOT / "tests" / c for c in chapters if (ROOT / "tests" / c).is_dir()]


def _pytest_command(dirs, hidden):
    cmd = [sys.executable, "-m", "pytest", *map(str, dirs), "-q", "-p", "no:cacheprovider",
           "-p", "no:randomly", "--no-header", "-W", "ignore",
           # a test file that cannot be imported (the student copy has no cagelab/fast/) costs
           # its own tests, not the whole run
           "--continue-on-collection-errors"]
    return cmd + ([] if hidden else ["--ignore-glob=*_hidden.py"])


def _environment():
    return dict(os.environ, PYTHONDONTWRITEBYTECODE="1")


@functools.lru_cache(maxsize=None)
def _collect(chapters, hidden):
    """The graded tests of ``chapters`` as collected from the test files (not from a run):
    the records a complete run must report."""
    dirs = _chapter_test_dirs(chapters)
    if not dirs:
        return (), ()
    with tempfile.TemporaryDirectory() as tmp:
        listing = Path(tmp) / "collected.json"
        proc = subprocess.run([*_pytest_command(dirs, hidden), "--collect-only", "--cagelab-collect",
                               str(listing)], cwd=ROOT, capture_output=True, text=True, env=_environment())
        if not listing.exists():
            raise RuntimeError(f"the graded tests could not be collected (exit {proc.returncode}):\n"
                               f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
        listed = json.loads(listing.read_text())
        return tuple(listed["tests"]), tuple(listed["errors"])


def expected_tests(chapters, hidden=True):
    """Records (passed False, no message) of every graded test of ``chapters``."""
    return [dict(r, passed=False, skipped=False, message="") for r in _collect(tuple(chapters), hidden)[0]]


def collection_errors(chapters, hidden=True):
    """``[{"path", "message"}]``: the test files of ``chapters`` that cannot be loaded."""
    return list(_collect(tuple(chapters), hidden)[1])


def run_tests(impl_dir, chapters=None, hidden=True, timeout=1800, worker=None, limits=None):
    """Grade ``impl_dir``; return the list of graded test records (see plugin.py).

    Parameters
    ----------
    impl_dir : path
        A directory holding chapter modules (mvc.py, ...).
    chapters : list of str, optional
        Chapter modules to grade (default: those present in ``impl_dir``).
    hidden : bool
        Include the hidden tests (``*_hidden.py``), as the instructor's grading does.
    worker : None, "sandbox" or "unsafe"
        None imports the implementation into the test process (``cagelab check``); otherwise
        it runs in a worker process, sandboxed or not (:mod:`cagelab.grading.sandbox`).
    limits : sandbox.Limits, optional
        The worker's resource and per-call time limits.
    """
    return grade_directory(impl_dir, chapters, hidden, timeout, worker, limits)["results"]


def grade_directory(impl_dir, chapters=None, hidden=True, timeout=1800, worker=None, limits=None):
    """``{"results": records, "reason": why the run was incomplete or ""}``.

    Every graded test collected from the chapters' files has a record: one the run did not
    report (the run was cut short, timed out or crashed) is failed with the reason.
    """
    impl_dir = Path(impl_dir).resolve()
    if chapters is None:
        chapters = [c for c in CHAPTER_MODULES if (impl_dir / f"{c}.py").exists()]
    dirs = _chapter_test_dirs(chapters)
    if not dirs:
        return {"results": [], "reason": ""}
    expected = expected_tests(chapters, hidden)
    reported, reason = _run_pytest(impl_dir, dirs, hidden, timeout, worker, limits)
    by_id = {r["nodeid"]: r for r in reported}
    results = []
    for record in expected:
        got = by_id.get(record["nodeid"])
        if got is None:
            why = reason or "the test run ended before this test"
            results.append(dict(record, message=f"this test did not run: {why}"))
        else:
            results.append(dict(record, passed=bool(got["passed"]), skipped=bool(got["skipped"]),
                                message=got["message"]))
    charges = forbidden_charges(impl_dir, chapters)
    results = [dict(r, passed=False, message=charges[r["exercise"]]) if r["exercise"] in charges else r
               for r in results]
    return {"results": results, "reason": reason}


def forbidden_charges(impl_dir, chapters):
    """{exercise id: message} of the exercises whose code uses a call its chapter forbids
    (see :mod:`cagelab.grading.forbidden`), read from the submission's regular files."""
    charges = {}
    for chapter in chapters:
        path = Path(impl_dir) / f"{chapter}.py"
        if path.is_symlink() or not path.is_file():
            continue
        source = path.read_text(errors="replace")
        charges.update(charged_exercises(chapter, source, _chapter_exercises(chapter)))
    return charges


def _chapter_exercises(chapter):
    """The chapter's exercises, from solutions/ (or exercises/ in a student's copy)."""
    directory = ROOT / "solutions" if (ROOT / "solutions" / f"{chapter}.py").exists() else ROOT / "exercises"
    return list_exercises(chapter, directory)


def _run_pytest(impl_dir, dirs, hidden, timeout, worker, limits):
    """``(records reported by the test process, reason it stopped early or "")``."""
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "report.json"
        cmd = [*_pytest_command(dirs, hidden), "--impl", str(impl_dir), "--cagelab-report", str(report)]
        if worker is not None:
            limits = limits or Limits()
            # plain asserts: a failure message never quotes the test's source
            cmd += ["--cagelab-worker", worker, "--assert=plain",
                    "--cagelab-call-timeout", str(limits.call_seconds),
                    "--cagelab-memory", str(limits.memory_mb)]
        try:
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                                  env=_environment())
        except subprocess.TimeoutExpired:
            return _read_report(report), f"the run was stopped after the time limit of {timeout:g} s"
        if not report.exists():
            if worker is None:
                raise RuntimeError(f"the autograder did not run (exit {proc.returncode}):\n"
                                   f"{proc.stdout}\n{proc.stderr}")
            return [], f"the test process ended without a report (exit {proc.returncode})"
        return _read_report(report), ""


def _read_report(path):
    try:
        records = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return []
    return records if isinstance(records, list) else []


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
        # one line per distinct message: a module that does not import is said once, not per test
        by_message = OrderedDict()
        for ex_id, t in failures:
            by_message.setdefault(t["message"], []).append((ex_id, t))
        for message, group in by_message.items():
            if len(group) == 1:
                ex_id, t = group[0]
                lines.append(f"- [{ex_id}] {t['name']} ({t['points']:g} pt): {message}")
            else:
                ids = ", ".join(OrderedDict.fromkeys(ex_id for ex_id, _ in group))
                points = sum(t["points"] for _, t in group)
                lines.append(f"- [{ids}] {len(group)} checks ({points:g} pt): {message}")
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


def grade_submission(directory, hidden=True, timeout=900, worker="sandbox", limits=None):
    """Grade one submission as an instructor does: ``(results.json payload, score table,
    reason)``, where ``reason`` says why the run was incomplete ("" when it was not).

    The payload is built here, in the grader, from the records of the expected tests; with
    ``worker="unsafe"`` it says "not isolated".
    """
    chapters = [c for c in CHAPTER_MODULES if (Path(directory) / f"{c}.py").exists()]
    try:
        graded = grade_directory(directory, chapters, hidden, timeout, worker, limits)
        results, reason = graded["results"], graded["reason"]
    except (RuntimeError, OSError) as e:        # e.g. a submission too large to stage
        reason = str(e)
        results = [dict(r, message=f"this test did not run: {reason}") for r in expected_tests(chapters, hidden)]
    payload = gradescope_results(results) if results else failed_submission(reason or "no graded test ran", directory)
    notes = []
    if reason:
        notes.append(f"The autograder could not run every test: {reason}")
    if worker == "unsafe":
        notes.append("not isolated: graded with --unsafe, student code ran without the sandbox")
    if notes:
        payload["output"] = "\n".join([*notes, payload.get("output", "")]).strip()
    payload["extra_data"] = {"chapters": chapters, "reason": "; ".join(notes)}
    return payload, score(results, chapters), "; ".join(notes)


def resumed_submission(payload):
    """``(score table, reason)`` of a submission graded by an earlier, interrupted run, from
    the results.json the grader wrote for it (see :func:`grade_submission`)."""
    extra = payload.get("extra_data") or {}
    records = [{"exercise": t["name"].split(" ", 1)[0], "name": t["name"].split(" ", 1)[-1],
                "points": t["max_score"], "passed": t["score"] == t["max_score"], "message": t["output"],
                "hidden": t["visibility"] != "visible"} for t in payload.get("tests", [])]
    return score(records, extra.get("chapters") or []), extra.get("reason", "")


def write_atomically(path, text):
    """Write ``text`` to ``path`` through a temporary file and a rename: a reader (or an
    interrupted run) sees the old file or the new one, never half of one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        os.fchmod(fd, 0o644)        # as readable as a file written the ordinary way
        with os.fdopen(fd, "w", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_gradebook(path, graded, reasons=None):
    """CSV with one row per submission: name, one column per exercise, total, max and the
    reason a submission's run was incomplete (empty when it was not).

    ``graded``: {submission name: score table (see :func:`score`)}; ``reasons``: {name: str}.
    """
    reasons = reasons or {}
    exercises = list(OrderedDict.fromkeys(e for table in graded.values() for e in table))
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["submission", *[f"exercise {e}" for e in exercises], "total", "max", "reason"])
    for name, table in graded.items():
        pts = [table[e]["points"] if e in table else 0.0 for e in exercises]
        mx = sum(table[e]["max_points"] for e in table)
        writer.writerow([name, *[f"{p:g}" for p in pts], f"{sum(pts):g}", f"{mx:g}", reasons.get(name, "")])
    write_atomically(path, buffer.getvalue())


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
