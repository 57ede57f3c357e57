//! Nonlinear least squares on the full simulation: Levenberg–Marquardt with
//! finite-difference Jacobians (`nalgebra` for the normal equations),
//! parameter uncertainties from the Jacobian, identifiability warnings from
//! the correlations, warnings for values on a physical bound or far from the
//! plausible ones, and the error on held-out time blocks (blocked
//! cross-validation, linearised at the optimum).

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use crate::params::significant;
use serde::Serialize;

use super::data::Measurement;
use super::error::{MeasurementError, Result};
use super::model::{Channels, Drive, ModelUnderTest, ParamId, ParamInfo, Prediction, Transform};
use super::parallel;
use super::warnings::{self, Warning, WarningKind};

mod blocked_cv;
mod residual;
pub use blocked_cv::{CV_BLOCKS, block_costs, blocked_cv_cost};
use residual::cost;
pub use residual::{Weights, correlation_time, dot, weighted_cost, weighted_residual};

/// Levenberg–Marquardt iterations per fit unless `--max-iterations` says otherwise.
pub const MAX_ITERATIONS: usize = 25;

/// What a study resolved from the command's [`super::options::ModelOptions`]
/// for compare, diagnose, fit and calibrate: the drive, the iteration cap
/// and the noise the weights are taken from.
#[derive(Clone, Debug)]
pub struct Options {
    pub drive: Drive,
    pub max_iterations: usize,
    /// Noise levels for the weights; estimated from the record if `None`.
    pub weights: Option<Weights>,
    /// Whether a calibrate round may read again, with its model, whether the
    /// rig's controller read the recorded current (not when the user said).
    pub reread_feedback: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            drive: Drive::ClosedLoop,
            max_iterations: MAX_ITERATIONS,
            weights: None,
            reread_feedback: true,
        }
    }
}

impl Options {
    pub fn weights(&self, data: &Measurement, model: &dyn ModelUnderTest) -> Weights {
        self.weights
            .unwrap_or_else(|| Weights::estimate(data, model))
    }
}

/// One fit: which parameters move, on which record, driven how.
pub struct Problem<'a> {
    pub data: &'a Measurement,
    pub drive: Drive,
    pub params: Vec<ParamId>,
    pub weights: Weights,
    pub max_iterations: usize,
}

/// A fitted parameter with its standard error (physical units).
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct FittedParam {
    pub name: &'static str,
    pub unit: &'static str,
    pub effect: Option<&'static str>,
    /// The rig's handle.
    #[serde(skip)]
    pub param: Option<ParamId>,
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

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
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
    pub warnings: Vec<Warning>,
    /// Weighted cost on held-out time blocks: each of [`CV_BLOCKS`] blocks
    /// predicted by the parameters fitted to the others (one Gauss–Newton step
    /// from the optimum without the block), summed. Equal to the cost when
    /// nothing is fitted.
    pub cv_cost: f64,
    /// The cost of each of the [`CV_BLOCKS`] time blocks at the optimum.
    pub block_costs: Vec<f64>,
    #[serde(skip)]
    pub prediction: Prediction,
    /// Residual force model − measured, N.
    #[serde(skip)]
    pub force_residual: Vec<f64>,
    /// Number of weighted residuals.
    pub residual_count: usize,
    /// Weighted residuals and the Jacobian at the optimum (what a candidate's
    /// one-step screening extends).
    #[serde(skip)]
    pub linearisation: Option<Arc<Linearisation>>,
}

/// The fit linearised at its optimum.
#[derive(Debug)]
pub struct Linearisation {
    pub residual: Vec<f64>,
    pub jacobian: DMatrix<f64>,
    /// Columns held at a bound (not free to move).
    pub held: Vec<bool>,
}

/// Levenberg–Marquardt tries per step (raising λ after each failure) on a
/// fresh finite-difference Jacobian and on a Broyden-updated one.
const FRESH_TRIES: usize = 8;
const UPDATED_TRIES: usize = 2;

fn to_x(p: &ParamInfo, theta: f64) -> f64 {
    match p.transform {
        Transform::Linear => theta / p.scale,
        Transform::Log => theta.max(p.lower.max(1e-300)).ln(),
    }
}

fn to_theta(p: &ParamInfo, x: f64) -> f64 {
    let theta = match p.transform {
        Transform::Linear => x * p.scale,
        Transform::Log => x.exp(),
    };
    theta.clamp(p.lower, p.upper)
}

