//! Packs the FMI 2.0 Co-Simulation FMUs `target/fmu/MRBrakePedal.fmu`,
//! `MRBrakeBench.fmu` and `MRBrakeDriver.fmu`, and the SSP 1.0 archive
//! `target/fmu/PedalOnBench.ssp` that couples them.
//!
//! On every build of the package (`cargo build`, `cargo test`, ...) this
//! script runs a nested `cargo build --lib --release --no-default-features`
//! of the same package into `target/fmu-build`, loads the cdylib it built and
//! asks it for each model's identifier, model description and documentation
//! page and for the SSP's system structure (the exported function
//! `mrpedal_fmu_text`, as cargo-fmi extracts metadata from the built
//! library), then zips them, each FMU with the physics reference
//! `docs/model.md` as `documentation/model.md` (the descriptions cite it). The XML therefore comes from the very binary it
//! is packed with; the same binary serves all three FMUs under their own
//! names, and picks the model by the GUID the master passes. The nested build is marked with
//! `MRPEDAL_FMU_NESTED` so it does not recurse, runs without the outer
//! build's `CARGO_*` variables except the job server's, and cargo decides
//! itself what to rebuild: `rerun-if-changed` covers every input, so the FMU
//! cannot be stale.
//!
//! With the cross toolchains that `.ci/cross/toolchains.sh` records in
//! `target/cross-tools/` (`fmu/cross.rs`), the linux64 binary is built by
//! cargo-zigbuild for a glibc floor of 2.17 and a win64 DLL is built beside it;
//! without them the native binary alone, with a cargo warning.

use std::ffi::{CStr, c_char, c_int};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "fmu/cross.rs"]
mod cross;

const NESTED: &str = "MRPEDAL_FMU_NESTED";
/// The physics reference every FMU carries in its `documentation/`.
const PHYSICS: &str = "docs/model.md";

fn main() {
    for input in [
        "build.rs",
        "Cargo.toml",
        "Cargo.lock",
        "src",
        "fmu",
        PHYSICS,
    ] {
        println!("cargo:rerun-if-changed={input}");
    }
    println!("cargo:rerun-if-env-changed={NESTED}");
    let manifest_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let target_dir = target_dir(&manifest_dir);
    let fmu_dir = target_dir.join("fmu");
    // Tests find the archives through these.
    println!(
        "cargo:rustc-env=MRPEDAL_FMU={}",
        fmu_dir.join("MRBrakePedal.fmu").display()
    );
    println!("cargo:rustc-env=MRPEDAL_FMU_DIR={}", fmu_dir.display());
    if std::env::var_os(NESTED).is_some() {
        return;
    }

    // Portable binaries (docs/fmu.md, "Platforms"): the toolchains that
    // .ci/cross/toolchains.sh recorded, or the native build alone.
    let cross = cross::Toolchains::recorded(&target_dir.join("cross-tools"));
    let (library, win64) = cross::build_all(&manifest_dir, &target_dir, &cross);
    let (models, ssd) = texts_from(&library);
    let binary = std::fs::read(&library).expect("the nested build's cdylib");
    let win64 = win64.map(|dll| std::fs::read(dll).expect("the nested win64 build's DLL"));
    let physics = std::fs::read(manifest_dir.join(PHYSICS)).expect("docs/model.md");
    std::fs::create_dir_all(&fmu_dir).expect("target/fmu");
    let mut fmus = Vec::new();
    for model in &models {
        let archive = fmu_archive(model, &binary, win64.as_deref(), &physics);
        write_into_place(&fmu_dir, &format!("{}.fmu", model.identifier), &archive);
        fmus.push((format!("resources/{}.fmu", model.identifier), archive));
    }
    let mut entries: Vec<(&str, &[u8], u32)> = vec![("SystemStructure.ssd", ssd.as_bytes(), 0o644)];
    entries.extend(
        fmus.iter()
            .map(|(name, bytes)| (name.as_str(), bytes.as_slice(), 0o644)),
    );
    write_into_place(&fmu_dir, "PedalOnBench.ssp", &zip_of(&entries));
}

