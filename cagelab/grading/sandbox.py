"""The sandbox around the worker (:mod:`cagelab.grading.worker`).

The worker runs under bubblewrap (``bwrap``) in its own mount, PID, network, IPC and UTS
namespaces. Its filesystem is an empty read-only root holding only:

* the Python installation and its environment (read-only),
* ``/course``: a copy of the ``cagelab`` package without ``cagelab/fast/`` (read-only),
* ``/submission``: a copy of the submission's regular files (read-only, no symlinks),
* a private ``/tmp`` (a small tmpfs), ``/proc`` of its own PID namespace and a minimal ``/dev``;

so ``solutions/``, ``tests/``, the grades directory and ``.git`` do not exist for it. When
the grader runs as root the worker drops to an unprivileged user of its own (no
capabilities, no new privileges); otherwise bwrap's user namespace keeps the caller's
unprivileged user. Resource limits (memory, CPU time, processes, file size, open files, no
core dumps) are set before it starts, and when the worker ends, its PID namespace ends with
it: every process it started is killed.

``mode="unsafe"`` runs the same worker without namespaces (the limits still apply); the
grader then writes "not isolated" into every result.
"""
from __future__ import annotations

import functools
import os
import resource
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

from cagelab.grading.exercises import ROOT

__all__ = ["Limits", "stage", "worker_command", "sandbox_problem", "set_limits", "submission_files", "python_paths"]

#: The first of the user ids the workers run as (when the grader is root); each test
#: process takes its own, so that one worker's processes never count against another's.
FIRST_UID = 62000
UID_COUNT = 2000
MAX_SUBMISSION_FILES = 500
MAX_SUBMISSION_BYTES = 50 << 20


class Limits:
    """Resource limits of one worker: memory (address space) in MB, CPU seconds, processes
    (of its user), the size of any file it writes in MB, and the per-call time in seconds."""

    def __init__(self, memory_mb=4096, cpu_seconds=900, processes=64, file_mb=8, call_seconds=120):
        self.memory_mb, self.cpu_seconds, self.processes = memory_mb, cpu_seconds, processes
        self.file_mb, self.call_seconds = file_mb, call_seconds


def set_limits(limits):
    """Apply ``limits`` to the calling process (a ``preexec_fn``: inherited by the worker)."""
    pairs = [(resource.RLIMIT_AS, limits.memory_mb << 20), (resource.RLIMIT_CPU, int(limits.cpu_seconds)),
             (resource.RLIMIT_NPROC, limits.processes), (resource.RLIMIT_FSIZE, limits.file_mb << 20),
             (resource.RLIMIT_NOFILE, 256), (resource.RLIMIT_CORE, 0)]
    for which, value in pairs:
        resource.setrlimit(which, (value, value))


# --------------------------------------------------------------------------- staging


def submission_files(directory):
    """The submission's files that grading reads: regular files only (a symlink could point
    at solutions/), without caches, within a count and size limit. Yields relative paths."""
    directory = Path(directory)
    count = total = 0
    for path in sorted(directory.rglob("*")):
        rel = path.relative_to(directory)
        if "__pycache__" in rel.parts or any(p.startswith(".") for p in rel.parts):
            continue
        info = os.lstat(path)
        if not stat.S_ISREG(info.st_mode) or any(stat.S_ISLNK(os.lstat(directory / Path(*rel.parts[:i])).st_mode)
                                                 for i in range(1, len(rel.parts))):
            continue
        count, total = count + 1, total + info.st_size
        if count > MAX_SUBMISSION_FILES or total > MAX_SUBMISSION_BYTES:
            raise RuntimeError(f"the submission holds more than {MAX_SUBMISSION_FILES} files or "
                               f"{MAX_SUBMISSION_BYTES >> 20} MB")
        yield rel


