#!/usr/bin/env bash
# Fails when `cargo test` would compile the library a second time: when a
# crate the normal build shares with the test build gets other features from
# the dev-dependencies than `cargo build` gives it. The fix is Cargo.toml's
# feature `test-build-features`.
set -euo pipefail
cd "$(dirname "$0")/.."
tree() { cargo tree --locked --prefix none -f '{p} [{f}]' -e "$@" | sed 's/ (\*)$//' | sort -u; }
normal=$(tree normal,build)
with_dev=$(tree normal,build,dev)
# The test build's features of the crates the normal build has too.
shared=$(awk -F' \\[' 'NR == FNR { built[$1] = 1; next } $1 in built' \
    <(echo "$normal") <(echo "$with_dev"))
if ! drift=$(diff <(echo "$normal") <(echo "$shared")); then
    echo "the test build gives shared crates other features (< cargo build, > cargo test):" >&2
    echo "$drift" >&2
    echo "switch the '>' features on in Cargo.toml too (its feature test-build-features)" >&2
    exit 1
fi
# The same for the Python package's wheel (crates/mrpedal-py, pyo3 beside the core).
wheel=$(tree normal,build -p mrpedal-py)
shared=$(awk -F' \\[' 'NR == FNR { built[$1] = 1; next } $1 in built' \
    <(echo "$normal") <(echo "$wheel"))
if ! drift=$(diff <(echo "$normal") <(echo "$shared")); then
    echo "the wheel build gives shared crates other features (< cargo build, > crates/mrpedal-py):" >&2
    echo "$drift" >&2
    echo "switch the '>' features on in Cargo.toml too (its feature test-build-features)" >&2
    exit 1
fi
echo "cargo build, cargo test and the wheel share one build of the library"