/// dθ/dx at x.
fn dtheta_dx(p: &ParamInfo, x: f64) -> f64 {
    match p.transform {
        Transform::Linear => p.scale,
        Transform::Log => x.exp(),
    }
}

/// Finite-difference step in x: large enough to step over the encoder and
/// the piecewise laws' kinks, small enough to stay local.
fn step_for(p: &ParamInfo, x: f64) -> f64 {
    match p.transform {
        Transform::Linear => 1e-3 * (x.abs().max(0.1)),
        Transform::Log => 1e-3,
    }
}

/// JᵀJ: each entry of the upper triangle the column dot product `tr_mul`
/// takes, mirrored (the matrix is symmetric; half the products).
pub fn gram(jac: &DMatrix<f64>) -> DMatrix<f64> {
    let n = jac.ncols();
    let mut g = DMatrix::zeros(n, n);
    for a in 0..n {
        for b in a..n {
            let v = jac.column(a).dot(&jac.column(b));
            (g[(a, b)], g[(b, a)]) = (v, v);
        }
    }
    g
}

/// The residual function of one problem: unknowns `x` (the model's parameters
/// in optimiser space, then the offset if any) to weighted residuals.
struct Evaluator<'a, 'b> {
    problem: &'b Problem<'a>,
    base: &'b dyn ModelUnderTest,
    info: Vec<ParamInfo>,
    channels: Channels,
    /// Force rows of the residual (the current rows follow).
    force_rows: usize,
    /// Unknowns: the parameters and the offset.
    nx: usize,
}

/// Where Levenberg–Marquardt stands.
struct State {
    x: Vec<f64>,
    r: Vec<f64>,
    prediction: Prediction,
    cost: f64,
    jac: DMatrix<f64>,
    lambda: f64,
    simulations: usize,
}

/// What one Levenberg–Marquardt step did.
struct Step {
    improved: bool,
    converged: bool,
}

impl<'a, 'b> Evaluator<'a, 'b> {
    fn new(base: &'b dyn ModelUnderTest, problem: &'b Problem<'a>) -> Self {
        let channels = base.channels();
        Self {
            problem,
            base,
            info: problem.params.iter().map(|&p| base.param(p)).collect(),
            channels,
            force_rows: problem
                .data
                .channel(channels.force)
                .map(|f| f.len())
                .unwrap_or(0),
            nx: problem.params.len(),
        }
    }

    fn np(&self) -> usize {
        self.problem.params.len()
    }

    /// The model with the parameters at `x`.
    fn model_at(&self, x: &[f64]) -> Box<dyn ModelUnderTest> {
        let mut model = self.base.clone_box();
        for ((&p, info), &xi) in self.problem.params.iter().zip(&self.info).zip(x) {
            model.set(p, to_theta(info, xi));
        }
        model
    }

    /// Simulates at unknowns `x`.
    fn eval(&self, x: &[f64]) -> Result<(Vec<f64>, Prediction)> {
        let prediction = self
            .model_at(x)
            .simulate(self.problem.data, self.problem.drive)?;
        Ok((self.residual(&prediction)?, prediction))
    }

    /// The weighted residual of a prediction; a non-finite one has diverged.
    fn residual(&self, prediction: &Prediction) -> Result<Vec<f64>> {
        let r = weighted_residual(
            self.problem.data,
            prediction,
            0.0,
            &self.problem.weights,
            &self.channels,
        );
        if r.iter().any(|v| !v.is_finite()) {
            return Err(MeasurementError::Diverged);
        }
        Ok(r)
    }

    /// The start: the model's values, clamped into the bounds.
    fn start(&self) -> Result<State> {
        let prediction = self
            .model_at(&self.start_x())
            .simulate(self.problem.data, self.problem.drive)?;
        let mut state = self.state_at(prediction)?;
        state.simulations = 1;
        Ok(state)
    }

    /// The start's unknowns: the model's values, clamped into the bounds.
    fn start_x(&self) -> Vec<f64> {
        self.problem
            .params
            .iter()
            .zip(&self.info)
            .map(|(&p, info)| to_x(info, self.base.get(p).clamp(info.lower, info.upper)))
            .collect()
    }

