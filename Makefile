# Two commands do all set-up: `make demo` (install + one simulated placing episode) and
# `make test` (install + the test suite). Everything is installed into ./.venv.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: setup demo test lint bench models graphviz clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e ".[dev]"
	touch $(STAMP)

setup: $(STAMP) graphviz

# the tree picture needs graphviz's `dot`; install it where we can (root on Debian), else skip
graphviz:
	@command -v dot >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 && \
	  (apt-get update -qq && apt-get install -y -qq graphviz >/dev/null) || \
	  echo "note: graphviz 'dot' not installed; tree pictures will be written as .dot only"; }

demo: setup
	$(BIN)/place-by-touch demo --object cylinder --estimator tactile --seed 0 --out $(OUT)/demo

test: setup
	$(BIN)/python -m pytest -q

lint: setup
	$(BIN)/ruff check .

bench: setup
	for b in bench/bench_*.py; do $(BIN)/python $$b || exit 1; done

# regenerate the shipped models and Table I from scratch (~2 min on 2 cores)
models: setup
	$(BIN)/place-by-touch collect --objects cylinder,cuboid --samples 1600 --workers 2 --seed 0 --out $(OUT)/train_1600.npz
	$(BIN)/place-by-touch train --data $(OUT)/train_1600.npz --variant all --epochs 40 --seed 0 --out estimators/models --table docs/table1.md
	mv estimators/models/*_loss.png docs/ 2>/dev/null || true
	$(BIN)/python tests/data/make_recorded_samples.py $(OUT)/train_1600.npz

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
