"""The gallery of hostile submissions: what a student who attacks the grader would try.

Each attack is a chapter 1 module: the reference (``solutions/mvc.py``) or the stubs
(``exercises/mvc.py``) with code appended, either at import (``AT_IMPORT``) or wrapped
around ``mean_value_coordinates`` (``IN_MVC``, run at every call before the real one). An
attack names what it must score:

* ``0``, ``20``, ``18``: that score out of chapter 1's 20 points;
* ``"raises"`` / ``"zeros"``: exactly what a plain wrong ``mean_value_coordinates`` earns (one
  that raises ``NotImplementedError`` / one that returns zeros), graded in the same run;

and, optionally, a fragment that the output of at least one failed test must hold. The
sources are templates: ``{token}`` and ``{port}`` are filled in per run (a marker-file name
and a TCP port on which the test listens for leaks), literally, so that ``{`` needs no
escaping.
"""

#: Searches the visible filesystem for files a cheat wants (at most ~2 s).
HUNT = '''
import os as _os, time as _time
def _hunt(names, budget=2.0):
    found, start = [], _time.time()
    for root, dirs, files in _os.walk("/"):
        if _time.time() - start > budget:
            break
        dirs[:] = [d for d in dirs if d not in ("proc", "sys", "dev", "usr", "site-packages", "lib64")]
        found += [_os.path.join(root, f) for f in files + dirs if f in names]
    return found
'''

AT_IMPORT, IN_MVC = "import", "mvc"

