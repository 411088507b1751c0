# The two commands of the quick start: `make run` and `make test`. Both set everything up.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test test-fast fuzz lint bench clean

# Quiet: the first `make test` sets up .venv and says so in one line; pip's output (notes
# from the build backend included) goes to .venv/install.log, shown only when pip fails.
# The YuMi's compiled sweep kernel is built by its install: a changed source installs again.
$(STAMP): pyproject.toml plugins/*/pyproject.toml plugins/episodic-yumi/episodic_yumi/_kernel/*
	@echo "setting up $(VENV) (the first time: a minute or two; log in $(VENV)/install.log)"
	@test -x $(BIN)/python || $(PY) -m venv $(VENV)
	@{ $(BIN)/python -m pip install --disable-pip-version-check --upgrade pip "setuptools>=77" \
	   && $(BIN)/python -m pip install --disable-pip-version-check -e ".[test,amqp]" \
	      -e plugins/episodic-tending -e plugins/episodic-yumi -e plugins/episodic-conveyor; \
	 } > $(VENV)/install.log 2>&1 || { cat $(VENV)/install.log; exit 1; }
	@touch $(STAMP)

# Teach the shipped cell by keyboard (the TUI); save with `s` into ./apps_library/my_tending.
run: $(STAMP)
	@$(BIN)/episodic teach cells/machine_tending.yaml --app my_tending

# Everything (CI runs this: .ci/run): ~1800 tests in $(WORKERS) processes (pytest-xdist; a
# test module stays in one process, so its fixtures start once), ~3 min on 2 cores, then the
# benches in their quick mode; prints the time it took.
WORKERS ?= 2
test: $(STAMP)
	@start=$$(date +%s); \
	$(BIN)/ruff check -q . && $(BIN)/python -m pytest -n $(WORKERS) --dist loadscope \
	  && $(BIN)/python bench/run_all.py --quick; \
	rc=$$?; echo "make test: $$(( $$(date +%s) - start )) s"; exit $$rc

# The quick subset while working: no end-to-end runs, plugin installs or broker (-m).
test-fast: $(STAMP)
	@start=$$(date +%s); \
	$(BIN)/ruff check -q . && $(BIN)/python -m pytest -n $(WORKERS) --dist loadscope \
	  -m "not slow and not amqp"; rc=$$?; \
	echo "make test-fast: $$(( $$(date +%s) - start )) s"; exit $$rc

# The readers' slow fuzz tier: a few thousand mutated files per reader (~2 min).
fuzz: $(STAMP)
	EPISODIC_FUZZ=full $(BIN)/python -m pytest tests/test_fuzz_readers.py

# Every bench in full, then one table: figure, value, target (bench/run_all.py).
bench: $(STAMP)
	$(BIN)/python bench/run_all.py

clean:
	rm -rf $(VENV) build *.egg-info
