# Set-up and entry points.  Every target installs what it needs first and is
# idempotent: a second run installs nothing.
PYTHON ?= python3
STAMPS := .stamps
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
DEBIAN_PACKAGES := liggghts openmpi-bin
MPIRUN_FLAGS := $(shell [ "$$(id -u)" = 0 ] && echo --allow-run-as-root)

.PHONY: setup demo model test bench clean

$(STAMPS)/debian:
	@mkdir -p $(STAMPS)
	@if ! dpkg -s $(DEBIAN_PACKAGES) >/dev/null 2>&1; then \
	    $(SUDO) apt-get update -qq && \
	    $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $(DEBIAN_PACKAGES); \
	fi
	@touch $@

$(STAMPS)/python: pyproject.toml
	@mkdir -p $(STAMPS)
	$(PYTHON) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@touch $@

setup: $(STAMPS)/debian $(STAMPS)/python

demo: setup
	mpirun $(MPIRUN_FLAGS) -np 2 wallimpact run campaigns/smoke.toml -o results/smoke

model: setup
	wallimpact model campaigns/model_slopes.toml -o results/model_slopes

test: setup
	$(PYTHON) -m pytest

bench: setup
	$(PYTHON) benchmarks/bench_bore.py
	$(PYTHON) benchmarks/bench_convert.py

clean:
	rm -rf $(STAMPS) results
