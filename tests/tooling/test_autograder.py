"""Tests of the autograder itself: the stubs score zero, the reference full marks, every
collected wrong implementation loses the points of the property it breaks, and the
points add up to what each exercise announces. Everything is graded as submissions are:
through the sandboxed worker, the test process importing no implementation."""
import os
import shutil
from concurrent.futures import ThreadPoolExecutor

import pytest

from cagelab.grading.run import run_tests, score
from cagelab.grading.exercises import CHAPTER_MODULES, ROOT, list_exercises, out_of_date

from .mutants import MUTANTS, apply_edits

#: The chapters the reference has so far; ``CAGELAB_CHAPTERS=green,pmvc`` narrows them (and
#: their mutants) while a chapter is being written.
CHAPTERS = [c for c in CHAPTER_MODULES if (ROOT / "solutions" / f"{c}.py").exists()
            and c in os.environ.get("CAGELAB_CHAPTERS", c).split(",")]
MUTANTS = [m for m in MUTANTS if m[1] in CHAPTERS]


@pytest.fixture(scope="module")
def gradings(tmp_path_factory):
    """Graded records of: the reference, the stubs and every mutant (two at a time)."""
    jobs = {"reference": (ROOT / "solutions", CHAPTERS), "stubs": (ROOT / "exercises", CHAPTERS)}
    for name, module, edits, _ in MUTANTS:
        directory = tmp_path_factory.mktemp("mutant")
        for path in (ROOT / "solutions").glob("*.py"):
            shutil.copy(path, directory / path.name)
        target = directory / f"{module}.py"
        target.write_text(apply_edits(target.read_text(), edits))
        jobs[f"{module}: {name}"] = (directory, [module])
    with ThreadPoolExecutor(max_workers=2) as pool:
        # Mutants are graded on their own chapter's visible tests; the reference and the
        # stubs on every chapter, hidden tests included.
        futures = {name: pool.submit(run_tests, d, chapters, hidden=name in ("reference", "stubs"),
                                   worker="sandbox")
                   for name, (d, chapters) in jobs.items()}
        return {name: f.result() for name, f in futures.items()}


def test_exercises_are_up_to_date():
    """exercises/ is what `cagelab sync` generates from solutions/."""
    assert out_of_date() == [], "run `cagelab sync` and commit exercises/"


def test_reference_scores_full_marks(gradings):
    results = gradings["reference"]
    assert results, "no graded test ran"
    failed = [f"{r['name']}: {r['message']}" for r in results if not r["passed"]]
    assert not failed, failed


def test_stubs_score_zero(gradings):
    results = gradings["stubs"]
    assert results
    passed = [r["name"] for r in results if r["passed"]]
    assert not passed, f"graded tests that pass on the stubs: {passed}"
    for r in results:
        assert "not implemented yet: Exercise" in r["message"], r


@pytest.mark.parametrize("chapter", CHAPTERS)
def test_points_add_up(gradings, chapter):
    """Every exercise has graded tests whose points sum to the points it announces."""
    table = score(gradings["reference"], [chapter])
    for e in list_exercises(chapter):
        assert table[e.id]["tests"], f"exercise {e.id} has no graded test"
        assert table[e.id]["max_points"] == e.points, (e.id, table[e.id]["max_points"], e.points)


@pytest.mark.parametrize("mutant", MUTANTS, ids=[f"{m[1]}: {m[0]}" for m in MUTANTS])
def test_mutant_loses_points(gradings, mutant):
    name, module, _, must_fail = mutant
    graded = gradings[f"{module}: {name}"]
    results = {r["name"].split("[")[0]: r for r in graded}
    full = sum(r["points"] for r in gradings["reference"] if f"tests/{module}/" in r["nodeid"]
               and not r["hidden"])
    got = sum(r["points"] for r in graded if r["passed"])
    assert got < full, f"{name}: scores full marks"
    for test in must_fail:
        assert not results[test]["passed"], f"{name}: {test} should fail"
        assert results[test]["message"], f"{name}: {test} fails without a message"
