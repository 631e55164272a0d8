"""The book's kernels draw tqdm.auto bars as one line of text (cagelab.book.text_progress):
no widget state in the pages, one line per bar, nothing for a bar with leave=False."""
from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import cagelab.book.text_progress as p
p.install()
from tqdm.auto import tqdm, trange
for i in tqdm(range(50), desc="loop"):
    pass
bar = tqdm(total=10, desc="manual")
bar.update(10)
bar.set_postfix(change=1e-3)
bar.close()
bar.close()
for i in tqdm(range(5), desc="transient", leave=False):
    pass
for i in trange(3, desc="range"):
    pass
"""


def test_one_line_per_bar_on_stdout():
    # a subprocess: install() patches tqdm.auto for the whole interpreter
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True)
    lines = done.stdout.splitlines()
    assert [line.split(":")[0] for line in lines] == ["loop", "manual", "range"], lines
    assert "50/50" in lines[0] and "change=0.001" in lines[1] and "3/3" in lines[2]
    assert "\r" not in done.stdout and done.stderr == ""
