//! Running the `mrpedal` command line from the tests: the binary in a working
//! directory, the records it reads, and what its `--json` says it added;
//! and how every command treats its outputs and its streams (issue 20).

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
            "friction_force=20",
            "--out",
            "d.csv",
        ],
        dir,
    );
}

/// The effects a calibrate's JSON says it switched on (physical and `sensor_*`).
pub fn added(v: &serde_json::Value) -> Vec<&str> {
    v["added"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|a| a.as_str())
        .collect()
}

/// The names in `dir`, sorted (hidden ones too: a temporary file left behind shows).
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A record with a friction the model lacks, in a fresh folder that also
/// holds `afile`, a file where a folder is needed.
fn record_and_a_file() -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    synth_hidden_friction(tmp.path(), "ramp-high");
    std::fs::write(tmp.path().join("afile"), "").unwrap();
    tmp
}

const MODEL: [&str; 2] = ["--effects", "spring,viscous,coil_lag,hysteresis,inertia"];

/// Issue 20, 2: a report goes into folders that do not exist yet (made).
#[test]
fn a_report_goes_into_folders_made_for_it() {
    let tmp = record_and_a_file();
    let d = tmp.path();
    for (k, command) in ["compare", "diagnose"].into_iter().enumerate() {
        let report = format!("new{k}/sub");
        let o = mrpedal(&[command, "d.csv", "--report", &report], d);
        assert!(o.status.success(), "{command}: {}", stderr(&o));
        assert!(d.join(&report).join("report.html").exists(), "{command}");
    }
    assert!(
        !listing(d).iter().any(|n| n.starts_with('.')),
        "{:?}",
        listing(d)
    );
}

/// Issue 20, 2: a command that fails leaves nothing new behind (the
/// parameter file of a fit whose report cannot be written).
#[test]
fn a_failed_command_leaves_nothing_behind() {
    let tmp = record_and_a_file();
    let d = tmp.path();
    let before = listing(d);
    let mut args = vec![
        "fit", "d.csv", "--add", "friction", "--out", "p.json", "--report", "afile",
    ];
    args.extend(MODEL);
    let o = mrpedal(&args, d);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("afile"), "{}", stderr(&o));
    assert_eq!(listing(d), before, "a failed fit left something");
}

/// Issue 20, 2: an output that cannot be written is said before the work
/// (no calibrate round runs, no simulation).
#[test]
fn outputs_are_checked_before_the_work() {
    let tmp = record_and_a_file();
    let d = tmp.path();
    let before = listing(d);
    for args in [
        &["calibrate", "d.csv", "--out", "afile/x.json"][..],
        &["fit", "d.csv", "--add", "friction", "--out", "afile/x.json"],
        &["simulate", "--scenario", "ramp-low", "--out", "afile/x.csv"],
        &["synth", "--scenario", "ramp-low", "--out", "afile/x.csv"],
        &["paper", "--plots", "afile/figs"],
    ] {
        let started = std::time::Instant::now();
        let o = mrpedal(args, d);
        assert!(!o.status.success(), "{args:?}");
        assert!(stderr(&o).contains("afile"), "{}", stderr(&o));
        let printed = String::from_utf8_lossy(&o.stdout);
        assert!(printed.is_empty(), "{args:?} worked first: {printed}");
        let took = started.elapsed().as_secs_f64();
        assert!(took < 1.0, "{args:?}: {took} s");
    }
    assert_eq!(listing(d), before);
}

