"""Tie the book to its API reference (``book/api/``, Sphinx autodoc with numpydoc).

Two small jobs:

1. **Module docstrings.** numpydoc renders the sections (``Examples``, ``Notes``, ...) of
   functions and classes, but leaves a module's docstring as plain reStructuredText, where
   ``Examples`` underlined by dashes becomes a section heading: several modules on one API
   page then define the same ``#examples`` target (a duplicate-target warning, an error with
   ``-W``). Such headings of a module docstring become rubrics, as numpydoc makes them for
   everything else.
2. **Links from the text.** A name of a ``heli_lib`` object written as inline code in a
   chapter or in the paper-to-code map (``se3.adjoint``, ``HelicopterModel.mass_matrix``,
   ``heli_lib.control.flat``) becomes a link to its entry in the API reference. A name is
   looked up as written, under ``heli_lib.``, in the module of the previous name of the
   same paragraph or table cell (``symbolic.model.kinetic_energy``, ``potential_energy``),
   and finally as the unique class or function of that name. Code that names nothing
   documented stays plain code.
3. **What a chapter uses.** Every page under ``chapters/`` ends with a line that names the
   ``heli_lib`` modules, functions and classes its code cells import, each linked to the
   API reference.
"""
from __future__ import annotations

import re
from typing import Any

from docutils import nodes

PACKAGE = "heli_lib"
_NAME = re.compile(r"^[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*(\(\))?$")
_SECTIONS = ("Parameters", "Returns", "Yields", "Raises", "Warns", "See Also", "Notes",
             "References", "Examples", "Attributes", "Methods", "Steps", "Conventions")


def rubric_sections(app: Any, what: str, name: str, obj: Any, options: Any, lines: list) -> None:
    """In a module docstring, turn numpy-style section headings into rubrics (in place)."""
    if what != "module":
        return
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        title = line.strip()
        rule = nxt.strip()
        if (title and rule and len(set(rule)) == 1 and rule[0] in "-=~" and len(rule) >= len(title) >= 3
                and not line.startswith(" ") and (title in _SECTIONS or title[0].isupper())):
            out += [f".. rubric:: {title}", ""]
            i += 2
            continue
        out.append(line)
        i += 1
    lines[:] = out


def _objects(env) -> dict[str, tuple[str, str, str]]:
    """Full name -> (docname, anchor, type) of every documented Python object and module."""
    py = env.get_domain("py")
    found = {}
    for name, _disp, objtype, docname, anchor, _prio in py.get_objects():
        if name.startswith(PACKAGE):
            found[name] = (docname, anchor, objtype)
    return found


def _suffix_index(objects: dict) -> dict[str, list[str]]:
    index: dict[str, list[str]] = {}
    for full, (_d, _a, objtype) in objects.items():
        if objtype in ("class", "function", "exception", "module"):
            index.setdefault(full.rsplit(".", 1)[-1], []).append(full)
    return index


def resolve(text: str, objects: dict, suffixes: dict, module_hint: str | None) -> str | None:
    """The full name a code literal refers to, or None.

    >>> objs = {"heli_lib.se3.adjoint": ("api/heli_lib", "x", "function"),
    ...         "heli_lib.symbolic.model.kinetic_energy": ("api/symbolic", "y", "function"),
    ...         "heli_lib.symbolic.model.potential_energy": ("api/symbolic", "z", "function")}
    >>> sfx = _suffix_index(objs)
    >>> resolve("se3.adjoint", objs, sfx, None)
    'heli_lib.se3.adjoint'
    >>> resolve("potential_energy", objs, sfx, "heli_lib.symbolic.model")
    'heli_lib.symbolic.model.potential_energy'
    >>> resolve("adjoint()", objs, sfx, None), resolve("q2", objs, sfx, None)
    ('heli_lib.se3.adjoint', None)
    """
    if not _NAME.match(text):
        return None
    name = text.removesuffix("()")
    candidates = [name, f"{PACKAGE}.{name}"]
    if module_hint:
        candidates.append(f"{module_hint}.{name}")
    for c in candidates:
        if c in objects:
            return c
    for c in candidates[1:]:
        # a name re-exported by a package (``flatness.annihilator``): where it is documented
        full = _defined_at(c)
        if full in objects:
            return full
    head, _, rest = name.partition(".")
    # ``HelicopterModel.mass_matrix``: a class named by its own name, then its member
    for full in suffixes.get(head, []) if len(suffixes.get(head, [])) == 1 else []:
        c = f"{full}.{rest}" if rest else full
        if c in objects:
            return c
    return None


