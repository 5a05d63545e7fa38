# hhc: `make demo` and `make test` do all set-up themselves (via `make install`).
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test lint bench clean schema-doc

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

lint: install
	$(BIN)/ruff check hhc models controllers tests benchmarks examples
	$(BIN)/ruff format --check hhc models controllers tests benchmarks examples

bench: install
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MPLBACKEND=Agg $(BIN)/python benchmarks/run.py

schema-doc: install
	$(BIN)/python -c "import sys; from hhc.studies.schema import reference_markdown; sys.stdout.write(reference_markdown())" > docs/scenario-format.md

clean:
	rm -rf $(VENV) out build *.egg-info
