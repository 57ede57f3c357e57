//! `--report DIR` writes one self-contained `report.html` a person opens in
//! any browser: checked here in a real one (headless Chromium from Debian's
//! packages, found and installed by `.ci/system-packages.sh` as
//! `tests/run_all.sh` runs it), for the pedal and the damper rig.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use mrpedal::measurement::ModelUnderTest;
use mrpedal::measurement::rigs::damper::{CommandUnit, DamperRigModel};

use crate::cli::{added, mrpedal_ok, synth_hidden_friction};

/// The browser `.ci/system-packages.sh` finds (what it installs when missing).
fn chromium() -> PathBuf {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join(".ci/system-packages.sh");
    let out = Command::new("bash")
        .arg("-c")
        .arg(r#"source "$0" && chromium_binary"#)
        .arg(&script)
        .output()
        .expect("bash runs the helper script");
    let path = String::from_utf8_lossy(&out.stdout).trim().to_string();
    assert!(
        out.status.success() && !path.is_empty(),
        "no headless Chromium: install it with `bash .ci/system-packages.sh` (tests/run_all.sh does)"
    );
    PathBuf::from(path)
}

/// Chromium on the page: its DOM after loading (`--dump-dom`) and a screenshot.
fn render(page: &Path, shot: &Path) -> String {
    let run = |what: &str| -> Output {
        let profile = tempfile::tempdir().unwrap();
        Command::new(chromium())
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--no-first-run",
                "--window-size=1200,900",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .arg(what)
            .arg(format!("file://{}", page.display()))
            .output()
            .expect("run chromium")
    };
    let dom = run("--dump-dom");
    assert!(
        dom.status.success(),
        "{}",
        String::from_utf8_lossy(&dom.stderr)
    );
    let out = run(&format!("--screenshot={}", shot.display()));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&dom.stdout).to_string()
}

/// What every report must be: self-contained, the verdict first, the parts a person reads.
fn check_report(dir: &Path, must: &[&str]) {
    let page = dir.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    // No network and no script: nothing to fetch, nothing to run.
    for banned in [
        "<script",
        "<link",
        "src=\"http",
        "href=\"http",
        "url(",
        "<img",
    ] {
        assert!(!html.contains(banned), "report.html has `{banned}`");
    }
    let verdict = html.find("class=\"verdict").expect("a verdict box");
    let first_section = html.find("<h2>").expect("sections");
    assert!(verdict < first_section, "the verdict comes first");
    for m in must {
        assert!(html.contains(m), "report.html lacks `{m}`");
    }
    let shot = dir.join("shot.png");
    let dom = render(&page, &shot);
    // The browser parsed it: the verdict and the inline charts are in its DOM.
    assert!(dom.contains("class=\"verdict"), "the DOM lacks the verdict");
    let charts = dom.matches("<svg").count();
    assert!(charts >= 6, "{charts} charts in the DOM");
    let png = std::fs::read(&shot).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "a PNG screenshot");
    // A blank 1200×900 page compresses to a few kB; charts and text do not.
    assert!(png.len() > 30_000, "screenshot of {} bytes", png.len());
}

#[test]
fn the_pedal_calibrate_report_renders_in_a_browser() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    synth_hidden_friction(d, "ramp-high");
    mrpedal_ok(
        &[
            "calibrate",
            "d.csv",
            "--effects",
            "spring,viscous,coil_lag,hysteresis,inertia",
            "--report",
            "rep",
        ],
        d,
    );
    check_report(
        &d.join("rep"),
        &[
            "Rounds",
            "+ friction",
            "regime",
            "Worst window 1",
            "Residual analysis",
            "Autocorrelation of the residual",
            "What is left",
        ],
    );
    assert!(d.join("rep/index.md").exists());
}

/// A damper on a test machine: a Bouc–Wen damper with a lagging command, its
/// load cell 40 N off, under a displacement of two sines and a switched command.
fn damper_record() -> String {
    let mut truth = DamperRigModel::bingham(CommandUnit::Ampere);
    for name in ["preyield_hysteresis", "command_lag"] {
        let e = truth.effect(name).unwrap();
        truth.set_enabled(e, true);
    }
    let n = 6000;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * 5e-4).collect();
    let x: Vec<f64> = time
        .iter()
        .map(|t| 0.01 * (7.0 * t).sin() + 0.004 * (31.0 * t).sin())
        .collect();
    let v: Vec<f64> = time
        .iter()
        .map(|t| 0.07 * (7.0 * t).cos() + 0.124 * (31.0 * t).cos())
        .collect();
    let u: Vec<f64> = time
        .iter()
        .map(|t| if (t * 2.3).fract() < 0.5 { 0.2 } else { 1.4 })
        .collect();
    let f = truth.force(&time, &x, &v, &u);
    let mut csv = String::from("time,displacement,velocity,command,force\n");
    for k in 0..n {
        let noise = 2.0 * ((k * 7919 % 1000) as f64 / 1000.0 - 0.5);
        csv.push_str(&format!(
            "{:.5},{:.7},{:.6},{:.4},{:.3}\n",
            time[k],
            x[k],
            v[k],
            u[k],
            f[k] + 40.0 + noise
        ));
    }
    csv
}

#[test]
fn the_damper_calibrate_report_renders_in_a_browser() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("damper.csv"), damper_record()).unwrap();
    let out = mrpedal_ok(
        &[
            "calibrate",
            "damper.csv",
            "--rig",
            "damper",
            "--holdout",
            "0.2",
            "--report",
            "rep",
            "--json",
        ],
        d,
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let added = added(&v);
    assert!(added.contains(&"sensor.force_offset"), "{added:?}");
    check_report(
        &d.join("rep"),
        &[
            "Rounds",
            "+ sensor.force_offset",
            "direction=extension",
            "Worst window 1",
            "Residual analysis",
            "Force loops by round",
        ],
    );
}
