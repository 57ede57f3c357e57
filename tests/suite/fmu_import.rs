//! The packed `target/fmu/MRBrakePedal.fmu` loaded with the `fmi` crate
//! (unzipped, model description parsed, shared library dlopen'ed) and run.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::{FmiImport, FmiInstance, FmiStatus};
use mrpedal::params::SystemParams;
use mrpedal::scenario;
use mrpedal::sim::{self, RunOptions};

fn import() -> Fmi2Import {
    let path = env!("MRPEDAL_FMU");
    assert!(
        std::path::Path::new(path).is_file(),
        "{path} missing: build the crate (cargo build --release) first"
    );
    fmi::import::from_path(path).expect("load the FMU")
}

fn vr(import: &Fmi2Import, name: &str) -> u32 {
    import
        .model_description()
        .model_variables
        .variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("{name}"))
        .value_reference
}

#[test]
fn the_packed_fmu_describes_itself() {
    let import = import();
    let md = import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "MRBrakePedal");
    assert_eq!(md.guid, mrpedal::fmi::guid());
    let cs = md.co_simulation.as_ref().expect("Co-Simulation");
    assert_eq!(cs.model_identifier, "MRBrakePedal");
    assert!(md.model_exchange.is_none());
}

#[test]
fn the_packed_fmu_runs_like_the_native_simulation() {
    let import = import();
    let mut inst = import.instantiate_cs("pedal", false, true).unwrap();
    assert_eq!(FmiInstance::get_version(&inst), "2.0");
    FmiInstance::enter_initialization_mode(&mut inst, None, 0.0, None).unwrap();
    FmiInstance::exit_initialization_mode(&mut inst).unwrap();
    let input = vr(&import, "pedal_displacement");
    let outs = [
        vr(&import, "pedal_force"),
        vr(&import, "coil_current"),
        vr(&import, "brake_demand"),
    ];
    let sc = scenario::by_name("ramp-medium", 0).unwrap();
    let native = sim::run(&sc, &RunOptions::new(SystemParams::default())).unwrap();
    let h = 0.001;
    let mut values = [0.0; 3];
    for (k, sample) in native.samples.iter().enumerate() {
        let t = k as f64 * h;
        inst.set_real(&[input], &[sc.displacement(t)]).unwrap();
        inst.get_real(&outs, &mut values).unwrap();
        let o = &sample.outputs;
        assert_eq!(
            values.map(f64::to_bits),
            [o.pedal_force, o.coil_current, o.brake_demand].map(f64::to_bits),
            "t = {t}"
        );
        if k + 1 < native.samples.len() {
            inst.do_step(t, h, true).unwrap();
        }
    }
    // Save, step, restore through the crate's state API.
    let state = inst.get_fmu_state().unwrap();
    let t0 = sc.duration();
    inst.do_step(t0, 0.5, true).unwrap();
    inst.get_real(&outs, &mut values).unwrap();
    let after = values;
    inst.set_fmu_state(&state).ok().unwrap();
    let bytes = inst.serialize_fmu_state(&state).unwrap();
    assert!(bytes.starts_with(b"MRPEDAL"));
    inst.do_step(t0, 0.5, true).unwrap();
    inst.get_real(&outs, &mut values).unwrap();
    assert_eq!(values.map(f64::to_bits), after.map(f64::to_bits));
    FmiInstance::terminate(&mut inst).unwrap();
}

#[test]
fn two_loaded_instances_are_independent() {
    let import = import();
    let mut a = import.instantiate_cs("a", false, false).unwrap();
    let mut b = import.instantiate_cs("b", false, false).unwrap();
    let kp = vr(&import, "friction_force");
    let force = vr(&import, "pedal_force");
    let input = vr(&import, "pedal_displacement");
    for inst in [&mut a, &mut b] {
        FmiInstance::enter_initialization_mode(inst, None, 0.0, None).unwrap();
    }
    b.set_real(&[kp], &[40.0]).unwrap();
    for inst in [&mut a, &mut b] {
        FmiInstance::exit_initialization_mode(inst).unwrap();
    }
    let mut t = 0.0;
    for _ in 0..300 {
        for inst in [&mut a, &mut b] {
            inst.set_real(&[input], &[0.05 * t]).unwrap();
            inst.do_step(t, 0.001, true).unwrap();
        }
        t += 0.001;
    }
    let (mut fa, mut fb) = ([0.0], [0.0]);
    a.get_real(&[force], &mut fa).unwrap();
    b.get_real(&[force], &mut fb).unwrap();
    assert!(fb[0] > fa[0] + 20.0, "{fa:?} {fb:?}");
}
