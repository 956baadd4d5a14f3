"""Type stubs of ``grasplab._grasplab``, the native module (PyO3 over sim-core and
grasplab-outputs). Units: SI in the data (m, rad, N, s), degrees only in ``_deg`` keys."""

from typing import Any, Optional, final

__version__: str
__all__ = [
    "ScenarioError",
    "__version__",
    "Scenario",
    "Sim",
    "presets",
    "preset_json",
    "scenario_schema",
    "sweep_schema",
    "columns",
    "run",
    "equilibrium",
    "sweep",
]

class ScenarioError(ValueError):
    """A scenario or sweep that does not read, validate or start.

    ``field`` is the path of the offending field (``object.shape.radius_m``,
    ``parameters[0].path``; ``.`` for the whole document), ``reason`` what is wrong with it;
    ``str(e)`` is ``"field: reason"``."""

    field: str
    reason: str

@final
class Scenario:
    """A validated scenario (a scenario file's contents); immutable, pickles as its JSON."""

    @staticmethod
    def from_json(text: str) -> Scenario:
        """Parses and validates scenario JSON text (``ScenarioError`` with the field path)."""
    @staticmethod
    def preset(name: str) -> Scenario:
        """The built-in scenario ``name`` (``KeyError`` if there is none)."""
    @property
    def name(self) -> str:
        """The scenario's name."""
    def to_json(self) -> str:
        """The scenario as pretty JSON text; ``from_json`` reads it back exactly."""
    def __eq__(self, other: object, /) -> bool: ...

@final
class Sim:
    """A live run (sim-core's ``LiveSimulation``); the run sits behind a mutex."""

    def __new__(cls, scenario: Scenario, history: int = ...) -> Sim:
        """Starts ``scenario``, keeping its newest ``history`` sample rows (default 100,000)."""
    def advance(self, t_secs: float) -> str:
        """Runs to simulated time ``t_secs`` (s) with the interpreter released; the status."""
    def advance_by(self, span_secs: float) -> str:
        """Runs ``span_secs`` (s) further; the status."""
    def set(self, change: str) -> dict[str, Any]:
        """Applies a live change (JSON text: ``gamma_s_deg``, ``gamma_s_ramp_secs``, ``f_d_n``,
        ``kv``, ``sensor_error_deg``); the law's parameters after it."""
    def parameters(self) -> dict[str, Any]:
        """The law's parameters now."""
    def reset(self) -> None:
        """Back to the scenario's start."""
    @property
    def status(self) -> str:
        """``running``, ``finished`` or the stop reason."""
    @property
    def time_secs(self) -> float:
        """Simulated time now (s)."""
    @property
    def sample_count(self) -> int:
        """Samples made so far."""
    @property
    def trajectory_hash(self) -> str:
        """Hash of every sample so far, 16 hex digits."""
    def samples_since(self, k: int) -> tuple[int, dict[str, Any]]:
        """``(first, columns)``: the kept rows from sample ``k`` on, key → float64 array."""

def presets() -> list[str]:
    """The names of the built-in scenarios."""

def preset_json(name: str) -> str:
    """Preset ``name``'s scenario file as pretty JSON text (``KeyError`` if unknown)."""

def scenario_schema() -> dict[str, Any]:
    """The JSON Schema (2020-12) of a scenario file."""

def sweep_schema() -> dict[str, Any]:
    """The JSON Schema (2020-12) of a sweep file."""

def columns(scenario: Optional[Scenario] = None) -> dict[str, Any]:
    """The column table document of ``scenario``'s hand (default: the paper's)."""

def run(scenario: Scenario) -> dict[str, Any]:
    """Runs ``scenario`` to its end with the interpreter released. Returns ``name``, ``keys``
    (sample columns in table order), ``samples`` (key → 1-D float64 array, SI units),
    ``summary`` (the dict of ``grasplab run --json``) and ``trajectory_hash`` (16 hex
    digits)."""

def equilibrium(scenario: Scenario) -> dict[str, Any]:
    """The predicted resting state of the shaping controller: ``final``, ``equilibrium``,
    ``solver`` (``POST /api/v1/equilibrium``'s document)."""

def sweep(
    text: str, workers: Optional[int] = None, shard: Optional[tuple[int, int]] = None
) -> dict[str, Any]:
    """Runs the sweep file ``text`` (or shard ``(K, N)``) on ``workers`` threads with the
    interpreter released. Returns ``keys`` (the CSV header) and ``columns`` (key → int64 or
    float64 array, or list for ``status``, ``error`` and non-numeric parameters)."""
