//! `mrpedal paper`: the paper's experiments in simulation, side by side with its numbers.

use std::path::Path;

use anyhow::{Context, Result};

use crate::controller::ControllerMode;
use crate::experiments::{self, PaperResults, VELOCITIES, paper};
use crate::params::SystemParams;
use crate::sim::Recording;

use super::PaperArgs;
use super::plot::{Panel, Series, write_svg};

pub fn run(args: PaperArgs) -> Result<()> {
    let params = SystemParams::default();
    let results = experiments::run_all(&params);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&results.to_json())?);
    } else {
        print_table(&results);
    }
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let written = write_plots(dir, &results)?;
        eprintln!("wrote {} figures to {}", written, dir.display());
    }
    Ok(())
}

fn relative(model: f64, paper: f64) -> String {
    format!("{:+.0} %", 100.0 * (model - paper) / paper)
}

/// The docs/model.md §11 checks: `(what, holds)`.
pub fn checks(r: &PaperResults) -> Vec<(String, bool)> {
    let mae = |m, v| r.tracking(m, v).mae_force;
    let mut out = Vec::new();
    for (v, _) in VELOCITIES {
        out.push((
            format!("RTZRC below open-loop at {v} velocity"),
            mae(ControllerMode::Rtzrc, v) < mae(ControllerMode::OpenLoop, v),
        ));
    }
    out.push((
        "open-loop error grows with velocity".into(),
        mae(ControllerMode::OpenLoop, "low") < mae(ControllerMode::OpenLoop, "medium")
            && mae(ControllerMode::OpenLoop, "medium") < mae(ControllerMode::OpenLoop, "high"),
    ));
    out.push((
        "RTZRC current MAE below PID's".into(),
        r.pooled_current_difference(ControllerMode::Rtzrc).mae
            < r.pooled_current_difference(ControllerMode::Pid).mae,
    ));
    let e = r.braking_time("emergency I");
    let n = r.braking_time("normal III");
    out.push((
        format!("emergency braking near 5.5 s ({e:.2} s, within 10 %)"),
        (e / paper::BRAKING_TIME_EMERGENCY - 1.0).abs() < 0.1,
    ));
    out.push((
        format!("normal braking near 6.8 s ({n:.2} s, within 10 %)"),
        (n / paper::BRAKING_TIME_NORMAL - 1.0).abs() < 0.1,
    ));
    let mut within = |label: String, model: f64, paper: f64| {
        out.push((
            format!("{label} within 30 % of the paper ({model:.3} vs {paper})"),
            (model / paper - 1.0).abs() <= 0.3,
        ));
    };
    for (k, (v, _)) in VELOCITIES.iter().enumerate() {
        within(
            format!("open-loop MAE {v}"),
            mae(ControllerMode::OpenLoop, v),
            paper::MAE_OPEN_LOOP[k],
        );
        within(
            format!("RTZRC MAE {v}"),
            mae(ControllerMode::Rtzrc, v),
            paper::MAE_RTZRC[k],
        );
    }
    within(
        "PID current MAE".into(),
        r.pooled_current_difference(ControllerMode::Pid).mae,
        paper::PID_CURRENT_MAE,
    );
    out
}