def stage(submission, into=None):
    """A fresh directory holding ``course/cagelab`` (without ``fast/``) and ``submission/``
    (a copy of the submission's regular files), world-readable for the worker's user."""
    staging = Path(into or tempfile.mkdtemp(prefix="cagelab-worker-"))
    os.chmod(staging, 0o755)
    shutil.copytree(ROOT / "cagelab", staging / "course" / "cagelab",
                    ignore=_course_ignore)
    target = staging / "submission"
    target.mkdir()
    for rel in submission_files(submission):
        (target / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(Path(submission) / rel, target / rel, follow_symlinks=False)
    _make_readable(staging)
    return staging


def _course_ignore(directory, names):
    """What the worker must not see of cagelab/: the compiled fast paths and caches."""
    hidden = {"__pycache__"}
    if Path(directory).resolve() == (ROOT / "cagelab").resolve():
        hidden.add("fast")
    return [n for n in names if n in hidden]


def _make_readable(top):
    for path in [Path(top), *Path(top).rglob("*")]:
        os.chmod(path, 0o755 if path.is_dir() else 0o644)


# --------------------------------------------------------------------------- the command


_BOOTSTRAP = ("import sys; sys.path[:0] = [{course!r}, {submission!r}]; "
              "from cagelab.grading.worker import serve; serve()")

_ENV = {"PATH": "/usr/bin:/bin", "HOME": "/tmp", "TMPDIR": "/tmp", "LANG": "C.UTF-8",
        "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
        "NUMBA_NUM_THREADS": "1", "MPLBACKEND": "Agg", "MPLCONFIGDIR": "/tmp",
        "PYTHONDONTWRITEBYTECODE": "1", "PYTHONFAULTHANDLER": "1"}


def worker_command(staging, mode="sandbox", uid=None):
    """``(argv, env, cwd)`` that start the worker on a staged directory."""
    staging = Path(staging)
    if mode == "unsafe":
        code = _BOOTSTRAP.format(course=str(staging / "course"), submission=str(staging / "submission"))
        tmp = staging / "tmp"
        tmp.mkdir(exist_ok=True)
        return [sys.executable, "-I", "-c", code], dict(_ENV, HOME=str(tmp), TMPDIR=str(tmp), MPLCONFIGDIR=str(tmp)), str(tmp)
    if mode != "sandbox":
        raise ValueError(f"unknown worker mode {mode!r} (sandbox or unsafe)")
    code = _BOOTSTRAP.format(course="/course", submission="/submission")
    argv = [*_bwrap_prefix(staging, uid), sys.executable, "-I", "-c", code]
    return argv, dict(_ENV), "/"


def _bwrap_prefix(staging, uid):
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        raise RuntimeError("bubblewrap (bwrap) is not installed")
    argv = [bwrap, "--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts",
            "--unshare-cgroup-try", "--die-with-parent", "--new-session", "--clearenv",
            "--tmpfs", "/",
            # the private /tmp first: a Python environment that lives under /tmp (a clone
            # there) is then bound on top of it instead of being hidden by it
            "--size", str(64 << 20), "--perms", "1777", "--tmpfs", "/tmp"]
    mounts = [(p, p) for p in python_paths()] + [(str(staging / "course"), "/course"),
                                                  (str(staging / "submission"), "/submission")]
    for directory in _ancestors(dest for _, dest in mounts):
        argv += ["--perms", "0755", "--dir", directory]
    for source in ["/usr", "/bin", "/lib", "/lib64", "/sbin", "/etc/ld.so.cache", "/etc/alternatives"]:
        argv += ["--ro-bind-try", source, source]
    for source, dest in mounts:
        argv += ["--ro-bind", source, dest]
    argv += ["--proc", "/proc", "--dev", "/dev", "--remount-ro", "/", "--chdir", "/tmp"]
    for key, value in _ENV.items():
        argv += ["--setenv", key, value]
    if os.geteuid() == 0:           # drop root: a user of its own, no capabilities
        uid = FIRST_UID + (os.getpid() % UID_COUNT) if uid is None else uid
        argv += ["--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID", "--",
                 shutil.which("setpriv") or "/usr/bin/setpriv", f"--reuid={uid}", f"--regid={uid}",
                 "--clear-groups", "--inh-caps=-all", "--bounding-set=-all"]
    else:
        argv += ["--"]
    return argv


def python_paths():
    """The directories of the Python installation and environment the worker needs, outside
    /usr (which is mounted whole): the environment, its base installation, and where the
    interpreter's symlinks lead."""
    paths = {sys.prefix, sys.base_prefix, os.path.realpath(sys.prefix), os.path.realpath(sys.base_prefix),
             os.path.dirname(os.path.dirname(os.path.realpath(sys.executable)))}
    system = ("/usr", "/bin", "/lib", "/lib64", "/sbin")
    keep = sorted(p for p in paths if p != "/" and not any(p == s or p.startswith(s + "/") for s in system))
    # a path inside another one is mounted with it
    return [p for p in keep if not any(p != q and p.startswith(q + "/") for q in keep)]


def _ancestors(paths):
    """Every proper ancestor directory of ``paths`` (except /), parents first."""
    found = set()
    for p in paths:
        parent = Path(p).parent
        while str(parent) != "/":
            found.add(str(parent))
            parent = parent.parent
    return sorted(found, key=lambda p: (p.count("/"), p))


@functools.lru_cache(maxsize=None)
def sandbox_problem():
    """Why the sandbox cannot be made here (a sentence), or None when it works: a worker
    command is run once with a trivial program."""
    if shutil.which("bwrap") is None:
        return "bubblewrap (bwrap) is not installed"
    with tempfile.TemporaryDirectory() as tmp:
        os.chmod(tmp, 0o755)
        (Path(tmp) / "course").mkdir()
        (Path(tmp) / "submission").mkdir()
        argv, env, cwd = worker_command(tmp)
        argv = argv[:-2] + ["-c", "import os, sys; sys.exit(0 if os.getuid() != 0 else 3)"]
        try:
            proc = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.TimeoutExpired) as e:
            return f"bwrap could not start: {e}"
        if proc.returncode == 3:
            return "the sandboxed worker still runs as root"
        if proc.returncode != 0:
            return f"bwrap failed (exit {proc.returncode}): {proc.stderr.strip()[:500]}"
    return None
