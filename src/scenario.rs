//! Named driver inputs: pedal displacement against time (docs/model.md §11,
//! the paper's Figs. 12–17).
//!
//! A scenario is a chain of moves and holds. Each move has a plateau velocity
//! and accelerates and decelerates over [`RAMP_TIME`] (a trapezoidal velocity
//! profile), so velocity is continuous and acceleration finite, as a foot's is.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Time over which a move reaches its plateau velocity, s.
pub const RAMP_TIME: f64 = 0.040;

/// What the driver does during a segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    Pressing,
    Holding,
    Releasing,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Segment {
    start_time: f64,
    duration: f64,
    from: f64,
    to: f64,
    /// Plateau speed, m/s (0 for a hold).
    speed: f64,
}

impl Segment {
    fn phase(&self) -> Phase {
        if self.to > self.from {
            Phase::Pressing
        } else if self.to < self.from {
            Phase::Releasing
        } else {
            Phase::Holding
        }
    }

    /// Distance covered `t` seconds into the segment (trapezoidal or triangular velocity).
    fn travelled(&self, t: f64) -> f64 {
        let distance = (self.to - self.from).abs();
        if distance == 0.0 {
            return 0.0;
        }
        let accel = self.speed / RAMP_TIME;
        let t = t.clamp(0.0, self.duration);
        // Trapezoid when there is room to reach the plateau, triangle otherwise.
        let cruise_speed = self.speed.min((distance * accel).sqrt());
        let ramp = cruise_speed / accel;
        if t < ramp {
            0.5 * accel * t * t
        } else if t > self.duration - ramp {
            let r = self.duration - t;
            distance - 0.5 * accel * r * r
        } else {
            0.5 * accel * ramp * ramp + cruise_speed * (t - ramp)
        }
    }

