"""The lecture decks (cagelab.book.slides): one reveal.js section per slide, speaker notes,
math left for the local MathJax, reveal.js and MathJax copied beside the HTML, links between
each deck and its chapter, and nothing fetched from the network."""
from __future__ import annotations

import re

import pytest

from cagelab.book import slides
from cagelab.grading.exercises import ROOT

DECK = """# A title

First slide, inline math $a_i + b^2 < c$.

Note:

What to say on the first slide.

---

## Display

$$\\lambda_i(\\eta) = \\frac{w_i}{\\sum_j w_j}$$

---

## Code

```python
x = 1
# the next lines are neither a separator nor notes
---
Note:
```

---

## Last
"""


def _sections(text):
    return re.findall(r'<section id="slide-(\d+)"[^>]*>', text)


def _sources(text):
    return re.findall(r'<(?:script|link|img)\b[^>]*\b(?:src|href)\s*=\s*["\']([^"\']+)["\']', text,
                      flags=re.I)


@pytest.fixture
def built(tmp_path):
    md = tmp_path / "04_deck.md"
    md.write_text(DECK, encoding="utf-8")
    out = slides.build_deck(md, tmp_path / "out")
    return out, out.read_text(encoding="utf-8")


def test_split_ignores_separators_and_notes_in_code():
    parts = slides.split_slides(DECK)
    assert len(parts) == 4, parts
    assert "---" in parts[2] and "x = 1" in parts[2]
    assert slides.split_notes(parts[2]) == (parts[2], "")
    body, notes = slides.split_notes(parts[0])
    assert "inline math" in body and notes == "What to say on the first slide."


def test_one_section_per_slide_and_title(built):
    out, text = built
    assert out.name == "04_deck.html"
    assert _sections(text) == ["1", "2", "3", "4"]
    assert "<title>A title</title>" in text


def test_speaker_notes_are_asides(built):
    _, text = built
    notes = re.findall(r'<aside class="notes">(.*?)</aside>', text, flags=re.S)
    assert len(notes) == 1 and "What to say" in notes[0]
    first = re.search(r'<section id="slide-1"[^>]*>(.*?)</section>', text, flags=re.S).group(1)
    assert "What to say" not in first.split('<aside class="notes">')[0]


def test_math_is_kept_for_mathjax(built):
    _, text = built
    assert r"\(a_i + b^2 &lt; c\)" in text            # inline, escaped HTML, TeX untouched
    assert r"\[\lambda_i(\eta) = \frac{w_i}{\sum_j w_j}\]" in text
    assert "<em>" not in text                          # underscores not read as emphasis
    assert "RevealMath.MathJax3" in text and 'mathjax: "mathjax/tex-chtml.js"' in text


def test_code_is_preformatted(built):
    _, text = built
    code = re.search(r"<pre><code[^>]*>(.*?)</code></pre>", text, flags=re.S)
    assert code and "x" in code.group(1) and "---" in code.group(1)


def test_reveal_and_mathjax_are_local(built):
    out, text = built
    sources = _sources(text)
    for local in ("reveal/dist/reveal.js", "reveal/dist/reveal.css", "reveal/plugin/notes/notes.js",
                  "reveal/plugin/math/math.js", "mathjax/tex-chtml.js"):
        assert (out.parent / local).is_file(), local
    assert "reveal/dist/reveal.js" in sources
    assert any((out.parent / "mathjax" / "output" / "chtml" / "fonts").rglob("*.woff"))
    assert any((out.parent / "reveal" / "dist" / "theme" / "fonts").rglob("*.woff"))
    assert not [s for s in sources if re.match(r"^(https?:)?//", s)], sources
    assert "RevealNotes" in text


def test_deck_links_to_its_chapter(built):
    _, text = built
    assert 'href="../chapters/04_deck.html"' in text and 'href="index.html"' in text


def test_course_decks_build(tmp_path):
    decks = sorted((ROOT / "lectures").glob("*.md"))
    assert decks, "no deck in lectures/"
    built = slides.build_all(ROOT / "lectures", tmp_path)
    index = (tmp_path / "index.html").read_text(encoding="utf-8")
    titles = []
    for md, out in zip(decks, built):
        text = out.read_text(encoding="utf-8")
        parts = slides.split_slides(md.read_text(encoding="utf-8"))
        assert len(_sections(text)) == len(parts) > 5
        assert '<aside class="notes">' in text, f"{md.name}: no speaker notes"
        assert not [s for s in _sources(text) if re.match(r"^(https?:)?//", s)]
        assert r"\(" in text or r"\[" in text
        assert (ROOT / "chapters" / f"{md.stem}.ipynb").is_file(), f"{md.name}: no chapter"
        title = slides.deck_title(parts, md.stem)
        assert f">{title}</a>" in index
        titles.append(title)
    assert len(set(titles)) == len(titles), f"decks share a title: {titles}"


def test_command_line(tmp_path, capsys):
    assert slides.main([str(ROOT / "lectures"), str(tmp_path)]) == 0
    assert (tmp_path / "01_mvc.html").is_file()
    assert "wrote" in capsys.readouterr().out


def test_deck_figures_are_made_by_their_chapter():
    """Every figure a deck shows (``../figures/NAME.png``) is saved by its chapter's notebook
    (``plotting.save_figure(..., "NAME")``) when the book is built: never copied by hand."""
    import nbformat

    for md in sorted((ROOT / "lectures").glob("*.md")):
        shown = re.findall(r"!\[[^\]]+\]\(\.\./figures/([a-z0-9-]+)\.png\)", md.read_text(encoding="utf-8"))
        notebook = ROOT / "chapters" / f"{md.stem}.ipynb"
        if not notebook.is_file():
            continue
        nb = nbformat.read(notebook, as_version=4)
        code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
        saved = set(re.findall(r'save_figure\(\w+, "([a-z0-9-]+)"\)', code))
        assert shown or not saved, f"{md.name}: shows none of the figures its chapter saves {saved}"
        assert set(shown) <= saved, f"{md.name}: figures no cell saves: {set(shown) - saved}"


def test_decks_built_without_the_book_name_their_missing_figures(tmp_path):
    """`cagelab slides` alone cannot make the chapters' figures (the book build executes the
    notebooks that save them): the missing ones are listed, not silently broken."""
    (tmp_path / "lectures").mkdir()
    deck = tmp_path / "lectures" / "07_x.md"
    deck.write_text("# A deck\n\n---\n\n![a figure](../figures/not-made.png)\n", encoding="utf-8")
    built = slides.build_all(tmp_path / "lectures", tmp_path / "out")
    assert slides.missing_images(built) == [(tmp_path / "figures" / "not-made.png").resolve()]
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "not-made.png").write_bytes(b"\x89PNG")
    assert slides.missing_images(built) == []
