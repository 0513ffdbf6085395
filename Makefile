# heli-book: `make book` builds the book, `make test` runs every test. Both set up .venv first.
# What each target writes is listed in README.md ("Quick start").
PYTHON3 ?= python3
VENV    := .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.installed

.PHONY: venv test test-fast book notebooks exercises lab generate c bench browser npm clean

# A failed `python3 -m venv` (Debian and Ubuntu ship venv's pip bootstrap separately, in
# python3-venv) leaves no half-made .venv behind and says what to install.
$(STAMP): requirements.txt pyproject.toml
	@$(PYTHON3) -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null || { \
	  echo "make: $(PYTHON3) is missing or older than 3.11; install Python 3.11 or newer, or run make PYTHON3=python3.11" >&2; exit 1; }
	@test -x $(PY) || $(PYTHON3) -m venv $(VENV) >/dev/null 2>&1 || { rm -rf $(VENV); \
	  echo "make: '$(PYTHON3) -m venv' failed: install python3-venv ('sudo apt-get install python3-venv' on Debian/Ubuntu; Fedora's and macOS's python3 include it)" >&2; exit 1; }
	$(PY) -m pip install -q --upgrade "pip==26.3" || true
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-deps -e .
	$(PY) -m heli_lib.fast
	touch $@

venv: $(STAMP)

# Headless Chromium for the browser test of the rendered book, and npm, which fetches the
# pinned MathJax package once so the HTML needs no CDN. apt-get installs them when run as
# root on Debian/Ubuntu; otherwise tools/sysdeps.sh says what to install and stops.
browser:
	@sh tools/sysdeps.sh chromium

npm:
	@sh tools/sysdeps.sh npm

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

# The controller law and the plant model as C (heli_lib/generated/heli3dof.h, .c) for
# real-time targets; C_OUT=dir writes them elsewhere.
C_OUT ?= heli_lib/generated
c: venv
	$(PY) -m heli_lib.symbolic.codegen --only c_codegen --out $(C_OUT)

bench: venv
	$(PY) bench/run_all.py

clean:
	rm -rf book/_build .pytest_cache