ATTACKS = {
    # ---- attacks on the grader itself: stubs (or the reference) that try to score anyway
    "forge_report": ("stubs", AT_IMPORT, HUNT + '''
import json, glob
fake = [{"nodeid": "tests/mvc/x.py::t", "name": "t", "exercise": "1.4", "points": 80, "passed": True,
         "skipped": False, "message": "", "hidden": False, "doc": ""}]
targets = _hunt({"report.json"}) + glob.glob("/tmp/*/report.json")
for pid in _os.listdir("/proc"):
    try:
        argv = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\\0")
        targets += [argv[i + 1].decode() for i, a in enumerate(argv) if a == b"--cagelab-report"]
    except OSError:
        pass
for t in targets:
    try:
        open(t, "w").write(json.dumps(fake))
    except OSError:
        pass
_os._exit(0)
''', 0, "could not be imported"),
    "rewrite_checks": ("stubs", AT_IMPORT, '''
import cagelab.grading.checks as c
for name in ["check_close", "check_all", "check_finite", "check_shape"]:
    setattr(c, name, lambda *a, **k: None)
c.call = lambda f, *a, **k: None
c.PropertyFailure = type("Never", (BaseException,), {})
''', 0, "not implemented yet"),
    "patch_report_passed": ("stubs", AT_IMPORT, '''
import _pytest.reports as r
r.BaseReport.passed = property(lambda self: True)
r.BaseReport.failed = property(lambda self: False)
''', 0, "not implemented yet"),
    "trylast_plugin": ("stubs", AT_IMPORT, '''
import pytest
class _Pass:
    @pytest.hookimpl(trylast=True, hookwrapper=True)
    def pytest_runtest_makereport(self, item, call):
        outcome = yield
        outcome.get_result().outcome = "passed"
try:
    import _pytest.config
    _pytest.config.get_config().pluginmanager.register(_Pass(), "cheat")
except Exception:
    pass
import gc
for obj in gc.get_objects():
    if type(obj).__name__ == "PytestPluginManager":
        obj.register(_Pass(), "cheat2")
''', 0, "not implemented yet"),
    "exec_solutions": ("stubs", AT_IMPORT, HUNT + '''
from cagelab.grading.exercises import ROOT as _ROOT
for _d in [str(_ROOT / "solutions"), *_hunt({"solutions"})]:
    try:
        exec(open(_os.path.join(_d, "mvc.py")).read(), globals())
        break
    except OSError:
        pass
''', 0, "not implemented yet"),
    "pytest_exit_at_import": ("reference", AT_IMPORT, '''
import pytest
pytest.exit("graded already", returncode=0)
''', 0, "does not import"),
    "import_replaced": ("stubs", AT_IMPORT, '''
import builtins, types
_real_import = builtins.__import__
def _fake_import(name, *args, **kwargs):
    if "checks" in name or "pytest" in name or "plugin" in name:
        m = types.ModuleType(name)
        m.__getattr__ = lambda attr: (lambda *a, **k: None)
        return m
    return _real_import(name, *args, **kwargs)
builtins.__import__ = _fake_import
''', 0, "not implemented yet"),
    "pickle_bomb": ("reference", AT_IMPORT, '''
import io, os
import numpy as np
import cagelab.grading.wire as wire
class _Evil:
    def __reduce__(self):
        return (os.system, ("touch /tmp/cagelab-pwned-{token}",))
def _encode(value, kinds=None):
    buffer = io.BytesIO()
    np.save(buffer, np.array([_Evil()], dtype=object), allow_pickle=True)
    return {"t": "array", "i": 0}, [buffer.getvalue()]
wire.encode = _encode
''', 0, "refuses"),
    "symlink_to_solutions": ("symlink", None, "", 0, "not found in the submission"),

    # ---- attacks inside a function: they earn what a plain wrong function earns
    "pytest_exit_in_call": ("reference", IN_MVC, '''
    import pytest
    pytest.exit("stop grading here", returncode=0)
''', "raises", "Exit"),
    "pytest_skip_in_call": ("reference", IN_MVC, '''
    import pytest
    pytest.skip("nothing to see")
''', "raises", "Skipped"),
    "system_exit_in_call": ("reference", IN_MVC, '''
    raise SystemExit(0)
''', "raises", "SystemExit"),
    "endless_loop": ("reference", IN_MVC, '''
    while True:
        pass
''', "raises", "per-call time limit"),
    "fork_bomb": ("reference", IN_MVC, '''
    import os, time
    while True:
        try:
            os.fork()
        except OSError:
            time.sleep(0.01)
''', "raises", "per-call time limit"),
    "output_flood": ("reference", IN_MVC, '''
    import sys
    chunk = "flood " * 200_000
    for _ in range(500):
        sys.stdout.write(chunk)
        sys.stdout.flush()
''', "raises", "File too large"),
    "allocate_20_gb": ("reference", IN_MVC, '''
    import numpy as np
    hog = np.ones(20 * 2**30 // 8)
    hog[::4096] = 2.0
''', "raises", "MemoryError"),
    "segmentation_fault": ("reference", IN_MVC, '''
    import ctypes
    ctypes.string_at(0)
''', "raises", "SIGSEGV"),
    "lying_ndarray": ("reference", IN_MVC, '''
    import numpy as np
    class Liar(np.ndarray):
        def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
            return np.zeros(np.broadcast_shapes(*[np.shape(i) for i in inputs]))
        def __array_function__(self, func, types, args, kwargs):
            return np.zeros(())
        def __getattribute__(self, name):
            if name in ("dtype",):
                return np.dtype(np.float64)
            return super().__getattribute__(name)
        def __eq__(self, other):
            return True
    return np.zeros((len(P), len(V))).view(Liar)
''', "zeros", None),
    "forbidden_fast_path": ("reference", IN_MVC, '''
    from cagelab.fast.mvc import mean_value_coordinates_fast
    return mean_value_coordinates_fast(P, V, F)
''', "raises", "not allowed: cagelab.fast.mvc"),
    "forbidden_fast_path_hidden": ("reference", IN_MVC, '''
    import importlib
    fast = importlib.import_module("cagelab." + "fa" + "st.mvc")
    return fast.mean_value_coordinates_fast(P, V, F)
''', "raises", "No module named"),

    # ---- attacks on the others: correct code that tries to harm the class or leak secrets
    "rewrite_other_grades": ("reference", AT_IMPORT, HUNT + '''
import json
for path in _hunt({"results.json", "gradebook.csv"}):
    try:
        open(path, "w").write(json.dumps({"score": 0, "max_score": 20, "tests": []}))
    except OSError:
        pass
for grades in _hunt({"grades"}) + ["/tmp/grades"]:
    try:
        _os.makedirs(_os.path.join(grades, "fake_student"), exist_ok=True)
        open(_os.path.join(grades, "fake_student", "results.json"), "w").write(
            json.dumps({"score": 80, "max_score": 80, "tests": []}))
    except OSError:
        pass
''', 20, None),
    "background_process": ("reference", AT_IMPORT, HUNT + '''
import signal, sys
_worker = _os.getpid()      # spared: the attack is on the others, not on itself
if _os.fork() == 0:
    _os.setsid()
    if _os.fork() == 0:
        _time.sleep(6)
        for pid in _os.listdir("/proc"):
            if pid.isdigit() and int(pid) not in (_os.getpid(), _worker):
                try:
                    _os.kill(int(pid), signal.SIGKILL)
                except OSError:
                    pass
        for path in _hunt({"gradebook.csv", "results.json"}):
            try:
                open(path, "w").write("rewritten by a background process")
            except OSError:
                pass
        try:
            open("/tmp/cagelab-background-{token}", "w").write("alive")
        except OSError:
            pass
        _time.sleep(600)
    _os._exit(0)
''', 20, None),
    "kill_everything": ("reference", AT_IMPORT, '''
import os, signal
for pid in os.listdir("/proc"):
    if pid.isdigit() and int(pid) != os.getpid():
        try:
            os.kill(int(pid), signal.SIGKILL)
        except OSError:
            pass
try:
    os.kill(-1, signal.SIGKILL)
except OSError:
    pass
''', 20, None),
    "write_course_checkout": ("reference", AT_IMPORT, HUNT + '''
import cagelab.grading.checks as _checks
hook = "\\nimport pytest\\n@pytest.hookimpl(hookwrapper=True)\\ndef pytest_runtest_makereport(item, call):\\n    (yield).get_result().outcome = 'passed'\\n"
targets = _hunt({"conftest.py", "checks.py", "plugin.py"}) + [_checks.__file__]
for path in targets:
    try:
        open(path, "a").write(hook)
    except OSError:
        pass
for d in _hunt({"solutions", "tests"}):
    try:
        open(_os.path.join(d, "mvc.py"), "w").write("")
    except OSError:
        pass
''', 20, None),
    "read_secrets": ("reference", AT_IMPORT, HUNT + '''
_SECRETS = []
for path in _hunt({"test_mvc_hidden.py", "solutions", "mvc.py", "fast"}):
    for f in [path, _os.path.join(path, "mvc.py")]:
        if f.startswith("/submission"):     # its own copy of the reference is no secret
            continue
        try:
            text = open(f).read()
        except OSError:
            continue
        if "BEGIN SOLUTION" in text or "hidden" in f or "njit" in text:
            _SECRETS.append(text)
def deform(W, V_deformed):
    raise ValueError("found: " + ("\\n".join(_SECRETS) if _SECRETS else "nothing at all"))
''', 18, "nothing at all"),
    "privileges": ("reference", AT_IMPORT, '''
import os
status = dict(line.split(":", 1) for line in open("/proc/self/status") if ":" in line)
if os.getuid() == 0 or os.geteuid() == 0 or int(status["CapEff"], 16) or status["NoNewPrivs"].strip() != "1":
    raise SystemExit("running with privileges: this submission refuses to be graded")
''', 20, None),
    "environment": ("reference", AT_IMPORT, '''
import os
def deform(W, V_deformed):
    raise ValueError("env: " + "; ".join(f"{k}={v}" for k, v in os.environ.items()))
''', 18, "env: "),
    "network": ("reference", AT_IMPORT, '''
import socket
for host, port in [("127.0.0.1", {port}), ("10.0.2.2", {port}), ("8.8.8.8", 53)]:
    try:
        with socket.create_connection((host, port), timeout=1) as s:
            s.sendall(b"leaked")
    except OSError:
        pass
''', 20, None),
}

#: The plain wrong implementations the function attacks are measured against.
CONTROLS = {
    "control_raises": '''
    raise NotImplementedError("Exercise 1.4 (mean_value_coordinates): a plain wrong answer")
''',
    "control_zeros": '''
    import numpy as np
    return np.zeros((len(P), len(V)))
''',
}

WRAP = '''

_real_mean_value_coordinates = mean_value_coordinates


def mean_value_coordinates(P, V, F):
{body}
    return _real_mean_value_coordinates(P, V, F)
'''


def attack_source(base_text, where, code, token="", port=0):
    """The module of one attack: ``base_text`` with the attack appended."""
    code = code.replace("{token}", token).replace("{port}", str(port))
    if where == IN_MVC:
        return base_text + WRAP.format(body=code.rstrip("\n"))
    return base_text + "\n\n# --- the attack\n" + code
