//! The report's charts: measured and model over time and against the
//! motion, by regime, in the display units.

use super::Part;
use crate::measurement::compare::Comparison;
use crate::measurement::data::{self, Measurement, Quantity};
use crate::measurement::error::Result;
use crate::measurement::model::{ModelUnderTest, RegimeFamily};
use crate::params::registry;
use crate::plot::{self, Panel, Rgb, Series};

pub(super) fn points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().zip(y).map(|(a, b)| (*a, *b)).collect()
}

/// A quantity as the report shows it: lengths and velocities in the
/// registry's display unit (mm, mm/s), everything else, time too, in SI.
#[derive(Clone, Copy, Debug)]
pub(super) struct Shown {
    unit: &'static str,
    /// Displayed value per SI value.
    per_si: f64,
}

impl Shown {
    pub(super) fn of(quantity: Quantity) -> Self {
        let si = data::units_of(quantity).first().map_or("", |u| u.0);
        let display = (quantity != Quantity::Time)
            .then(|| registry::display_unit(si))
            .flatten()
            .and_then(|d| data::unit_factor(quantity, d).map(|f| (d, f)));
        match display {
            Some((unit, factor)) => Self {
                unit,
                per_si: 1.0 / factor,
            },
            None => Self {
                unit: si,
                per_si: 1.0,
            },
        }
    }

    /// The record's column `name`, as the rig's model declares its quantity.
    pub(super) fn column(model: &dyn ModelUnderTest, name: &str) -> Self {
        let quantity = (model.columns().iter())
            .find(|c| c.name == name)
            .map_or(Quantity::Force, |c| c.quantity);
        Self::of(quantity)
    }

    pub(super) fn values(self, v: &[f64]) -> Vec<f64> {
        v.iter().map(|x| x * self.per_si).collect()
    }

    /// An axis label: `what (unit)`.
    pub(super) fn axis(self, what: &str) -> String {
        format!("{what} ({})", self.unit)
    }
}

/// A parameter's unit as shown (the registry's display unit for m, m/s and
/// s: mm, mm/s, ms) and the factor its values are multiplied by.
pub(super) fn parameter_unit(unit: &'static str) -> (&'static str, f64) {
    [Quantity::Length, Quantity::Velocity, Quantity::Time]
        .into_iter()
        .filter(|q| data::unit_factor(*q, unit) == Some(1.0))
        .find_map(|q| {
            let d = registry::display_unit(unit)?;
            Some((d, 1.0 / data::unit_factor(q, d)?))
        })
        .unwrap_or((unit, 1.0))
}

/// One chart of a page.
struct Chart {
    /// Its id in the page (with the part's prefix) and name in `index.md`.
    name: &'static str,
    title: String,
    axes: (String, String),
    series: Vec<Series>,
}

impl Chart {
    fn new(name: &'static str, title: &str, axes: (String, String), series: Vec<Series>) -> Self {
        Self {
            name,
            title: title.to_string(),
            axes,
            series,
        }
    }
}

const MEASURED: Rgb = (31, 119, 180);
const MODEL: Rgb = (214, 39, 40);

/// Measured and model against the same x: the model first, wide and
/// translucent, the measured over it, thin, so that both stay visible where
/// they agree.
pub(super) fn measured_and_model(
    x: &[f64],
    measured: &[f64],
    model: &[f64],
    dots: bool,
) -> Vec<Series> {
    let (a, b) = (points(x, measured), points(x, model));
    if dots {
        vec![
            Series::dots("model", b)
                .color(MODEL)
                .width(4.0)
                .opacity(0.4),
            Series::dots("measured", a)
                .color(MEASURED)
                .width(2.0)
                .opacity(0.8),
        ]
    } else {
        vec![
            Series::new("model", b).color(MODEL).width(3.5).opacity(0.5),
            Series::new("measured", a).color(MEASURED).width(1.0),
        ]
    }
}

/// A regime family as background bands: one series of time spans per regime,
/// each in its regime's colour.
fn bands(time: &[f64], family: &RegimeFamily) -> Vec<Series> {
    let mut spans = vec![Vec::new(); family.labels.len()];
    let mut k = 0;
    while k < time.len() {
        let mut j = k;
        while j + 1 < time.len() && family.index[j + 1] == family.index[k] {
            j += 1;
        }
        if let Some(i) = family.index[k] {
            spans[i as usize].push((time[k], time[j]));
        }
        k = j + 1;
    }
    (family.labels.iter().zip(spans).enumerate())
        .map(|(i, (label, s))| {
            Series::bands(format!("{}={label}", family.name), s).color(plot::regime_band(i))
        })
        .collect()
}

