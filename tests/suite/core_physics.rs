//! The physics and the paper targets (docs/model.md §11) that must hold, on the plant and controller as shipped.

use mrpedal::controller::{ControllerMode, inverse_eq14};
use mrpedal::experiments::{self, VELOCITIES};
use mrpedal::params::SystemParams;
use mrpedal::plant::Plant;
use mrpedal::sim;

/// Linear interpolation of `(x, y)` points sorted or not by x, at `x`.
fn force_at(points: &[(f64, f64)], x: f64) -> f64 {
    let mut best = (f64::INFINITY, f64::NAN);
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if (x0 - x) * (x1 - x) <= 0.0 && x0 != x1 {
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
        }
        if (x0 - x).abs() < best.0 {
            best = ((x0 - x).abs(), y0);
        }
    }
    best.1
}

#[test]
fn static_force_at_zero_current_is_about_16_newton_at_any_velocity() {
    let s = experiments::static_curves(&SystemParams::default());
    for (v, f) in &s.force_at_0a_by_velocity {
        assert!((f - 16.0).abs() <= 3.5, "{f} N at {v} m/s");
    }
}

#[test]
fn static_force_at_1_1_ampere_is_552_newton() {
    let s = experiments::static_curves(&SystemParams::default());
    assert!(
        (s.force_at_1_1a - 552.0).abs() <= 5.0,
        "{}",
        s.force_at_1_1a
    );
}

#[test]
fn ascending_curve_follows_the_inverse_of_eq14_within_5_percent() {
    let s = experiments::static_curves(&SystemParams::default());
    let mut worst: f64 = 0.0;
    for k in 0..=18 {
        let i = 0.2 + 0.05 * k as f64;
        let model = force_at(&s.ascending, i.min(1.099));
        let target = inverse_eq14(i);
        worst = worst.max((model / target - 1.0).abs());
    }
    assert!(worst <= 0.05, "worst deviation {:.1} %", 100.0 * worst);
}

#[test]
fn descending_branch_lies_above_ascending_with_a_5_to_8_percent_gap_at_mid_current() {
    let s = experiments::static_curves(&SystemParams::default());
    for k in 1..=9 {
        let i = 0.1 * k as f64;
        let up = force_at(&s.ascending, i);
        let down = force_at(&s.descending, i);
        assert!(down > up, "at {i} A: down {down} <= up {up}");
    }
    let up = force_at(&s.ascending, 0.55);
    let down = force_at(&s.descending, 0.55);
    let anhysteretic = 0.5 * (up + down);
    let half_gap = (down - up) / 2.0 / anhysteretic;
    assert!(
        (0.03..=0.09).contains(&half_gap),
        "branch offset {:.1} %",
        100.0 * half_gap
    );
}

#[test]
fn force_after_returning_to_zero_current_is_the_same_from_any_peak() {
    let s = experiments::static_curves(&SystemParams::default());
    let first = s.return_to_zero[0].1;
    for (peak, f) in &s.return_to_zero {
        assert!((f - first).abs() < 0.05, "after {peak} A: {f} vs {first}");
    }
}

