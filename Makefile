# Two commands do all the set-up (README): `make run` and `make test`.
VENV   ?= .venv
PYTHON ?= python3
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed-stamp

.PHONY: run test test-slow bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

## run: the main job on the default scene
run: $(STAMP)
	$(VENV)/bin/dynplate omega --shape graphene --aspect-ratio 10 --slip-length 0.08 --phi 0
	$(VENV)/bin/dynplate critical-slip --aspect-ratio 10

## test: the fast test suite (what CI runs)
test: $(STAMP)
	$(PY) -m pytest -m "not slow" -q

## test-slow: convergence studies marked slow
test-slow: $(STAMP)
	$(PY) -m pytest -m slow -q

## bench: accuracy-versus-time table of the BIM
bench: $(STAMP)
	$(PY) examples/benchmark_bim.py

clean:
	rm -rf $(VENV) .pytest_cache
