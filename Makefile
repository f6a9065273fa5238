# mcts-cem — every entry point a user or CI needs. `make smoke` and `make test` do all the
# set-up a fresh machine needs (README.md).

CARGO ?= cargo
BIN := target/release/mcts-cem
PYTHON ?= python3
VENV := .venv
# Oracle packages for the fixture scripts, pinned (DESIGN.md §4).
GYMNASIUM := gymnasium==1.4.0
NUMPY := numpy==2.4.6
THREADS ?= 2

.PHONY: build smoke test replicate report fixtures bench clean-smoke

## build: the release binary target/release/mcts-cem (runs with no extra environment)
build:
	$(CARGO) build --release --locked

## smoke: build, run experiments/smoke.toml from scratch, analyze it
smoke: build
	rm -rf results/smoke report/smoke
	$(BIN) run experiments/smoke.toml --threads $(THREADS)
	$(BIN) analyze results/smoke
	@echo "smoke: results in results/smoke/, figure report/smoke/pendulum.svg, table report/smoke/summary.md"

## test: the whole test suite (unit and integration), on the release profile `build` uses
test:
	$(CARGO) test --release --locked

## replicate: every manifest in experiments/paper/, then the report (resumes where it stopped)
replicate: build
	@set -e; for m in $(sort $(wildcard experiments/paper/*.toml)); do \
	  echo "== $$m"; $(BIN) run $$m --threads $(THREADS); \
	  $(BIN) analyze results/$$(basename $$m .toml); \
	done; \
	[ -n "$(wildcard experiments/paper/*.toml)" ] || echo "replicate: experiments/paper/ has no manifests yet"

## report: analyze every results directory into report/
report: build
	@set -e; for d in results/*/; do [ -d "$$d" ] && [ "$$d" != "results/bench/" ] && $(BIN) analyze $$d; done; true

## fixtures: regenerate the oracle fixtures in tests/fixtures/ with pinned gymnasium
fixtures: $(VENV)/.installed
	$(VENV)/bin/python tests/fixtures/pendulum/make_fixture.py tests/fixtures/pendulum/trajectories.csv
	$(VENV)/bin/python tests/fixtures/mountain_car/make_fixture.py tests/fixtures/mountain_car/trajectories.csv

$(VENV)/.installed:
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet $(GYMNASIUM) $(NUMPY)
	touch $@
