#!/usr/bin/env python3
"""The Python package against the Rust it wraps, measured in one run of this script (a
benchmark, not a test): run it with the Python that has grasplab installed, e.g.

    scripts/test-python.sh -q   # installs the package into target/python-venv
    target/python-venv/bin/python scripts/bench-python.py [--grasplab target/release/grasplab]

1. A paper run (preset fig7_shaping_90, 5 s simulated): ``grasplab.run(preset)`` with its
   samples as NumPy arrays, against ``grasplab bench``'s ``run_json_ms`` (``grasplab run PRESET
   --json`` in process: build, start, the full run, its summary as JSON text). Best of N each,
   the two taking turns, so both see the same machine.
2. A sweep: ``grasplab.sweep(file)`` on every core against ``grasplab sweep FILE --out CSV`` (a
   process of its own, so its start-up counts: a few milliseconds), in runs per second, best of
   N each, taking turns.

Prints each figure and the ratio Python / Rust (1.00 = the same; the package's target is within
5 %).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import tempfile
import time

import grasplab

PRESET = "fig7_shaping_90"
# 48 runs of the paper's grasp (5 s each): γs × the object's start.
SWEEP = {
    "preset": PRESET,
    "parameters": [
        {"path": "controller.gamma_s_deg", "from": 0, "to": 140, "steps": 8},
        {"path": "initial.object.x_m", "from": 0.0175, "to": 0.0176, "steps": 6},
    ],
    "mode": "grid",
}


def rust_run_ms(binary: str, repeat: int) -> float:
    """``grasplab bench``'s best ``run --json`` time of the preset (ms)."""
    out = subprocess.run(
        [binary, "bench", "--json", "--repeat", str(repeat)],
        capture_output=True, text=True, check=True,
    )
    report = json.loads(out.stdout)
    return next(p["run_json_ms"] for p in report["presets"] if p["preset"] == PRESET)


def python_run_ms(repeat: int) -> float:
    """The best ``grasplab.run`` of the preset, samples included (ms)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        run = grasplab.run(PRESET)
        _ = run.samples["phi0_rad"][-1]
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def rust_sweep_secs(binary: str, path: pathlib.Path, out: pathlib.Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [binary, "sweep", str(path), "--out", str(out)],
        capture_output=True, check=True,
    )
    return time.perf_counter() - t0


def python_sweep_secs(path: pathlib.Path) -> float:
    t0 = time.perf_counter()
    grasplab.sweep(path, frame=False)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--grasplab", default="target/release/grasplab", help="the CLI binary")
    parser.add_argument("--rounds", type=int, default=3, help="turns of each kind")
    parser.add_argument("--repeat", type=int, default=10, help="runs per turn (best kept)")
    args = parser.parse_args()

    rust_run, py_run = float("inf"), float("inf")
    for _ in range(args.rounds):
        rust_run = min(rust_run, rust_run_ms(args.grasplab, args.repeat))
        py_run = min(py_run, python_run_ms(args.repeat))

    runs = 8 * 6
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "sweep.json"
        path.write_text(json.dumps(SWEEP), encoding="utf-8")
        rust_sweep, py_sweep = float("inf"), float("inf")
        for _ in range(args.rounds):
            rust_sweep = min(rust_sweep, rust_sweep_secs(args.grasplab, path, path.with_suffix(".csv")))
            py_sweep = min(py_sweep, python_sweep_secs(path))

    cores = os.cpu_count()
    print(f"grasplab {grasplab.__version__}, {cores} cores, load average {os.getloadavg()[0]:.2f}")
    print(f"{PRESET} run (5 s simulated), best of {args.rounds} × {args.repeat}:")
    print(f"  Rust   run --json in process  {rust_run:8.2f} ms")
    print(f"  Python grasplab.run           {py_run:8.2f} ms   ratio {py_run / rust_run:.3f}")
    print(f"sweep of {runs} runs on every core, best of {args.rounds}:")
    print(f"  Rust   grasplab sweep         {runs / rust_sweep:8.1f} runs/s")
    print(
        f"  Python grasplab.sweep         {runs / py_sweep:8.1f} runs/s"
        f"   ratio {rust_sweep / py_sweep:.3f}"
    )


if __name__ == "__main__":
    main()