/// Issue 20, 2: `-` is standard output where the output is one stream; the
/// command's own text goes to standard error; no file called `-`.
#[test]
fn a_dash_is_standard_output() {
    let tmp = record_and_a_file();
    let d = tmp.path();
    let before = listing(d);
    let o = mrpedal(&["simulate", "--scenario", "ramp-low", "--out", "-"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = String::from_utf8(o.stdout).unwrap();
    assert!(
        csv.lines()
            .any(|l| l.starts_with("time,pedal_displacement")),
        "{csv}"
    );
    let o = mrpedal(&["synth", "--scenario", "ramp-low", "--out", "-"], d);
    assert!(
        o.status.success() && o.stdout.starts_with(b"# "),
        "{}",
        stderr(&o)
    );
    let mut args = vec!["fit", "d.csv", "--add", "friction", "--out", "-"];
    args.extend(MODEL);
    let o = mrpedal(&args, d);
    assert!(o.status.success(), "{}", stderr(&o));
    let file: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(file["format"], "mrpedal-parameters");
    assert!(stderr(&o).contains("added [friction]"), "{}", stderr(&o));
    args.push("--json");
    let o = mrpedal(&args, d);
    assert!(
        !o.status.success() && stderr(&o).contains("--json"),
        "{}",
        stderr(&o)
    );
    let o = mrpedal(&["compare", "d.csv", "--report", "-"], d);
    assert!(
        !o.status.success() && stderr(&o).contains("folder"),
        "{}",
        stderr(&o)
    );
    assert_eq!(listing(d), before, "`-` wrote a file");
}

/// Issue 20, 2: `--force` replaces a report folder whole (no chart of an
/// earlier run stays); without it nothing changes; a folder holding what a
/// report does not write is not replaced.
#[test]
fn force_replaces_a_report_folder_whole() {
    let tmp = record_and_a_file();
    let d = tmp.path();
    std::fs::create_dir(d.join("rep")).unwrap();
    std::fs::write(d.join("rep/stale.svg"), "an earlier run").unwrap();
    let o = mrpedal(&["compare", "d.csv", "--report", "rep"], d);
    assert!(
        !o.status.success() && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(listing(&d.join("rep")), ["stale.svg"]);
    let o = mrpedal(&["compare", "d.csv", "--report", "rep", "--force"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let now = listing(&d.join("rep"));
    assert!(
        !now.contains(&"stale.svg".to_string()) && now.contains(&"report.html".to_string()),
        "{now:?}"
    );
    std::fs::write(d.join("rep/notes.txt"), "mine").unwrap();
    let o = mrpedal(&["compare", "d.csv", "--report", "rep", "--force"], d);
    assert!(
        !o.status.success() && stderr(&o).contains("notes.txt"),
        "{}",
        stderr(&o)
    );
    assert!(d.join("rep/notes.txt").exists());
    assert!(
        !listing(d).iter().any(|n| n.starts_with('.')),
        "{:?}",
        listing(d)
    );
}

/// Issue 20, 2: an error says each cause once.
#[test]
fn an_error_says_each_cause_once() {
    let tmp = record_and_a_file();
    let d = tmp.path();
    for args in [
        &["compare", "d.csv", "--params", "nope.json"][..],
        &[
            "simulate",
            "--scenario",
            "ramp-low",
            "--params",
            "nope.json",
            "--out",
            "s.csv",
        ],
    ] {
        let o = mrpedal(args, d);
        let e = stderr(&o);
        let cause = std::io::Error::from(std::io::ErrorKind::NotFound).to_string();
        assert!(!o.status.success() && e.contains("nope.json"), "{e}");
        let said = e.matches("(os error 2)").count();
        assert_eq!(said, 1, "{args:?}: {e} ({cause})");
    }
}

/// Issue 20, 9: a reader that goes away ends every command quietly: no
/// panic, no message, status 0 or the SIGPIPE of any command-line tool.
#[test]
fn a_closed_pipe_ends_quietly() {
    use std::process::Stdio;
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    synth_hidden_friction(d, "ramp-low");
    for args in [
        &["paper"][..],
        &["paper", "--json"],
        &["effects"],
        &["simulate", "--scenario", "ramp-low", "--out", "-"],
        &["compare", "d.csv"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_mrpedal"))
            .args(args)
            .current_dir(d)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before the first line.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.is_empty(), "{args:?}: {e}");
        #[cfg(unix)]
        {
            use std::os::unix::process::ExitStatusExt;
            let quiet = out.status.success() || out.status.signal() == Some(libc::SIGPIPE);
            assert!(quiet, "{args:?}: {:?}", out.status);
        }
    }
}

/// Issue 20, 10: `paper --plots` does not replace a folder without
/// `--force`, and with it replaces the whole folder.
#[test]
fn paper_plots_replace_a_folder_only_with_force() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::create_dir(d.join("figs")).unwrap();
    std::fs::write(d.join("figs/fig99_old.svg"), "an earlier run").unwrap();
    let o = mrpedal(&["paper", "--plots", "figs"], d);
    assert!(
        !o.status.success() && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    assert!(o.stdout.is_empty(), "the experiments ran first");
    assert_eq!(listing(&d.join("figs")), ["fig99_old.svg"]);
    let o = mrpedal(&["paper", "--plots", "figs", "--force"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let figures = listing(&d.join("figs"));
    assert!(
        figures.len() > 3 && !figures.contains(&"fig99_old.svg".to_string()),
        "{figures:?}"
    );
    assert!(figures.iter().all(|f| f.ends_with(".svg")), "{figures:?}");
    assert_eq!(listing(d), ["figs"]);
}
