"""The test process's side of the worker: ``impl`` as a proxy.

``impl.mvc.mean_value_coordinates(P, V, F)`` sends the arguments to the worker (the only
process that runs student code, :mod:`cagelab.grading.worker`) and returns what comes back,
decoded and checked by :mod:`cagelab.grading.wire`; ``impl.mvc.SOME_CONSTANT`` is the plain
value the worker reported at import. A student exception is re-raised here as the same
whitelisted type (``CageError`` as the real class, so ``pytest.raises(CageError)`` keeps
working), anything else as :class:`StudentError`.

A call that does not return within the per-call limit, or a worker that dies, fails the
test that made it (``pytest.fail``, so no test's ``except Exception`` can swallow it); the
rest of that test fails at once with the same reason, and the next test gets a new worker.
A new worker is also started when the tests move between visible and hidden files, so no
state carries hidden inputs into a visible failure message.
"""
from __future__ import annotations

import builtins
import os
import re
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from cagelab.geometry.validate import CageError
from cagelab.grading import sandbox, wire
from cagelab.grading.exercises import CHAPTER_MODULES

__all__ = ["StudentError", "RemoteImplementation", "Worker", "current_test"]

_BUILTIN_ERRORS = ["NotImplementedError", "ValueError", "TypeError", "IndexError", "KeyError",
                   "ZeroDivisionError", "FloatingPointError", "OverflowError", "ArithmeticError",
                   "MemoryError", "RuntimeError", "AttributeError"]
#: Whitelisted exception names and the classes they are re-raised as.
EXCEPTIONS = {"CageError": CageError, "LinAlgError": np.linalg.LinAlgError,
              **{name: getattr(builtins, name) for name in _BUILTIN_ERRORS}}
STARTUP_SECONDS = 60
LOG_TAIL = 1500


class StudentError(Exception):
    """An exception of student code whose type is not whitelisted (its name and message)."""


#: The running test: (nodeid, hidden), set by the plugin before each test.
current_test = [None, False]


#: Calls of one function that may run out of time before later calls fail without running.
TIMEOUTS_BEFORE_GIVING_UP = 2


