"""A corpus of bad inputs: each gets one line naming the file, value or option, a nonzero exit
code, and nothing that was there before is lost or left mismatched."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from heli_lib.cli import main
from heli_lib.runlog import read_run

SIM = ["sim", "--scenario", "elevation", "--quiet"]
RUN = ["run", "--rig", "sim", "--scenario", "elevation", "--duration", "0.2",
       "--speedup", "inf", "--quiet"]


def _snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (hidden ones too) with its content."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture(scope="module")
def good_sim(tmp_path_factory):
    """A finished simulation: CSV, sidecar and figure of one run."""
    d = tmp_path_factory.mktemp("good")
    assert main(SIM + ["--duration", "0.3", "--out", str(d / "run.csv")]) == 0
    return d


@pytest.fixture(scope="module")
def rig_log(tmp_path_factory):
    d = tmp_path_factory.mktemp("rig")
    assert main(RUN + ["--out", str(d / "run.csv")]) == 0
    return d / "run.csv"


# -- unwritable outputs -------------------------------------------------------------------
def _unwritable(tmp_path: Path) -> dict[str, tuple[str, str]]:
    afile = tmp_path / "afile"
    afile.write_text("not a folder\n")
    return {"proc": ("/proc/heli/x", "cannot write in /proc/heli"),
            "parent-is-file": (str(afile / "x"), f"{afile} is a file, not a folder")}


@pytest.mark.parametrize("case", ["proc", "parent-is-file"])
@pytest.mark.parametrize("cmd", ["sim", "run", "plot", "replay"])
def test_unwritable_out_is_one_line_and_exit_2(cmd, case, tmp_path, capsys, good_sim, rig_log):
    path, msg = _unwritable(tmp_path)[case]
    before = _snapshot(good_sim)
    if cmd == "sim":
        argv = SIM + ["--duration", "0.1", "--out", path + ".csv"]
    elif cmd == "run":
        argv = RUN + ["--out", path + ".csv"]
    else:
        argv = [cmd, str(rig_log), "--out", path + ".png"]
    capsys.readouterr()
    assert main(argv) == 2
    line = _one_line(capsys.readouterr().err)
    assert "--out" in line and msg in line
    assert _snapshot(good_sim) == before


@pytest.mark.parametrize("cmd,suffix", [("sim", ".csv"), ("run", ".csv"), ("plot", ".png"),
                                        ("replay", ".png")])
def test_out_with_the_wrong_suffix_is_refused_not_renamed(cmd, suffix, tmp_path, capsys,
                                                          rig_log):
    out = tmp_path / "runs" / "x"
    argv = {"sim": SIM + ["--duration", "0.1", "--out", str(out)],
            "run": RUN + ["--out", str(out)]}.get(cmd, [cmd, str(rig_log), "--out", str(out)])
    assert main(argv) == 2
    line = _one_line(capsys.readouterr().err)
    assert f"--out {out}: expected a file name ending in {suffix}" in line
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir())


# -- heli sim: duration, failures, replacement ----------------------------------------------
@pytest.mark.parametrize("duration", ["1e9", "0.0005", "70.5", "nan"])
def test_sim_duration_outside_one_sample_to_the_manoeuvre(duration, tmp_path, capsys):
    out = tmp_path / "x.csv"
    assert main(SIM + ["--duration", duration, "--out", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "--duration" in line
    if duration != "nan":
        assert "between one sample (0.001 s) and the elevation manoeuvre's 70 s" in line
    assert list(tmp_path.iterdir()) == []


def test_failed_sim_keeps_the_earlier_outputs_and_its_own_failed_log(tmp_path, capsys,
                                                                     monkeypatch):
    out = tmp_path / "run.csv"
    assert main(SIM + ["--duration", "0.2", "--out", str(out)]) == 0
    before = _snapshot(tmp_path)
    assert set(before) == {"run.csv", "run.json", "run.png"}

    from heli_lib.sim import scenarios

    real = scenarios.simulate

    def failing(*a, **kw):  # fails a few samples in, after the log has rows
        class Boom(ArithmeticError):
            pass
        log = kw["log"]
        log.write([0.0] * len(log.columns))
        raise Boom("singular configuration at t = 0.001 s")

    monkeypatch.setattr(scenarios, "simulate", failing)
    monkeypatch.setattr(scenarios, "simulate_scenario", failing)     # the compiled engine
    capsys.readouterr()
    assert main(SIM + ["--duration", "0.2", "--out", str(out)]) == 1
    line = _one_line(capsys.readouterr().err)
    assert "simulation failed" in line and "singular configuration" in line
    assert f"{out} left as it was" in line and "run-failed.csv" in line
    after = _snapshot(tmp_path)
    assert {k: after[k] for k in before} == before          # the good run, all three files
    assert set(after) == set(before) | {"run-failed.csv", "run-failed.json"}
    cols, meta = read_run(tmp_path / "run-failed.csv")
    assert meta["status"] == "failed" and "singular configuration" in meta["error"]
    assert cols["t"].size == 1
    monkeypatch.setattr(scenarios, "simulate", real)


def test_sim_without_plot_removes_the_figure_of_the_replaced_run(tmp_path):
    out = tmp_path / "run.csv"
    assert main(SIM + ["--duration", "0.1", "--out", str(out)]) == 0
    (tmp_path / "run-replay.png").write_bytes(b"old replay figure")
    assert main(SIM + ["--duration", "0.2", "--no-plot", "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.json"]
    assert read_run(out)[0]["t"].size == 200


# -- heli run: rig logs are never overwritten silently -----------------------------------
def test_run_refuses_to_overwrite_a_rig_log(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(RUN) == 0                      # the default --out run.csv
    before = _snapshot(tmp_path)
    capsys.readouterr()
    assert main(RUN) == 2
    line = _one_line(capsys.readouterr().err)
    assert "run.csv and run.json already exist" in line and "--overwrite" in line
    assert _snapshot(tmp_path) == before


def test_run_overwrite_replaces_the_log_and_drops_figures_of_the_old_one(tmp_path):
    out = tmp_path / "r.csv"
    assert main(RUN + ["--out", str(out)]) == 0
    assert main(["plot", str(out)]) == 0
    old_rows = read_run(out)[1]["rows"]
    assert main(RUN[:6] + ["0.4"] + RUN[7:] + ["--out", str(out), "--overwrite"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.json"]
    assert read_run(out)[1]["rows"] == old_rows + 200


def test_run_experiment_refuses_an_existing_log_before_touching_the_rig(tmp_path):
    from heli_lib.outfiles import OutputExistsError
    from heli_lib.rig import connect
    from heli_lib.rig.experiment import run_experiment

    out = tmp_path / "run.csv"
    out.write_text("an earlier experiment\n")
    rig = connect("sim", speedup=float("inf"))
    with pytest.raises(OutputExistsError, match="a run log exists"):
        run_experiment(rig, "elevation", duration=0.1, out=out)
    assert out.read_text() == "an earlier experiment\n"
    assert rig.samples == 0 and rig.closed          # never started, released


# -- heli plot / replay on bad logs -------------------------------------------------------
def _bad_logs(tmp_path: Path, rig_log: Path) -> dict[str, tuple[Path, str]]:
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"t,q1\x00\xff\xfe" + bytes(range(256)))
    header = tmp_path / "header.csv"
    header.write_text(rig_log.read_text().split("\n", 1)[0] + "\n")
    cut = tmp_path / "cut.csv"
    text = rig_log.read_text()
    cut.write_text(text[: len(text) // 2])          # mid-row, sidecar says complete
    (tmp_path / "cut.json").write_text((rig_log.with_suffix(".json")).read_text())
    return {"folder": (tmp_path, "is a folder; expected a run log (.csv)"),
            "binary": (binary, "not a text run log (byte 0xff at offset 5 is not UTF-8)"),
            "header-only": (header, "no samples (only the header)"),
            "truncated": (cut, "is cut off mid-row"),
            "missing": (tmp_path / "none.csv", "file not found")}


@pytest.mark.parametrize("case", ["folder", "binary", "header-only", "truncated", "missing"])
@pytest.mark.parametrize("cmd", ["plot", "replay"])
def test_bad_logs_are_named_in_one_line(cmd, case, tmp_path, capsys, rig_log):
    path, msg = _bad_logs(tmp_path, rig_log)[case]
    if cmd == "replay" and case == "header-only":
        msg = "a replay needs at least two samples, the log has 0"
    before = _snapshot(tmp_path)
    capsys.readouterr()
    assert main([cmd, str(path), "--out", str(tmp_path / "fig.png")]) == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith(f"heli: {cmd}: {path}") and msg in line
    assert _snapshot(tmp_path) == before                     # no figure, nothing touched


def test_live_log_with_a_cut_row_is_plotted_with_a_warning(tmp_path, capsys, rig_log):
    live = tmp_path / "live.csv"
    text = rig_log.read_text()
    live.write_text(text[: len(text) // 2])
    meta = json.loads(rig_log.with_suffix(".json").read_text()) | {"status": "running"}
    live.with_suffix(".json").write_text(json.dumps(meta))
    assert main(["plot", str(live)]) == 0
    err = capsys.readouterr().err
    assert f"plot: warning: {live}: the run is still being written" in err
    assert (tmp_path / "live.png").exists()


# -- library calls -----------------------------------------------------------------------
def test_model_refuses_a_name_for_parameters():
    from heli_lib import HelicopterModel

    with pytest.raises(TypeError, match=r"params must be a Parameters .* got str 'default'"):
        HelicopterModel("default")


@pytest.mark.parametrize("F", [[np.nan, 0.5], [0.5, np.inf]])
def test_forward_dynamics_refuses_non_finite_thrust(F):
    from heli_lib import HelicopterModel

    with pytest.raises(ValueError, match="F must be finite"):
        HelicopterModel().forward_dynamics([0, 0, 0], [0, 0, 0], F)


def test_state_derivative_names_x_not_dq():
    from heli_lib import HelicopterModel

    with pytest.raises(ValueError, match=r"x must have shape \(6,\) .* got shape \(5,\)"):
        HelicopterModel()(0.0, [0.0] * 5, [0.5, 0.5])


def test_check_with_no_exercise_id():
    from heli_lib.exercises import check

    with pytest.raises(TypeError, match="exercise id must be a string .* got NoneType None"):
        check(None, 1.0)


def test_check_with_text_answer_quotes_the_text():
    from heli_lib.exercises import check

    fb = check("rig.hover_voltage", "four volts")
    assert not fb.ok
    text = " ".join(fb.message.split())
    assert "could not read 'four volts' as a number or SymPy expression" in text
    assert "parse" not in text


def test_check_with_a_dict_answer_says_so_without_a_deprecation_dump(recwarn):
    from heli_lib.exercises import check

    fb = check("rig.back_motor_position", {"x": 1})
    assert not fb.ok and "a dict is not an answer here" in " ".join(fb.message.split())
    assert not [w for w in recwarn if "deprecat" in str(w.message).lower()]


@pytest.mark.parametrize("cmd", ["sim", "run"])
def test_params_option_is_labelled_as_a_parameter_file(cmd, capsys):
    with pytest.raises(SystemExit):
        main([cmd, "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "--params params.toml model parameter file" in help_text


@pytest.mark.parametrize("err", ["EROFS", "EACCES"])
def test_read_only_or_forbidden_folder_is_named(err, tmp_path, capsys, monkeypatch):
    """What the probe reports where creating a file fails (as root neither can be staged)."""
    import errno
    import os

    from heli_lib import outfiles

    def refuse(*a, **kw):
        code = getattr(errno, err)
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(outfiles.tempfile, "mkstemp", refuse)
    out = tmp_path / "ro" / "x.csv"
    assert main(SIM + ["--duration", "0.1", "--out", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    want = {"EROFS": "Read-only file system", "EACCES": "Permission denied"}[err]
    assert f"--out {out}: cannot write in {out.parent}: {want}" in line
    assert not out.exists()


@pytest.mark.parametrize("cmd", ["sim", "run", "plot"])
def test_out_that_is_a_folder_is_refused(cmd, tmp_path, capsys, rig_log):
    suffix = ".png" if cmd == "plot" else ".csv"
    folder = tmp_path / f"results{suffix}"
    folder.mkdir()
    (folder / "keep.txt").write_text("kept\n")
    argv = {"sim": SIM + ["--duration", "0.1"], "run": RUN}.get(cmd, ["plot", str(rig_log)])
    assert main(argv + ["--out", str(folder)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert f"--out {folder}: is a folder; give a file name such as" in line
    assert sorted(p.name for p in folder.iterdir()) == ["keep.txt"]


def test_run_log_that_cannot_be_written_ends_failed_with_the_reason(tmp_path, capsys,
                                                                    monkeypatch):
    import errno
    import os

    from heli_lib import runlog

    real = runlog.RunLog.write

    def disk_full_after_100_rows(self, row):
        if self.rows >= 100:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(self, row)

    monkeypatch.setattr(runlog.RunLog, "write", disk_full_after_100_rows)
    out = tmp_path / "r.csv"
    assert main(RUN + ["--out", str(out)]) == 1
    line = _one_line(capsys.readouterr().err)
    assert f"--out {out}: writing the run log failed: No space left on device" in line
    monkeypatch.setattr(runlog.RunLog, "write", real)
    cols, meta = read_run(out)
    assert meta["status"] == "failed" and "No space left on device" in meta["error"]
    assert cols["t"].size == meta["rows"] == 100              # every row that was written
