"""Self-checking exercises: reference solutions pass, typical mistakes fail with specific
feedback, placeholders say "not yet answered", and the exercise pages run."""
from __future__ import annotations

import contextlib
import io
import re

import numpy as np
import pytest
import sympy as sp

from heli_lib.exercises import NOT_ANSWERED, check, get, ids
from heli_lib.exercises import notebooks as nbs
from heli_lib.exercises.compare import to_matrix

CHAPTERS = ("01_rig", "02_rigid_motions", "03_kinematics", "04_dynamics", "05_simulation",
            "06_geometry", "07_non_flatness", "08_flat_modification", "09_trajectories",
            "10_controller", "11_lab_rig", "12_identify", "13_lqr_observer")
ALL = ids()
# the kind is declared with each exercise, so these lists need no reference to be built
SYMBOLIC = [e for e in ALL if get(e).kind == "symbolic"]
WITH_ENTRIES = [e for e in ALL if get(e).kind not in ("integer", "boolean")]
HEADER = ("---\njupytext:\n  text_representation:\n    extension: .md\n    format_name: myst\n"
          "kernelspec:\n  display_name: Python 3\n  language: python\n  name: python3\n---")
PAGES = {p.stem: p for p in nbs.exercise_pages()}


def _flat(text: str) -> str:
    """A message with its line wrapping undone (the checker wraps at 92 columns)."""
    return " ".join(text.split())


def _page_for(chapter):
    return PAGES.get(f"ex{chapter}")


# -- catalogue ---------------------------------------------------------------------------

@pytest.mark.parametrize("chapter", CHAPTERS)
def test_every_chapter_has_three_checked_exercises(chapter):
    assert len(ids(chapter)) >= 3, f"chapter {chapter} has {ids(chapter)}"
    page = _page_for(chapter)
    assert page is not None, f"no exercise page ex{chapter}.md"
    text = page.read_text()
    assert text.startswith(HEADER + "\n"), f"{page.name}: jupytext header differs"
    for i in ids(chapter):
        assert f'check("{i}", answer)' in text, f"{page.name} does not ask exercise {i}"
    labels = re.findall(r"```\{exercise\}[^\n]*\n:label: (\S+)", text)
    assert len(labels) == len(ids(chapter)) and len(set(labels)) == len(labels)
    assert len(nbs.solution_code(text)) == len(labels), "one solution dropdown per exercise"
    assert text.count(":class: dropdown") >= len(labels)


def test_unknown_exercise_names_the_id():
    with pytest.raises(KeyError, match="rig.nonsense"):
        check("rig.nonsense", 1)


# -- references, equivalent forms, placeholders ---------------------------------------------

@pytest.mark.parametrize("ex", ALL)
def test_reference_passes_its_checker(ex):
    fb = check(ex, get(ex).spec().expected)
    assert fb.ok, fb.message
    assert fb.status == "correct"


def _equivalent_form(value):
    """The same function written differently: + x (sin² x + cos² x - 1), entrywise."""
    M = to_matrix(value)
    free = sorted(M.free_symbols, key=lambda s: s.name)
    if free:
        x = free[0]
        zero = x * (sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1)
    else:
        zero = sp.sin(sp.pi / 6) - sp.Rational(1, 2)
    return M.applyfunc(lambda e: sp.expand(e + zero))


@pytest.mark.parametrize("ex", ALL)
def test_declared_kind_is_the_kind_of_the_reference(ex):
    assert get(ex).spec().kind == get(ex).kind


@pytest.mark.parametrize("ex", SYMBOLIC)
def test_equivalent_form_passes(ex):
    spec = get(ex).spec()
    fb = check(ex, _equivalent_form(spec.expected))
    assert fb.ok, fb.message


@pytest.mark.parametrize("placeholder", [None, ...])
@pytest.mark.parametrize("ex", ALL)
def test_placeholder_is_not_yet_answered(ex, placeholder):
    fb = check(ex, placeholder)
    assert not fb.ok and fb.status == "not answered"
    assert NOT_ANSWERED in fb.message


