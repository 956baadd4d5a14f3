#!/usr/bin/env bash
# The Python package's tests (python/tests, pytest) against the INSTALLED package, then the
# notebook examples/paper.ipynb executed headless, the types checked (mypy --strict over the
# package, mypy's stubtest of the native module against its .pyi) and the API reference built
# from the docstrings (pdoc, into target/python-api/): a venv in target/python-venv (pytest,
# numpy, pandas, nbclient, ipykernel, matplotlib, pdoc, mypy installed once), `pip install
# ./python` into it (maturin builds the extension with cargo in this workspace's target/, so the
# release build of sim-core is reused), and the grasplab binary the parity tests compare with
# ($GRASPLAB_BIN, default target/release/grasplab, built here if missing).
# Usage: scripts/test-python.sh [PYTEST ARGS...]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
if [ ! -x "$venv/bin/pytest" ] || [ ! -e "$venv/.test-packages-3" ]; then
  rm -rf "$venv"
  if ! python3 -m venv "$venv"; then
    rm -rf "$venv"
    scripts/apt-install.sh "the Python package's venv" python3-venv
    python3 -m venv "$venv"
  fi
  "$venv/bin/pip" install --quiet --disable-pip-version-check pytest numpy pandas \
    nbclient ipykernel matplotlib pdoc mypy
  touch "$venv/.test-packages-3"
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
# The types: the package's annotations (strict), and the stubs against the built module.
"../../$venv/bin/python" -m mypy --config-file "$GRASPLAB_REPO/python/pyproject.toml" -p grasplab
"../../$venv/bin/python" -m mypy.stubtest grasplab._grasplab
# The API reference from the installed package's docstrings (and the native module's stubs);
# every public name must have its entry.
rm -rf ../python-api
"../../$venv/bin/pdoc" grasplab -o ../python-api
for name in $("../../$venv/bin/python" -c 'import grasplab; print(*grasplab.__all__)'); do
  case "$name" in __*) continue ;; esac
  grep -q "id=\"$name\"" ../python-api/grasplab.html || {
    echo "target/python-api/grasplab.html has no entry for grasplab.$name" >&2
    exit 1
  }
done
echo "API reference: target/python-api/grasplab.html"
