//! Cost of one 1 ms `fmi2DoStep` through the C API (native, no Python),
//! alone and with the master's usual set-input / get-outputs around it; of
//! an FMU state's round trip and of an instance's life.
//!
//! `cargo bench --features bench --bench fmu_step`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use mrpedal::fmi::api::*;
use mrpedal::fmi::types::*;

/// Callbacks without a logger or an allocator, as a quiet master gives them.
fn no_callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// A co-simulation instance of MRBrakePedal, not yet set up.
///
/// # Safety
/// `callbacks` must outlive the instance.
unsafe fn instantiated(callbacks: &fmi2CallbackFunctions, guid: &std::ffi::CStr) -> fmi2Component {
    let c = unsafe {
        fmi2Instantiate(
            c"bench".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        )
    };
    assert!(!c.is_null());
    c
}

fn instance() -> fmi2Component {
    let callbacks = no_callbacks();
    let guid = std::ffi::CString::new(mrpedal::fmi::guid()).unwrap();
    unsafe {
        let c = instantiated(&callbacks, &guid);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        c
    }
}

fn bench(c: &mut Criterion) {
    let vr = |n| mrpedal::fmi::value_reference(n).unwrap();
    let input = vr("pedal_displacement");
    let outputs = [vr("pedal_force"), vr("coil_current"), vr("brake_demand")];
    let h = 0.001;

    let fmu = instance();
    let mut t = 0.0;
    let mut k = 0u64;
    c.bench_function("fmi2DoStep 1 ms (pedal moving)", |b| {
        b.iter(|| unsafe {
            // A pressing/releasing triangle so the plant is never idle.
            k += 1;
            let s = 0.06 + 0.05 * (((k % 2000) as f64 / 1000.0) - 1.0).abs();
            fmi2SetReal(fmu, &input, 1, &s);
            assert_eq!(fmi2DoStep(fmu, black_box(t), h, 1), fmi2OK);
            t += h;
        })
    });
    unsafe { fmi2FreeInstance(fmu) };

    let fmu = instance();
    let mut t = 0.0;
    let mut k = 0u64;
    let mut values = [0.0; 3];
    c.bench_function("set input + get 3 outputs + fmi2DoStep 1 ms", |b| {
        b.iter(|| unsafe {
            k += 1;
            let s = 0.06 + 0.05 * (((k % 2000) as f64 / 1000.0) - 1.0).abs();
            fmi2SetReal(fmu, &input, 1, &s);
            fmi2GetReal(fmu, outputs.as_ptr(), 3, values.as_mut_ptr());
            assert_eq!(fmi2DoStep(fmu, black_box(t), h, 1), fmi2OK);
            t += h;
            black_box(values);
        })
    });
    unsafe { fmi2FreeInstance(fmu) };
}

/// The FMU state and instance life cycles a master runs around the steps.
fn lifecycle(c: &mut Criterion) {
    let fmu = instance();
    unsafe {
        let s = 0.05;
        fmi2SetReal(
            fmu,
            &mrpedal::fmi::value_reference("pedal_displacement").unwrap(),
            1,
            &s,
        );
        for k in 0..100 {
            assert_eq!(fmi2DoStep(fmu, k as f64 * 0.001, 0.001, 1), fmi2OK);
        }
    }
    let mut bytes = Vec::new();
    c.bench_function(
        "state round trip (get, size, serialize, deserialize, set, free)",
        |b| {
            b.iter(|| unsafe {
                let mut state: fmi2FMUstate = std::ptr::null_mut();
                assert_eq!(fmi2GetFMUstate(fmu, &mut state), fmi2OK);
                let mut size = 0usize;
                assert_eq!(fmi2SerializedFMUstateSize(fmu, state, &mut size), fmi2OK);
                bytes.resize(size, 0u8);
                let out = bytes.as_mut_ptr() as *mut fmi2Byte;
                assert_eq!(fmi2SerializeFMUstate(fmu, state, out, size), fmi2OK);
                let mut loaded: fmi2FMUstate = std::ptr::null_mut();
                let data = bytes.as_ptr() as *const fmi2Byte;
                assert_eq!(
                    fmi2DeSerializeFMUstate(fmu, data, size, &mut loaded),
                    fmi2OK
                );
                assert_eq!(fmi2SetFMUstate(fmu, loaded), fmi2OK);
                assert_eq!(fmi2FreeFMUstate(fmu, &mut loaded), fmi2OK);
                assert_eq!(fmi2FreeFMUstate(fmu, &mut state), fmi2OK);
            })
        },
    );
    unsafe { fmi2FreeInstance(fmu) };

    let callbacks = no_callbacks();
    let guid = std::ffi::CString::new(mrpedal::fmi::guid()).unwrap();
    c.bench_function("fmi2Instantiate + fmi2FreeInstance", |b| {
        b.iter(|| unsafe { fmi2FreeInstance(black_box(instantiated(&callbacks, &guid))) })
    });
}