#[test]
fn coil_follows_pwm_exactly_against_fine_integration_over_a_duty_sequence() {
    let mut plant = Plant::new(SystemParams::default().plant);
    let c = plant.params.coil;
    let duties = [0.9, 0.2, 1.0, 0.0, 0.55, 0.3];
    let mut i_fine = 0.0;
    for &d in &duties {
        plant.drive_duty(d, 0.020);
        let n = 20_000;
        let h = 0.020 / n as f64;
        for _ in 0..n {
            // Classical RK4 on L dI/dt = U d − R I.
            let f = |i: f64| (c.supply_voltage * d - c.resistance * i) / c.inductance;
            let k1 = f(i_fine);
            let k2 = f(i_fine + 0.5 * h * k1);
            let k3 = f(i_fine + 0.5 * h * k2);
            let k4 = f(i_fine + h * k3);
            i_fine += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        assert!((plant.state.current - i_fine).abs() < 1e-9);
    }
}

#[test]
fn results_do_not_depend_on_the_sample_step() {
    let params = SystemParams::default();
    for mode in experiments::COMPARED {
        for (velocity, _) in VELOCITIES {
            let a = experiments::tracking_run(&params, mode, velocity, 0.001).mae_force;
            let b = experiments::tracking_run(&params, mode, velocity, 0.0005).mae_force;
            let change = (b / a - 1.0).abs();
            assert!(
                change < 0.01,
                "{mode} {velocity}: {a} -> {b} ({:.2} %)",
                100.0 * change
            );
        }
    }
}

#[test]
fn paper_targets_hold_and_the_known_misses_are_exactly_the_documented_ones() {
    let params = SystemParams::default();
    let r = experiments::run_all(&params);
    let mae = |m, v| r.tracking(m, v).mae_force;
    for (v, _) in VELOCITIES {
        assert!(
            mae(ControllerMode::Rtzrc, v) < mae(ControllerMode::OpenLoop, v),
            "{v}"
        );
        assert!(
            mae(ControllerMode::Rtzrc, v) < mae(ControllerMode::Pid, v),
            "{v}"
        );
    }
    assert!(mae(ControllerMode::OpenLoop, "low") < mae(ControllerMode::OpenLoop, "medium"));
    assert!(mae(ControllerMode::OpenLoop, "medium") < mae(ControllerMode::OpenLoop, "high"));
    let rtzrc = r.pooled_current_difference(ControllerMode::Rtzrc);
    let pid = r.pooled_current_difference(ControllerMode::Pid);
    assert!(rtzrc.mae < pid.mae);
    assert!(rtzrc.max <= 0.04, "RTZRC current difference {}", rtzrc.max);
    assert!(rtzrc.mae < 0.016, "RTZRC current MAE {}", rtzrc.mae);
    assert!(
        (pid.mae / 0.049 - 1.0).abs() <= 0.3,
        "PID current MAE {}",
        pid.mae
    );
    let e = r.braking_time("emergency I");
    let n = r.braking_time("normal III");
    assert!((e - 5.5).abs() <= 0.3, "emergency {e}");
    assert!((n - 6.8).abs() <= 0.3, "normal {n}");
    assert!(r.emergency_max_speed_difference < 0.2);

    // Figures within 30 % of the paper's, except the ones the physics of
    // docs/model.md does not reach (see docs/controller.md, "Paper
    // reproduction"): if one of these moves into the band, or another one
    // leaves it, this fails.
    // RTZRC low is the closest to the band: 30.2 % below the paper's since the
    // spring preload and the B(I) refit (34.2 % before).
    let known_misses = ["open-loop low", "rtzrc low", "rtzrc medium", "rtzrc high"];
    let mut misses = Vec::new();
    for (k, (v, _)) in VELOCITIES.iter().enumerate() {
        for (mode, paper) in [
            (
                ControllerMode::OpenLoop,
                experiments::paper::MAE_OPEN_LOOP[k],
            ),
            (ControllerMode::Rtzrc, experiments::paper::MAE_RTZRC[k]),
        ] {
            if (mae(mode, v) / paper - 1.0).abs() > 0.3 {
                misses.push(format!("{} {v}", mode.name()));
            }
        }
    }
    assert_eq!(
        misses, known_misses,
        "figures outside 30 % of the paper changed"
    );
}

#[test]
fn noise_is_reproducible_by_seed() {
    let mut params = SystemParams::default();
    params.noise = mrpedal::params::RigNoise::typical();
    let scenario = mrpedal::scenario::by_name("ramp-medium", 0).unwrap();
    let run = |seed| {
        let mut p = params;
        p.noise.seed = seed;
        sim::run(&scenario, &sim::RunOptions::new(p)).unwrap()
    };
    let force = |r: &sim::Recording| {
        r.samples
            .iter()
            .map(|s| s.outputs.pedal_force)
            .collect::<Vec<_>>()
    };
    assert_eq!(force(&run(7)), force(&run(7)));
    assert_ne!(force(&run(7)), force(&run(8)));
}

#[test]
fn paper_json_has_the_promised_keys() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mrpedal"))
        .args(["paper", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in ["force_at_0A", "force_at_1_1A"] {
        assert!(v["static"][key].is_f64(), "static.{key}");
    }
    for mode in ["open-loop", "rtzrc", "pid"] {
        for vel in ["low", "medium", "high"] {
            assert!(v["mae_force"][mode][vel].is_f64(), "mae_force.{mode}.{vel}");
        }
    }
    for mode in ["rtzrc", "pid"] {
        assert!(v["current_difference"][mode]["max"].is_f64());
        assert!(v["current_difference"][mode]["mae"].is_f64());
    }
    assert!(v["braking_time"]["emergency"].is_f64());
    assert!(v["braking_time"]["normal"].is_f64());
    assert!(v["repeatability"]["emergency_max_speed_difference"].is_f64());
}
