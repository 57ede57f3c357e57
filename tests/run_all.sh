#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: installs what the tests
# need (Debian's libclang-dev for the `fmi` crate's bindgen, a project-local
# Python virtual environment with fmpy and pytest), builds the FMU, runs the
# Rust tests and the Python tests. Fails when any test fails.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! ls /usr/lib/llvm-*/lib/libclang*.so* >/dev/null 2>&1; then
    echo "== installing libclang-dev (bindgen of the fmi crate needs it)"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libclang-dev >/dev/null
fi

if [ -d tests/python ]; then
    if [ ! -x .venv/bin/python ]; then
        echo "== creating .venv"
        python3 -m venv .venv
    fi
    echo "== installing Python test requirements into .venv"
    .venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.txt
fi

echo "== cargo build --release (packs target/fmu/MRBrakePedal.fmu)"
cargo build --release --locked

echo "== Rust tests"
cargo test --release --locked

if [ -d tests/python ]; then
    echo "== Python tests (fmpy)"
    .venv/bin/python -m pytest -q tests/python
fi
echo "== all tests passed"
