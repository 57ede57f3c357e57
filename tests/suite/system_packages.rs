//! The detection in `.ci/system-packages.sh`, against fake library
//! directories: a fresh machine of this kind has `libclang-cpp.so.14` but no
//! libclang, and that must read as "not installed" or the tests cannot build.
//! The same for a shared library by its soname (`libtbb.so.12` for ecospy):
//! `libtbbmalloc.so.2` beside it is not it. And the system zstd that
//! zstd-sys may link instead of compiling its own: known to pkg-config, with
//! the static archive.

use std::path::Path;
use std::process::Command;

/// Runs `libclang_present DIR` from the helper script; true when it answers yes.
fn libclang_present(dir: &Path, libclang_path: Option<&Path>) -> bool {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join(".ci/system-packages.sh");
    let mut cmd = Command::new("bash");
    cmd.arg("-c")
        .arg(r#"source "$0" && libclang_present "$@""#)
        .arg(&script)
        .env_remove("LIBCLANG_PATH");
    match libclang_path {
        // No directory argument: the script's own search list, from LIBCLANG_PATH.
        Some(path) => {
            cmd.env("LIBCLANG_PATH", path);
        }
        None => {
            cmd.arg(dir);
        }
    }
    let status = cmd.status().expect("bash runs the helper script");
    status.success()
}

fn dir_with(files: &[&str]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for name in files {
        std::fs::write(dir.path().join(name), b"").unwrap();
    }
    dir
}

#[test]
fn libclang_cpp_alone_is_not_libclang() {
    let dir = dir_with(&["libclang-cpp.so.14", "libclang-cpp.so"]);
    assert!(!libclang_present(dir.path(), None));
}

#[test]
fn empty_directory_has_no_libclang() {
    let dir = dir_with(&[]);
    assert!(!libclang_present(dir.path(), None));
}

#[test]
fn the_names_bindgen_loads_are_found() {
    for name in [
        "libclang.so",
        "libclang.so.1",
        "libclang-14.so",
        "libclang-14.so.1",
        "libclang-16.so.16.0.6",
    ] {
        let dir = dir_with(&["libclang-cpp.so.14", name]);
        assert!(libclang_present(dir.path(), None), "{name} not detected");
    }
}

#[test]
fn libclang_path_is_honoured() {
    let with = dir_with(&["libclang-14.so.1"]);
    let without = dir_with(&["libclang-cpp.so.14"]);
    let unused = dir_with(&[]);
    assert!(libclang_present(unused.path(), Some(with.path())));
    assert!(!libclang_present(unused.path(), Some(without.path())));
}

/// Runs `shared_library_present NAME [DIR...]` from the helper script, with
/// `path_prefix` (when given) put first on PATH so a fake `ldconfig` answers.
fn shared_library_present(name: &str, dirs: &[&Path], path_prefix: Option<&Path>) -> bool {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join(".ci/system-packages.sh");
    let mut cmd = Command::new("bash");
    cmd.arg("-c")
        .arg(r#"source "$0" && shared_library_present "$@""#)
        .arg(&script)
        .arg(name)
        .args(dirs);
    if let Some(prefix) = path_prefix {
        let path = std::env::var("PATH").unwrap_or_default();
        cmd.env("PATH", format!("{}:{path}", prefix.display()));
    }
    cmd.status().expect("bash runs the helper script").success()
}

const TBB: &str = "libtbb.so.12";

/// Is `TBB` in one of these directories?
fn tbb_in(dirs: &[&tempfile::TempDir]) -> bool {
    let dirs: Vec<&Path> = dirs.iter().map(|d| d.path()).collect();
    shared_library_present(TBB, &dirs, None)
}

#[test]
fn shared_library_is_found_by_its_exact_soname_in_directories() {
    let with = dir_with(&["libtbbmalloc.so.2", TBB]);
    let wrong = dir_with(&[
        "libtbbmalloc.so.2",
        "libtbbmalloc_proxy.so.2",
        "libtbb.so.2",
        "libtbb.so",
    ]);
    let empty = dir_with(&[]);
    assert!(tbb_in(&[&with]));
    // Found in any of the directories given, not only the first.
    assert!(tbb_in(&[&empty, &with]));
    assert!(!tbb_in(&[&empty]));
    // A similarly named library is another library.
    assert!(!tbb_in(&[&wrong]));
    assert!(!tbb_in(&[&wrong, &empty]));
}

/// Writes an executable `name` with this shell `body` into `dir`.
fn fake_command(dir: &Path, name: &str, body: &str) {
    use std::os::unix::fs::PermissionsExt;
    let path = dir.join(name);
    std::fs::write(&path, body).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// A directory holding a fake `ldconfig` whose `-p` lists tbb's other
/// libraries and then `extra` lines.
fn fake_ldconfig(extra: &str) -> tempfile::TempDir {
    let body = format!(
        "#!/bin/sh\n[ \"$1\" = -p ] || exit 2\ncat <<'END'\n\
         3 libs found in cache `/etc/ld.so.cache'\n\
         \tlibtbbmalloc_proxy.so.2 (libc6,x86-64) => /lib/x86_64-linux-gnu/libtbbmalloc_proxy.so.2\n\
         \tlibtbbmalloc.so.2 (libc6,x86-64) => /lib/x86_64-linux-gnu/libtbbmalloc.so.2\n\
         {extra}END\n"
    );
    let dir = tempfile::tempdir().unwrap();
    fake_command(dir.path(), "ldconfig", &body);
    dir
}

#[test]
fn shared_library_without_directories_asks_the_linker_cache() {
    let without = fake_ldconfig("");
    let with =
        fake_ldconfig("\tlibtbb.so.12 (libc6,x86-64) => /lib/x86_64-linux-gnu/libtbb.so.12\n");
    let cached = |name: &str, ldconfig: &tempfile::TempDir| {
        shared_library_present(name, &[], Some(ldconfig.path()))
    };
    assert!(!cached(TBB, &without));
    assert!(cached(TBB, &with));
    assert!(cached("libtbbmalloc.so.2", &without));
    // Part of a listed name is not the name.
    assert!(!cached("libtbb.so", &with));
}

#[test]
fn sourcing_the_script_installs_nothing() {
    // The tests source the script as `bash -c 'source "$0" ...' FILE`, where
    // BASH_SOURCE[0] equals $0: the "run directly" check must still see a
    // source, or every test would run apt-get (here: with nothing installed).
    let fakes = fake_ldconfig("");
    let marker = fakes.path().join("installed");
    let record = format!("#!/bin/sh\necho \"$0 $*\" >> '{}'\n", marker.display());
    for name in ["apt-get", "sudo"] {
        fake_command(fakes.path(), name, &record);
    }
    assert!(!shared_library_present(TBB, &[], Some(fakes.path())));
    assert!(
        !marker.exists(),
        "sourcing ran: {}",
        std::fs::read_to_string(&marker).unwrap_or_default()
    );
}

/// Runs `system_zstd_present DIR...` with a fake `pkg-config` first on PATH
/// that knows libzstd or not.
fn system_zstd_present(pkg_config_knows: bool, dirs: &[&Path]) -> bool {
    let fakes = tempfile::tempdir().unwrap();
    let exists = if pkg_config_knows { 0 } else { 1 };
    fake_command(
        fakes.path(),
        "pkg-config",
        &format!("#!/bin/sh\n[ \"$1\" = --exists ] && exit {exists}\necho /nonexistent\n"),
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join(".ci/system-packages.sh");
    let path = format!(
        "{}:{}",
        fakes.path().display(),
        std::env::var("PATH").unwrap()
    );
    Command::new("bash")
        .arg("-c")
        .arg(r#"source "$0" && system_zstd_present "$@""#)
        .arg(&script)
        .args(dirs)
        .env("PATH", path)
        .status()
        .expect("bash runs the helper script")
        .success()
}

#[test]
fn system_zstd_needs_pkg_config_and_the_static_archive() {
    let archive = dir_with(&["libzstd.a", "libzstd.so.1"]);
    let shared_only = dir_with(&["libzstd.so", "libzstd.so.1"]);
    assert!(system_zstd_present(true, &[archive.path()]));
    assert!(system_zstd_present(
        true,
        &[shared_only.path(), archive.path()]
    ));
    // zstd-sys links it statically: the shared library alone will not do.
    assert!(!system_zstd_present(true, &[shared_only.path()]));
    // Not known to pkg-config: zstd-sys could not find it.
    assert!(!system_zstd_present(false, &[archive.path()]));
}
