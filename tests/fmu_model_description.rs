//! The committed `modelDescription.xml` is what the variable table generates,
//! and the table's start values are the core's defaults.
//!
//! Regenerate the committed file after changing `src/fmi/variables.rs`:
//! `MRPEDAL_WRITE_MODEL_DESCRIPTION=1 cargo test --test fmu_model_description`

use mrpedal::fmi::description::{Causality, Kind};
use mrpedal::fmi::{access, table};
use mrpedal::params::SystemParams;
use mrpedal::system::Outputs;

#[test]
fn committed_model_description_is_the_generated_one() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription.xml");
    let generated = mrpedal::fmi::model_description_xml();
    if std::env::var_os("MRPEDAL_WRITE_MODEL_DESCRIPTION").is_some() {
        std::fs::write(&path, generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "modelDescription.xml differs from what src/fmi/variables.rs generates; run \
         MRPEDAL_WRITE_MODEL_DESCRIPTION=1 cargo test --test fmu_model_description"
    );
}

#[test]
fn the_packed_fmu_holds_the_generated_model_description() {
    let file = std::fs::File::open(env!("MRPEDAL_FMU")).expect("target/fmu/MRBrakePedal.fmu");
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let mut xml = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut xml)
        .unwrap();
    assert_eq!(xml, mrpedal::fmi::model_description_xml());
    for name in [
        "binaries/linux64/MRBrakePedal.so",
        "documentation/index.html",
    ] {
        assert!(zip.by_name(name).is_ok(), "{name} missing");
    }
}

#[test]
fn start_values_are_the_core_defaults() {
    let p = SystemParams::default();
    let o = Outputs::default();
    for v in table() {
        match v.kind {
            Kind::Real {
                start: Some(s),
                min,
                max,
                ..
            } => {
                let actual = access::get_real(v.var, &p, &o, 0.0).unwrap();
                assert_eq!(actual, s, "{}", v.name);
                assert!(min <= s && s <= max, "{} start outside range", v.name);
            }
            Kind::Real { start: None, .. } | Kind::Boolean { start: None } => {
                assert_eq!(v.causality, Causality::Output, "{}", v.name)
            }
            Kind::Integer { start, .. } | Kind::Enumeration { start } => {
                assert_eq!(access::get_integer(v.var, &p).unwrap(), start, "{}", v.name)
            }
            Kind::Boolean { start: Some(s) } => {
                assert_eq!(access::get_boolean(v.var, &p, &o).unwrap(), s, "{}", v.name)
            }
            Kind::String { start } => assert_eq!(start, ""),
        }
        assert!(!v.description.is_empty(), "{}", v.name);
    }
    // Every variable name is unique; every effect has its switch.
    let mut names: Vec<_> = table().iter().map(|v| v.name).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), table().len());
    for e in mrpedal::effects::Effect::ALL {
        assert!(mrpedal::fmi::value_reference(&format!("enable_{}", e.name())).is_some());
    }
}

#[test]
fn every_real_parameter_setter_reaches_its_own_field() {
    let base = SystemParams::default();
    for v in table() {
        if let (Causality::Parameter, Kind::Real { .. }) = (v.causality, v.kind) {
            let mut p = base;
            let old = access::get_real(v.var, &p, &Outputs::default(), 0.0).unwrap();
            access::set_real_param(v.var, &mut p, old + 0.125).unwrap();
            assert_ne!(p, base, "{}", v.name);
            assert_eq!(
                access::get_real(v.var, &p, &Outputs::default(), 0.0).unwrap(),
                old + 0.125
            );
            // Only that one variable changed.
            for w in table() {
                if w.var != v.var && matches!(w.kind, Kind::Real { start: Some(_), .. }) {
                    assert_eq!(
                        access::get_real(w.var, &p, &Outputs::default(), 0.0).unwrap(),
                        access::get_real(w.var, &base, &Outputs::default(), 0.0).unwrap(),
                        "{} changed {}",
                        v.name,
                        w.name
                    );
                }
            }
        }
    }
}