def _defined_at(dotted: str) -> str | None:
    """``module.qualname`` of the object ``dotted`` names, found by importing it, or None."""
    import importlib

    parts = dotted.split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        mod, qual = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
        return f"{mod}.{qual}" if isinstance(mod, str) and isinstance(qual, str) else None
    return None


def link_literals(app: Any, doctree: nodes.document, docname: str) -> None:
    """Make inline code that names a documented heli_lib object a link to it."""
    if app.builder.format != "html" or docname.startswith("book/api/"):
        return
    objects = _objects(app.env)
    if not objects:
        return
    suffixes = _suffix_index(objects)
    hints: dict[int, str] = {}
    for lit in list(doctree.findall(nodes.literal)):
        if isinstance(lit.parent, (nodes.reference, nodes.literal_block)) or \
                "xref" in lit.get("classes", []):
            continue
        block = lit.parent
        while block is not None and not isinstance(block, (nodes.paragraph, nodes.entry,
                                                           nodes.list_item, nodes.title)):
            block = block.parent
        key = id(block)
        full = resolve(lit.astext(), objects, suffixes, hints.get(key))
        if full is None:
            continue
        target_doc, anchor, objtype = objects[full]
        hints[key] = full if objtype == "module" else full.rsplit(".", 1)[0]
        uri = app.builder.get_relative_uri(docname, target_doc) + "#" + anchor
        ref = nodes.reference("", "", internal=True, refuri=uri, reftitle=full,
                              classes=["api-link"])
        lit.replace_self(ref)
        ref.append(lit)
    if docname.startswith("chapters/"):
        add_used_api(app, doctree, docname, objects)


_IMPORT = re.compile(r"^\s*from\s+(heli_lib(?:\.\w+)*)\s+import\s+(\([^)]*\)|[^\n#]+)"
                     r"|^\s*import\s+(heli_lib(?:\.\w+)*)", re.M)
_CELL = re.compile(r"^```\{code-cell\}[^\n]*\n(.*?)^```", re.S | re.M)


def imported_names(source: str) -> list[str]:
    r"""Full names of what the code cells of a MyST notebook import from heli_lib, in order.

    >>> src = ("```{code-cell} ipython3\nfrom heli_lib import se3, Parameters as P\n"
    ...        "from heli_lib.control.flat import (\n    FlatParametrization,\n)\nimport numpy\n```\n")
    >>> imported_names(src)
    ['heli_lib.se3', 'heli_lib.Parameters', 'heli_lib.control.flat.FlatParametrization']
    """
    names: list[str] = []
    for cell in _CELL.findall(source):
        for m in _IMPORT.finditer(cell):
            if m.group(3):
                names.append(m.group(3))
                continue
            for part in m.group(2).strip("()").replace("\n", " ").split(","):
                item = part.split(" as ")[0].strip()
                if item and item != "*":
                    names.append(f"{m.group(1)}.{item}")
    return list(dict.fromkeys(names))


def add_used_api(app: Any, doctree: nodes.document, docname: str, objects: dict) -> None:
    """Append "heli_lib on this page: ..." with links to a chapter's imported names."""
    try:
        source = open(app.env.doc2path(docname), encoding="utf-8").read()
    except OSError:
        return
    found = []
    for name in imported_names(source):
        full = name if name in objects else _defined_at(name)
        if full in objects:
            found.append((name, full))
    sections = list(doctree.findall(nodes.section))
    if not found or not sections:
        return
    para = nodes.paragraph(classes=["api-used"])
    para += nodes.strong(text=f"{PACKAGE} on this page: ")
    for i, (name, full) in enumerate(found):
        if i:
            para += nodes.Text(", ")
        target_doc, anchor, _ = objects[full]
        ref = nodes.reference("", "", internal=True, classes=["api-link"], reftitle=full,
                              refuri=app.builder.get_relative_uri(docname, target_doc) + "#" + anchor)
        ref += nodes.literal(text=name.removeprefix(PACKAGE + "."))
        para += ref
    para += nodes.Text(" (see the API reference).")
    sections[0] += nodes.transition()
    sections[0] += para


def setup(app: Any) -> dict:
    app.connect("autodoc-process-docstring", rubric_sections, priority=400)
    app.connect("doctree-resolved", link_literals)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
