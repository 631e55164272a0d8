"""Build the book and the lecture decks once per state of the sources.

``python -m cagelab.book.build`` (what ``make book`` runs) executes every chapter with
``jupyter-book build --all .`` and then builds the decks (``cagelab.book.slides``) into
``_build/html/lectures/``. It records a digest of the sources in ``_build/html/.cagelab-build``
and does nothing when the book on disk was built from the same sources, so the browser test
(``tests/tooling/test_browser.py``, part of ``make test``) and ``make book`` build it only once
in CI. ``--force`` rebuilds anyway.

The kernels run with an IPython profile (under ``_build/ipython``) that makes ``tqdm.auto``
plain text (see ``cagelab.book.text_progress``): no widget state in the pages.
"""
from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

from cagelab.book import slides, text_progress
from cagelab.grading.exercises import ROOT

#: What the built book depends on, as globs relative to the course root.
SOURCES = ["_config.yml", "_toc.yml", "references.bib", "requirements.txt", "_static/*", "_extra/*",
           "chapters/*.ipynb", "chapters/*.md", "lectures/*", "solutions/*.py",
           "exercises/*.py", "cagelab/**/*.py", "cagelab/data/*"]
STAMP = ".cagelab-build"


def sources_digest(root=ROOT):
    """SHA-256 over the names and contents of the book's sources."""
    root = Path(root)
    h = hashlib.sha256()
    files = sorted({p for pattern in SOURCES for p in root.glob(pattern) if p.is_file()})
    for path in files:
        h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def html_dir(root=ROOT):
    return Path(root) / "_build" / "html"


def is_fresh(root=ROOT):
    """True when ``_build/html`` was built by :func:`build` from the current sources."""
    stamp = html_dir(root) / STAMP
    return stamp.is_file() and stamp.read_text().strip() == sources_digest(root)


def _jupyter_book():
    beside = Path(sys.executable).with_name("jupyter-book")
    found = str(beside) if beside.is_file() else shutil.which("jupyter-book")
    if not found:
        raise FileNotFoundError("jupyter-book not found: install requirements.txt")
    return found


def _ipython_profile(root):
    """An IPython directory whose default profile installs the text progress bars."""
    ipython_dir = Path(root) / "_build" / "ipython"
    startup = ipython_dir / "profile_default" / "startup"
    startup.mkdir(parents=True, exist_ok=True)
    (startup / "00-cagelab-text-progress.py").write_text(text_progress.STARTUP)
    return ipython_dir


def build(root=ROOT, force=False, log=print):
    """Build the book and the decks unless they are fresh. Returns ``_build/html``."""
    root, out = Path(root), html_dir(root)
    if not force and is_fresh(root):
        log(f"{out} is up to date with the sources (--force rebuilds)")
        return out
    digest = sources_digest(root)
    (out / STAMP).unlink(missing_ok=True)
    # what the notebooks write for the book (scenes, the decks' figures), fresh each build
    files = root / "_build" / "book_files"
    shutil.rmtree(files, ignore_errors=True)
    files.mkdir(parents=True)
    env = dict(os.environ, IPYTHONDIR=str(_ipython_profile(root)))
    env.setdefault("PYVISTA_OFF_SCREEN", "true")
    subprocess.run([_jupyter_book(), "build", "--all", str(root)], cwd=root, env=env, check=True)
    for path in slides.build_all(root / "lectures", out / "lectures"):
        log(f"wrote {path}")
    (out / STAMP).write_text(digest + "\n")
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m cagelab.book.build", description=__doc__.split("\n\n")[0])
    parser.add_argument("--force", action="store_true", help="rebuild even when the book is fresh")
    args = parser.parse_args(argv)
    try:
        build(force=args.force)
    except subprocess.CalledProcessError as e:
        print(f"book build failed: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
