//! The three model descriptions' units and types, and the physics reference
//! they cite: one `SimpleType` per unit carrying the unit's quantity, every
//! Real variable declaring its unit's type, only the units and display
//! units some variable uses, angular units with `rad="1"`, and descriptions
//! that cite `documentation/model.md`, which every packed FMU carries.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Read;

use mrpedal::fmi::MODELS;

type Attributes<'a> = BTreeMap<&'a str, &'a str>;

/// The attributes of a start tag's text (after the tag name).
fn attributes(tag: &str) -> Attributes<'_> {
    let mut out = BTreeMap::new();
    let mut rest = tag;
    while let Some(eq) = rest.find("=\"") {
        let key = rest[..eq].rsplit(char::is_whitespace).next().unwrap();
        let len = rest[eq + 2..].find('"').unwrap();
        out.insert(key, &rest[eq + 2..eq + 2 + len]);
        rest = &rest[eq + 3 + len..];
    }
    out
}

/// Where each `<name ...>` element of `xml` starts (after the tag name).
fn starts(xml: &str, name: &str) -> Vec<usize> {
    let open = format!("<{name}");
    xml.match_indices(&open)
        .map(|(at, _)| at + open.len())
        .filter(|&at| matches!(xml[at..].chars().next(), Some(' ' | '\n' | '>' | '/')))
        .collect()
}

/// Every `<name ...>` start tag in `xml`, in order.
fn tags<'a>(xml: &'a str, name: &str) -> Vec<Attributes<'a>> {
    starts(xml, name)
        .into_iter()
        .map(|at| attributes(&xml[at..at + xml[at..].find('>').unwrap()]))
        .collect()
}

/// The text of each `<name` element up to its `</name>` (or its end).
fn blocks<'a>(xml: &'a str, name: &str) -> Vec<&'a str> {
    let close = format!("</{name}>");
    starts(xml, name)
        .into_iter()
        .map(|at| {
            let end = xml[at..].find(&close).map_or(xml.len(), |e| at + e);
            &xml[at..end]
        })
        .collect()
}

fn each_model(check: impl Fn(&str, &str)) {
    for model in &MODELS {
        check(model.identifier, (model.model_description)());
    }
}

#[test]
fn every_real_variable_declares_its_unit_s_simple_type() {
    each_model(|id, xml| {
        let types: Vec<Attributes> = blocks(xml, "SimpleType")
            .iter()
            .map(|b| {
                let mut a = attributes(&b[..b.find('>').unwrap()]);
                a.extend(tags(b, "Real")[0].clone());
                a
            })
            .collect();
        assert!(!types.is_empty(), "{id}: no TypeDefinitions");
        let by_name: BTreeMap<&str, &Attributes> = types.iter().map(|t| (t["name"], t)).collect();
        let units: BTreeSet<&str> = types.iter().map(|t| t["unit"]).collect();
        assert_eq!(by_name.len(), types.len(), "{id}: a type name twice");
        assert_eq!(units.len(), types.len(), "{id}: one SimpleType per unit");
        for t in &types {
            assert_eq!(t["quantity"], t["name"], "{id}");
        }
        let variables = blocks(xml, "ScalarVariable");
        assert!(variables.len() > 2, "{id}");
        for block in variables {
            let name = attributes(&block[..block.find('>').unwrap()])["name"];
            for real in tags(block, "Real") {
                let declared = by_name
                    .get(real["declaredType"])
                    .unwrap_or_else(|| panic!("{id}: {name} declares no known type"));
                assert_eq!(declared["unit"], real["unit"], "{id}: {name}");
            }
        }
        // Each type is some variable's.
        for name in by_name.keys() {
            assert!(
                xml.contains(&format!("declaredType=\"{name}\"")),
                "{id}: {name} unused"
            );
        }
    });
    // The quantities a tool shows, for the units that matter most here.
    let pedal = MODELS[0].model_description;
    for (unit, quantity) in [("N", "Force"), ("m", "Length"), ("A", "ElectricCurrent")] {
        assert!(
            pedal().contains(&format!("<Real quantity=\"{quantity}\" unit=\"{unit}\"")),
            "{unit}"
        );
    }
    let bench = (MODELS[1].model_description)();
    assert!(bench.contains("<Real quantity=\"AngularVelocity\" unit=\"rad/s\"/>"));
    assert!(bench.contains("<Real quantity=\"Torque\" unit=\"N.m\"/>"));
}

#[test]
fn only_used_units_and_display_units_are_defined_and_radians_count() {
    each_model(|id, xml| {
        let reals: Vec<Attributes> = blocks(xml, "ScalarVariable")
            .into_iter()
            .flat_map(|b| tags(b, "Real"))
            .collect();
        for unit in blocks(xml, "Unit") {
            let name = attributes(&unit[..unit.find('>').unwrap()])["name"];
            assert!(
                reals.iter().any(|r| r["unit"] == name),
                "{id}: unit {name} defined, no variable has it"
            );
            for display in tags(unit, "DisplayUnit") {
                assert!(
                    reals
                        .iter()
                        .any(|r| r.get("displayUnit") == Some(&display["name"])),
                    "{id}: display unit {} defined, no variable shows it",
                    display["name"]
                );
            }
            let base = &tags(unit, "BaseUnit")[0];
            if name == "rad/s" {
                assert_eq!(base.get("rad"), Some(&"1"), "{id}");
                assert_eq!(base.get("s"), Some(&"-1"), "{id}");
            }
        }
        for r in &reals {
            assert!(
                xml.contains(&format!("<Unit name=\"{}\">", r["unit"])),
                "{id}: unit {} used but not defined",
                r["unit"]
            );
        }
    });
}

#[test]
fn descriptions_cite_the_physics_reference_the_fmu_carries() {
    let reference = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/model.md"),
    )
    .unwrap();
    let dir = std::path::Path::new(env!("MRPEDAL_FMU_DIR"));
    let mut cited = 0;
    for model in &MODELS {
        let xml = (model.model_description)();
        for d in tags(xml, "ScalarVariable") {
            let text = d["description"];
            assert!(!text.contains("docs/"), "{}: {text}", model.identifier);
            cited += text.matches("documentation/model.md §").count();
        }
        let file = std::fs::File::open(dir.join(format!("{}.fmu", model.identifier))).unwrap();
        let mut zip = zip::ZipArchive::new(file).unwrap();
        let mut packed = String::new();
        zip.by_name("documentation/model.md")
            .unwrap()
            .read_to_string(&mut packed)
            .unwrap();
        assert_eq!(packed, reference, "{}", model.identifier);
        let mut index = String::new();
        zip.by_name("documentation/index.html")
            .unwrap()
            .read_to_string(&mut index)
            .unwrap();
        assert!(
            index.contains("<a href=\"model.md\">"),
            "{}",
            model.identifier
        );
        assert!(!index.contains("docs/model.md"), "{}", model.identifier);
    }
    // controller_mode cites §6 (the controller modes).
    assert!(cited >= 1);
    let pedal = (MODELS[0].model_description)();
    assert!(pedal.contains("(documentation/model.md §6)"));
}
