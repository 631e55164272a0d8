"""pytest plugin of the autograder.

* ``--impl DIR`` chooses the implementation under test (default: the reference,
  ``solutions/``). Tests reach it only through the ``impl`` fixture: ``impl.mvc`` is the
  module ``DIR/mvc.py``. Keeping every test behind this fixture is what lets the grader
  run a submission in a separate process without touching the tests.
* ``@pytest.mark.exercise("1.2", points=1)`` makes a test graded.
* ``--cagelab-report FILE`` writes the graded outcomes as JSON for ``cagelab check/grade``.
* ``--cagelab-worker sandbox|unsafe`` (grading): ``impl`` becomes a proxy, and student code
  runs only in a worker process (sandboxed, or not with ``unsafe``), never in this one; see
  :mod:`cagelab.grading.remote`. Without it (``cagelab check``, the course's own tests) the
  implementation is imported here, for speed and real tracebacks.
* ``--cagelab-collect FILE`` (with ``--collect-only``) writes the graded tests that exist,
  so that the grader knows what should have run.
"""
from __future__ import annotations

import importlib
import json
import re
import shutil
import sys
from pathlib import Path

import pytest

from cagelab.grading.exercises import CHAPTER_MODULES, ROOT


def pytest_addoption(parser):
    group = parser.getgroup("cagelab")
    group.addoption("--impl", default=None, metavar="DIR",
                    help="implementation directory to test (default: solutions/)")
    group.addoption("--cagelab-report", default=None, metavar="FILE",
                    help="write graded test outcomes as JSON to FILE")
    group.addoption("--cagelab-collect", default=None, metavar="FILE",
                    help="write the graded tests collected as JSON to FILE")
    group.addoption("--cagelab-worker", default=None, choices=["sandbox", "unsafe"],
                    help="run the implementation in a worker process (sandboxed or not)")
    group.addoption("--cagelab-call-timeout", type=float, default=120.0, metavar="SECONDS",
                    help="time allowed for one call into the worker (default 120 s)")
    group.addoption("--cagelab-memory", type=int, default=4096, metavar="MB",
                    help="address-space limit of the worker (default 4096 MB)")


def pytest_configure(config):
    config.addinivalue_line("markers", "exercise(id, points): graded test of an exercise")
    config._cagelab_results = []


class Implementation:
    """The chapter modules of one directory, imported on first use (``impl.mvc``)."""

    def __init__(self, directory):
        self.directory = Path(directory).resolve()

    def __getattr__(self, module):
        if module not in CHAPTER_MODULES:
            raise AttributeError(module)
        path = self.directory / f"{module}.py"
        if not path.exists():
            pytest.fail(f"{module}.py not found in {self.directory}", pytrace=False)
        if sys.path[:1] != [str(self.directory)]:
            sys.path.insert(0, str(self.directory))
        loaded = sys.modules.get(module)
        if loaded is None or Path(getattr(loaded, "__file__", "")).resolve() != path:
            sys.modules.pop(module, None)
            loaded = importlib.import_module(module)
        setattr(self, module, loaded)
        return loaded

    def __repr__(self):
        return f"Implementation({str(self.directory)!r})"


@pytest.fixture(scope="session")
def impl(request):
    """The implementation under test (``--impl DIR``, default the reference, or exercises/
    in a student's copy); a proxy into the worker when grading (``--cagelab-worker``)."""
    config = request.config
    directory = config.getoption("--impl")
    if directory is None:       # the reference; a student's copy of the course has none
        directory = ROOT / "solutions" if (ROOT / "solutions").is_dir() else ROOT / "exercises"
    mode = config.getoption("--cagelab-worker")
    if mode is None:
        yield Implementation(directory)
        return
    from cagelab.grading.remote import RemoteImplementation
    from cagelab.grading.sandbox import Limits
    limits = Limits(memory_mb=config.getoption("--cagelab-memory"),
                    call_seconds=config.getoption("--cagelab-call-timeout"))
    remote = RemoteImplementation(directory, mode, limits)
    try:
        yield remote
    finally:
        remote.close()
        shutil.rmtree(remote.staging, ignore_errors=True)


def pytest_runtest_setup(item):
    """Tell the worker proxy which test runs (a failed call fails only the rest of its test;
    hidden tests get a worker of their own)."""
    if item.config.getoption("--cagelab-worker"):
        from cagelab.grading import remote
        remote.current_test[:] = [item.nodeid, _is_hidden(item)]


def _is_hidden(item):
    return "hidden" in Path(str(item.fspath)).stem


def _exercise(item):
    mark = item.get_closest_marker("exercise")
    if mark is None:
        return None
    ex = mark.args[0] if mark.args else mark.kwargs["id"]
    points = mark.kwargs.get("points", mark.args[1] if len(mark.args) > 1 else 1)
    return ex, points


def _message(report):
    """The failure's message, short: the exception line(s), not the traceback."""
    crash = getattr(report.longrepr, "reprcrash", None)
    if crash is not None:
        # "PropertyFailure: partition of unity fails ..." -> the sentence only
        message = re.sub(r"^[\w.]*(PropertyFailure|Failed|StudentError): ", "", crash.message)
        # hypothesis appends the test's call (its source's names): the student needs the values
        # already in the message, not the test's signature
        return re.split(r"\n(?:Failing test case|Falsifying example):", message)[0]
    return str(report.longrepr).strip().splitlines()[-1] if report.longrepr else ""


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    graded = _exercise(item)
    if graded is None:
        return
    # One record per test: a failure in setup or call wins over the later phases.
    if report.when == "setup" and report.passed:
        return
    if report.when == "teardown" and report.passed:
        return
    results = item.config._cagelab_results
    if any(r["nodeid"] == item.nodeid for r in results):
        return
    ex, points = graded
    results.append({
        "nodeid": item.nodeid,
        "name": item.name,
        "exercise": ex,
        "points": points,
        "passed": bool(report.passed and not getattr(report, "wasxfail", False)),
        "skipped": bool(report.skipped),
        "message": "" if report.passed else _message(report),
        "hidden": _is_hidden(item),
        "doc": _doc(item),
    })


def _doc(item):
    """The first line of a test's docstring (what it checks), or ""."""
    function = getattr(item, "function", None)
    doc = (getattr(function, "__doc__", None) or "").strip()
    return doc.splitlines()[0] if doc else ""


def pytest_collectreport(report):
    """Remember test files that cannot be loaded: their tests are missing from the listing."""
    if report.failed:
        crash = getattr(report.longrepr, "reprcrash", None)
        line = crash.message if crash is not None else str(report.longrepr).strip().splitlines()[-1]
        _COLLECT_ERRORS.append({"path": report.nodeid, "message": line.splitlines()[-1]})


_COLLECT_ERRORS = []


def pytest_collection_finish(session):
    """With ``--cagelab-collect``: every graded test that exists, whether it runs or not."""
    path = session.config.getoption("--cagelab-collect")
    if not path:
        return
    graded = []
    for item in session.items:
        mark = _exercise(item)
        if mark is not None:
            graded.append({"nodeid": item.nodeid, "name": item.name, "exercise": mark[0],
                           "points": mark[1], "hidden": _is_hidden(item), "doc": _doc(item)})
    Path(path).write_text(json.dumps({"tests": graded, "errors": _COLLECT_ERRORS}, indent=1))


def pytest_sessionfinish(session, exitstatus):
    path = session.config.getoption("--cagelab-report")
    if path:
        Path(path).write_text(json.dumps(session.config._cagelab_results, indent=1))
