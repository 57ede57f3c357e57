//! Packs the FMI 2.0 Co-Simulation FMU `target/fmu/MRBrakePedal.fmu`.
//!
//! On every build of the package (`cargo build`, `cargo test`, ...) this
//! script runs a nested `cargo build --lib --release --no-default-features`
//! of the same package into `target/fmu-build`, loads the cdylib it built and
//! asks it for its model description and documentation page (exported
//! functions `mrpedal_fmu_*`, as cargo-fmi extracts metadata from the built
//! library), then zips the three. The XML therefore comes from the very
//! binary it is packed with. The nested build is marked with
//! `MRPEDAL_FMU_NESTED` so it does not recurse, runs without the outer
//! build's `CARGO_*` variables except the job server's, and cargo decides
//! itself what to rebuild: `rerun-if-changed` covers every input, so the FMU
//! cannot be stale.

use std::ffi::{CStr, c_char};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

const NESTED: &str = "MRPEDAL_FMU_NESTED";

fn main() {
    for input in ["build.rs", "Cargo.toml", "Cargo.lock", "src", "fmu"] {
        println!("cargo:rerun-if-changed={input}");
    }
    println!("cargo:rerun-if-env-changed={NESTED}");
    let manifest_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let target_dir = target_dir(&manifest_dir);
    let fmu_dir = target_dir.join("fmu");
    let fmu = fmu_dir.join("MRBrakePedal.fmu");
    // Tests find the archive through this.
    println!("cargo:rustc-env=MRPEDAL_FMU={}", fmu.display());
    if std::env::var_os(NESTED).is_some() {
        return;
    }

    let library = nested_build(&manifest_dir, &target_dir.join("fmu-build"));
    let (xml, html) = texts_from(&library);
    let binary = std::fs::read(&library).expect("the nested build's cdylib");
    std::fs::create_dir_all(&fmu_dir).expect("target/fmu");
    let partial = fmu_dir.join(format!("MRBrakePedal.fmu.{}.part", std::process::id()));
    pack(&partial, &xml, &binary, &html);
    std::fs::rename(&partial, &fmu).expect("move the archive into place");
}

/// The target directory of the outer build: `OUT_DIR` is `<target>/<profile>/build/<pkg>/out`.
fn target_dir(manifest_dir: &Path) -> PathBuf {
    if let Some(dir) = std::env::var_os("CARGO_TARGET_DIR") {
        let dir = PathBuf::from(dir);
        return if dir.is_absolute() {
            dir
        } else {
            manifest_dir.join(dir)
        };
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it"));
    out.ancestors()
        .nth(4)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| manifest_dir.join("target"))
}

fn nested_build(manifest_dir: &Path, target: &Path) -> PathBuf {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut command = Command::new(cargo);
    command
        .arg("build")
        .arg("--lib")
        .arg("--release")
        .arg("--no-default-features")
        .arg("--offline")
        .arg("--manifest-path")
        .arg(manifest_dir.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(target);
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy();
        // CARGO_HOME says where the registry is; CARGO_MAKEFLAGS hands over
        // the outer build's job server, so both builds share the cores.
        if (key.starts_with("CARGO_") && key != "CARGO_HOME" && key != "CARGO_MAKEFLAGS")
            || key.starts_with("RUSTC_")
            || key == "RUSTC_WRAPPER"
            || key == "RUSTC_WORKSPACE_WRAPPER"
            || key.starts_with("__CARGO")
        {
            command.env_remove(key.as_ref());
        }
    }
    command.env(NESTED, "1");
    let output = command.output().expect("run the nested cargo build");
    if !output.status.success() {
        panic!(
            "nested FMU build failed ({}):\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let library = target.join("release").join(format!(
        "{}mrpedal{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    assert!(library.is_file(), "{} missing", library.display());
    library
}

fn pack(path: &Path, xml: &str, binary: &[u8], html: &str) {
    use zip::write::SimpleFileOptions;
    let file = std::fs::File::create(path).expect("create the archive");
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let platform = match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86") => "linux32",
        ("windows", "x86_64") => "win64",
        ("macos", _) => "darwin64",
        _ => "linux64",
    };
    let library = format!(
        "binaries/{platform}/MRBrakePedal{}",
        std::env::consts::DLL_SUFFIX
    );
    let entries: [(&str, &[u8], u32); 3] = [
        ("modelDescription.xml", xml.as_bytes(), 0o644),
        (&library, binary, 0o755),
        ("documentation/index.html", html.as_bytes(), 0o644),
    ];
    for (name, bytes, mode) in entries {
        zip.start_file(name, options.unix_permissions(mode))
            .expect("zip entry");
        zip.write_all(bytes).expect("zip write");
    }
    zip.finish().expect("finish the archive");
}

/// The model description and the documentation page the library reports.
fn texts_from(library: &Path) -> (String, String) {
    type Text = unsafe extern "C" fn() -> *const c_char;
    // SAFETY: the library this package just built; its initialisers are
    // Rust statics, and the two functions return NUL-terminated strings
    // owned by the library, copied before it is unloaded.
    unsafe {
        let lib = libloading::Library::new(library).expect("load the nested build's cdylib");
        let text = |symbol: &[u8]| -> String {
            let f: libloading::Symbol<Text> = lib.get(symbol).expect("an mrpedal_fmu_* export");
            CStr::from_ptr(f()).to_str().expect("UTF-8").to_owned()
        };
        (
            text(b"mrpedal_fmu_model_description"),
            text(b"mrpedal_fmu_documentation"),
        )
    }
}
