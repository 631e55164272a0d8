"""The outputs of the executed chapters, as the book shows them: no warning, no stderr and no
path of the build machine in any cell's output.

The notebooks are not executed again: the book build (``cagelab.book.build``, the same build as
``make book`` and the browser test, done once per state of the sources) leaves every executed
notebook in ``_build/jupyter_execute/``, and these tests read them there.
"""
from __future__ import annotations

import json
import re

import nbformat
import pytest

from cagelab.grading.exercises import ROOT

CHAPTERS = sorted(p.relative_to(ROOT).with_suffix("") for p in (ROOT / "chapters").glob("*.ipynb"))

#: What must not appear in any output: a warning (Python's, or a library's printed one), or
#: a path of the machine that built the book (the book is read elsewhere).
FORBIDDEN = [re.compile(p) for p in (r"Warning\b", r"warnings\.warn", r"site-packages",
                                     r"/work/", r"/home/", r"/tmp/", r"/usr/", r"\.venv")]


@pytest.fixture(scope="module")
def executed():
    """``_build/jupyter_execute`` of a fresh build (built first when stale)."""
    from cagelab.book import build
    build.build(ROOT)
    return ROOT / "_build" / "jupyter_execute"


def output_text(output):
    """Every text an output shows: a stream's text, an error, every textual MIME type."""
    if output.output_type == "stream":
        return output.text
    if output.output_type == "error":
        return "\n".join([output.ename, output.evalue, *output.traceback])
    data = output.get("data", {})
    return "\n".join(v if isinstance(v, str) else json.dumps(v) for k, v in data.items()
                     if k.startswith("text/") or k.endswith("json"))


def problems(nb):
    """``(cell index, problem)`` for every stderr stream, error and forbidden text."""
    found = []
    for index, cell in enumerate(nb.cells):
        for output in cell.get("outputs", []) if cell.cell_type == "code" else []:
            if output.output_type == "stream" and output.name == "stderr":
                found.append((index, "stderr: " + output.text.strip()[:200]))
                continue
            if output.output_type == "error":
                found.append((index, f"error: {output.ename}"))
            text = output_text(output)
            for pattern in FORBIDDEN:
                m = pattern.search(text)
                if m:
                    found.append((index, f"{pattern.pattern!r}: ...{text[max(0, m.start() - 60):m.end() + 60]}..."))
    return found


def test_the_scan_finds_what_it_must():
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell(outputs=[nbformat.v4.new_output("stream", name="stderr", text="x")]),
        nbformat.v4.new_code_cell(outputs=[nbformat.v4.new_output(
            "stream", name="stdout", text="a.py:3: RuntimeWarning: divide by zero")]),
        nbformat.v4.new_code_cell(outputs=[nbformat.v4.new_output(
            "execute_result", data={"text/plain": "chapter code: /work/main/solutions/mvc.py"})]),
        nbformat.v4.new_code_cell(outputs=[nbformat.v4.new_output(
            "stream", name="stdout", text="chapter code: solutions/mvc.py")]),
    ])
    assert [index for index, _ in problems(nb)] == [0, 1, 2]


@pytest.mark.parametrize("chapter", CHAPTERS, ids=[str(c) for c in CHAPTERS])
def test_no_warning_stderr_or_machine_path(executed, chapter):
    path = executed / chapter.with_suffix(".ipynb")
    assert path.is_file(), f"{path} is missing: the book build did not execute {chapter}"
    found = problems(nbformat.read(path, as_version=4))
    assert not found, f"{chapter}:\n" + "\n".join(f"  cell {i}: {p}" for i, p in found)
