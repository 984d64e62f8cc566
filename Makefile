# The two commands of the README: `make demo` (the main job) and `make test` (the suite).
# Each does its own set-up (scripts/setup.sh): libusb for open3d, a virtual environment,
# the package and its test tools.
VENV ?= .venv
OUT ?=

.PHONY: demo test setup lint clean

setup:
	@bash scripts/setup.sh $(VENV)

# --force: a second `make demo` replaces runs/cube-0, keeping the earlier run as
# runs/cube-0.prev (then .prev2, ...); graspsense says where it went
demo: setup
	$(VENV)/bin/graspsense explore --force $(if $(OUT),--out $(OUT),)

# the suite on two worker processes (pytest-xdist), a test file to a worker
test: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/python -m pytest -q -n 2 --dist loadfile

lint: setup
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) runs .pytest_cache .ruff_cache
