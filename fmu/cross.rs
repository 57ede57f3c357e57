//! The FMUs' portable binaries, for `build.rs`: the linux64 binary for a
//! glibc floor of 2.17 (cargo-zigbuild) and the win64 DLL (Debian's
//! rustc-web with `-Zbuild-std`, linked by MinGW-w64), each built by a nested
//! build from the current sources when `.ci/cross/toolchains.sh` has recorded
//! its toolchain in `target/cross-tools/`; without the record, the native
//! linux64 binary alone and a cargo warning that names what it lacks.
//!
//! The records are inputs of the build (`rerun-if-changed`): installing a
//! toolchain repacks the FMUs with its binary, and a record that names a
//! tool that is gone fails the build with the fix.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// The glibc the linux64 binary may need at most, as cargo-zigbuild's target suffix says.
pub const GLIBC_FLOOR: (u32, u32) = (2, 17);
const LINUX_TARGET: &str = "x86_64-unknown-linux-gnu";

/// What `.ci/cross/toolchains.sh` recorded: `key=value` lines per platform.
pub struct Toolchains {
    linux64: Option<Record>,
    win64: Option<Record>,
}

struct Record {
    path: PathBuf,
    entries: BTreeMap<String, String>,
}

impl Record {
    /// The value of `key`, which must name an existing file.
    fn file(&self, key: &str) -> PathBuf {
        let value = self.entries.get(key).unwrap_or_else(|| {
            panic!(
                "{} has no `{key}=`: run `bash .ci/cross/toolchains.sh` again",
                self.path.display()
            )
        });
        let path = PathBuf::from(value);
        assert!(
            path.exists(),
            "{} names {key}={value}, which is gone: run `bash .ci/cross/toolchains.sh` again \
             (it reinstalls the toolchain), or delete {} to build without it",
            self.path.display(),
            self.path.display()
        );
        path
    }

    fn value(&self, key: &str) -> &str {
        self.entries
            .get(key)
            .map(String::as_str)
            .unwrap_or_else(|| {
                panic!(
                    "{} has no `{key}=`: run `bash .ci/cross/toolchains.sh` again",
                    self.path.display()
                )
            })
    }
}

impl Toolchains {
    /// The records in `dir`. A missing record is created empty with an old
    /// modification time, so that cargo has a file to watch (a missing one
    /// would rerun this script on every build) and the installer's record,
    /// written later, is newer than any build.
    pub fn recorded(dir: &Path) -> Self {
        std::fs::create_dir_all(dir).expect("target/cross-tools");
        let read = |name: &str| -> Option<Record> {
            let path = dir.join(name);
            if !path.exists() {
                let file = std::fs::File::create(&path).expect("create an empty toolchain record");
                file.set_modified(SystemTime::UNIX_EPOCH + Duration::from_secs(1))
                    .expect("date the empty toolchain record");
            }
            println!("cargo:rerun-if-changed={}", path.display());
            let text = std::fs::read_to_string(&path).expect("read a toolchain record");
            let entries: BTreeMap<String, String> = text
                .lines()
                .map(str::trim)
                .filter(|line| !line.is_empty() && !line.starts_with('#'))
                .filter_map(|line| line.split_once('='))
                .map(|(k, v)| (k.trim().to_owned(), v.trim().to_owned()))
                .collect();
            (!entries.is_empty()).then_some(Record { path, entries })
        };
        Toolchains {
            linux64: read("linux64"),
            win64: read("win64"),
        }
    }
}

/// Builds the linux64 library (zig or native) and, with its toolchain, the
/// win64 DLL, both at once (they share the outer build's job server).
/// Returns their paths.
pub fn build_all(
    manifest_dir: &Path,
    target_dir: &Path,
    tools: &Toolchains,
) -> (PathBuf, Option<PathBuf>) {
    let linux_dir = target_dir.join("fmu-build");
    let win_dir = target_dir.join("fmu-build-win64");
    let (linux, win64) = std::thread::scope(|scope| {
        let win_dir = &win_dir;
        let win64 = tools
            .win64
            .as_ref()
            .map(|record| scope.spawn(move || win64_build(manifest_dir, win_dir, record)));
        let linux = linux_build(manifest_dir, &linux_dir, tools.linux64.as_ref());
        (
            linux,
            win64.map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))),
        )
    });
    if win64.is_none() {
        println!(
            "cargo:warning=target/fmu/*.fmu carry no binaries/win64: the win64 toolchain is not \
             installed; `bash .ci/cross/toolchains.sh` installs it (tests/run_all.sh does), then build again"
        );
    }
    (linux, win64)
}

