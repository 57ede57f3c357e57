//! `--report DIR` writes one self-contained `report.html` a person opens in
//! any browser: checked here in a real one (headless Chromium from Debian's
//! packages, found and installed by `.ci/system-packages.sh` as
//! `tests/run_all.sh` runs it), for the pedal and the damper rig: under
//! 1.5 MB with no chart written twice, every title and legend inside its
//! chart as the browser draws it, the measured drawn over the model, the
//! residual coloured by regime, mm and mm/s, "no change" when nothing
//! changed, a verdict box that says what the message says, and where the
//! report came from. The paper's figures, drawn by the same chart module
//! (`src/plot.rs`), are checked here too.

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

/// Chromium on the page: its DOM after loading and running its scripts.
fn dump_dom(page: &Path) -> String {
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
        ])
        .arg("--window-size=1200,900")
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("run chromium");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).to_string()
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

/// What `report.html` must stay under (issue 20: it was 3.9 MB, 5.0 MB for
/// the README's calibrate, with the same charts again in 33 SVG files).
const MAX_REPORT_BYTES: usize = 1_500_000;

/// The SVG files in `dir`.
fn svg_files(dir: &Path) -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    out.sort();
    out
}

/// Where the browser draws each chart's texts, measured by a script in a
/// copy of the page (the report itself has none).
#[derive(Debug, serde::Deserialize)]
struct TextFit {
    texts: usize,
    titles: usize,
    /// `chart: "text" [left, right] of width`, for every text drawn outside its SVG.
    outside: Vec<String>,
}

const MEASURE_TEXTS: &str = r#"<script>
(function () {
  var outside = [], texts = 0, titles = 0;
  document.querySelectorAll('svg').forEach(function (svg, i) {
    var box = svg.getBoundingClientRect();
    var holder = svg.closest('[id]');
    var name = holder ? holder.id : 'svg ' + i;
    svg.querySelectorAll('text').forEach(function (t) {
      texts++;
      if (t.getAttribute('class') === 'title') titles++;
      var b = t.getBoundingClientRect();
      if (b.width === 0) return;
      if (b.left < box.left - 0.5 || b.right > box.right + 0.5 ||
          b.top < box.top - 0.5 || b.bottom > box.bottom + 0.5)
        outside.push(name + ': "' + t.textContent.trim() + '" [' + Math.round(b.left - box.left) +
                     ', ' + Math.round(b.right - box.left) + '] of ' + Math.round(box.width));
    });
  });
  var pre = document.createElement('pre');
  pre.id = 'text-fit';
  pre.textContent = JSON.stringify({texts: texts, titles: titles, outside: outside});
  document.body.appendChild(pre);
})();
</script>"#;

fn text_fit(page: &Path) -> TextFit {
    let html = std::fs::read_to_string(page).unwrap();
    let measured = page.with_file_name("measure-texts.html");
    std::fs::write(
        &measured,
        html.replace("</body>", &format!("{MEASURE_TEXTS}</body>")),
    )
    .unwrap();
    let dom = dump_dom(&measured);
    let _ = std::fs::remove_file(&measured);
    let marker = "<pre id=\"text-fit\">";
    let start = dom.find(marker).expect("the script ran") + marker.len();
    let end = start + dom[start..].find("</pre>").unwrap();
    let json = dom[start..end]
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"))
}

/// What every report must be: self-contained, the verdict first, the parts a
/// person reads, one small file whose texts all fit their charts.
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
    // One file, small, and no chart written a second time beside it.
    let bytes = html.len();
    assert!(bytes < MAX_REPORT_BYTES, "report.html is {bytes} bytes");
    assert_eq!(
        svg_files(dir),
        Vec::<String>::new(),
        "SVG files beside report.html"
    );
    assert!(html.contains("<h2>Provenance</h2>"), "no provenance");
    let fit = text_fit(&page);
    assert!(fit.titles > 0, "no chart titles found: {fit:?}");
    assert!(
        fit.outside.is_empty(),
        "texts outside their charts: {:#?}",
        fit.outside
    );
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
    assert!(added.contains(&"sensor_force_offset"), "{added:?}");
    check_report(
        &d.join("rep"),
        &[
            "Rounds",
            "+ sensor_force_offset",
            "direction=extension",
            "Worst window 1",
            "Residual analysis",
            "Force loops by round",
        ],
    );
}

