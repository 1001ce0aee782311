# The README's two commands: `make repro` (set up + the whole pipeline on the active profile)
# and `make test` (set up + the test suite). `make setup` is idempotent: it reinstalls only when
# requirements.lock, pyproject.toml or the checkout's location change. The dependencies live in a
# venv shared by the clones of this machine (built once per lock file); each clone gets a thin venv
# of its own on top of it, holding its editable install (scripts/clone_venv.sh).
PYTHON ?= python3.11
VENV ?= .venv
BIN := $(VENV)/bin
VENV_CACHE ?= $(or $(COPOLICY_VENV_CACHE),$(HOME)/.cache/copolicy)
SHARED_VENV ?= $(VENV_CACHE)/venv-$(shell sha256sum requirements.lock | cut -c1-16)
KEY := $(shell cat requirements.lock pyproject.toml | sha256sum | cut -c1-12)-$(shell echo $(CURDIR) | sha256sum | cut -c1-8)
STAMP := $(VENV)/.installed-$(KEY)
# librosa's numba kernels, compiled once per shared venv and copied into each clone's empty caches
# (copolicy/numba_cache.py; tests/conftest.py seeds each xdist worker's from it too).
NUMBA_WARM := $(SHARED_VENV)/numba-cache
RUN := env PATH="$(CURDIR)/$(BIN):$$PATH" HF_HUB_OFFLINE=1 WANDB_MODE=disabled DVC_NO_ANALYTICS=1 \
	MUJOCO_GL=$${MUJOCO_GL:-egl} NUMBA_CACHE_DIR="$(CURDIR)/.cache/numba" HF_HOME="$(CURDIR)/.cache/hf" \
	COPOLICY_NUMBA_WARM="$(NUMBA_WARM)"
PYTEST_ARGS ?= -n 2 --dist loadgroup
# DVC's cache (stage outputs and the run cache) lives outside the work tree, so that a fresh clone on
# the same machine restores every finished stage instead of re-running it. Set in .dvc/config.local
# (never committed); override with `make setup DVC_CACHE=/path`.
DVC_CACHE ?= $(HOME)/.cache/copolicy/dvc-cache

.PHONY: setup dvc-cache numba-cache print-numba-warm repro default-report smoke test test-slow lint format deps bench clean-venv

setup: $(STAMP) dvc-cache numba-cache

dvc-cache:
	mkdir -p "$(DVC_CACHE)"
	$(BIN)/dvc cache dir --local "$(DVC_CACHE)"

print-numba-warm:
	@echo "$(NUMBA_WARM)"

numba-cache: $(STAMP)
	$(RUN) $(BIN)/python -m copolicy.numba_cache warm "$(NUMBA_WARM)"
	$(RUN) $(BIN)/python -m copolicy.numba_cache seed --from "$(NUMBA_WARM)" .cache/numba .cache/numba/worker-0 .cache/numba/worker-1

$(STAMP): requirements.lock pyproject.toml scripts/clone_venv.sh
	scripts/clone_venv.sh $(PYTHON) "$(SHARED_VENV)" $(VENV)
	touch $@

# The run's log (every line time-stamped; a resumed run appends to it): stage times for the report.
REPRO_LOG ?= $(HOME)/.cache/copolicy/logs/repro-$(shell git rev-parse --short HEAD 2>/dev/null || echo unversioned).log

# `dvc repro`, with stages side by side where their cores allow (copolicy/repro.py): the same
# stages, dvc.lock and cache as `dvc repro`, which also works and runs them one at a time.
repro: setup
	mkdir -p "$(dir $(REPRO_LOG))"
	$(RUN) bash -o pipefail -c '$(BIN)/python -u -m copolicy.repro 2>&1 | tee -a "$(REPRO_LOG)"'

# Publish evaluation/reports as docs/default-report (refused unless the tree is clean and dvc status is).
default-report: setup
	$(RUN) $(BIN)/python -m copolicy.publish_report --out docs/default-report --log "$(REPRO_LOG)"

smoke: setup
	cp params.yaml .params.yaml.saved
	sed -i 's/^profile: .*/profile: smoke/' params.yaml
	$(RUN) $(BIN)/python -m copolicy.warm_start -- $(BIN)/dvc repro; status=$$?; mv .params.yaml.saved params.yaml; exit $$status

test: setup
	$(RUN) $(BIN)/python -m pytest -q $(PYTEST_ARGS)

test-slow: setup
	$(RUN) $(BIN)/python -m pytest -q -m slow $(PYTEST_ARGS)

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: setup
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

# Regenerate the code part of every stage's deps in dvc.yaml from the import graph (copolicy/stage_deps.py).
deps: setup
	$(RUN) $(BIN)/python -m copolicy.stage_deps --write

bench: setup
	$(RUN) $(BIN)/python benchmarks/collect.py

clean-venv:
	rm -rf $(VENV)
