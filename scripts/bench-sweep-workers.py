#!/usr/bin/env python3
"""Wall time of one 100-run sweep job on one SQLite node for each --workers count given
(a benchmark, not a test): `grasplab serve` on a fresh data folder with chunks of 25 runs,
the sweep `fig7_shaping_90` over 100 values of gamma_s (100 simulated seconds each), timed
from the submission's 202 to the job's `succeeded` (polled every 20 ms).

    scripts/bench-sweep-workers.py [--bin target/release/grasplab] 1 2 1 2
"""

import argparse
import json
import os
import subprocess
import tempfile
import time
import urllib.request


def call(url, body=None):
    request = urllib.request.Request(
        url,
        data=body.encode() if body else None,
        headers={"content-type": "application/json"},
    )
    with urllib.request.urlopen(request) as response:
        return json.loads(response.read())


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bin", default="target/release/grasplab")
    parser.add_argument("--chunk-runs", default="25")
    parser.add_argument("workers", nargs="+")
    args = parser.parse_args()
    gammas = [140.0 * k / 100 for k in range(100)]
    body = json.dumps({"sweep": {"preset": "fig7_shaping_90", "mode": "grid", "parameters": [
        {"path": "controller.gamma_s_deg", "values": gammas},
        {"path": "duration_secs", "values": [100]},
        {"path": "sample_interval_secs", "values": [0.05]}]}})
    for workers in args.workers:
        with tempfile.TemporaryDirectory() as data:
            server = subprocess.Popen(
                [args.bin, "serve", "--addr", "127.0.0.1:0", "--data-dir", data,
                 "--workers", workers, "--sweep-chunk-runs", args.chunk_runs],
                stdout=subprocess.PIPE,
                env={**os.environ, "RUST_LOG": "warn"},
            )
            try:
                line = server.stdout.readline().decode()
                url = next(w for w in line.split() if w.startswith("http://")).rstrip("/")
                start = time.monotonic()
                job = call(url + "/api/v1/jobs", body)
                while call(url + "/api/v1/jobs/" + job["id"])["state"] != "succeeded":
                    time.sleep(0.02)
                print(f"workers={workers} wall={time.monotonic() - start:.2f}s", flush=True)
            finally:
                server.terminate()
                server.wait()


if __name__ == "__main__":
    main()
