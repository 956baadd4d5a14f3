#!/usr/bin/env bash
# The README's run command: builds the playground's files (scripts/build-web.sh), then runs
# `grasplab serve` from the repository root (it serves ./web). Arguments go to `grasplab serve`
# (e.g. --addr 0.0.0.0:8080, --data-dir DIR, --workers N; see `grasplab serve --help`).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build-web.sh
exec cargo run --release --locked -p grasplab -- serve "$@"
