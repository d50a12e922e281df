# Two entry points (see README): `make paper` runs the paper's controller comparison,
# `make test` runs the test suite (`make test-fast`: its unit tier, no FMU built or run).
# All create the virtual environment on first use.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: paper tune tune-rms compare test test-fast fmus generate clean

# The venv (with pip), then the project and its test extra installed by uv (the extra's
# pin, bootstrapped by pip): the same pinned packages as `pip install -e '.[test]'`, the
# modules compiled to bytecode as pip does, in a fraction of pip's time.
UV_PIN := $(shell grep -o '"uv==[^"]*"' pyproject.toml | tr -d '"')
$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet '$(UV_PIN)'
	$(BIN)/uv pip install --quiet --python $(BIN)/python --compile-bytecode -e '.[test]'
	touch $(STAMP)

# Every FMU into fmus/. Without the MinGW-w64 cross compiler the native FMUs keep the
# committed win64 binaries (built from the same sources), so fmus/ stays byte for byte;
# PLATFORMS=linux64 builds them without win64 (and says so).
PLATFORMS ?=
fmus: $(STAMP)
	$(BIN)/ehss build $(if $(PLATFORMS),--platforms $(PLATFORMS))

# Every script in benchmarks/, one process each; machine, date, commands and printed figures
# into docs/benchmarks.md (benchmarks/report.py --quick for a short check run). The FMUs
# are built from the sources into out/bench-fmus, so the committed fmus/ stay untouched.
.PHONY: bench
bench: $(STAMP)
	$(BIN)/ehss build -o out/bench-fmus
	$(BIN)/python benchmarks/report.py --fmu-dir out/bench-fmus

# The files generated from the variable tables (plant_fmu/variables.toml,
# controller_fmu/variables.toml): _variables.py, the C headers, the docs tables; and the
# package's copy of LICENSE that the FMUs carry (fmu_common/LICENSE.txt).
generate: $(STAMP)
	$(BIN)/python -m plant_fmu.build --generate
	$(BIN)/python -m controller_fmu.build --generate
	$(BIN)/python -m fmu_common.package_info --generate

# The paper's comparison: ASMC, SMC and PID (the committed tuned presets, every seed) on
# both experiments and both plant sets, with the ablations, margins, robustness and a
# verdict per claim; the report is also published as docs/study.md (figures and results
# in docs/study/). Runs with the study's own defaults (the native C pair, the sweep
# engine's local cluster of one worker process per core; the report's FMU-pair check
# repeats its representative runs on the pythonfmu pairs and states that they agree bit
# for bit). Choices: WORKERS=N worker processes, PAPER_FMUS=python|native-plant|native,
# PLATFORMS=linux64[,win64] for `ehss build` (fmus below).
PAPER_FMUS ?=
paper: fmus
	$(BIN)/ehss study paper -o out/study --publish docs $(if $(PAPER_FMUS),--fmus $(PAPER_FMUS)) $(if $(WORKERS),--workers $(WORKERS))
	@echo "report: out/study/report.md (and docs/study.md)"

# Re-tune every committed preset: the robust cost, three seeds for every law of the
# controller registry (--controllers all) and both plant sets, on the sweep engine's cluster
# of WORKERS processes (default 2) and the native C pair (the same numbers as the
# pythonfmu pair, faster). The default budget: 4 candidates per searched coordinate (PID
# and SMC 20, ASMC 24) in each of 10 generations, the 16 s horizon, seeds 1,2,3; every
# search starts from its law's rule-based design. It prints its time estimate first and
# the measured time at the end; docs/study.md, "Reproduce", states the time it took.
TUNE_OPTIONS ?= --horizon 16 --population-per-coordinate 4 --generations 10 --seeds 1,2,3
TUNE_FMUS ?= native
TUNE_WORKERS = $(or $(WORKERS),2)
tune: fmus
	$(BIN)/ehss tune scenarios/paper_no_load.toml --controllers all --param-set paper,realistic \
	  $(TUNE_OPTIONS) --fmus $(TUNE_FMUS) --workers $(TUNE_WORKERS) --force

# The second objective (pure RMS, an unstable candidate disqualified) for every law, seed and
# plant set, into presets of their own (rms_<set>_<law>_s<seed>; the study's tuned_* stay).
# Its budget is make tune's, the same for every law (TUNE_RMS_OPTIONS: 4 candidates per
# searched coordinate in each of 10 generations, the 16 s horizon, seeds 1,2,3), so the two
# objectives are compared at one budget; it takes about as long as make tune.
TUNE_RMS_OPTIONS ?= $(TUNE_OPTIONS)
tune-rms: fmus
	$(BIN)/ehss tune scenarios/paper_no_load.toml --controllers all --param-set paper,realistic \
	  --objective rms $(TUNE_RMS_OPTIONS) --fmus $(TUNE_FMUS) --workers $(TUNE_WORKERS) --force

# The shipped scenarios with the controller FMU's default gains, every law of the controller
# registry (--controllers all), one metrics table each.
compare: fmus
	$(BIN)/ehss compare scenarios/paper_no_load.toml --controllers all -o out/paper_no_load
	$(BIN)/ehss compare scenarios/paper_spring.toml --controllers all -o out/paper_spring

# The suite on TEST_WORKERS pytest-xdist processes (tests/conftest.py says what they
# share); TEST_WORKERS=0 runs it in this one process.
TEST_WORKERS ?= 2
PYTEST := $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadgroup

test: $(STAMP)
	$(BIN)/ruff check .
	$(PYTEST)

# The unit tier (tests/conftest.py says which tests it holds).
test-fast: $(STAMP)
	$(BIN)/ruff check .
	$(PYTEST) -m unit

clean:
	rm -rf $(VENV) out build
