"""The book's notebooks are committed in one state: outputs stripped (CI executes them with
nbval and the book build executes them again), a python3 kernel, and listed in _toc.yml."""
from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest
import yaml

from cagelab.grading.exercises import ROOT

CHAPTERS = ROOT / "chapters"
NOTEBOOKS = sorted(CHAPTERS.rglob("*.ipynb"))
NOTEBOOKS = [p for p in NOTEBOOKS if ".ipynb_checkpoints" not in p.parts]


def _ids(paths):
    return [str(p.relative_to(ROOT)) for p in paths]


def toc_files():
    """Every ``file:`` entry of _toc.yml (root, chapters, parts, sections), as written."""
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    found = []

    def walk(node):
        if isinstance(node, dict):
            for key in ("root", "file"):
                if isinstance(node.get(key), str):
                    found.append(node[key])
            for value in node.values():
                if isinstance(value, (list, dict)):
                    walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(toc)
    return found


def _resolve(entry):
    """The file a _toc entry names (the extension may be left out)."""
    path = ROOT / entry
    if path.suffix in (".ipynb", ".md") and path.is_file():
        return path
    for suffix in (".ipynb", ".md"):
        if path.with_suffix(suffix).is_file():
            return path.with_suffix(suffix)
    return None


def test_there_are_notebooks():
    assert NOTEBOOKS, "no notebook under chapters/"
    assert (ROOT / "_config.yml").is_file() and (ROOT / "_toc.yml").is_file()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_notebook_is_stripped(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    dirty = [i for i, cell in enumerate(nb.cells) if cell.cell_type == "code"
             and (cell.get("outputs") or cell.get("execution_count") is not None)]
    assert not dirty, (f"{path.name}: code cells {dirty} have outputs or an execution count; "
                       "strip them (e.g. `jupyter nbconvert --clear-output --inplace`)")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_notebook_kernel_is_python3(path):
    nb = nbformat.read(path, as_version=4)
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_notebook_uses_the_course_loader_and_no_network(path):
    nb = nbformat.read(path, as_version=4)
    source = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    # chapter code comes through cagelab.book.course.chapter(...), never imported directly
    assert not re.search(r"^\s*(from|import)\s+(solutions|exercises)\b", source, flags=re.M)
    assert not re.search(r"^\s*(from\s+mvc\s+import|import\s+mvc\b)", source, flags=re.M)
    assert "sys.path" not in source
    # nothing that downloads
    assert "download_" not in source and "urlopen" not in source and "requests." not in source


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_notebook_is_in_the_toc(path):
    listed = {_resolve(entry) for entry in toc_files()}
    assert path in listed, f"{path.relative_to(ROOT)} is not listed in _toc.yml"


def test_toc_entries_exist():
    entries = toc_files()
    assert entries, "_toc.yml lists nothing"
    missing = [e for e in entries if _resolve(e) is None]
    assert not missing, f"_toc.yml entries without a file: {missing}"
    assert len(set(entries)) == len(entries), "a _toc.yml entry is listed twice"


def test_toc_pages_are_under_chapters():
    for entry in toc_files():
        assert Path(entry).parts[0] == "chapters", f"{entry}: the book's pages live in chapters/"


EXERCISE_BOX = re.compile(r"^::::\{admonition\} Exercise (\d+\.\d+): `(\w+)` \((\d+) points?\)\n"
                          r"(?:.*\n)*?:::\{admonition\} Hint\n:class: dropdown\n", re.M)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_every_exercise_has_a_box_with_its_points_and_a_hint(path):
    """A chapter that lists its exercises (``list_exercises("module", ...)``) has one
    admonition per exercise, titled with its number, function and points (as in the module),
    holding a collapsible hint (a ``dropdown`` admonition: sphinx-togglebutton)."""
    from cagelab.book.course import implementation_dir
    from cagelab.grading.exercises import list_exercises

    nb = nbformat.read(path, as_version=4)
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    modules = re.findall(r'list_exercises\("(\w+)"', code)
    if not modules:
        pytest.skip(f"{path.name} lists no exercises")
    markdown = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    boxes = [(i, f, int(p)) for i, f, p in EXERCISE_BOX.findall(markdown)]
    expected = [(e.id, e.function, e.points) for e in list_exercises(modules[0], directory=implementation_dir())]
    assert boxes == expected, f"{path.name}: exercise boxes {boxes}, the module has {expected}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_code_lines_fit_the_column(path):
    """Code cells are at most 88 columns: the book's text column shows that many at 1280 px
    without a scroll bar (the browser test checks the pages themselves)."""
    nb = nbformat.read(path, as_version=4)
    long = [(i, len(line)) for i, c in enumerate(nb.cells) if c.cell_type == "code"
            for line in c.source.splitlines() if len(line) > 88]
    assert not long, f"{path.name}: (cell, columns) wider than 88: {long}"
