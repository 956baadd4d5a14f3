"""The live run: advanced in frames it is the batch run bit for bit (hash, samples); a γs
change follows its ramp to the new value; a refused change names the field and changes
nothing."""

import numpy as np
import pytest

import grasplab


def test_a_live_run_advanced_in_frames_is_the_batch_run():
    batch = grasplab.run("fig7_shaping_90")
    sim = grasplab.Sim("fig7_shaping_90")
    status = "running"
    t = 0.0
    while status == "running":
        t += 1 / 60
        status = sim.advance(t)
    assert status == batch.status == "finished"
    assert sim.trajectory_hash == batch.trajectory_hash
    first, columns = sim.samples_since(0)
    assert first == 0 and sim.sample_count == len(batch)
    for key, values in batch.samples.items():
        np.testing.assert_array_equal(columns[key], values, err_msg=key)


def test_a_gamma_s_change_ramps_to_the_new_shaping():
    sim = grasplab.Sim("fig7_shaping_90")
    sim.advance(1.0)
    after = sim.set(gamma_s_deg=45, gamma_s_ramp_secs=0.5)
    assert after["gamma_s_target_deg"] == 45
    sim.advance(2.0)
    assert sim.parameters["gamma_s_deg"] == pytest.approx(45, abs=1e-9)
    k = sim.sample_count - 1
    _, last = sim.samples_since(k)
    assert last["gamma_s_rad"][-1] == pytest.approx(np.deg2rad(45), abs=1e-12)
    assert sim.trajectory_hash != grasplab.run("fig7_shaping_90").trajectory_hash


def test_a_refused_change_names_the_field_and_changes_nothing():
    sim = grasplab.Sim("fig7_shaping_90")
    sim.advance(0.1)
    before = sim.parameters
    with pytest.raises(grasplab.ScenarioError) as caught:
        sim.set(f_d_n=-1)
    assert caught.value.field == "f_d_n"
    assert sim.parameters == before
    with pytest.raises(grasplab.ScenarioError) as caught:
        sim.set(sensor_error_deg=[1, -1])
    assert caught.value.field == "sensor_error_deg"