    /// Whether the model's values are inside the bounds (the start is them).
    fn starts_inside(&self) -> bool {
        self.problem
            .params
            .iter()
            .zip(&self.info)
            .all(|(&p, info)| {
                let value = self.base.get(p);
                value == value.clamp(info.lower, info.upper)
            })
    }

    /// The start's state from a prediction already made at the model's values.
    fn state_at(&self, prediction: Prediction) -> Result<State> {
        let r = self.residual(&prediction)?;
        Ok(State {
            cost: cost(&r),
            jac: DMatrix::zeros(r.len(), self.nx),
            x: self.start_x(),
            r,
            prediction,
            lambda: 1e-3,
            simulations: 0,
        })
    }

    /// Forward-difference Jacobian at `x` (residual `r` there): the `known`
    /// columns as given (if they have `r`'s length), one simulation for each
    /// other parameter, in parallel. Returns it with the number of simulations.
    fn jacobian(
        &self,
        x: &[f64],
        r: &[f64],
        known: &[(ParamId, DVector<f64>)],
        progress: Option<&(dyn Fn() + Sync)>,
    ) -> Result<(DMatrix<f64>, usize)> {
        let given: Vec<Option<&DVector<f64>>> = (self.problem.params.iter())
            .map(|p| known.iter().find(|(q, c)| q == p && c.len() == r.len()))
            .map(|found| found.map(|(_, c)| c))
            .collect();
        let unknowns: Vec<usize> = (0..self.np()).filter(|&j| given[j].is_none()).collect();
        let columns = parallel::map(&unknowns, "fitting", |&j| {
            let step = step_for(&self.info[j], x[j]);
            let mut xj = x.to_vec();
            xj[j] += step;
            let rj = self.eval(&xj)?.0;
            if let Some(f) = progress {
                f();
            }
            Ok(DVector::from_iterator(
                r.len(),
                rj.iter().zip(r).map(|(a, b)| (a - b) / step),
            ))
        });
        let mut jac = DMatrix::<f64>::zeros(r.len(), self.nx);
        for (&j, col) in unknowns.iter().zip(columns) {
            jac.set_column(j, &col?);
        }
        for (j, col) in given.into_iter().enumerate() {
            if let Some(col) = col {
                jac.set_column(j, col);
            }
        }
        Ok((jac, unknowns.len()))
    }

    /// `s.jac` becomes the finite-difference Jacobian at `s.x` (the `known`
    /// columns as given), its simulations counted.
    fn refresh(
        &self,
        s: &mut State,
        known: &[(ParamId, DVector<f64>)],
        progress: Option<&(dyn Fn() + Sync)>,
    ) -> Result<()> {
        let (jac, simulations) = self.jacobian(&s.x, &s.r, known, progress)?;
        (s.jac, s.simulations) = (jac, s.simulations + simulations);
        Ok(())
    }

    /// JᵀJ and Jᵀr with the active set applied: a parameter at a bound that the
    /// descent direction pushes further out is held there (a projected step would
    /// distort the others and stall LM).
    fn normal_equations(&self, s: &State) -> (DMatrix<f64>, DVector<f64>) {
        let mut jtj = gram(&s.jac);
        let mut jtr = s.jac.tr_mul(&DVector::from_column_slice(&s.r));
        for (k, held) in self.held(s, &jtr).into_iter().enumerate() {
            if held {
                jtj.row_mut(k).fill(0.0);
                jtj.column_mut(k).fill(0.0);
                jtj[(k, k)] = 1.0;
                jtr[k] = 0.0;
            }
        }
        (jtj, jtr)
    }

