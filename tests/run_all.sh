#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: installs what the tests
# need (the Debian packages of .ci/system-packages.sh, a project-local
# Python virtual environment with fmpy and pytest), builds the FMU, runs the
# Rust tests and the Python tests. Fails when any test fails.
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian packages (libclang-dev for the fmi crate's bindgen, ...): one helper,
# shared with .ci/run, detects each by what is really loaded.
# shellcheck source=../.ci/system-packages.sh
source .ci/system-packages.sh
ensure_system_packages

# The Python environment is set up beside the build (pip mostly waits on
# the package index and unpacks, the build keeps both cores busy); its log is
# shown only if it fails.
python_env() {
    if [ ! -x .venv/bin/python ]; then
        python3 -m venv .venv
    fi
    .venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.txt
}
if [ -d tests/python ]; then
    echo "== creating .venv and installing tests/python/requirements.txt into it (in the background)"
    mkdir -p target
    python_env > target/python-env.log 2>&1 &
    python_env_pid=$!
fi

echo "== cargo build --release (packs the FMUs and PedalOnBench.ssp into target/fmu)"
cargo build --release --locked

if [ -d tests/python ]; then
    if ! wait "$python_env_pid"; then
        cat target/python-env.log >&2
        echo "error: setting up .venv failed (log above, also in target/python-env.log)" >&2
        exit 1
    fi
    echo "== .venv ready"
fi

echo "== Rust tests"
cargo test --release --locked

if [ -d tests/python ]; then
    echo "== Python tests (fmpy)"
    .venv/bin/python -m pytest -q tests/python
fi
echo "== all tests passed"
