//! One control update (docs/model.md §6): RTZRC and rtzrc-learned-map, the
//! latter with a trained map, over a press and release; and the update that
//! ends a press, where the learned map learns from it (the longest one).
//!
//! `cargo bench --features bench --bench controller`; the target is under 1 µs per update.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use mrpedal::controller::{Bpcc, Controller, ControllerMode};
use mrpedal::params::ControllerParams;

/// One press to 120 mm at 50 mm/s and its release, as 20 ms updates:
/// `(encoder reading, measured current, force reading)`, the force 5 % off the BPCC.
fn press_and_release(params: &ControllerParams) -> Vec<(f64, f64, Option<f64>)> {
    let bpcc = Bpcc::new(params.bpcc);
    let mut out = Vec::new();
    for k in 0..=120 {
        let s = k as f64 * 1e-3;
        out.push((s, 0.004 * k as f64, Some(1.05 * bpcc.force(s))));
    }
    for k in (0..120).rev() {
        let s = k as f64 * 1e-3;
        out.push((s, 0.0, Some(bpcc.force(s) - 30.0)));
    }
    out
}

fn controller(mode: ControllerMode) -> (Controller, Vec<(f64, f64, Option<f64>)>) {
    let params = ControllerParams {
        mode,
        ..Default::default()
    };
    let inputs = press_and_release(&params);
    let mut c = Controller::new(params);
    for _ in 0..5 {
        for &(s, i, f) in &inputs {
            c.update(s, i, f);
        }
    }
    (c, inputs)
}

fn bench(c: &mut Criterion) {
    for mode in [ControllerMode::Rtzrc, ControllerMode::RtzrcLearnedMap] {
        let (mut controller, inputs) = controller(mode);
        let mut k = 0;
        c.bench_function(&format!("one control update, {mode}"), |b| {
            b.iter(|| {
                k = (k + 1) % inputs.len();
                let (s, i, f) = inputs[k];
                black_box(controller.update(black_box(s), black_box(i), black_box(f)))
            })
        });
    }
    // The update at the release of a press: the learned map learns from it.
    let (mut pressed, inputs) = controller(ControllerMode::RtzrcLearnedMap);
    for &(s, i, f) in &inputs[..=120] {
        pressed.update(s, i, f);
    }
    assert!(pressed.last.rtz_active);
    let release = inputs[121];
    c.bench_function(
        "one control update, rtzrc-learned-map, ending a press",
        |b| {
            b.iter_batched(
                || pressed,
                |mut c| {
                    let out = c.update(release.0, release.1, release.2);
                    assert!(!out.rtz_active);
                    black_box(out)
                },
                BatchSize::SmallInput,
            )
        },
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
