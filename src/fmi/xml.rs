// Writes `modelDescription.xml` from the table in `variables.rs`.
//
// Data and string handling only, no crate types: `build.rs` `include!`s this
// file next to `variables.rs`. The GUID is a hash of the rest of the
// document, so any change to the variables changes it, and the library (which
// runs the same code) knows the GUID of the XML it was built with.

/// 64-bit FNV-1a.
pub fn fnv1a64(seed: u64, bytes: &[u8]) -> u64 {
    let mut h = seed;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

/// Shortest decimal text that reads back as the same `f64`.
fn num(x: f64) -> String {
    format!("{x}")
}

const GUID_PLACEHOLDER: &str = "@GUID@";

/// The GUID of a model description written with `GUID_PLACEHOLDER`.
fn guid_of(document: &str) -> String {
    let a = fnv1a64(0xcbf2_9ce4_8422_2325, document.as_bytes());
    let b = fnv1a64(0x6c62_272e_07bb_0142, document.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The complete `modelDescription.xml` and its GUID; `version` is the crate version.
pub fn model_description(version: &str) -> (String, String) {
    let vars = variables();
    let causality = |c: Causality| match c {
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Parameter => "parameter",
    };
    let variability = |v: Variability| match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    };
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<fmiModelDescription\n  fmiVersion=\"2.0\"\n  modelName=\"{MODEL_NAME}\"\n  guid=\"{GUID_PLACEHOLDER}\"\n  description=\"{}\"\n  author=\"mrpedal developers\"\n  version=\"{version}\"\n  license=\"MIT\"\n  generationTool=\"mrpedal {version} (build.rs from src/fmi/variables.rs)\"\n  variableNamingConvention=\"flat\"\n  numberOfEventIndicators=\"0\">\n",
        escape(MODEL_DESCRIPTION)
    ));
    x.push_str(&format!(
        "  <CoSimulation\n    modelIdentifier=\"{MODEL_NAME}\"\n    needsExecutionTool=\"false\"\n    canHandleVariableCommunicationStepSize=\"true\"\n    canInterpolateInputs=\"false\"\n    maxOutputDerivativeOrder=\"0\"\n    canRunAsynchronuously=\"false\"\n    canBeInstantiatedOnlyOncePerProcess=\"false\"\n    canNotUseMemoryManagementFunctions=\"true\"\n    canGetAndSetFMUstate=\"true\"\n    canSerializeFMUstate=\"true\"\n    providesDirectionalDerivative=\"false\"/>\n"
    ));

    x.push_str("  <UnitDefinitions>\n");
    for u in UNITS.iter() {
        let mut base = String::new();
        for (name, e) in u.exponents {
            if e != 0 {
                base.push_str(&format!(" {name}=\"{e}\""));
            }
        }
        x.push_str(&format!("    <Unit name=\"{}\">\n", escape(u.name)));
        x.push_str(&format!("      <BaseUnit{base}/>\n"));
        for (name, factor) in u.display {
            x.push_str(&format!(
                "      <DisplayUnit name=\"{}\" factor=\"{}\"/>\n",
                escape(name),
                num(*factor)
            ));
        }
        x.push_str("    </Unit>\n");
    }
    x.push_str("  </UnitDefinitions>\n");

    x.push_str("  <TypeDefinitions>\n");
    x.push_str(&format!(
        "    <SimpleType name=\"{CONTROLLER_MODE_TYPE}\" description=\"controller of the pedal simulator (MODEL.md section 6)\">\n      <Enumeration>\n"
    ));
    for (k, (name, description)) in CONTROLLER_MODES.iter().enumerate() {
        x.push_str(&format!(
            "        <Item name=\"{}\" value=\"{}\" description=\"{}\"/>\n",
            escape(name),
            k + 1,
            escape(description)
        ));
    }
    x.push_str("      </Enumeration>\n    </SimpleType>\n  </TypeDefinitions>\n");

    x.push_str("  <LogCategories>\n");
    for (name, description) in LOG_CATEGORIES {
        x.push_str(&format!(
            "    <Category name=\"{name}\" description=\"{}\"/>\n",
            escape(description)
        ));
    }
    x.push_str("  </LogCategories>\n");
    x.push_str(&format!(
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>\n",
        num(DEFAULT_START_TIME),
        num(DEFAULT_STOP_TIME),
        num(DEFAULT_STEP_SIZE)
    ));

    x.push_str("  <ModelVariables>\n");
    for (k, v) in vars.iter().enumerate() {
        x.push_str(&format!(
            "    <!-- index {} -->\n    <ScalarVariable\n      name=\"{}\"\n      valueReference=\"{k}\"\n      description=\"{}\"\n      causality=\"{}\"\n      variability=\"{}\">\n",
            k + 1,
            escape(v.name),
            escape(v.description),
            causality(v.causality),
            variability(v.variability)
        ));
        let element = match v.kind {
            Kind::Real {
                unit,
                display_unit,
                start,
                min,
                max,
            } => {
                let mut e = format!("<Real unit=\"{}\"", escape(unit));
                if let Some(d) = display_unit {
                    e.push_str(&format!(" displayUnit=\"{}\"", escape(d)));
                }
                if let Some(s) = start {
                    e.push_str(&format!(" start=\"{}\"", num(s)));
                }
                e.push_str(&format!(" min=\"{}\" max=\"{}\"/>", num(min), num(max)));
                e
            }
            Kind::Integer { start, min, max } => {
                format!("<Integer start=\"{start}\" min=\"{min}\" max=\"{max}\"/>")
            }
            Kind::Boolean { start: Some(s) } => format!("<Boolean start=\"{s}\"/>"),
            Kind::Boolean { start: None } => "<Boolean/>".to_string(),
            Kind::Enumeration { start } => format!(
                "<Enumeration declaredType=\"{CONTROLLER_MODE_TYPE}\" start=\"{start}\" min=\"1\" max=\"{}\"/>",
                CONTROLLER_MODES.len()
            ),
            Kind::String { start } => format!("<String start=\"{}\"/>", escape(start)),
        };
        x.push_str(&format!("      {element}\n    </ScalarVariable>\n"));
    }
    x.push_str("  </ModelVariables>\n");

    // ModelStructure: 1-based indices into ModelVariables.
    let inputs: Vec<usize> = (0..vars.len())
        .filter(|&k| vars[k].causality == Causality::Input)
        .map(|k| k + 1)
        .collect();
    let knowns: Vec<usize> = (0..vars.len())
        .filter(|&k| vars[k].causality != Causality::Output)
        .map(|k| k + 1)
        .collect();
    let list = |items: &[usize]| {
        items
            .iter()
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    x.push_str("  <ModelStructure>\n    <Outputs>\n");
    for (k, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            if v.feedthrough {
                let kinds = vec!["dependent"; inputs.len()].join(" ");
                x.push_str(&format!(
                    "      <Unknown index=\"{}\" dependencies=\"{}\" dependenciesKind=\"{kinds}\"/>\n",
                    k + 1,
                    list(&inputs)
                ));
            } else {
                x.push_str(&format!(
                    "      <Unknown index=\"{}\" dependencies=\"\"/>\n",
                    k + 1
                ));
            }
        }
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for (k, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            let deps: Vec<usize> = knowns
                .iter()
                .copied()
                .filter(|&i| v.feedthrough || vars[i - 1].causality != Causality::Input)
                .collect();
            x.push_str(&format!(
                "      <Unknown index=\"{}\" dependencies=\"{}\"/>\n",
                k + 1,
                list(&deps)
            ));
        }
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");

    let guid = guid_of(&x);
    (x.replacen(GUID_PLACEHOLDER, &guid, 1), guid)
}