fn print_table(r: &PaperResults) {
    let s = &r.static_curves;
    println!("MR-damper brake pedal simulator: the paper's experiments in simulation");
    println!(
        "(noise off, encoder quantized, 1 ms samples; paper: Wang et al., Sections 2.4 and 4)\n"
    );
    println!("{:<44} {:>10} {:>10} {:>8}", "", "model", "paper", "diff");
    println!(
        "{:<44} {:>10.1} {:>10} {:>8}",
        "static: force at 0 A, 10 mm/s (N)",
        s.force_at_0a,
        "~16",
        relative(s.force_at_0a, paper::FORCE_AT_0A)
    );
    for (v, f) in &s.force_at_0a_by_velocity {
        println!("{:<44} {:>10.1}", format!("    at {:.0} mm/s", v * 1e3), f);
    }
    println!(
        "{:<44} {:>10.1} {:>10.0} {:>8}",
        "static: force at 1.1 A (N)",
        s.force_at_1_1a,
        paper::FORCE_AT_1_1A,
        relative(s.force_at_1_1a, paper::FORCE_AT_1_1A)
    );
    let rtz: Vec<String> = s
        .return_to_zero
        .iter()
        .map(|(i, f)| format!("{f:.1} N after {i} A"))
        .collect();
    println!(
        "{:<44} {}",
        "force at 0 A after a current cycle",
        rtz.join(", ")
    );
    print_tracking(r);
    print_braking(r);
    println!("\nchecks (docs/model.md §11)");
    for (what, holds) in checks(r) {
        println!("  [{}] {what}", if holds { "ok" } else { "MISS" });
    }
}

fn print_tracking(r: &PaperResults) {
    println!("\nforce-tracking MAE over pressing (N)         low / medium / high");
    for mode in ControllerMode::ALL {
        let m: Vec<String> = VELOCITIES
            .iter()
            .map(|(v, _)| format!("{:.2}", r.tracking(mode, v).mae_force))
            .collect();
        let p = match mode {
            ControllerMode::OpenLoop => format!("paper {:?}", paper::MAE_OPEN_LOOP),
            ControllerMode::Rtzrc => format!("paper {:?}", paper::MAE_RTZRC),
            ControllerMode::Pid => "paper: no number".into(),
            _ => "not in the paper".into(),
        };
        println!("  {:<42} {:<24} {}", mode.name(), m.join(" / "), p);
    }
    println!("\ncurrent difference I1 - I at control updates (A)   max / MAE");
    for mode in ControllerMode::ALL {
        let d = r.pooled_current_difference(mode);
        let p = match mode {
            ControllerMode::Rtzrc => "paper: within 0.04, MAE < 0.016",
            ControllerMode::Pid => "paper: MAE about 0.049",
            _ => "",
        };
        println!("  {:<42} {:.4} / {:.4}   {}", mode.name(), d.max, d.mae, p);
    }
}

fn print_braking(r: &PaperResults) {
    println!(
        "\nbraking on the flywheel bench from {} m/s (s)",
        crate::scenario::BRAKING_INITIAL_SPEED
    );
    for b in &r.braking {
        let p = if b.label.starts_with("emergency") {
            paper::BRAKING_TIME_EMERGENCY
        } else {
            paper::BRAKING_TIME_NORMAL
        };
        println!(
            "  {:<42} {:>10.2} {:>10} {:>8}",
            b.label,
            b.braking_time,
            p,
            relative(b.braking_time, p)
        );
    }
    println!(
        "  {:<42} {:>10.3} m/s",
        "max speed difference, emergency I vs II", r.emergency_max_speed_difference
    );
    println!(
        "  {:<42} {:>10.2} N",
        "intermittent braking (Fig. 14), RTZRC MAE", r.intermittent_mae
    );
}

fn series_of(rec: &Recording, f: impl Fn(&crate::sim::Sample) -> (f64, f64)) -> Vec<(f64, f64)> {
    rec.samples.iter().map(f).collect()
}

/// Draws one figure's panels from the results.
type Figure = fn(&PaperResults) -> Vec<Panel<'static>>;

/// The figures `--plots` writes: file name and the panels drawn from the results.
const FIGURES: [(&str, Figure); 7] = [
    ("fig5_static.svg", fig5_static),
    ("fig12_bpcc_tracking.svg", fig12_tracking),
    ("fig13_current.svg", fig13_current),
    ("fig14_intermittent.svg", fig14_intermittent),
    ("fig15_braking_pedal.svg", fig15_braking_pedal),
    ("fig16_braking_vehicle.svg", fig16_braking_vehicle),
    ("fig17_stepped.svg", fig17_stepped),
];

const MM: f64 = 1e3;

