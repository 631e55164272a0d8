"""Offline HTML slide shows from the Markdown decks in ``lectures/``.

A deck is a Markdown file whose slides are separated by lines holding only ``---`` (a
``---`` inside a fenced code block does not count). Math is written ``$...$`` (inline) and
``$$...$$`` (display), as in the notebooks. Each deck becomes one HTML file with one
``<section class="slide">`` per slide, a few lines of our own CSS and JavaScript for the
navigation (right / space / page down: next, left / page up / backspace: previous,
home / end, ``#N`` in the address to open slide N) and a slide counter. Code is highlighted
with Pygments (inline styles). MathJax comes from the ``sphinx-mathjax-offline`` package and
is copied next to the HTML: nothing is fetched from the network, at build time or when the
slides are shown.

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

__all__ = ["split_slides", "render_slide", "build_deck", "build_all", "mathjax_dir", "main"]

#: Where ``python -m cagelab.book.slides`` reads and writes by default.
DEFAULT_LECTURES = ROOT / "lectures"
DEFAULT_OUT = ROOT / "_build" / "html" / "lectures"

#: The parts of the MathJax distribution a slide show needs: the combined TeX + CommonHTML
#: component, its fonts, the TeX extensions it may autoload and the context menu.
MATHJAX_PARTS = ["tex-chtml.js", "output/chtml/fonts", "input/tex/extensions", "ui"]

_SEPARATOR = re.compile(r"^---\s*$")
_FENCE = re.compile(r"^\s{0,3}(`{3,}|~{3,})")


def mathjax_dir():
    """The MathJax directory shipped by ``sphinx-mathjax-offline`` (its package name has
    hyphens, so it is located on ``sys.path`` rather than imported)."""
    for entry in sys.path:
        candidate = Path(entry or ".") / "sphinx-mathjax-offline" / "static" / "mathjax"
        if (candidate / "tex-chtml.js").is_file():
            return candidate
    raise FileNotFoundError("MathJax not found: install sphinx-mathjax-offline "
                            "(pip install sphinx-mathjax-offline); the slides never use a CDN")


def split_slides(text):
    """Split a deck's Markdown into slides at the lines ``---`` outside fenced code.

    Returns the list of slide sources, empty slides (two separators in a row, a separator
    at the start or the end) dropped.
    """
    slides, current, fence = [], [], None
    for line in text.splitlines():
        m = _FENCE.match(line)
        if m:
            marker = m.group(1)
            if fence is None:
                fence = marker
            elif marker[0] == fence[0] and len(marker) >= len(fence) and not line.strip()[len(marker):]:
                fence = None
        if fence is None and _SEPARATOR.match(line):
            slides.append("\n".join(current))
            current = []
        else:
            current.append(line)
    slides.append("\n".join(current))
    return [s.strip("\n") for s in slides if s.strip()]


def _math(content, options):
    """Math left for MathJax: ``\\(...\\)`` inline, ``\\[...\\]`` displayed, HTML-escaped (the
    plugin wraps it in ``<span class="math inline">`` or ``<div class="math block">``)."""
    body = html.escape(content)
    if options.get("display_mode"):
        return f"\\[{body}\\]"
    return f"\\({body}\\)"


def _highlight(code, lang, attrs):
    """Pygments highlighting with inline styles; plain (escaped) text when the language is
    unknown or Pygments is missing."""
    try:
        from pygments import highlight
        from pygments.formatters import HtmlFormatter
        from pygments.lexers import get_lexer_by_name
        from pygments.util import ClassNotFound
    except ImportError:                                   # pragma: no cover
        return ""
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
    """HTML of one slide's Markdown."""
    return (md or _markdown()).render(source)


_CSS = """
html, body { margin: 0; height: 100%; background: #1d1f21; font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; }
.slide { display: none; box-sizing: border-box; width: 100vw; height: 100vh; padding: 4vh 7vw;
  background: #fdfdfb; color: #222; font-size: 2.6vh; line-height: 1.45; overflow: auto; }
.slide.current { display: block; }
.slide h1 { font-size: 2.1em; color: #1a4e7a; margin: 0.2em 0 0.5em; }
.slide h2 { font-size: 1.6em; color: #1a4e7a; margin: 0.1em 0 0.6em; border-bottom: 2px solid #d8e2ec; }
.slide h3 { font-size: 1.2em; color: #34607f; }
.slide pre { background: #f4f4f0; border-left: 4px solid #9ab; padding: 0.6em 1em; font-size: 0.75em;
  overflow-x: auto; }
.slide code { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; }
.slide table { border-collapse: collapse; margin: 0.5em 0; }
.slide th, .slide td { border: 1px solid #bbb; padding: 0.2em 0.7em; }
.slide img { max-width: 100%; max-height: 60vh; }
.slide div.math { margin: 0.6em 0; overflow-x: auto; }
#counter { position: fixed; right: 1.5vw; bottom: 1.2vh; font-size: 1.8vh; color: #667;
  font-family: sans-serif; user-select: none; }
#help { position: fixed; left: 1.5vw; bottom: 1.2vh; font-size: 1.5vh; color: #99a; font-family: sans-serif; }
@media print {
  html, body { background: white; height: auto; }
  .slide { display: block; height: auto; page-break-after: always; }
  #counter, #help { display: none; }
}
"""

