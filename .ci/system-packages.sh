#!/usr/bin/env bash
# The Debian packages the build and the tests need, each detected by what is
# really used rather than by a loose file glob. Sourced by `.ci/run` and
# `tests/run_all.sh` so that the two can never disagree; run directly it
# installs whatever is missing (`bash .ci/system-packages.sh`).
#
# Why the care: the machine image ships `libclang-cpp.so.14` but not libclang
# itself, so a glob like `libclang*.so*` answers "present" while bindgen (the
# `fmi` crate's build) finds nothing to load.

# The directories clang-sys searches on Debian, unless LIBCLANG_PATH is set.
libclang_search_dirs() {
    if [ -n "${LIBCLANG_PATH:-}" ]; then
        echo "$LIBCLANG_PATH"
        return
    fi
    local d
    for d in /usr/lib/llvm-*/lib /usr/lib/x86_64-linux-gnu /usr/lib/aarch64-linux-gnu /usr/lib /usr/local/lib; do
        [ -d "$d" ] && echo "$d"
    done
}

# True when one of the directories (default: libclang_search_dirs) holds a
# library bindgen can load: `libclang.so`, `libclang.so.N`, `libclang-N.so`
# or `libclang-N.so.M`. `libclang-cpp.so.*` is the C++ library, not libclang.
libclang_present() {
    local dirs=("$@") d f name
    if [ ${#dirs[@]} -eq 0 ]; then
        mapfile -t dirs < <(libclang_search_dirs)
    fi
    for d in "${dirs[@]}"; do
        for f in "$d"/libclang.so "$d"/libclang.so.* "$d"/libclang-[0-9]*.so "$d"/libclang-[0-9]*.so.*; do
            [ -e "$f" ] || continue
            name=${f##*/}
            case "$name" in
                libclang.so | libclang.so.[0-9]* | libclang-[0-9]*.so | libclang-[0-9]*.so.[0-9]*) return 0 ;;
            esac
        done
    done
    return 1
}

# True when a shared library with this exact soname (e.g. `libtbb.so.12`) is
# there. With directories: a file (or symlink to one) of that name in one of
# them. Without: the dynamic linker's cache (`ldconfig -p`), which is what
# `dlopen("libtbb.so.12")` resolves against. Only the exact name counts:
# `libtbbmalloc.so.2` or `libtbb.so.2` are other libraries.
shared_library_present() {
    local name=$1 d
    shift
    if [ $# -gt 0 ]; then
        for d in "$@"; do
            [ -e "$d/$name" ] && return 0
        done
        return 1
    fi
    # `ldconfig -p` lines: "\tlibtbb.so.12 (libc6,x86-64) => /lib/x86_64-linux-gnu/libtbb.so.12"
    local ldconfig=ldconfig
    command -v ldconfig >/dev/null 2>&1 || ldconfig=/sbin/ldconfig
    "$ldconfig" -p 2>/dev/null | awk -v n="$name" '$1 == n { found = 1 } END { exit !found }'
}

# The headless Chromium that renders the measurement reports in the tests
# (tests/suite/measurement_report.rs): the path of the first of these commands that
# runs (`--version`), as the test will run it; nothing when none does.
chromium_binary() {
    local name path
    for name in chromium-headless-shell chromium chromium-browser; do
        path=$(command -v "$name" 2>/dev/null) || continue
        if "$path" --version >/dev/null 2>&1; then
            echo "$path"
            return 0
        fi
    done
    return 1
}

# True when zstd-sys can link the system's zstd instead of compiling the C
# library it bundles (a minute of CPU in every cold test build; the `fmi`
# crate's zip brings it): pkg-config knows `libzstd` and the static archive
# zstd-sys asks for is in one of the directories given, by default where the
# linker looks: pkg-config's libdir (Debian's libzstd.pc says /usr/lib) and
# the multiarch library directories.
system_zstd_present() {
    command -v pkg-config >/dev/null 2>&1 || return 1
    pkg-config --exists libzstd 2>/dev/null || return 1
    local dirs=("$@") d
    if [ ${#dirs[@]} -eq 0 ]; then
        dirs=("$(pkg-config --variable=libdir libzstd)" /usr/lib/*-linux-gnu /usr/local/lib)
    fi
    for d in "${dirs[@]}"; do
        [ -e "$d/libzstd.a" ] && return 0
    done
    return 1
}

# apt-get install as root, or through sudo.
apt_install() {
    local sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo"
    if [ -z "${_APT_UPDATED:-}" ]; then
        $sudo apt-get update -qq
        _APT_UPDATED=1
    fi
    echo "== installing Debian packages: $*"
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "$@" >/dev/null
}

# Install what the build and the tests need and is not there; fail if it is
# still missing afterwards (a silent half-install is what this file prevents).
ensure_system_packages() {
    local missing=()
    libclang_present || missing+=(libclang-dev)
    # ecospy's libecosc.so links against oneTBB's runtime (tests/python/test_masters.py).
    shared_library_present libtbb.so.12 || missing+=(libtbb12)
    chromium_binary >/dev/null || missing+=(chromium-headless-shell)
    command -v pkg-config >/dev/null 2>&1 || missing+=(pkg-config)
    system_zstd_present || missing+=(libzstd-dev)
    [ ${#missing[@]} -eq 0 ] || apt_install "${missing[@]}"
    # Only a speed-up: without it zstd-sys compiles its own zstd, as it would anyway.
    if system_zstd_present; then
        export ZSTD_SYS_USE_PKG_CONFIG=1
    else
        echo "warning: no static libzstd found through pkg-config after installing libzstd-dev;" \
            "zstd-sys compiles its bundled zstd" >&2
    fi
    local failed=0
    if ! libclang_present; then
        echo "error: libclang (libclang.so or libclang-N.so) still not found after installing libclang-dev;" \
            "set LIBCLANG_PATH to the directory that holds it" >&2
        failed=1
    fi
    if ! shared_library_present libtbb.so.12; then
        echo "error: libtbb.so.12 (needed by ecospy) still not in the linker cache (ldconfig -p)" \
            "after installing libtbb12" >&2
        failed=1
    fi
    if ! chromium_binary >/dev/null; then
        echo "error: no headless Chromium (chromium-headless-shell, chromium) runs after installing" \
            "chromium-headless-shell; tests/suite/measurement_report.rs renders report.html with it" >&2
        failed=1
    fi
    return "$failed"
}

# Run directly, not sourced. (Not `[ "${BASH_SOURCE[0]}" = "$0" ]`: under
# `bash -c 'source "$0"' FILE` the two are equal too, and sourcing would
# install packages.) `return` outside a function works only in a sourced file.
if ! (return 0 2>/dev/null); then
    set -euo pipefail
    ensure_system_packages
fi