/// The fastest of many batches, ns per iteration: on a shared machine the
/// mean measures the neighbours, the minimum the code (as a C harness's
/// "min of 5 x 10^6 calls" does).
fn min_per_call(batches: usize, per_batch: usize, mut f: impl FnMut()) -> f64 {
    (0..batches)
        .map(|_| {
            let start = std::time::Instant::now();
            for _ in 0..per_batch {
                f();
            }
            start.elapsed().as_secs_f64() * 1e9 / per_batch as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// The same calls, printed as the minimum over batches.
fn minimum(_: &mut Criterion) {
    let vr = |n| mrpedal::fmi::value_reference(n).unwrap();
    let input = vr("pedal_displacement");
    let outputs = [vr("pedal_force"), vr("coil_current"), vr("brake_demand")];
    let fmu = instance();
    let (mut t, mut k, mut values) = (0.0, 0u64, [0.0; 3]);
    let mut step = |read: bool| unsafe {
        k += 1;
        let s = 0.06 + 0.05 * (((k % 2000) as f64 / 1000.0) - 1.0).abs();
        fmi2SetReal(fmu, &input, 1, &s);
        assert_eq!(fmi2DoStep(fmu, t, 0.001, 1), fmi2OK);
        t += 0.001;
        if read {
            fmi2GetReal(fmu, outputs.as_ptr(), 3, values.as_mut_ptr());
        }
        black_box(values);
    };
    let alone = min_per_call(2000, 1000, || step(false));
    let read = min_per_call(2000, 1000, || step(true));
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let round_trip = min_per_call(200, 100, || unsafe {
        let mut size = 0usize;
        fmi2GetFMUstate(fmu, &mut state);
        fmi2SerializedFMUstateSize(fmu, state, &mut size);
        let mut bytes = vec![0u8; size];
        fmi2SerializeFMUstate(fmu, state, bytes.as_mut_ptr() as *mut fmi2Byte, size);
        let mut loaded: fmi2FMUstate = std::ptr::null_mut();
        fmi2DeSerializeFMUstate(fmu, bytes.as_ptr() as *const fmi2Byte, size, &mut loaded);
        fmi2SetFMUstate(fmu, loaded);
        fmi2FreeFMUstate(fmu, &mut loaded);
        fmi2FreeFMUstate(fmu, &mut state);
    });
    unsafe { fmi2FreeInstance(fmu) };
    let life = min_per_call(200, 100, || unsafe {
        fmi2FreeInstance(black_box(instance()))
    });
    println!(
        "minimum over batches, ns per call: setReal + doStep {alone:.0}, + getReal(3) {read:.0}, \
         state round trip {round_trip:.0}, instantiate + setup + initialize + free {life:.0}"
    );
}

criterion_group!(benches, bench, lifecycle, minimum);
criterion_main!(benches);