    /// The parameters at a bound that the descent direction (gradient `jtr`) pushes further out.
    fn held(&self, s: &State, jtr: &DVector<f64>) -> Vec<bool> {
        self.info
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let theta = to_theta(p, s.x[k]);
                let tol = 1e-9 * p.scale.abs().max(1e-300);
                (theta <= p.lower + tol && jtr[k] > 0.0) || (theta >= p.upper - tol && jtr[k] < 0.0)
            })
            .collect()
    }

    /// The point a step damped by λ reaches, inside the bounds (None where
    /// the damped normal equations are not positive definite).
    fn trial(
        &self,
        x: &[f64],
        jtj: &DMatrix<f64>,
        jtr: &DVector<f64>,
        lambda: f64,
    ) -> Option<Vec<f64>> {
        let mut a = jtj.clone();
        for k in 0..self.nx {
            a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
        }
        let delta = a.cholesky()?.solve(&(-jtr));
        let mut trial = x.to_vec();
        for k in 0..self.nx {
            trial[k] += delta[k];
            if let Some(p) = self.info.get(k) {
                // Stay inside the bounds in x space too.
                trial[k] = to_x(p, to_theta(p, trial[k]));
            }
        }
        Some(trial)
    }

    /// One step: raise λ until a step lowers the cost (at most `tries`);
    /// an accepted step updates the Jacobian by Broyden's rank-1 formula.
    fn step(&self, s: &mut State, tries: usize) -> Step {
        let (jtj, jtr) = self.normal_equations(s);
        for _ in 0..tries {
            let Some(trial) = self.trial(&s.x, &jtj, &jtr, s.lambda) else {
                s.lambda *= 10.0;
                continue;
            };
            s.simulations += 1;
            let Ok((rt, pt)) = self.eval(&trial) else {
                s.lambda *= 10.0;
                continue;
            };
            let ct = cost(&rt);
            if ct < s.cost {
                return self.accept(s, trial, rt, pt, ct);
            }
            s.lambda *= 4.0;
        }
        Step {
            improved: false,
            converged: false,
        }
    }

    /// Moves to an improving trial point: Broyden's update of the Jacobian,
    /// less damping, and whether the step was too small to go on.
    fn accept(
        &self,
        s: &mut State,
        trial: Vec<f64>,
        rt: Vec<f64>,
        pt: Prediction,
        ct: f64,
    ) -> Step {
        let gain = (s.cost - ct) / s.cost.max(1e-300);
        let step = DVector::from_iterator(self.nx, trial.iter().zip(&s.x).map(|(a, b)| a - b));
        let dd = step.norm_squared();
        if dd > 0.0 {
            // J += (Δr − J·δ)·δᵀ / (δᵀδ).
            let dr = DVector::from_iterator(rt.len(), rt.iter().zip(&s.r).map(|(a, b)| a - b));
            let u = (dr - &s.jac * &step) / dd;
            s.jac.ger(1.0, &u, &step, 1.0);
        }
        (s.x, s.r, s.prediction, s.cost) = (trial, rt, pt, ct);
        s.lambda = (s.lambda / 3.0).max(1e-9);
        let largest_step = step.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        Step {
            improved: true,
            converged: gain < 1e-5 || largest_step < 1e-4,
        }
    }

    /// Levenberg–Marquardt iterations: a finite-difference Jacobian every few
    /// iterations (each costs one simulation per parameter), Broyden updates
    /// between. Returns the iterations and whether the last Jacobian is a fresh one.
    /// `fresh`: `s.jac` is already the finite-difference Jacobian at `s.x`.
    fn iterate(
        &self,
        s: &mut State,
        fresh: bool,
        progress: Option<&(dyn Fn() + Sync)>,
    ) -> Result<(usize, bool)> {
        let trace = std::env::var_os("MRPEDAL_FIT_TRACE").is_some();
        let (mut iterations, mut fresh, mut need_fd, mut since_fd) = (0, fresh, !fresh, 0);
        while iterations < self.problem.max_iterations && self.nx > 0 {
            iterations += 1;
            if need_fd {
                self.refresh(s, &[], progress)?;
                // `need_fd` is set again after the step.
                (fresh, since_fd) = (true, 0);
            }
            // On an updated Jacobian two failed tries say the direction is
            // wrong, not the length: a fresh Jacobian is cheaper than more λ.
            let step = self.step(s, if fresh { FRESH_TRIES } else { UPDATED_TRIES });
            // The fresh Jacobian was taken at the point the step started from.
            let was_fresh = fresh;
            if trace {
                eprintln!(
                    "iter {iterations}: cost {:.6e} lambda {:.1e} improved {} converged {} fresh {was_fresh}",
                    s.cost, s.lambda, step.improved, step.converged
                );
            }
            if step.improved {
                fresh = false;
            }
            since_fd += 1;
            if !step.improved || step.converged {
                if was_fresh {
                    break;
                }
                // Stalled on an updated Jacobian: confirm with a fresh one before stopping.
                need_fd = true;
                continue;
            }
            need_fd = since_fd >= 4;
        }
        Ok((iterations, fresh))
    }
}

/// The rows of a residual of `rows` that score a sample (a set-apart sample's rows are 0).
fn scored_rows(data: &Measurement, rows: usize) -> usize {
    let per_sample = rows / data.len().max(1);
    rows - per_sample * (data.len() - data.used_count())
}

