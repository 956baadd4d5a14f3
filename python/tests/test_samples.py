"""A run's samples: one 1-D float64 array per column of the column table (its keys, its order),
one value per sample; as a DataFrame; a Run pickles whole."""

import pickle

import numpy as np
import pytest

import grasplab


@pytest.fixture(scope="module")
def run():
    return grasplab.run("fig7_shaping_90")


def test_samples_are_the_column_tables_columns_in_its_order(run):
    keys = [c["key"] for c in grasplab.columns("fig7_shaping_90")["columns"]]
    assert list(run.samples) == keys
    for key, values in run.samples.items():
        assert isinstance(values, np.ndarray), key
        assert values.dtype == np.float64 and values.ndim == 1, key
        assert values.shape == (run.summary["samples"],), key


def test_samples_are_on_the_scenarios_uniform_grid(run):
    t = run.samples["t_s"]
    assert t[0] == 0.0 and t[-1] == run.summary["end_time_secs"]
    # 5 s at 1 ms: 5,001 samples a millisecond apart (to rounding of k * dt).
    np.testing.assert_allclose(np.diff(t), 1e-3, rtol=0, atol=1e-12)


def test_arrays_are_owned_by_numpy_without_a_copy_on_access(run):
    a = run.samples["phi0_rad"]
    assert a is run.samples["phi0_rad"]
    assert a.flags.c_contiguous


def test_to_pandas_has_every_column_and_row(run):
    pandas = pytest.importorskip("pandas")
    frame = run.to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == list(run.samples)
    assert len(frame) == len(run)
    np.testing.assert_array_equal(frame["f_1_n"].to_numpy(), run.samples["f_1_n"])


def test_to_pandas_without_pandas_says_what_to_install(run, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_pandas(name, *args, **kwargs):
        if name == "pandas" or name.startswith("pandas."):
            raise ImportError("No module named 'pandas'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    with pytest.raises(ImportError, match="pip install pandas"):
        run.to_pandas()


def test_a_run_pickles_with_its_samples_summary_and_hash(run):
    back = pickle.loads(pickle.dumps(run))
    assert back.summary == run.summary
    assert back.trajectory_hash == run.trajectory_hash
    assert list(back.samples) == list(run.samples)
    for key in run.samples:
        np.testing.assert_array_equal(back.samples[key], run.samples[key])


def test_a_scenario_pickles_and_reads_back_equal():
    scenario = grasplab.load_scenario("fig5_estimator")
    back = pickle.loads(pickle.dumps(scenario))
    assert back == scenario and back.name == "fig5_estimator"
    assert grasplab.Scenario.from_json(scenario.to_json()) == scenario


def test_the_equilibrium_prediction_is_where_the_shaping_run_comes_to_rest(run):
    # The predictor (no integration) and the 5 s run agree on the resting values: forces to
    # 1e-6 N, angles to 1e-6 degrees (the run has settled to well below that by 5 s).
    predicted = grasplab.equilibrium("fig7_shaping_90")
    final = run.summary["final"]
    assert set(predicted["final"]) == set(final)
    assert predicted["final"]["phi0_deg"] == pytest.approx(final["phi0_deg"], abs=1e-6)
    assert predicted["final"]["contact_force_n"] == pytest.approx(final["contact_force_n"], abs=1e-6)
    assert predicted["solver"]["constraint_residual_m"] < 1e-9
    assert [c["statement"] for c in predicted["equilibrium"]] == [
        c["statement"] for c in run.summary["equilibrium"]
    ]


def test_schema_and_column_documents():
    schema = grasplab.scenario_schema()
    assert {"hand", "object", "controller"} <= set(schema["properties"])
    assert "parameters" in grasplab.sweep_schema()["properties"]
    table = grasplab.columns()
    assert table["n_joints"] == [3, 3]
    assert all(c["scope"] == "sample" for c in table["columns"])
