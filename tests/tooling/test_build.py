"""cagelab.book.build: the book is built once per state of its sources (the browser test and
`make book` share one build in CI), and its kernels get the text progress bars."""
from __future__ import annotations

import subprocess

import pytest

from cagelab.book import build, text_progress


@pytest.fixture
def course(tmp_path):
    (tmp_path / "_config.yml").write_text("title: t\n")
    (tmp_path / "chapters").mkdir()
    (tmp_path / "chapters" / "intro.md").write_text("# Intro\n")
    (tmp_path / "lectures").mkdir()
    (tmp_path / "_build" / "html").mkdir(parents=True)
    return tmp_path


def test_digest_follows_the_sources(course):
    first = build.sources_digest(course)
    assert build.sources_digest(course) == first
    (course / "chapters" / "intro.md").write_text("# Intro, edited\n")
    assert build.sources_digest(course) != first
    (course / "_build" / "html" / "page.html").write_text("built")   # outputs do not count
    (course / "chapters" / "intro.md").write_text("# Intro\n")
    assert build.sources_digest(course) == first


def test_a_fresh_build_is_not_redone(course, monkeypatch):
    def no_build(*args, **kwargs):
        raise AssertionError("built again")

    monkeypatch.setattr(subprocess, "run", no_build)
    assert not build.is_fresh(course)
    (course / "_build" / "html" / build.STAMP).write_text(build.sources_digest(course) + "\n")
    assert build.is_fresh(course)
    messages = []
    assert build.build(course, log=messages.append) == course / "_build" / "html"
    assert "up to date" in messages[0]
    (course / "lectures" / "01_x.md").write_text("# Deck\n")            # a new deck: stale
    assert not build.is_fresh(course)
    with pytest.raises(AssertionError, match="built again"):
        build.build(course, log=messages.append)
    assert not (course / "_build" / "html" / build.STAMP).exists()    # stale stamp removed


def test_kernels_get_the_text_progress_profile(course):
    ipython_dir = build._ipython_profile(course)
    startup = ipython_dir / "profile_default" / "startup" / "00-cagelab-text-progress.py"
    assert startup.read_text() == text_progress.STARTUP
