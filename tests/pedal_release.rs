//! A pedal that behaves like one at rest and on release (spring preload and
//! end stop, docs/model.md §4).

use std::sync::Arc;

use mrpedal::params::SystemParams;
use mrpedal::scenario::{self, Phase, Scenario, ScenarioBuilder};
use mrpedal::sim::{self, Recording, RunOptions};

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
