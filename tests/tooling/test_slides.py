"""The offline slide builder (cagelab.book.slides): one section per slide, math left for a local
MathJax, nothing fetched from the network."""
from __future__ import annotations

import re

import pytest

from cagelab.book import slides
from cagelab.grading.exercises import ROOT

DECK = """# A title

First slide, inline math $a_i + b^2 < c$.

---

## Display

$$\\lambda_i(\\eta) = \\frac{w_i}{\\sum_j w_j}$$

---

## Code

```python
x = 1
# the next line is not a separator
---
```

---

## Last
"""


def _sections(text):
    return re.findall(r'<section class="slide" id="slide-(\d+)">', text)


def _script_sources(text):
    return re.findall(r'<script\b[^>]*\bsrc\s*=\s*["\']([^"\']+)["\']', text, flags=re.I)


@pytest.fixture
def built(tmp_path):
    md = tmp_path / "deck.md"
    md.write_text(DECK, encoding="utf-8")
    out = slides.build_deck(md, tmp_path / "out")
    return out, out.read_text(encoding="utf-8")


def test_split_ignores_separators_in_code():
    parts = slides.split_slides(DECK)
    assert len(parts) == 4, parts
    assert "---" in parts[2] and "x = 1" in parts[2]


def test_one_section_per_slide(built):
    out, text = built
    assert out.name == "deck.html"
    assert _sections(text) == ["1", "2", "3", "4"]
    assert "<title>A title</title>" in text


def test_math_is_kept_for_mathjax(built):
    _, text = built
    assert r"\(a_i + b^2 &lt; c\)" in text            # inline, escaped HTML, TeX untouched
    assert r"\[\lambda_i(\eta) = \frac{w_i}{\sum_j w_j}\]" in text
    assert "<em>" not in text                          # underscores not read as emphasis


def test_code_is_preformatted(built):
    _, text = built
    code = re.search(r"<pre><code[^>]*>(.*?)</code></pre>", text, flags=re.S)
    assert code and "x" in code.group(1) and "---" in code.group(1)


def test_mathjax_is_local(built):
    out, text = built
    sources = _script_sources(text)
    assert "mathjax/tex-chtml.js" in sources
    assert (out.parent / "mathjax" / "tex-chtml.js").is_file()
    assert any((out.parent / "mathjax" / "output" / "chtml" / "fonts").rglob("*.woff"))
    assert not [s for s in sources if re.match(r"^(https?:)?//", s)], sources
    assert not re.search(r"""(?:src|href)\s*=\s*["'](?:https?:)?//""", text, flags=re.I)


def test_navigation_and_counter(built):
    _, text = built
    assert 'id="counter"' in text
    for key in ("ArrowRight", "ArrowLeft", '" "'):
        assert key in text


def test_course_deck_builds(tmp_path):
    decks = sorted((ROOT / "lectures").glob("*.md"))
    assert decks, "no deck in lectures/"
    built = slides.build_all(ROOT / "lectures", tmp_path)
    assert (tmp_path / "index.html").is_file()
    for md, out in zip(decks, built):
        text = out.read_text(encoding="utf-8")
        assert len(_sections(text)) == len(slides.split_slides(md.read_text(encoding="utf-8"))) > 5
        assert not [s for s in _script_sources(text) if re.match(r"^(https?:)?//", s)]
        assert r"\(" in text or r"\[" in text


def test_command_line(tmp_path, capsys):
    assert slides.main([str(ROOT / "lectures"), str(tmp_path)]) == 0
    assert (tmp_path / "01_mvc.html").is_file()
    assert "wrote" in capsys.readouterr().out
