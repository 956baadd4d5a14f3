"""A Client round trip against a real ``grasplab serve`` on loopback: a run job's results are
the local run's (summary, hash, samples bit for bit), a sweep job's rows the local sweep's, a
refused scenario a ScenarioError with the service's field path."""

import json
import os
import subprocess

import numpy as np
import pytest

import grasplab


@pytest.fixture(scope="module")
def server(cli, tmp_path_factory):
    """A fresh `grasplab serve` (token `t0k`) on a free loopback port; its URL."""
    binary = os.environ["GRASPLAB_BIN"]
    data = tmp_path_factory.mktemp("serve")
    child = subprocess.Popen(
        [binary, "serve", "--addr", "127.0.0.1:0", "--data-dir", str(data), "--token", "t0k"],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "RUST_LOG": "warn"},
    )
    try:
        line = child.stdout.readline()
        url = next(w for w in line.split() if w.startswith("http://")).rstrip("/")
        yield url
    finally:
        child.terminate()
        child.wait(timeout=30)


def test_a_run_job_gives_the_local_run(server):
    client = grasplab.Client(server, token="t0k")
    seen = []
    remote = client.run("fig7_shaping_90", progress=seen.append)
    local = grasplab.run("fig7_shaping_90")
    assert seen[-1]["state"] == "succeeded"
    assert remote.summary == local.summary
    assert remote.trajectory_hash == local.trajectory_hash
    assert list(remote.samples) == list(local.samples)
    for key in local.samples:
        np.testing.assert_array_equal(remote.samples[key], local.samples[key], err_msg=key)


def test_a_sweep_job_gives_the_local_sweep(server):
    sweep = {
        "preset": "fig7_shaping_90",
        "parameters": [
            {"path": "controller.gamma_s_deg", "values": [45, 90]},
            {"path": "duration_secs", "values": [0.5]},
        ],
    }
    remote = grasplab.Client(server, token="t0k").sweep(sweep, frame=False)
    local = grasplab.sweep(sweep, frame=False)
    assert list(remote) == list(local)
    for key, values in local.items():
        if isinstance(values, np.ndarray):
            np.testing.assert_array_equal(remote[key], values, err_msg=key)
        else:
            assert remote[key] == values, key


def test_refusals_carry_the_services_field_and_status(server):
    scenario = json.loads(grasplab.preset_json("fig7_shaping_90"))
    scenario["object"]["shape"]["radius_m"] = -0.01
    client = grasplab.Client(server, token="t0k")
    # Past the local check (submit() would refuse it before sending): the service's 422.
    with pytest.raises(grasplab.ScenarioError) as caught:
        client._request("POST", "/jobs", {"scenario": scenario})
    assert caught.value.field == "scenario.object.shape.radius_m"
    with pytest.raises(grasplab.ClientError) as refused:
        grasplab.Client(server).submit("fig7_shaping_90")  # no token
    assert refused.value.status == 401


def test_an_idempotency_key_makes_a_retry_the_same_job(server):
    client = grasplab.Client(server, token="t0k")
    first = client.submit("fig7_shaping_90", idempotency_key="py-retry-1")
    again = client.submit("fig7_shaping_90", idempotency_key="py-retry-1")
    assert again == first
    other = client.submit("fig7_shaping_90")
    assert other != first
    # The same key with other content is refused, not silently answered with the first job.
    with pytest.raises(grasplab.ClientError) as refused:
        client.submit("fig4_tactile", idempotency_key="py-retry-1")
    assert refused.value.status == 409
    assert first in [job["id"] for job in client.jobs()]


def test_cancel_then_delete_removes_a_job(server):
    client = grasplab.Client(server, token="t0k")
    long_run = json.loads(grasplab.preset_json("fig7_shaping_90"))
    long_run["duration_secs"] = 600.0  # the server's limit: seconds of work here
    job_id = client.submit(long_run)
    # A queued or running job cannot be deleted; a canceled one can.
    with pytest.raises(grasplab.ClientError) as refused:
        client.delete(job_id)
    assert refused.value.status == 409
    assert client.cancel(job_id)["state"] == "canceled"
    assert job_id in [job["id"] for job in client.jobs(state="canceled")]
    with pytest.raises(RuntimeError, match="canceled"):
        client.wait(job_id)
    client.delete(job_id)
    with pytest.raises(grasplab.ClientError) as gone:
        client.job(job_id)
    assert gone.value.status == 404
