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

# regenerate the shipped models and Table I from scratch (~5 min on 2 cores): 4,800 hand-overs with
# domain-randomised pads around the calibrated Myrmex model, the three variants with augmentation
ROBOT ?= tiago
MODELS ?= estimators/models
models: setup
	$(BIN)/place-by-touch collect --robot $(ROBOT) --objects cylinder,cuboid --samples 4800 --workers 2 --seed 0 --out $(OUT)/train_$(ROBOT).npz
	$(BIN)/place-by-touch train --data $(OUT)/train_$(ROBOT).npz --variant all --epochs 40 --seed 0 --out $(MODELS) --plots docs --table docs/table1_$(ROBOT).md --force
	$(BIN)/python tests/data/make_recorded_samples.py $(OUT)/train_$(ROBOT).npz $(MODELS)

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
