# heli-book: `make book` builds the book, `make test` runs every test. Both set up .venv first.
PYTHON3 ?= python3
VENV    := .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.installed

.PHONY: venv test test-fast book notebooks exercises lab generate bench browser npm clean

$(STAMP): requirements.txt pyproject.toml
	test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade "pip==26.3" || true
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-deps -e .
	touch $@

venv: $(STAMP)

# Headless Chromium for the browser test of the rendered book (Debian's package).
browser:
	@command -v chromium >/dev/null 2>&1 || { apt-get update -q && apt-get install -y -q chromium; }

# npm fetches the pinned MathJax package once, so the HTML needs no CDN.
npm:
	@command -v npm >/dev/null 2>&1 || { apt-get update -q && apt-get install -y -q npm; }

test: venv browser npm
	$(PY) -m pytest -n 2 -q

test-fast: venv
	$(PY) -m pytest -n 2 -q -m "not book and not browser"

book: venv npm
	$(PY) book/build.py

notebooks: venv
	$(PY) book/notebooks.py

exercises: venv
	$(PY) -m heli_lib.exercises.notebooks

# JupyterLab for students: chapters open as notebooks (jupytext), MyST rendered
# (jupyterlab-myst); the exercise set is added to exercises/ first (never overwritten).
lab: venv exercises
	$(PY) book/lab.py

generate: venv
	$(PY) -m heli_lib.symbolic.codegen

bench: venv
	$(PY) bench/run_all.py

clean:
	rm -rf book/_build .pytest_cache