/// The README's calibrate: 14 s of the intermittent scenario with a 20 N
/// friction the model lacks, 30 % held out (three comparisons drawn: after,
/// before, validation); its report folder `rep` in `d`.
fn readme_calibrate(d: &Path) -> String {
    synth_hidden_friction(d, "intermittent");
    mrpedal_ok(
        &[
            "calibrate",
            "d.csv",
            "--effects",
            "spring,viscous,coil_lag,hysteresis,inertia",
            "--holdout",
            "0.3",
            "--report",
            "rep",
        ],
        d,
    );
    std::fs::read_to_string(d.join("rep/report.html")).unwrap()
}

/// The chart `id` of a page: its `<svg>…</svg>`.
fn chart<'a>(html: &'a str, id: &str) -> &'a str {
    let start = html
        .find(&format!("<div class=\"chart\" id=\"{id}\">"))
        .unwrap_or_else(|| panic!("no chart `{id}`"));
    let end = start + html[start..].find("</svg>").unwrap();
    &html[start..end]
}

/// The data of a chart: each `<path>` named by its `<title>`, with its start tag.
fn data_paths(svg: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(k) = rest.find("<path ") {
        let tag_end = k + rest[k..].find('>').unwrap();
        let tag = &rest[k..=tag_end];
        let after = &rest[tag_end + 1..];
        if let Some(title) = after.strip_prefix("<title>") {
            let label = &title[..title.find("</title>").unwrap()];
            out.push((label.to_string(), tag.to_string()));
        }
        rest = after;
    }
    out
}

fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let start = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    Some(&tag[start..start + tag[start..].find('"')?])
}

/// Issue 20: `report.html` was 3.9 MB with every chart written again as an
/// SVG file beside it. One self-contained file under 1.5 MB, no SVG files,
/// nothing it links to, for each command that writes a report.
#[test]
fn each_report_is_one_file_under_1_5_mb() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let html = readme_calibrate(d);
    assert!(
        html.len() < MAX_REPORT_BYTES,
        "calibrate: {} bytes",
        html.len()
    );
    assert_eq!(svg_files(&d.join("rep")), Vec::<String>::new());
    let mut pages = vec![("calibrate", html)];
    for (command, extra) in [
        ("compare", &[][..]),
        ("diagnose", &[][..]),
        ("fit", &["--add", "friction"][..]),
    ] {
        let dir = format!("rep_{command}");
        let mut args = vec![command, "d.csv", "--report", &dir];
        args.extend_from_slice(extra);
        mrpedal_ok(&args, d);
        pages.push((
            command,
            std::fs::read_to_string(d.join(&dir).join("report.html")).unwrap(),
        ));
        assert_eq!(svg_files(&d.join(&dir)), Vec::<String>::new(), "{command}");
    }
    assert_eq!(svg_files(&d.join("rep")), Vec::<String>::new());
    for (command, html) in &pages {
        eprintln!("{command}: report.html {} bytes", html.len());
        assert!(
            html.len() < MAX_REPORT_BYTES,
            "{command}: {} bytes",
            html.len()
        );
        assert!(
            !html.contains(".svg"),
            "{command}: the page refers to an SVG file"
        );
        assert!(
            html.matches("<svg").count() >= 8,
            "{command}: the charts are inline"
        );
    }
    // index.md links into the page instead of to files.
    let md = std::fs::read_to_string(d.join("rep/index.md")).unwrap();
    assert!(md.contains("(report.html#after_force)"), "{md}");
    assert!(!md.contains(".svg"));
}

/// Issue 20: chart titles were clipped ("Vorst window 1"). Every text of
/// every chart lies inside it as Chromium draws it, the long worst-window
/// titles wrapped.
#[test]
fn every_chart_title_fits_its_chart_in_a_browser() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let html = readme_calibrate(d);
    let fit = text_fit(&d.join("rep/report.html"));
    eprintln!("{} texts, {} title lines", fit.texts, fit.titles);
    assert!(fit.outside.is_empty(), "{:#?}", fit.outside);
    // The worst windows' titles are the long ones: each is there, in lines.
    let window = chart(&html, "after_window1");
    let lines = window.matches("class=\"title\"").count();
    assert!(lines >= 3, "the window's titles in {lines} lines");
    assert!(
        window.contains(">Worst window 1: "),
        "the title starts its first line"
    );
}

