//! The detection in `.ci/system-packages.sh`, against fake library
//! directories: a fresh machine of this kind has `libclang-cpp.so.14` but no
//! libclang, and that must read as "not installed" or the tests cannot build.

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
