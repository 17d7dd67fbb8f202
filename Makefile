# kolk: `make demo` runs the default scene, `make test` runs the test suite.
# Both create .venv on first use and install the project into it.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test venv clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,sweep,mpi]"
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/kolk run scenes/unberthing_2d.toml --out runs/demo --overwrite
	$(BIN)/kolk report runs/demo

test: $(STAMP)
	PYTHONFAULTHANDLER=1 $(BIN)/python -m pytest  # a crash, even at exit, prints every thread's stack

clean:
	rm -rf runs .pytest_cache
