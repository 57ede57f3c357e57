//! Nonlinear least squares on the full simulation: Levenberg–Marquardt with
//! finite-difference Jacobians (`nalgebra` for the normal equations),
//! parameter uncertainties from the Jacobian, identifiability warnings from
//! the correlations, an optional force-sensor offset as a nuisance parameter.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::data::Measurement;
use super::model::{Drive, ModelUnderTest, ParamHandle, Prediction, Transform};
use super::regimes::white_noise_sigma;

/// Residual weights: the residual of a channel is divided by its noise level.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Weights {
    /// Force sensor noise, N.
    pub force_sigma: f64,
    /// Current sensor noise, A (used when the drive predicts the current).
    pub current_sigma: f64,
}

impl Weights {
    /// Sensor noise estimated from the record itself (second differences)
    /// on the rig's force and current (or command) channels.
    pub fn estimate(data: &Measurement, model: &dyn ModelUnderTest) -> Self {
        let floor = |y: &[f64]| {
            let rms = (y.iter().map(|v| v * v).sum::<f64>() / y.len().max(1) as f64).sqrt();
            (1e-4 * rms).max(1e-9)
        };
        let (fc, cc) = channels_of(model);
        let f = data.channel(fc).unwrap_or(&[]);
        let i = data.channel(cc).unwrap_or(&[]);
        Self {
            force_sigma: white_noise_sigma(f).max(floor(f)),
            current_sigma: white_noise_sigma(i).max(floor(i)),
        }
    }
}

/// One fit: which parameters move, on which record, driven how.
pub struct Problem<'a> {
    pub data: &'a Measurement,
    pub drive: Drive,
    pub params: Vec<ParamHandle>,
    /// Fit a constant force-sensor offset too.
    pub force_offset: bool,
    pub weights: Weights,
    pub max_iterations: usize,
}

/// A fitted parameter with its standard error (physical units).
#[derive(Clone, Debug, Serialize)]
pub struct FittedParam {
    pub name: String,
    pub unit: &'static str,
    pub effect: Option<String>,
    pub start: f64,
    pub value: f64,
    pub std_error: f64,
}

impl FittedParam {
    /// `name = value ± error unit` with four significant digits at any scale.
    pub fn display(&self) -> String {
        format!(
            "{} = {} ± {} {}",
            self.name,
            significant(self.value),
            significant(self.std_error),
            self.unit
        )
    }
}

