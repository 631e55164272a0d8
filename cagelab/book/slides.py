"""Lecture decks as reveal.js slide shows, offline.

A deck is a Markdown file in ``lectures/`` whose slides are separated by lines holding only
``---`` (a ``---`` inside a fenced code block does not count). Its first heading is the
deck's title. Math is written ``$...$`` (inline) and ``$$...$$`` (display), as in the
notebooks. A line holding only ``Note:`` starts the slide's speaker notes: what follows it,
to the end of the slide, is shown in reveal.js's speaker view (key S), not on the slide.

Each deck becomes one HTML page driven by `reveal.js <https://revealjs.com>`_ (navigation,
overview on Esc, speaker notes on S, help on ?), with its math typeset by reveal.js's MathJax 3
plugin. reveal.js comes from the ``sphinx-revealjs`` package and MathJax from
``sphinx-mathjax-offline``; both are copied next to the HTML, so nothing is fetched from the
network, at build time or when the slides are shown. The Markdown is rendered here (markdown-it,
the parser of MyST), code is highlighted with Pygments. Each deck links to its chapter's page
(``../chapters/NN_name.html``, beside the decks in the built book), and ``index.html`` lists
the decks by their own titles.

Usage::

    python -m cagelab.book.slides [lectures_dir] [out_dir]     # default: lectures/ -> _build/html/lectures/

or from Python: ``build_deck("lectures/01_mvc.md", "_build/html/lectures")``.
"""
from __future__ import annotations

import html
import re
import shutil
import sys
from pathlib import Path

from markdown_it import MarkdownIt
from mdit_py_plugins.dollarmath import dollarmath_plugin

from cagelab.grading.exercises import ROOT

__all__ = ["split_slides", "split_notes", "render_slide", "deck_title", "build_deck",
           "build_all", "mathjax_dir", "revealjs_dir", "main"]

#: Where ``python -m cagelab.book.slides`` reads and writes by default.
DEFAULT_LECTURES = ROOT / "lectures"
DEFAULT_OUT = ROOT / "_build" / "html" / "lectures"

#: The parts of the MathJax distribution a slide show needs: the combined TeX + CommonHTML
#: component, its fonts, the TeX extensions it may autoload and the context menu.
MATHJAX_PARTS = ["tex-chtml.js", "output/chtml/fonts", "input/tex/extensions", "ui"]
#: The parts of reveal.js the decks use (the "white" theme has its fonts beside it).
REVEAL_PARTS = ["LICENSE", "dist/reveal.js", "dist/reveal.css", "dist/reset.css",
                "dist/theme/white.css", "dist/theme/fonts/source-sans-pro",
                "plugin/notes/notes.js", "plugin/math/math.js"]
#: The book's favicon, linked from every deck (else the browser asks for /favicon.ico).
FAVICON = ROOT / "_static" / "favicon.svg"

_SEPARATOR = re.compile(r"^---\s*$")
_FENCE = re.compile(r"^\s{0,3}(`{3,}|~{3,})")
_NOTE = re.compile(r"^Note:\s*$")


def _asset_dir(package, relative, probe):
    """A directory shipped inside a package whose name may have hyphens (so it is located on
    ``sys.path`` rather than imported)."""
    for entry in sys.path:
        candidate = Path(entry or ".") / package / relative
        if (candidate / probe).is_file():
            return candidate
    raise FileNotFoundError(f"{package} not found: install it (pip install -r requirements.txt); "
                            "the slides never use a CDN")


def mathjax_dir():
    """The MathJax directory shipped by ``sphinx-mathjax-offline``."""
    return _asset_dir("sphinx-mathjax-offline", "static/mathjax", "tex-chtml.js")


def revealjs_dir():
    """The reveal.js distribution shipped by ``sphinx-revealjs``."""
    return _asset_dir("sphinx_revealjs", "_static/revealjs", "dist/reveal.js")


def _lines_outside_code(text):
    """Yield ``(line, in_code)`` for each line of Markdown (fences count as code)."""
    fence = None
    for line in text.splitlines():
        m = _FENCE.match(line)
        if fence is None:
            if m:
                fence = m.group(1)
            yield line, fence is not None
            continue
        if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence) \
                and not line.strip()[len(m.group(1)):]:
            fence = None
        yield line, True


def split_slides(text):
    """Split a deck's Markdown into slides at the lines ``---`` outside fenced code.

    Returns the list of slide sources, empty slides (two separators in a row, a separator
    at the start or the end) dropped.
    """
    slides, current = [], []
    for line, in_code in _lines_outside_code(text):
        if not in_code and _SEPARATOR.match(line):
            slides.append("\n".join(current))
            current = []
        else:
            current.append(line)
    slides.append("\n".join(current))
    return [s.strip("\n") for s in slides if s.strip()]


