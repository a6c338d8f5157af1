# Shortcuts; every target names real paths of this project.
PY ?= python3

.PHONY: install lab test lint format exercises html release bench clean

install:
	$(PY) -m pip install -e ".[test]"

lab:
	$(PY) -m pip install -e ".[lab]" && $(PY) -m course.lab

test:
	$(PY) -m pytest

lint:
	$(PY) -m ruff check .

format:
	$(PY) -m ruff format course tests benchmarks

exercises:
	$(PY) -m course.authoring

html:
	$(PY) tools/build_html.py --out _build/html

# The student release (no solutions, no hidden tests) into a new folder; RELEASE=DIR to choose it.
RELEASE ?= _build/release
release:
	$(PY) -m course.authoring release $(RELEASE)

bench:
	for f in benchmarks/bench_*.py; do echo "== $$f"; $(PY) $$f || exit 1; done

clean:
	rm -rf _build .pytest_cache