def test_partial_placeholder_names_the_open_entries():
    fb = check("rigid_motions.twist_elevation", [0, 0, 0, ..., -1, 0])
    assert NOT_ANSWERED in fb.message and "(3,)" in _flat(fb.message)


# -- wrong answers -------------------------------------------------------------------------

@pytest.mark.parametrize("ex", ALL)
def test_sign_error_fails_with_a_sign_hint(ex):
    spec = get(ex).spec()
    if spec.kind in ("integer", "boolean"):
        wrong = (not spec.expected) if spec.kind == "boolean" else -int(spec.expected) - 1
        fb = check(ex, wrong)
        assert not fb.ok and "not right" in fb.message
        return
    fb = check(ex, -to_matrix(spec.expected) if spec.kind == "symbolic"
               else -np.asarray(spec.expected, dtype=float))
    assert not fb.ok
    msg = _flat(fb.message)
    assert "sign" in msg.lower(), fb.message
    assert "should be" in msg or "expected" in msg


@pytest.mark.parametrize("ex", ALL)
def test_every_exercise_declares_two_typical_mistakes(ex):
    assert len(get(ex).spec().mistakes) >= 2, f"{ex}: declare at least two typical mistakes"


def _hints():
    """One (exercise, mistake) per hint: the checker's points must reach every named case."""
    return [pytest.param(ex, i, id=f"{ex}:{m.name}")
            for ex in ALL for i, m in enumerate(get(ex).spec().mistakes)]


@pytest.mark.parametrize(("ex", "index"), _hints())
def test_typical_mistake_fails_with_its_hint(ex, index):
    """Each hint's case is reached: the mistake it names is told apart from the reference."""
    spec = get(ex).spec()
    m = spec.mistakes[index]
    fb = check(ex, m.value)
    assert not fb.ok, f"{ex}: the mistake {m.name!r} passes (its case is never reached)"
    assert _flat(m.hint) in _flat(fb.message), f"{ex}: mistake {m.name!r} got\n{fb.message}"
    if spec.kind not in ("integer", "boolean"):
        assert re.search(r"(entry \(\d+, \d+\)|component \d+|the value)", _flat(fb.message),
                         re.I), fb.message


def test_scaled_annihilator_fails_with_the_scaling_hint():
    """The hint of geometry.annihilator names the scaling ζ¹ = 1: a rescaled ζ, by a number
    or by a function of q, still annihilates the thrusts but must not pass."""
    (hint,) = get("geometry.annihilator").hints
    zeta = to_matrix(get("geometry.annihilator").spec().expected)
    q2 = sp.Symbol("q2", real=True)
    for scaled in (2 * zeta, sp.cos(q2) * zeta):
        fb = check("geometry.annihilator", scaled)
        assert not fb.ok and _flat(hint) in _flat(fb.message), fb.message


def test_dac_checker_reaches_the_dac_limit():
    """The DAC exercise asks for more than the board's range, so a missing clip shows."""
    from heli_lib.exercises import lab_rig
    from heli_lib.rig import RigConfig

    m = RigConfig.example().motors
    assert max(abs(v) for v in lab_rig.MOTOR_VOLTS) / m.amplifier_gain > m.dac_limit
    unclipped = np.zeros(2)
    unclipped[[m.back_channel, m.front_channel]] = np.asarray(lab_rig.MOTOR_VOLTS) / m.amplifier_gain
    fb = check("lab_rig.dac_command", unclipped)
    assert not fb.ok and "dac_limit" in _flat(fb.message), fb.message


@pytest.mark.parametrize("ex", WITH_ENTRIES)
def test_one_wrong_entry_is_named_with_its_point(ex):
    spec = get(ex).spec()
    E = to_matrix(spec.expected)
    r, c = E.shape
    wrong = E.copy()
    wrong[r - 1, c - 1] = wrong[r - 1, c - 1] + sp.Rational(7, 3)
    fb = check(ex, wrong)
    assert not fb.ok
    if (r, c) == (1, 1):
        name = "the value"
    elif c == 1:
        name = f"component {r}"
    else:
        name = f"entry ({r}, {c})"
    msg = _flat(fb.message)
    assert name in msg.lower(), fb.message
    assert "differ" in msg
    if spec.kind == "symbolic" and E.free_symbols:
        assert re.search(r"(At .* = |With the default|With random)", msg), fb.message
        assert "constant" in msg   # the difference 7/3 depends on nothing


