//! `mrpedal paper`: the paper's experiments in simulation, side by side with its numbers.

use std::path::Path;

use anyhow::Result;

use crate::controller::ControllerMode;
use crate::experiments::{self, PaperResults, VELOCITIES, paper};
use crate::params::SystemParams;
use crate::sim::Recording;

use super::PaperArgs;
use super::plot::{Panel, Series, write_svg};

pub fn run(args: PaperArgs) -> Result<()> {
    // The plots' folder is checked before the experiments run, built
    // beside its place and put there whole when they are drawn.
    let mut outputs = super::output::Outputs::new(args.force);
    let staged = (args.plots.as_deref())
        .map(|dir| outputs.folder("--plots", dir))
        .transpose()?;
    let params = SystemParams::default();
    let results = experiments::run_all(&params);
    if args.json {
        super::print_json(&results.document())?;
    } else {
        print_table(&results);
    }
    if let (Some(dir), Some(staged)) = (&args.plots, staged) {
        let written = write_plots(&staged, &results)?;
        outputs.commit()?;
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
    print_breakdown(&r.breakdown);
    print_learned_map(r);
    print_robustness(&r.robustness);
    println!("\nchecks (rtzrc-learned-map, docs/model.md §6)");
    for (what, holds) in learned_map_checks(r)
        .into_iter()
        .chain(robustness_checks(r))
    {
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
            m if m.learns_across_presses() => {
                "not in the paper; after training on other presses".into()
            }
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

/// RTZRC's MAE on scored scenario `k` fresh (the paper's figure) and after
/// the learned map's training drive: `(fresh, after training)`, N.
fn rtzrc_scores(r: &PaperResults, k: usize) -> (f64, f64) {
    (r.rtzrc_fresh(k), r.learned_map.rtzrc[k].mae_force)
}

const SCORED_LABELS: [&str; 4] = [
    "ramp 30 mm/s",
    "ramp 50 mm/s",
    "ramp 80 mm/s",
    "intermittent (Fig. 14)",
];

fn print_learned_map(r: &PaperResults) {
    let m = &r.learned_map;
    println!(
        "\nrtzrc-learned-map against RTZRC: force MAE over pressing (N); learning on the other \
         scored scenarios ({} rounds), frozen while scored",
        experiments::TRAINING_ROUNDS
    );
    println!(
        "  {:<26} {:>11} {:>11} {:>10} {:>8} {:>9}",
        "", "RTZRC", "RTZRC same", "learned", "change", "presses"
    );
    for (k, label) in SCORED_LABELS.iter().enumerate() {
        let (fresh, same) = rtzrc_scores(r, k);
        let learned = &m.learned[k];
        println!(
            "  {:<26} {:>11.2} {:>11.2} {:>10.2} {:>8} {:>4} ({})",
            label,
            fresh,
            same,
            learned.mae_force,
            relative(learned.mae_force, fresh.min(same)),
            learned.presses_before,
            learned.presses_learned
        );
    }
    println!(
        "  (RTZRC: fresh run, the paper's figure; RTZRC same: the same scored press after the same"
    );
    println!("   presses; presses: driven before the scored ones (learned from))");
    let d = r.pooled_current_difference(ControllerMode::RtzrcLearnedMap);
    println!(
        "  current difference I1 - I at updates, ramps: max {:.4} A, MAE {:.4} A",
        d.max, d.mae
    );
    for b in &m.braking {
        let rtzrc = r.braking_time(b.label);
        println!(
            "  braking {:<18} {:.3} s (RTZRC {:.3} s, {:+.2} %)",
            b.label,
            b.braking_time,
            rtzrc,
            100.0 * (b.braking_time / rtzrc - 1.0)
        );
    }
    let events: u64 = m.learned.iter().map(|l| l.sensor_events).sum();
    println!("  force sensor fallbacks logged: {events}");
}

fn figures_line(f: &experiments::ErrorFigures) -> String {
    let mae: Vec<String> = f.mae.iter().map(|x| format!("{x:5.2}")).collect();
    let bias: Vec<String> = f.bias_medium.iter().map(|x| format!("{x:+5.1}")).collect();
    format!("{}  [{}]", mae.join(" "), bias.join(" "))
}

fn print_breakdown(rows: &[experiments::BreakdownRow]) {
    println!("\nbreakdown of RTZRC's force error: one cause off at a time");
    println!(
        "  MAE (N) at 30 / 50 / 80 mm/s / intermittent, [bias (N) at 50 mm/s over 0-20 / 20-70 / 70-120 mm]"
    );
    println!(
        "  {:<22} {:<42} static map exact too",
        "cause off", "Eq. 14 kept"
    );
    for row in rows {
        println!(
            "  {:<22} {:<42} {}",
            row.cause.name(),
            figures_line(&row.off_alone),
            figures_line(&row.off_with_exact_map)
        );
    }
}

fn print_robustness(m: &experiments::Robustness) {
    println!(
        "\nrobustness: the truth changed, the controllers not told; mean force MAE over the four \
         scored scenarios (N), PID searched: kp {} ki {} 1/s kd {} s",
        m.pid.kp, m.pid.ki, m.pid.kd
    );
    println!(
        "  {:<24} {:>8} {:>8} {:>9} {:>8}",
        "case", "RTZRC", "PID", "learned", "change"
    );
    for row in std::iter::once(&m.nominal).chain(&m.cases) {
        let (rtzrc, pid, learned) = row.means();
        println!(
            "  {:<24} {:>8.2} {:>8.2} {:>9.2} {:>8}",
            row.case,
            rtzrc,
            pid,
            learned,
            relative(learned, rtzrc)
        );
    }
    println!(
        "  mean reduction against RTZRC over the seven cases: {:.0} %",
        100.0 * m.mean_reduction()
    );
}

/// The targets of the learned-map mode against RTZRC (docs/model.md §6): `(what, holds)`.
pub fn learned_map_checks(r: &PaperResults) -> Vec<(String, bool)> {
    let m = &r.learned_map;
    let mut out = Vec::new();
    for (k, label) in SCORED_LABELS.iter().enumerate() {
        let (fresh, same) = rtzrc_scores(r, k);
        let learned = m.learned[k].mae_force;
        out.push((
            format!(
                "{label}: at least 30 % below RTZRC ({learned:.2} vs {:.2} N)",
                fresh.min(same)
            ),
            learned <= 0.7 * fresh.min(same),
        ));
    }
    let d = r.pooled_current_difference(ControllerMode::RtzrcLearnedMap);
    out.push((
        format!("current difference within 0.04 A ({:.4} A)", d.max),
        d.max <= paper::RTZRC_CURRENT_MAX,
    ));
    for b in &m.braking {
        let rtzrc = r.braking_time(b.label);
        out.push((
            format!("braking time {} within 2 % of RTZRC's", b.label),
            (b.braking_time / rtzrc - 1.0).abs() <= 0.02,
        ));
    }
    out
}

/// The robustness targets of the learned-map mode (docs/model.md §6): `(what, holds)`.
pub fn robustness_checks(r: &PaperResults) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    for row in &r.robustness.cases {
        let (rtzrc, _, learned) = row.means();
        out.push((
            format!(
                "{}: not worse than RTZRC ({learned:.2} vs {rtzrc:.2} N)",
                row.case
            ),
            learned <= rtzrc,
        ));
    }
    let reduction = r.robustness.mean_reduction();
    out.push((
        format!(
            "robustness: at least 25 % better on average ({:.0} %)",
            100.0 * reduction
        ),
        reduction >= 0.25,
    ));
    out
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

/// One series per braking run (Figs. 15-16). Emergency I and II nearly
/// coincide: the first is drawn wide and translucent, the second dashed over
/// it, so that neither hides the other.
fn per_run(r: &PaperResults, value: fn(&crate::sim::Sample) -> f64) -> Vec<Series> {
    r.braking
        .iter()
        .enumerate()
        .map(|(k, b)| {
            let s = Series::new(b.label, over_time(&b.recording, value));
            match k {
                0 => s.width(5.0).opacity(0.45),
                1 => s.width(2.0).dashed(),
                _ => s,
            }
        })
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
