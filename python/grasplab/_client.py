"""``Client``: a ``grasplab serve`` over REST with the standard library only (urllib): submit
runs and sweeps as jobs, wait for them with progress (polling), fetch their results as the
local API's types (a ``Run``; a sweep's columns)."""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.parse
import urllib.request
from typing import Any, Callable

import numpy as np

from . import _grasplab, _inputs
from ._run import Run
from ._table import sweep_table

Progress = Callable[[dict[str, Any]], None]

# Sweep columns that are whole numbers (the rest of the numeric ones are float64).
_COUNT_COLUMNS = ("index", "warnings")
_TEXT_COLUMNS = ("status", "error")


class ClientError(Exception):
    """A request the service refused: ``status`` (HTTP), ``code`` and ``field`` of its
    ``{"error": {code, message, field}}`` body."""

    def __init__(self, status: int, code: str, message: str, field: str | None) -> None:
        super().__init__(f"{status} {code}: {message}")
        self.status, self.code, self.field = status, code, field


class Client:
    """A ``grasplab serve`` at ``url`` (e.g. ``http://127.0.0.1:8080``); ``token`` for a server
    started with ``--token`` (writes need it)."""

    def __init__(self, url: str, token: str | None = None, timeout_secs: float = 30.0) -> None:
        self.url = url.rstrip("/")
        self.token = token
        self.timeout_secs = timeout_secs

    def _request(
        self, method: str, path: str, body: Any = None, idempotency_key: str | None = None
    ) -> Any:
        data = None if body is None else json.dumps(body).encode("utf-8")
        request = urllib.request.Request(f"{self.url}/api/v1{path}", data=data, method=method)
        if data is not None:
            request.add_header("Content-Type", "application/json")
        if self.token is not None:
            request.add_header("Authorization", f"Bearer {self.token}")
        if idempotency_key is not None:
            request.add_header("Idempotency-Key", idempotency_key)
        try:
            with urllib.request.urlopen(request, timeout=self.timeout_secs) as response:
                text = response.read()
                return json.loads(text) if text else None
        except urllib.error.HTTPError as e:
            raise _refusal(e) from None

    def presets(self) -> list[dict[str, Any]]:
        """The server's presets (name, description, href)."""
        return self._request("GET", "/presets")

    def submit(self, scenario: _inputs.ScenarioLike, idempotency_key: str | None = None) -> str:
        """Submits a run of ``scenario`` (a preset's name is sent as such); its job id.

        With ``idempotency_key`` (1 to 200 visible ASCII characters), submitting again with
        the same key (e.g. a retry after a lost connection) returns the first job's id instead
        of queuing a second job; the same key with another scenario is refused (409)."""
        body = _scenario_body(scenario)
        return self._request("POST", "/jobs", body, idempotency_key)["id"]

    def submit_sweep(self, sweep: _inputs.SweepLike, idempotency_key: str | None = None) -> str:
        """Submits a sweep file (a path, a dict or JSON text); its job id (``idempotency_key``
        as for ``submit``)."""
        body = {"sweep": json.loads(_inputs.sweep_text(sweep))}
        return self._request("POST", "/jobs", body, idempotency_key)["id"]

    def jobs(self, state: str | None = None) -> list[dict[str, Any]]:
        """Every job on the server, oldest first, optionally of one ``state`` (``queued``,
        ``running``, ``succeeded``, ``failed`` or ``canceled``), read page by page."""
        found: list[dict[str, Any]] = []
        after: str | None = None
        while True:
            query = {"limit": "1000"}
            if state is not None:
                query["state"] = state
            if after is not None:
                query["after"] = after
            page = self._request("GET", f"/jobs?{urllib.parse.urlencode(query)}")
            found.extend(page["jobs"])
            after = page.get("next")
            if after is None:
                return found

    def cancel(self, job_id: str) -> dict[str, Any]:
        """Cancels a queued or running job; the canceled job (``ClientError`` 409 when it had
        already finished)."""
        return self._request("POST", f"/jobs/{job_id}/cancel")

    def delete(self, job_id: str) -> None:
        """Deletes a finished job and its results (``ClientError`` 409 for a job still queued
        or running: cancel it first)."""
        self._request("DELETE", f"/jobs/{job_id}")

    def job(self, job_id: str) -> dict[str, Any]:
        """The job as the API shows it (``state``, ``progress``, ``error``, …)."""
        return self._request("GET", f"/jobs/{job_id}")

    def wait(
        self,
        job_id: str,
        progress: Progress | None = None,
        poll_secs: float = 0.2,
        timeout_secs: float | None = None,
    ) -> dict[str, Any]:
        """Polls the job until it succeeds (returned), calling ``progress(job)`` each time;
        ``RuntimeError`` if it failed or was canceled, ``TimeoutError`` after
        ``timeout_secs``."""
        deadline = None if timeout_secs is None else time.monotonic() + timeout_secs
        while True:
            job = self.job(job_id)
            if progress is not None:
                progress(job)
            if job["state"] == "succeeded":
                return job
            if job["state"] in ("failed", "canceled"):
                raise RuntimeError(f"job {job_id} {job['state']}: {job.get('error')}")
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"job {job_id} still {job['state']}")
            time.sleep(poll_secs)

    def result(self, job_id: str) -> Run:
        """A succeeded run job's results as a ``Run`` (summary, samples, hash)."""
        summary = self._request("GET", f"/jobs/{job_id}/summary")
        table = self._request("GET", f"/jobs/{job_id}/samples.json")
        rows = np.asarray(table["rows"], dtype=np.float64).reshape(-1, len(table["columns"]))
        samples = {key: np.ascontiguousarray(rows[:, i]) for i, key in enumerate(table["columns"])}
        return Run(summary["scenario"], samples, summary, summary["trajectory_hash"])

    def sweep_result(self, job_id: str, frame: bool | None = None) -> Any:
        """A succeeded sweep job's rows as ``grasplab.sweep`` gives them (a DataFrame when
        pandas is there, else a dict of columns; ``frame`` as for ``grasplab.sweep``)."""
        table = self._request("GET", f"/jobs/{job_id}/samples.json")
        columns = {
            key: _column(key, [row[i] for row in table["rows"]])
            for i, key in enumerate(table["columns"])
        }
        return sweep_table(columns, frame)

    def run(
        self,
        scenario: _inputs.ScenarioLike,
        progress: Progress | None = None,
        idempotency_key: str | None = None,
    ) -> Run:
        """Submit, wait, fetch: ``grasplab.run`` on the server."""
        job_id = self.submit(scenario, idempotency_key)
        self.wait(job_id, progress)
        return self.result(job_id)

    def sweep(
        self,
        sweep: _inputs.SweepLike,
        progress: Progress | None = None,
        idempotency_key: str | None = None,
        frame: bool | None = None,
    ) -> Any:
        """Submit, wait, fetch: ``grasplab.sweep`` on the server."""
        job_id = self.submit_sweep(sweep, idempotency_key)
        self.wait(job_id, progress)
        return self.sweep_result(job_id, frame)


def _scenario_body(scenario: _inputs.ScenarioLike) -> dict[str, Any]:
    if isinstance(scenario, str) and scenario in _grasplab.presets():
        return {"preset": scenario}
    return {"scenario": json.loads(_inputs.scenario(scenario).to_json())}


def _column(key: str, values: list[Any]) -> Any:
    if key in _TEXT_COLUMNS:
        return values
    if key in _COUNT_COLUMNS:
        return np.asarray(values, dtype=np.int64)
    if all(v is None or isinstance(v, (int, float)) for v in values):
        return np.asarray([np.nan if v is None else v for v in values], dtype=np.float64)
    return values


def _refusal(e: urllib.error.HTTPError) -> Exception:
    try:
        error = json.loads(e.read())["error"]
    except (ValueError, KeyError, TypeError):
        return ClientError(e.code, "http", str(e), None)
    if e.code == 422 and error.get("field"):
        refused = _grasplab.ScenarioError(f"{error['field']}: {error['message']}")
        refused.field, refused.reason = error["field"], error["message"]
        return refused
    return ClientError(e.code, error.get("code", "http"), error.get("message", ""), error.get("field"))