@pytest.mark.parametrize("ex", SYMBOLIC)
def test_feedback_never_prints_the_whole_solution(ex):
    spec = get(ex).spec()
    E = to_matrix(spec.expected)
    fb = check(ex, -E)
    for e in E:
        if sp.count_ops(e) > 4:
            assert _flat(str(e)) not in _flat(fb.message)


def test_transposed_jacobian_is_named():
    J = get("kinematics.jacobian_arm").spec().expected
    fb = check("kinematics.jacobian_arm", J.T)
    assert not fb.ok and "shape (6, 3)" in _flat(fb.message) and "transpose" in fb.message


def test_missing_zero_column_is_named():
    J = get("kinematics.jacobian_arm").spec().expected
    fb = check("kinematics.jacobian_arm", J[:, :2])
    assert not fb.ok and "(6, 2)" in _flat(fb.message) and "zero, not absent" in _flat(fb.message)


def test_missing_coriolis_term_is_diagnosed_from_the_difference():
    """A velocity-dependent difference gets the Coriolis hint even when undeclared."""
    spec = get("dynamics.eom_elevation").spec()
    dq1 = sp.Symbol("dq1", real=True)
    fb = check("dynamics.eom_elevation", spec.expected + sp.Symbol("a_x3") * dq1 ** 2)
    assert not fb.ok and "dq1" in fb.message and "Coriolis" in _flat(fb.message)


def test_a_term_hidden_by_default_zeros_is_found():
    """z_m4 = 0 by default: a missing z_m4 only shows at random parameter values."""
    E = get("rig.back_motor_position").spec().expected
    fb = check("rig.back_motor_position", E - sp.Matrix([0, 0, sp.Symbol("z_m4")]))
    msg = _flat(fb.message)
    assert not fb.ok and "agrees at the default parameters" in msg and "random parameter" in msg


def test_a_number_for_a_formula_is_named():
    fb = check("rig.hover_thrust", 0.9676)
    assert not fb.ok and "your answer is a number" in _flat(fb.message)


def test_a_missing_parameter_is_named():
    E = get("dynamics.mass_entry_elevation").spec().expected
    fb = check("dynamics.mass_entry_elevation", E - sp.Symbol("I2yy", real=True))
    assert not fb.ok and "depends on I2yy; your answer does not" in _flat(fb.message)


def test_unknown_symbols_are_named():
    fb = check("rig.body_height", sp.Symbol("height") + sp.Symbol("q2"))
    assert not fb.ok and "height" in fb.message and "does not know" in _flat(fb.message)


def test_an_equation_instead_of_an_expression_is_named():
    u1 = sp.Symbol("u1")
    fb = check("rig.hover_thrust", sp.Eq(u1, 1))
    assert not fb.ok and "equation" in fb.message


def test_an_unreadable_answer_gives_feedback_not_a_traceback():
    fb = check("rigid_motions.twist_elevation", [0, 0, "half of a_h", 0, -1, 0])
    assert not fb.ok and "could not" in fb.message


def test_equal_functions_pass_even_where_simplification_gives_up():
    """atan(tan q2) = q2 on the sampled range; SymPy cannot prove it, the points decide."""
    from heli_lib.exercises.compare import Spec, compare

    q2 = sp.Symbol("q2", real=True)
    fb = compare("demo", sp.atan(sp.tan(q2)), Spec(expected=q2, symbols=[q2]))
    assert fb.ok and "random-point test decides" in _flat(fb.message)
    assert not compare("demo", sp.atan(sp.tan(q2)) + 1e-3 * q2 ** 3,
                       Spec(expected=q2, symbols=[q2])).ok