/// Standard errors and identifiability from the Jacobian at the optimum.
struct Uncertainty {
    /// Per unknown, in optimiser space (∞ where the record does not constrain it).
    std_x: Vec<f64>,
    max_correlation: f64,
    correlation_time: f64,
    warnings: Vec<Warning>,
}

/// s²·(JᵀJ)⁻¹, inflated by the residual's correlation time, from the
/// normalised normal equations (their SVD also gives the correlations).
fn uncertainty(
    jac: &DMatrix<f64>,
    r: &[f64],
    cost: f64,
    force_rows: usize,
    n: usize,
    names: &[&str],
) -> Uncertainty {
    let nx = jac.ncols();
    let nf = force_rows.min(r.len());
    let tau = correlation_time(&r[..nf]).max(if r.len() > nf {
        correlation_time(&r[nf..])
    } else {
        1.0
    });
    let mut out = Uncertainty {
        std_x: vec![f64::INFINITY; nx],
        max_correlation: 0.0,
        correlation_time: tau,
        warnings: Vec::new(),
    };
    if nx == 0 {
        return out;
    }
    let s2 = 2.0 * cost / (n as f64 - nx as f64).max(1.0);
    let jtj = gram(jac);
    let norms: Vec<f64> = (0..nx).map(|k| jtj[(k, k)].sqrt()).collect();
    for k in 0..nx {
        if norms[k] * (s2.max(1e-300)).sqrt().recip() < 1e-6 || norms[k] == 0.0 {
            out.warnings.push(
                Warning::new(
                    WarningKind::Unconstrained,
                    format!(
                        "{}: the record does not constrain it (the prediction does not change with it)",
                        names[k]
                    ),
                )
                .parameter(names[k]),
            );
        }
    }
    let scaled = DMatrix::from_fn(nx, nx, |a, b| {
        let d = norms[a] * norms[b];
        if d > 0.0 {
            jtj[(a, b)] / d
        } else if a == b {
            1.0
        } else {
            0.0
        }
    });
    let svd = scaled.svd(true, true);
    let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
    if let Ok(inv) = svd.pseudo_inverse(smax * 1e-12) {
        for k in 0..nx {
            if norms[k] > 0.0 {
                out.std_x[k] = (s2 * tau * inv[(k, k)]).sqrt() / norms[k];
            }
        }
        correlations(&inv, names, &mut out);
    }
    if smin <= smax * 1e-10 {
        out.warnings.push(Warning::new(
            WarningKind::IllConditioned,
            format!(
                "the fit is ill-conditioned (condition number {:.1e}): some parameters are not identifiable",
                smax / smin.max(1e-300)
            ),
        ));
    }
    out
}

/// The largest correlation, and a warning for each pair the record cannot tell apart.
fn correlations(inv: &DMatrix<f64>, names: &[&str], out: &mut Uncertainty) {
    let nx = inv.nrows();
    for a in 0..nx {
        for b in a + 1..nx {
            let d = (inv[(a, a)] * inv[(b, b)]).sqrt();
            if d > 0.0 {
                let rho = inv[(a, b)] / d;
                out.max_correlation = out.max_correlation.max(rho.abs());
                if rho.abs() > 0.95 {
                    out.warnings.push(
                        Warning::new(
                            WarningKind::Correlated,
                            format!(
                                "{} and {} cannot be told apart from this record (correlation {:.3})",
                                names[a], names[b], rho
                            ),
                        )
                        .parameter(names[a]),
                    );
                }
            }
        }
    }
}

/// What a fit can start from instead of simulating: the prediction at the
/// model's values and finite-difference columns of some of the parameters
/// there, taken with this module's steps (a screening's linearisation).
pub struct Known {
    pub prediction: Prediction,
    pub columns: Vec<(ParamId, DVector<f64>)>,
}

