"""grasplab in Python: the paper's two-finger rolling-contact grasp, simulated by the same Rust
core (sim-core) as the ``grasplab`` command, its service and its playground.

Everything is in the column vocabulary (``grasplab.columns()``) and with the scenario files'
names; angles are radians and values SI in the data, degrees only in the summary's ``_deg``
keys. Runs and sweeps execute natively with the interpreter released; Ctrl-C interrupts them.

>>> import grasplab
>>> run = grasplab.run("fig7_shaping_90")
>>> run.samples["phi0_rad"][-1], run.summary["status"], run.trajectory_hash
"""

from __future__ import annotations

from typing import Any

from . import _grasplab as _native
from . import _inputs
from ._grasplab import Scenario, ScenarioError, __version__
from ._inputs import ScenarioLike, SweepLike
from ._client import Client, ClientError
from ._run import Run
from ._sim import Sim
from ._table import sweep_table

__all__ = [
    "Client",
    "ClientError",
    "Run",
    "Scenario",
    "ScenarioError",
    "Sim",
    "__version__",
    "columns",
    "equilibrium",
    "load_scenario",
    "preset_json",
    "presets",
    "run",
    "scenario_schema",
    "sweep",
    "sweep_schema",
]


def presets() -> list[str]:
    """The names of the built-in scenarios (the paper's simulated figures)."""
    return list(_native.presets())


def preset_json(name: str) -> str:
    """Preset ``name``'s scenario file as JSON text (``KeyError`` for an unknown name)."""
    return _native.preset_json(name)


def load_scenario(source: ScenarioLike) -> Scenario:
    """A validated ``Scenario`` from a path to a scenario file, a ``dict`` of its contents,
    JSON text or a preset's name (as ``grasplab run`` takes a file or a preset).

    Raises ``ScenarioError`` (a ``ValueError``) naming the field (``.field``, e.g.
    ``object.shape.radius_m``) and the reason (``.reason``).
    """
    return _inputs.scenario(source)


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema (2020-12) of a scenario file (the service's ``scenario.json``)."""
    return _native.scenario_schema()


def sweep_schema() -> dict[str, Any]:
    """The JSON Schema (2020-12) of a sweep file (the service's ``sweep.json``)."""
    return _native.sweep_schema()


def columns(scenario: ScenarioLike | None = None) -> dict[str, Any]:
    """The column table of ``scenario``'s hand (default: the paper's): every per-sample
    column's key, unit, label, description and panel, the run-wide quantities, the plot panels
    and the paper's figures (the service's ``columns.json``)."""
    return _native.columns(None if scenario is None else _inputs.scenario(scenario))


def run(scenario: ScenarioLike) -> Run:
    """Runs ``scenario`` to its end (as ``grasplab run``) and returns its ``Run``."""
    out = _native.run(_inputs.scenario(scenario))
    return Run(out["name"], out["samples"], out["summary"], out["trajectory_hash"])


def equilibrium(scenario: ScenarioLike) -> dict[str, Any]:
    """The shaping controller's predicted resting state, without integrating (eq. 30's minimum
    on the contact manifold): ``final`` (the summary's ``final`` keys), ``equilibrium``
    (section III-A's checks) and ``solver`` — the document of ``POST /api/v1/equilibrium``."""
    return _native.equilibrium(_inputs.scenario(scenario))


def _shard(shard: str | tuple[int, int] | None) -> tuple[int, int] | None:
    if shard is None or isinstance(shard, tuple):
        return shard
    k, sep, n = str(shard).partition("/")
    if not sep:
        raise ValueError(f"shard {shard!r}: expected 'K/N', e.g. '0/8'")
    return int(k), int(n)


def sweep(
    sweep: SweepLike,
    workers: int | None = None,
    shard: str | tuple[int, int] | None = None,
    frame: bool | None = None,
) -> Any:
    """Runs a sweep file (a path, a ``dict`` or JSON text) on ``workers`` threads (default:
    every core), or its shard ``"K/N"`` (the runs whose index is K modulo N, as
    ``grasplab sweep --shard K/N``), with the interpreter released.

    Returns the CLI's CSV (``grasplab sweep``), row for row and in its column order, as a
    ``pandas.DataFrame`` when pandas is installed, else as a dict of columns; ``frame=True``
    insists on the DataFrame (``ImportError`` without pandas), ``frame=False`` always gives
    the dict. The columns: ``index`` and ``warnings`` as ``int64``; numeric parameters,
    ``stop_time_s`` and the final values as ``float64`` (NaN for an empty cell); ``status``,
    ``error`` (``None`` for an empty cell) and non-numeric parameters as Python objects.
    """
    out = _native.sweep(_inputs.sweep_text(sweep), workers, _shard(shard))
    return sweep_table(out["columns"], frame)
