#!/usr/bin/env bash
# The cross toolchains behind the FMUs' portable binaries, installed where
# missing and recorded for build.rs in target/cross-tools/ (CARGO_TARGET_DIR
# is honoured), which it reads on every build:
#
# - linux64 for a glibc floor of 2.17: Zig and cargo-zigbuild, binary wheels
#   from PyPI (.ci/cross/zig-requirements.txt) in a venv of their own,
#   target/cross-tools/zig; record target/cross-tools/linux64.
# - win64: Debian's second Rust (rustc-web, cargo-web, the standard
#   library's sources rust-web-src, which build.rs builds for Windows with
#   -Zbuild-std), MinGW-w64 as the linker, and wine64 to run the Windows test
#   (tests/python/test_platforms.py); record target/cross-tools/win64.
#
# Without a record build.rs packs the native linux64 binary only, and says so
# in a cargo warning. Sourced by `.ci/run` and `tests/run_all.sh` (after
# .ci/system-packages.sh, whose apt_install it uses); run directly it
# installs whatever is missing (`bash .ci/cross/toolchains.sh`).

# target/cross-tools as an absolute path (build.rs resolves CARGO_TARGET_DIR
# against the repository's root, as this does).
cross_tools_dir() {
    local root target
    root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
    target=${CARGO_TARGET_DIR:-target}
    case "$target" in
        /*) ;;
        *) target="$root/$target" ;;
    esac
    echo "$target/cross-tools"
}

# Writes stdin to FILE only if it differs: build.rs reruns (and repacks
# every FMU) whenever a record's modification time changes.
write_record() {
    local file=$1 new
    new=$(cat)
    if [ -f "$file" ] && [ "$(cat "$file")" = "$new" ]; then
        return 0
    fi
    printf '%s\n' "$new" > "$file.part"
    mv "$file.part" "$file"
}

# True when the venv has the pinned Zig and cargo-zigbuild and both run.
zig_toolchain_present() {
    local venv=$1 requirements
    requirements="$(dirname "${BASH_SOURCE[0]}")/zig-requirements.txt"
    [ -x "$venv/bin/cargo-zigbuild" ] && [ -x "$venv/bin/python" ] || return 1
    cmp -s "$requirements" "$venv/installed-requirements.txt" || return 1
    "$venv/bin/cargo-zigbuild" --version >/dev/null 2>&1 || return 1
    "$venv/bin/python" -m ziglang version >/dev/null 2>&1
}

ensure_zig_toolchain() {
    local dir venv requirements
    dir=$(cross_tools_dir)
    venv="$dir/zig"
    requirements="$(dirname "${BASH_SOURCE[0]}")/zig-requirements.txt"
    mkdir -p "$dir"
    if ! zig_toolchain_present "$venv"; then
        echo "== installing Zig and cargo-zigbuild (.ci/cross/zig-requirements.txt) into $venv"
        rm -rf "$venv"
        python3 -m venv "$venv" || {
            echo "error: python3 -m venv $venv failed: the glibc-2.17 linux64 build needs Python 3 with venv" \
                "(Debian: apt-get install python3-venv)" >&2
            return 1
        }
        "$venv/bin/pip" install -q --disable-pip-version-check -r "$requirements" || {
            echo "error: pip could not install $requirements into $venv (PyPI reachable?)" >&2
            return 1
        }
        cp "$requirements" "$venv/installed-requirements.txt"
        if ! zig_toolchain_present "$venv"; then
            echo "error: Zig or cargo-zigbuild in $venv does not run after installing them" >&2
            return 1
        fi
    fi
    local zig
    zig=$("$venv/bin/python" -c 'import os, ziglang; print(os.path.join(os.path.dirname(ziglang.__file__), "zig"))')
    write_record "$dir/linux64" <<EOF
# written by .ci/cross/toolchains.sh: build.rs builds the FMUs' linux64 binary with cargo-zigbuild
# for x86_64-unknown-linux-gnu.2.17 from this venv, with the wheel's Zig (not one on PATH)
venv=$venv
zig=$zig
EOF
}

# The system Rust (rustc-web's /usr/bin/rustc, not rustup's proxy) when it is
# at least 1.89 (Cargo.lock's rust-version) and has the standard library's
# sources of its own version beside it: what -Zbuild-std compiles.
system_rust_ok() {
    local version major minor src real
    [ -x /usr/bin/rustc ] && [ -x /usr/bin/cargo ] || return 1
    version=$(/usr/bin/rustc -V 2>/dev/null | awk '{ print $2 }') || return 1
    major=${version%%.*}
    minor=${version#*.}
    minor=${minor%%.*}
    [ "${major:-0}" -eq 1 ] && [ "${minor:-0}" -ge 89 ] 2>/dev/null || return 1
    /usr/bin/cargo -V >/dev/null 2>&1 || return 1
    src=$(/usr/bin/rustc --print sysroot)/lib/rustlib/src/rust/library
    [ -f "$src/Cargo.lock" ] && [ -d "$src/std" ] || return 1
    # Debian's tree is /usr/src/rustc-X.Y.Z: the same version as the compiler.
    real=$(readlink -f "$src/..")
    case "${real##*/}" in
        rustc-[0-9]*) [ "${real##*/}" = "rustc-$version" ] || return 1 ;;
    esac
}

