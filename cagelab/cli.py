"""``cagelab``: the course's command line.

    cagelab sync [--check]          regenerate exercises/ from solutions/
    cagelab check [1.3] [DIR]       a student's feedback: points per exercise, what to fix
                                    (one exercise, or --chapter mvc)
    cagelab grade DIR... [--out D]  an instructor's grading: results.json per submission + gradebook.csv
                                    (student code in a sandboxed worker; --jobs N in parallel)
    cagelab release OUT             the student version of the course
    cagelab gradescope [ZIP]        the Gradescope autograder (same sandboxed grading)
    cagelab slides [--out D]        build the lecture decks to HTML slides
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from cagelab.grading.exercises import ROOT


def _sync(args):
    from cagelab.grading.exercises import out_of_date, sync
    if not (ROOT / "solutions").is_dir():
        print("no solutions/ here (a student's copy): exercises/ is yours to edit")
        return 0
    if args.check:
        stale = out_of_date()
        for p in stale:
            print(f"out of date: {p.relative_to(ROOT)}")
        if stale:
            print("run `cagelab sync` and commit exercises/")
            return 1
        print("exercises/ is up to date")
        return 0
    written = sync()
    for p in written:
        print(f"wrote {p.relative_to(ROOT)}")
    print(f"exercises/ is up to date ({len(written)} file(s) written)")
    return 0


def _check(args):
    from cagelab.grading.run import collection_errors, format_table, run_tests, score
    directory, chapter, exercise = _check_targets(args)
    chapters = [chapter] if chapter else None
    results = run_tests(directory, chapters=chapters, hidden=False)
    if not results:
        print(f"no chapter module with tests found in {directory}")
        return 1
    table = score(results, chapters)
    if exercise:
        table = {exercise: table[exercise]}
        results = table[exercise]["tests"]
    print(f"Checking {directory} (visible tests; grading adds hidden ones)\n")
    print(format_table(table))
    chapters = sorted({r["nodeid"].split("/")[1] for r in results})
    errors = collection_errors(chapters, hidden=False)
    if errors:
        print("\nTest files that could not be loaded (their checks are missing above):")
        for e in errors:
            print(f"- {e['path']}: {e['message']}")
    return 0 if all(r["passed"] for r in results) and not errors else 1


def _check_targets(args):
    """``(directory, chapter or None, exercise id or None)`` from ``check [TARGET] [--chapter]``,
    where TARGET is an exercise ("1.3") or a directory; a clear error for what does not exist."""
    from cagelab.grading.exercises import CHAPTER_MODULES, list_exercises
    directory, chapter, exercise = ROOT / "exercises", args.chapter, None
    for target in args.targets:
        if re.fullmatch(r"\d+\.\d+", target):
            exercise = target
        else:
            directory = Path(target)
    if not directory.is_dir():
        raise FileNotFoundError(f"no such directory: {directory}")
    if exercise:
        number = int(exercise.split(".")[0])
        if not 1 <= number <= len(CHAPTER_MODULES):
            raise FileNotFoundError(f"no exercise {exercise}: the chapters are 1 to {len(CHAPTER_MODULES)}")
        if chapter and chapter != CHAPTER_MODULES[number - 1]:
            raise FileNotFoundError(f"exercise {exercise} belongs to chapter {CHAPTER_MODULES[number - 1]}, not {chapter}")
        chapter = CHAPTER_MODULES[number - 1]
    if chapter is None:
        return directory, None, None
    if chapter not in CHAPTER_MODULES:
        raise FileNotFoundError(f"no chapter {chapter!r}: the chapters are {', '.join(CHAPTER_MODULES)}")
    if not (directory / f"{chapter}.py").exists():
        raise FileNotFoundError(f"{directory} has no {chapter}.py")
    if exercise and exercise not in {e.id for e in list_exercises(chapter, directory)}:
        known = ", ".join(e.id for e in list_exercises(chapter, directory))
        raise FileNotFoundError(f"no exercise {exercise} in {chapter}.py (its exercises: {known})")
    return directory, chapter, exercise


def _grade(args):
    from cagelab.grading.run import (find_submissions, grade_submission, resumed_submission, write_atomically,
                                     write_gradebook)
    from tqdm import tqdm

    from cagelab.grading.sandbox import Limits, sandbox_problem
    worker = "unsafe" if args.unsafe else "sandbox"
    if not args.unsafe:
        problem = sandbox_problem()
        if problem:
            print(f"cagelab grade: the sandbox for student code cannot be made here: {problem}.\n"
                  "Refusing to run submissions without it; --unsafe grades anyway and marks every "
                  "result \"not isolated\".", file=sys.stderr)
            return 2
    limits = Limits(memory_mb=args.memory, cpu_seconds=args.timeout, call_seconds=args.call_timeout)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    submissions = find_submissions(args.submissions)
    graded, reasons = {}, {}

    def one(name):
        """Grade one submission and write its results.json (in this, the grader's process);
        with --resume, a submission an earlier run finished is read back instead."""
        done = out / name / "results.json"
        if args.resume and done.exists():
            payload = json.loads(done.read_text())
            return (name, payload, *resumed_submission(payload))
        payload, table, reason = grade_submission(submissions[name], hidden=not args.no_hidden,
                                                  timeout=args.timeout, worker=worker, limits=limits)
        (out / name).mkdir(exist_ok=True)
        write_atomically(out / name / "results.json", json.dumps(payload, indent=1))
        return name, payload, table, reason

    # Each submission is its own test process and worker: threads only wait for them.
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(one, name) for name in submissions]
        with tqdm(total=len(futures), desc="grading", unit="submission", file=sys.stderr,
                  disable=len(futures) < 2) as bar:
            for future in as_completed(futures):
                name, payload, graded[name], reasons[name] = future.result()
                bar.write(f"{name}: {payload['score']:g} / {payload['max_score']:g}  -> "
                          f"{out / name / 'results.json'}", file=sys.stdout)
                bar.update()
    graded = {name: graded[name] for name in submissions}      # the gradebook in class order
    write_gradebook(out / "gradebook.csv", graded, reasons)
    print(f"gradebook: {out / 'gradebook.csv'}")
    return 0


def _release(args):
    from cagelab.grading.release import release
    files = release(args.out)
    print(f"student version written to {args.out} ({len(files)} files; no solutions/, no hidden tests)")
    return 0


def _gradescope(args):
    from cagelab.grading.gradescope import build_zip
    count = build_zip(args.out)
    print(f"Gradescope autograder written to {args.out} ({count} files; upload it as the assignment's "
          "autograder: setup.sh installs bubblewrap and the requirements, run_autograder grades)")
    return 0


def _slides(args):
    from cagelab.book.slides import build_all, missing_images
    written = build_all(ROOT / "lectures", Path(args.out))
    for p in written:
        print(f"wrote {p}")
    missing = missing_images(written)
    if missing:
        # The decks show the chapters' own figures, which the book build makes by
        # executing the notebooks: decks built alone would show broken images.
        print(f"{len(missing)} figure(s) the decks show are not built yet, e.g. {missing[0]}: "
              "`make book` executes the chapters, makes them and builds the decks.", file=sys.stderr)
        return 1
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(prog="cagelab", description="Tooling of the cage-deformation course.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("sync", help="regenerate exercises/ from solutions/ (the one-source rule)")
    p.add_argument("--check", action="store_true", help="only report whether exercises/ is up to date")
    p.set_defaults(run=_sync)

    p = sub.add_parser("check", help="run the autograder's visible tests on your exercises")
    p.add_argument("targets", nargs="*", metavar="EXERCISE|DIR",
                   help="one exercise (e.g. 1.3) and/or the implementation directory (default: exercises/)")
    p.add_argument("--chapter", help="only this chapter module (e.g. mvc)")
    p.set_defaults(run=_check)

    p = sub.add_parser("grade", help="grade submissions: Gradescope results.json each, and a gradebook")
    p.add_argument("submissions", nargs="+", help="submission directories, or folders of them")
    p.add_argument("--out", default="grades", help="output directory (default: grades/)")
    p.add_argument("--no-hidden", action="store_true", help="leave the hidden tests out")
    p.add_argument("--timeout", type=float, default=900, help="seconds allowed per submission (default 900)")
    p.add_argument("--call-timeout", type=float, default=120,
                   help="seconds allowed per call into student code (default 120)")
    p.add_argument("--memory", type=int, default=4096, help="memory limit of student code in MB (default 4096)")
    p.add_argument("--jobs", type=int, default=1, help="submissions graded at the same time (default 1)")
    p.add_argument("--resume", action="store_true",
                   help="keep the results.json an interrupted run already wrote; grade the rest")
    p.add_argument("--unsafe", action="store_true",
                   help="grade even where the sandbox cannot be made (results say \"not isolated\")")
    p.set_defaults(run=_grade)

    p = sub.add_parser("release", help="write the student version of the course")
    p.add_argument("out", help="a new directory")
    p.set_defaults(run=_release)

    p = sub.add_parser("gradescope", help="write the Gradescope autograder zip (setup.sh, run_autograder)")
    p.add_argument("out", nargs="?", default="autograder.zip", help="the zip to write (default autograder.zip)")
    p.set_defaults(run=_gradescope)

    p = sub.add_parser("slides", help="build the lecture decks (lectures/*.md) to HTML slides")
    p.add_argument("--out", default=str(ROOT / "_build" / "html" / "lectures"))
    p.set_defaults(run=_slides)

    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except (FileNotFoundError, FileExistsError, RuntimeError) as e:
        print(f"cagelab {args.command}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
