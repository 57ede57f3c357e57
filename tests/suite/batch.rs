//! The batch engine (issue 23): a case's figures are its recording's, the
//! parallel rows equal the serial ones bit for bit and come in input
//! order, bad names are refused with the command line's messages, and
//! `mrpedal sweep` writes one row per case.

use mrpedal::batch::{self, Case};
use mrpedal::controller::ControllerMode;
use mrpedal::sim::{self, Figures};

use super::cli::{mrpedal, mrpedal_ok, stderr, write};

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for (k, scenario) in ["ramp-high", "emergency", "intermittent", "static"]
        .iter()
        .enumerate()
    {
        for kp in [1.0, 3.0] {
            let mut case = Case::new(scenario);
            case.controller = ControllerMode::Pid;
            case.set_text("pid_kp", &kp.to_string()).unwrap();
            case.seed = k as u64;
            out.push(case);
        }
    }
    out
}

fn bits(rows: &[Figures]) -> Vec<[Option<u64>; 5]> {
    rows.iter()
        .map(|f| f.values().map(|v| v.map(f64::to_bits)))
        .collect()
}

#[test]
fn parallel_rows_equal_serial_ones_and_the_recordings_figures() {
    let runs = batch::prepare_all(&cases()).unwrap();
    let serial: Vec<Figures> = runs.iter().map(batch::Run::evaluate).collect();
    assert_eq!(bits(&batch::evaluate_all(&runs, None)), bits(&serial));
    assert_eq!(bits(&batch::evaluate_all(&runs, Some(3))), bits(&serial));
    for (run, figures) in runs.iter().zip(&serial) {
        let recording = sim::run(&run.scenario, &run.options).unwrap();
        assert_eq!(
            bits(&[recording.figures(&run.options.params)]),
            bits(&[*figures])
        );
        assert_eq!(
            recording.force_tracking_mae(&run.options.params),
            figures.mae_force
        );
    }
    // A vehicle only where the scenario brakes one.
    assert!(
        serial[2].braking_time.is_some_and(|t| t > 1.0),
        "{:?}",
        serial[2]
    );
    assert_eq!(serial[0].braking_time, None);
}

#[test]
fn rows_come_in_input_order_and_a_stop_ends_the_study() {
    let runs = batch::prepare_all(&cases()).unwrap();
    let mut seen = Vec::new();
    batch::evaluate_in_order(&runs, Some(2), |k, _| {
        seen.push(k);
        k < 2
    });
    assert_eq!(seen, [0, 1, 2]);
}

#[test]
fn bad_cases_are_refused_with_the_command_lines_messages() {
    let mut case = Case::new("ramp-medium");
    assert_eq!(
        case.set_text("pid_kq", "2").unwrap_err(),
        mrpedal::params::registry::lookup("pid_kq").unwrap_err()
    );
    case.set_text("friction_force", "-1").unwrap();
    let error = batch::prepare_all(&[Case::new("ramp-low"), case])
        .err()
        .expect("refused");
    assert_eq!(error.index, 1);
    assert!(
        error
            .reason
            .starts_with("parameter `friction_force` = -1: must be in [0, "),
        "{error}"
    );
    let dir = tempfile::tempdir().unwrap();
    let cli = mrpedal(
        &[
            "simulate",
            "--scenario",
            "ramp-medium",
            "--out",
            "x.csv",
            "--step",
            "0.5",
        ],
        dir.path(),
    );
    let mut slow = Case::new("ramp-medium");
    slow.step = 0.5;
    let reason = slow.prepare().err().unwrap();
    assert!(
        stderr(&cli).contains(&format!("--{reason}")),
        "{reason} / {}",
        stderr(&cli)
    );
    assert_eq!(
        Case::new("ramp-mediun").prepare().err().unwrap(),
        mrpedal::scenario::lookup("ramp-mediun", 0).err().unwrap()
    );
}

#[test]
fn sweep_writes_one_row_per_case_with_the_engines_figures() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(
        d,
        "design.csv",
        "# a small study\nscenario,controller,pid_kp,friction_force,effects\n\
         ramp-high,pid,3,,\nemergency,rtzrc,,9.75,\"spring,friction\"\nstatic,pid,,,none\n",
    );
    mrpedal_ok(
        &[
            "sweep",
            "design.csv",
            "--out",
            "results.csv",
            "--workers",
            "2",
        ],
        d,
    );
    let text = std::fs::read_to_string(d.join("results.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "case,scenario,controller,pid_kp,friction_force,effects,mae_force,current_difference_max,current_difference_mae,braking_time,peak_force"
    );
    assert_eq!(lines.len(), 4, "{text}");
    let mut second = Case::new("emergency");
    second.set_text("friction_force", "9.75").unwrap();
    second.set_text("effects", "spring,friction").unwrap();
    let figures = second.prepare().unwrap().evaluate();
    let cells: Vec<String> = figures
        .values()
        .map(|v| v.map(|x| x.to_string()).unwrap_or_default())
        .into();
    assert!(
        lines[2].starts_with("2,emergency,rtzrc,,9.75,\"spring,friction\","),
        "{}",
        lines[2]
    );
    assert!(
        lines[2].ends_with(&cells.join(",")),
        "{} / {cells:?}",
        lines[2]
    );
    // An existing output needs --force; a bad cell names its line.
    let again = mrpedal(&["sweep", "design.csv", "--out", "results.csv"], d);
    assert!(
        stderr(&again).contains("already exists"),
        "{}",
        stderr(&again)
    );
    write(d, "bad.csv", "scenario,pid_kq\nramp-low,1\n");
    let bad = mrpedal(&["sweep", "bad.csv", "--out", "r.csv"], d);
    assert!(
        stderr(&bad).contains("bad.csv: line 2: unknown parameter `pid_kq`"),
        "{}",
        stderr(&bad)
    );
}

#[test]
fn an_interrupted_sweep_keeps_every_row_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rows: String = (0..400).map(|k| format!("stepped,{k}\n")).collect();
    write(d, "design.csv", &format!("scenario,seed\n{rows}"));
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mrpedal"))
        .args([
            "sweep",
            "design.csv",
            "--out",
            "results.csv",
            "--workers",
            "1",
        ])
        .current_dir(d)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let lines = || std::fs::read_to_string(d.join("results.csv")).unwrap_or_default();
    let start = std::time::Instant::now();
    while lines().lines().count() < 4 && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // Ctrl-C: SIGINT, which ends the process without unwinding.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    assert!(!child.wait().unwrap().success());
    let text = lines();
    let written: Vec<&str> = text.lines().skip(1).collect();
    assert!((3..400).contains(&written.len()), "{} rows", written.len());
    for (k, row) in written.iter().enumerate() {
        assert!(row.starts_with(&format!("{},stepped,{k},", k + 1)), "{row}");
        assert_eq!(row.split(',').count(), 8, "a whole row: {row}");
    }
}
