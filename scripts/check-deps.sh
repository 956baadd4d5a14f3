#!/usr/bin/env bash
# The dependency rule of ARCHITECTURE.md: sim-core depends on no async runtime, web framework,
# wasm binding or I/O crate. Fails listing the offending crates.
set -euo pipefail
cd "$(dirname "$0")/.."
forbidden='^(rerun|re_[a-z_]+|tokio|axum|hyper|tower|mio|wasm-bindgen|js-sys|web-sys|reqwest|async-std|futures|rayon|crossbeam|rusqlite|sqlx|plotters|std-fs)( |$)'
deps=$(cargo tree -p sim-core -e normal,build --prefix none --locked | sed 's/ (\*)$//' | sort -u)
bad=$(printf '%s\n' "$deps" | grep -E "$forbidden" || true)
if [ -n "$bad" ]; then
  echo "sim-core must stay pure, but depends on:" >&2
  printf '  %s\n' "$bad" >&2
  exit 1
fi
echo "sim-core dependencies:"
printf '  %s\n' "$deps"
