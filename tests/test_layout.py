"""The package layout: SymPy only in the build-time packages, one writer of generated files."""
import pkgutil
import subprocess
import sys
from pathlib import Path

import heli_lib

BUILD_TIME = ("heli_lib.symbolic", "heli_lib.flatness", "heli_lib.exercises")


def _runtime_modules() -> list[str]:
    mods = []
    for info in pkgutil.walk_packages(heli_lib.__path__, "heli_lib."):
        if not info.name.startswith(BUILD_TIME) and not info.name.endswith("__main__"):
            mods.append(info.name)
    return mods


def test_runtime_modules_import_without_sympy():
    mods = _runtime_modules()
    assert {"heli_lib.control.controller", "heli_lib.sim.plant", "heli_lib.rig.loop",
            "heli_lib.cli", "heli_lib.generated.model_math"} <= set(mods)
    code = ("import importlib, sys\n"
            f"for m in {mods!r}: importlib.import_module(m)\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'sympy')[:3])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_only_the_codegen_driver_writes_generated_files():
    root = Path(heli_lib.__file__).parent
    writers = sorted(str(p.relative_to(root)) for p in root.rglob("*.py")
                     if "write_text(" in p.read_text() and "GENERATED_DIR" in p.read_text())
    assert writers == ["symbolic/codegen.py"]


def test_conventions_are_cited_from_the_repository_itself():
    """Docstrings cite the book's notation page, not a specification outside the repository."""
    root = Path(heli_lib.__file__).resolve().parents[1]
    files = [p for d in ("heli_lib", "tests", "chapters", "book", "bench") for p in
             (root / d).rglob("*") if p.suffix in (".py", ".md", ".toml") and "_build" not in p.parts]
    citing = sorted(str(p.relative_to(root)) for p in files if "MODEL" + ".md" in p.read_text())
    assert citing == []
    notation = (root / "book" / "notation.md").read_text()
    for label in ("(notation-motors)=", "(notation-actuators)=", "(notation-rig)=",
                  "(notation-runlog)="):
        assert label in notation
