"""1,000 runs in a loop do not grow the process: every Run's arrays are freed with it (NumPy
owns the Rust vectors it was handed). A run of this scenario kept alive is about 250 KB (57
columns x 501 samples x 8 bytes, and the summary; measured: 100 kept runs, 25 MB), so a leak
would be about 250 MB over the loop; the bound is 20 MB (measured growth: 0.3 MB)."""

import gc
import json
import os
import sys

import pytest

import grasplab


def rss_bytes():
    """The process's resident set size."""
    with open("/proc/self/statm", encoding="ascii") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/statm")
def test_a_thousand_runs_do_not_grow_the_process_beyond_20_mb():
    scenario = json.loads(grasplab.preset_json("fig7_shaping_90"))
    scenario["duration_secs"] = 0.5
    loaded = grasplab.load_scenario(scenario)
    for _ in range(50):  # warm up: allocator pools, NumPy's caches
        grasplab.run(loaded)
    gc.collect()
    before = rss_bytes()
    for _ in range(1000):
        run = grasplab.run(loaded)
        assert len(run) == 501
    del run
    gc.collect()
    growth = rss_bytes() - before
    assert growth < 20 * 2**20, f"grew by {growth / 2**20:.1f} MB"
