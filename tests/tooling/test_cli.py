"""The course tooling behind `cagelab`: sync, check, grade and release."""
import csv
import json
import os
import re
import shutil
import subprocess
import sys

import nbformat
import pytest

from cagelab.grading.exercises import CHAPTER_MODULES, ROOT, list_exercises, make_stub_source, sync

CAGELAB = [sys.executable, "-m", "cagelab.cli"]


def run(*args, cwd=ROOT):
    return subprocess.run([*CAGELAB, *args], cwd=cwd, capture_output=True, text=True, timeout=900)


def test_help_lists_the_commands():
    out = run("--help").stdout
    for command in ["sync", "check", "grade", "release", "slides"]:
        assert command in out


def test_stub_generation_keeps_signature_and_docstring():
    src = '''# Exercise 9.1 (3 points): add things
def add(a, b):
    """Add. a (n,), b (n,) -> (n,)"""
    a = check(a)
    ### BEGIN SOLUTION
    return a + b
    ### END SOLUTION


### BEGIN SOLUTION
def _helper():
    return 1
### END SOLUTION
'''
    out = make_stub_source(src)
    assert 'def add(a, b):\n    """Add. a (n,), b (n,) -> (n,)"""\n    a = check(a)\n' in out
    assert 'raise NotImplementedError("Exercise 9.1 (add): add things")' in out
    assert "return a + b" not in out and "_helper" not in out


@pytest.mark.parametrize("broken", ["    ### BEGIN SOLUTION\n    x = 1\n",
                                    "    x = 1\n    ### END SOLUTION\n",
                                    "    ### BEGIN SOLUTION\n    ### BEGIN SOLUTION\n    ### END SOLUTION\n"])
def test_unbalanced_markers_are_refused(broken):
    with pytest.raises(ValueError):
        make_stub_source("def f():\n" + broken)


def test_sync_writes_exercises(tmp_path):
    shutil.copy(ROOT / "solutions" / "mvc.py", tmp_path / "mvc.py")
    out = tmp_path / "ex"
    sync(tmp_path, out)
    text = (out / "mvc.py").read_text()
    assert "### BEGIN SOLUTION" not in text
    for e in list_exercises("mvc"):
        assert f'"Exercise {e.id} ({e.function})' in text
    assert sync(tmp_path, out) == []                     # a second run writes nothing


def test_check_on_the_stubs_names_the_exercises():
    proc = run("check")
    assert proc.returncode == 1
    assert "total" in proc.stdout and " 0 / " in proc.stdout
    for e in list_exercises("mvc"):
        assert e.function in proc.stdout
        assert f"Exercise {e.id} ({e.function})" in proc.stdout


def test_check_on_the_reference_is_full_marks():
    proc = run("check", str(ROOT / "solutions"))
    assert proc.returncode == 0, proc.stdout
    assert "What to fix" not in proc.stdout


def test_grade_a_class(tmp_path):
    """A folder of two submissions: the reference and the stubs, every chapter."""
    cls = tmp_path / "class"
    shutil.copytree(ROOT / "solutions", cls / "alice")
    shutil.copytree(ROOT / "exercises", cls / "bob")
    proc = run("grade", str(cls), "--out", str(tmp_path / "grades"))
    assert proc.returncode == 0, proc.stderr
    alice = json.loads((tmp_path / "grades" / "alice" / "results.json").read_text())
    bob = json.loads((tmp_path / "grades" / "bob" / "results.json").read_text())
    total = sum(e.points for c in CHAPTER_MODULES if (ROOT / "solutions" / f"{c}.py").exists()
                for e in list_exercises(c))
    assert alice["score"] == alice["max_score"] == total
    assert bob["score"] == 0 and bob["max_score"] == total
    for t in alice["tests"] + bob["tests"]:
        assert set(t) == {"name", "score", "max_score", "output", "visibility"}
        assert t["visibility"] in {"visible", "after_published"}
    assert any(t["visibility"] == "after_published" for t in alice["tests"])
    rows = list(csv.DictReader(open(tmp_path / "grades" / "gradebook.csv")))
    assert [r["submission"] for r in rows] == ["alice", "bob"]
    assert float(rows[0]["total"]) == total and float(rows[1]["total"]) == 0
    assert "exercise 1.4" in rows[0]


