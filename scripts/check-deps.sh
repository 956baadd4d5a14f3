#!/usr/bin/env bash
# The dependency rule of ARCHITECTURE.md: sim-core, grasplab-outputs (the run record, summary,
# samples CSV and sweep rows, on top of sim-core) and grasplab-import (the shape importer:
# sim-core and usvg) depend on no async runtime, web framework, wasm
# binding or I/O crate; the Python extension (grasplab-python) depends on sim-core and
# grasplab-outputs, never on the server, the figures, the importer, the wasm bindings or a runtime (PyO3,
# numpy and rayon are its own). Fails listing the offending crates of each.
set -euo pipefail
cd "$(dirname "$0")/.."
forbidden='^(rerun|re_[a-z_]+|tokio|axum|hyper|tower|mio|wasm-bindgen|js-sys|web-sys|reqwest|async-std|futures|rayon|crossbeam|indicatif|rusqlite|sqlx|plotters|std-fs)( |$)'
status=0
for package in sim-core grasplab-outputs grasplab-import; do
  deps=$(cargo tree -p "$package" -e normal,build --prefix none --locked | sed 's/ (\*)$//' | sort -u)
  bad=$(printf '%s\n' "$deps" | grep -E "$forbidden" || true)
  if [ -n "$bad" ]; then
    echo "$package must stay pure, but depends on:" >&2
    printf '  %s\n' "$bad" >&2
    status=1
    continue
  fi
  echo "$package dependencies:"
  printf '  %s\n' "$deps"
done
python_forbidden='^(grasplab|grasplab-figures|grasplab-import|grasplab-wasm|rerun|re_[a-z_]+|tokio|axum|hyper|tower|mio|wasm-bindgen|js-sys|web-sys|reqwest|async-std|futures|indicatif|rusqlite|sqlx|plotters)( |$)'
deps=$(cargo tree -p grasplab-python -e normal,build --prefix none --locked | sed 's/ (\*)$//' | sort -u)
bad=$(printf '%s\n' "$deps" | grep -E "$python_forbidden" || true)
if [ -n "$bad" ]; then
  echo "grasplab-python may depend on sim-core and grasplab-outputs only, but depends on:" >&2
  printf '  %s\n' "$bad" >&2
  status=1
else
  echo "grasplab-python's grasplab crates:"
  printf '%s\n' "$deps" | grep -E '^(sim-core|grasplab)' | sed 's/^/  /'
fi
exit "$status"
