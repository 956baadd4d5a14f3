"""``Sim``: a live run (sim-core's ``LiveSimulation``, the service's live sessions and the
playground's ``Sim``): advance it as far as you like, change γs, gains or the sensor error on
the way, read the new samples. Uninterrupted, its hash is the batch run's."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from . import _grasplab, _inputs


class Sim:
    """A live run of ``scenario`` (a ``Scenario``, a path, a dict, JSON text or a preset's
    name), keeping its newest ``history`` sample rows."""

    def __init__(self, scenario: _inputs.ScenarioLike, history: int = 100_000) -> None:
        self._native = _grasplab.Sim(_inputs.scenario(scenario), history)

    def advance(self, t_secs: float) -> str:
        """Runs to simulated time ``t_secs`` (s), or its end or stop if sooner; the status."""
        return self._native.advance(t_secs)

    def advance_by(self, span_secs: float) -> str:
        """Runs ``span_secs`` (s) further; the status."""
        return self._native.advance_by(span_secs)

    def set(self, **change: Any) -> dict[str, Any]:
        """Changes control parameters from now on, e.g. ``set(gamma_s_deg=45,
        gamma_s_ramp_secs=0.5)``, ``f_d_n=3``, ``kv=0.006`` or ``[k1, k2]`` (N·m·s/rad),
        ``sensor_error_deg=[1, -1]``. Returns the law's parameters after the change; raises
        ``ScenarioError`` naming the field when refused (then nothing changes)."""
        return self._native.set(json.dumps(change))

    @property
    def parameters(self) -> dict[str, Any]:
        """The law's parameters now (``law``, ``f_d_n``, ``kv``, ``gamma_s_deg``, …)."""
        return self._native.parameters()

    def reset(self) -> None:
        """Back to the scenario's start (samples and hash too)."""
        self._native.reset()

    @property
    def status(self) -> str:
        """``running``, ``finished``, or why the run stopped."""
        return self._native.status

    @property
    def time_secs(self) -> float:
        """Simulated time now (s)."""
        return self._native.time_secs

    @property
    def sample_count(self) -> int:
        """Samples made so far (the next sample's number)."""
        return self._native.sample_count

    @property
    def trajectory_hash(self) -> str:
        """The hash of every sample so far, 16 hex digits (the batch run's when unchanged)."""
        return self._native.trajectory_hash

    def samples_since(self, k: int) -> tuple[int, dict[str, np.ndarray]]:
        """The kept sample rows from sample number ``k`` on: ``(first, columns)``, ``first``
        the number of the first row given, ``columns`` key → 1-D ``float64`` array."""
        return self._native.samples_since(k)

    def __repr__(self) -> str:
        return repr(self._native)
