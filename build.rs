//! Packs the FMI 2.0 Co-Simulation FMU `target/fmu/MRBrakePedal.fmu`.
//!
//! On every build of the package (`cargo build`, `cargo test`, ...) this
//! script runs a nested `cargo build --lib --release --no-default-features`
//! of the same package into `target/fmu-build`, then zips the cdylib with the
//! model description (generated from `src/fmi/variables.rs`, the same table
//! the library uses at run time) and the documentation. The nested build is
//! marked with `MRPEDAL_FMU_NESTED` so it does not recurse, and runs without
//! the outer build's `CARGO_*` variables. `rerun-if-changed` covers every
//! input (sources, manifest, lock file, documentation template), and the
//! nested cargo decides itself what to rebuild: the FMU cannot be stale.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

#[allow(dead_code, clippy::too_many_arguments)]
mod description {
    include!("src/fmi/variables.rs");
    include!("src/fmi/xml.rs");
}

const NESTED: &str = "MRPEDAL_FMU_NESTED";

fn main() {
    for input in ["build.rs", "Cargo.toml", "Cargo.lock", "src", "fmu"] {
        println!("cargo:rerun-if-changed={input}");
    }
    println!("cargo:rerun-if-env-changed={NESTED}");
    if std::env::var_os(NESTED).is_some() {
        return;
    }
    let manifest_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let target_dir = target_dir(&manifest_dir);
    let fmu_dir = target_dir.join("fmu");
    let fmu = fmu_dir.join("MRBrakePedal.fmu");
    // Tests find the archive through this.
    println!("cargo:rustc-env=MRPEDAL_FMU={}", fmu.display());

    let library = nested_build(&manifest_dir, &target_dir.join("fmu-build"));
    let version = std::env::var("CARGO_PKG_VERSION").expect("cargo sets it");
    let (xml, guid) = description::model_description(&version);
    let template = std::fs::read_to_string(manifest_dir.join("fmu/documentation/index.html"))
        .expect("fmu/documentation/index.html");
    let html = template
        .replace("@VERSION@", &version)
        .replace("@GUID@", &guid)
        .replace("@VARIABLES@", &variables_html());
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
        // CARGO_HOME says where the registry is: the nested cargo needs it.
        if (key.starts_with("CARGO_") && key != "CARGO_HOME")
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

fn variables_html() -> String {
    use description::{Causality, Kind, Variability};
    let mut rows = String::new();
    for (vr, v) in description::variables().iter().enumerate() {
        let causality = match v.causality {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
        };
        let variability = match v.variability {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        };
        let (kind, unit, start, range) = match v.kind {
            Kind::Real {
                unit,
                start,
                min,
                max,
                ..
            } => (
                "Real",
                unit.to_string(),
                start
                    .map(|s| s.to_string())
                    .unwrap_or("(calculated)".into()),
                format!("{min} … {max}"),
            ),
            Kind::Integer { start, min, max } => (
                "Integer",
                String::new(),
                start.to_string(),
                format!("{min} … {max}"),
            ),
            Kind::Boolean { start } => (
                "Boolean",
                String::new(),
                start
                    .map(|s| s.to_string())
                    .unwrap_or("(calculated)".into()),
                String::new(),
            ),
            Kind::Enumeration { start } => (
                "Enumeration",
                String::new(),
                description::CONTROLLER_MODES[(start - 1) as usize]
                    .0
                    .to_string(),
                "1 … 5".into(),
            ),
            Kind::String { start } => (
                "String",
                String::new(),
                format!("\"{start}\""),
                String::new(),
            ),
        };
        let description = v
            .description
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;");
        rows.push_str(&format!(
            "<tr><td>{vr}</td><td><code>{}</code></td><td>{causality}</td><td>{variability}</td><td>{kind}</td><td>{unit}</td><td>{start}</td><td>{range}</td><td>{description}</td></tr>\n",
            v.name
        ));
    }
    rows
}
