"""What the API accepts as a scenario or a sweep: a loaded ``Scenario``, a path to a JSON
file, a ``dict`` (the file's contents), JSON text, or (scenarios only) a preset's name."""

from __future__ import annotations

import json
import os
from typing import Any, Union

from . import _grasplab

ScenarioLike = Union["_grasplab.Scenario", str, "os.PathLike[str]", "dict[str, Any]"]
SweepLike = Union[str, "os.PathLike[str]", "dict[str, Any]"]


def _text(source: Any, what: str) -> str | None:
    """JSON text of ``source`` given as a dict, a path or JSON text; None for a plain name."""
    if isinstance(source, dict):
        return json.dumps(source)
    if isinstance(source, os.PathLike):
        with open(source, encoding="utf-8") as f:
            return f.read()
    if isinstance(source, str):
        if source.lstrip().startswith("{"):
            return source
        if os.path.isfile(source):
            with open(source, encoding="utf-8") as f:
                return f.read()
        return None
    raise TypeError(
        f"a {what} is a path, a dict or JSON text, not {type(source).__name__}"
    )


def scenario(source: ScenarioLike) -> _grasplab.Scenario:
    """``source`` as a validated ``Scenario`` (see ``grasplab.load_scenario``)."""
    if isinstance(source, _grasplab.Scenario):
        return source
    text = _text(source, "scenario")
    if text is not None:
        return _grasplab.Scenario.from_json(text)
    assert isinstance(source, str)
    if source in _grasplab.presets():
        return _grasplab.Scenario.preset(source)
    raise FileNotFoundError(
        f"{source}: no such file, and no preset of that name "
        f"(presets: {', '.join(_grasplab.presets())})"
    )


def sweep_text(source: SweepLike) -> str:
    """JSON text of a sweep file given as a path, a dict or JSON text."""
    text = _text(source, "sweep")
    if text is None:
        raise FileNotFoundError(f"{source}: no such sweep file")
    return text
