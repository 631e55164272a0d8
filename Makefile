# The course's two commands (see README.md):
#   make book   execute every chapter and build the HTML book and the lecture slides
#               (skipped when _build/html was built from the same sources; FORCE=1 rebuilds)
#   make test   run the autograder's tests, the tests of the tooling (among them the browser
#               test, which builds the book if it is not fresh), and every notebook (nbval)
# Each installs what it needs into .venv on first use, from the pinned requirements.txt.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: book test check lab slides bench clean

$(STAMP): requirements.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/cagelab sync --check
	$(BIN)/python -m pytest
	$(BIN)/python -m pytest --nbval-lax -p no:cacheprovider chapters/

book: $(STAMP)
	$(BIN)/python -m cagelab.book.build $(if $(FORCE),--force)

check: $(STAMP)
	$(BIN)/cagelab check

lab: $(STAMP)
	$(BIN)/jupyter lab chapters/

slides: $(STAMP)
	$(BIN)/cagelab slides

bench: $(STAMP)
	for script in benchmarks/bench_*.py; do $(BIN)/python $$script || exit 1; done

clean:
	rm -rf _build .pytest_cache
