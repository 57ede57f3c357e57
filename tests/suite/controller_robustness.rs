//! The robustness cases (docs/model.md §6): the truth changed, the
//! controllers not told; the learned map never worse than RTZRC and at
//! least 25 % better on average, with a PID tuned by search beside them.

use mrpedal::experiments;
use mrpedal::params::SystemParams;

#[test]
fn learned_map_is_never_worse_than_rtzrc_and_a_quarter_better_on_average() {
    let r = experiments::robustness(&SystemParams::default());
    assert_eq!(r.cases.len(), 7);
    for row in &r.cases {
        for k in 0..4 {
            assert!(
                row.learned_map[k] <= row.rtzrc[k],
                "{} on {}: {} vs {}",
                row.case,
                experiments::SCORED[k],
                row.learned_map[k],
                row.rtzrc[k]
            );
        }
        let (rtzrc, pid, learned) = row.means();
        assert!(
            learned < rtzrc && learned < pid,
            "{}: {learned} vs {rtzrc}, {pid}",
            row.case
        );
    }
    assert!(r.mean_reduction() >= 0.25, "{}", r.mean_reduction());
    // The search found better gains than the deliberately untuned defaults.
    assert_ne!(r.pid, SystemParams::default().controller.pid);
}
