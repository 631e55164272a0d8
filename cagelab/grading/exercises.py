"""The one-source rule: ``exercises/`` is generated from ``solutions/``.

A solution block is delimited, nbgrader style, by the lines ``### BEGIN SOLUTION`` and
``### END SOLUTION``. Inside a function the block becomes a stub that raises
``NotImplementedError`` naming the exercise; at module level (private helpers) the block
is dropped. An exercise is announced by a comment right above its function::

    # Exercise 1.2 (4 points): one triangle's weights for a point off the triangle
    def triangle_weights(d, U, theta):

Signatures, docstrings, hints and the code outside the blocks (input checks) are kept.
"""
from __future__ import annotations

import dataclasses
import re
from pathlib import Path

__all__ = ["Exercise", "CHAPTER_MODULES", "list_exercises", "make_stub_source", "sync",
           "out_of_date", "ROOT"]

ROOT = Path(__file__).resolve().parents[2]

#: The chapter modules, in course order (DESIGN.md: implementations are directories).
CHAPTER_MODULES = ["mvc", "harmonic", "pmvc", "green", "vhm", "transfer"]

BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
_EXERCISE = re.compile(r"^# Exercise (\d+\.\d+) \((\d+) points?\): (.+)$")
_DEF = re.compile(r"^def (\w+)\(")

#: Files of solutions/ copied to exercises/ as they are (the assignment's README).
COPIED = ["README.md"]


@dataclasses.dataclass(frozen=True)
class Exercise:
    """One exercise: its id ("1.2"), module ("mvc"), function, points and title."""
    id: str
    module: str
    function: str
    points: int
    title: str


def list_exercises(module, directory=None):
    """Exercises announced in ``<directory>/<module>.py`` (default: solutions/), in order."""
    path = Path(directory or ROOT / "solutions") / f"{module}.py"
    lines = path.read_text().splitlines()
    found = []
    for i, line in enumerate(lines):
        m = _EXERCISE.match(line)
        if not m:
            continue
        d = _DEF.match(lines[i + 1]) if i + 1 < len(lines) else None
        if not d:
            raise ValueError(f"{path}:{i + 1}: an exercise comment must stand right above its def")
        found.append(Exercise(m.group(1), module, d.group(1), int(m.group(2)), m.group(3)))
    return found


def make_stub_source(source, module="module"):
    """Replace every solution block of ``source`` (a module's text) by its stub.

    Raises ``ValueError`` on unbalanced markers, so a typo cannot leak a solution.
    """
    lines = source.splitlines(keepends=True)
    out, i = [], 0
    exercise, function = None, None
    latest = None                                   # the last exercise announced above
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        m = _EXERCISE.match(line.rstrip("\n"))
        if m:
            exercise = latest = m
        d = _DEF.match(line)
        if d:
            function = d.group(1)
            if not (exercise and i > 0 and _EXERCISE.match(lines[i - 1].rstrip("\n"))):
                exercise = None
        if stripped == END:
            raise ValueError(f"{module}.py:{i + 1}: {END} without {BEGIN}")
        if stripped != BEGIN:
            out.append(line)
            i += 1
            continue
        indent = line[: len(line) - len(line.lstrip())]
        j = i + 1
        while j < len(lines) and lines[j].strip() != END:
            if lines[j].strip() == BEGIN:
                raise ValueError(f"{module}.py:{j + 1}: nested {BEGIN}")
            j += 1
        if j == len(lines):
            raise ValueError(f"{module}.py:{i + 1}: {BEGIN} without {END}")
        if indent:                                  # inside a function: a stub
            if exercise:
                what = f"Exercise {exercise.group(1)} ({function}): {exercise.group(3)}"
            else:
                what = f"{function} (part of the exercise above it)" if latest is None else \
                    f"Exercise {latest.group(1)} ({function}, part of it): {latest.group(3)}"
            out.append(f"{indent}# YOUR CODE HERE\n")
            out.append(f'{indent}raise NotImplementedError("{what}")\n')
        i = j + 1                                    # module level: dropped
        while not indent and i < len(lines) and not lines[i].strip() and _ends_blank(out, 2):
            i += 1                                   # ... with its blank lines beyond two
    return "".join(out)


def _ends_blank(lines, count):
    """Whether the last ``count`` lines are blank."""
    return len(lines) >= count and all(not line.strip() for line in lines[-count:])


def _generated(solutions, exercises):
    """{path in exercises/: text} for every file generated from solutions/."""
    files = {}
    for path in sorted(Path(solutions).glob("*.py")):
        header = ("# Generated from solutions/ by `cagelab sync`: do not edit by hand.\n"
                  "# Fill in the stubs (search for NotImplementedError), then run `cagelab check`.\n")
        files[Path(exercises) / path.name] = header + make_stub_source(path.read_text(), path.stem)
    for name in COPIED:
        if (Path(solutions) / name).exists():
            files[Path(exercises) / name] = (Path(solutions) / name).read_text()
    return files


def out_of_date(solutions=None, exercises=None):
    """Paths of exercises/ that differ from what ``sync`` would write (empty when current)."""
    solutions, exercises = Path(solutions or ROOT / "solutions"), Path(exercises or ROOT / "exercises")
    stale = [p for p, text in _generated(solutions, exercises).items()
             if not p.exists() or p.read_text() != text]
    expected = set(_generated(solutions, exercises))
    extra = [p for p in Path(exercises).glob("*.py") if p not in expected] if Path(exercises).exists() else []
    return stale + extra


def sync(solutions=None, exercises=None):
    """Write exercises/ from solutions/; return the paths written."""
    solutions, exercises = Path(solutions or ROOT / "solutions"), Path(exercises or ROOT / "exercises")
    exercises.mkdir(parents=True, exist_ok=True)
    written = []
    for path, text in _generated(solutions, exercises).items():
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
            written.append(path)
    for path in exercises.glob("*.py"):
        if not (solutions / path.name).exists():
            path.unlink()
            written.append(path)
    return written
