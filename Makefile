# Two commands on a fresh machine with only Python 3 and make: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-core test-portable package bench synthetic lint clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[all,test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/gisif demo --force

test: $(STAMP)
	$(BIN)/python -m pytest

# The core install alone (no extras) in a fresh virtualenv: analyze a bundled shape, then the tests that need no extra.
CORE_VENV := .venv-core
EXTRA_MODULES := polyscope matplotlib pymeshlab distributed sklearn
test-core:
	rm -rf $(CORE_VENV)
	$(PYTHON) -m venv $(CORE_VENV)
	$(CORE_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(CORE_VENV)/bin/python -m pip install --quiet '.[test]'
	$(CORE_VENV)/bin/python -c "import importlib.util, sys; sys.exit(any(importlib.util.find_spec(m) for m in sys.argv[1:]))" $(EXTRA_MODULES)
	$(CORE_VENV)/bin/gisif analyze data_synthetic/star.off --out $(CORE_VENV)/out --k 40
	$(CORE_VENV)/bin/python -m pytest -q -p no:cacheprovider

# The sdist and the wheel as a user gets them: build both (the wheel from the sdist), check what they hold, install the
# wheel alone in a fresh virtualenv and run gisif from outside the clone (scripts/checks/check_package.py).
package: $(STAMP)
	rm -rf dist
	$(BIN)/python -m pip install --quiet build
	$(BIN)/python -m build --outdir dist .
	$(BIN)/python scripts/checks/check_package.py dist

# The numerics-sensitive tests again, with numpy and OpenBLAS on other kernels than this CPU's (CI runs both).
PORTABLE_TESTS := tests/test_synthetic.py tests/test_spectrum.py tests/test_groups.py tests/test_multiplicity.py \
	tests/test_descriptors.py tests/symmetry/test_applications.py tests/symmetry/test_maps.py
test-portable: $(STAMP)
	env $$($(BIN)/python scripts/checks/other_dispatch.py) $(BIN)/python -m pytest -q $(PORTABLE_TESTS)

# ruff (pyflakes, pycodestyle, 120 columns; pyproject.toml [tool.ruff]) on the package, tests, scripts and examples.
LINT_STAMP := $(VENV)/.lint-installed
$(LINT_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[lint]'
	touch $(LINT_STAMP)

lint: $(LINT_STAMP)
	$(BIN)/ruff check gisif tests scripts examples

synthetic: $(STAMP)
	$(BIN)/python scripts/make_synthetic.py

clean:
	rm -rf $(VENV) $(CORE_VENV) gisif-out .pytest_cache dist build

BENCH_STAMP := $(VENV)/.bench-installed
$(BENCH_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[bench]'
	touch $(BENCH_STAMP)

bench: $(BENCH_STAMP)
	$(BIN)/python scripts/bench/bench_startup.py
	$(BIN)/python scripts/bench/bench_end_to_end.py
	$(BIN)/python scripts/bench/bench_threads.py
	$(BIN)/python scripts/bench/bench_spectrum.py
	$(BIN)/python scripts/bench/bench_pointcloud.py
	$(BIN)/python scripts/bench/bench_batch.py
	$(BIN)/python scripts/bench/bench_multiplicity.py
	$(BIN)/python scripts/bench/bench_mirror.py
	$(BIN)/python scripts/bench/bench_robustness.py
	$(BIN)/python scripts/bench/bench_symmetry.py --peer
	$(BIN)/python scripts/bench/bench_symmetries.py --remeshed --shared
	$(BIN)/python scripts/checks/check_ground_truth.py
