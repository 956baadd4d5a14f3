#!/usr/bin/env bash
# The test command of the README: installs what a fresh machine lacks, then runs every check
# that CI runs (formatting, lints, docs, the dependency rule, the wasm builds, the tests).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "toolchain components and targets"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
rustup target add wasm32-unknown-unknown >/dev/null

step "cargo fmt --check"
cargo fmt --all --check

step "cargo clippy (all targets, -D warnings)"
cargo clippy --workspace --all-targets --locked -- -D warnings

step "cargo doc (-D warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

step "dependency rule: sim-core is pure"
scripts/check-deps.sh

step "sim-core builds for wasm32-unknown-unknown"
cargo build -p sim-core --target wasm32-unknown-unknown --release --locked
cargo clippy -p sim-core -p grasplab-wasm --target wasm32-unknown-unknown --locked -- -D warnings

step "wasm package (web/pkg) for the parity test"
scripts/build-wasm.sh

step "tests (with the wasm/native parity: wasm/tests/parity.rs runs tests/wasm/parity.mjs)"
GRASPLAB_REQUIRE_WASM=1 cargo test --workspace --locked --release
