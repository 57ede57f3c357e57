#!/usr/bin/env bash
# Fails when `cargo test` or the Python package's wheel would compile the
# library a second time: when a crate the normal build shares with them gets
# other features than `cargo build` gives it. The fix is Cargo.toml's
# feature `test-build-features`.
set -euo pipefail
cd "$(dirname "$0")/.."
tree() { cargo tree --locked --prefix none -f '{p} [{f}]' -e "$@" | sed 's/ (\*)$//' | sort -u; }
normal=$(tree normal,build)

# same_features WHAT TREE: TREE's features of the crates the normal build has too must be the normal build's.
same_features() {
    local shared drift
    shared=$(awk -F' \\[' 'NR == FNR { built[$1] = 1; next } $1 in built' \
        <(echo "$normal") <(echo "$2"))
    if ! drift=$(diff <(echo "$normal") <(echo "$shared")); then
        echo "$1 gives shared crates other features (< cargo build, > $1):" >&2
        echo "$drift" >&2
        echo "switch the '>' features on in Cargo.toml too (its feature test-build-features)" >&2
        exit 1
    fi
}
same_features "cargo test" "$(tree normal,build,dev)"
# The wheel: crates/mrpedal-py, pyo3 beside the core.
same_features "the wheel build" "$(tree normal,build -p mrpedal-py)"
echo "cargo build, cargo test and the wheel share one build of the library"
