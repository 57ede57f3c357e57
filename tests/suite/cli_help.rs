//! The command line documents itself from the code's catalogues: every
//! option has a help text, enumerated values are listed from the catalogue
//! that defines them, parameter names are the registry's (issue 20).

use clap::CommandFactory;
use mrpedal::cli::Cli;
use mrpedal::controller::ControllerMode;
use mrpedal::params::registry;

use super::cli::mrpedal_ok;

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// Every (sub)command with its path, e.g. `mrpedal calibrate`.
fn commands() -> Vec<(String, clap::Command)> {
    let root = Cli::command();
    let mut out = vec![("mrpedal".to_string(), root.clone())];
    for sub in root.get_subcommands() {
        out.push((format!("mrpedal {}", sub.get_name()), sub.clone()));
    }
    out
}

#[test]
fn every_option_and_argument_has_a_help_text() {
    let mut missing = Vec::new();
    for (path, command) in commands() {
        for arg in command.get_arguments() {
            let builtin = matches!(arg.get_id().as_str(), "help" | "version");
            if !builtin && arg.get_help().is_none() && arg.get_long_help().is_none() {
                missing.push(format!("{path} {}", arg.get_id()));
            }
        }
    }
    assert!(missing.is_empty(), "options without help: {missing:?}");
}

#[test]
fn controller_and_scenario_values_come_from_their_catalogues() {
    for (path, command) in commands() {
        for arg in command.get_arguments() {
            let values: Vec<String> = (arg.get_possible_values().iter())
                .map(|v| v.get_name().to_string())
                .collect();
            match arg.get_id().as_str() {
                "controller" => {
                    let all: Vec<String> = ControllerMode::ALL.map(|m| m.name().to_string()).into();
                    assert_eq!(values, all, "{path} --controller");
                }
                "scenario" => {
                    let mut all: Vec<String> = (mrpedal::scenario::CATALOGUE.iter())
                        .map(|named| named.name.to_string())
                        .collect();
                    if path == "mrpedal synth" {
                        let extra = mrpedal::measurement::synth::EXTRA_SCENARIOS;
                        all.extend(extra.iter().map(|(name, _)| name.to_string()));
                    }
                    assert_eq!(values, all, "{path} --scenario");
                }
                _ => {}
            }
        }
    }
}

#[test]
fn measurement_commands_show_an_example() {
    for name in ["compare", "diagnose", "fit", "calibrate", "params"] {
        let dir = tempfile::tempdir().unwrap();
        let help = stdout(&mrpedal_ok(&[name, "--help"], dir.path()));
        assert!(help.contains("Example"), "mrpedal {name} --help:\n{help}");
    }
}

#[test]
fn params_lists_every_registry_entry_under_its_one_name() {
    let dir = tempfile::tempdir().unwrap();
    let text = stdout(&mrpedal_ok(&["params", "--json"], dir.path()));
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["format"], "mrpedal-params");
    let listed: Vec<&str> = (json["parameters"].as_array().unwrap().iter())
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    let names: Vec<&str> = registry::registry()
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(listed, names);
    for p in json["parameters"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        let vr = mrpedal::fmi::variables::value_reference(name);
        assert_eq!(
            vr,
            p["value_reference"].as_u64().map(|v| v as u32),
            "{name}"
        );
    }
}

#[test]
fn fail_on_unexplained_sets_exit_status_3_only_when_unexplained() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    super::cli::synth_hidden_friction(d, "ramp-medium");
    let lacking = super::cli::mrpedal(&["compare", "d.csv", "--fail-on-unexplained"], d);
    assert_eq!(
        lacking.status.code(),
        Some(3),
        "{}",
        super::cli::stderr(&lacking)
    );
    mrpedal_ok(&["compare", "d.csv"], d);
    // A record the model explains exits 0 with the option.
    mrpedal_ok(
        &["synth", "--scenario", "ramp-medium", "--out", "clean.csv"],
        d,
    );
    let clean = super::cli::mrpedal(&["compare", "clean.csv", "--fail-on-unexplained"], d);
    assert_eq!(
        clean.status.code(),
        Some(0),
        "{}",
        super::cli::stderr(&clean)
    );
}

/// The README's path.
fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap()
}

#[test]
fn the_readme_is_a_front_page_whose_numbers_are_the_fmus() {
    let text = readme();
    let lines = text.lines().count();
    assert!(
        lines <= 250,
        "README.md has {lines} lines; reference material goes to docs/"
    );
    // The two commands come first, in the first code block.
    let first_block = text.split("```").nth(1).unwrap();
    assert!(
        first_block.contains("cargo run --release -- paper"),
        "{first_block}"
    );
    assert!(first_block.contains("tests/run_all.sh"), "{first_block}");
    // No lab notebook: commit hashes and timings by commit belong in commits.
    let hash = text.split(|c: char| !c.is_ascii_alphanumeric()).find(|w| {
        w.len() >= 7
            && w.chars().all(|c| c.is_ascii_hexdigit())
            && w.chars().any(|c| c.is_ascii_digit())
            && w.chars().any(|c| c.is_ascii_alphabetic())
    });
    assert_eq!(hash, None, "a commit hash in README.md");
    // The variable counts it gives are the FMU's.
    use mrpedal::fmi::variables::{Causality, table};
    let count = |c: Causality| table().iter().filter(|v| v.causality() == c).count();
    let claim = format!(
        "{} variables: {} input, {} outputs",
        table().len(),
        count(Causality::Input),
        count(Causality::Output)
    );
    assert!(
        text.replace('\n', " ").contains(&claim),
        "README.md should say `{claim}`"
    );
}

/// Each catalogue is declared once; every entry reaches the help of the
/// command that takes it and the model description of the FMU that codes it.
#[test]
fn every_catalogue_entry_is_in_the_help_and_the_model_descriptions() {
    let dir = tempfile::tempdir().unwrap();
    // Help wraps and aligns its lines: compare with the white space folded.
    let folded = |text: String| text.split_whitespace().collect::<Vec<_>>().join(" ");
    let simulate = folded(stdout(&mrpedal_ok(&["simulate", "--help"], dir.path())));
    let pedal = mrpedal::fmi::model_description_xml();
    for mode in ControllerMode::ALL {
        let line = format!("- {}: {}", mode.name(), folded(mode.description().into()));
        assert!(simulate.contains(&line), "simulate --help: {line}");
        let code = format!("{} {}", mode.code(), mode.name());
        assert!(pedal.contains(&code), "pedal model description: {code}");
    }
    let driver = (mrpedal::fmi::models::driver::model_description_xml)();
    for (k, named) in mrpedal::scenario::CATALOGUE.iter().enumerate() {
        let line = format!("- {}: {}", named.name, folded(named.description.into()));
        assert!(simulate.contains(&line), "simulate --help: {line}");
        let code = format!("{} = {}", k + 1, named.name);
        assert!(driver.contains(&code), "driver model description: {code}");
    }
    let effects = stdout(&mrpedal_ok(&["effects"], dir.path()));
    for effect in mrpedal::effects::Effect::ALL {
        let switch = format!("enable_{}", effect.name());
        assert!(
            effects.contains(effect.description()),
            "mrpedal effects: {effect}"
        );
        assert!(pedal.contains(&switch), "pedal model description: {switch}");
    }
}
