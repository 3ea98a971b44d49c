# Everything runs inside the project's own virtual environment (.venv):
# another PyPI project is also called `diagrams`. --no-compile: the packages' bytecode is
# compiled on first import, only for the modules used (halves the set-up time).
PYTHON ?= python3
# the bytecode compiled on first import is kept (a shell may say not to write it: then
# every process of a run would compile the packages' sources again, seconds each)
unexport PYTHONDONTWRITEBYTECODE
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: all test report bench clean

all: test

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --no-compile --disable-pip-version-check -e ".[test]"
	# keep the bytecode of what the commands import (a shell may forbid writing it)
	$(PY) -c "import indindo.analysis.commands.campaign, indindo.diagrams.fast.batch; from numba.core.registry import cpu_target; cpu_target.target_context.refresh()"
	touch $(STAMP)

# the test modules run in parallel, one module per worker process (pytest-xdist, loadfile:
# a module's fixtures are built once), after the shared kernels are compiled once; the
# 25 slowest tests are listed at the end
test: $(STAMP)
	$(PY) tests/warm_numba_cache.py
	MPLBACKEND=Agg $(PY) -m pytest -n auto --dist loadfile --durations=25

report: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/indindo report --out reports

bench: $(STAMP)
	$(VENV)/bin/indindo bench

clean:
	rm -rf $(VENV) .pytest_cache
	find blocks diagrams analysis \( -name "*.nbi" -o -name "*.nbc" \) -delete
