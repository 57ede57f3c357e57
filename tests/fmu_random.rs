//! Randomized call sequences through the C API: valid and invalid calls in
//! random order with random arguments (seeded, reproducible), huge and
//! tiny times and steps, parameter files past their bounds, forged states
//! with recomputed checksums, stale handles, two threads. Checks that
//! nothing crashes or panics (a caught panic would be logged as "internal
//! error"), that every call returns within a bounded time, that fmi2OK never
//! comes with a non-finite output, that every fmi2Error of a live instance
//! is logged, and that all instances are freed at the end. Own test binary:
//! the live-instance count is process-wide.
//!
//! The quick tier runs by default; `MRPEDAL_LONG_TESTS=1` runs the long
//! tier (over a million calls).

mod common;

use std::ffi::CString;

use common::{Log, callbacks, guid};
use mrpedal::fmi::api::*;
use mrpedal::fmi::table;
use mrpedal::fmi::types::*;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

struct Live {
    c: fmi2Component,
    log: Box<Log>,
    states: Vec<fmi2FMUstate>,
    bytes: Vec<Vec<u8>>,
}

struct Gen(ChaCha8Rng);

impl Gen {
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn real(&mut self) -> f64 {
        match self.below(10) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => -1e12,
            3 => 0.0,
            8 => [4e17, 1e300, 5e-324, f64::MAX, 1e-300][self.below(5)],
            4 => self.unit() * 0.12,
            5 => -self.unit(),
            _ => self.unit() * 100.0,
        }
    }
    fn vr(&mut self) -> u32 {
        if self.chance(0.1) {
            (table().len() + self.below(10)) as u32
        } else {
            self.below(table().len()) as u32
        }
    }
}

