# Set-up and entry points.  Every target installs what it needs first and is
# idempotent: a second run installs nothing.
PYTHON ?= python3
STAMPS := .stamps
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
DEBIAN_PACKAGES := liggghts openmpi-bin
MPIRUN_FLAGS := $(shell [ "$$(id -u)" = 0 ] && echo --allow-run-as-root)

.PHONY: setup demo model study fidelity test test-fast lint bench clean

$(STAMPS)/debian:
	@mkdir -p $(STAMPS)
	@if ! dpkg -s $(DEBIAN_PACKAGES) >/dev/null 2>&1; then \
	    $(SUDO) apt-get update -qq && \
	    $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $(DEBIAN_PACKAGES); \
	fi
	@touch $@

# The stamp alone cannot tell that the editable install now points at another
# checkout (a second clone's `make setup` re-points it): then install again.
INSTALLED_FROM := $(shell $(PYTHON) -I -c 'import importlib.util, pathlib; s = importlib.util.find_spec("coupling"); print(pathlib.Path(s.origin).resolve().parent.parent if s else "")' 2>/dev/null)
ifneq ($(INSTALLED_FROM),$(realpath $(CURDIR)))
.PHONY: $(STAMPS)/python
endif

$(STAMPS)/python: pyproject.toml
	@mkdir -p $(STAMPS)
	$(PYTHON) -m pip install --quiet --disable-pip-version-check -e '.[test,lint]'
	@touch $@

setup: $(STAMPS)/debian $(STAMPS)/python

demo: setup
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/smoke.toml -o results/smoke

model: setup
	wallimpact model campaigns/model_slopes.toml -o results/model_slopes

# The whole suite: real LIGGGHTS runs and MPI campaigns included (about 12 min; 3 059 tests in 11 min 53 s on 2026-12-24, a fresh clone under bash .ci/run).
test: setup
	$(PYTHON) -m pytest

# The edit-test loop: everything that needs neither LIGGGHTS nor MPI (seconds).
test-fast: $(STAMPS)/python
	$(PYTHON) -m pytest -m "not slow"

lint: $(STAMPS)/python
	$(PYTHON) -m ruff check .
	$(PYTHON) -m ruff format --check .
	$(PYTHON) -m mypy

bench: setup
	$(PYTHON) benchmarks/bench_bore.py
	$(PYTHON) benchmarks/bench_convert.py
	$(PYTHON) benchmarks/bench_campaign.py
	$(PYTHON) benchmarks/bench_clumps.py
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/width_ladder.toml
	$(PYTHON) benchmarks/bench_scaling.py --ladder campaigns/width_ladder.toml

# The study (about 40 min on 2 cores): the accuracy ladder, the check of the
# combined setting, the slope campaign, then the report in results/study.
study: setup
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/ladder.toml
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/ladder_check.toml
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/slopes.toml
	wallimpact study --ladder campaigns/ladder.toml --check campaigns/ladder_check.toml --slopes campaigns/slopes.toml -o results/study

# The seed's DEM (about 120 min on 2 cores, measured 2026-12-14, -15 and -24: seed_fidelity 55 with its 4 packings,
# shape_ladder 48-52 (its trimer and tetrahedron rungs 37), ladder 13, the rest a few): clumps and the linear law at three
# slopes, the shape and contact-law rungs, then fidelity.md in results/study
# (its accuracy-cost figure, with the shape knob, replaces the study's).
fidelity: setup
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/seed_fidelity.toml
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/shape_ladder.toml
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/fidelity_reference.toml
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/ladder.toml
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/slopes.toml
	wallimpact study --fidelity --shapes campaigns/shape_ladder.toml --seed-fidelity campaigns/seed_fidelity.toml --reference campaigns/fidelity_reference.toml --slopes campaigns/slopes.toml --ladder campaigns/ladder.toml -o results/study

clean:
	rm -rf $(STAMPS) results