def test_symbols_without_assumptions_match_by_name():
    a_h, a_z3, a_x3, a_y4, z_m4 = sp.symbols("a_h a_z3 a_x3 a_y4 z_m4")  # no real=True
    fb = check("rig.back_motor_position", [-a_x3, -a_y4, a_h - a_z3 + z_m4])
    assert fb.ok, fb.message


# -- the pages: solutions pass, placeholders run -------------------------------------------

def _setup_namespace(nb) -> dict:
    ns: dict = {}
    for cell in nb.cells:
        if cell.cell_type == "code" and "check(" not in cell.source:
            with contextlib.redirect_stdout(io.StringIO()):
                exec(compile(cell.source, "<setup>", "exec"), ns)
    return ns


@pytest.mark.parametrize("chapter", CHAPTERS)
def test_page_solutions_pass(chapter):
    page = _page_for(chapter)
    if page is None:
        pytest.fail(f"no exercise page for {chapter}")
    nb = nbs.read_page(page)
    ns = _setup_namespace(nb)
    asked = [i for c in nb.cells if c.cell_type == "code" for i in nbs.checked_ids(c.source)]
    solved = []
    for cell in nb.cells:
        if cell.cell_type != "markdown":
            continue
        for label, code in nbs.solution_code(cell.source):
            loc = dict(ns)
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                exec(compile(code, label, "exec"), loc)
            (ex,) = set(nbs.checked_ids(code))
            fb = check(ex, loc["answer"])
            assert fb.ok, f"{page.name} {label}: {fb.message}"
            assert "correct" in out.getvalue()
            if get(ex).spec().kind == "symbolic":   # the student's own form, proven equal
                assert "symbolically" in fb.message, fb.message
            solved.append(ex)
    assert sorted(solved) == sorted(asked) == sorted(ids(chapter))


def test_make_exercises_writes_student_notebooks(tmp_path):
    import nbformat

    assert nbs.main(["--out", str(tmp_path)]) == 0
    written = sorted(tmp_path.glob("*.ipynb"))
    assert [p.stem for p in written] == sorted(PAGES)
    for p in written:
        nb = nbformat.read(str(p), as_version=4)
        text = "\n".join(c.source for c in nb.cells)
        assert "{solution}" not in text and "answer = ..." in text
        assert "{exercise}" not in text and "#### Exercise: " in text
        assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")


def test_student_copies_promise_no_solutions_they_lack(tmp_path):
    """The student copies have no solution blocks, so they must not point to dropdowns."""
    import nbformat

    nbs.write_notebooks(tmp_path)
    for p in sorted(tmp_path.glob("*.ipynb")):
        text = "\n".join(c.source for c in nbformat.read(str(p), as_version=4).cells
                         if c.cell_type == "markdown")
        assert not re.search(r"drop-?down", text, re.I), f"{p.name} promises dropdown solutions"


def test_exercise_folder_is_outside_the_build_and_git_ignored(tmp_path):
    """exercises/ survives `make clean` (which removes book/_build) and is no project file."""
    import subprocess

    assert nbs.OUTPUT == nbs.ROOT / "exercises"
    assert not nbs.OUTPUT.is_relative_to(nbs.ROOT / "book" / "_build")
    clean = re.search(r"^clean:.*\n((?:\t.*\n)+)", (nbs.ROOT / "Makefile").read_text(), re.M)
    assert clean and "exercises" not in clean.group(1), "make clean must not delete exercises/"
    # the repository's own .gitignore, asked of git in a fresh repository, so that the check
    # runs the same in a checkout and in an unpacked source tree
    repo = tmp_path / "repo"
    repo.mkdir()
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    (repo / ".gitignore").write_text((nbs.ROOT / ".gitignore").read_text())
    # the whole folder, not only its .ipynb files: a student's notes and data stay theirs too
    for path in ("exercises/ex01_rig.ipynb", "exercises/notes.md"):
        res = subprocess.run(["git", "check-ignore", "-q", "--no-index", path], cwd=repo)
        assert res.returncode == 0, f"{path} should be git-ignored (students' work)"