/// Parameter files at and past the bounds: (file name, parameters).
const PARAMETER_FILES: [(&str, &str); 4] = [
    ("valid.json", r#"{"plant":{"friction":{"force":12.0}}}"#),
    ("pwm.json", r#"{"controller":{"pwm_period":1e-300}}"#),
    ("seed.json", r#"{"noise":{"seed":5000000000}}"#),
    ("edge.json", r#"{"controller":{"pwm_period":1e-4}}"#),
];

fn parameter_files() -> (tempfile::TempDir, Vec<CString>) {
    let dir = tempfile::tempdir().unwrap();
    let paths = PARAMETER_FILES
        .iter()
        .map(|(name, body)| {
            let path = dir.path().join(name);
            let text =
                format!(r#"{{"format":"mrpedal-parameters","version":1,"parameters":{body}}}"#);
            std::fs::write(&path, text).unwrap();
            CString::new(path.to_str().unwrap()).unwrap()
        })
        .collect();
    (dir, paths)
}

/// A serialized state with bits flipped and the checksum made to match.
fn forge(bytes: &mut [u8], g: &mut Gen) {
    const HEADER: usize = 36;
    if bytes.len() > HEADER {
        let at = HEADER + g.below(bytes.len() - HEADER);
        bytes[at] ^= 1 << g.below(8);
        let sum = mrpedal::fmi::component::checksum(&bytes[HEADER..]);
        bytes[28..36].copy_from_slice(&sum.to_le_bytes());
    }
}

/// No call may take longer than this (the longest step allowed does 1e6 control updates).
const CALL_LIMIT: std::time::Duration = std::time::Duration::from_secs(2);

fn run(seed: u64, iterations: usize) -> (usize, usize) {
    let (_dir, files) = parameter_files();
    let mut g = Gen(ChaCha8Rng::seed_from_u64(seed));
    let mut live: Vec<Live> = Vec::new();
    let mut freed: Vec<fmi2Component> = Vec::new();
    let good_guid = guid();
    let bad_guid = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let (mut errors, mut calls) = (0, 0);
    for _ in 0..iterations {
        if live.is_empty() || g.chance(0.02) {
            let log = Box::<Log>::default();
            let cb = callbacks(&log);
            let guid = if g.chance(0.1) { &bad_guid } else { &good_guid };
            let kind = if g.chance(0.05) {
                fmi2ModelExchange
            } else {
                fmi2CoSimulation
            };
            let c = unsafe {
                fmi2Instantiate(
                    c"random".as_ptr(),
                    kind,
                    guid.as_ptr(),
                    c"file:///nonexistent/resources".as_ptr(),
                    &cb,
                    0,
                    g.below(2) as i32,
                )
            };
            if c.is_null() {
                assert!(log.count() > 0, "refused instantiation not logged");
            } else {
                live.push(Live {
                    c,
                    log,
                    states: Vec::new(),
                    bytes: Vec::new(),
                });
            }
            continue;
        }
        if g.chance(0.01) {
            let k = g.below(live.len());
            let inst = live.swap_remove(k);
            unsafe { fmi2FreeInstance(inst.c) };
            freed.push(inst.c);
            continue;
        }
        if g.chance(0.01) {
            // Freed or null components: refused, never dereferenced (an
            // address may have been reused by a newer instance: then it is
            // simply a valid call).
            let c = if freed.is_empty() || g.chance(0.3) {
                std::ptr::null_mut()
            } else {
                freed[g.below(freed.len())]
            };
            let status = unsafe { fmi2DoStep(c, 0.0, 0.001, 1) };
            // Handles are never reused: a freed one reaches nothing.
            assert_eq!(status, fmi2Error);
            continue;
        }
        let k = g.below(live.len());
        let inst = &mut live[k];
        let c = inst.c;
        let before = inst.log.count();
        calls += 1;
        let started = std::time::Instant::now();
        let status = unsafe {
            match g.below(22) {
                0 => fmi2SetupExperiment(
                    c,
                    g.below(2) as i32,
                    g.real(),
                    g.real().abs() * 0.0,
                    g.below(2) as i32,
                    g.real(),
                ),
                1 => fmi2EnterInitializationMode(c),
                2 => fmi2ExitInitializationMode(c),
                3 => fmi2Terminate(c),
                4 => fmi2Reset(c),
                5 | 6 => {
                    let n = g.below(4);
                    let vrs: Vec<u32> = (0..n).map(|_| g.vr()).collect();
                    let values: Vec<f64> = (0..n).map(|_| g.real()).collect();
                    if g.chance(0.05) {
                        fmi2SetReal(c, std::ptr::null(), n, values.as_ptr())
                    } else {
                        fmi2SetReal(c, vrs.as_ptr(), n, values.as_ptr())
                    }
                }
                7 => {
                    let n = g.below(5);
                    let vrs: Vec<u32> = (0..n).map(|_| g.vr()).collect();
                    let mut values = vec![0.0; n];
                    if g.chance(0.05) {
                        fmi2GetReal(c, vrs.as_ptr(), n, std::ptr::null_mut())
                    } else {
                        let s = fmi2GetReal(c, vrs.as_ptr(), n, values.as_mut_ptr());
                        if s == fmi2OK {
                            // fmi2OK: every value finite and inside its declared range.
                            for (vr, v) in vrs.iter().zip(&values) {
                                let (lo, hi) = table()[*vr as usize].real_range().unwrap();
                                assert!(lo <= *v && *v <= hi, "vr {vr} = {v} outside [{lo}, {hi}]");
                            }
                        }
                        s
                    }
                }
                8 => {
                    let vr = g.vr();
                    let v = g.below(12) as i32 - 3;
                    if g.chance(0.5) {
                        fmi2SetInteger(c, &vr, 1, &v)
                    } else {
                        let mut out = 0;
                        fmi2GetInteger(c, &vr, 1, &mut out)
                    }
                }
                9 => {
                    let vr = g.vr();
                    let v = g.below(3) as i32;
                    if g.chance(0.5) {
                        fmi2SetBoolean(c, &vr, 1, &v)
                    } else {
                        let mut out = 0;
                        fmi2GetBoolean(c, &vr, 1, &mut out)
                    }
                }
                10 => {
                    let vr = g.vr();
                    if g.chance(0.5) {
                        let value = match g.below(4) {
                            0 => c"".as_ptr(),
                            1 => c"missing.json".as_ptr(),
                            _ => files[g.below(files.len())].as_ptr(),
                        };
                        fmi2SetString(c, &vr, 1, &value)
                    } else {
                        let mut out: fmi2String = std::ptr::null();
                        fmi2GetString(c, &vr, 1, &mut out)
                    }
                }
                11..=14 => {
                    let mut now = 0.0;
                    let s = fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut now);
                    if s != fmi2OK {
                        assert!(inst.log.count() > before, "refused status query not logged");
                    }
                    let before = inst.log.count();
                    let t = if g.chance(0.9) { now } else { g.real() };
                    let h = match g.below(11) {
                        0 => 0.0,
                        1 => -0.001,
                        2 => f64::NAN,
                        3 => 0.02 + g.unit() * 0.3,
                        4 => [5e-324, 1e-9, 1e300, 1e12, 4e17][g.below(5)],
                        _ => 0.0005 + g.unit() * 0.01,
                    };
                    let status = fmi2DoStep(c, t, h, 1);
                    if status == fmi2Error {
                        assert!(inst.log.count() > before, "refused fmi2DoStep not logged");
                    }
                    status
                }
                15 => {
                    let mut state: fmi2FMUstate = std::ptr::null_mut();
                    let s = fmi2GetFMUstate(c, &mut state);
                    if s == fmi2OK {
                        inst.states.push(state);
                    }
                    s
                }
                16 => {
                    let state = if inst.states.is_empty() || g.chance(0.1) {
                        0xdead_0000 as fmi2FMUstate
                    } else {
                        inst.states[g.below(inst.states.len())]
                    };
                    fmi2SetFMUstate(c, state)
                }
                17 => {
                    if inst.states.is_empty() {
                        fmi2FreeFMUstate(c, std::ptr::null_mut())
                    } else {
                        let k = g.below(inst.states.len());
                        let mut state = inst.states.swap_remove(k);
                        fmi2FreeFMUstate(c, &mut state)
                    }
                }
                18 => {
                    if inst.states.is_empty() {
                        let mut size = 0;
                        fmi2SerializedFMUstateSize(c, std::ptr::null_mut(), &mut size)
                    } else {
                        let state = inst.states[g.below(inst.states.len())];
                        let mut size = 0;
                        let s = fmi2SerializedFMUstateSize(c, state, &mut size);
                        assert_eq!(s, fmi2OK);
                        let mut bytes = vec![0u8; size];
                        let s =
                            fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr() as *mut i8, size);
                        assert_eq!(s, fmi2OK);
                        if g.chance(0.3) {
                            let at = g.below(bytes.len());
                            bytes[at] ^= 1 << g.below(8);
                        } else if g.chance(0.5) {
                            forge(&mut bytes, &mut g);
                        }
                        inst.bytes.push(bytes);
                        s
                    }
                }
                19 => {
                    let mut state: fmi2FMUstate = std::ptr::null_mut();
                    let bytes = if inst.bytes.is_empty() || g.chance(0.2) {
                        (0..g.below(200)).map(|_| g.below(256) as u8).collect()
                    } else {
                        inst.bytes[g.below(inst.bytes.len())].clone()
                    };
                    let s = fmi2DeSerializeFMUstate(
                        c,
                        bytes.as_ptr() as *const i8,
                        bytes.len(),
                        &mut state,
                    );
                    if s == fmi2OK {
                        inst.states.push(state);
                    }
                    s
                }
                20 => {
                    let names = [
                        c"logCalls".as_ptr(),
                        c"logStatusError".as_ptr(),
                        c"bogus".as_ptr(),
                    ];
                    fmi2SetDebugLogging(c, g.below(2) as i32, g.below(4), names.as_ptr())
                }
                _ => match g.below(4) {
                    0 => fmi2EnterEventMode(c),
                    1 => fmi2CancelStep(c),
                    2 => fmi2GetDirectionalDerivative(
                        c,
                        std::ptr::null(),
                        0,
                        std::ptr::null(),
                        0,
                        std::ptr::null(),
                        std::ptr::null_mut(),
                    ),
                    _ => fmi2GetRealOutputDerivatives(
                        c,
                        std::ptr::null(),
                        0,
                        std::ptr::null(),
                        std::ptr::null_mut(),
                    ),
                },
            }
        };
        assert!(
            started.elapsed() < CALL_LIMIT,
            "call #{calls} took {:?}",
            started.elapsed()
        );
        assert!((fmi2OK..=fmi2Pending).contains(&status), "status {status}");
        if status == fmi2Error {
            errors += 1;
            assert!(
                inst.log.count() > before,
                "an fmi2Error was not logged (call #{calls})"
            );
        }
        if status == fmi2Error && g.chance(0.7) {
            // Recover as a master would, to explore deeper states too.
            unsafe {
                assert_eq!(fmi2Reset(c), fmi2OK);
                if g.chance(0.8) {
                    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
                    assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
                    assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
                }
            }
        }
        let panicked = inst
            .log
            .messages
            .lock()
            .unwrap()
            .iter()
            .any(|m| m.2.contains("internal error"));
        assert!(!panicked, "a panic was caught: {}", inst.log.last());
    }
    for inst in live {
        unsafe { fmi2FreeInstance(inst.c) };
    }
    (calls, errors)
}

#[test]
fn random_call_sequences_never_crash_and_every_refusal_is_logged() {
    let long = std::env::var_os("MRPEDAL_LONG_TESTS").is_some();
    let iterations = if long { 300_000 } else { 40_000 };
    let start = std::time::Instant::now();
    // Two threads, two seeds each: instances of one thread never see the other's.
    let threads: Vec<_> = [[1, 2], [3, 20261214]]
        .into_iter()
        .map(|seeds| {
            std::thread::spawn(move || {
                seeds
                    .into_iter()
                    .map(|seed| run(seed, iterations))
                    .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
            })
        })
        .collect();
    let total = threads
        .into_iter()
        .map(|t| t.join().expect("a thread panicked"))
        .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    assert_eq!(live_instances(), 0, "instances leaked");
    eprintln!(
        "{} calls, {} refused with fmi2Error, in {:.2} s",
        total.0,
        total.1,
        start.elapsed().as_secs_f64()
    );
    assert!(total.1 > 1000 && total.0 > 100_000);
    if long {
        assert!(
            total.0 > 1_000_000,
            "the long tier made only {} calls",
            total.0
        );
    }
}
