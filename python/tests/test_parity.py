"""The Python run is the CLI's run: for every preset the summary dict equals
``grasplab run PRESET --json`` key for key and value for value (floats bit for bit: the same
code serialized the same way), and the trajectory hash is the same."""

import numpy as np
import pytest

import grasplab


@pytest.mark.parametrize("preset", grasplab.presets())
def test_summary_and_trajectory_hash_equal_the_cli(preset, cli_summary):
    run = grasplab.run(preset)
    expected = cli_summary(preset)
    assert run.summary == expected
    assert run.trajectory_hash == expected["trajectory_hash"]
    assert run.events == expected["events"]
    assert len(run) == expected["samples"]


def test_a_scenario_file_a_dict_and_json_text_run_the_same(repo):
    path = repo / "scenarios" / "fig7_shaping_90.json"
    text = path.read_text(encoding="utf-8")
    import json

    hashes = {
        grasplab.run(source).trajectory_hash
        for source in (str(path), path, json.loads(text), text, "fig7_shaping_90")
    }
    assert len(hashes) == 1, hashes


def test_the_last_sample_is_the_summarys_final_state():
    run = grasplab.run("fig3_shaping_140")
    final = run.summary["final"]
    assert run.samples["t_s"][-1] == final["time_secs"]
    assert np.rad2deg(run.samples["phi0_rad"][-1]) == pytest.approx(final["phi0_deg"], rel=1e-12)
