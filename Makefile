# The one entry point for people and CI. Every target sets up what it needs.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
SEED   ?= 0
OUT    ?= out

.PHONY: setup demo test test-all bench lint models sample-logs clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

demo: setup
	$(VENV)/bin/robotlib demo --force --out $(OUT)/demo

# the suite runs on every core (a test file to a worker), then the realtime tests on their own
# (pyproject.toml's markers)
PARALLEL = -n auto --dist loadfile

test: setup
	$(PY) -m pytest -q -m "not slow and not realtime" $(PARALLEL)
	$(PY) -m pytest -q -m "realtime and not slow"

test-all: setup
	$(PY) -m pytest -q -m "not realtime" $(PARALLEL)
	$(PY) -m pytest -q -m "realtime"

bench: setup
	$(VENV)/bin/robotlib bench --json $(OUT)/bench.json

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy

models: setup
	$(VENV)/bin/robotlib train all --force --seed $(SEED)

# The sample perception logs of logs/: the three default figures, recorded by robotlib imitate
# from SEED without sensor noise (noise makes frames incompressible: 11.7 MB against 0.3 MB for
# the circle), each beside the metrics of the run that recorded it.
sample-logs: setup
	for f in hline vline circle; do \
	  $(VENV)/bin/robotlib imitate --figure $$f --noise 0 --seed $(SEED) --force --out $(OUT)/sample-$$f \
	  && cp $(OUT)/sample-$$f/perception.mcap logs/$$f.mcap \
	  && cp $(OUT)/sample-$$f/metrics.json logs/$$f.metrics.json || exit 1; \
	done

clean:
	rm -rf $(VENV) $(OUT) build *.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
