//! A pedal that behaves like one at rest and on release (spring preload and
//! end stop, docs/model.md §4), and an inertial force that does not depend on
//! the master's step (foot–pedal contact, docs/model.md §9).

use std::sync::Arc;

use mrpedal::params::SystemParams;
use mrpedal::scenario::{self, Phase, Scenario, ScenarioBuilder};
use mrpedal::sim::{self, Recording, RunOptions};
use mrpedal::system::{CoilDrive, Outputs, PedalSystem};

const MM: f64 = 1e-3;

fn with_current(scenario: &Scenario, current: f64) -> Recording {
    let mut options = RunOptions::new(SystemParams::default());
    options.imposed_current = Some(Arc::new(move |_| current));
    sim::run(scenario, &options).unwrap()
}

fn scenarios() -> Vec<Scenario> {
    ["ramp-low", "ramp-medium", "ramp-high", "intermittent"]
        .map(|name| scenario::by_name(name, 0).unwrap())
        .into()
}

#[test]
fn the_pedal_never_pulls_the_foot_at_zero_and_at_1_1_ampere() {
    let p = SystemParams::default().plant;
    for scenario in scenarios() {
        for current in [0.0, 1.1] {
            let rec = with_current(&scenario, current);
            for s in &rec.samples {
                let o = &s.outputs;
                assert!(
                    o.pedal_force >= 0.0,
                    "{} at {current} A, t = {:.3} s, s = {:.2} mm: {:.3} N",
                    scenario.name,
                    o.time,
                    o.pedal_displacement / MM,
                    o.pedal_force
                );
                // Releasing at plateau speed, clear of the stop and past the
                // friction's reversal: P + k·s − F_c, whatever the current
                // (the clutch freewheels).
                let moving_back = s.phase == Phase::Releasing && o.pedal_velocity < 0.0;
                if moving_back && o.pedal_displacement > 2.0 * MM {
                    let quasi_static = p.spring.preload + p.spring.stiffness * o.pedal_displacement
                        - p.friction.force;
                    let f = o.force;
                    let off = f.total() - f.inertia - quasi_static;
                    assert!(
                        f.damper == 0.0 && f.viscous == 0.0,
                        "{}: damper engaged on release",
                        scenario.name
                    );
                    if o.pedal_velocity < -0.02 && f.friction == -p.friction.force {
                        assert!(off.abs() < 1e-9, "{}: {off} N", scenario.name);
                    }
                }
            }
        }
    }
}

#[test]
fn at_rest_on_the_stop_the_pedal_reads_zero_before_and_after_a_press() {
    for scenario in scenarios() {
        for current in [0.0, 1.1] {
            let rec = with_current(&scenario, current);
            let first = &rec.samples[0].outputs;
            let last = &rec.samples.last().unwrap().outputs;
            assert_eq!(first.pedal_force, 0.0, "{} at the start", scenario.name);
            assert_eq!(last.pedal_displacement, 0.0, "{}", scenario.name);
            assert_eq!(
                last.pedal_force, 0.0,
                "{} at {current} A after the release",
                scenario.name
            );
        }
    }
    // And with the controller in charge, the paper's RTZRC.
    let rec = sim::run(
        &scenario::by_name("ramp-medium", 0).unwrap(),
        &RunOptions::new(SystemParams::default()),
    )
    .unwrap();
    assert_eq!(rec.samples.last().unwrap().outputs.pedal_force, 0.0);
}

#[test]
fn pressing_from_rest_after_a_release_reads_about_16_newton_at_zero_current() {
    for v in [0.010, 0.050, 0.100, 0.200] {
        let s = ScenarioBuilder::new("re-press", "")
            .hold(0.05)
            .move_to(30.0 * MM, 0.05)
            .move_to(0.0, 0.05)
            .hold(0.3)
            .move_to(25.0 * MM, v)
            .build();
        let rec = with_current(&s, 0.0);
        let (mut released, mut rest) = (false, 0);
        let mut window = Vec::new();
        for sample in &rec.samples {
            let o = &sample.outputs;
            match sample.phase {
                Phase::Releasing => released = true,
                Phase::Holding if released => {
                    assert_eq!(o.pedal_force, 0.0, "at rest, t = {:.3} s", o.time);
                    rest += 1;
                }
                Phase::Pressing
                    if released && (10.0 * MM..=20.0 * MM).contains(&o.pedal_displacement) =>
                {
                    window.push(o.pedal_force)
                }
                _ => {}
            }
        }
        assert!(rest > 250 && !window.is_empty());
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        assert!((mean - 16.0).abs() <= 1.5, "{mean:.2} N at {v} m/s");
    }
}

