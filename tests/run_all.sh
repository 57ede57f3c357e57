#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: installs what the tests
# need (the Debian packages of .ci/system-packages.sh, a project-local
# Python virtual environment with fmpy and pytest), builds the FMUs, runs the
# Rust tests and the Python tests. Fails when any test fails.
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian packages (libclang-dev for the fmi crate's bindgen, ...): one helper,
# shared with .ci/run, detects each by what is really loaded.
# shellcheck source=../.ci/system-packages.sh
source .ci/system-packages.sh
ensure_system_packages
# The FMUs' cross toolchains (linux64 for glibc 2.17, win64), before the
# build: build.rs packs their binaries, tests/python/test_platforms.py runs them.
# shellcheck source=../.ci/cross/toolchains.sh
source .ci/cross/toolchains.sh
ensure_cross_toolchains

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

# One cargo invocation builds the library (and so, through build.rs, the
# FMUs and PedalOnBench.ssp in target/fmu), the tool and the test binaries:
# the test build starts while the last of the library's still link.
echo "== cargo test --release --no-run (also packs the FMUs and PedalOnBench.ssp into target/fmu)"
cargo test --release --locked --no-run

if [ -d tests/python ]; then
    if ! wait "$python_env_pid"; then
        cat target/python-env.log >&2
        echo "error: setting up .venv failed (log above, also in target/python-env.log)" >&2
        exit 1
    fi
    # The Python package mrpedal (crates/mrpedal-py): maturin (from
    # requirements.txt) builds its abi3 wheel on the library just built, so
    # only pyo3 and the bindings compile here; pip installs it into .venv.
    echo "== maturin build: the wheel of the Python package mrpedal, installed into .venv"
    rm -rf target/wheels
    .venv/bin/maturin build --release --locked -m crates/mrpedal-py/Cargo.toml --out target/wheels
    .venv/bin/pip install -q --disable-pip-version-check --force-reinstall --no-deps target/wheels/mrpedal-*.whl
    echo "== .venv ready; Python tests (fmpy, libcosimpy, ecospy, mrpedal) start beside the Rust tests"
    # Beside the Rust tests: pytest is one process, the Rust tests keep the
    # other core; its output follows theirs.
    .venv/bin/python -m pytest -q tests/python > target/pytest.log 2>&1 &
    pytest_pid=$!
fi

echo "== Rust tests"
rust_status=0
cargo test --release --locked || rust_status=$?

python_status=0
if [ -d tests/python ]; then
    wait "$pytest_pid" || python_status=$?
    echo "== Python tests (output of pytest -q tests/python)"
    cat target/pytest.log
fi
if [ "$rust_status" -ne 0 ] || [ "$python_status" -ne 0 ]; then
    echo "error: tests failed (cargo test: exit $rust_status, pytest: exit $python_status)" >&2
    exit 1
fi
echo "== all tests passed"