/// Four significant digits: plain notation from 0.01 to 1e6, scientific outside.
pub fn significant(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() {
        format!("{x}")
    } else if (0.01..1e6).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct FitOutcome {
    pub params: Vec<FittedParam>,
    /// Weighted cost ½Σr² before and after.
    pub cost_before: f64,
    pub cost_after: f64,
    pub iterations: usize,
    pub simulations: usize,
    /// Integrated autocorrelation time of the final residual, samples
    /// (uncertainties are inflated by its square root).
    pub correlation_time: f64,
    /// Largest |correlation| between two fitted parameters.
    pub max_correlation: f64,
    pub warnings: Vec<String>,
    #[serde(skip)]
    pub prediction: Prediction,
    /// Residual force model − measured (offset included), N.
    #[serde(skip)]
    pub force_residual: Vec<f64>,
    /// Number of weighted residuals.
    pub residual_count: usize,
}

/// Parameter name of the force-sensor offset nuisance.
pub const FORCE_OFFSET: &str = "nuisance.force_offset";

fn to_x(p: &ParamHandle, theta: f64) -> f64 {
    match p.transform {
        Transform::Linear => theta / p.scale,
        Transform::Log => theta.max(p.lower.max(1e-300)).ln(),
    }
}

fn to_theta(p: &ParamHandle, x: f64) -> f64 {
    let theta = match p.transform {
        Transform::Linear => x * p.scale,
        Transform::Log => x.exp(),
    };
    theta.clamp(p.lower, p.upper)
}

/// dθ/dx at x.
fn dtheta_dx(p: &ParamHandle, x: f64) -> f64 {
    match p.transform {
        Transform::Linear => p.scale,
        Transform::Log => x.exp(),
    }
}

/// Weighted residuals of a prediction: force rows, then current rows if predicted.
pub fn weighted_residual(
    data: &Measurement,
    prediction: &Prediction,
    offset: f64,
    weights: &Weights,
    force_channel: &str,
    current_channel: &str,
) -> Vec<f64> {
    let f = data.channel(force_channel).unwrap_or(&[]);
    let mut r: Vec<f64> = prediction
        .force
        .iter()
        .zip(f)
        .map(|(m, y)| (m + offset - y) / weights.force_sigma)
        .collect();
    if let (Some(ic), Some(im)) = (&prediction.current, data.channel(current_channel)) {
        r.extend(
            ic.iter()
                .zip(im)
                .map(|(m, y)| (m - y) / weights.current_sigma),
        );
    }
    r
}

/// Integrated autocorrelation time of a residual, in samples (≥ 1).
pub fn correlation_time(r: &[f64]) -> f64 {
    let n = r.len();
    if n < 10 {
        return 1.0;
    }
    let mean = r.iter().sum::<f64>() / n as f64;
    let var = r.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
    if var <= 0.0 {
        return 1.0;
    }
    let mut tau = 1.0;
    let max_lag = (n / 10).min(2000);
    for lag in 1..max_lag {
        let c = r[..n - lag]
            .iter()
            .zip(&r[lag..])
            .map(|(a, b)| (a - mean) * (b - mean))
            .sum::<f64>()
            / (n as f64 * var);
        if c < 0.05 {
            break;
        }
        tau += 2.0 * c;
    }
    tau
}

/// The rig's force and current channel names.
pub fn channels_of(model: &dyn ModelUnderTest) -> (&'static str, &'static str) {
    let cols = model.columns();
    let force = cols
        .iter()
        .find(|c| c.quantity == super::model::Quantity::Force)
        .map(|c| c.name)
        .unwrap_or("force");
    let current = cols
        .iter()
        .find(|c| {
            matches!(
                c.quantity,
                super::model::Quantity::Current | super::model::Quantity::Command
            )
        })
        .map(|c| c.name)
        .unwrap_or("coil_current");
    (force, current)
}

struct Evaluator<'a, 'b> {
    problem: &'b Problem<'a>,
    base: &'b dyn ModelUnderTest,
    force_channel: &'static str,
    current_channel: &'static str,
}

impl Evaluator<'_, '_> {
    /// Simulates at unknowns `x` (model params, then the offset if any).
    fn eval(&self, x: &[f64]) -> Result<(Vec<f64>, Prediction), String> {
        let mut model = self.base.clone_box();
        for (p, &xi) in self.problem.params.iter().zip(x) {
            model.set(p, to_theta(p, xi));
        }
        let prediction = model.simulate(self.problem.data, self.problem.drive)?;
        let offset = self.offset(x);
        let r = weighted_residual(
            self.problem.data,
            &prediction,
            offset,
            &self.problem.weights,
            self.force_channel,
            self.current_channel,
        );
        if r.iter().any(|v| !v.is_finite()) {
            return Err("the simulation diverged (non-finite force)".into());
        }
        Ok((r, prediction))
    }

    fn offset(&self, x: &[f64]) -> f64 {
        if self.problem.force_offset {
            x[self.problem.params.len()] * self.problem.weights.force_sigma
        } else {
            0.0
        }
    }
}

fn cost(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// Fits `problem.params` (starting from `model`'s values) and returns the
/// fitted model with the outcome.
pub fn fit(
    model: &dyn ModelUnderTest,
    problem: &Problem,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<(Box<dyn ModelUnderTest>, FitOutcome), String> {
    let (force_channel, current_channel) = channels_of(model);
    let ev = Evaluator {
        problem,
        base: model,
        force_channel,
        current_channel,
    };
    let np = problem.params.len();
    let nx = np + usize::from(problem.force_offset);
    let start: Vec<f64> = problem.params.iter().map(|p| model.get(p)).collect();
    let mut x: Vec<f64> = problem
        .params
        .iter()
        .zip(&start)
        .map(|(p, &v)| to_x(p, v.clamp(p.lower, p.upper)))
        .collect();
    if problem.force_offset {
        x.push(0.0);
    }
    let mut simulations = 1;
    let (mut r, mut prediction) = ev.eval(&x)?;
    let cost_before = cost(&r);
    let mut c = cost_before;
    let n = r.len();
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut jac = DMatrix::<f64>::zeros(n, nx);
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, 4);
    let offset_column = |jac: &mut DMatrix<f64>| {
        if problem.force_offset {
            let nf = prediction_force_rows(problem.data, force_channel);
            for i in 0..n {
                jac[(i, np)] = if i < nf { 1.0 } else { 0.0 };
            }
        }
    };
    let mut fresh_jacobian = false;
    // Finite-difference Jacobian every few iterations, Broyden rank-1 updates between:
    // each FD Jacobian costs one full simulation per parameter.
    let mut need_fd = true;
    let mut since_fd = 0;
    while iterations < problem.max_iterations && nx > 0 {
        iterations += 1;
        if need_fd {
            // Forward-difference Jacobian, columns in parallel (each column is one simulation).
            let steps: Vec<f64> = (0..np)
                .map(|j| step_for(&problem.params[j], x[j]))
                .collect();
            let columns: Vec<Result<Vec<f64>, String>> = std::thread::scope(|scope| {
                let chunks: Vec<Vec<usize>> = (0..threads)
                    .map(|t| (0..np).filter(|j| j % threads == t).collect())
                    .collect();
                let handles: Vec<_> = chunks
                    .into_iter()
                    .map(|cols| {
                        let ev = &ev;
                        let x = &x;
                        let r = &r;
                        let steps = &steps;
                        scope.spawn(move || {
                            cols.into_iter()
                                .map(|j| {
                                    let mut xj = x.clone();
                                    xj[j] += steps[j];
                                    let rj = ev.eval(&xj)?.0;
                                    if let Some(f) = progress {
                                        f();
                                    }
                                    Ok((
                                        j,
                                        rj.iter().zip(r).map(|(a, b)| (a - b) / steps[j]).collect(),
                                    ))
                                })
                                .collect::<Vec<Result<(usize, Vec<f64>), String>>>()
                        })
                    })
                    .collect();
                let mut out: Vec<Result<Vec<f64>, String>> =
                    (0..np).map(|_| Ok(Vec::new())).collect();
                for h in handles {
                    for item in h
                        .join()
                        .unwrap_or_else(|_| vec![Err("a fit thread panicked".into())])
                    {
                        match item {
                            Ok((j, col)) => out[j] = Ok(col),
                            Err(e) => out[0] = Err(e),
                        }
                    }
                }
                out
            });
            simulations += np;
            for (j, col) in columns.into_iter().enumerate() {
                let col = col?;
                for (i, v) in col.into_iter().enumerate() {
                    jac[(i, j)] = v;
                }
            }
            offset_column(&mut jac);
            fresh_jacobian = true;
            need_fd = false;
            since_fd = 0;
        }
        let jtj = jac.tr_mul(&jac);
        let rv = DVector::from_column_slice(&r);
        let mut jtr = jac.tr_mul(&rv);
        let mut jtj = jtj;
        // Active set: a parameter at a bound that the descent direction pushes further out
        // is held there (a projected step would distort the others and stall LM).
        for k in 0..np {
            let p = &problem.params[k];
            let theta = to_theta(p, x[k]);
            let tol = 1e-9 * p.scale.abs().max(1e-300);
            let at_lower = theta <= p.lower + tol && jtr[k] > 0.0;
            let at_upper = theta >= p.upper - tol && jtr[k] < 0.0;
            if at_lower || at_upper {
                for j in 0..nx {
                    jtj[(k, j)] = 0.0;
                    jtj[(j, k)] = 0.0;
                }
                jtj[(k, k)] = 1.0;
                jtr[k] = 0.0;
            }
        }
        // Inner loop: raise λ until a step lowers the cost.
        let mut improved = false;
        let mut converged = false;
        for _ in 0..8 {
            let mut a = jtj.clone();
            for k in 0..nx {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(delta) = a.clone().cholesky().map(|ch| ch.solve(&(-&jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial = x.clone();
            for k in 0..nx {
                trial[k] += delta[k];
                if k < np {
                    // Stay inside the bounds in x space too.
                    let p = &problem.params[k];
                    trial[k] = to_x(p, to_theta(p, trial[k]));
                }
            }
            simulations += 1;
            let Ok((rt, pt)) = ev.eval(&trial) else {
                lambda *= 10.0;
                continue;
            };
            let ct = cost(&rt);
            if ct < c {
                let gain = (c - ct) / c.max(1e-300);
                // Broyden: J += (Δr − J·δ)·δᵀ / (δᵀδ).
                let step = DVector::from_iterator(nx, trial.iter().zip(&x).map(|(a, b)| a - b));
                let dd = step.norm_squared();
                if dd > 0.0 {
                    let dr = DVector::from_iterator(n, rt.iter().zip(&r).map(|(a, b)| a - b));
                    let u = (dr - &jac * &step) / dd;
                    jac += u * step.transpose();
                    offset_column(&mut jac);
                }
                x = trial;
                r = rt;
                prediction = pt;
                c = ct;
                lambda = (lambda / 3.0).max(1e-9);
                improved = true;
                let largest_step = step.iter().fold(0.0f64, |m, d| m.max(d.abs()));
                converged = gain < 1e-5 || largest_step < 1e-4;
                break;
            }
            lambda *= 4.0;
        }
        // The FD Jacobian was taken at the point the step started from.
        let was_fresh = fresh_jacobian;
        if std::env::var_os("MRPEDAL_FIT_TRACE").is_some() {
            eprintln!(
                "iter {iterations}: cost {c:.6e} lambda {lambda:.1e} improved {improved} converged {converged} fresh {was_fresh}"
            );
        }
        if improved {
            fresh_jacobian = false;
        }
        since_fd += 1;
        if !improved || converged {
            if was_fresh {
                break;
            }
            // Stalled on an updated Jacobian: confirm with a fresh one before stopping.
            need_fd = true;
            continue;
        }
        if since_fd >= 4 {
            need_fd = true;
        }
    }
    if !fresh_jacobian && nx > 0 {
        // Uncertainties need the Jacobian at the optimum; the last one is one step away, close enough
        // for small steps, so only recompute when the last step was accepted.
        let steps: Vec<f64> = (0..np)
            .map(|j| step_for(&problem.params[j], x[j]))
            .collect();
        for j in 0..np {
            let mut xj = x.clone();
            xj[j] += steps[j];
            let rj = ev.eval(&xj)?.0;
            simulations += 1;
            for i in 0..n {
                jac[(i, j)] = (rj[i] - r[i]) / steps[j];
            }
        }
        offset_column(&mut jac);
    }

    // Uncertainty: s²·(JᵀJ)⁻¹, inflated for correlated residuals.
    let nf = prediction_force_rows(problem.data, force_channel);
    let tau = correlation_time(&r[..nf.min(r.len())]).max(if r.len() > nf {
        correlation_time(&r[nf..])
    } else {
        1.0
    });
    let dof = (n as f64 - nx as f64).max(1.0);
    let s2 = 2.0 * c / dof;
    let mut warnings = Vec::new();
    let mut std_x = vec![f64::INFINITY; nx];
    let mut max_corr: f64 = 0.0;
    let names: Vec<String> = problem
        .params
        .iter()
        .map(|p| p.name.clone())
        .chain(problem.force_offset.then(|| FORCE_OFFSET.to_string()))
        .collect();
    if nx > 0 {
        let jtj = jac.tr_mul(&jac);
        let norms: Vec<f64> = (0..nx).map(|k| jtj[(k, k)].sqrt()).collect();
        for k in 0..nx {
            if norms[k] * (s2.max(1e-300)).sqrt().recip() < 1e-6 || norms[k] == 0.0 {
                warnings.push(format!(
                    "{}: the record does not constrain it (the prediction does not change with it)",
                    names[k]
                ));
            }
        }
        // Correlation matrix of the normalised normal equations.
        let mut scaled = jtj.clone();
        for a in 0..nx {
            for b in 0..nx {
                let d = norms[a] * norms[b];
                scaled[(a, b)] = if d > 0.0 { jtj[(a, b)] / d } else { 0.0 };
            }
            if norms[a] == 0.0 {
                scaled[(a, a)] = 1.0;
            }
        }
        let svd = scaled.clone().svd(true, true);
        let smax = svd.singular_values.max();
        let smin = svd.singular_values.min();
        if let Ok(inv) = svd.pseudo_inverse(smax * 1e-12) {
            for k in 0..nx {
                if norms[k] > 0.0 {
                    std_x[k] = (s2 * tau * inv[(k, k)]).sqrt() / norms[k];
                }
            }
            for a in 0..nx {
                for b in a + 1..nx {
                    let d = (inv[(a, a)] * inv[(b, b)]).sqrt();
                    if d > 0.0 {
                        let rho = inv[(a, b)] / d;
                        max_corr = max_corr.max(rho.abs());
                        if rho.abs() > 0.95 {
                            warnings.push(format!(
                                "{} and {} cannot be told apart from this record (correlation {:.3})",
                                names[a], names[b], rho
                            ));
                        }
                    }
                }
            }
        }
        if smin <= smax * 1e-10 {
            warnings.push(format!(
                "the fit is ill-conditioned (condition number {:.1e}): some parameters are not identifiable",
                smax / smin.max(1e-300)
            ));
        }
    }
    let mut fitted = model.clone_box();
    let mut params = Vec::new();
    for (k, p) in problem.params.iter().enumerate() {
        let value = to_theta(p, x[k]);
        fitted.set(p, value);
        if (value - p.lower).abs() < 1e-12 * p.scale || (value - p.upper).abs() < 1e-12 * p.scale {
            warnings.push(format!("{}: at its bound {value}", p.name));
        }
        params.push(FittedParam {
            name: p.name.clone(),
            unit: p.unit,
            effect: p.effect.clone(),
            start: start[k],
            value,
            std_error: std_x[k] * dtheta_dx(p, x[k]).abs(),
        });
    }
    let offset = ev.offset(&x);
    if problem.force_offset {
        params.push(FittedParam {
            name: FORCE_OFFSET.to_string(),
            unit: "N",
            effect: None,
            start: 0.0,
            value: offset,
            std_error: std_x[np] * problem.weights.force_sigma,
        });
    }
    let measured = problem.data.channel(force_channel).unwrap_or(&[]);
    let force_residual = prediction
        .force
        .iter()
        .zip(measured)
        .map(|(m, y)| m + offset - y)
        .collect();
    Ok((
        fitted,
        FitOutcome {
            params,
            cost_before,
            cost_after: c,
            iterations,
            simulations,
            correlation_time: tau,
            max_correlation: max_corr,
            warnings,
            prediction,
            force_residual,
            residual_count: n,
        },
    ))
}

fn prediction_force_rows(data: &Measurement, force_channel: &str) -> usize {
    data.channel(force_channel).map(|f| f.len()).unwrap_or(0)
}

/// Finite-difference step in x: large enough to step over the encoder and
/// the piecewise laws' kinks, small enough to stay local.
fn step_for(p: &ParamHandle, x: f64) -> f64 {
    match p.transform {
        Transform::Linear => 1e-3 * (x.abs().max(0.1)),
        Transform::Log => 1e-3,
    }
}
