# Every target creates .venv from pyproject.toml when it is missing or older than pyproject.toml.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# Byte-code caches on (some environments set PYTHONDONTWRITEBYTECODE): without them every
# interpreter -- each pytest-xdist worker, report worker and CLI subprocess -- compiles every
# module from source again (test collection: 13 s -> 4.5 s per worker with the caches warm).
unexport PYTHONDONTWRITEBYTECODE

.PHONY: venv report test lint bench docs clean certify

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,distributed,docs]'
	@touch $(STAMP)

venv: $(STAMP)

report: $(STAMP)
	$(PY) -m analysis report

test: $(STAMP)
	$(PY) -m pytest -q -n auto

# The catch certificates shipped as package data (analysis/data/certificates/): searched
# afresh (progress on stderr) for the default config, full and quick mode; every later run
# with the same problem verifies them exactly instead of searching.
certify: $(STAMP)
	$(PY) -m analysis.studies.roa.certify

lint: $(STAMP)
	$(PY) -m ruff check .
	$(VENV)/bin/lint-imports

bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[bench]'
	$(PY) -m benchmarks

# The documentation site: docs/_build/html (git-ignored), every warning an error; the `docs`
# extra (Sphinx, numpydoc, sphinx-argparse, furo) is part of the venv, as the tests of the
# docs build need it.  The API pages are generated into docs/api/ (git-ignored); the
# tutorial's commands run at build time.
docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -q -b html docs docs/_build/html

clean:
	rm -rf reports/latest .pytest_cache docs/_build docs/api