/// Issue 20: the model's line hid the measured one. The model is drawn
/// first, wide and translucent, the measured over it.
#[test]
fn the_measured_line_is_drawn_over_the_model() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let html = readme_calibrate(d);
    for id in [
        "after_force",
        "after_current",
        "after_loop",
        "after_window1",
        "round1_loops",
    ] {
        let paths = data_paths(chart(&html, id));
        let at = |label: &str| paths.iter().position(|(l, _)| l == label);
        let (Some(model), Some(measured)) = (at("model"), at("measured")) else {
            panic!("{id}: no model and measured paths: {paths:?}");
        };
        assert!(model < measured, "{id}: the measured is drawn first");
        let opacity: f64 = attribute(&paths[model].1, "stroke-opacity")
            .unwrap_or("1")
            .parse()
            .unwrap();
        let width = |k: usize| -> f64 {
            attribute(&paths[k].1, "stroke-width")
                .unwrap()
                .parse()
                .unwrap()
        };
        assert!(opacity < 1.0, "{id}: the model is opaque");
        assert!(
            width(model) > width(measured),
            "{id}: the model is not the wider"
        );
    }
}

/// Issue 20: the residual against displacement and velocity was one colour.
/// Its dots are coloured by the regimes the workflow classifies (the time
/// chart's bands), with a legend naming them.
#[test]
fn the_residual_is_coloured_by_regime_with_a_legend() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let html = readme_calibrate(d);
    let bands: Vec<(String, String)> = data_paths(chart(&html, "after_residual"))
        .into_iter()
        .filter(|(l, _)| l.starts_with("phase="))
        .collect();
    assert_eq!(bands.len(), 3, "{bands:?}");
    for id in [
        "after_residual_vs_displacement",
        "after_residual_vs_velocity",
    ] {
        let svg = chart(&html, id);
        let paths = data_paths(svg);
        let mut colours = Vec::new();
        for regime in ["pressing", "holding", "releasing"] {
            let label = format!("phase={regime}");
            let (_, tag) = paths
                .iter()
                .find(|(l, _)| *l == label)
                .unwrap_or_else(|| panic!("{id}: no dots of {label}: {paths:?}"));
            colours.push(attribute(tag, "stroke").unwrap().to_string());
            assert!(
                svg.contains("class=\"legend\"") && svg.contains(&format!(">{label}</text>")),
                "{id}: the legend lacks {label}"
            );
        }
        colours.sort();
        colours.dedup();
        assert_eq!(colours.len(), 3, "{id}: regimes share colours: {colours:?}");
    }
}

/// Issue 20: the axes were in m and m/s while the regimes are named in mm.
/// Lengths and velocities are shown in the registry's display units.
#[test]
fn motion_is_shown_in_mm_and_mm_per_s() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let html = readme_calibrate(d);
    for si in ["displacement (m)", "velocity (m/s)"] {
        assert!(!html.contains(si), "report.html has `{si}`");
    }
    for (id, unit) in [
        ("after_loop", "displacement (mm)"),
        ("after_residual_vs_displacement", "displacement (mm)"),
        ("after_force_velocity", "velocity (mm/s)"),
        ("round1_loops", "velocity (mm/s)"),
    ] {
        assert!(chart(&html, id).contains(unit), "{id} lacks `{unit}`");
    }
    // The axes span the record's stroke in mm, not a tenth of a metre.
    let ticks = chart(&html, "after_loop");
    assert!(
        ticks.contains(">\n100.0\n<") || ticks.contains(">100.0<"),
        "no 100 mm tick"
    );
}

/// A record the model as given fits: nothing is added, nothing refitted
/// (the coil warms by a few kelvin, which the noise hides), and the
/// residual still correlates with the coil current.
fn calibrate_changing_nothing(d: &Path) -> (serde_json::Value, String) {
    mrpedal_ok(
        &[
            "synth",
            "--scenario",
            "intermittent",
            "--hidden",
            "thermal",
            "--out",
            "d.csv",
        ],
        d,
    );
    let out = mrpedal_ok(&["calibrate", "d.csv", "--report", "rep", "--json"], d);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    (
        v,
        std::fs::read_to_string(d.join("rep/report.html")).unwrap(),
    )
}

/// The part of a page under heading `h2`, to the next heading.
fn section<'a>(html: &'a str, h2: &str) -> &'a str {
    let start = html
        .find(&format!("<h2>{h2}</h2>"))
        .unwrap_or_else(|| panic!("no section {h2}"));
    let end = html[start + 4..]
        .find("<h2>")
        .map_or(html.len(), |k| start + 4 + k);
    &html[start..end]
}

