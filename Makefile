# Each target bootstraps .venv itself: a fresh clone needs nothing but python3.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench bench-search lint clean

# setup.py compiles the kernels ahead of time: reinstall when they change
$(STAMP): pyproject.toml setup.py $(wildcard mavplan/planning/kernels/*.py)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/mavplan demo missions/paper-n40.yaml -o out/demo

test: $(STAMP)
	$(BIN)/ruff check mavplan tests benchmarks
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup

bench: $(STAMP)
	$(BIN)/python benchmarks/planner_speed.py

# search against published results (about 20 minutes): RESULTS.md sections opn, cetsp, search_scale
bench-search: $(STAMP)
	$(BIN)/python benchmarks/opn.py
	$(BIN)/python benchmarks/cetsp.py
	$(BIN)/python benchmarks/search_scale.py

lint: $(STAMP)
	$(BIN)/ruff check mavplan tests benchmarks
	$(BIN)/ruff format --check mavplan tests benchmarks

clean:
	rm -rf $(VENV) out mavplan/planning/_kernels.*.so
