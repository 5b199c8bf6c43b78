# The README's two commands live here; both bootstrap .venv on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
REPORT_DIR ?= out/report

.PHONY: test test-fast typecheck report lint venv clean ppo-check

$(STAMP): pyproject.toml model/_core.c mjcf/_loop.c $(wildcard model/_*.h) mjcf/_map.h
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

# the suite on every core (pytest-xdist); tests marked slow go first (tests/conftest.py)
test: $(STAMP)
	$(BIN)/ruff check .
	$(MAKE) --no-print-directory typecheck
	$(BIN)/pytest -q -n auto --dist worksteal

# mypy over .venv/typeroot, a tree of links that gives it the import names (see pyproject.toml)
TYPEROOT := $(VENV)/typeroot
typecheck: $(STAMP)
	@mkdir -p $(TYPEROOT)/ballbot
	@for d in cli model mjcf validation viz envs; do ln -sfn $(CURDIR)/$$d $(TYPEROOT)/ballbot/$$d; done
	cd $(TYPEROOT) && $(CURDIR)/$(BIN)/mypy --config-file $(CURDIR)/pyproject.toml --strict \
		-p ballbot.model -p ballbot.mjcf
	cd $(TYPEROOT) && $(CURDIR)/$(BIN)/mypy --config-file $(CURDIR)/pyproject.toml \
		-p ballbot.cli -p ballbot.validation -p ballbot.viz -p ballbot.envs

# The inner loop: the physics and unit tests of the model, its controllers and the design's
# citations (under a minute on 2 cores); `make test` runs everything.
FAST_TESTS := tests/test_quaternion.py tests/test_params.py tests/test_planar.py \
	tests/test_spatial.py tests/test_controllers.py tests/test_linear.py tests/test_lqr.py \
	tests/test_simulation.py tests/test_docs.py

test-fast: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/pytest -q $(FAST_TESTS)

lint: $(STAMP)
	$(BIN)/ruff check .

# The main job: staged standalone-vs-MuJoCo checks and the thesis's experiments at the default
# resolution -> out/report/{report.html, report.md, metrics.json, figures/, fig4_3.rrd}.
# Exit status 1 when a check fails. Scenario results are cached in out/report/cache.
report: $(STAMP)
	$(BIN)/ballbot validate --out $(REPORT_DIR)

# The PPO training check (docs/envs.md §7), outside `make test`: installs the train extra
# (stable-baselines3, the CPU build of PyTorch; about 700 MB) and trains for 200k steps (~2 min)
PPO_STEPS ?= 200000
ppo-check: $(STAMP)
	$(BIN)/pip install --quiet -e '.[dev,train]'
	$(BIN)/python tools/ppo_check.py --steps $(PPO_STEPS) --json out/ppo/balance.json

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
