"""Build step that pyproject.toml cannot state: ship the exercise pages inside the package.

The pages live in ``chapters/exercises`` (the book's source); an installed ``heli_lib``
writes the student notebooks from its copy in ``heli_lib/exercises/pages``.
"""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent


class build_py_with_pages(build_py):
    def run(self):
        super().run()
        src = HERE / "chapters" / "exercises"
        dst = Path(self.build_lib) / "heli_lib" / "exercises" / "pages"
        pages = sorted(src.glob("ex*.md"))
        if not pages:
            raise SystemExit(f"setup.py: no exercise pages ex*.md in {src}")
        dst.mkdir(parents=True, exist_ok=True)
        for page in pages:
            shutil.copy2(page, dst / page.name)


setup(cmdclass={"build_py": build_py_with_pages})