/// Issue 20: when nothing was added the parameters table was empty and
/// "before" repeated "after". Both say "no change", and nothing is drawn twice.
#[test]
fn a_calibration_that_changes_nothing_says_no_change() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (v, html) = calibrate_changing_nothing(d);
    assert_eq!(added(&v), Vec::<&str>::new(), "{}", v["summary"]);
    assert_eq!(v["rounds"].as_array().unwrap().len(), 1);
    let parameters = section(&html, "Parameters");
    assert!(parameters.contains("No change"), "{parameters}");
    assert!(
        !parameters.contains("<table>"),
        "an empty table: {parameters}"
    );
    let before = section(&html, "Before");
    assert!(before.contains("No change"), "{before}");
    assert!(!before.contains("<svg"), "before draws the after again");
    assert!(!html.contains("id=\"before_"), "before's charts are there");
    let md = std::fs::read_to_string(d.join("rep/index.md")).unwrap();
    assert!(md.matches("No change").count() >= 2, "{md}");
}

/// Issue 20: a green "At the noise" box stood beside "the residual still
/// correlates with coil_current rate". The box's colour and word and the
/// message come from one reading of the verdict and the residual analysis.
#[test]
fn the_verdict_box_agrees_with_the_residual_analysis() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (v, html) = calibrate_changing_nothing(d);
    let message = v["adequacy"]["message"].as_str().unwrap();
    // The record's residual is at the noise in size but correlated with an input.
    assert_eq!(v["adequacy"]["verdict"], "at-noise", "{message}");
    let correlated: Vec<&str> = (v["adequacy"]["residual_analysis"]["cross"]
        .as_array()
        .unwrap())
    .iter()
    .filter(|c| c["peak"].as_f64().unwrap().abs() > c["bound"].as_f64().unwrap())
    .map(|c| c["input"].as_str().unwrap())
    .collect();
    assert!(
        !correlated.is_empty(),
        "the record no longer shows the case: {message}"
    );
    let start = html.find("<div class=\"verdict").unwrap();
    let bx = &html[start..start + html[start..].find("</div>").unwrap()];
    assert!(!bx.contains("verdict at-noise"), "a green box: {bx}");
    assert!(bx.contains("verdict shape-left"), "{bx}");
    assert!(
        bx.contains("<b>At the noise in size, not in shape</b>"),
        "{bx}"
    );
    assert!(
        message.starts_with("at the noise in size, not in shape"),
        "{message}"
    );
    assert!(
        message.contains(&format!("still correlates with {}", correlated[0])),
        "{message}"
    );
    // Nor does the summary say nothing is missing.
    let summary = v["summary"].as_str().unwrap();
    assert!(
        !summary.contains("nothing significant is missing"),
        "{summary}"
    );
    // A residual independent of every input stays green: the README's record.
    let clean = tempfile::tempdir().unwrap();
    let html = readme_calibrate(clean.path());
    let start = html.find("<div class=\"verdict").unwrap();
    let bx = &html[start..start + html[start..].find("</div>").unwrap()];
    assert!(
        bx.contains("verdict at-noise") && !bx.contains("correlates"),
        "{bx}"
    );
}

