"""Sphinx extension of the course's book (listed in ``_config.yml``): keeps the built pages
offline and links each chapter to its lecture deck.

* Jupyter Book 1 always loads ``sphinx_thebe``, which configures a Thebe script on a CDN
  (and declares ``const THEBE_JS_URL`` twice when the configuration is added twice, a
  SyntaxError in the browser). The book has no live code, so every Thebe script and every
  script from another host is dropped from the pages.
* A chapter page ``chapters/NN_name`` whose deck ``lectures/NN_name.md`` exists gets a link
  to ``lectures/NN_name.html`` (built by ``cagelab.book.slides``) under its title.
"""
from __future__ import annotations

import re
from pathlib import Path

from docutils import nodes

_REMOTE = re.compile(r"^(https?:)?//", re.I)


def _is_dropped(script):
    filename = getattr(script, "filename", script) or ""
    body = getattr(script, "attributes", {}).get("body", "") or ""
    return (bool(_REMOTE.match(str(filename))) or "thebe" in str(filename).lower()
            or "THEBE_JS_URL" in body)


def _drop_remote_and_thebe(app, pagename, templatename, context, doctree):
    for key in ("script_files", "css_files"):
        if key in context:
            context[key] = [s for s in context[key] if not _is_dropped(s)]


def deck_for(srcdir, docname):
    """The deck (``lectures/NN_name.md``) of a chapter page ``chapters/NN_name``, or None."""
    parts = docname.split("/")
    if len(parts) != 2 or parts[0] != "chapters":
        return None
    deck = Path(srcdir) / "lectures" / f"{parts[1]}.md"
    return deck if deck.is_file() else None


def _link_deck(app, doctree, docname):
    if app.builder.format != "html" or deck_for(app.srcdir, docname) is None:
        return
    sections = list(doctree.findall(nodes.section))
    if not sections:
        return
    href = f"../lectures/{docname.split('/')[1]}.html"
    link = nodes.raw("", f'<p class="cagelab-deck"><a href="{href}">Slides of this chapter '
                         f'(reveal.js; press S for the speaker notes)</a></p>', format="html")
    title = sections[0].next_node(nodes.title)
    sections[0].insert(sections[0].index(title) + 1 if title is not None else 0, link)


def setup(app):
    app.connect("html-page-context", _drop_remote_and_thebe, priority=900)
    app.connect("doctree-resolved", _link_deck)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
