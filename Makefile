# pushlog: two commands for a fresh machine (Debian, Python 3.11):
#   make demo   the main job (until the end-to-end demo exists: `pushlog info` on a sample log)
#   make test   the whole test suite
# Both create .venv and install everything they need on first use.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

.PHONY: demo test lint typecheck check samples objects bench system clean

# Debian packages the Python dependencies need. Nothing yet beyond venv support; open3d-cpu
# will need libusb-1.0-0 (real-robot point clouds).
system:
	@$(PYTHON) -m venv --help >/dev/null 2>&1 || { \
	  echo "installing python3-venv (Debian)"; \
	  apt-get update -qq && apt-get install -y -qq python3-venv; }

$(STAMP): pyproject.toml | system
	rm -f $(VENV)/.installed-*
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --disable-pip-version-check --upgrade pip
	$(BIN)/python -m pip install -q --disable-pip-version-check -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/pushlog info datasets/samples/chair_pushes.mcap

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check pushlog tests benchmarks datasets
	$(BIN)/ruff format --check pushlog tests benchmarks datasets

typecheck: $(STAMP)
	$(BIN)/mypy --strict pushlog

check: lint typecheck test

samples: $(STAMP)
	$(BIN)/python datasets/make_samples.py

objects: $(STAMP)
	$(BIN)/python datasets/make_objects.py

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_io.py
	$(BIN)/python benchmarks/bench_record.py

clean:
	rm -rf $(VENV) .mypy_cache .ruff_cache .pytest_cache
