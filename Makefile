# The two commands of the quick start: `make run` and `make test`. Both set everything up.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint bench clean

$(STAMP): pyproject.toml plugins/*/pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip "setuptools>=70.1"
	$(BIN)/python -m pip install -q -e ".[test,amqp]" -e plugins/episodic-tending -e plugins/episodic-yumi -e plugins/episodic-conveyor
	touch $(STAMP)

# Teach the shipped cell by keyboard (the TUI); save with `s` into ./apps_library/my_tending.
run: $(STAMP)
	$(BIN)/episodic teach cells/machine_tending.yaml --app my_tending

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest
	$(BIN)/python bench/run_all.py --quick

# Every bench in full, then one table: figure, value, target (bench/run_all.py).
bench: $(STAMP)
	$(BIN)/python bench/run_all.py

clean:
	rm -rf $(VENV) build *.egg-info