/// Issue 20: the report said nothing of what made it. Its provenance: the
/// tool and version, the command line, the date, the input file, and how
/// each column and unit was read (here a renamed force column and a
/// displacement in mm).
#[test]
fn the_report_says_where_it_came_from() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    synth_hidden_friction(d, "ramp-high");
    // The same record as another rig would log it: force as `F`, displacement in mm.
    let text = std::fs::read_to_string(d.join("d.csv")).unwrap();
    let mut lines = text.lines();
    let mut out = String::new();
    let mut header: Vec<String> = Vec::new();
    for line in lines.by_ref() {
        if line.starts_with('#') {
            out.push_str(line);
            out.push('\n');
        } else {
            header = line.split(',').map(str::to_string).collect();
            break;
        }
    }
    let s = header
        .iter()
        .position(|h| h == "pedal_displacement")
        .unwrap();
    let renamed: Vec<&str> = header
        .iter()
        .map(|h| if h == "pedal_force" { "F" } else { h.as_str() })
        .collect();
    out.push_str(&renamed.join(","));
    out.push('\n');
    for line in lines {
        let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
        cells[s] = format!("{}", cells[s].parse::<f64>().unwrap() * 1e3);
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    std::fs::write(d.join("rig log.csv"), out).unwrap();
    mrpedal_ok(
        &[
            "calibrate",
            "rig log.csv",
            "--column",
            "pedal_force=F",
            "--unit",
            "pedal_displacement=mm",
            "--report",
            "rep",
        ],
        d,
    );
    let html = std::fs::read_to_string(d.join("rep/report.html")).unwrap();
    let p = section(&html, "Provenance");
    for must in [
        format!("mrpedal {}", env!("CARGO_PKG_VERSION")),
        "calibrate 'rig log.csv' --column pedal_force=F --unit pedal_displacement=mm --report rep"
            .to_string(),
        "<td>pedal_force</td><td>F</td><td>N (SI, the default)</td>".to_string(),
        "<td>pedal_displacement</td><td>pedal_displacement</td><td>mm (--unit)</td>".to_string(),
        "<td>rig log.csv (".to_string(),
        "<td>rig</td><td>pedal</td>".to_string(),
        "scenario: ramp-high".to_string(),
    ] {
        assert!(p.contains(&must), "provenance lacks `{must}`: {p}");
    }
    let date = p.find("<td>date</td><td>").expect("a date") + 17;
    let day = &p[date..date + 10];
    assert!(
        day.len() == 10
            && day.chars().enumerate().all(|(k, c)| if k == 4 || k == 7 {
                c == '-'
            } else {
                c.is_ascii_digit()
            }),
        "date `{day}`"
    );
    let md = std::fs::read_to_string(d.join("rep/index.md")).unwrap();
    assert!(
        md.contains("## Provenance") && md.contains("pedal_force=F"),
        "{md}"
    );
}

/// Issue 20, item 10: `paper --plots` wrote SVGs of 57–670 KB, Fig. 16(b)'s
/// legend covered the curves and emergency I was hidden under II. Each
/// figure is now small, its legend above its plot, and emergency I drawn
/// wide and translucent with II dashed over it.
#[test]
fn paper_figures_are_small_with_legends_off_the_curves() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    mrpedal_ok(&["paper", "--plots", "plots"], d);
    let mut names = svg_files(&d.join("plots"));
    assert_eq!(names.len(), 7, "{names:?}");
    for name in names.drain(..) {
        let svg = std::fs::read_to_string(d.join("plots").join(&name)).unwrap();
        eprintln!("{name}: {} bytes", svg.len());
        assert!(svg.len() < 100_000, "{name}: {} bytes", svg.len());
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{name}"
        );
    }
    let svg = std::fs::read_to_string(d.join("plots/fig16_braking_vehicle.svg")).unwrap();
    // Each panel's legend entries lie above every point of its curves.
    let lower = svg
        .find(">Fig. 16(b) vehicle speed</text>")
        .expect("panel (b)");
    for panel in [&svg[..lower], &svg[lower..]] {
        let legend: Vec<f64> = panel
            .match_indices("<text class=\"legend\"")
            .map(|(k, _)| attribute(&panel[k..], "y").unwrap().parse().unwrap())
            .collect();
        assert_eq!(legend.len(), 3, "a legend entry per run");
        let curves = data_paths(panel);
        assert_eq!(curves.len(), 3, "{curves:?}");
        let top = curves
            .iter()
            .map(|(_, tag)| highest_point(attribute(tag, "d").unwrap()))
            .fold(f64::INFINITY, f64::min);
        let lowest_legend = legend.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(
            lowest_legend < top,
            "the legend (y {lowest_legend}) reaches the curves (y {top})"
        );
        let style = |label: &str| {
            let (_, tag) = curves.iter().find(|(l, _)| l == label).unwrap();
            let w: f64 = attribute(tag, "stroke-width").unwrap().parse().unwrap();
            (
                w,
                attribute(tag, "stroke-dasharray").is_some(),
                attribute(tag, "stroke-opacity").is_some(),
            )
        };
        let (one, two) = (style("emergency I"), style("emergency II"));
        assert!(
            one.0 > two.0 && one.2,
            "emergency I is not wide and translucent: {one:?}"
        );
        assert!(two.1, "emergency II is not dashed: {two:?}");
    }
}

/// The smallest y a path reaches (its highest point on screen): `M x y` then relative `l dx dy …`.
fn highest_point(d: &str) -> f64 {
    let numbers: Vec<f64> = d
        .replace(['M', 'l'], " ")
        .replace('-', " -")
        .split_whitespace()
        .map(|n| n.parse().unwrap())
        .collect();
    let mut y = numbers[1];
    let mut top = y;
    for pair in numbers[2..].chunks(2) {
        y += pair[1];
        top = top.min(y);
    }
    top
}
