# Two commands do all the set-up (README): `make run` and `make test`.
VENV   ?= .venv
PYTHON ?= python3
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed-stamp

.PHONY: run test test-slow hardcases bench calibrate convergence sweep phase-diagram rheology-figures studies figures clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

SCENE ?= examples/scenes/aligned_graphene.toml
OUT   ?= outputs/aligned_graphene.h5

## run: the main job on the default scene (trajectory file, its analysis and a plot)
run: $(STAMP)
	rm -f $(OUT)
	$(VENV)/bin/dynplate simulate $(SCENE) -o $(OUT)
	$(VENV)/bin/dynplate analyze $(OUT)
	$(VENV)/bin/dynplate plot $(OUT) -o $(OUT:.h5=.png)

## test: the fast test suite (what CI runs)
test: $(STAMP)
	$(PY) -m pytest -m "not slow" -q -n 2 --dist loadgroup

## test-slow: convergence studies marked slow
test-slow: $(STAMP)
	$(PY) -m pytest -m slow -q -n 2 --dist loadgroup

## hardcases: the hard-case table, fast and slow cases (tests/hard_cases; about 4 min on 2 cores),
## printed and written to outputs/hard_cases.md
hardcases: $(STAMP)
	$(PY) -m pytest tests/hard_cases -m "" -q -n 2 --hard-case-table outputs/hard_cases.md

## bench: accuracy-versus-time tables of the rigid BIM and of a flexible right-hand side, whole
## commands timed now and at the baseline revision side by side, and outputs/accuracy_cost.png
bench: $(STAMP)
	$(PY) examples/benchmark_bim.py
	$(PY) examples/benchmark_flexible.py
	$(PY) examples/benchmark_speed.py
	$(PY) examples/accuracy_cost.py

## calibrate: the errors of the accuracy ladder (dynplate/core/accuracy.py) against much finer runs
calibrate: $(STAMP)
	$(PY) examples/accuracy_calibration.py

## convergence: observed orders of Omega(0) with resolution
convergence: $(STAMP)
	$(PY) examples/convergence_omega.py

## sweep: period and phi_c across slip lengths (outputs/orbit_sweep.png)
sweep: $(STAMP)
	$(PY) examples/orbit_sweep.py

## phase-diagram: the rigid aligned/tumbling map over a/b and lambda/b on a 2-worker Dask cluster
## (examples/sweeps/phase_diagram.toml; outputs/phase_diagram.nc and .png)
phase-diagram: $(STAMP)
	$(VENV)/bin/dynplate sweep examples/sweeps/phase_diagram.toml -o outputs/phase_diagram.nc --workers 2 --json
	$(VENV)/bin/dynplate plot-sweep outputs/phase_diagram.nc -o outputs/phase_diagram.png --json

## rheology-figures: [eta] and N1 of a dilute suspension against Pe (aligned graphene, a/b 10, lambda/a 8)
## and against the slip length (a/b 10, Pe 100): docs/rheology_peclet.png, docs/rheology_slip.png (20 s)
rheology-figures: $(STAMP)
	$(VENV)/bin/dynplate rheology examples/scenes/aligned_graphene.toml --peclet-sweep 0.01 1e5 29 -o docs/rheology_peclet.png --json
	$(VENV)/bin/dynplate rheology examples/scenes/tumbling_graphene.toml --peclet 100 --slip-sweep 0.005 20 25 -o docs/rheology_slip.png --json

## studies: flexible-platelet studies against the paper's claims (about 40 min; figures in outputs/)
studies: $(STAMP)
	$(PY) examples/beam_convergence.py
	$(PY) examples/critical_slip_flexible.py
	$(PY) examples/flexible_studies.py

## figures: every figure of the paper the model makes: outputs/figures/figN.png and claims.md (README
## "Paper figures"; FIGURES=2,7,10 for some of them, FIGURE_FLAGS=--quick for a smoke run)
FIGURES      ?=
FIGURE_FLAGS ?=
figures: $(STAMP)
	$(PY) examples/paper_figures.py $(if $(FIGURES),--only $(FIGURES),) $(FIGURE_FLAGS)

clean:
	rm -rf $(VENV) .pytest_cache
