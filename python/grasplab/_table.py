"""A sweep's rows as the caller asked for them: a ``pandas.DataFrame`` when pandas is there (or
``frame=True``), else the columns as a dict of arrays (or ``frame=False``). One place, so the
local ``grasplab.sweep`` and ``Client.sweep`` give the same type."""

from __future__ import annotations

from typing import Any


def sweep_table(columns: dict[str, Any], frame: bool | None) -> Any:
    """``columns`` (the CLI's CSV column by column) as a DataFrame or as they are."""
    if frame is False:
        return columns
    try:
        import pandas
    except ImportError as e:
        if frame is None:
            return columns
        raise ImportError(
            "frame=True needs pandas, which is not installed: pip install pandas "
            "(or pass frame=False for a dict of arrays)"
        ) from e
    return pandas.DataFrame(columns, copy=False)
