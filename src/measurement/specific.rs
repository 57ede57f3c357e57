//! Evidence only a sensor fault leaves, checked before one is claimed (a
//! sensor fault absorbs a share of almost any misfit, so its cost drop alone
//! is no evidence). No rig here: readings, predictions and masks.
//!
//! - An **offset** shows where the true value is known: a pedal at rest on its
//!   stop reads no force and no current. There the readings must disagree with
//!   the model without the fault and agree with it with the fault, in every
//!   rest alike (rests that disagree with each other are a drift).
//! - A **gain** scales the error with the level: the relative error the model
//!   without it leaves must be the same at low, middle and high force, and in
//!   every regime (pressing, releasing, a current rising or falling).

use super::model::RegimeFamily;

/// Contiguous runs of samples that are at rest and scored.
fn rests(rest: &[bool], used: &dyn Fn(usize) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < rest.len() {
        if !(rest[k] && used(k)) {
            k += 1;
            continue;
        }
        let start = k;
        while k < rest.len() && rest[k] && used(k) {
            k += 1;
        }
        out.push((start, k));
    }
    out
}

/// What an offset on a predicted reading leaves at rest: `measured` against
/// the model without the fault (`reference`) and with it (`candidate`);
/// `sigma` the reading's noise. `Err` says why it is not an offset.
pub fn offset_at_rest(
    measured: &[f64],
    reference: &[f64],
    candidate: &[f64],
    rest: &[bool],
    used: &dyn Fn(usize) -> bool,
    sigma: f64,
    unit: &str,
) -> Result<(), String> {
    let runs = rests(rest, used);
    let count: usize = runs.iter().map(|(a, b)| b - a).sum();
    if count < 10 {
        return Err(
            "the record never rests where the true value is known (the pedal on its stop), so an offset cannot be told from a missing effect"
                .into(),
        );
    }
    let mean = |pred: &[f64], (a, b): (usize, usize)| {
        (a..b).map(|k| measured[k] - pred[k]).sum::<f64>() / (b - a) as f64
    };
    let pooled = |pred: &[f64]| {
        runs.iter()
            .map(|&r| mean(pred, r) * (r.1 - r.0) as f64)
            .sum::<f64>()
            / count as f64
    };
    let se = sigma / (count as f64).sqrt();
    let (without, with) = (pooled(reference), pooled(candidate));
    let shown = crate::params::significant;
    if without.abs() <= 3.0 * se {
        return Err(format!(
            "at rest, where the true value is known, the reading agrees with the model without it ({} ± {} {unit}): no offset shows there",
            shown(without),
            shown(se)
        ));
    }
    let tolerance = |n: usize| 3.0 * sigma / (n as f64).sqrt() + 0.2 * without.abs();
    if with.abs() > tolerance(count) {
        return Err(format!(
            "at rest the reading is {} {unit} off the model without it, and {} {unit} off with it: the fitted offset is not what the rests show",
            shown(without),
            shown(with)
        ));
    }
    let each: Vec<f64> = runs.iter().map(|&r| mean(candidate, r)).collect();
    let worst = (runs.iter().zip(&each)).find(|((a, b), d)| d.abs() > 4.0 / 3.0 * tolerance(b - a));
    if runs.len() > 1 && worst.is_some() {
        let (lo, hi) = each
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        return Err(format!(
            "the rests disagree ({} to {} {unit} after the offset): the reading drifts, it has no constant offset",
            shown(lo),
            shown(hi)
        ));
    }
    Ok(())
}

/// What an offset on an imposed reading (the displacement) leaves: at rest
/// the reading is the offset itself (the true position is 0).
pub fn input_offset_at_rest(
    measured: &[f64],
    rest: &[bool],
    used: &dyn Fn(usize) -> bool,
    resolution: f64,
    fitted: f64,
    unit: &str,
) -> Result<(), String> {
    let runs = rests(rest, used);
    let count: usize = runs.iter().map(|(a, b)| b - a).sum();
    if count < 10 {
        return Err("the record never rests on the stop, where the true position is known".into());
    }
    let level = runs
        .iter()
        .map(|&(a, b)| measured[a..b].iter().sum::<f64>())
        .sum::<f64>()
        / count as f64;
    let shown = crate::params::significant;
    let tolerance = resolution + 0.2 * level.abs();
    if level.abs() <= resolution {
        return Err(format!(
            "at rest the reading is {} {unit}, within its resolution of the true 0: no offset shows there",
            shown(level)
        ));
    }
    if (fitted - level).abs() > tolerance {
        return Err(format!(
            "the fit wants an offset of {} {unit}, but at rest the reading is {} {unit}",
            shown(fitted),
            shown(level)
        ));
    }
    Ok(())
}

