"""``pip install .`` outside the checkout gives a working ``heli`` and ``heli_lib``.

A copy of the source tree (as a fresh clone has it) is built into a wheel, installed with
``--no-deps`` into a new virtual environment in a temporary folder, and run from a folder
that is not the checkout, without PYTHONPATH. The dependencies come from the test's own
environment through a path entry, so nothing is downloaded; the package's own files
(generated code, parameter and rig files, exercise pages) must all come from the wheel.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKIP = shutil.ignore_patterns(".venv", ".git", "build", "book", "bench", "runs", "*.egg-info",
                              "__pycache__", ".pytest_cache", "*.csv", "*.png", "*.ipynb")


def _run(cmd, cwd, env):
    out = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, f"{cmd}: {out.stdout}\n{out.stderr}"
    return out.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=SKIP)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    _run([sys.executable, "-m", "pip", "wheel", src, "--no-deps", "--no-build-isolation",
          "-q", "-w", tmp / "wheel"], tmp, env)
    wheel, = (tmp / "wheel").glob("heli_lib-*.whl")
    venv = tmp / "env"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], tmp, env)
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", py, "install", "--no-deps", "--no-index",
          "-q", wheel], tmp, env)
    site = Path(_run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     tmp, env).strip())
    # the dependencies (numpy, scipy, ...) from this environment, after the env's own packages
    (site / "_deps_from_test_env.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    work = tmp / "work"
    work.mkdir()
    shutil.rmtree(src)          # nothing of the source tree may be needed any more
    return venv, work, env


def test_heli_lib_imports_from_the_install_with_its_data(installed):
    venv, work, env = installed
    code = ("import heli_lib, heli_lib.generated.controller_math as g\n"
            "from heli_lib.rig import RigConfig\n"
            "p = heli_lib.Parameters.default()\n"
            "m = heli_lib.HelicopterModel(p)\n"
            "print(heli_lib.__file__)\n"
            "print(g.__file__)\n"
            "print(RigConfig.example().source)\n"
            "print(round(float(m.mass_matrix([0, 0.2, 0.1])[0, 0]), 6))\n")
    lines = _run([venv / "bin" / "python", "-c", code], work, env).splitlines()
    assert all(str(venv) in ln for ln in lines[:2]), lines
    assert float(lines[3]) > 0


def test_heli_command_runs_a_simulation(installed):
    venv, work, env = installed
    assert "heli_lib 0.1.0" in _run([venv / "bin" / "heli", "--version"], work, env)
    out = _run([venv / "bin" / "heli", "sim", "--scenario", "elevation", "--duration", "0.2",
                "--quiet", "--out", "runs/e.csv"], work, env)
    assert "wrote runs/e.csv" in out
    assert sorted(p.name for p in (work / "runs").iterdir()) == ["e.csv", "e.json", "e.png"]


def test_exercise_notebooks_are_written_from_the_shipped_pages(installed):
    venv, work, env = installed
    out = _run([venv / "bin" / "python", "-m", "heli_lib.exercises.notebooks"], work, env)
    pages = sorted(p.stem for p in (ROOT / "chapters" / "exercises").glob("ex*.md"))
    written = sorted(p.stem for p in (work / "exercises").glob("*.ipynb"))
    assert written == pages and len(pages) >= 11, out
    text = (work / "exercises" / "ex01_rig.ipynb").read_text()
    assert "check(" in text and "{solution}" not in text
