#!/usr/bin/env bash
# The Python package's tests (python/tests, pytest) against the INSTALLED package, then the
# notebook examples/paper.ipynb executed headless: a venv in target/python-venv (pytest, numpy,
# pandas, nbclient, ipykernel, matplotlib installed once), `pip install ./python` into it
# (maturin builds the extension with cargo in this workspace's target/, so the release build
# of sim-core is reused), and the grasplab binary the parity tests compare with
# ($GRASPLAB_BIN, default target/release/grasplab, built here if missing).
# Usage: scripts/test-python.sh [PYTEST ARGS...]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
if [ ! -x "$venv/bin/pytest" ] || [ ! -e "$venv/.notebook-packages" ]; then
  rm -rf "$venv"
  if ! python3 -m venv "$venv"; then
    rm -rf "$venv"
    scripts/apt-install.sh "the Python package's venv" python3-venv
    python3 -m venv "$venv"
  fi
  "$venv/bin/pip" install --quiet --disable-pip-version-check pytest numpy pandas \
    nbclient ipykernel matplotlib
  touch "$venv/.notebook-packages"
fi
# --no-deps: numpy is there already; --force-reinstall: this tree's build, never a cached one.
"$venv/bin/pip" install --quiet --disable-pip-version-check --no-deps --force-reinstall ./python
export GRASPLAB_BIN="${GRASPLAB_BIN:-$PWD/target/release/grasplab}"
[ -x "$GRASPLAB_BIN" ] || cargo build --release --locked -p grasplab
export GRASPLAB_REPO="$PWD"
# From an empty folder with importlib imports: `import grasplab` can only find the installed
# package, never python/grasplab/ (tests/test_install.py checks it).
mkdir -p target/python-tests
cd target/python-tests
"../../$venv/bin/pytest" --import-mode=importlib -p no:cacheprovider -q \
  "$GRASPLAB_REPO/python/tests" "$@"
# The notebook, in the venv's kernel (its own assertions: the swept final φ0 against the
# predicted equilibrium); matplotlib without a display.
MPLBACKEND=Agg "../../$venv/bin/python" "$GRASPLAB_REPO/scripts/run-notebook.py" \
  "$GRASPLAB_REPO/examples/paper.ipynb"
