//! The `rtzrc-learned-map` mode (docs/model.md §6): its targets against
//! RTZRC, learning only on other presses, and RTZRC's own behaviour while
//! the force reading is absent or implausible.

use mrpedal::controller::{Controller, ControllerMode, ForceSensorStatus};
use mrpedal::experiments::{self, SCORED};
use mrpedal::params::{BpccTable, ControllerParams, SystemParams};
use mrpedal::scenario;

#[test]
fn force_error_at_least_30_percent_below_rtzrc_on_every_scored_scenario() {
    let p = SystemParams::default();
    for name in SCORED {
        let learned = experiments::scored_run(&p, ControllerMode::RtzrcLearnedMap, name);
        let same = experiments::scored_run(&p, ControllerMode::Rtzrc, name);
        let s = scenario::by_name(name, 0).unwrap();
        let mut q = p;
        q.controller.mode = ControllerMode::Rtzrc;
        let fresh = mrpedal::sim::run(&s, &mrpedal::sim::RunOptions::new(q))
            .unwrap()
            .force_tracking_mae(&q);
        let rtzrc = fresh.min(same.mae_force);
        assert!(
            learned.mae_force <= 0.7 * rtzrc,
            "{name}: {} vs RTZRC {rtzrc}",
            learned.mae_force
        );
        assert!(
            learned.presses_before >= 3 && learned.presses_learned >= 3,
            "{name}"
        );
        assert_eq!(
            learned.sensor_events, 0,
            "{name}: no sensor fallback on a sound rig"
        );
        if name.starts_with("ramp") {
            assert!(learned.current_difference.max <= 0.04, "{name}");
        }
    }
}

#[test]
fn training_never_drives_the_scored_scenario_and_scoring_does_not_learn() {
    for name in SCORED {
        let training = experiments::training_for(name);
        let scored = scenario::by_name(name, 0).unwrap();
        assert!(training.iter().all(|s| s.name != name && *s != scored));
        let mut p = SystemParams::default();
        p.controller.mode = ControllerMode::RtzrcLearnedMap;
        let (_, before) = experiments::run_after_training(
            &p,
            &training,
            &scenario::by_name("static", 0).unwrap(),
            None,
        );
        let (_, after) = experiments::run_after_training(&p, &training, &scored, None);
        // The table after scoring is the table the training left.
        assert_eq!(
            before.controller().learned_map().corrections(),
            after.controller().learned_map().corrections(),
            "{name}"
        );
        assert!(
            after
                .controller()
                .learned_map()
                .corrections()
                .iter()
                .any(|c| *c != 0.0)
        );
    }
}

#[test]
fn bench_braking_times_within_2_percent_of_rtzrc() {
    let r = experiments::learned_map_results(&SystemParams::default());
    for b in &r.braking {
        let rtzrc = experiments::braking_run(
            &SystemParams::default(),
            if b.label.starts_with("emergency") {
                "emergency"
            } else {
                "normal"
            },
            if b.label == "emergency II" { 2 } else { 1 },
            b.label,
        );
        assert!(
            (b.braking_time / rtzrc.braking_time - 1.0).abs() <= 0.02,
            "{}",
            b.label
        );
    }
}

fn learned_params() -> ControllerParams {
    ControllerParams {
        mode: ControllerMode::RtzrcLearnedMap,
        ..Default::default()
    }
}

/// A press to 120 mm and back at 50 mm/s in 20 ms updates: `(s, I0)` per update.
fn press_inputs() -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for k in 0..=120 {
        out.push((k as f64 * 1e-3, 0.004 * k as f64));
    }
    for k in (0..120).rev() {
        out.push((k as f64 * 1e-3, 0.0));
    }
    out
}

/// Trains a learned-map controller on presses whose force is 20 N above the BPCC.
fn trained() -> Controller {
    let mut c = Controller::new(learned_params());
    let bpcc = mrpedal::controller::Bpcc::new(BpccTable::default());
    for _ in 0..4 {
        for (s, i) in press_inputs() {
            c.update(s, i, Some(bpcc.force(s) + 20.0));
        }
    }
    assert!(c.learned_map().presses_learned() >= 4);
    c
}

#[test]
fn without_a_force_reading_the_mode_is_rtzrc_and_its_log_says_so() {
    for absent in [None, Some(f64::NAN), Some(f64::INFINITY)] {
        let mut learned = trained();
        let mut rtzrc = Controller::new(ControllerParams {
            mode: ControllerMode::Rtzrc,
            ..Default::default()
        });
        for (s, i) in press_inputs() {
            let a = learned.update(s, i, absent);
            let b = rtzrc.update(s, i, None);
            assert_eq!(a, b, "{absent:?} at {s}");
        }
        let map = learned.learned_map();
        assert_eq!(map.status(), ForceSensorStatus::Absent);
        let last = map.events().last().unwrap().to_string();
        assert!(
            last.contains("absent") && last.contains("falling back to RTZRC"),
            "{last}"
        );
    }
}

#[test]
fn an_implausible_reading_switches_to_rtzrc_at_once_and_freezes_the_map() {
    let mut learned = trained();
    let frozen = *learned.learned_map().corrections();
    let mut rtzrc = Controller::new(ControllerParams {
        mode: ControllerMode::Rtzrc,
        ..Default::default()
    });
    let fraction = learned.params.learned_map.plausible_error;
    let mut fallen_back = false;
    for (k, (s, i)) in press_inputs().into_iter().enumerate() {
        // A sensor stuck at 0 N from 60 mm on.
        let reading = if k >= 60 {
            0.0
        } else {
            mrpedal::controller::Bpcc::new(BpccTable::default()).force(s)
        };
        let a = learned.update(s, i, Some(reading));
        let b = rtzrc.update(s, i, None);
        let reference = mrpedal::controller::Bpcc::new(BpccTable::default()).force(s);
        let far =
            reference > mrpedal::controller::learned_map::PLAUSIBLE_FLOOR + fraction * reference;
        if k >= 60 && far {
            fallen_back = true;
        }
        if fallen_back {
            assert_eq!(a, b, "at {s}");
        }
    }
    assert!(fallen_back);
    let map = learned.learned_map();
    assert_eq!(map.status(), ForceSensorStatus::Implausible);
    assert_eq!(map.corrections(), &frozen);
    assert!(
        map.events()
            .last()
            .unwrap()
            .to_string()
            .contains("implausible")
    );
}

#[test]
fn a_new_bpcc_forgets_the_map_and_a_lower_limit_clamps_it() {
    let mut c = trained();
    let mut p = c.params;
    p.learned_map.limit = 5.0;
    c.set_params(p);
    assert!(c.learned_map().corrections().iter().all(|x| x.abs() <= 5.0));
    assert!(c.state_is_finite());
    p.bpcc.force[10] = 450.0;
    c.set_params(p);
    assert!(c.learned_map().corrections().iter().all(|x| *x == 0.0));
}

#[test]
fn other_modes_never_look_at_the_force_reading() {
    for mode in ControllerMode::ALL
        .into_iter()
        .filter(|m| !m.uses_force_sensor())
    {
        let p = ControllerParams {
            mode,
            ..Default::default()
        };
        let (mut a, mut b) = (Controller::new(p), Controller::new(p));
        for (s, i) in press_inputs() {
            assert_eq!(a.update(s, i, None), b.update(s, i, Some(1.0e6)), "{mode}");
        }
    }
}
