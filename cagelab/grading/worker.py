"""The worker: the only process in which graded student code runs.

It is started (inside the sandbox, see :mod:`cagelab.grading.sandbox`) by the test process's
``impl`` proxy (:mod:`cagelab.grading.remote`) and answers its requests one at a time over
its standard input and output, in the plain-data format of :mod:`cagelab.grading.wire`:

* ``{"op": "import", "module": "mvc"}`` -> the module's callables and its plain constants;
* ``{"op": "call", "module": "mvc", "name": "f"}`` with ``(args, kwargs)`` -> the result.

A student exception comes back as the name of the first whitelisted class in its type's MRO
(or ``"other"``) and a message. Nothing here is trusted by the test process: student code
may rewrite this module, and the test process checks whatever comes back.
"""
from __future__ import annotations

import errno
import faulthandler
import importlib
import os
import sys

import numpy as np

from cagelab.geometry.validate import CageError
from cagelab.grading import wire

#: Exception classes whose name crosses as is (anything else crosses as ``"other"``).
WHITELIST = {CageError: "CageError", np.linalg.LinAlgError: "LinAlgError",
             NotImplementedError: "NotImplementedError", ValueError: "ValueError",
             TypeError: "TypeError", IndexError: "IndexError", KeyError: "KeyError",
             ZeroDivisionError: "ZeroDivisionError", FloatingPointError: "FloatingPointError",
             OverflowError: "OverflowError", ArithmeticError: "ArithmeticError",
             MemoryError: "MemoryError", RuntimeError: "RuntimeError",
             AttributeError: "AttributeError"}
MAX_MESSAGE = 2000


def serve():
    """Answer requests until the test process closes the channel."""
    requests, replies = os.dup(0), os.dup(1)
    # Student prints go to the worker's log (standard error), never into the channel.
    os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
    os.dup2(2, 1)
    faulthandler.enable()           # a segmentation fault leaves the student's stack in the log
    modules = {}
    wire.send(replies, {"op": "ready", "pid": os.getpid()})
    while True:
        try:
            header, value = wire.receive(requests, kinds=wire.ARGUMENT_KINDS)
        except EOFError:
            os._exit(0)
        _answer(replies, header, value, modules)


def _answer(replies, header, value, modules):
    """Run one request and send its result or its exception."""
    try:
        result = _run(header, value, modules)
        wire.send(replies, {"ok": True}, result, kinds=wire.RESULT_KINDS)
        return
    except wire.WireError as e:
        error = {"type": "other", "name": "ResultError", "message": str(e)}
    except BaseException as e:      # SystemExit, pytest.exit, pytest.skip...: all the student's
        error = {"type": _whitelisted(e), "name": type(e).__name__[:100], "message": _message(e)}
    wire.send(replies, {"ok": False, **error})


def _run(header, value, modules):
    op, module = header.get("op"), header.get("module")
    if op == "import":
        modules[module] = importlib.import_module(module)
        return describe(modules[module])
    if op == "call":
        function = getattr(modules[module], header["name"])
        args, kwargs = value
        return function(*args, **kwargs)
    raise ValueError(f"unknown request {op!r}")


def describe(module):
    """``{"callables": [names], "constants": {name: value}}``: what the tests may reach."""
    callables, constants = [], {}
    for name, v in vars(module).items():
        if name.startswith("__") or type(v).__name__ == "module":
            continue
        if callable(v):
            callables.append(name)
            continue
        try:
            wire.encode(v, wire.RESULT_KINDS)
        except wire.WireError:
            continue                # not plain data: the tests cannot use it
        constants[name] = v
    return {"callables": callables, "constants": constants}


def _whitelisted(e):
    for cls in type(e).__mro__:
        if cls in WHITELIST:
            return WHITELIST[cls]
    return "other"


def _message(e):
    try:
        text = str(e)
    except BaseException:           # a student's __str__ may itself fail
        text = "(the exception's message could not be read)"
    if isinstance(e, OSError) and e.errno == errno.EFBIG:
        text += " (the grader limits what student code may write, printing included)"
    return text if len(text) <= MAX_MESSAGE else text[:MAX_MESSAGE] + " [...]"


if __name__ == "__main__":
    serve()
