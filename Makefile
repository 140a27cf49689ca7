# taopdp — `make demo` solves the shipped Sioux Falls instance, `make test` runs the test suite.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup demo test test-slow bench lint clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

demo: setup
	$(BIN)/taopdp solve instances/sioux.json --formulation taop-dp --backend enum --output runs/sioux-taop-dp.json
	$(BIN)/taopdp verify instances/sioux.json runs/sioux-taop-dp.json

lint: setup
	$(BIN)/ruff check taopdp tests benchmarks

test: lint
	$(BIN)/python -m pytest -q

test-slow: setup
	$(BIN)/python -m pytest -q -m slow

bench: setup
	$(BIN)/python -m pytest benchmarks -o python_files='bench_*.py' -m 'not slow' --benchmark-only \
		--benchmark-columns=min,mean,median,max,rounds --benchmark-json=runs/benchmarks.json

clean:
	rm -rf $(VENV) runs .pytest_cache .ruff_cache