    fn displacement(&self, t: f64) -> f64 {
        let d = self.travelled(t);
        if self.to >= self.from {
            self.from + d
        } else {
            self.from - d
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    segments: Vec<Segment>,
    /// Initial vehicle speed for braking scenarios, m/s.
    pub initial_speed: Option<f64>,
}

/// Builds a scenario move by move.
pub struct ScenarioBuilder {
    scenario: Scenario,
    time: f64,
    position: f64,
}

impl ScenarioBuilder {
    pub fn new(name: &str, description: &str) -> Self {
        Self {
            scenario: Scenario {
                name: name.to_string(),
                description: description.to_string(),
                segments: Vec::new(),
                initial_speed: None,
            },
            time: 0.0,
            position: 0.0,
        }
    }

    /// Start the pedal at `position` instead of 0.
    pub fn start_at(mut self, position: f64) -> Self {
        self.position = position;
        self
    }

    pub fn hold(mut self, duration: f64) -> Self {
        self.push(self.position, duration, 0.0);
        self
    }

    /// Move to `to` with plateau speed `speed` (m/s, > 0).
    pub fn move_to(mut self, to: f64, speed: f64) -> Self {
        let distance = (to - self.position).abs();
        let accel = speed / RAMP_TIME;
        let duration = if distance >= speed * RAMP_TIME {
            distance / speed + RAMP_TIME
        } else {
            2.0 * (distance / accel).sqrt()
        };
        self.push(to, duration, speed);
        self
    }

    pub fn initial_speed(mut self, speed: f64) -> Self {
        self.scenario.initial_speed = Some(speed);
        self
    }

    fn push(&mut self, to: f64, duration: f64, speed: f64) {
        if duration > 0.0 {
            self.scenario.segments.push(Segment {
                start_time: self.time,
                duration,
                from: self.position,
                to,
                speed,
            });
        }
        self.time += duration;
        self.position = to;
    }

    pub fn build(self) -> Scenario {
        self.scenario
    }
}

/// A named scenario: one row of [`CATALOGUE`].
pub struct Named {
    pub name: &'static str,
    /// One line for the help and the documentation pages.
    pub description: &'static str,
    /// What the driver FMU's `scenario` description says in parentheses
    /// after the code and the name; None where the next row's words cover it too.
    pub code_note: Option<&'static str>,
    /// The moves, from a builder that has the name and description; the
    /// function varies a nominal value by a relative spread (the seed's driver).
    moves: fn(ScenarioBuilder, &mut dyn FnMut(f64) -> f64) -> Scenario,
}

/// The named scenarios. Their codes (FMI masters pass integers) are the
/// 1-based positions here: [`by_code`], [`code_of`].
pub const CATALOGUE: &[Named] = &[
    Named {
        name: "ramp-low",
        description: "press 0 -> 120 mm at 30 mm/s, hold 0.5 s, release at 30 mm/s (Fig. 12, low velocity)",
        code_note: None,
        moves: |b, _| ramp(b, 30.0),
    },
    Named {
        name: "ramp-medium",
        description: "press 0 -> 120 mm at 50 mm/s, hold 0.5 s, release at 50 mm/s (Fig. 12, medium velocity)",
        code_note: None,
        moves: |b, _| ramp(b, 50.0),
    },
    Named {
        name: "ramp-high",
        description: "press 0 -> 120 mm at 80 mm/s, hold 0.5 s, release at 80 mm/s (Fig. 12, high velocity)",
        code_note: Some("Fig. 12: press to 120 mm at 30, 50, 80 mm/s, hold, release"),
        moves: |b, _| ramp(b, 80.0),
    },
    Named {
        name: "intermittent",
        description: "three press / partial release / re-press cycles A, B, C to 60/30/90, 80/40/110, 100/50/120 mm (Fig. 14)",
        code_note: Some("Fig. 14"),
        moves: |b, _| intermittent(b),
    },
    Named {
        name: "emergency",
        description: "press to full stroke at 300 mm/s and hold until the vehicle stops; 24 m/s initial speed (Figs. 15-16)",
        code_note: Some("press to full stroke at 300 mm/s, hold; Figs. 15-16"),
        moves: |b, vary| {
            b.hold(0.2)
                .move_to(120.0 * MM, 0.300 * vary(0.03))
                .hold(6.3)
                .move_to(0.0, 0.200)
                .hold(0.3)
                .initial_speed(BRAKING_INITIAL_SPEED)
                .build()
        },
    },
    Named {
        name: "normal",
        description: "press to 104 mm at 100 mm/s and hold until the vehicle stops; 24 m/s initial speed (Figs. 15-16)",
        code_note: Some("press to 104 mm at 100 mm/s, hold"),
        moves: |b, vary| {
            b.hold(0.2)
                .move_to(104.0 * MM * vary(0.01), 0.100 * vary(0.03))
                .hold(7.5)
                .move_to(0.0, 0.150)
                .hold(0.3)
                .initial_speed(BRAKING_INITIAL_SPEED)
                .build()
        },
    },
    Named {
        name: "stepped",
        description: "press to 60 mm, hold, release to 15 mm, re-press to 110 mm and hold; 24 m/s initial speed (Fig. 17)",
        code_note: Some("Fig. 17"),
        moves: |b, _| {
            b.hold(0.2)
                .move_to(60.0 * MM, 0.080)
                .hold(2.0)
                .move_to(15.0 * MM, 0.080)
                .hold(0.5)
                .move_to(110.0 * MM, 0.080)
                .hold(5.5)
                .move_to(0.0, 0.150)
                .hold(0.3)
                .initial_speed(BRAKING_INITIAL_SPEED)
                .build()
        },
    },
    Named {
        name: "static",
        description: "press slowly from 5 to 25 mm at 10 mm/s (Fig. 5 bench tests, with an imposed current)",
        code_note: Some("slow press for bench tests"),
        moves: |b, _| {
            b.start_at(5.0 * MM)
                .hold(0.1)
                .move_to(25.0 * MM, 0.010)
                .build()
        },
    },
];

/// Initial vehicle speed of the braking scenarios, m/s (about 86 km/h),
/// chosen so that emergency and normal braking take about 5.5 s and 6.8 s.
pub const BRAKING_INITIAL_SPEED: f64 = 24.0;

const MM: f64 = 1e-3;

fn ramp(b: ScenarioBuilder, speed_mm_s: f64) -> Scenario {
    let v = speed_mm_s * MM;
    b.hold(0.2)
        .move_to(120.0 * MM, v)
        .hold(0.5)
        .move_to(0.0, v)
        .hold(0.3)
        .build()
}

fn intermittent(b: ScenarioBuilder) -> Scenario {
    let v = 80.0 * MM;
    let mut b = b.hold(0.2);
    for (first, back, again) in [
        (60.0, 30.0, 90.0),
        (80.0, 40.0, 110.0),
        (100.0, 50.0, 120.0),
    ] {
        b = b
            .move_to(first * MM, v)
            .hold(0.3)
            .move_to(back * MM, v)
            .hold(0.2)
            .move_to(again * MM, v)
            .hold(0.3)
            .move_to(0.0, 1.5 * v)
            .hold(0.5);
    }
    b.build()
}

/// The scenario called `name`; `seed` varies the driver slightly from run to
/// run in the braking scenarios (press speed within a few percent), as two
/// runs by a person differ. Seed 0 is the nominal driver.
pub fn by_name(name: &str, seed: u64) -> Option<Scenario> {
    let named = CATALOGUE.iter().find(|n| n.name == name)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut vary = |relative: f64| -> f64 {
        if seed == 0 {
            1.0
        } else {
            let z: f64 = StandardNormal.sample(&mut rng);
            1.0 + relative * z.clamp(-3.0, 3.0)
        }
    };
    let builder = ScenarioBuilder::new(named.name, named.description);
    Some((named.moves)(builder, &mut vary))
}

/// The scenario numbered `code` (1 = the first of [`CATALOGUE`], ...), for
/// callers that pass only integers (FMI masters); `seed` as in [`by_name`].
pub fn by_code(code: i32, seed: u64) -> Option<Scenario> {
    let index = usize::try_from(code).ok()?.checked_sub(1)?;
    by_name(CATALOGUE.get(index)?.name, seed)
}

/// The code of the scenario called `name`, at compile time (a name not in
/// [`CATALOGUE`] does not compile).
pub const fn code_of(name: &str) -> i32 {
    let mut k = 0;
    while k < CATALOGUE.len() {
        if same(CATALOGUE[k].name.as_bytes(), name.as_bytes()) {
            return k as i32 + 1;
        }
        k += 1;
    }
    panic!("not a scenario of the catalogue")
}

/// `a == b`, which a const fn cannot write for slices.
const fn same(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut k = 0;
    while k < a.len() {
        if a[k] != b[k] {
            return false;
        }
        k += 1;
    }
    true
}

/// The driver FMU's list of codes: `1 = ramp-low, ..., 3 = ramp-high (Fig. 12: ...), ...`.
pub fn code_list() -> String {
    let entries = CATALOGUE
        .iter()
        .enumerate()
        .map(|(k, n)| match n.code_note {
            Some(note) => format!("{} = {} ({note})", k + 1, n.name),
            None => format!("{} = {}", k + 1, n.name),
        });
    entries.collect::<Vec<_>>().join(", ")
}

/// The scenario called `name` (seed as in [`by_name`]), or the error every front end shows.
pub fn lookup(name: &str, seed: u64) -> Result<Scenario, String> {
    by_name(name, seed).ok_or_else(|| {
        format!(
            "unknown scenario `{name}`; known scenarios: {}",
            names().join(", ")
        )
    })
}

/// All scenario names, for error messages.
pub fn names() -> Vec<&'static str> {
    CATALOGUE.iter().map(|n| n.name).collect()
}

impl Scenario {
    /// Length of the scenario, s.
    pub fn duration(&self) -> f64 {
        self.segments
            .last()
            .map(|s| s.start_time + s.duration)
            .unwrap_or(0.0)
    }

