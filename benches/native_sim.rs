//! Native simulation speed: a 10 s scenario with the 20 ms controller at
//! 1 ms samples (10 000 plant steps), and one bare system step.
//!
//! `cargo bench --features bench --bench native_sim`; the real-time factor is 10 s divided by
//! the reported time per run.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use mrpedal::params::SystemParams;
use mrpedal::scenario::{Scenario, ScenarioBuilder};
use mrpedal::sim::{self, RunOptions};
use mrpedal::system::PedalSystem;

/// Ten seconds of pressing, holding and releasing at different speeds.
fn ten_seconds() -> Scenario {
    let body = |lead: f64| {
        ScenarioBuilder::new("bench-10s", "")
            .hold(lead)
            .move_to(0.120, 0.080)
            .hold(0.5)
            .move_to(0.030, 0.100)
            .move_to(0.100, 0.050)
            .hold(1.0)
            .move_to(0.0, 0.080)
            .hold(0.3)
            .move_to(0.060, 0.030)
            .hold(1.0)
            .move_to(0.0, 0.100)
            .build()
    };
    let short = body(0.0);
    body(10.0 - short.duration())
}

fn bench(c: &mut Criterion) {
    let scenario = ten_seconds();
    assert!((scenario.duration() - 10.0).abs() < 1e-9);
    let params = SystemParams::default();

    c.bench_function("run 10 s scenario, rtzrc, 1 ms samples, recorded", |b| {
        let options = RunOptions::new(params);
        b.iter(|| {
            black_box(
                sim::run(black_box(&scenario), &options)
                    .unwrap()
                    .samples
                    .len(),
            )
        })
    });

    c.bench_function("step 10 s (10 000 x 1 ms), rtzrc, no recording", |b| {
        b.iter(|| {
            let mut system = PedalSystem::new(params, 0.0).unwrap();
            let mut force = 0.0;
            for k in 0..10_000 {
                system.set_pedal_displacement(scenario.displacement(k as f64 * 1e-3));
                force += system.outputs().pedal_force;
                system.do_step(1e-3);
            }
            black_box(force)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
