"""Errors: every refusal is a grasplab.ScenarioError (a ValueError) naming the field path and
the reason, as sim-core words them; nothing panics."""

import json
import pickle

import pytest

import grasplab


def paper(**change):
    scenario = json.loads(grasplab.preset_json("fig7_shaping_90"))
    scenario.update(change)
    return scenario


def test_a_value_out_of_range_names_its_field():
    scenario = paper()
    scenario["object"]["shape"]["radius_m"] = -0.01
    with pytest.raises(grasplab.ScenarioError) as caught:
        grasplab.load_scenario(scenario)
    assert isinstance(caught.value, ValueError)
    assert caught.value.field == "object.shape.radius_m"
    assert "-0.01" in caught.value.reason
    assert str(caught.value) == f"{caught.value.field}: {caught.value.reason}"


def test_a_wrong_type_and_an_unknown_field_name_their_paths():
    with pytest.raises(grasplab.ScenarioError) as caught:
        grasplab.load_scenario(paper(name=3))
    assert caught.value.field == "name"
    with pytest.raises(grasplab.ScenarioError) as caught:
        grasplab.run(paper(unknown_field=1))
    assert caught.value.field == "unknown_field"
    assert "expected one of `name`" in caught.value.reason


def test_json_that_does_not_parse_is_refused_where_it_stops():
    with pytest.raises(grasplab.ScenarioError) as caught:
        grasplab.load_scenario('{"name": ')
    assert caught.value.field == "name"
    assert "EOF" in caught.value.reason


def test_a_sweep_with_a_bad_path_names_the_parameter():
    sweep = {"preset": "fig7_shaping_90", "parameters": [{"path": "controller.nope", "values": [1]}]}
    with pytest.raises(grasplab.ScenarioError) as caught:
        grasplab.sweep(sweep)
    # The scenario's field, and the sweep's parameter that set it.
    assert caught.value.field == "controller.nope"
    assert "set by parameters[0] `controller.nope`" in caught.value.reason


def test_the_equilibrium_of_another_law_is_refused_at_the_law():
    with pytest.raises(grasplab.ScenarioError) as caught:
        grasplab.equilibrium("fig4_tactile")
    assert caught.value.field == "controller.law"
    assert "shaping controller" in caught.value.reason


def test_unknown_presets_and_files_are_not_scenario_errors():
    with pytest.raises(FileNotFoundError, match="presets: fig3_shaping_140"):
        grasplab.load_scenario("no_such_preset")
    with pytest.raises(KeyError):
        grasplab.preset_json("no_such_preset")
    with pytest.raises(ValueError, match="K must be below N"):
        grasplab.sweep(
            {"preset": "fig7_shaping_90",
             "parameters": [{"path": "controller.gamma_s_deg", "values": [90]}]},
            shard="3/3",
        )


def test_a_scenario_error_pickles_with_its_field_and_reason():
    # Errors cross process boundaries (multiprocessing, concurrent.futures) by pickle.
    with pytest.raises(grasplab.ScenarioError) as caught:
        grasplab.load_scenario(paper(name=3))
    back = pickle.loads(pickle.dumps(caught.value))
    assert type(back) is grasplab.ScenarioError
    assert (back.field, back.reason, str(back)) == (
        caught.value.field, caught.value.reason, str(caught.value))
