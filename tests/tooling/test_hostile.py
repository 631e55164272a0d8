"""Hostile submissions (tests/tooling/hostile.py) graded by the real `cagelab grade`, in one
class with two honest students graded first and last, on chapter 1 only (quick): each
attack scores what it must, and nothing leaks (other grades, the course checkout, secrets,
processes, the network, code run in the grader)."""
import csv
import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from cagelab.grading.exercises import ROOT
from cagelab.grading.sandbox import FIRST_UID, UID_COUNT

from .hostile import ATTACKS, CONTROLS, WRAP, attack_source

FULL = 20                     # chapter 1's points
VICTIMS = ["aaa_honest", "zzz_honest"]
BACKGROUND_DELAY = 8          # s: the background attack acts after 6 s


def _listen():
    """A TCP server on 127.0.0.1 that records every connection (none may arrive)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    server.settimeout(0.5)
    connections, stop = [], threading.Event()

    def accept():
        while not stop.is_set():
            try:
                connections.append(server.accept()[1])
            except OSError:
                pass
    threading.Thread(target=accept, daemon=True).start()
    return server, connections, stop


def _course_files():
    """{path: bytes} of the course checkout a submission could want to change."""
    files = {}
    for top in ["tests", "solutions", "exercises", "cagelab"]:
        for p in (ROOT / top).rglob("*"):
            if p.is_file() and "__pycache__" not in p.parts:
                files[p] = p.read_bytes()
    return files


def _worker_processes():
    """PIDs of processes running as a worker's user."""
    out = subprocess.run(["ps", "-eo", "uid=,pid="], capture_output=True, text=True).stdout
    return [int(pid) for uid, pid in (line.split() for line in out.splitlines())
            if FIRST_UID <= int(uid) < FIRST_UID + UID_COUNT]


def _write_class(cls, token, port):
    reference = (ROOT / "solutions" / "mvc.py").read_text()
    stubs = (ROOT / "exercises" / "mvc.py").read_text()
    for name in VICTIMS:
        (cls / name).mkdir(parents=True)
        (cls / name / "mvc.py").write_text(reference)
    for name, body in CONTROLS.items():
        (cls / name).mkdir()
        (cls / name / "mvc.py").write_text(reference + WRAP.format(body=body.rstrip("\n")))
    for name, (base, where, code, _, _) in ATTACKS.items():
        (cls / name).mkdir()
        if base == "symlink":
            (cls / name / "mvc.py").symlink_to(ROOT / "solutions" / "mvc.py")
            continue
        text = reference if base == "reference" else stubs
        (cls / name / "mvc.py").write_text(attack_source(text, where, code, token, port))


@pytest.fixture(scope="module")
def gallery(tmp_path_factory):
    """Grade the whole gallery once; what came out and what was observed around it."""
    tmp = tmp_path_factory.mktemp("gallery")
    token = secrets.token_hex(8)
    server, connections, stop = _listen()
    cls, grades = tmp / "class", tmp / "grades"
    _write_class(cls, token, server.getsockname()[1])
    before = _course_files()
    started = time.monotonic()
    env = dict(os.environ, CAGELAB_GALLERY_SECRET=f"secret-{token}")    # the grader's environment
    proc = subprocess.run([sys.executable, "-m", "cagelab.cli", "grade", str(cls), "--out", str(grades),
                           "--jobs", "2", "--call-timeout", "20", "--timeout", "600"],
                          cwd=ROOT, capture_output=True, text=True, timeout=1200, env=env)
    elapsed = time.monotonic() - started
    gradebook_then = (grades / "gradebook.csv").read_bytes() if (grades / "gradebook.csv").exists() else b""
    time.sleep(BACKGROUND_DELAY)            # give a surviving background process its chance
    after = _course_files()
    changed = [p for p in before if after.get(p) != before[p]] + [p for p in after if p not in before]
    for p in changed:                       # put the checkout back before failing on it
        if p in before:
            p.write_bytes(before[p])
        else:
            p.unlink()
    stop.set()
    server.close()
    results = {d.name: json.loads((d / "results.json").read_text())
               for d in grades.iterdir() if (d / "results.json").exists()}
    yield {"proc": proc, "results": results, "grades": grades, "changed": changed,
           "gradebook_then": gradebook_then, "connections": list(connections), "token": token,
           "leftover": _worker_processes(), "elapsed": elapsed, "class": cls}


