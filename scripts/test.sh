#!/usr/bin/env bash
# The test command of the README: installs what a fresh machine lacks, then runs every check
# that CI runs (formatting, lints, docs, the dependency rule, the wasm builds, the playground
# files, the tests, the browser tests, the cluster examples on a Slurm cluster of their own, the
# Python package's tests against its installed build).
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

step "dependency rule: sim-core, grasplab-outputs and grasplab-import are pure"
scripts/check-deps.sh

step "sim-core, grasplab-outputs and grasplab-import build for wasm32-unknown-unknown"
cargo build -p sim-core -p grasplab-outputs -p grasplab-import --target wasm32-unknown-unknown --release --locked
cargo clippy -p sim-core -p grasplab-outputs -p grasplab-import -p grasplab-wasm --target wasm32-unknown-unknown --locked -- -D warnings

step "system packages for the browser tests (chromium; node and npm come with build-web.sh)"
command -v chromium >/dev/null ||
  scripts/apt-install.sh "the browser tests" chromium chromium-driver

step "system packages for the Slurm example's test (slurm-wlm, munge; tests/cluster.rs)"
{ command -v slurmctld && command -v slurmd && command -v munged; } >/dev/null ||
  scripts/apt-install.sh "the Slurm example's test" slurm-wlm munge

step "system packages for the PostgreSQL store's tests (postgresql, openssl; tests/store.rs and tests/postgres_tls.rs start their own cluster)"
compgen -G '/usr/lib/postgresql/*/bin/initdb' >/dev/null ||
  scripts/apt-install.sh "the PostgreSQL store's tests" postgresql
command -v openssl >/dev/null ||
  scripts/apt-install.sh "the PostgreSQL TLS test's certificates" openssl

step "system packages for the replicas' test (nginx; tests/deployment.rs starts its own, deploy/nginx.conf)"
command -v nginx >/dev/null || [ -x /usr/sbin/nginx ] ||
  scripts/apt-install.sh "the replicas' test" nginx

step "the Kubernetes manifests' validator (pip install kubernetes-validate into target/cluster-venv)"
scripts/test-cluster.sh venv

step "playground files: web/pkg (wasm) and web/vendor (npm ci)"
scripts/build-web.sh

step "web modules parse (node --check)"
shopt -s nullglob
for f in web/*.js tests/browser/*.mjs tests/wasm/*.mjs; do node --check "$f"; done
shopt -u nullglob

step "tests (with the wasm/native parity, the browser tests in chromium, the cluster examples and PostgreSQL)"
GRASPLAB_REQUIRE_WASM=1 GRASPLAB_REQUIRE_BROWSER=1 GRASPLAB_REQUIRE_SLURM=1 \
  GRASPLAB_REQUIRE_KUBERNETES_VALIDATE=1 GRASPLAB_REQUIRE_POSTGRES=1 GRASPLAB_REQUIRE_NGINX=1 \
  cargo test --workspace --locked --release

step "the step's instruction budget (valgrind's callgrind, every preset; scripts/bench-callgrind.sh)"
# After the release tests: it counts their target/release/grasplab.
command -v valgrind >/dev/null ||
  scripts/apt-install.sh "the step's instruction budget" valgrind
scripts/bench-callgrind.sh

step "unit tests in debug (overflow checks on), without debug info"
# Release builds wrap on overflow; the debug profile panics, so an overflow in the crates' own
# code fails here (e.g. sim-core's `SampleHistory` at the largest capacities). Unit tests only:
# the physics end-to-end tests are slow in debug and run in release above.
CARGO_PROFILE_DEV_DEBUG=0 cargo test --workspace --locked --lib --bins
# …and the wasm bindings' readers at their largest arguments (a short run each).
CARGO_PROFILE_DEV_DEBUG=0 cargo test -p grasplab-wasm --locked --test parity -- \
  readers_have_the_documented_layouts the_largest_counts_do_not_overflow

step "the API contract (Schemathesis in target/schemathesis-venv against a real grasplab serve)"
# After the release tests: it uses their target/release/grasplab.
scripts/test-contract.sh

step "the Python package (pip install ./python into target/python-venv; pytest against it)"
# After the release tests: maturin's release build reuses their sim-core and grasplab-outputs,
# and the parity tests compare with their target/release/grasplab.
scripts/test-python.sh

# --- the rerun feature (issue 6; docs/rerun.md) --------------------------------------------
# Built once, in debug without debug info (the SDK is about 250 more crates; never in release
# here; clippy keeps the default profile, so it reuses the workspace's check of the rest). The
# pinned PyPI wheel's `rerun` verifies the recordings and is the live viewer of tests/rerun.rs;
# tests/browser/rerun.test.mjs runs again with this binary, so that it opens a job's recording
# in the embedded viewer.
step "rerun feature: the pinned rerun CLI (pip install rerun-sdk==0.33.0 into target/rerun-venv)"
if [ ! -x target/rerun-venv/bin/rerun ]; then
  if ! python3 -m venv target/rerun-venv; then
    rm -rf target/rerun-venv
    scripts/apt-install.sh "the rerun CLI's venv" python3-venv
    python3 -m venv target/rerun-venv
  fi
  target/rerun-venv/bin/pip install --quiet --disable-pip-version-check rerun-sdk==0.33.0
fi

step "rerun feature: clippy, the recording tests and the browser tests (debug)"
# The `parquet` feature (the same arrow stack) is built and tested in the same build.
cargo clippy -p grasplab --features rerun,parquet --all-targets --locked -- -D warnings
GRASPLAB_REQUIRE_RERUN_CLI=1 GRASPLAB_REQUIRE_BROWSER=1 GRASPLAB_BROWSER_TESTS=rerun \
  CARGO_PROFILE_DEV_DEBUG=0 cargo test -p grasplab --features rerun,parquet --locked --lib \
  --test rerun --test browser --test sweeps
# --- end of the rerun feature ---------------------------------------------------------------