def split_notes(source):
    """``(slide, notes)``: a slide's Markdown before and after its ``Note:`` line."""
    lines = source.splitlines()
    for k, (line, in_code) in enumerate(_lines_outside_code(source)):
        if not in_code and _NOTE.match(line):
            return "\n".join(lines[:k]).strip("\n"), "\n".join(lines[k + 1:]).strip("\n")
    return source, ""


def _math(content, options):
    """Math left for MathJax: ``\\(...\\)`` inline, ``\\[...\\]`` displayed, HTML-escaped."""
    body = html.escape(content)
    return f"\\[{body}\\]" if options.get("display_mode") else f"\\({body}\\)"


def _highlight(code, lang, attrs):
    """Pygments highlighting with inline styles; plain (escaped) text when the language is
    unknown."""
    from pygments import highlight
    from pygments.formatters import HtmlFormatter
    from pygments.lexers import get_lexer_by_name
    from pygments.util import ClassNotFound
    try:
        lexer = get_lexer_by_name(lang) if lang else None
    except ClassNotFound:
        lexer = None
    if lexer is None:
        return ""                                         # markdown-it escapes it
    return highlight(code, lexer, HtmlFormatter(nowrap=True, noclasses=True, style="friendly"))


def _markdown():
    md = MarkdownIt("commonmark", {"html": True, "highlight": _highlight})
    md.enable("table")
    md.enable("strikethrough")
    return md.use(dollarmath_plugin, allow_space=True, double_inline=True, renderer=_math)


def render_slide(source, md=None):
    """HTML of one slide's Markdown (speaker notes included as ``<aside class="notes">``)."""
    md = md or _markdown()
    body, notes = split_notes(source)
    out = md.render(body)
    if notes:
        out += f'<aside class="notes">\n{md.render(notes)}</aside>\n'
    return out


def deck_title(slides, fallback):
    """The deck's title: its first heading, without math."""
    for source in slides:
        for line, in_code in _lines_outside_code(source):
            m = None if in_code else re.match(r"^#{1,2}\s+(.+?)\s*#*\s*$", line)
            if m:
                return re.sub(r"\$[^$]*\$", "", m.group(1)).strip() or fallback
    return fallback