# The wine64 loader: on PATH, or where Debian's wine64 package puts it.
wine64_binary() {
    local path
    for path in "$(command -v wine64 2>/dev/null)" /usr/lib/wine/wine64; do
        [ -n "$path" ] && [ -x "$path" ] && "$path" --version >/dev/null 2>&1 && {
            echo "$path"
            return 0
        }
    done
    return 1
}

ensure_win64_toolchain() {
    local dir missing=() src wine
    dir=$(cross_tools_dir)
    mkdir -p "$dir"
    if ! system_rust_ok; then
        missing+=(rustc-web cargo-web rust-web-src)
    fi
    command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 || missing+=(gcc-mingw-w64-x86-64)
    wine64_binary >/dev/null || missing+=(wine64)
    if [ ${#missing[@]} -gt 0 ]; then
        if ! declare -F apt_install >/dev/null; then
            # shellcheck source=../system-packages.sh
            source "$(dirname "${BASH_SOURCE[0]}")/../system-packages.sh"
        fi
        apt_install "${missing[@]}"
    fi
    local failed=0
    if ! system_rust_ok; then
        echo "error: /usr/bin/rustc and /usr/bin/cargo (Debian's rustc-web, cargo-web, >= 1.89) with the" \
            "standard library's sources of the same version (rust-web-src) are still missing after" \
            "installing them; the win64 FMU binary is built with them" >&2
        failed=1
    fi
    if ! command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1; then
        echo "error: x86_64-w64-mingw32-gcc still missing after installing gcc-mingw-w64-x86-64" >&2
        failed=1
    fi
    if ! wine=$(wine64_binary); then
        echo "error: wine64 (on PATH or /usr/lib/wine/wine64) does not run after installing wine64;" \
            "tests/python/test_platforms.py runs the win64 DLL with it" >&2
        failed=1
    fi
    [ "$failed" -eq 0 ] || return 1
    # The crates build.rs's nested win64 build needs, into cargo's registry
    # cache, so that it can stay --offline: the standard library's own
    # dependencies (its Cargo.lock, for -Zbuild-std) and this package's for
    # Windows (the outer build fetches only what Linux needs).
    src=$(/usr/bin/rustc --print sysroot)/lib/rustlib/src/rust/library
    local root manifest
    root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
    for manifest in "$src/Cargo.toml" "$root/Cargo.toml"; do
        local fetch=(/usr/bin/cargo fetch --locked -q --manifest-path "$manifest")
        [ "$manifest" = "$src/Cargo.toml" ] || fetch+=(--target x86_64-win7-windows-gnu)
        if ! RUSTC=/usr/bin/rustc "${fetch[@]}" --offline >/dev/null 2>&1; then
            echo "== fetching the crates of $manifest for the win64 build"
            RUSTC=/usr/bin/rustc "${fetch[@]}" || {
                echo "error: ${fetch[*]} failed (crates.io reachable?)" >&2
                return 1
            }
        fi
    done
    write_record "$dir/win64" <<EOF
# written by .ci/cross/toolchains.sh: build.rs builds the FMUs' win64 binary with this cargo and
# rustc (RUSTC_BOOTSTRAP=1, -Zbuild-std) for the target, linked by the linker; the test runs it with wine
cargo=/usr/bin/cargo
rustc=/usr/bin/rustc
linker=$(command -v x86_64-w64-mingw32-gcc)
target=x86_64-win7-windows-gnu
wine=$wine
EOF
}

# Both toolchains; fails, naming what is missing, when one cannot be had.
ensure_cross_toolchains() {
    ensure_zig_toolchain && ensure_win64_toolchain
}

# Run directly, not sourced (see .ci/system-packages.sh).
if ! (return 0 2>/dev/null); then
    set -euo pipefail
    ensure_cross_toolchains
fi