class Worker:
    """One worker process at a time for one staged submission, restarted when needed."""

    def __init__(self, staging, mode="sandbox", limits=None):
        self.staging, self.mode = Path(staging), mode
        self.limits = limits or sandbox.Limits()
        self.proc = None
        self.poisoned = None        # (nodeid, reason): the test whose call killed the worker
        self.hidden = None          # whether the running worker serves hidden tests
        self.modules = {}           # module -> its description (callables, constants)
        self.import_failures = {}   # module -> why it cannot be imported (for every test)
        self.timeouts = {}          # "module.function" -> how many calls of it ran out of time
        self.starts = 0

    # ----------------------------------------------------------------- life cycle

    def _start(self):
        argv, env, cwd = sandbox.worker_command(self.staging, self.mode)
        if self.starts:     # the last worker's log has been read: a flood must not pile up
            Path(self.log_path).unlink(missing_ok=True)
        log_path = self.staging / f"worker-{self.starts}.log"
        self.starts += 1
        self.log_path = log_path
        request_r, request_w = os.pipe()
        reply_r, reply_w = os.pipe()
        with open(log_path, "wb") as log:
            self.proc = subprocess.Popen(argv, stdin=request_r, stdout=reply_w, stderr=log, env=env,
                                         cwd=cwd, start_new_session=True, close_fds=True,
                                         preexec_fn=lambda: sandbox.set_limits(self.limits))
        os.close(request_r)
        os.close(reply_w)
        self.requests, self.replies = request_w, reply_r
        os.set_blocking(self.requests, False)
        os.set_blocking(self.replies, False)
        self.modules = {}
        reason = None
        try:
            header, _ = wire.receive(self.replies, deadline=time.monotonic() + STARTUP_SECONDS)
            if header.get("op") != "ready":
                reason = "it did not say it was ready"
        except (EOFError, TimeoutError, wire.WireError) as e:
            reason = self._death_reason(e)
        if reason:
            self.stop()
            pytest.fail(f"the grader's worker could not start: {reason}", pytrace=False)

    def stop(self):
        """Kill the worker and everything it started (its PID namespace ends with it)."""
        if self.proc is None:
            return
        for fd in (self.requests, self.replies):
            try:
                os.close(fd)
            except OSError:
                pass
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            pass
        self.proc = None

    def _ensure(self):
        """A running worker for the current test (a new one between visible and hidden)."""
        nodeid, hidden = current_test
        if self.poisoned and self.poisoned[0] == nodeid:
            pytest.fail(self.poisoned[1], pytrace=False)
        if self.proc is not None and (self.proc.poll() is not None or self.hidden != hidden):
            self.stop()
        if self.proc is None:
            self._start()
            self.hidden = hidden

    # ----------------------------------------------------------------- requests

    def request(self, header, value=None, what="the call"):
        """Send one request; return the decoded result or raise the student's exception."""
        self._ensure()
        deadline = time.monotonic() + self.limits.call_seconds
        # Failures are raised outside the except clauses: no chained context, so that a
        # replaying test (hypothesis) sees one and the same failure every time.
        problem = None
        try:
            wire.send(self.requests, header, value, kinds=wire.ARGUMENT_KINDS, deadline=deadline)
        except wire.WireError as e:     # the test's own arguments: a bug of the test, not the student's
            problem = f"the test passed {what} a value that cannot cross to the worker: {e}"
        except (TimeoutError, EOFError) as e:
            problem = f"the worker running {what} stopped reading: {self._death_reason(e)}"
        if problem:
            self._fail(problem)
        try:
            reply, result = wire.receive(self.replies, kinds=wire.RESULT_KINDS, deadline=deadline)
        except wire.WireError as e:
            problem = f"{what} returned data that the grader refuses: {e}"
        except TimeoutError:
            self.timeouts[what] = self.timeouts.get(what, 0) + 1
            problem = (f"{what} did not return within {self.limits.call_seconds:g} s (the per-call "
                       "time limit); the worker was stopped")
        except EOFError as e:
            problem = f"the worker running {what} died: {self._death_reason(e)}"
        if problem:
            self._fail(problem)
        if reply.get("ok") is True:
            return result
        raise _student_exception(reply)

    def _fail(self, reason):
        """Fail the current test (and the rest of it) and drop the worker."""
        self.stop()
        self.poisoned = (current_test[0], reason)
        pytest.fail(reason, pytrace=False)

    def _death_reason(self, error):
        """Why the worker went away: its signal or exit status and the end of its log."""
        code = None
        if self.proc is not None:
            try:
                code = self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                code = None
        if code is None:
            why = str(error) or type(error).__name__
        elif code < 0 or code > 128:
            number = -code if code < 0 else code - 128
            try:
                name = signal.Signals(number).name
            except ValueError:
                name = f"signal {number}"
            why = f"killed by {name}" + _SIGNAL_HINTS.get(name, "")
        else:
            why = f"exited with status {code}"
        tail = self._log_tail()
        return why + (f"; its last output:\n{tail}" if tail else "")

    def _log_tail(self):
        try:
            with open(self.log_path, "rb") as f:
                f.seek(max(0, os.path.getsize(self.log_path) - LOG_TAIL))
                return f.read().decode("utf-8", "replace").strip()
        except OSError:
            return ""


_SIGNAL_HINTS = {"SIGXFSZ": " (more output than the limit allows)",
                 "SIGXCPU": " (the CPU time limit)",
                 "SIGSEGV": " (a segmentation fault)",
                 "SIGKILL": " (killed outright, by its own code or a limit)"}