fn write_plots(dir: &Path, r: &PaperResults) -> Result<usize> {
    for (name, panels) in FIGURES {
        write_svg(&dir.join(name), &panels(r))?;
    }
    Ok(FIGURES.len())
}

/// One line of a recording: time against `value`.
fn over_time(rec: &Recording, value: impl Fn(&crate::sim::Sample) -> f64) -> Vec<(f64, f64)> {
    series_of(rec, |s| (s.outputs.time, value(s)))
}

fn panel(
    title: &'static str,
    x_label: &'static str,
    y_label: &'static str,
    series: Vec<Series>,
) -> Panel<'static> {
    Panel {
        title,
        x_label,
        y_label,
        series,
    }
}

fn bpcc(r: &PaperResults) -> crate::controller::Bpcc {
    crate::controller::Bpcc::new(r.params.controller.bpcc)
}

/// Fig. 12: BPCC tracking, force against displacement over pressing.
fn fig12_tracking(r: &PaperResults) -> Vec<Panel<'static>> {
    let bpcc = bpcc(r);
    let reference: Vec<(f64, f64)> = (0..=120)
        .map(|k| (k as f64, bpcc.force(k as f64 / MM)))
        .collect();
    experiments::COMPARED
        .iter()
        .map(|&mode| {
            let mut series = vec![Series::reference("BPCC reference", reference.clone())];
            for (v, _) in VELOCITIES {
                let run = r.tracking(mode, v);
                let points = run
                    .recording
                    .samples
                    .iter()
                    .filter(|s| s.phase == crate::scenario::Phase::Pressing)
                    .map(|s| (s.outputs.pedal_displacement * MM, s.outputs.pedal_force))
                    .collect();
                series.push(Series::new(
                    format!("{v} velocity (MAE {:.1} N)", run.mae_force),
                    points,
                ));
            }
            let title = match mode {
                ControllerMode::OpenLoop => "Fig. 12(a) without control algorithm (open-loop)",
                ControllerMode::Rtzrc => "Fig. 12(b) RTZRC",
                _ => "PID",
            };
            panel(title, "pedal displacement (mm)", "pedal force (N)", series)
        })
        .collect()
}

/// Fig. 13: current and current difference against time, medium velocity.
fn fig13_current(r: &PaperResults) -> Vec<Panel<'static>> {
    let mut current = Vec::new();
    let mut difference = Vec::new();
    for &mode in &experiments::COMPARED {
        let rec = &r.tracking(mode, "medium").recording;
        if mode == ControllerMode::Rtzrc {
            current.push(Series::reference(
                "desired I1 (RTZRC)",
                over_time(rec, |s| s.outputs.target_current),
            ));
        }
        current.push(Series::new(
            format!("{} current", mode.name()),
            over_time(rec, |s| s.outputs.coil_current),
        ));
        let at_updates = rec
            .samples
            .iter()
            .filter(|s| s.control_update)
            .map(|s| {
                (
                    s.outputs.time,
                    s.outputs.target_current - s.outputs.coil_current,
                )
            })
            .collect();
        difference.push(Series::new(mode.name(), at_updates));
    }
    vec![
        panel(
            "Fig. 13(a) coil current, medium velocity",
            "time (s)",
            "current (A)",
            current,
        ),
        panel(
            "Fig. 13(b) current difference I1 - I",
            "time (s)",
            "current difference (A)",
            difference,
        ),
    ]
}

/// Fig. 14: intermittent braking.
fn fig14_intermittent(r: &PaperResults) -> Vec<Panel<'static>> {
    let rec = &r.intermittent;
    let bpcc = bpcc(r);
    let displacement = over_time(rec, |s| s.outputs.pedal_displacement * MM);
    let reference = over_time(rec, |s| bpcc.force(s.outputs.pedal_displacement));
    vec![
        panel(
            "Fig. 14 intermittent braking: pedal displacement",
            "time (s)",
            "displacement (mm)",
            vec![Series::new("displacement", displacement)],
        ),
        panel(
            "pedal force",
            "time (s)",
            "force (N)",
            vec![
                Series::reference("BPCC reference", reference),
                Series::new(
                    "pedal force (RTZRC)",
                    over_time(rec, |s| s.outputs.pedal_force),
                ),
            ],
        ),
        panel(
            "pedal velocity",
            "time (s)",
            "velocity (mm/s)",
            vec![Series::new(
                "velocity",
                over_time(rec, |s| s.outputs.pedal_velocity * MM),
            )],
        ),
    ]
}

