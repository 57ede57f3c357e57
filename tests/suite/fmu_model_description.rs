//! The committed `modelDescription.xml` is what the variable table generates,
//! the packed FMU holds it, and its start values are the core's defaults.
//!
//! Regenerate the committed file after changing the parameter registry or
//! the variable table:
//! `MRPEDAL_WRITE_MODEL_DESCRIPTION=1 cargo test --test suite fmu_model_description`

use mrpedal::fmi::variables::{Causality, Type, Var};
use mrpedal::fmi::{table, value_reference};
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
        "modelDescription.xml differs from what the variable table generates; run \
         MRPEDAL_WRITE_MODEL_DESCRIPTION=1 cargo test --test suite fmu_model_description"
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
    let mut html = String::new();
    std::io::Read::read_to_string(
        &mut zip.by_name("documentation/index.html").unwrap(),
        &mut html,
    )
    .unwrap();
    assert_eq!(html, mrpedal::fmi::documentation_html());
    assert!(zip.by_name("binaries/linux64/MRBrakePedal.so").is_ok());
}

/// `(name, start attribute, min, max)` of a ScalarVariable in the XML.
type Declared = (String, Option<String>, Option<f64>, Option<f64>);

/// Every ScalarVariable of the generated XML, in order.
fn declared() -> Vec<Declared> {
    let attr = |block: &str, key: &str| -> Option<String> {
        let at = block.find(&format!(" {key}=\""))? + key.len() + 3;
        Some(block[at..at + block[at..].find('"')?].to_string())
    };
    let xml = mrpedal::fmi::model_description_xml();
    xml.split("<ScalarVariable")
        .skip(1)
        .map(|block| {
            let block = &block[..block.find("</ScalarVariable>").unwrap()];
            let number = |key| attr(block, key).map(|v| v.parse::<f64>().unwrap());
            (
                attr(block, "name").unwrap(),
                attr(block, "start"),
                number("min"),
                number("max"),
            )
        })
        .collect()
}

#[test]
fn start_values_are_the_core_defaults() {
    let p = SystemParams::default();
    let o = Outputs::default();
    let declared = declared();
    assert_eq!(declared.len(), table().len());
    for (vr, (v, (name, start, min, max))) in table().iter().zip(&declared).enumerate() {
        assert_eq!(v.name(), name, "value reference {vr}");
        assert!(!v.description().is_empty(), "{name}");
        let Some(start) = start else {
            assert_eq!(v.causality(), Causality::Output, "{name} has no start");
            continue;
        };
        assert_ne!(
            v.causality(),
            Causality::Output,
            "{name}: an output with a start"
        );
        match v.fmi_type() {
            Type::Real => {
                let s: f64 = start.parse().unwrap();
                assert_eq!(v.get_real(&p, &o, 0.0), Some(s), "{name}");
                assert!(
                    min.unwrap() <= s && s <= max.unwrap(),
                    "{name} start outside range"
                );
            }
            Type::Integer => {
                assert_eq!(v.get_integer(&p), Some(start.parse().unwrap()), "{name}")
            }
            Type::Boolean => {
                assert_eq!(v.get_boolean(&p, &o), Some(start == "true"), "{name}")
            }
            Type::String => assert_eq!(start, "", "{name}"),
        }
    }
    for e in mrpedal::effects::Effect::ALL {
        assert!(value_reference(&format!("enable_{}", e.name())).is_some());
    }
}

/// Value references of the first edition stay where they were.
#[test]
fn value_references_are_stable() {
    for (name, vr) in [
        ("pedal_displacement", 0),
        ("pedal_force", 1),
        ("coil_temperature_rise", 11),
        ("controller_mode", 12),
        ("bpcc_force_10", 40),
        ("coil_inductance", 60),
        ("enable_spring", 61),
        ("spring_stiffness", 68),
        ("noise_seed", 84),
        ("parameter_file", 85),
    ] {
        assert_eq!(value_reference(name), Some(vr), "{name}");
    }
}

#[test]
fn every_real_parameter_setter_reaches_its_own_field() {
    let base = SystemParams::default();
    let params = || {
        table().iter().filter_map(|v| match v {
            Var::Param(p) if p.get(&base).is_some() => Some(*p),
            _ => None,
        })
    };
    for param in params() {
        let mut p = base;
        let old = param.get(&p).unwrap();
        assert!(param.set(&mut p, old + 0.125));
        assert_ne!(p, base, "{}", param.name);
        assert_eq!(param.get(&p), Some(old + 0.125));
        // Only that one parameter changed.
        for other in params().filter(|q| q.name != param.name) {
            assert_eq!(
                other.get(&p),
                other.get(&base),
                "{} changed {}",
                param.name,
                other.name
            );
        }
    }
}