/// Whether the relative error `measured / reference − 1` is the same at
/// low, middle and high level (terciles of |reference| above ten noise
/// levels) and in every regime of `families` (pressing and releasing, a
/// current rising and falling, ...), as a gain makes it, and `fitted` is that error.
pub fn gain_across_levels(
    measured: &[f64],
    reference: &[f64],
    used: &dyn Fn(usize) -> bool,
    sigma: f64,
    correlation_time: f64,
    fitted: f64,
    families: &[RegimeFamily],
) -> Result<(), String> {
    let mut level: Vec<usize> = (0..reference.len())
        .filter(|&k| used(k) && reference[k].abs() > 10.0 * sigma)
        .collect();
    if level.len() < 60 {
        return Err("the record has too few force levels above the noise to tell a gain".into());
    }
    let relative = |samples: &mut dyn Iterator<Item = usize>| {
        let (mut num, mut den, mut n) = (0.0, 0.0, 0usize);
        for k in samples {
            num += (measured[k] - reference[k]) * reference[k];
            den += reference[k] * reference[k];
            n += 1;
        }
        (
            n,
            num / den,
            sigma * correlation_time.max(1.0).sqrt() / den.sqrt(),
        )
    };
    let agrees = |(k, se): (f64, f64)| {
        (k - fitted).abs() <= 3.0 * se + 0.25 * fitted.abs() && k * fitted > 0.0
    };
    let least = (level.len() / 20).max(50);
    let mut groups: Vec<(String, f64, f64)> = Vec::new();
    for f in families {
        for (j, label) in f.labels.iter().enumerate() {
            let (n, k, se) = relative(
                &mut level
                    .iter()
                    .copied()
                    .filter(|&s| f.index[s] == Some(j as u8)),
            );
            if n >= least {
                groups.push((format!("{}={label}", f.name), k, se));
            }
        }
    }
    level.sort_by(|&a, &b| reference[a].abs().total_cmp(&reference[b].abs()));
    for (bin, name) in level
        .chunks(level.len().div_ceil(3))
        .zip(["low", "middle", "high"])
    {
        let (_, k, se) = relative(&mut bin.iter().copied());
        groups.push((format!("{name} force"), k, se));
    }
    let off: Vec<String> = (groups.iter())
        .filter(|(_, k, se)| !agrees((*k, *se)))
        .map(|(name, k, _)| format!("{:+.2} % at {name}", 100.0 * k))
        .collect();
    if off.is_empty() {
        return Ok(());
    }
    Err(format!(
        "the reading's error does not scale with the force as a gain's does: {} against {:+.2} % fitted",
        off.join(", "),
        100.0 * fitted
    ))
}

