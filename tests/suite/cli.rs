//! Running the `mrpedal` command line from the tests: the binary in a working
//! directory, the records it reads, and what its `--json` says it added.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `mrpedal ARGS` run in `dir`, whatever its exit status.
pub fn mrpedal(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mrpedal"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run mrpedal")
}

/// `mrpedal ARGS` run in `dir`, which must succeed.
pub fn mrpedal_ok(args: &[&str], dir: &Path) -> Output {
    let out = mrpedal(args, dir);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    out
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Writes `text` as `dir/name` and returns its path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// `d.csv`: a pedal record of `scenario` with a 20 N friction the model will lack.
pub fn synth_hidden_friction(dir: &Path, scenario: &str) {
    mrpedal_ok(
        &[
            "synth",
            "--scenario",
            scenario,
            "--hidden",
            "friction",
            "--effect-param",
            "friction.force=20",
            "--out",
            "d.csv",
        ],
        dir,
    );
}

/// The effects a calibrate's JSON says it switched on (physical and `sensor.*`).
pub fn added(v: &serde_json::Value) -> Vec<&str> {
    v["added"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|a| a.as_str())
        .collect()
}