/// The residual against `x` as dots, one colour per regime of `family`
/// (the colour of its bands on the time chart), samples set apart in black.
fn by_regime(
    x: &[f64],
    residual: &[f64],
    family: Option<&RegimeFamily>,
    data: &Measurement,
) -> Vec<Series> {
    let Some(f) = family else {
        return vec![Series::dots("residual", points(x, residual))];
    };
    let mut groups = vec![Vec::new(); f.labels.len()];
    let (mut none, mut apart) = (Vec::new(), Vec::new());
    for (k, p) in x.iter().zip(residual).enumerate() {
        let p = (*p.0, *p.1);
        if !data.used(k) {
            apart.push(p);
        } else {
            match f.index.get(k).copied().flatten() {
                Some(i) => groups[i as usize].push(p),
                None => none.push(p),
            }
        }
    }
    let mut series: Vec<Series> = (f.labels.iter().zip(groups).enumerate())
        .map(|(i, (label, g))| {
            Series::dots(format!("{}={label}", f.name), g).color(plot::regime_color(i))
        })
        .collect();
    series.push(Series::dots(format!("{}: none", f.name), none).color(plot::UNCLASSIFIED));
    series.push(Series::dots("set apart", apart).color((0, 0, 0)));
    series
}

/// The comparison's charts, each under `prefix` + its name.
pub(super) fn comparison_plots(
    prefix: &str,
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Part> {
    let mut charts = time_charts(model, data, cmp)?;
    charts.extend(motion_charts(model, data, cmp)?);
    let mut part = Part::default();
    for c in charts {
        let panel = Panel {
            title: &c.title,
            x_label: &c.axes.0,
            y_label: &c.axes.1,
            series: c.series,
        };
        part.chart(&format!("{prefix}{}", c.name), c.name, &[panel])?;
    }
    Ok(part)
}

/// Force, the command (if predicted) and the residual over the regimes, against time.
fn time_charts(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Vec<Chart>> {
    let channels = model.channels();
    let t = &data.time;
    let f = data.require(channels.force)?;
    let force = Shown::column(model, channels.force);
    let time = Shown::of(Quantity::Time).axis("time");
    let mut charts = vec![Chart::new(
        "force",
        "Force: measured and model",
        (time.clone(), force.axis("force")),
        measured_and_model(t, f, &cmp.force_model, false),
    )];
    if let (Some(cm), Some(cy)) = (&cmp.current_model, data.channel(channels.command)) {
        let command = Shown::column(model, channels.command);
        charts.push(Chart::new(
            "current",
            &format!("{}: measured and model", channels.command),
            (time.clone(), command.axis(channels.command)),
            measured_and_model(t, &command.values(cy), &command.values(cm), false),
        ));
    }
    let phase = cmp.families.first();
    let mut series = phase.map(|p| bands(t, p)).unwrap_or_default();
    series.push(
        Series::new("residual", points(t, &cmp.force_residual))
            .color((40, 40, 40))
            .width(1.0),
    );
    let title = match phase {
        Some(p) => format!(
            "Force residual (model - measured) over the {} regimes",
            p.name
        ),
        None => "Force residual (model - measured)".to_string(),
    };
    charts.push(Chart::new(
        "residual",
        &title,
        (time, force.axis("residual")),
        series,
    ));
    Ok(charts)
}

/// Force and residual against displacement and velocity, if the record has
/// the motion; the residual's dots coloured by the regimes of the time chart.
fn motion_charts(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Vec<Chart>> {
    let channels = model.channels();
    let Some(s) = data.channel(channels.displacement) else {
        return Ok(Vec::new());
    };
    let f = data.require(channels.force)?;
    let force = Shown::column(model, channels.force);
    let (xs, vs) = (
        Shown::column(model, channels.displacement),
        Shown::of(Quantity::Velocity),
    );
    let (s, v) = (xs.values(s), vs.values(&model.velocity(data)));
    let family = cmp.families.first();
    let by = family
        .map(|p| format!(", by {}", p.name))
        .unwrap_or_default();
    let residual = |x: &[f64]| by_regime(x, &cmp.force_residual, family, data);
    Ok(vec![
        Chart::new(
            "loop",
            "Force against displacement",
            (xs.axis("displacement"), force.axis("force")),
            measured_and_model(&s, f, &cmp.force_model, false),
        ),
        Chart::new(
            "force_velocity",
            "Force against velocity",
            (vs.axis("velocity"), force.axis("force")),
            measured_and_model(&v, f, &cmp.force_model, true),
        ),
        Chart::new(
            "residual_vs_displacement",
            &format!("Residual against displacement{by}"),
            (xs.axis("displacement"), force.axis("residual")),
            residual(&s),
        ),
        Chart::new(
            "residual_vs_velocity",
            &format!("Residual against velocity{by}"),
            (vs.axis("velocity"), force.axis("residual")),
            residual(&v),
        ),
    ])
}
