#!/usr/bin/env bash
# The API contract (issue 14): Schemathesis (PyPI schemathesis 4.32.5, in target/schemathesis-venv,
# created when missing) runs every check (`st run --checks all`: examples, coverage, fuzzing and the
# stateful phase, which follows the document's links) against a real `grasplab serve` on a free
# loopback port with a token, with a fixed seed and a bounded number of examples, and fails on any
# failure. schemathesis.toml at the repository root holds what Schemathesis is told beyond its
# defaults (and why). Uses target/release/grasplab (built by the release tests before this step of
# scripts/test.sh; built here when missing).
#
# Usage: scripts/test-contract.sh [extra `st run` arguments, e.g. --max-examples 5]
set -euo pipefail
cd "$(dirname "$0")/.."

venv=target/schemathesis-venv
if [ ! -x "$venv/bin/st" ]; then
  if ! python3 -m venv "$venv"; then
    rm -rf "$venv"
    scripts/apt-install.sh "Schemathesis's venv" python3-venv
    python3 -m venv "$venv"
  fi
  "$venv/bin/pip" install --quiet --disable-pip-version-check schemathesis==4.32.5
fi

bin=target/release/grasplab
[ -x "$bin" ] || cargo build --release --locked -p grasplab

dir=$(mktemp -d)
pid=
stop() {
  if [ -n "$pid" ]; then
    kill -TERM "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  fi
  rm -rf "$dir"
}
trap stop EXIT

token=$(od -An -N16 -tx1 /dev/urandom | tr -d ' \n')
# Runs of at most 10 simulated seconds: the presets (5 to 8 s, about 0.1 s of CPU each) are accepted,
# so that the stateful phase follows the links from the jobs it creates.
RUST_LOG=warn "$bin" serve --addr 127.0.0.1:0 --data-dir "$dir/data" --token "$token" \
  --max-duration-secs 10 --workers 1 --web-dir web >"$dir/out" 2>"$dir/log" &
pid=$!
url=
for _ in $(seq 1 300); do
  url=$(grep -o 'http://[^ ]*' "$dir/out" 2>/dev/null | head -n 1 || true)
  [ -n "$url" ] && break
  kill -0 "$pid" 2>/dev/null || { cat "$dir/log" >&2; echo "grasplab serve exited" >&2; exit 1; }
  sleep 0.1
done
[ -n "$url" ] || { echo "grasplab serve printed no URL" >&2; exit 1; }
url=${url%/}

start=$(date +%s)
status=0
GRASPLAB_CONTRACT_TOKEN="$token" "$venv/bin/st" run "$url/api/v1/openapi.json" \
  --checks all --seed 14 --max-examples 25 --workers 1 --no-color \
  --generation-database none --report-dir "$dir/report" "$@" || status=$?
echo "schemathesis: exit status $status after $(($(date +%s) - start)) s"
if [ "$status" -ne 0 ]; then
  echo "--- the server's log (last 50 lines) ---" >&2
  tail -n 50 "$dir/log" >&2
fi
exit "$status"
