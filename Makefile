# Two commands do all the set-up (README): `make run` and `make test`.
VENV        ?= .venv
PYTHON      ?= python3
PY           = $(VENV)/bin/python
STAMP        = $(VENV)/.installed-stamp
CONSTRAINTS  = constraints.txt

.PHONY: run test lint test-slow hardcases bench bench-dynamic buckling-study calibrate convergence sweep phase-diagram atlas flexible-atlas rheology-figures studies figures tutorials docs docs-site lock clean

# the pinned versions of constraints.txt (`make lock` refreshes them from pyproject's ranges)
$(STAMP): pyproject.toml $(CONSTRAINTS)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c $(CONSTRAINTS) -e '.[test,docs]'
	touch $(STAMP)

SCENE ?= examples/scenes/aligned_graphene.toml
OUT   ?= outputs/aligned_graphene.h5

## run: the main job on the default scene (trajectory file, its analysis and a plot)
run: $(STAMP)
	rm -f $(OUT)
	$(VENV)/bin/dynplate simulate $(SCENE) -o $(OUT)
	$(VENV)/bin/dynplate analyze $(OUT)
	$(VENV)/bin/dynplate plot $(OUT) -o $(OUT:.h5=.png)

## test: lint, format and type checks, then the fast test suite (what CI runs)
test: lint
	$(PY) -m pytest -m "not slow" -q -n 2 --dist loadgroup

## lint: ruff (lint and format, pyproject's configuration) and mypy on the public API
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

## test-slow: convergence studies marked slow
test-slow: $(STAMP)
	$(PY) -m pytest -m slow -q -n 2 --dist loadgroup

## hardcases: the hard-case table, fast and slow cases (tests/hard_cases; about 4 min on 2 cores),
## printed and written to docs/generated/hard_cases.md
hardcases: $(STAMP)
	$(PY) -m pytest tests/hard_cases -m "" -q -n 2 --hard-case-table docs/generated/hard_cases.md

## bench: accuracy-versus-time tables of the rigid BIM and of a flexible right-hand side, whole
## commands timed now and at the previous release side by side, the accuracy-cost figure, and the
## commands with speed targets, derivatives and XLA's CPU emitters compared, gathered into
## docs/generated/performance.md with the machine they were measured on (about 40 min)
bench: $(STAMP)
	$(PY) examples/bench_report.py

## bench-dynamic: wall seconds per revolution of the dynamic shape mode's buckling case against the
## surface nodes and the tolerance, side by side (about 10 min)
bench-dynamic: $(STAMP)
	$(PY) examples/benchmark_dynamic.py

## buckling-study: the dynamic shape mode's buckling case at rigidity 0.3, 0.2, 0.1 (three revolutions
## each: period, C1 growth per compressional passage, [eta], N1), written to docs/generated/buckling_study.md
## (about 15 minutes)
buckling-study: $(STAMP)
	$(PY) examples/buckling_study.py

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

## atlas: the rigid graphene atlas, 10^4 points (a/b x lambda/b x layers, examples/sweeps/atlas.toml) on a
## 2-worker Dask cluster, outputs/atlas.nc and a phase diagram per layer count in outputs/atlas.png
## (resumable: run again after a kill)
atlas: $(STAMP)
	$(VENV)/bin/dynplate sweep examples/sweeps/atlas.toml -o outputs/atlas.nc --workers 2 --json
	$(VENV)/bin/dynplate plot-sweep outputs/atlas.nc -o outputs/atlas.png --json

## flexible-atlas: the flexible graphene atlas, 500 quasi-static tabulated trajectories (a/b x lambda/b x
## rigidity, examples/sweeps/flexible_atlas.toml) on a 2-worker Dask cluster, outputs/flexible_atlas.nc and a
## phase diagram per rigidity in outputs/flexible_atlas.png (about 10 min)
flexible-atlas: $(STAMP)
	$(VENV)/bin/dynplate sweep examples/sweeps/flexible_atlas.toml -o outputs/flexible_atlas.nc --workers 2 --json
	$(VENV)/bin/dynplate plot-sweep outputs/flexible_atlas.nc -o outputs/flexible_atlas.png --json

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

## tutorials: run the tutorials of the documentation (examples/tutorial_*.py), writing their figures
## and outputs under docs/tutorials/ (about 3 min)
tutorials: $(STAMP)
	for script in examples/tutorial_*.py; do $(PY) $$script || exit 1; done

## docs: the tutorials, then the documentation site, built offline into site/ (strict: a warning fails)
docs: tutorials docs-site

## docs-site: the site alone, from the pages and figures as they are
docs-site: $(STAMP)
	$(VENV)/bin/mkdocs build --strict --site-dir site

## lock: constraints.txt refreshed from pyproject's ranges (newest versions that satisfy them)
lock:
	rm -rf .venv-lock
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/pip install --quiet --upgrade pip
	.venv-lock/bin/pip install --quiet -e '.[test,docs]'
	(echo "# Pinned versions for make run and make test (pip constraints). Refresh with make lock."; \
	 .venv-lock/bin/pip freeze --exclude-editable) > $(CONSTRAINTS)
	rm -rf .venv-lock

clean:
	rm -rf $(VENV) .pytest_cache site
