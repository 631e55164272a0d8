"""Which implementation a notebook uses.

The book runs on the reference (``solutions/``). A student's copy of the course has no
``solutions/``: the same notebooks then run the student's ``exercises/`` and show their
results. ``CAGELAB_IMPL=DIR`` picks any other directory.
"""
from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

from cagelab.grading.exercises import ROOT

__all__ = ["implementation_dir", "chapter"]


def implementation_dir():
    """The implementation directory notebooks use: $CAGELAB_IMPL, else solutions/, else
    exercises/."""
    if os.environ.get("CAGELAB_IMPL"):
        return Path(os.environ["CAGELAB_IMPL"]).resolve()
    for name in ("solutions", "exercises"):
        if (ROOT / name / "mvc.py").exists():
            return ROOT / name
    raise FileNotFoundError("no solutions/ or exercises/ next to cagelab/; set CAGELAB_IMPL")


def chapter(module):
    """Import a chapter module (``chapter("mvc")``) from :func:`implementation_dir`."""
    directory = str(implementation_dir())
    if directory not in sys.path:
        sys.path.insert(0, directory)
    return importlib.import_module(module)
