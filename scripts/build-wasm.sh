#!/usr/bin/env bash
# Builds the browser package into web/pkg/ (git-ignored): the grasplab-wasm cdylib for
# wasm32-unknown-unknown in the size-tuned `wasm-release` profile, then `wasm-bindgen --target
# web`. Installs what is missing: the wasm32 target, and the wasm-bindgen CLI of exactly the
# version of the wasm-bindgen crate in Cargo.lock (built from crates.io with cargo, ~3 min the
# first time; nothing is downloaded at run time). No wasm-opt: Debian's binaryen is too old.
set -euo pipefail
cd "$(dirname "$0")/.."

out_dir=${1:-web/pkg}
version=$(awk '$0 == "name = \"wasm-bindgen\"" { getline; gsub(/"/, "", $3); print $3 }' Cargo.lock)
[ -n "$version" ] || { echo "wasm-bindgen is not in Cargo.lock" >&2; exit 1; }

rustup target add wasm32-unknown-unknown >/dev/null

if [ "$(wasm-bindgen --version 2>/dev/null || true)" != "wasm-bindgen $version" ]; then
  echo "installing wasm-bindgen-cli $version (cargo install, a few minutes)"
  # --locked first; the CLI's own lock file can name a dependency version that the registry
  # no longer serves, and then a fresh resolution is the way.
  cargo install --locked wasm-bindgen-cli --version "$version" ||
    cargo install wasm-bindgen-cli --version "$version"
fi

cargo build -p grasplab-wasm --target wasm32-unknown-unknown --profile wasm-release --locked
wasm=target/wasm32-unknown-unknown/wasm-release/grasplab_wasm.wasm
wasm-bindgen --target web --out-dir "$out_dir" "$wasm"
ls -l "$out_dir"/grasplab_wasm_bg.wasm
