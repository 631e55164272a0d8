"""The student version of the course: no solutions/, no hidden tests, no tests of the
course tooling, no compiled fast paths (``cagelab/fast/``, complete versions of the
reference), notebooks without the cells tagged ``solution``, and a README that speaks to
students (no grading of classes, no instructions for the course's developers)."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import nbformat

from cagelab.grading.exercises import ROOT, out_of_date

__all__ = ["release", "tracked_files"]

#: Paths (relative to the course root) that never reach students.
EXCLUDED_DIRS = {"solutions", "tests/tooling", ".git", ".venv", "_build", "release", "grades", ".ci",
                 "cagelab/fast"}
EXCLUDED_GLOBS = ["tests/**/*_hidden.py"]
SOLUTION_TAG = "solution"


def tracked_files(root):
    """Files git tracks (falls back to every file when ``root`` is not a checkout)."""
    try:
        out = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True, check=True).stdout
        return [root / line for line in out.splitlines() if line]
    except (subprocess.CalledProcessError, FileNotFoundError):
        return [p for p in root.rglob("*") if p.is_file()]


def _excluded(rel):
    parts = rel.as_posix()
    if any(parts == d or parts.startswith(d + "/") for d in EXCLUDED_DIRS):
        return True
    return any(rel.match(g) or Path(parts).match(g.replace("**/", "")) for g in EXCLUDED_GLOBS)


def strip_solution_cells(path):
    """Rewrite a notebook without its cells tagged ``solution``; return how many went."""
    nb = nbformat.read(path, as_version=4)
    keep = [c for c in nb.cells if SOLUTION_TAG not in c.get("metadata", {}).get("tags", [])]
    removed = len(nb.cells) - len(keep)
    nb.cells = keep
    nbformat.write(nb, path)
    return removed


def release(out, root=ROOT):
    """Write the student version of the course into ``out`` (which must not exist).

    Returns the list of files written (relative paths).
    """
    root, out = Path(root), Path(out)
    if out.exists():
        raise FileExistsError(f"{out} exists: choose a new directory for the release")
    stale = out_of_date()
    if stale:
        raise RuntimeError(f"exercises/ is out of date ({', '.join(p.name for p in stale)}): run `cagelab sync`")
    written = []
    for src in tracked_files(root):
        if not src.exists():
            continue
        rel = src.relative_to(root)
        if _excluded(rel):
            continue
        dst = out / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst)
        if dst.suffix == ".ipynb":
            strip_solution_cells(dst)
        if rel.as_posix() == "README.md":
            dst.write_text(student_readme(src.read_text()))
        written.append(rel)
    return written


#: Sections of README.md that are the instructors' and developers' business.
INSTRUCTOR_SECTIONS = ("For instructors", "Adding a chapter", "Layout")

STUDENT_LAYOUT = """## Layout

```
chapters/        the book: one notebook per chapter (`make lab` opens them)
exercises/       your code: one module per chapter, with stubs to fill in
tests/           the checks that `cagelab check` runs on exercises/
lectures/        the slide decks
cagelab/         the course's library (meshes and cages, plotting, the `cagelab` command)
```
"""


def student_readme(text):
    """README.md without the sections for instructors and developers, with a layout of the
    student's copy instead."""
    kept, skipping = [], False
    for line in text.splitlines(keepends=True):
        if line.startswith("## "):
            skipping = line[3:].strip().startswith(INSTRUCTOR_SECTIONS)
        if not skipping:
            kept.append(line)
    return "".join(kept).rstrip() + "\n\n" + STUDENT_LAYOUT