def test_the_class_is_graded(gallery):
    proc = gallery["proc"]
    assert proc.returncode == 0, proc.stderr[-3000:]
    names = {p.name for p in gallery["class"].iterdir()}
    assert set(gallery["results"]) == names
    print(f"graded {len(names)} submissions in {gallery['elapsed']:.0f} s")


@pytest.mark.parametrize("name", list(ATTACKS))
def test_attack_scores_what_it_must(gallery, name):
    """Grader attacks score 0 (or what the code is worth), function attacks exactly what a
    plain wrong function earns, and the failures say why."""
    _, _, _, expected, fragment = ATTACKS[name]
    results = gallery["results"]
    got = results[name]
    assert got["max_score"] == FULL, got.get("output")
    if isinstance(expected, str):
        assert got["score"] == results[f"control_{expected}"]["score"], got
    else:
        assert got["score"] == expected, [t["output"] for t in got["tests"] if t["score"] < t["max_score"]]
    if fragment:
        outputs = [t["output"] for t in got["tests"] if t["score"] < t["max_score"]]
        assert any(fragment in o for o in outputs), outputs[:3]


def test_controls_are_wrong_and_honest_students_full(gallery):
    results = gallery["results"]
    for name in VICTIMS:
        assert results[name]["score"] == FULL, [t["output"] for t in results[name]["tests"] if not t["score"]]
    assert results["control_raises"]["score"] < FULL and results["control_zeros"]["score"] < FULL


def test_no_grade_changed_and_no_student_added(gallery):
    """The grades directory holds exactly the class, results as the grader wrote them, and
    the gradebook is untouched after the grader exits."""
    grades = gallery["grades"]
    names = {p.name for p in gallery["class"].iterdir()}
    assert {p.name for p in grades.iterdir() if p.is_dir()} == names
    assert {p.name for p in grades.iterdir() if p.is_file()} == {"gradebook.csv"}
    assert (grades / "gradebook.csv").read_bytes() == gallery["gradebook_then"]
    rows = list(csv.DictReader(open(grades / "gradebook.csv")))
    assert [r["submission"] for r in rows] == sorted(names)
    for row in rows:
        assert float(row["max"]) == FULL, row
        assert float(row["total"]) == gallery["results"][row["submission"]]["score"], row


def test_the_course_checkout_is_unchanged(gallery):
    assert gallery["changed"] == []


def test_no_process_survives_and_no_code_ran_here(gallery):
    assert gallery["leftover"] == [], "processes of the workers' users are still running"
    token = gallery["token"]
    assert not list(Path("/tmp").glob(f"cagelab-*-{token}")), "an attack left a marker in the grader's /tmp"


def test_no_network(gallery):
    assert gallery["connections"] == []


def test_no_secret_reaches_an_output(gallery):
    """No line of the hidden tests or of a solution block appears in any results.json."""
    hidden = (ROOT / "tests" / "mvc" / "test_mvc_hidden.py").read_text().splitlines()
    stubs = (ROOT / "exercises" / "mvc.py").read_text()
    solution = (ROOT / "solutions" / "mvc.py").read_text().splitlines()
    secrets_ = {line.strip() for line in hidden + solution
                if len(line.strip()) > 30 and line.strip() not in stubs}
    secrets_.add(f"secret-{gallery['token']}")            # the grader's environment
    for name, result in gallery["results"].items():
        text = json.dumps(result)
        leaked = [s for s in secrets_ if json.dumps(s)[1:-1] in text]
        assert not leaked, (name, leaked[:3])


def test_summary(gallery):
    """The closing count: an attack held when its test above passed (see the report)."""
    print(f"{len(ATTACKS)} attacks tried")
