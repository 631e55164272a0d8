# Table of contents (Jupyter Book 1.x, sphinx-external-toc). Every notebook under chapters/
# is listed here, and every entry exists (tests/tooling/test_notebooks.py checks both).
format: jb-book
root: chapters/intro
chapters:
  - file: chapters/01_mvc
  - file: chapters/02_harmonic
  - file: chapters/03_pmvc
  - file: chapters/04_green
  - file: chapters/05_vhm
  - file: chapters/06_transfer
  - file: chapters/bibliography
