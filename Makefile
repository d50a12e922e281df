# Two entry points (see README): `make paper` runs the paper's controller comparison,
# `make test` runs the test suite. Both create the virtual environment on first use.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: paper test lint fmus clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

fmus: $(STAMP)
	$(BIN)/ehss build

paper: fmus
	$(BIN)/ehss compare scenarios/paper_no_load.toml --controllers asmc,smc,pid -o out/paper_no_load
	$(BIN)/ehss compare scenarios/paper_spring.toml --controllers asmc,smc,pid -o out/paper_spring

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) out build