/// Fits `problem.params` (starting from `model`'s values) and returns the
/// fitted model with the outcome.
pub fn fit(
    model: &dyn ModelUnderTest,
    problem: &Problem,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<(Box<dyn ModelUnderTest>, FitOutcome)> {
    fit_from(model, problem, None, progress)
}

/// [`fit`] reusing what is `known` at the start.
pub fn fit_from(
    model: &dyn ModelUnderTest,
    problem: &Problem,
    known: Option<Known>,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<(Box<dyn ModelUnderTest>, FitOutcome)> {
    let ev = Evaluator::new(model, problem);
    // Known at the model's values, which a start clamped into the bounds is not.
    let (mut state, known_columns) = match known.filter(|_| ev.starts_inside()) {
        Some(Known {
            prediction,
            columns,
        }) => (ev.state_at(prediction)?, Some(columns)),
        None => (ev.start()?, None),
    };
    let cost_before = state.cost;
    if let Some(columns) = &known_columns {
        ev.refresh(&mut state, columns, progress)?;
    }
    let (iterations, fresh) = ev.iterate(&mut state, known_columns.is_some(), progress)?;
    if !fresh && ev.nx > 0 {
        // Uncertainties need the Jacobian at the optimum, not one a step (or a Broyden update) away.
        ev.refresh(&mut state, &[], progress)?;
    }
    let names: Vec<&'static str> = ev.info.iter().map(|p| p.name).collect();
    let rows = scored_rows(problem.data, state.r.len());
    let mut u = uncertainty(
        &state.jac,
        &state.r,
        state.cost,
        ev.force_rows,
        rows,
        &names,
    );
    let fitted = ev.model_at(&state.x);
    let mut params = Vec::new();
    for (k, (&id, p)) in problem.params.iter().zip(&ev.info).enumerate() {
        let value = to_theta(p, state.x[k]);
        u.warnings.extend(warnings::of_fitted(p, value));
        params.push(FittedParam {
            name: p.name,
            unit: p.unit,
            effect: p.effect.map(|e| model.effect_name(e)),
            param: Some(id),
            start: model.get(id),
            value,
            std_error: u.std_x[k] * dtheta_dx(p, state.x[k]).abs(),
        });
    }
    let measured = problem.data.channel(ev.channels.force).unwrap_or(&[]);
    let force_residual = state
        .prediction
        .force
        .iter()
        .zip(measured)
        .map(|(m, y)| m - y)
        .collect();
    let jtr = state.jac.tr_mul(&DVector::from_column_slice(&state.r));
    let lin = Linearisation {
        held: ev.held(&state, &jtr),
        jacobian: std::mem::replace(&mut state.jac, DMatrix::zeros(0, 0)),
        residual: state.r,
    };
    let cv_cost = blocked_cv_cost(&lin, ev.force_rows);
    let block_costs = block_costs(&lin.residual, ev.force_rows);
    Ok((
        fitted,
        FitOutcome {
            params,
            cost_before,
            cost_after: state.cost,
            iterations,
            simulations: state.simulations,
            correlation_time: u.correlation_time,
            max_correlation: u.max_correlation,
            warnings: u.warnings,
            cv_cost,
            block_costs,
            residual_count: scored_rows(problem.data, lin.residual.len()),
            prediction: state.prediction,
            force_residual,
            linearisation: Some(Arc::new(lin)),
        },
    ))
}

/// The model's weighted residual on the problem's record and its
/// finite-difference Jacobian in `problem.params` (one simulation each, in
/// parallel), at the model's values: what a one-step screening extends.
pub fn linearise(
    model: &dyn ModelUnderTest,
    problem: &Problem,
    known: Option<Prediction>,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<(Prediction, Linearisation)> {
    let ev = Evaluator::new(model, problem);
    let state = match known {
        // The prediction at the model's values is known: no simulation for the point itself.
        Some(prediction) => ev.state_at(prediction)?,
        None => ev.start()?,
    };
    let jacobian = if ev.nx > 0 {
        ev.jacobian(&state.x, &state.r, &[], progress)?.0
    } else {
        DMatrix::zeros(state.r.len(), 0)
    };
    let held = vec![false; ev.nx];
    Ok((
        state.prediction,
        Linearisation {
            residual: state.r,
            jacobian,
            held,
        },
    ))
}

/// `model` with `params` moved by `delta` in the optimiser's space (a
/// Gauss–Newton step), kept inside their bounds.
pub fn moved(
    model: &dyn ModelUnderTest,
    params: &[ParamId],
    delta: &[f64],
) -> Box<dyn ModelUnderTest> {
    let mut out = model.clone_box();
    for (&p, d) in params.iter().zip(delta) {
        let info = model.param(p);
        let x = to_x(&info, model.get(p).clamp(info.lower, info.upper));
        out.set(p, to_theta(&info, x + d));
    }
    out
}
