"""Write the API reference pages ``book/api/<subpackage>.md`` from heli_lib's modules.

One page per subpackage of heli_lib (``control``, ``sim``, ``rig``, ...), and one for the
package itself with its top-level modules. Each page holds the package's docstring and,
per module, a section with Sphinx's ``automodule`` (members from the docstrings, rendered
by numpydoc). The book builds them with ``-W``, so a broken docstring fails the build.
Modules whose names start with ``_`` are private and left out.

Run it after adding or removing a module (``tests/test_api_reference.py`` checks that the
pages list every public module)::

    python book/api_pages.py
"""
from __future__ import annotations

import importlib.util
import pkgutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
API = ROOT / "book" / "api"


def public_modules(package: str = "heli_lib") -> list[str]:
    """Every public module of ``package`` (itself included), sorted by name."""
    pkg = importlib.import_module(package)
    names = [package] + [m.name for m in pkgutil.walk_packages(pkg.__path__, package + ".")]
    return sorted(n for n in names if not any(p.startswith("_") for p in n.split(".")[1:]))


def is_package(module: str) -> bool:
    spec = importlib.util.find_spec(module)
    return spec is not None and spec.submodule_search_locations is not None


def pages(package: str = "heli_lib") -> dict[str, list[str]]:
    """Page name -> modules on it: the package's own page, then one per subpackage."""
    mods = public_modules(package)
    depth = package.count(".") + 1
    subs = [m for m in mods if m.count(".") == depth and is_package(m)]
    out = {package.split(".")[-1]: [package] + [m for m in mods if m.count(".") == depth
                                                and m not in subs]}
    for s in subs:
        out[s.split(".")[-1]] = [s] + [m for m in mods if m.startswith(s + ".")]
    return out


def page_text(name: str, modules: list[str]) -> str:
    """The MyST source of one API page: the package docstring, then a section per module."""
    package, *rest = modules
    lines = [f"(api-{name.replace('_', '-')})=", f"# `{package}`", "",
             "```{eval-rst}", f".. automodule:: {package}", "```", ""]
    for m in rest:
        lines += [f"## `{m}`", "", "```{eval-rst}", f".. automodule:: {m}"]
        if not is_package(m):
            lines += ["   :members:"]
        lines += ["```", ""]
    return "\n".join(lines).rstrip() + "\n"


def write_pages(out: Path = API) -> list[Path]:
    """(Re)write every API page into ``out``; return the paths."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, modules in pages().items():
        path = out / f"{name}.md"
        path.write_text(page_text(name, modules), encoding="utf-8")
        written.append(path)
    return written


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    for p in write_pages():
        print(f"wrote {p.relative_to(ROOT)}")