/// One model's texts, as the library reports them.
struct ModelTexts {
    identifier: String,
    xml: String,
    html: String,
}

/// Writes `bytes` as `dir/name` through a temporary file, so a reader never sees half an archive.
fn write_into_place(dir: &Path, name: &str, bytes: &[u8]) {
    let partial = dir.join(format!("{name}.{}.part", std::process::id()));
    std::fs::write(&partial, bytes).expect("write the archive");
    std::fs::rename(&partial, dir.join(name)).expect("move the archive into place");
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

/// `cargo build --lib --release --no-default-features --offline` of this package into
/// `target`, without the outer build's `CARGO_*` and `RUSTC_*` variables but the job
/// server's: `program` is cargo, or `cargo-zigbuild` with `first` = `zigbuild`.
fn nested_command(program: &Path, first: &str, manifest_dir: &Path, target: &Path) -> Command {
    let mut command = Command::new(program);
    command
        .arg(first)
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
    command
}

/// Runs a nested build; panics with its output when it fails.
fn run_nested(mut command: Command, what: &str) {
    let output = command
        .output()
        .unwrap_or_else(|e| panic!("run the nested {what} build ({command:?}): {e}"));
    if !output.status.success() {
        panic!(
            "nested {what} FMU build failed ({}):\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        );
    }
}

/// The FMU of one model: its XML, the shared binary under its identifier, its documentation.
/// With `win64`, the Windows DLL beside it as `binaries/win64/<identifier>.dll`.
fn fmu_archive(model: &ModelTexts, binary: &[u8], win64: Option<&[u8]>, physics: &[u8]) -> Vec<u8> {
    let platform = match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86") => "linux32",
        ("windows", "x86_64") => "win64",
        ("macos", _) => "darwin64",
        _ => "linux64",
    };
    let library = format!(
        "binaries/{platform}/{}{}",
        model.identifier,
        std::env::consts::DLL_SUFFIX
    );
    let dll = format!("binaries/win64/{}.dll", model.identifier);
    let mut entries = vec![
        ("modelDescription.xml", model.xml.as_bytes(), 0o644),
        (library.as_str(), binary, 0o755),
    ];
    if let Some(win64) = win64 {
        entries.push((dll.as_str(), win64, 0o755));
    }
    entries.extend([
        ("documentation/index.html", model.html.as_bytes(), 0o644),
        ("documentation/model.md", physics, 0o644),
    ]);
    zip_of(&entries)
}

/// A deflated zip archive of `(name, bytes, mode)` entries, with fixed times (reproducible).
fn zip_of(entries: &[(&str, &[u8], u32)]) -> Vec<u8> {
    use zip::write::SimpleFileOptions;
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    for &(name, bytes, mode) in entries {
        zip.start_file(name, options.unix_permissions(mode))
            .expect("zip entry");
        zip.write_all(bytes).expect("zip write");
    }
    zip.finish().expect("finish the archive").into_inner()
}

/// Every model's texts and the SSP's system structure, as the library reports them.
fn texts_from(library: &Path) -> (Vec<ModelTexts>, String) {
    type Text = unsafe extern "C" fn(c_int, c_int) -> *const c_char;
    // SAFETY: the library this package just built; its initialisers are
    // Rust statics, and the function returns NUL-terminated strings owned by
    // the library (or NULL past the last model), copied before it is unloaded.
    unsafe {
        let lib = libloading::Library::new(library).expect("load the nested build's cdylib");
        let f: libloading::Symbol<Text> = lib.get(b"mrpedal_fmu_text").expect("mrpedal_fmu_text");
        let text = |k: c_int, what: c_int| -> Option<String> {
            let p = f(k, what);
            (!p.is_null()).then(|| CStr::from_ptr(p).to_str().expect("UTF-8").to_owned())
        };
        let mut models = Vec::new();
        while let Some(identifier) = text(models.len() as c_int, 0) {
            let k = models.len() as c_int;
            models.push(ModelTexts {
                identifier,
                xml: text(k, 1).expect("a model description"),
                html: text(k, 2).expect("a documentation page"),
            });
        }
        (models, text(-1, 0).expect("the system structure"))
    }
}
