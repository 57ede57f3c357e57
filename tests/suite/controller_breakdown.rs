//! The breakdown of RTZRC's force error (docs/model.md §6): its loop is the
//! stepping core's, and what it shows about the causes.

use mrpedal::controller::ControllerMode;
use mrpedal::experiments::{self, Cause, SCORED};
use mrpedal::params::{RigNoise, SystemParams};
use mrpedal::{scenario, sim};

#[test]
fn the_breakdown_loop_is_sim_run_to_the_last_bit_with_and_without_noise() {
    for noise in [RigNoise::off(), RigNoise::typical()] {
        let mut p = SystemParams {
            noise,
            ..Default::default()
        };
        p.controller.mode = ControllerMode::Rtzrc;
        for name in SCORED {
            let s = scenario::by_name(name, 0).unwrap();
            let native = sim::run(&s, &sim::RunOptions::new(p)).unwrap();
            let (mae, _) = experiments::breakdown_run(&p, &s, false);
            assert_eq!(mae, native.force_tracking_mae(&p), "{name}");
        }
    }
}

fn row(rows: &[experiments::BreakdownRow], cause: Cause) -> experiments::BreakdownRow {
    *rows.iter().find(|r| r.cause == cause).unwrap()
}

#[test]
fn rtzrc_error_is_the_static_map_and_the_sample_and_hold_lag_of_opposite_sign() {
    let rows = experiments::breakdown(&SystemParams::default());
    let rtzrc = row(&rows, Cause::None).off_alone;
    let map = row(&rows, Cause::StaticMap).off_alone;
    let lag = row(&rows, Cause::SampleAndHold).off_alone;
    let both = row(&rows, Cause::SampleAndHold).off_with_exact_map;
    for k in 0..4 {
        // The two together are nearly all of it ...
        assert!(
            both.mae[k] < 0.25 * rtzrc.mae[k],
            "{k}: {both:?} vs {rtzrc:?}"
        );
    }
    // ... and they cancel in stage BC: the map alone leaves the lag's
    // negative bias, the lag alone the map's positive one, each larger than
    // RTZRC's. So the lag taken away alone makes RTZRC worse everywhere.
    assert!(
        map.bias_medium[2] < -5.0 && lag.bias_medium[2] > 5.0,
        "{map:?} {lag:?}"
    );
    assert!(rtzrc.bias_medium[2].abs() < map.bias_medium[2].abs().min(lag.bias_medium[2]));
    for k in 0..4 {
        assert!(lag.mae[k] > rtzrc.mae[k], "{k}: {lag:?}");
    }
    assert!(map.mae[2] > rtzrc.mae[2], "80 mm/s: {map:?}");
}

#[test]
fn spring_friction_and_hysteresis_are_part_of_the_static_map_not_of_the_dynamics() {
    let rows = experiments::breakdown(&SystemParams::default());
    let exact = row(&rows, Cause::StaticMap).off_alone;
    for cause in [Cause::Spring, Cause::Friction, Cause::Hysteresis] {
        let r = row(&rows, cause);
        // Off in the plant with Eq. 14 kept, the map is further off: worse.
        assert!(
            r.off_alone.mae[1] > row(&rows, Cause::None).off_alone.mae[1],
            "{cause:?}"
        );
        // With the map exact they change the error by little: a tenth of RTZRC's.
        for k in 0..4 {
            let change = (r.off_with_exact_map.mae[k] - exact.mae[k]).abs();
            assert!(change < 0.5, "{cause:?} {k}: {change}");
        }
    }
    let encoder = row(&rows, Cause::EncoderQuantisation).off_alone;
    let rtzrc = row(&rows, Cause::None).off_alone;
    for k in 0..4 {
        assert!((encoder.mae[k] - rtzrc.mae[k]).abs() < 0.1, "{k}");
    }
}