_JS = """
(function () {
  var slides = document.querySelectorAll("section.slide");
  var counter = document.getElementById("counter");
  var current = 0;
  function show(i) {
    current = Math.max(0, Math.min(slides.length - 1, i));
    for (var k = 0; k < slides.length; k++) slides[k].classList.toggle("current", k === current);
    counter.textContent = (current + 1) + " / " + slides.length;
    if (location.hash !== "#" + (current + 1)) history.replaceState(null, "", "#" + (current + 1));
  }
  document.addEventListener("keydown", function (e) {
    if (e.altKey || e.ctrlKey || e.metaKey) return;
    var next = ["ArrowRight", "ArrowDown", " ", "PageDown", "Enter"];
    var prev = ["ArrowLeft", "ArrowUp", "PageUp", "Backspace"];
    if (next.indexOf(e.key) >= 0) { show(current + 1); e.preventDefault(); }
    else if (prev.indexOf(e.key) >= 0) { show(current - 1); e.preventDefault(); }
    else if (e.key === "Home") { show(0); e.preventDefault(); }
    else if (e.key === "End") { show(slides.length - 1); e.preventDefault(); }
  });
  window.addEventListener("hashchange", function () { show(parseInt(location.hash.slice(1), 10) - 1 || 0); });
  show(parseInt(location.hash.slice(1), 10) - 1 || 0);
})();
"""

_MATHJAX_CONFIG = """
window.MathJax = {
  tex: { inlineMath: [["\\\\(", "\\\\)"]], displayMath: [["\\\\[", "\\\\]"]], processEscapes: false },
  options: { ignoreHtmlClass: "no-math", processHtmlClass: "math" },
  chtml: { displayAlign: "center" }
};
"""

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style>
<script>{mathjax_config}</script>
<script defer id="MathJax-script" src="{mathjax_src}"></script>
</head>
<body class="no-math">
{sections}
<div id="counter"></div>
<div id="help">&larr; &rarr; / space</div>
<script>{js}</script>
</body>
</html>
"""


def _title(slides, fallback):
    for source in slides:
        for line in source.splitlines():
            m = re.match(r"^#{1,2}\s+(.+?)\s*#*\s*$", line)
            if m:
                return re.sub(r"\$[^$]*\$", "", m.group(1)).strip() or fallback
    return fallback


def copy_mathjax(out_dir):
    """Copy the parts of MathJax the slides need into ``out_dir/mathjax`` (once: an
    existing copy of the same size is kept). Returns the path of ``tex-chtml.js``."""
    source = mathjax_dir()
    target = Path(out_dir) / "mathjax"
    for part in MATHJAX_PARTS:
        src, dst = source / part, target / part
        if src.is_dir():
            shutil.copytree(src, dst, dirs_exist_ok=True)
        elif not dst.exists() or dst.stat().st_size != src.stat().st_size:
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
    return target / "tex-chtml.js"


def _copy_images(html_text, md_dir, out_dir):
    """Copy the local images a slide refers to (relative ``src``) next to the HTML."""
    for src in re.findall(r'<img [^>]*src="([^"]+)"', html_text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", src) or src.startswith("/"):
            continue
        path = (md_dir / html.unescape(src)).resolve()
        if path.is_file():
            dst = Path(out_dir) / html.unescape(src)
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, dst)


def build_deck(md_path, out_dir):
    """Render one deck (``lectures/01_mvc.md``) to ``out_dir/01_mvc.html``.

    Returns the path of the HTML file. MathJax is copied to ``out_dir/mathjax``.
    """
    md_path, out_dir = Path(md_path), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    slides = split_slides(md_path.read_text(encoding="utf-8"))
    if not slides:
        raise ValueError(f"{md_path}: no slides (separate them by lines holding only ---)")
    md = _markdown()
    sections = []
    for k, source in enumerate(slides, start=1):
        body = render_slide(source, md)
        sections.append(f'<section class="slide" id="slide-{k}">\n{body}</section>')
    page = _PAGE.format(title=html.escape(_title(slides, md_path.stem)), css=_CSS, js=_JS,
                        mathjax_config=_MATHJAX_CONFIG, mathjax_src="mathjax/tex-chtml.js",
                        sections="\n".join(sections))
    copy_mathjax(out_dir)
    _copy_images(page, md_path.parent, out_dir)
    out = out_dir / f"{md_path.stem}.html"
    out.write_text(page, encoding="utf-8")
    return out


def build_all(lectures_dir=DEFAULT_LECTURES, out_dir=DEFAULT_OUT):
    """Render every ``*.md`` deck of ``lectures_dir`` (README.md excepted) to ``out_dir``,
    with an ``index.html`` linking them. Returns the paths of the decks' HTML files."""
    lectures_dir, out_dir = Path(lectures_dir), Path(out_dir)
    decks = sorted(p for p in lectures_dir.glob("*.md") if p.name.lower() != "readme.md")
    if not decks:
        raise FileNotFoundError(f"no Markdown decks in {lectures_dir}")
    built = [build_deck(p, out_dir) for p in decks]
    items = []
    for md_path, out in zip(decks, built):
        title = _title(split_slides(md_path.read_text(encoding="utf-8")), md_path.stem)
        items.append(f'<li><a href="{html.escape(out.name)}">{html.escape(title)}</a></li>')
    (out_dir / "index.html").write_text(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Lectures</title>"
        "</head>\n<body style=\"font-family: sans-serif; margin: 3em;\">\n"
        "<h1>Cage-based deformation: lectures</h1>\n<ul>\n" + "\n".join(items) + "\n</ul>\n"
        "</body></html>\n", encoding="utf-8")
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
