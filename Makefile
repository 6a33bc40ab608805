# The two commands of the README: `make study` (the main job) and `make test` (the whole suite).
# Both create .venv and install the project with its test extra when missing.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: test study lint bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check --upgrade pip
	$(PY) -m pip install -q --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m ruff check src tests fmu_src benchmarks build_fmu.py
	$(PY) -m pytest -q

study: $(STAMP)
	$(VENV)/bin/og5 study

bench: $(STAMP)
	for f in benchmarks/bench_*.py; do $(PY) $$f || exit 1; done

lint: $(STAMP)
	$(PY) -m ruff check src tests fmu_src benchmarks build_fmu.py

clean:
	rm -rf $(VENV) out build dist *.egg-info
