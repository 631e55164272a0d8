# Jupyter Book 1.x configuration of the course (https://jupyterbook.org/customize/config.html).
# Everything here must work offline: no CDN, no intersphinx, no launch service at build time.

title: Cage-based deformation
author: The cagelab course authors
copyright: "2026"
logo: ""

# The bibliography of the course (sphinxcontrib-bibtex): cite with {cite:p}`key` or
# {cite:t}`key` in a notebook's Markdown; chapters/bibliography.md lists every entry.
bibtex_bibfiles:
  - references.bib

# Only the book pages are built: the pages listed in _toc.yml, nothing else of the repository.
only_build_toc_files: true
exclude_patterns:
  - _build
  - .venv
  - .git
  - "**.ipynb_checkpoints"
  - README.md
  - exercises
  - solutions
  - tests
  - lectures
  - benchmarks
  - cagelab
  - "*.egg-info"
  - .pytest_cache
  - .hypothesis
  - grades
  - release

# Execution: every build runs every notebook, and a cell that raises fails the build
# (`raise_on_error` maps to MyST-NB's nb_execution_raise_on_error; without it an error is
# only a warning and `jupyter-book build` exits 0).
execute:
  execute_notebooks: force
  timeout: 600
  allow_errors: false
  raise_on_error: true
  show_tb: true
  run_in_temp: false
  stderr_output: show

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - dollarmath
    - substitution

html:
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  extra_footer: ""
  favicon: _static/favicon.svg   # a favicon of our own (else browsers ask for /favicon.ico: 404)
  baseurl: ""
  comments:
    hypothesis: false
    utterances: false
  analytics:
    google_analytics_id: ""

# No launch buttons: Binder, JupyterHub, Colab and Thebe all need the network.
launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  deepnote_url: ""
  thebe: false

repository:
  url: ""
  path_to_book: ""
  branch: main

latex:
  latex_engine: xelatex

sphinx:
  # MathJax shipped with the package and copied into _build/html/_static/mathjax, so math
  # renders without network access (the default would load MathJax from a CDN).
  # The extension's module name has hyphens (`sphinx_mathjax_offline` does not import).
  extra_extensions:
    - sphinx-mathjax-offline
    # ours: drops Thebe's CDN scripts (Jupyter Book always loads sphinx_thebe) and any other
    # remote script from the pages, and links each chapter to its lecture deck
    - cagelab.book.sphinx_offline
  config:
    intersphinx_mapping: {}
    # /favicon.ico at the root, for the pages without a <link rel="icon"> (the redirecting
    # index.html): the same icon as _static/favicon.svg
    html_extra_path:
      - _extra
      # what the notebooks write for the built book (cagelab.book.plotting.book_files):
      # scenes/*.html, the interactive 3D views, and figures/*.png, the decks' figures
      - _build/book_files
    html_context:
      default_mode: light   # else the theme logs "Got invalid theme mode" (a console error)
    html_show_copyright: true
    nb_merge_streams: true
    nb_render_markdown_format: gfm   # Markdown outputs (the exercise table) with tables
    # No require.js or widget manager from a CDN, even if a page kept widget state (the book's
    # kernels draw text progress bars: cagelab.book.build, cagelab.book.text_progress).
    nb_ipywidgets_js: {}
    bibtex_reference_style: author_year
    bibtex_default_style: plain
