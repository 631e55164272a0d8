"""A Gradescope autograder that grades with the same sandboxed worker as ``cagelab grade``.

``cagelab gradescope autograder.zip`` writes the zip Gradescope asks for: the course (with
``solutions/`` and the hidden tests, which never leave the grader) plus, at its root,
``setup.sh`` (run once when Gradescope builds the image: Python, bubblewrap, the pinned
requirements) and ``run_autograder`` (run per submission). ``run_autograder`` calls
:func:`run`, which grades ``/autograder/submission`` and writes
``/autograder/results/results.json``. When Gradescope's container does not allow the
sandbox's namespaces, the submission is graded without it (the container holds only this
one submission) and the result says "not isolated".
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from cagelab.grading.exercises import ROOT
from cagelab.grading.release import tracked_files

__all__ = ["build_zip", "run"]

#: What of the checkout the autograder does not need.
LEFT_OUT = (".git", ".venv", "_build", "grades", "release")

SETUP = """#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder's image.
set -euo pipefail
cd /autograder/source
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq bubblewrap python3 python3-venv python3-pip >/dev/null
python3 -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r requirements.txt
.venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
"""

RUN = """#!/usr/bin/env bash
# Gradescope runs this for every submission: /autograder/submission -> /autograder/results/results.json
HERE="$(cd "$(dirname "$0")" && pwd)"
PYTHON="${CAGELAB_PYTHON:-$HERE/.venv/bin/python}"
cd "$HERE" && PYTHONPATH="$HERE" exec "$PYTHON" -m cagelab.grading.gradescope "${AUTOGRADER_ROOT:-/autograder}"
"""


def _course_files(root):
    """The checkout's files (git's list), without what the autograder does not need."""
    return [p for p in tracked_files(root) if p.is_file() and p.relative_to(root).parts[0] not in LEFT_OUT
            and "__pycache__" not in p.parts]


def build_zip(out, root=ROOT):
    """Write the autograder zip to ``out``; return the number of files in it."""
    root, out = Path(root), Path(out)
    files = _course_files(root)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for path in files:
            z.write(path, path.relative_to(root).as_posix())
        for name, text in [("setup.sh", SETUP), ("run_autograder", RUN)]:
            info = zipfile.ZipInfo(name)
            info.external_attr = 0o755 << 16        # executable, as Gradescope requires
            z.writestr(info, text)
    return len(files) + 2


def run(autograder_root="/autograder", extra=()):
    """Grade ``<root>/submission`` and write ``<root>/results/results.json``; return 0."""
    root = Path(autograder_root)
    results = root / "results" / "results.json"
    results.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "cagelab.cli", "grade", str(root / "submission"), "--out", out, *extra]
        proc = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
        if proc.returncode == 2 and "--unsafe" in proc.stderr:
            # no namespaces in this container: it holds this one submission and nothing else
            proc = subprocess.run([*command, "--unsafe"], cwd=ROOT, capture_output=True, text=True)
        written = sorted(Path(out).glob("*/results.json"))
        if written:
            shutil.copyfile(written[0], results)
        else:
            reason = (proc.stderr.strip().splitlines() or ["no result was written"])[-1]
            results.write_text(json.dumps({"score": 0.0, "output": f"The autograder could not run: {reason}",
                                           "visibility": "visible", "tests": []}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(run(*(sys.argv[1:2] or ["/autograder"])))
