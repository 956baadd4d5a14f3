"""Shared fixtures: the grasplab binary the parity tests compare with ($GRASPLAB_BIN, set by
scripts/test-python.sh) and the repository ($GRASPLAB_REPO) for its scenario and sweep files."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

import pytest


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return pathlib.Path(os.environ.get("GRASPLAB_REPO", pathlib.Path(__file__).parents[2]))


@pytest.fixture(scope="session")
def cli(repo: pathlib.Path):
    """``cli(*args)``: the grasplab binary's standard output (fails the test on an error)."""
    binary = os.environ.get("GRASPLAB_BIN", str(repo / "target" / "release" / "grasplab"))
    if not os.access(binary, os.X_OK):
        pytest.fail(f"no grasplab binary at {binary} (set GRASPLAB_BIN)")

    def call(*args: str) -> str:
        done = subprocess.run(
            [binary, *args], capture_output=True, text=True, check=False, cwd=repo
        )
        assert done.returncode == 0, done.stderr
        return done.stdout

    return call


@pytest.fixture(scope="session")
def cli_summary(cli):
    """``cli_summary(preset)``: ``grasplab run PRESET --json`` parsed, cached per preset."""
    cache: dict[str, dict] = {}

    def summary(preset: str) -> dict:
        if preset not in cache:
            cache[preset] = json.loads(cli("run", preset, "--json"))
        return cache[preset]

    return summary