def test_release_has_no_solutions(tmp_path):
    out = tmp_path / "student"
    proc = run("release", str(out))
    assert proc.returncode == 0, proc.stderr
    assert not (out / "solutions").exists()
    assert not list(out.rglob("*_hidden.py"))
    assert not (out / "tests" / "tooling").exists()
    assert not (out / "cagelab" / "fast").exists(), "the compiled references reach students"
    assert (out / "exercises" / "mvc.py").exists() and (out / "tests" / "mvc").is_dir()
    readme = (out / "README.md").read_text()
    assert "## For students" in readme and "For instructors" not in readme
    assert "cagelab grade" not in readme and "solutions/" not in readme.split("## Layout")[-1]
    for nb in out.glob("chapters/*.ipynb"):
        cells = nbformat.read(nb, as_version=4).cells
        assert not [c for c in cells if "solution" in c.get("metadata", {}).get("tags", [])]
    for p in out.rglob("*.py"):
        assert not re.search(r"^\s*### BEGIN SOLUTION\s*$", p.read_text(errors="ignore"), re.M), p


def test_the_release_works_for_a_student(tmp_path):
    """In the student version, `cagelab check` grades exercises/ (zero points, exercise
    names shown) and `cagelab sync` leaves exercises/ alone."""
    out = tmp_path / "student"
    assert run("release", str(out)).returncode == 0
    env = dict(os.environ, PYTHONPATH=str(out))          # the release's own cagelab
    proc = subprocess.run([*CAGELAB, "check"], cwd=out, capture_output=True, text=True, env=env, timeout=900)
    assert proc.returncode == 1, proc.stderr
    assert str(out / "exercises") in proc.stdout
    assert "Exercise 1.4 (mean_value_coordinates)" in proc.stdout
    proc = subprocess.run([*CAGELAB, "sync"], cwd=out, capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 0 and "student" in proc.stdout


def test_grading_survives_broken_submissions(tmp_path):
    """A submission that does not import, one that kills its worker and one that hangs get
    zero with the reason (and keep their max score); the others are still graded."""
    cls = tmp_path / "class"
    (cls / "good").mkdir(parents=True)                   # chapter 1 only: quick to grade
    shutil.copy(ROOT / "solutions" / "mvc.py", cls / "good" / "mvc.py")
    (cls / "syntax").mkdir()
    (cls / "syntax" / "mvc.py").write_text("def mean_value_coordinates(P, V, F)\n    return 1\n")
    (cls / "exits").mkdir()
    (cls / "exits" / "mvc.py").write_text("import os\nos._exit(3)\n")
    hangs = tmp_path / "hangs"
    hangs.mkdir()
    (hangs / "mvc.py").write_text("while True:\n    pass\n")
    proc = run("grade", str(cls), "--out", str(tmp_path / "grades"))
    assert proc.returncode == 0, proc.stderr
    proc = run("grade", str(hangs), "--out", str(tmp_path / "grades"), "--timeout", "5")
    assert proc.returncode == 0, proc.stderr
    total = sum(e.points for e in list_exercises("mvc"))
    results = {name: json.loads((tmp_path / "grades" / name / "results.json").read_text())
               for name in ["good", "syntax", "exits", "hangs"]}
    assert results["good"]["score"] == total
    for name in ["syntax", "exits", "hangs"]:
        assert results[name]["score"] == 0 and results[name]["max_score"] == total, name
    assert "SyntaxError" in json.dumps(results["syntax"])
    # the submission kills its worker, not the test process: every test says so
    assert all("exited with status 3" in t["output"] for t in results["exits"]["tests"])
    assert "time limit of 5 s" in results["hangs"]["output"]
    assert all("did not run" in t["output"] for t in results["hangs"]["tests"])
    rows = {r["submission"]: r for r in csv.DictReader(open(tmp_path / "grades" / "gradebook.csv"))}
    assert rows["hangs"]["max"] == f"{total:g}" and "time limit" in rows["hangs"]["reason"]


def test_check_one_exercise_and_clear_errors():
    proc = run("check", "1.3")
    assert proc.returncode == 1
    assert "on_triangle_weights" in proc.stdout and "triangle_angles" not in proc.stdout
    for args, message in [(["9.1"], "the chapters are 1 to"), (["1.9"], "its exercises: 1.1"),
                          (["--chapter", "foo"], "no chapter 'foo'"), (["/no/such/dir"], "no such directory"),
                          (["2.1", "--chapter", "mvc"], "belongs to chapter harmonic")]:
        proc = run("check", *args)
        assert proc.returncode == 2 and message in proc.stderr, (args, proc.stderr)


def test_grade_refuses_without_a_sandbox_unless_unsafe(tmp_path):
    """No bwrap on the PATH: grade refuses; --unsafe grades and says "not isolated"."""
    (tmp_path / "good").mkdir()
    shutil.copy(ROOT / "solutions" / "mvc.py", tmp_path / "good" / "mvc.py")
    env = dict(os.environ, PATH=str(tmp_path / "empty"))
    command = [*CAGELAB, "grade", str(tmp_path / "good"), "--out", str(tmp_path / "grades")]
    proc = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 2 and "bwrap" in proc.stderr and "--unsafe" in proc.stderr
    assert not (tmp_path / "grades" / "good").exists()
    proc = subprocess.run([*command, "--unsafe"], cwd=ROOT, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    result = json.loads((tmp_path / "grades" / "good" / "results.json").read_text())
    assert result["score"] == result["max_score"] == sum(e.points for e in list_exercises("mvc"))
    assert "not isolated" in result["output"]
    rows = list(csv.DictReader(open(tmp_path / "grades" / "gradebook.csv")))
    assert "not isolated" in rows[0]["reason"]


def test_gradescope_autograder_grades_a_submission(tmp_path):
    """The zip unpacked as Gradescope does (/autograder/source), run_autograder run on a
    submission folder (/autograder/submission) writes results/results.json."""
    import zipfile
    proc = run("gradescope", str(tmp_path / "autograder.zip"))
    assert proc.returncode == 0, proc.stderr
    autograder = tmp_path / "autograder"
    with zipfile.ZipFile(tmp_path / "autograder.zip") as z:
        names = z.namelist()
        assert {"setup.sh", "run_autograder", "solutions/mvc.py", "tests/mvc/test_mvc_hidden.py"} <= set(names)
        assert not [n for n in names if n.startswith((".git/", ".venv/"))]
        z.extractall(autograder / "source")
    (autograder / "submission").mkdir()
    shutil.copy(ROOT / "solutions" / "mvc.py", autograder / "submission" / "mvc.py")
    env = dict(os.environ, AUTOGRADER_ROOT=str(autograder), CAGELAB_PYTHON=sys.executable)
    proc = subprocess.run(["bash", str(autograder / "source" / "run_autograder")], env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    result = json.loads((autograder / "results" / "results.json").read_text())
    assert result["score"] == result["max_score"] == sum(e.points for e in list_exercises("mvc")), result
    assert any(t["visibility"] == "after_published" for t in result["tests"])


def test_grade_resumes_an_interrupted_class(tmp_path):
    """--resume keeps what an earlier run wrote and grades only the submissions it did not
    reach; the gradebook covers the whole class."""
    cls, grades = tmp_path / "class", tmp_path / "grades"
    for name, source in [("ann", "solutions"), ("ben", "exercises")]:
        (cls / name).mkdir(parents=True)
        shutil.copy(ROOT / source / "mvc.py", cls / name / "mvc.py")
    assert run("grade", str(cls), "--out", str(grades), "--no-hidden").returncode == 0
    kept = json.loads((grades / "ann" / "results.json").read_text())
    (grades / "ben" / "results.json").unlink()           # the interrupted run never reached ben
    proc = run("grade", str(cls), "--out", str(grades), "--no-hidden", "--resume")
    assert proc.returncode == 0, proc.stderr
    assert json.loads((grades / "ann" / "results.json").read_text()) == kept
    rows = {r["submission"]: r for r in csv.DictReader(open(grades / "gradebook.csv"))}
    assert float(rows["ann"]["total"]) == kept["score"] > 0
    assert float(rows["ben"]["total"]) == 0 and float(rows["ben"]["max"]) == kept["max_score"]
    assert rows["ann"]["exercise 1.4"] != "0"