fn linux_build(manifest_dir: &Path, target: &Path, zig: Option<&Record>) -> PathBuf {
    let library_name = format!(
        "{}mrpedal{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let Some(record) = zig else {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        super::run_nested(
            super::nested_command(Path::new(&cargo), "build", manifest_dir, target),
            "native",
        );
        let library = target.join("release").join(library_name);
        assert!(library.is_file(), "{} missing", library.display());
        let shown = match highest_glibc(&library) {
            Some((major, minor)) => format!("glibc >= {major}.{minor}"),
            None => "this machine's glibc".to_owned(),
        };
        println!(
            "cargo:warning=target/fmu/*.fmu carry the native linux64 binary, which needs {shown}, \
             not the floor {}.{}: the zig toolchain is not installed; `bash .ci/cross/toolchains.sh` \
             installs it (tests/run_all.sh does), then build again",
            GLIBC_FLOOR.0, GLIBC_FLOOR.1
        );
        return library;
    };
    let venv = record.file("venv");
    let zig = record.file("zig");
    let bin = venv.join("bin");
    let mut command = super::nested_command(
        &bin.join("cargo-zigbuild"),
        "zigbuild",
        manifest_dir,
        target,
    );
    command
        .arg("--target")
        .arg(format!(
            "{LINUX_TARGET}.{}.{}",
            GLIBC_FLOOR.0, GLIBC_FLOOR.1
        ))
        // The wheel's Zig, whatever `zig` is on PATH; Zig's caches and
        // cargo-zigbuild's wrapper scripts stay in the build folder.
        .env("CARGO_ZIGBUILD_ZIG_PATH", &zig)
        .env(
            "CARGO_ZIGBUILD_CACHE_DIR",
            target.join("zig-cache/cargo-zigbuild"),
        )
        .env("PATH", prepend_path(&bin))
        .env("XDG_CACHE_HOME", target.join("zig-cache"))
        .env("ZIG_GLOBAL_CACHE_DIR", target.join("zig-cache/global"))
        .env("ZIG_LOCAL_CACHE_DIR", target.join("zig-cache/local"));
    super::run_nested(command, "linux64 (cargo-zigbuild)");
    let library = target.join(LINUX_TARGET).join("release").join(library_name);
    assert!(library.is_file(), "{} missing", library.display());
    match highest_glibc(&library) {
        Some(version) if version <= GLIBC_FLOOR => library,
        Some(version) => panic!(
            "{} needs GLIBC_{}.{}, above the floor {}.{} it was built for",
            library.display(),
            version.0,
            version.1,
            GLIBC_FLOOR.0,
            GLIBC_FLOOR.1
        ),
        None => panic!(
            "{}: no GLIBC_ symbol versions could be read from it (.gnu.version_r), \
             so its glibc floor is unknown",
            library.display()
        ),
    }
}

fn win64_build(manifest_dir: &Path, target: &Path, record: &Record) -> PathBuf {
    let cargo = record.file("cargo");
    let rustc = record.file("rustc");
    let linker = record.file("linker");
    let triple = record.value("target");
    let mut command = super::nested_command(&cargo, "build", manifest_dir, target);
    let linker_key = format!(
        "CARGO_TARGET_{}_LINKER",
        triple.to_uppercase().replace(['-', '.'], "_")
    );
    command
        .arg("--target")
        .arg(triple)
        // No Windows standard library ships for this compiler: build it.
        .arg("-Zbuild-std=std,panic_unwind,panic_abort")
        .env("RUSTC_BOOTSTRAP", "1")
        .env("RUSTC", &rustc)
        .env(linker_key, &linker)
        // Rustup's proxies (`rustc`, `cargo` on PATH) would pick rustup's compiler.
        .env(
            "PATH",
            without_rustup(&std::env::var_os("PATH").unwrap_or_default()),
        );
    // A crate missing offline: `.ci/cross/toolchains.sh` fetches what this needs.
    super::run_nested(
        command,
        "win64 (-Zbuild-std, MinGW-w64; if a crate is missing offline, \
         `bash .ci/cross/toolchains.sh` fetches them)",
    );
    let dll = target.join(triple).join("release").join("mrpedal.dll");
    assert!(dll.is_file(), "{} missing", dll.display());
    dll
}

