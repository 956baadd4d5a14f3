#!/usr/bin/env bash
# The dependency rule of ARCHITECTURE.md: sim-core and grasplab-outputs (the run record, summary,
# samples CSV and sweep rows, on top of sim-core) depend on no async runtime, web framework, wasm
# binding or I/O crate. Fails listing the offending crates of each.
set -euo pipefail
cd "$(dirname "$0")/.."
forbidden='^(rerun|re_[a-z_]+|tokio|axum|hyper|tower|mio|wasm-bindgen|js-sys|web-sys|reqwest|async-std|futures|rayon|crossbeam|indicatif|rusqlite|sqlx|plotters|std-fs)( |$)'
status=0
for package in sim-core grasplab-outputs; do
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
exit "$status"
