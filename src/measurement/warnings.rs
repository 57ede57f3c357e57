//! What a person must know before trusting a result: fitted parameters on a
//! physical bound or far from their plausible values, parameters the record
//! cannot tell apart, columns whose range cannot be their quantity, irregular
//! sampling. The same objects go to the text, the report and the JSON.

use serde::Serialize;

use super::model::ParamInfo;

/// What a warning is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum WarningKind {
    /// A fitted parameter ended on a bound of the physics (a mass at 0 kg).
    PhysicalBound,
    /// A fitted parameter ended on a bound of the fit only.
    FitBound,
    /// A fitted parameter lies outside the values a rig like this has.
    Implausible,
    /// The record does not constrain a parameter.
    Unconstrained,
    /// Two parameters the record cannot tell apart.
    Correlated,
    /// The fit's normal equations are (nearly) singular.
    IllConditioned,
    /// A column whose range cannot be its quantity in the unit given.
    Unit,
    /// A column that does not vary.
    Constant,
    /// Sampling intervals that vary.
    Sampling,
    /// Holes in the time axis.
    Gap,
    /// A column quantised in steps (an encoder), smoothed before it drives the model.
    Quantised,
    /// The time axis read other than written: a start shifted to 0, a control phase estimated.
    TimeBase,
    /// Validation inputs outside the range the model was fitted on.
    Extrapolation,
}

/// One warning, with the parameter or column it concerns when there is one.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Warning {
    pub kind: WarningKind,
    pub message: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parameter: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
}

impl Warning {
    pub fn new(kind: WarningKind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
            parameter: None,
            column: None,
            value: None,
            bound: None,
        }
    }

    pub fn parameter(mut self, name: &str) -> Self {
        self.parameter = Some(name.to_string());
        self
    }

    pub fn column(mut self, name: &str) -> Self {
        self.column = Some(name.to_string());
        self
    }

    pub fn value(mut self, value: f64) -> Self {
        self.value = Some(value);
        self
    }

    pub fn bound(mut self, bound: f64) -> Self {
        self.bound = Some(bound);
        self
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// `value unit`, four significant digits.
fn shown(value: f64, unit: &str) -> String {
    let v = crate::params::significant(value);
    if unit.is_empty() || unit == "1" {
        v
    } else {
        format!("{v} {unit}")
    }
}

/// The warnings a fitted value earns: on a physical bound (compensation), on
/// a fit bound, outside the plausible values.
pub fn of_fitted(p: &ParamInfo, value: f64) -> Vec<Warning> {
    let mut out = Vec::new();
    let tol = 1e-9 * p.scale.abs().max(1e-300);
    if let Some(bound) = p.at_physical_bound(value) {
        out.push(
            Warning::new(
                WarningKind::PhysicalBound,
                format!(
                    "{} pinned at {}, its physical bound: the model is compensating for something it lacks",
                    p.name,
                    shown(bound, p.unit)
                ),
            )
            .parameter(p.name)
            .value(value)
            .bound(bound),
        );
    } else if let Some(bound) = [p.lower, p.upper]
        .into_iter()
        .find(|b| (value - b).abs() <= tol)
    {
        out.push(
            Warning::new(
                WarningKind::FitBound,
                format!(
                    "{} ended on its fit bound {}: the data push it further; the value is not a measurement",
                    p.name,
                    shown(bound, p.unit)
                ),
            )
            .parameter(p.name)
            .value(value)
            .bound(bound),
        );
    }
    if p.implausible(value) && out.iter().all(|w| w.kind != WarningKind::PhysicalBound) {
        out.push(
            Warning::new(
                WarningKind::Implausible,
                format!(
                    "{} = {} is outside the plausible {}..{}: check it, or what else it may stand in for",
                    p.name,
                    shown(value, p.unit),
                    crate::params::significant(p.plausible.0),
                    shown(p.plausible.1, p.unit)
                ),
            )
            .parameter(p.name)
            .value(value),
        );
    }
    out
}
