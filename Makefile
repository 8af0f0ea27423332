# pushlog: two commands for a fresh machine (Debian, Python 3.11):
#   make demo   the main job: the pipeline end to end, artifacts in ./pushlog-demo/
#   make test   the whole test suite
# Both create .venv and install everything they need on first use.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml constraints.txt | cksum | cut -d' ' -f1)

.PHONY: demo test kernels package lint typecheck check samples objects maps bench system browser ros1 clean lock mutants

# Debian packages the Python dependencies need: venv support, and the shared libraries
# open3d-cpu (depth point clouds) loads at import
SYSTEM_LIBS := libusb-1.0.so.0:libusb-1.0-0 libGL.so.1:libgl1 libEGL.so.1:libegl1 \
               libX11.so.6:libx11-6 libudev.so.1:libudev1 libgomp.so.1:libgomp1
system:
	@$(PYTHON) -m venv --help >/dev/null 2>&1 || { \
	  echo "installing python3-venv (Debian)"; \
	  apt-get update -qq && apt-get install -y -qq python3-venv; }
	@missing=""; for pair in $(SYSTEM_LIBS); do \
	  ldconfig -p | grep -q "$${pair%%:*}" || missing="$$missing $${pair##*:}"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing$$missing (Debian)"; \
	  apt-get update -qq && apt-get install -y -qq $$missing >/dev/null; fi

# Debian's Chromium, for the test that loads `pushlog review --html` in a real browser
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing chromium (Debian)"; \
	  apt-get update -qq && apt-get install -y -qq chromium >/dev/null; }

# ROS 1's reference rosbag (Debian's python3-rosbag, roslz4 and the standard messages), for
# the tests that read pushlog's ROS 1 bags with it (tests/io/test_ros1_reference.py)
ROS1_DEBS := python3-rosbag python3-roslz4 python3-std-msgs python3-geometry-msgs \
             python3-tf2-msgs python3-nav-msgs python3-sensor-msgs python3-visualization-msgs \
             python3-genpy
ros1:
	@{ command -v rosbag >/dev/null 2>&1 && /usr/bin/python3 -c \
	  'import rosbag, roslz4, genpy.generator, geometry_msgs.msg, tf2_msgs.msg, nav_msgs.msg, \
	    visualization_msgs.msg' 2>/dev/null; } || { \
	  echo "installing ROS 1's rosbag and the standard messages (Debian)"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(ROS1_DEBS) >/dev/null; }

# the package and its extras at the versions of constraints.txt (what the README measured)
$(STAMP): pyproject.toml constraints.txt | system
	rm -f $(VENV)/.installed-*
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --disable-pip-version-check --upgrade pip
	$(BIN)/python -m pip install -q --disable-pip-version-check -c constraints.txt -e '.[dev,ray,depth,live]'
	touch $(STAMP)

# rewrite constraints.txt from a fresh resolve of pyproject.toml's requirements (the newest
# versions pip finds), in a throwaway virtualenv; then `make test` and re-measure
lock: | system
	@set -e; tmp=$$(mktemp -d); trap 'rm -rf "$$tmp"' EXIT; \
	$(PYTHON) -m venv "$$tmp/venv"; \
	"$$tmp/venv/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip; \
	"$$tmp/venv/bin/python" -m pip install -q --disable-pip-version-check -e '.[dev,ray,depth,live]'; \
	{ sed -n '1,3p' constraints.txt; \
	  "$$tmp/venv/bin/python" -m pip freeze --exclude-editable --disable-pip-version-check \
	    | grep -iv '^pushlog'; } > "$$tmp/constraints.txt"; \
	mv "$$tmp/constraints.txt" constraints.txt; echo "lock: wrote constraints.txt"

# the planner's kernels compiled ahead of time for the sources as they are (a no-op when
# they are; pushlog/planning/aot.py) and pushlog's bytecode written even where
# PYTHONDONTWRITEBYTECODE is set: a command then starts without numba or recompiling pushlog
kernels: $(STAMP)
	@$(BIN)/python -m pushlog.planning.aot
	@$(BIN)/python -m compileall -q pushlog

demo: kernels
	$(BIN)/pushlog info datasets/samples/chair_pushes.mcap
	$(BIN)/pushlog demo --out pushlog-demo --force

test: kernels browser ros1
	$(BIN)/python -m pytest -q
	@$(MAKE) --no-print-directory package

# the package as a user installs it: build the wheel, install it into a fresh virtualenv
# and run the quick demo from an empty directory, far from the checkout. The fresh
# virtualenv sees .venv's third-party packages through a .pth file instead of downloading
# them a second time (2 GB; a CI disk need not hold both); `pip check` then verifies that
# the wheel's declared requirements are met, and the import check that pushlog itself
# comes from the wheel, not from the checkout.
package: $(STAMP)
	@set -e; tmp=$$(mktemp -d); trap 'rm -rf "$$tmp"' EXIT; \
	echo "package: building the wheel and installing it into a fresh virtualenv"; \
	$(BIN)/python -m pip wheel -q --disable-pip-version-check --no-deps -w "$$tmp/dist" . \
	  >"$$tmp/wheel.log" 2>&1 || { cat "$$tmp/wheel.log"; exit 1; }; \
	$(PYTHON) -m venv "$$tmp/venv"; \
	purelib='import sysconfig; print(sysconfig.get_paths()["purelib"])'; \
	$(BIN)/python -c "$$purelib" >"$$("$$tmp/venv/bin/python" -c "$$purelib")/checkout-deps.pth"; \
	"$$tmp/venv/bin/python" -m pip install -q --disable-pip-version-check --no-deps --no-index \
	  "$$tmp"/dist/pushlog-*.whl >"$$tmp/pip.log" 2>&1 || { cat "$$tmp/pip.log"; exit 1; }; \
	"$$tmp/venv/bin/python" -m pip check --disable-pip-version-check >/dev/null; \
	mkdir "$$tmp/empty"; cd "$$tmp/empty"; \
	"$$tmp/venv/bin/python" -c 'import pushlog, sys; assert pushlog.__file__.startswith(sys.prefix), pushlog.__file__'; \
	"$$tmp/venv/bin/pushlog" -q demo --quick --out demo; \
	test -s demo/run.mcap && test -s demo/libs/chair/manifest.json; \
	echo "package: the installed wheel ran the quick demo from an empty directory"

# mutation testing of the method's modules (not part of `make test`: about an hour on 2
# cores); the report goes to mutants/report.md (docs/method.md, "Which test pins each
# mechanism")
mutants: $(STAMP)
	$(BIN)/python -m pip install -q --disable-pip-version-check mutmut==3.8.1
	$(BIN)/python tools/mutants.py

lint: $(STAMP)
	$(BIN)/ruff check pushlog tests benchmarks datasets tools
	$(BIN)/ruff format --check pushlog tests benchmarks datasets tools
	$(BIN)/lint-imports    # the layer and dependency contracts of pyproject.toml

typecheck: $(STAMP)
	$(BIN)/mypy --strict pushlog

check: lint typecheck test

samples: $(STAMP)
	$(BIN)/python datasets/make_samples.py

objects: $(STAMP)
	$(BIN)/python datasets/make_objects.py

maps: $(STAMP)
	$(BIN)/python datasets/make_maps.py

bench: kernels
	$(BIN)/python benchmarks/bench_io.py
	$(BIN)/python benchmarks/bench_record.py
	$(BIN)/python benchmarks/bench_library.py
	$(BIN)/python benchmarks/bench_plan.py

clean:
	rm -rf $(VENV) .mypy_cache .ruff_cache .pytest_cache