/// PATH with `dir` first.
fn prepend_path(dir: &Path) -> std::ffi::OsString {
    let rest = std::env::var_os("PATH").unwrap_or_default();
    std::env::join_paths(std::iter::once(dir.to_path_buf()).chain(std::env::split_paths(&rest)))
        .expect("PATH entries without ':'")
}

/// PATH without the directories that hold rustup's proxies.
fn without_rustup(path: &std::ffi::OsStr) -> std::ffi::OsString {
    std::env::join_paths(std::env::split_paths(path).filter(|dir| !dir.join("rustup").exists()))
        .expect("PATH entries without ':'")
}

/// The highest `GLIBC_x.y` version an ELF64 little-endian shared object
/// requires (its `.gnu.version_r` section); None when it is not one or needs none.
pub fn highest_glibc(path: &Path) -> Option<(u32, u32)> {
    let elf = std::fs::read(path).ok()?;
    glibc_versions(&elf)?.into_iter().max()
}

fn glibc_versions(elf: &[u8]) -> Option<Vec<(u32, u32)>> {
    let u16_at = |at: usize| -> Option<usize> {
        Some(u16::from_le_bytes(elf.get(at..at + 2)?.try_into().ok()?) as usize)
    };
    let u32_at = |at: usize| -> Option<usize> {
        Some(u32::from_le_bytes(elf.get(at..at + 4)?.try_into().ok()?) as usize)
    };
    let u64_at = |at: usize| -> Option<usize> {
        usize::try_from(u64::from_le_bytes(elf.get(at..at + 8)?.try_into().ok()?)).ok()
    };
    // ELF64 (class 2), little-endian (data 1).
    if elf.get(..6)? != b"\x7fELF\x02\x01" {
        return None;
    }
    let (shoff, shentsize, shnum) = (u64_at(0x28)?, u16_at(0x3A)?, u16_at(0x3C)?);
    let section = |k: usize| -> Option<(usize, usize, usize, usize)> {
        let at = shoff + k * shentsize;
        // (sh_type, sh_offset, sh_size, sh_link)
        Some((
            u32_at(at + 4)?,
            u64_at(at + 24)?,
            u64_at(at + 32)?,
            u32_at(at + 40)?,
        ))
    };
    const SHT_GNU_VERNEED: usize = 0x6fff_fffe;
    let mut versions = Vec::new();
    for k in 0..shnum {
        let (kind, offset, _, link) = section(k)?;
        if kind != SHT_GNU_VERNEED {
            continue;
        }
        let strings = section(link)?.1;
        let name = |at: usize| -> Option<&str> {
            let bytes = elf.get(strings + at..)?;
            std::str::from_utf8(&bytes[..bytes.iter().position(|&b| b == 0)?]).ok()
        };
        // Verneed entries (vn_cnt at 2, vn_aux at 8, vn_next at 12), each
        // with its Vernaux list (vna_name at 8, vna_next at 12).
        let mut need = offset;
        loop {
            let (count, mut aux) = (u16_at(need + 2)?, need + u32_at(need + 8)?);
            for _ in 0..count {
                if let Some(v) = name(u32_at(aux + 8)?).and_then(|n| n.strip_prefix("GLIBC_")) {
                    let mut parts = v.split('.').map(|p| p.parse::<u32>().ok());
                    if let (Some(Some(major)), Some(Some(minor))) = (parts.next(), parts.next()) {
                        versions.push((major, minor));
                    }
                }
                aux += u32_at(aux + 12)?;
            }
            match u32_at(need + 12)? {
                0 => break,
                next => need += next,
            }
        }
    }
    Some(versions)
}