def _run_make_exercises(out, *args):
    """The command of `make exercises`, in a fresh interpreter, with another --out."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=str(nbs.ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "heli_lib.exercises.notebooks", "--out", str(out),
                           *args], cwd=nbs.ROOT, env=env, capture_output=True, text=True,
                          timeout=300)


def test_an_edited_and_executed_exercise_survives_make_exercises(tmp_path):
    """A student answers ex. 1.1, runs the notebook, saves; `make exercises` keeps it all."""
    import nbformat
    from nbclient import NotebookClient

    first = _run_make_exercises(tmp_path)
    assert first.returncode == 0, first.stderr
    assert first.stdout.count("wrote ") == len(PAGES)
    path = tmp_path / "ex01_rig.ipynb"
    nb = nbformat.read(str(path), as_version=4)
    (label, solution), *_ = nbs.solution_code(PAGES["ex01_rig"].read_text())
    (ex,) = nbs.checked_ids(solution)
    cell = next(c for c in nb.cells if c.cell_type == "code" and f'check("{ex}"' in c.source)
    cell.source = "# my answer\n" + solution
    NotebookClient(nb, timeout=120, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    out = "".join(o.get("text", "") for o in cell.outputs)
    assert "correct" in out and NOT_ANSWERED not in out, out
    nbformat.write(nb, str(path))
    edited = path.read_text()

    again = _run_make_exercises(tmp_path)
    assert again.returncode == 0, again.stderr
    assert "wrote " not in again.stdout and f"kept {len(PAGES)} existing" in again.stdout
    assert path.read_text() == edited, "make exercises overwrote the student's notebook"

    (tmp_path / "ex02_rigid_motions.ipynb").unlink()          # a lost one comes back
    third = _run_make_exercises(tmp_path)
    assert third.stdout.count("wrote ") == 1 and "ex02_rigid_motions" in third.stdout
    assert path.read_text() == edited

    reset = _run_make_exercises(tmp_path, "--reset", "ex01_rig")
    assert reset.returncode == 0, reset.stderr
    fresh = nbformat.read(str(path), as_version=4)
    assert "# my answer" not in "\n".join(c.source for c in fresh.cells)
    assert (tmp_path / "ex01_rig.ipynb.bak").read_text() == edited, "reset lost the old file"


def test_reset_of_an_unknown_notebook_is_an_error(tmp_path):
    res = _run_make_exercises(tmp_path, "--reset", "ex99_nothing")
    assert res.returncode == 1 and "ex99_nothing" in res.stderr and "ex01_rig" in res.stderr
    assert not list(tmp_path.glob("*.ipynb")), "nothing is written when the request is wrong"


def test_solutions_never_go_into_the_students_folder():
    assert nbs.main(["--solutions"]) == 2


def test_make_notebooks_writes_no_second_exercise_set(tmp_path):
    """`make notebooks` copies the chapters only; the exercise set is `make exercises`'s."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("book_notebooks",
                                                  nbs.ROOT / "book" / "notebooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    written = mod.write_notebooks(tmp_path)
    chapters = [s for s in mod.toc_sources() if s.parent == nbs.ROOT / "chapters"]
    assert len(written) == len(chapters) >= len(CHAPTERS)
    for p in written:
        assert "exercises" not in p.relative_to(tmp_path).parts, p
        assert "heli_lib.exercises import check" not in p.read_text(), p


@pytest.mark.parametrize("chapter", CHAPTERS)
def test_placeholder_notebook_executes_and_says_not_yet_answered(chapter):
    from nbclient import NotebookClient

    page = _page_for(chapter)
    if page is None:
        pytest.fail(f"no exercise page for {chapter}")
    nb = nbs.student_notebook(page)
    NotebookClient(nb, timeout=120, kernel_name="python3",
                   resources={"metadata": {"path": str(page.parent)}}).execute()
    answers = [c for c in nb.cells if c.cell_type == "code" and "check(" in c.source]
    assert len(answers) == len(ids(chapter))
    for c in answers:
        text = "".join(o.get("text", "") for o in c.outputs)
        assert NOT_ANSWERED in text, text
