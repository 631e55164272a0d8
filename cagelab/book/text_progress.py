"""Plain-text progress bars for the book build.

``tqdm.auto`` shows an ipywidgets bar in a Jupyter kernel. In a live notebook that is what we
want; in the built book the bar would be saved as widget state that needs require.js and the
widget manager from a CDN. The book build (``cagelab.book.build``) therefore starts its kernels
with an IPython profile whose start-up file runs :func:`install`, so that ``tqdm.auto.tqdm``
(and ``trange``) are tqdm's text bars. A page is not a terminal (each redraw would be a new
line), so a text bar prints one line, its final state, when it closes (nothing when it was
made with ``leave=False``).
"""
from __future__ import annotations

import sys

STARTUP = "import cagelab.book.text_progress as _p; _p.install(); del _p\n"


class _LastLine:
    """A file for tqdm that keeps the last state of the bar instead of printing it."""

    def __init__(self):
        self.text = ""

    def write(self, s):
        parts = [p for p in s.replace("\n", "\r").split("\r") if p.strip()]
        if parts:
            self.text = parts[-1].rstrip()

    def flush(self):
        pass


def install():
    """Make ``tqdm.auto`` (and ``tqdm.autonotebook``) the one-line text bar on stdout."""
    import tqdm.auto
    import tqdm.autonotebook
    import tqdm.std

    class TextTqdm(tqdm.std.tqdm):
        def __init__(self, *args, **kwargs):
            self._printed, self._final = False, _LastLine()
            kwargs["file"] = self._final
            kwargs.setdefault("ascii", True)
            kwargs.setdefault("ncols", 80)
            super().__init__(*args, **kwargs)

        def close(self):
            show = not getattr(self, "_printed", True) and self.leave and not self.disable
            self._printed = True
            super().close()                           # (which sets self.disable)
            if show and self._final.text:
                print(self._final.text, file=sys.stdout, flush=True)

    def trange(*args, **kwargs):
        return TextTqdm(range(*args), **kwargs)

    for module in (tqdm.auto, tqdm.autonotebook):
        module.tqdm, module.trange = TextTqdm, trange
    return TextTqdm