    fn segment_at(&self, t: f64) -> Option<&Segment> {
        let k = self.segments.partition_point(|s| s.start_time <= t);
        self.segments.get(k.checked_sub(1)?)
    }

    /// Pedal displacement at time `t`, m.
    pub fn displacement(&self, t: f64) -> f64 {
        match self.segment_at(t) {
            Some(seg) => seg.displacement(t - seg.start_time),
            None => self.segments.first().map(|s| s.from).unwrap_or(0.0),
        }
    }

    /// What the driver is doing at time `t`.
    pub fn phase(&self, t: f64) -> Phase {
        self.segment_at(t)
            .map(|s| s.phase())
            .unwrap_or(Phase::Holding)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_reach_full_stroke_at_the_nominal_speed() {
        let s = by_name("ramp-medium", 0).unwrap();
        // 0.2 s rest, 120 mm at 50 mm/s = 2.4 s + ramp, hold 0.5, release, 0.3 rest.
        assert!((s.duration() - (0.2 + 2.44 + 0.5 + 2.44 + 0.3)).abs() < 1e-9);
        assert!((s.displacement(0.2 + 2.44) - 0.120).abs() < 1e-12);
        let mid = 0.2 + 1.2;
        let v = (s.displacement(mid + 1e-4) - s.displacement(mid - 1e-4)) / 2e-4;
        assert!((v - 0.050).abs() < 1e-6, "{v}");
        assert_eq!(s.phase(mid), Phase::Pressing);
        assert_eq!(s.phase(0.1), Phase::Holding);
        assert_eq!(s.phase(4.0), Phase::Releasing);
    }

    #[test]
    fn displacement_is_continuous() {
        for Named { name, .. } in CATALOGUE {
            let s = by_name(name, 3).unwrap();
            let mut last = s.displacement(0.0);
            let dt = 1e-4;
            let mut t = dt;
            while t < s.duration() {
                let x = s.displacement(t);
                assert!((x - last).abs() < 0.5 * dt + 1e-9, "{name} jumps at {t}");
                assert!((0.0..=0.120 + 1e-12).contains(&x));
                last = x;
                t += dt;
            }
        }
    }

    #[test]
    fn short_moves_use_a_triangular_profile() {
        let s = ScenarioBuilder::new("x", "").move_to(0.001, 0.3).build();
        assert!((s.displacement(s.duration()) - 0.001).abs() < 1e-12);
        assert!((s.displacement(s.duration() / 2.0) - 0.0005).abs() < 1e-9);
    }
}
