"""Run log: round trip, incremental flushing, crash safety, clear errors."""
import json

import numpy as np
import pytest

from heli_lib.runlog import (BASE_COLUMNS, RunLog, RunLogError, RunLogWarning, read_run,
                             sidecar_path)


def _rows(n, width, seed=0):
    rng = np.random.default_rng(seed)
    data = rng.normal(size=(n, width))
    data[:, 0] = np.arange(n) * 1e-3
    return data


def test_round_trip_values_and_meta(tmp_path):
    path = tmp_path / "sub" / "run.csv"
    data = _rows(200, len(BASE_COLUMNS) + 3)
    meta = {"gains": {"travel": [1.0, 2.5]}, "trajectory": {"kind": "gevrey", "T": 70.0},
            "vec": np.array([1.0, 2.0])}
    with RunLog(path, extra_columns=("q1_meas", "q2_meas", "q3_meas"), meta=meta) as log:
        for row in data:
            log.write(row)
    cols, got = read_run(path)
    assert list(cols) == list(BASE_COLUMNS) + ["q1_meas", "q2_meas", "q3_meas"]
    back = np.column_stack(list(cols.values()))
    # %.10g keeps 10 significant digits
    np.testing.assert_allclose(back, data, rtol=1e-9, atol=1e-300)
    assert got["gains"] == {"travel": [1.0, 2.5]}
    assert got["trajectory"]["T"] == 70.0
    assert got["vec"] == [1.0, 2.0]
    assert got["status"] == "complete" and got["rows"] == 200
    import heli_lib
    assert got["software"]["heli_lib"] == heli_lib.__version__
    assert sidecar_path(path).name == "run.json"


def test_write_named_matches_positional(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    with RunLog(a, extra_columns=("q1_meas", "q2_meas", "q3_meas", "cpu")) as log:
        log.write_named(t=0.5, q=[1, 2, 3], dq=[4, 5, 6], q_ref=[7, 8], F=[9, 10],
                        V=[11, 12], q_meas=[13, 14, 15], cpu=16)
    with RunLog(b, extra_columns=("q1_meas", "q2_meas", "q3_meas", "cpu")) as log:
        log.write([0.5] + list(range(1, 17)))
    assert a.read_text() == b.read_text()
    with RunLog(tmp_path / "c.csv") as log:
        with pytest.raises(RunLogError, match="missing columns.*V_f"):
            log.write_named(t=0, q=[0, 0, 0], dq=[0, 0, 0], q_ref=[0, 0], F=[0, 0], V_b=0)


def test_reader_sees_flushed_rows_while_writer_open(tmp_path):
    path = tmp_path / "run.csv"
    log = RunLog(path, flush_every=10)
    data = _rows(47, len(BASE_COLUMNS))
    for row in data:
        log.write(row)
    # 47 rows written, flushed after rows 10, 20, 30, 40: the reader must see >= 40 of them
    cols, meta = read_run(path)
    n = len(cols["t"])
    assert 40 <= n <= 47
    np.testing.assert_allclose(cols["t"], data[:n, 0], rtol=1e-9)
    assert meta["status"] == "running"
    log.flush()
    assert len(read_run(path)[0]["t"]) == 47
    log.close()
    assert read_run(path)[1]["rows"] == 47


def test_partial_last_line_is_ignored_while_running_and_refused_once_ended(tmp_path):
    path = tmp_path / "run.csv"
    log = RunLog(path)
    log.write(_rows(3, len(BASE_COLUMNS))[0])
    log.write(_rows(3, len(BASE_COLUMNS))[1])
    log.flush()
    with open(path, "a") as f:  # a writer killed mid-row: the sidecar still says running
        f.write("0.002,1.5,2.")
    with pytest.warns(RunLogWarning, match="cut-off last line 4 is left out"):
        cols, meta = read_run(path)
    assert len(cols["t"]) == 2 and meta["status"] == "running"
    log._file.close()         # (the killed writer's file, already flushed)
    log._file = None
    log.close()               # a sidecar that says the run ended: the cut row is an error
    with pytest.raises(RunLogError, match=r"line 4 is cut off mid-row \(3 of 13 values\)"):
        read_run(path)


def test_exception_marks_sidecar_failed(tmp_path):
    path = tmp_path / "run.csv"
    with pytest.raises(ZeroDivisionError):
        with RunLog(path) as log:
            log.write([0.0] * len(BASE_COLUMNS))
            1 / 0
    cols, meta = read_run(path)
    assert meta["status"] == "failed" and "ZeroDivisionError" in meta["error"]
    assert len(cols["t"]) == 1


def test_clear_errors(tmp_path):
    with pytest.raises(RunLogError, match="duplicate column"):
        RunLog(tmp_path / "x.csv", extra_columns=("t",))
    log = RunLog(tmp_path / "y.csv")
    with pytest.raises(RunLogError, match="row 0 has 2 values, expected 13"):
        log.write([1.0, 2.0])
    log.close()
    with pytest.raises(RunLogError, match="closed"):
        log.write([0.0] * 13)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1\n0,0\n")
    with pytest.raises(RunLogError, match="header lacks columns"):
        read_run(bad)
    with pytest.raises(RunLogError, match="file not found"):
        read_run(tmp_path / "none.csv")


def test_sidecar_is_strict_json(tmp_path):
    path = tmp_path / "run.csv"
    with RunLog(path, meta={"x": float("nan")}) as log:
        log.update_meta(note="hello")
    text = sidecar_path(path).read_text()
    got = json.loads(text)  # strict JSON: NaN was turned into null
    assert got["x"] is None and got["note"] == "hello"
