"""``Run``: one run's samples (NumPy arrays keyed by the column table), its summary (the dict
of ``grasplab run --json``), its health events and trajectory hash. Plain data: it pickles."""

from __future__ import annotations

from typing import Any

import numpy as np


class Run:
    """A scenario run to its end (``grasplab.run``).

    Attributes:
        name: the scenario's name.
        samples: column key → 1-D ``float64`` array, one value per sample, in the column
            table's order and SI units (the keys say the unit: ``phi0_rad``, ``f_1_n``, …).
        summary: the dict ``grasplab run --json`` prints, key for key and value for value.
        events: the health events (``summary["events"]``): kind, finger, corner, time_secs,
            action.
        trajectory_hash: sim-core's hash of every sample, 16 hex digits (the CLI's).
    """

    __slots__ = ("name", "samples", "summary", "trajectory_hash")

    def __init__(
        self,
        name: str,
        samples: dict[str, np.ndarray],
        summary: dict[str, Any],
        trajectory_hash: str | None,
    ) -> None:
        self.name = name
        self.samples = samples
        self.summary = summary
        self.trajectory_hash = trajectory_hash

    @property
    def events(self) -> list[dict[str, Any]]:
        """The health events in time order, as in the summary."""
        return self.summary["events"]

    @property
    def status(self) -> str:
        """``finished``, or the kind of the event that stopped the run."""
        return self.summary["status"]

    def __len__(self) -> int:
        """The number of samples."""
        return self.summary["samples"]

    def to_pandas(self) -> Any:
        """The samples as a ``pandas.DataFrame``, one column per key (pandas is optional)."""
        try:
            import pandas
        except ImportError as e:
            raise ImportError(
                "Run.to_pandas() needs pandas, which is not installed: "
                "pip install pandas (or grasplab[pandas])"
            ) from e
        return pandas.DataFrame(self.samples, copy=False)

    def __getstate__(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__slots__}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k in self.__slots__:
            setattr(self, k, state[k])

    def __repr__(self) -> str:
        return (
            f"Run({self.name!r}, status={self.status!r}, samples={len(self)}, "
            f"trajectory_hash={self.trajectory_hash!r})"
        )
