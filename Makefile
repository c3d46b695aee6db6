# The two commands of the README:
#   make demo   set up, then run the main job (a small real experiment end to end)
#   make test   set up, then run the test suite
# Both create ./.venv on first use; later runs reuse it.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-dev

.PHONY: setup test test-fast demo lint clean

# pip >= 21.3 installs a pyproject project editable (PEP 660); a newer bundled pip is kept as it is (no download:
# `--upgrade pip` fetched the newest pip on every fresh setup, about 13 s on a busy 2-core machine).
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check "pip>=21.3"
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e ".[dev]"
	touch $(STAMP)

setup: $(STAMP)

# Two pytest workers (pytest-xdist), one per core of a 2-core CI machine; each test file stays on one worker
# (--dist loadfile), so a module's fixtures are built once. Each worker is one single-threaded XLA process.
test: $(STAMP)
	MUJOCO_GL=$${MUJOCO_GL:-egl} XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \
		$(BIN)/python -m pytest -q -n 2 --dist loadfile

# The fast tier: everything but the modules that train agents or run whole pipelines (tests/conftest.py)
test-fast: $(STAMP)
	MUJOCO_GL=$${MUJOCO_GL:-egl} XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \
		$(BIN)/python -m pytest -q -n 2 --dist loadfile -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks scripts

demo: $(STAMP)
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(BIN)/python -m motorsynergy demo --out results/demo

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache
