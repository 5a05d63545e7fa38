# hhc: `make demo` and `make test` do all set-up themselves (via `make install`).
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test test-min lint bench clean schema-doc docs stubs

install: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PY) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

demo: install
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MPLBACKEND=Agg $(BIN)/hhc demo --out out

test: install
	@# small dense matrices: threaded BLAS only oversubscribes the 2 CI cores
	MPLBACKEND=Agg OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q

# the declared minimum versions (every '>=' floor of pyproject.toml pinned with '==', the test
# extra's too except dask and the lint tools, which `make lint` runs at their latest) in their
# own venv, then the suite: proves that the floors work
MIN_VENV := .venv-min
MIN_PINS = $(shell $(PY) -c "import tomllib; p = tomllib.load(open('pyproject.toml', 'rb'))['project']; \
	print(' '.join(repr(d.replace('>=', '==')) for d in p['dependencies'] + p['optional-dependencies']['test'] \
	if not d.startswith(('dask', 'ruff', 'mypy', 'scipy-stubs', 'pandas-stubs'))))")

test-min:
	@test -x $(MIN_VENV)/bin/python || $(PY) -m venv $(MIN_VENV) || python3 -m venv $(MIN_VENV)
	$(MIN_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(MIN_VENV)/bin/python -m pip install --quiet $(MIN_PINS)
	$(MIN_VENV)/bin/python -m pip install --quiet --no-deps -e .
	$(MIN_VENV)/bin/python -m pip list 2>/dev/null | grep -iE '^(numpy|scipy|control|cvxpy|clarabel|matplotlib|pandas|pytest|hypothesis) '
	MPLBACKEND=Agg OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(MIN_VENV)/bin/python -m pytest -q -p no:cacheprovider

# ruff, then the type checker on every module of hhc, hhc.models and hhc.controllers (and the
# example scripts, shipped as hhc.examples); its settings are pyproject.toml's [tool.mypy]
lint: install
	$(BIN)/ruff check hhc models controllers tests benchmarks examples
	$(BIN)/ruff format --check hhc models controllers tests benchmarks examples
	$(BIN)/mypy -p hhc

# the __init__.pyi stubs of the lazily exporting packages, from their _EXPORTS maps (a test
# fails when one drifts): static tools see hhc.simulate with its type, not as Any
stubs: install
	$(BIN)/python tests/test_stubs.py

bench: install
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MPLBACKEND=Agg $(BIN)/python benchmarks/run.py

schema-doc: install
	$(BIN)/python -c "import sys; from hhc.studies.schema import reference_markdown; sys.stdout.write(reference_markdown())" > docs/scenario-format.md
	$(BIN)/python -c "import sys; from hhc.models.properties import rotor_format_markdown; sys.stdout.write(rotor_format_markdown())" > docs/rotor-format.md
	$(BIN)/python -c "import sys; from hhc.models.calibration_config import calibration_format_markdown; sys.stdout.write(calibration_format_markdown())" > docs/calibration-format.md

# the Sphinx site in docs/_build/html: API reference, scenario format, modelling notes and the
# gallery (runs examples/*.py); warnings are errors, an unresolved cross-reference too
# (nitpicky); numpy, scipy, control, cvxpy, matplotlib and Python are linked by intersphinx
# from local inventories (no network); then every internal link and anchor of the built pages
# is checked.  The highlighted-source pages are rebuilt each time (Sphinx keeps them while
# their module is unchanged, with links to pages that may have changed).  Needs the docs extra
# (installed here); SPHINXOPTS passes more options to sphinx-build.
SPHINXOPTS ?=
DOCS_STAMP := $(VENV)/.docs-installed
$(DOCS_STAMP): $(STAMP) pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test,docs]'
	@touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	rm -rf docs/_build/html/_modules
	MPLBACKEND=Agg OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(BIN)/sphinx-build -W --keep-going -b html -j 1 $(SPHINXOPTS) docs docs/_build/html
	$(BIN)/python docs/_ext/check_links.py docs/_build/html

clean:
	rm -rf $(VENV) $(MIN_VENV) out build *.egg-info docs/_build docs/api docs/auto_examples docs/sg_execution_times.rst
