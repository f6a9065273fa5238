# mcts-cem — every entry point a user or CI needs. `make smoke` and `make test` do all the
# set-up a fresh machine needs (README.md).

CARGO ?= cargo
# The binary, wherever cargo puts it (CARGO_TARGET_DIR is honoured).
BIN := $(or $(CARGO_TARGET_DIR),target)/release/mcts-cem
PYTHON ?= python3
# A project-local venv with the pinned oracles (tests/fixtures/requirements.txt): gymnasium,
# numpy and the MuJoCo 3.17.0 wheel, whose libmujoco.so and headers the Rust build links.
VENV := .venv
REQUIREMENTS := tests/fixtures/requirements.txt
# MuJoCo for the build: lib/ (libmujoco.so.3.17.0 + libmujoco.so), include/, assets/half_cheetah.xml.
# .cargo/config.toml points MUJOCO_DYNAMIC_LINK_DIR here; build.rs sets the rpath.
MUJOCO := .cache/mujoco
THREADS ?= 2
# The paper's manifests of a directory, cheapest first (then any others there).
PAPER_ORDER := pendulum sparse_mountain_car halfcheetah_run halfcheetah_flip
paper = $(wildcard $(foreach m,$(PAPER_ORDER),$(1)/$(m).toml)) $(filter-out $(foreach m,$(PAPER_ORDER),$(1)/$(m).toml),$(sort $(wildcard $(1)/*.toml)))

.PHONY: build install smoke test bench replicate replicate-2core readings baselines run-manifests report verify check-figures check-slurm fixtures mujoco

## build: install MuJoCo if needed, then the release binary target/release/mcts-cem
## (it runs with no extra environment variables)
build: $(MUJOCO)/.installed
	$(CARGO) build --release --locked

## install: `mcts-cem` on your PATH (cargo's bin directory, ~/.cargo/bin unless CARGO_INSTALL_ROOT
## says otherwise), built in target/ like `build` (no second cold build). It finds MuJoCo in this
## checkout's .cache/mujoco, so keep the checkout where it is.
install: $(MUJOCO)/.installed
	$(CARGO) install --path . --locked --target-dir $(or $(CARGO_TARGET_DIR),target)

## smoke: build, run experiments/smoke.toml from scratch, analyze it
smoke: build
	rm -rf results/smoke report/smoke
	$(BIN) run experiments/smoke.toml --threads $(THREADS)
	$(BIN) analyze results/smoke
	@echo "smoke: results in results/smoke/, figures report/smoke/pendulum.svg and report/smoke/halfcheetah-run.svg, table report/smoke/summary.md"

## test: install MuJoCo if needed, then the whole test suite, on the release profile `build` uses
test: $(MUJOCO)/.installed
	$(CARGO) test --release --locked

## bench: speed benchmarks, results in results/bench/*.json and the table report/bench.md
## (never timed in unit tests)
bench: build
	$(CARGO) bench --locked --bench envs --bench model --bench plan
	$(BIN) bench-report

## replicate: every manifest in experiments/paper/, then the report (resumes where it stopped).
## It first prints the trials and the projected wall time (`mcts-cem estimate`, from
## results/bench/), and stops when that is over 12 hours unless CONFIRM=1.
replicate: build
	@$(MAKE) --no-print-directory run-manifests MANIFESTS="$(call paper,experiments/paper)"

## replicate-2core: the reduced budgets of experiments/paper-2core/ (about a night each here)
replicate-2core: build
	@$(MAKE) --no-print-directory run-manifests MANIFESTS="$(call paper,experiments/paper-2core)"

## readings: the manifests of experiments/readings/ in the order their bases need (resumes, like
## replicate): the claims tested again under the paper's open readings, paired with their bases
READINGS_ORDER := halfcheetah_run-2core-sims100 halfcheetah_flip-2core-sims100 sparse_mountain_car-step-cost \
  halfcheetah_run-2core-clip halfcheetah_flip-2core-clip sparse_mountain_car-tree-info-gain
readings: build
	@$(MAKE) --no-print-directory run-manifests MANIFESTS="$(wildcard $(foreach m,$(READINGS_ORDER),experiments/readings/$(m).toml)) \
	  $(filter-out $(foreach m,$(READINGS_ORDER),experiments/readings/$(m).toml),$(sort $(wildcard experiments/readings/*.toml)))"

## baselines: the manifests of experiments/baselines/ (resumes, like replicate), cheapest first: planners
## beyond the paper (iCEM, MPPI, MCTS-iCEM) beside its own; no claim of the paper is judged on them
baselines: build
	@$(MAKE) --no-print-directory run-manifests MANIFESTS="$(call paper,experiments/baselines)"

run-manifests:
	@set -e; [ -n "$(MANIFESTS)" ] || { echo "no manifests to run" >&2; exit 2; }; \
	$(BIN) estimate $(MANIFESTS) --threads $(THREADS) --limit-hours 12 $(if $(filter 1,$(CONFIRM)),--confirmed); \
	for m in $(MANIFESTS); do \
	  echo "== $$m"; $(BIN) run $$m --threads $(THREADS); \
	  $(BIN) analyze $$m; \
	done

## report: analyze every results directory into report/ (one whose first trial is still
## running is skipped, and said)
report: build
	$(BIN) analyze results

## verify: rerun the first episodes of committed trials and compare the bytes with results/
## (MANIFEST, EPISODES and ONLY to choose; by default one seed of each Pendulum planner,
## through its first planned episode: `mcts-cem verify`'s own default)
MANIFEST ?= experiments/paper/pendulum.toml
verify: build
	$(BIN) verify $(MANIFEST) $(if $(EPISODES),--episodes $(EPISODES)) $(foreach o,$(ONLY),--only $(o))

## check-slurm: a single-node Slurm cluster (installed with apt-get if missing) runs the committed
## job array contrib/slurm/replicate.sbatch on experiments/smoke.toml: per-task trees merged, one
## shared tree, a cancelled and resubmitted task, a merge missing a shard; byte-identical to an
## unsharded run; every daemon it started stopped. Needs root (apt, munge).
check-slurm: build
	contrib/slurm/check.sh

## check-figures: render every SVG under report/ to PNG in headless Chromium (Debian: apt-get
## install chromium) and check that each has ink on it; outside `make test`, so CI needs no browser
CHROMIUM ?= $(or $(shell command -v chromium 2>/dev/null),$(shell command -v chromium-browser 2>/dev/null))
check-figures: $(VENV)/.installed
	@[ -n "$(CHROMIUM)" ] || { echo "error: no chromium on PATH (Debian: apt-get install chromium)" >&2; exit 2; }
	@set -e; out=$$(mktemp -d); n=0; \
	for f in $$(find report -name '*.svg' | sort); do \
	  png=$$out/$$(echo $$f | tr / _).png; \
	  $(CHROMIUM) --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1400,900 \
	    --screenshot=$$png file://$$(pwd)/$$f >/dev/null 2>&1; \
	  $(VENV)/bin/python -c 'import sys, imageio.v3 as iio; a = iio.imread(sys.argv[1]); ink = (a[..., :3] < 200).any(-1).mean(); print(f"{ink:7.2%} ink  {sys.argv[2]}"); sys.exit(0 if ink > 0.002 else 1)' $$png $$f \
	    || { echo "error: $$f renders blank" >&2; exit 1; }; \
	  n=$$((n+1)); \
	done; echo "check-figures: $$n figure(s) render with ink (PNGs in $$out)"

## fixtures: regenerate the oracle fixtures in tests/fixtures/ with the pinned oracles
fixtures: $(VENV)/.installed
	$(VENV)/bin/python tests/fixtures/pendulum/make_fixture.py tests/fixtures/pendulum/trajectories.csv
	$(VENV)/bin/python tests/fixtures/mountain_car/make_fixture.py tests/fixtures/mountain_car/trajectories.csv
	$(VENV)/bin/python tests/fixtures/half_cheetah/make_fixture.py tests/fixtures/half_cheetah
	$(VENV)/bin/python tests/fixtures/info_gain/make_fixture.py tests/fixtures/info_gain/ev.json
	$(VENV)/bin/python tests/fixtures/colored_noise/make_fixture.py tests/fixtures/colored_noise/noise.json
	$(VENV)/bin/python tests/fixtures/icem/make_fixture.py tests/fixtures/icem/decisions.json
	$(VENV)/bin/python tests/fixtures/mppi/make_fixture.py tests/fixtures/mppi/decisions.json
	$(VENV)/bin/python tests/fixtures/stats/make_fixture.py tests/fixtures/stats/cases.json
	$(VENV)/bin/python tests/fixtures/cross_task/make_fixture.py tests/fixtures/cross_task/cases.json

## mujoco: the MuJoCo 3.17.0 library, headers and half_cheetah.xml under .cache/mujoco
mujoco: $(MUJOCO)/.installed

$(VENV)/.installed: $(REQUIREMENTS)
	@$(PYTHON) -m venv $(VENV) || { echo "error: '$(PYTHON) -m venv' failed: install Python 3 with venv (Debian: apt-get install python3-venv)" >&2; exit 2; }
	@$(VENV)/bin/pip install --quiet --disable-pip-version-check -r $(REQUIREMENTS) || { \
	  echo "error: could not install the pinned oracles ($(REQUIREMENTS)) from PyPI;" >&2; \
	  echo "       MuJoCo 3.17.0 comes from the wheel mujoco==3.17.0 (pip install mujoco==3.17.0)" >&2; exit 2; }
	@touch $@

$(MUJOCO)/.installed: $(VENV)/.installed
	@set -e; \
	mj=$$($(VENV)/bin/python -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))'); \
	gym=$$($(VENV)/bin/python -c 'import gymnasium, os; print(os.path.dirname(gymnasium.__file__))'); \
	test -f "$$mj/libmujoco.so.3.17.0" || { echo "error: $$mj has no libmujoco.so.3.17.0 (is mujoco==3.17.0 installed?)" >&2; exit 2; }; \
	rm -rf $(MUJOCO); mkdir -p $(MUJOCO)/lib $(MUJOCO)/assets; \
	cp "$$mj/libmujoco.so.3.17.0" $(MUJOCO)/lib/; ln -s libmujoco.so.3.17.0 $(MUJOCO)/lib/libmujoco.so; \
	cp -r "$$mj/include" $(MUJOCO)/include; \
	cp "$$gym/envs/mujoco/assets/half_cheetah.xml" $(MUJOCO)/assets/; \
	touch $@; echo "MuJoCo 3.17.0 installed in $(MUJOCO)"
