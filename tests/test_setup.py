"""Setting up on another machine: the Makefile's venv step and tools/sysdeps.sh say what is
missing in one line, and install with apt-get only as root on Debian/Ubuntu."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SYSDEPS = ROOT / "tools" / "sysdeps.sh"


def _bin(tmp_path: Path, uid: int, apt: bool) -> Path:
    """A PATH folder with only sh, id (reporting ``uid``) and, optionally, a recording apt-get."""
    b = tmp_path / "bin"
    b.mkdir()
    (b / "sh").symlink_to(shutil.which("sh"))
    (b / "id").write_text(f"#!{shutil.which('sh')}\necho {uid}\n")
    if apt:
        (b / "apt-get").write_text(f"#!{shutil.which('sh')}\necho \"$@\" >> {tmp_path}/apt.log\n")
    for f in b.iterdir():
        f.chmod(0o755)
    return b


def _sysdeps(tmp_path, *progs, uid=1000, apt=False):
    b = _bin(tmp_path, uid, apt)
    return subprocess.run([str(b / "sh"), str(SYSDEPS), *progs], capture_output=True, text=True,
                          env={"PATH": str(b)})


def test_sysdeps_without_root_names_the_package_for_each_system(tmp_path):
    out = _sysdeps(tmp_path, "chromium", "npm", apt=True)
    assert out.returncode == 1
    lines = out.stderr.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("missing chromium") and "sudo apt-get install chromium" in lines[0]
    assert "sudo dnf install chromium" in lines[0] and "brew install --cask chromium" in lines[0]
    assert lines[1].startswith("missing npm") and "sudo dnf install nodejs-npm" in lines[1]
    assert not (tmp_path / "apt.log").exists()             # never tried without root


def test_sysdeps_as_root_on_debian_installs_with_apt_get(tmp_path):
    out = _sysdeps(tmp_path, "chromium", "npm", uid=0, apt=True)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "apt.log").read_text().splitlines() == [
        "update -q", "install -y -q chromium npm"]


def test_sysdeps_as_root_without_apt_get_says_what_to_install(tmp_path):
    out = _sysdeps(tmp_path, "npm", uid=0, apt=False)
    assert out.returncode == 1 and out.stderr.startswith("missing npm")


def test_sysdeps_with_the_programs_present_does_nothing(tmp_path):
    out = _sysdeps(tmp_path, "npm", apt=True)
    assert out.returncode == 1                       # (sanity: npm is not in the fake PATH)
    b = tmp_path / "bin"
    (b / "npm").write_text("#!/bin/sh\n")
    (b / "npm").chmod(0o755)
    out = subprocess.run([str(b / "sh"), str(SYSDEPS), "npm"], capture_output=True, text=True,
                         env={"PATH": str(b)})
    assert out.returncode == 0 and out.stderr == ""


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_make_venv_without_python3_venv_stops_with_one_line(tmp_path):
    # a python3 whose `-m venv` fails as Debian's does without python3-venv
    stub = tmp_path / "python3"
    stub.write_text(f"#!{shutil.which('sh')}\n"
                    "if [ \"$1\" = -m ] && [ \"$2\" = venv ]; then\n"
                    "  echo 'The virtual environment was not created successfully because "
                    "ensurepip is not available.' >&2; mkdir -p \"$3\"; exit 1\n"
                    f"fi\nexec {sys.executable} \"$@\"\n")
    stub.chmod(0o755)
    venv = tmp_path / "v"
    out = subprocess.run(["make", "-s", "-C", str(ROOT), "venv", f"PYTHON3={stub}",
                          f"VENV={venv}"], capture_output=True, text=True,
                         env=os.environ | {"MAKEFLAGS": ""})
    assert out.returncode != 0
    # make's own closing line; "make[1]: ***" when the suite itself runs under make test
    lines = [ln for ln in out.stderr.splitlines() if not re.match(r"make(\[\d+\])?: \*\*\*", ln)]
    assert len(lines) == 1 and "install python3-venv" in lines[0], out.stderr
    assert "sudo apt-get install python3-venv" in lines[0]
    assert not venv.exists()                       # no half-made environment left