def _student_exception(reply):
    """The exception to raise for an error reply of the worker."""
    kind = reply.get("type")
    message = reply.get("message") if type(reply.get("message")) is str else ""
    name = reply.get("name") if type(reply.get("name")) is str else "Exception"
    name = re.sub(r"[^\w.]", "", name)[:100] or "Exception"
    cls = EXCEPTIONS.get(kind)
    if cls is None or type(kind) is not str:
        return StudentError(f"{name}: {message}")
    return cls(message)


class RemoteImplementation:
    """``impl`` when grading: each chapter module is a :class:`RemoteModule`."""

    def __init__(self, directory, mode="sandbox", limits=None):
        self.directory = Path(directory).resolve()
        self.staging = sandbox.stage(self.directory)
        self.worker = Worker(self.staging, mode, limits)

    def __getattr__(self, module):
        if module not in CHAPTER_MODULES:
            raise AttributeError(module)
        if not (self.staging / "submission" / f"{module}.py").exists():
            pytest.fail(f"{module}.py not found in the submission", pytrace=False)
        return RemoteModule(self.worker, module)

    def close(self):
        self.worker.stop()

    def __repr__(self):
        return f"RemoteImplementation({str(self.directory)!r})"


class RemoteModule:
    """A chapter module living in the worker: functions are proxies, constants values."""

    def __init__(self, worker, module):
        self._worker, self._module = worker, module

    def _description(self):
        """The module's callables and constants, imported in the worker once per worker.
        A module that cannot be imported fails every later test at once, with the reason."""
        worker = self._worker
        failure = worker.import_failures.get(self._module)
        if failure:
            pytest.fail(failure, pytrace=False)
        worker._ensure()
        if self._module not in worker.modules:
            failure = None
            try:
                described = worker.request({"op": "import", "module": self._module},
                                           what=f"importing {self._module}.py")
            except pytest.fail.Exception as e:      # the worker died or hung while importing
                failure = f"{self._module}.py could not be imported: {e.msg}"
            except Exception as e:                  # the submission's own import error
                text = str(e) if isinstance(e, StudentError) else f"{type(e).__name__}: {e}"
                failure = f"{self._module}.py does not import: {text}"
            if failure is None and (type(described) is not dict or type(described.get("callables")) is not list
                                    or type(described.get("constants")) is not dict):
                failure = f"{self._module}.py: the worker's description is malformed"
            if failure:
                self._import_failed(failure)
            worker.modules[self._module] = described
        return worker.modules[self._module]

    def _import_failed(self, reason):
        self._worker.import_failures[self._module] = reason
        pytest.fail(reason, pytrace=False)

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        described = self._description()
        if name in described["constants"]:
            return described["constants"][name]
        if name in described["callables"]:
            return RemoteFunction(self._worker, self._module, name)
        raise AttributeError(f"{self._module}.py has no attribute {name!r} that the grader can reach")

    def __repr__(self):
        return f"<module {self._module} in the grading worker>"


class RemoteFunction:
    """A student function: calling it runs it in the worker."""

    def __init__(self, worker, module, name):
        self._worker, self._module, self.__name__ = worker, module, name

    def __call__(self, *args, **kwargs):
        worker = self._worker
        what = f"{self._module}.{self.__name__}"
        if worker.timeouts.get(what, 0) >= TIMEOUTS_BEFORE_GIVING_UP:
            # A function that looped twice is not called again: one endless loop must not
            # cost every later test the whole time limit (the rest of the submission is graded).
            pytest.fail(f"{what} ran out of the per-call time limit ({worker.limits.call_seconds:g} s) "
                        f"{worker.timeouts[what]} times already in this run: not called again", pytrace=False)
        worker._ensure()
        if self._module not in worker.modules:      # a new worker: import the module again
            RemoteModule(worker, self._module)._description()
        return worker.request({"op": "call", "module": self._module, "name": self.__name__},
                              (tuple(args), dict(kwargs)), what=what)

    def __repr__(self):
        return f"<function {self._module}.{self.__name__} in the grading worker>"