/// Whether a change explains the residual alike in every regime: within each
/// regime of `families` where it changes the prediction noticeably (a tenth
/// of its effect, 50 samples), the residual must want about that change —
/// the regression of the misfit on the change, β = Σ(y − p₀)·Δ / ΣΔ², within
/// half of 1 and three standard errors. A Coulomb friction refitted to a
/// friction that weakens with speed fits at low speed and not at high.
pub fn consistent_across_regimes(
    misfit: &[f64],
    change: &[f64],
    used: &dyn Fn(usize) -> bool,
    sigma: f64,
    correlation_time: f64,
    families: &[RegimeFamily],
) -> Result<(), String> {
    let total: f64 = (0..change.len())
        .filter(|&k| used(k))
        .map(|k| change[k].powi(2))
        .sum();
    if total.is_nan() || total <= 0.0 {
        return Ok(());
    }
    let mut off = Vec::new();
    for f in families {
        for (j, label) in f.labels.iter().enumerate() {
            let (mut num, mut den, mut n) = (0.0, 0.0, 0usize);
            for k in
                (0..change.len()).filter(|&k| used(k) && f.index.get(k) == Some(&Some(j as u8)))
            {
                num += misfit[k] * change[k];
                den += change[k] * change[k];
                n += 1;
            }
            if n < 50 || den < 0.1 * total {
                continue;
            }
            let (beta, se) = (
                num / den,
                sigma * correlation_time.max(1.0).sqrt() / den.sqrt(),
            );
            if (beta - 1.0).abs() > 0.5 + 3.0 * se {
                off.push(format!("{:.0} % of it at {}={label}", 100.0 * beta, f.name));
            }
        }
    }
    if off.is_empty() {
        return Ok(());
    }
    Err(format!(
        "the record does not want this change alike in every regime: it asks for {}",
        off.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_offset_shows_at_rest_and_a_drift_is_no_offset() {
        let n = 1000;
        let rest: Vec<bool> = (0..n).map(|k| !(200..800).contains(&k)).collect();
        let model = vec![0.0; n];
        let with = vec![2.0; n];
        let offset: Vec<f64> = (0..n)
            .map(|k| 2.0 + 0.1 * ((k * 7) % 5) as f64 - 0.2)
            .collect();
        assert!(offset_at_rest(&offset, &model, &with, &rest, &|_| true, 0.1, "N").is_ok());
        let drift: Vec<f64> = (0..n).map(|k| 4.0 * k as f64 / n as f64).collect();
        let e = offset_at_rest(&drift, &model, &with, &rest, &|_| true, 0.1, "N").unwrap_err();
        assert!(e.contains("drifts"), "{e}");
        let none = vec![false; n];
        assert!(offset_at_rest(&offset, &model, &with, &none, &|_| true, 0.1, "N").is_err());
    }

    #[test]
    fn a_change_the_record_wants_only_at_low_speed_is_no_explanation() {
        let speed = crate::measurement::regimes::classify(
            "velocity",
            &["low", "high"],
            (0..1000).map(|k| Some(u8::from(k >= 500))),
        );
        let change = vec![1.0; 1000];
        let uniform = vec![1.0; 1000];
        let ok = consistent_across_regimes(
            &uniform,
            &change,
            &|_| true,
            0.1,
            1.0,
            std::slice::from_ref(&speed),
        );
        assert!(ok.is_ok());
        let stribeck: Vec<f64> = (0..1000).map(|k| if k < 500 { 2.0 } else { 0.0 }).collect();
        let e = consistent_across_regimes(&stribeck, &change, &|_| true, 0.1, 1.0, &[speed])
            .unwrap_err();
        assert!(e.contains("velocity=high"), "{e}");
    }

    #[test]
    fn a_gain_scales_every_level_alike() {
        let reference: Vec<f64> = (0..900).map(|k| 20.0 + k as f64).collect();
        let gained: Vec<f64> = reference.iter().map(|f| 1.05 * f).collect();
        assert!(gain_across_levels(&gained, &reference, &|_| true, 1.0, 1.0, 0.05, &[]).is_ok());
        // An error at high force only (a missing hysteresis on falling currents).
        let high: Vec<f64> = reference
            .iter()
            .map(|f| if *f > 600.0 { 1.08 * f } else { *f })
            .collect();
        let e = gain_across_levels(&high, &reference, &|_| true, 1.0, 1.0, 0.04, &[]).unwrap_err();
        assert!(e.contains("does not scale"), "{e}");
        // The same error at every level, but only while the current falls.
        let falling = crate::measurement::regimes::classify(
            "current",
            &["rising", "falling"],
            (0..900).map(|k| Some(u8::from(k % 2 == 1))),
        );
        let odd: Vec<f64> = (reference.iter().enumerate())
            .map(|(k, f)| if k % 2 == 1 { 1.08 * f } else { *f })
            .collect();
        assert!(gain_across_levels(&odd, &reference, &|_| true, 1.0, 1.0, 0.04, &[]).is_ok());
        let e = gain_across_levels(&odd, &reference, &|_| true, 1.0, 1.0, 0.04, &[falling])
            .unwrap_err();
        assert!(e.contains("current=rising"), "{e}");
    }
}