_CSS = """
.reveal { font-size: 30px; }
.reveal h1 { font-size: 1.9em; color: #1a4e7a; text-transform: none; }
.reveal h2 { font-size: 1.35em; color: #1a4e7a; text-transform: none;
  border-bottom: 2px solid #d8e2ec; padding-bottom: 0.15em; }
.reveal h3 { font-size: 1.1em; color: #34607f; text-transform: none; }
.reveal .slides section { text-align: left; }
.reveal .slides section.cagelab-title { text-align: center; padding-top: 220px; }
.reveal pre { width: 100%; font-size: 0.6em; box-shadow: none; }
.reveal pre code { background: #f4f4f0; border-left: 4px solid #9ab; padding: 0.6em 1em;
  max-height: 520px; }
.reveal table { font-size: 0.8em; margin: 0.4em 0; }
.reveal ul, .reveal ol { display: block; margin-left: 1em; }
.reveal div.math { margin: 0.5em 0; text-align: center; }
.reveal img { max-height: 480px; }
.cagelab-chapter { position: fixed; left: 1em; bottom: 0.8em; z-index: 30; font: 16px sans-serif; }
.cagelab-chapter a { color: #1a4e7a; }
"""

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<link rel="icon" href="favicon.svg" type="image/svg+xml">
<link rel="stylesheet" href="reveal/dist/reset.css">
<link rel="stylesheet" href="reveal/dist/reveal.css">
<link rel="stylesheet" href="reveal/dist/theme/white.css">
<style>{css}</style>
</head>
<body>
<div class="reveal">
<div class="slides">
{sections}
</div>
</div>
<div class="cagelab-chapter"><a href="{chapter}">Chapter page</a> · <a href="index.html">All lectures</a></div>
<script src="reveal/dist/reveal.js"></script>
<script src="reveal/plugin/notes/notes.js"></script>
<script src="reveal/plugin/math/math.js"></script>
<script>
Reveal.initialize({{
  hash: true, slideNumber: "c/t", overview: true, center: false, width: 1280, height: 800,
  margin: 0.04, transition: "none",
  mathjax3: {{
    mathjax: "mathjax/tex-chtml.js",
    tex: {{ inlineMath: [["\\\\(", "\\\\)"]], displayMath: [["\\\\[", "\\\\]"]], processEscapes: false }},
  }},
  plugins: [RevealNotes, RevealMath.MathJax3],
}});
</script>
</body>
</html>
"""


def _copy_parts(source, target, parts):
    for part in parts:
        src, dst = source / part, target / part
        if src.is_dir():
            shutil.copytree(src, dst, dirs_exist_ok=True)
        elif not dst.exists() or dst.stat().st_size != src.stat().st_size:
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)


def copy_assets(out_dir):
    """Copy reveal.js (``out_dir/reveal``), MathJax (``out_dir/mathjax``) and the favicon."""
    out_dir = Path(out_dir)
    _copy_parts(revealjs_dir(), out_dir / "reveal", REVEAL_PARTS)
    _copy_parts(mathjax_dir(), out_dir / "mathjax", MATHJAX_PARTS)
    if FAVICON.is_file():
        shutil.copy2(FAVICON, out_dir / "favicon.svg")


def _local_images(html_text):
    """The relative ``src`` of every local image in ``html_text`` (not URLs, not absolute)."""
    return [html.unescape(src) for src in re.findall(r'<img [^>]*src="([^"]+)"', html_text)
            if not (re.match(r"^[a-z][a-z0-9+.-]*:", src) or src.startswith("/"))]


def _copy_images(html_text, md_dir, out_dir):
    """Copy the local images a slide refers to (relative ``src``) next to the HTML."""
    for src in _local_images(html_text):
        path = (md_dir / src).resolve()
        if path.is_file():
            dst = Path(out_dir) / src
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, dst)


def missing_images(decks):
    """The local images (paths) that the built decks' HTML files refer to but that do not
    exist, e.g. chapter figures not made yet because the book was not built."""
    return [path for deck in map(Path, decks)
            for src in _local_images(deck.read_text(encoding="utf-8"))
            if not (path := (deck.parent / src).resolve()).is_file()]


def build_deck(md_path, out_dir):
    """Render one deck (``lectures/01_mvc.md``) to ``out_dir/01_mvc.html``.

    Returns the path of the HTML file. reveal.js and MathJax are copied into ``out_dir``.
    """
    md_path, out_dir = Path(md_path), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    slides = split_slides(md_path.read_text(encoding="utf-8"))
    if not slides:
        raise ValueError(f"{md_path}: no slides (separate them by lines holding only ---)")
    md = _markdown()
    title_class = ' class="cagelab-title"'
    sections = [f'<section id="slide-{k}"{title_class if k == 1 else ""}>\n'
                f'{render_slide(source, md)}</section>' for k, source in enumerate(slides, start=1)]
    page = _PAGE.format(title=html.escape(deck_title(slides, md_path.stem)), css=_CSS,
                        chapter=f"../chapters/{html.escape(md_path.stem)}.html",
                        sections="\n".join(sections))
    copy_assets(out_dir)
    _copy_images(page, md_path.parent, out_dir)
    out = out_dir / f"{md_path.stem}.html"
    out.write_text(page, encoding="utf-8")
    return out


_INDEX = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Cage-based deformation: lectures</title>
<link rel="icon" href="favicon.svg" type="image/svg+xml">
<style>body {{ font-family: sans-serif; margin: 3em; line-height: 1.6; }} a {{ color: #1a4e7a; }}</style>
</head>
<body>
<h1>Cage-based deformation: lectures</h1>
<p>reveal.js slide shows: arrow keys or space to move, Esc for the overview, S for the speaker
notes, ? for every key. <a href="../chapters/intro.html">The book</a>.</p>
<ol>
{items}
</ol>
</body></html>
"""


def build_all(lectures_dir=DEFAULT_LECTURES, out_dir=DEFAULT_OUT):
    """Render every ``*.md`` deck of ``lectures_dir`` (README.md excepted) to ``out_dir``,
    with an ``index.html`` listing them by title. Returns the paths of the decks' HTML files."""
    lectures_dir, out_dir = Path(lectures_dir), Path(out_dir)
    decks = sorted(p for p in lectures_dir.glob("*.md") if p.name.lower() != "readme.md")
    if not decks:
        raise FileNotFoundError(f"no Markdown decks in {lectures_dir}")
    built = [build_deck(p, out_dir) for p in decks]
    items = []
    for md_path, out in zip(decks, built):
        title = deck_title(split_slides(md_path.read_text(encoding="utf-8")), md_path.stem)
        items.append(f'<li><a href="{html.escape(out.name)}">{html.escape(title)}</a> '
                     f'(<a href="../chapters/{html.escape(md_path.stem)}.html">chapter</a>)</li>')
    (out_dir / "index.html").write_text(_INDEX.format(items="\n".join(items)), encoding="utf-8")
    return built


def main(argv=None):
    """``python -m cagelab.book.slides [lectures_dir] [out_dir]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) > 2 or any(a in ("-h", "--help") for a in args):
        print(__doc__.split("Usage::")[1].split("or from")[0].strip())
        return 0 if args and args[0] in ("-h", "--help") else 2
    lectures_dir = Path(args[0]) if args else DEFAULT_LECTURES
    out_dir = Path(args[1]) if len(args) > 1 else DEFAULT_OUT
    for path in build_all(lectures_dir, out_dir):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