/// One series per braking run (Figs. 15-16).
fn per_run(r: &PaperResults, value: fn(&crate::sim::Sample) -> f64) -> Vec<Series> {
    r.braking
        .iter()
        .map(|b| Series::new(b.label, over_time(&b.recording, value)))
        .collect()
}

fn fig15_braking_pedal(r: &PaperResults) -> Vec<Panel<'static>> {
    vec![
        panel(
            "Fig. 15 pedal displacement",
            "time (s)",
            "displacement (mm)",
            per_run(r, |s| s.outputs.pedal_displacement * MM),
        ),
        panel(
            "pedal velocity",
            "time (s)",
            "velocity (mm/s)",
            per_run(r, |s| s.outputs.pedal_velocity * MM),
        ),
        panel(
            "pedal force",
            "time (s)",
            "force (N)",
            per_run(r, |s| s.outputs.pedal_force),
        ),
    ]
}

fn fig16_braking_vehicle(r: &PaperResults) -> Vec<Panel<'static>> {
    vec![
        panel(
            "Fig. 16(a) MR brake torque",
            "time (s)",
            "torque (N m)",
            per_run(r, |s| s.brake_torque),
        ),
        panel(
            "Fig. 16(b) vehicle speed",
            "time (s)",
            "speed (m/s)",
            per_run(r, |s| s.vehicle_speed),
        ),
    ]
}

/// Fig. 17: stepped pedal, braking parameters follow displacement.
fn fig17_stepped(r: &PaperResults) -> Vec<Panel<'static>> {
    let rec = &r.stepped;
    vec![
        panel(
            "Fig. 17 pedal displacement",
            "time (s)",
            "displacement (mm)",
            vec![Series::new(
                "displacement",
                over_time(rec, |s| s.outputs.pedal_displacement * MM),
            )],
        ),
        panel(
            "coil current",
            "time (s)",
            "current (A)",
            vec![Series::new(
                "coil current",
                over_time(rec, |s| s.outputs.coil_current),
            )],
        ),
        panel(
            "brake torque and vehicle speed",
            "time (s)",
            "torque (N m) / speed (m/s x 10)",
            vec![
                Series::new("brake torque", over_time(rec, |s| s.brake_torque)),
                Series::new(
                    "vehicle speed x 10",
                    over_time(rec, |s| 10.0 * s.vehicle_speed),
                ),
            ],
        ),
    ]
}

/// Figs. 5 and 7: static curves.
fn fig5_static(r: &PaperResults) -> Vec<Panel<'static>> {
    let st = &r.static_curves;
    let inverse_eq14: Vec<(f64, f64)> = (0..=110)
        .map(|k| {
            let i = k as f64 * 0.01;
            (i, crate::controller::inverse_eq14(i))
        })
        .collect();
    let by_velocity = st
        .force_at_0a_by_velocity
        .iter()
        .map(|(v, f)| (v * MM, *f))
        .collect();
    vec![
        panel(
            "Fig. 5(a) pedal force at 0 A against pedal velocity",
            "pedal velocity (mm/s)",
            "force (N)",
            vec![Series::new("model", by_velocity)],
        ),
        panel(
            "Fig. 5(c) pedal force against coil current, 0 -> 1.1 -> 0 A",
            "coil current (A)",
            "force (N)",
            vec![
                Series::reference("inverse of Eq. 14", inverse_eq14),
                Series::new("current increasing", st.ascending.clone()),
                Series::new("current decreasing", st.descending.clone()),
            ],
        ),
    ]
}
