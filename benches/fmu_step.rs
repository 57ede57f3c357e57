//! Cost of one 1 ms `fmi2DoStep` through the C API (native, no Python),
//! alone and with the master's usual set-input / get-outputs around it.
//!
//! `cargo bench --features bench --bench fmu_step`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use mrpedal::fmi::api::*;
use mrpedal::fmi::types::*;

fn instance() -> fmi2Component {
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let guid = std::ffi::CString::new(mrpedal::fmi::guid()).unwrap();
    unsafe {
        let c = fmi2Instantiate(
            c"bench".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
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

criterion_group!(benches, bench);
criterion_main!(benches);
