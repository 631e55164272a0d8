"""Plain-text progress bars for the book build.

``tqdm.auto`` shows an ipywidgets bar in a Jupyter kernel. In a live notebook that is what we
want; in the built book the bar would be saved as widget state that needs require.js and the
widget manager from a CDN. The book build (``cagelab.book.build``) therefore starts its kernels
with an IPython profile whose start-up file runs :func:`install`, so that ``tqdm.auto.tqdm``
(and ``trange``) are tqdm's text bars, written to stdout (MyST-NB keeps the last state of a
line rewritten with carriage returns: the page shows the finished bar).
"""
from __future__ import annotations

import sys

STARTUP = "import cagelab.book.text_progress as _p; _p.install(); del _p\n"


def install():
    """Make ``tqdm.auto`` (and ``tqdm.autonotebook``) the plain-text tqdm on stdout."""
    import tqdm.auto
    import tqdm.autonotebook
    import tqdm.std

    class TextTqdm(tqdm.std.tqdm):
        def __init__(self, *args, **kwargs):
            kwargs.setdefault("file", sys.stdout)
            kwargs.setdefault("ascii", True)
            kwargs.setdefault("mininterval", 1.0)
            super().__init__(*args, **kwargs)

    def trange(*args, **kwargs):
        return TextTqdm(range(*args), **kwargs)

    for module in (tqdm.auto, tqdm.autonotebook):
        module.tqdm, module.trange = TextTqdm, trange
    return TextTqdm
