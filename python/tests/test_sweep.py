"""A sweep from Python is the CLI's sweep: the same columns in the same order and, row for row,
the same cells (numbers bit for bit: the CSV writes shortest round-trip decimals); a shard is
the rows whose index is K modulo N; the interpreter is released while it runs."""

import csv
import io
import json
import math
import sys
import threading
import time

import numpy as np
import pytest

import grasplab

# 4 x 3 = 12 runs of the paper's grasp (1 s each), γs and the object's start varied.
SWEEP = {
    "preset": "fig7_shaping_90",
    "parameters": [
        {"path": "controller.gamma_s_deg", "values": [0, 45, 90, 140]},
        {"path": "initial.object.x_m", "from": 0.0175, "to": 0.0176, "steps": 3},
        {"path": "duration_secs", "values": [1.0]},
    ],
    "mode": "grid",
}


def cell(value):
    """A column value as the CSV cell holds it (empty for NaN and None)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, (float, np.floating)):
        return float(value)
    return value


def read_csv(text):
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], rows[1:]


@pytest.fixture(scope="module")
def cli_csv(cli, tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "sweep.json"
    path.write_text(json.dumps(SWEEP), encoding="utf-8")
    out = path.with_suffix(".csv")
    cli("sweep", str(path), "--out", str(out))
    return read_csv(out.read_text(encoding="utf-8"))


def assert_rows_equal(columns, header, rows):
    assert list(columns) == header
    for r, row in enumerate(rows):
        for key, text in zip(header, row):
            value = columns[key][r]
            if text == "":
                assert cell(value) == "", (r, key, value)
            elif isinstance(value, str):
                assert value == text, (r, key)
            else:
                # int columns as ints, float columns bit for bit
                assert float(text) == float(value), (r, key, text, value)


def test_a_sweep_equals_the_clis_csv_row_for_row(cli_csv):
    header, rows = cli_csv
    columns = grasplab.sweep(SWEEP, workers=2, frame=False)
    assert len(rows) == 12
    assert_rows_equal(columns, header, rows)
    assert columns["index"].dtype == np.int64
    assert columns["phi0_rad"].dtype == np.float64


def test_a_shard_is_the_rows_of_its_indices(cli_csv):
    header, rows = cli_csv
    shard = grasplab.sweep(SWEEP, workers=1, shard="1/5", frame=False)
    assert list(shard["index"]) == [1, 6, 11]
    assert_rows_equal(shard, header, [rows[i] for i in (1, 6, 11)])


def test_with_pandas_a_sweep_is_a_dataframe_of_the_same_columns():
    pandas = pytest.importorskip("pandas")
    columns = grasplab.sweep(SWEEP, shard=(0, 6), frame=False)
    frame = grasplab.sweep(SWEEP, shard=(0, 6))
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame) == list(columns)
    assert list(frame["index"]) == [0, 6]
    for key, values in columns.items():
        if isinstance(values, np.ndarray):  # NaN equals NaN here (an empty cell)
            np.testing.assert_array_equal(frame[key].to_numpy(), values, err_msg=key)
        else:
            assert [None if pandas.isna(v) else v for v in frame[key]] == values, key


def test_without_pandas_a_sweep_is_its_columns(monkeypatch):
    # `import pandas` raises ImportError while sys.modules holds None for it.
    monkeypatch.setitem(sys.modules, "pandas", None)
    columns = grasplab.sweep(SWEEP, shard=(0, 6))
    assert isinstance(columns, dict)
    assert list(columns["index"]) == [0, 6]
    with pytest.raises(ImportError, match="frame=True needs pandas"):
        grasplab.sweep(SWEEP, shard=(0, 6), frame=True)


def test_the_interpreter_runs_other_threads_during_a_sweep():
    # With a switch interval of 100 s the interpreter never takes the GIL from a thread that
    # holds it: the main thread can see the sweep thread inside grasplab.sweep (between the two
    # flags) only if the sweep releases the GIL while it runs. With the GIL held throughout, it
    # would see that state zero times.
    big = dict(SWEEP, parameters=SWEEP["parameters"][:2] + [{"path": "duration_secs", "values": [3.0]}])
    state = {"inside": False, "done": False}

    def work():
        state["inside"] = True
        grasplab.sweep(big, workers=1)
        state["done"] = True

    seen_inside = 0
    old = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    try:
        thread = threading.Thread(target=work)
        thread.start()
        while not state["done"]:
            if state["inside"] and not state["done"]:
                seen_inside += 1
            time.sleep(0.001)
        thread.join()
    finally:
        sys.setswitchinterval(old)
    assert seen_inside >= 3, seen_inside