/// An FMI master's loop on a displacement with kinks, current imposed.
fn drive(displacement: impl Fn(f64) -> f64, current: f64, step: f64, until: f64) -> Vec<Outputs> {
    let mut system = PedalSystem::new(SystemParams::default(), 0.0).unwrap();
    system.set_coil_drive(CoilDrive::Current(current));
    let steps = (until / step).round() as usize;
    let mut out = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        system.set_pedal_displacement(displacement(k as f64 * step));
        out.push(system.outputs());
        if k < steps {
            system.do_step(step);
        }
    }
    out
}

/// Piecewise linear through `(t, s)` corners: the velocity jumps at each.
fn corners(points: &'static [(f64, f64)]) -> impl Fn(f64) -> f64 {
    move |t| {
        let k = points.iter().rposition(|&(tk, _)| tk <= t).unwrap_or(0);
        match points.get(k + 1) {
            Some(&(t1, s1)) => {
                let (t0, s0) = points[k];
                s0 + (s1 - s0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
            }
            None => points[k].1,
        }
    }
}

/// The samples of `run` in the 30 ms after `kink`.
fn after(run: &[Outputs], kink: f64) -> impl Iterator<Item = &Outputs> {
    run.iter()
        .filter(move |o| o.time > kink - 1e-9 && o.time < kink + 0.030)
}

#[test]
fn the_force_at_a_velocity_kink_does_not_depend_on_the_step() {
    // Kinks at 0.1 s (start from rest), 0.5 s (50 → 100 mm/s), 0.7 s (abrupt
    // stop), 1.0 s (abrupt release at 80 mm/s), 1.4 s (abrupt stop on the way
    // back), all on the three grids.
    static INPUT: [(f64, f64); 6] = [
        (0.0, 0.0),
        (0.1, 0.0),
        (0.5, 0.020),
        (0.7, 0.040),
        (1.0, 0.040),
        (1.4, 0.008),
    ];
    const STEPS: [f64; 3] = [1e-3, 0.5e-3, 0.1e-3];
    for current in [0.0, 1.1] {
        let runs = STEPS.map(|h| drive(corners(&INPUT), current, h, 1.5));
        for &(kink, _) in &INPUT[1..] {
            // The inertial pulse's sampled peak, signed.
            let peaks = runs.each_ref().map(|run| {
                after(run, kink)
                    .map(|o| o.force.inertia)
                    .fold(
                        0.0f64,
                        |peak, f| if f.abs() > peak.abs() { f } else { peak },
                    )
            });
            let largest = peaks.iter().fold(0.0f64, |m, p| m.max(p.abs()));
            let smallest = peaks.iter().fold(f64::INFINITY, |m, p| m.min(p.abs()));
            println!(
                "kink at {kink} s, {current} A: inertia peaks {peaks:.3?} N at 1, 0.5, 0.1 ms"
            );
            assert!(largest > 1.0, "no inertial force at {kink} s: {peaks:?}");
            assert!(
                peaks.iter().all(|p| p.signum() == peaks[0].signum()),
                "{peaks:?}"
            );
            assert!(
                (largest - smallest) / largest < 0.10,
                "kink at {kink} s, {current} A: {peaks:?} N at 1, 0.5, 0.1 ms"
            );
            // The whole force at the instants the grids share, within 10 % of the pulse.
            for (fine, h) in runs[1..].iter().zip(&STEPS[1..]) {
                let ratio = (STEPS[0] / h).round() as usize;
                let worst = after(&runs[0], kink)
                    .map(|o| {
                        let k = (o.time / STEPS[0]).round() as usize;
                        (o.pedal_force - fine[k * ratio].pedal_force).abs()
                    })
                    .fold(0.0, f64::max);
                assert!(
                    worst < 0.10 * largest,
                    "kink at {kink} s, {current} A, {h} s: force differs by {worst} N"
                );
            }
        }
    }
}
