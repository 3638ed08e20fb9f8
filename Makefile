# Bias-momentum satellite toolkit.
#   make derive   set up .venv if needed, derive the model, write generated/
#   make test     set up .venv if needed, run the tests
#   make bench    benchmarks (derivation stages, generated C against CasADi's)
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: derive test bench setup clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@echo "setup: installing the project and its test tools into $(VENV)"
	@$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@touch $(STAMP)

derive: $(STAMP)
	@$(PY) -m derive derive

test: $(STAMP)
	@$(PY) -m pytest -q

bench: $(STAMP)
	@$(PY) bench/run.py

clean:
	rm -rf $(VENV) build *.egg-info
