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

if [ -d tests/python ]; then
    if [ ! -x .venv/bin/python ]; then
        echo "== creating .venv"
        python3 -m venv .venv
    fi
    echo "== installing Python test requirements into .venv"
    .venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.txt
fi

echo "== cargo build --release (packs the FMUs and PedalOnBench.ssp into target/fmu)"
cargo build --release --locked

echo "== Rust tests"
cargo test --release --locked

if [ -d tests/python ]; then
    echo "== Python tests (fmpy)"
    .venv/bin/python -m pytest -q tests/python
fi
echo "== all tests passed"
