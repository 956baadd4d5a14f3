"""Ctrl-C interrupts a long sweep or run: the signal is checked between a sweep's chunks and
after each hundredth of a run, so a SIGINT raises KeyboardInterrupt after at most a chunk (32
runs per worker) or a hundredth of the run, not at its end."""

import json
import os
import signal
import threading
import time

import pytest

import grasplab

# 2,000 runs of the paper's 5 s grasp on one worker: a minute or more of work here.
LONG = {
    "preset": "fig7_shaping_90",
    "parameters": [{"path": "initial.object.x_m", "from": 0.0175, "to": 0.0176, "steps": 2000}],
}


@pytest.mark.skipif(not hasattr(signal, "SIGINT"), reason="needs SIGINT")
def test_sigint_interrupts_a_sweep_between_chunks():
    # What the whole sweep would take on this machine, from 64 of its runs.
    sample = dict(LONG, parameters=[dict(LONG["parameters"][0], steps=64)])
    t0 = time.monotonic()
    grasplab.sweep(sample, workers=1)
    whole = (time.monotonic() - t0) * 2000 / 64
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    started = time.monotonic()
    timer.start()
    result = None
    try:
        with pytest.raises(KeyboardInterrupt):
            result = grasplab.sweep(LONG, workers=1)
    finally:
        timer.cancel()
    elapsed = time.monotonic() - started
    assert result is None
    # Interrupted after the signal (0.5 s) and at most one chunk of 32 runs: a small part of the
    # whole; a sweep that noticed the signal only at its end would take `whole`.
    assert elapsed < whole / 3, (elapsed, whole)


@pytest.mark.skipif(not hasattr(signal, "SIGINT"), reason="needs SIGINT")
def test_sigint_interrupts_a_long_run():
    scenario = json.loads(grasplab.preset_json("fig7_shaping_90"))
    # What a 600 s run would take on this machine, from a 20 s one.
    scenario["duration_secs"] = 20.0
    t0 = time.monotonic()
    grasplab.run(scenario)
    whole = (time.monotonic() - t0) * 30
    scenario["duration_secs"] = 600.0
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    started = time.monotonic()
    timer.start()
    result = None
    try:
        with pytest.raises(KeyboardInterrupt):
            result = grasplab.run(scenario)
    finally:
        timer.cancel()
    elapsed = time.monotonic() - started
    assert result is None
    # The signal (0.3 s) and at most a hundredth of the run later: a small part of the whole.
    assert elapsed < 0.3 + whole / 4, (elapsed, whole)
