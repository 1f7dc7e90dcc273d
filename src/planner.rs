//! The Jacobian motion planning algorithm (3.4), discretised in θ with step γ:
//!
//! λ_{k+1} = λ_k − γ · J#(λ_k) · (K(λ_k) − y_d),
//!
//! from λ0 until ‖e‖ < tol (converged), the iteration cap (not converged), or an undefined or
//! non-finite step (failed). Every iteration is handed to an observer (the recording), and the
//! run keeps its summary and the last path that was evaluated in full.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector, SVector};
use serde::Serialize;

use crate::basis::FourierBasis;
use crate::integration::{Extras, Integrator};
use crate::inverse::{self, RightInverse, SpdFactor, Weight};
use crate::poles::{self, Crossing, PathSample};
use crate::system::ControlSystem;

/// Which metric the pseudoinverse uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PinvVariant {
    /// W = G0 = ∫PᵀP: the Moore–Penrose inverse in L² restricted to the basis.
    L2,
    /// W = I in λ.
    Euclidean,
}

/// Which form of the dynamically consistent inverse is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DcVariant {
    /// (3.9)/(3.10) in function space, projected onto the basis in L².
    Projected,
    /// W = ∫PᵀFP, the metric (3.5) restricted to the basis.
    Restricted,
}

/// The right inverse the planner uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// The Jacobian pseudoinverse.
    Pinv(PinvVariant),
    /// The dynamically consistent Jacobian inverse.
    Dc(DcVariant),
}

impl Algorithm {
    /// "pinv" or "dc": also the entity path prefix in recordings.
    pub fn key(self) -> &'static str {
        match self {
            Algorithm::Pinv(_) => "pinv",
            Algorithm::Dc(_) => "dc",
        }
    }

    /// "l2", "euclidean", "projected" or "restricted".
    pub fn variant(self) -> &'static str {
        match self {
            Algorithm::Pinv(PinvVariant::L2) => "l2",
            Algorithm::Pinv(PinvVariant::Euclidean) => "euclidean",
            Algorithm::Dc(DcVariant::Projected) => "projected",
            Algorithm::Dc(DcVariant::Restricted) => "restricted",
        }
    }

    /// A human name for tables.
    pub fn label(self) -> &'static str {
        match self {
            Algorithm::Pinv(_) => "Jacobian pseudoinverse",
            Algorithm::Dc(_) => "dynamically consistent inverse",
        }
    }

    fn extras(self) -> Extras {
        match self {
            Algorithm::Pinv(_) => Extras::default(),
            Algorithm::Dc(DcVariant::Projected) => Extras { dc_projected: true, dc_restricted: false },
            Algorithm::Dc(DcVariant::Restricted) => Extras { dc_projected: false, dc_restricted: true },
        }
    }
}

/// A motion planning problem: reach y_d = `target` at T = `horizon` from `q0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem<const N: usize, const R: usize> {
    /// Initial state q0.
    pub q0: SVector<f64, N>,
    /// Desired output y_d.
    pub target: SVector<f64, R>,
    /// Horizon T.
    pub horizon: f64,
    /// Highest harmonic h of the control basis.
    pub harmonics: usize,
    /// RK4 steps on [0, T].
    pub steps: usize,
}

/// The algorithm's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Step γ of (3.4).
    pub gamma: f64,
    /// Stop when ‖e‖ < tol.
    pub tol: f64,
    /// Most updates applied.
    pub max_iter: usize,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// ‖e‖ < tol.
    Converged,
    /// The iteration cap was reached first (or the run was interrupted).
    NotConverged,
    /// A step was undefined or non-finite; `reason` says which.
    Failed,
}

/// What the observer sees of one θ-iteration k: the state λ_k and everything evaluated there.
pub struct IterationRecord<'a, const N: usize, const M: usize, const R: usize> {
    /// k: the number of updates applied before this state.
    pub index: usize,
    /// λ_k.
    pub lambda: &'a DVector<f64>,
    /// e_k = K(λ_k) − y_d.
    pub error: SVector<f64, R>,
    /// ‖e_k‖.
    pub error_norm: f64,
    /// Step length of the time grid.
    pub dt: f64,
    /// q(t_j) along the path of λ_k.
    pub trajectory: &'a [SVector<f64, N>],
    /// u(t_j).
    pub controls: &'a [SVector<f64, M>],
    /// Pole crossings of the path.
    pub crossings: &'a [Crossing],
    /// Smallest |sin q_a| along the path (None for systems without a watched angle).
    pub min_abs_sin: Option<f64>,
    /// Smallest singular value of J(λ_k).
    pub sigma_min: f64,
    /// Condition number of the matrix inverted for the step (None when no step is taken).
    pub condition: Option<f64>,
    /// ‖λ_{k+1} − λ_k‖ = γ‖J# e_k‖ (None when no step is taken).
    pub step_norm: Option<f64>,
}

/// The outcome of one run of the planner.
#[derive(Debug, Clone)]
pub struct Run<const N: usize, const M: usize, const R: usize> {
    /// The inverse used.
    pub algorithm: Algorithm,
    /// How it ended.
    pub status: Status,
    /// Why it failed or stopped early, if it did.
    pub reason: Option<String>,
    /// Updates applied.
    pub iterations: usize,
    /// The last evaluated λ.
    pub lambda: DVector<f64>,
    /// Its error e = K(λ) − y_d.
    pub error: SVector<f64, R>,
    /// ‖e‖.
    pub error_norm: f64,
    /// Grid step.
    pub dt: f64,
    /// Its path q(t_j).
    pub trajectory: Vec<SVector<f64, N>>,
    /// Its controls u(t_j).
    pub controls: Vec<SVector<f64, M>>,
    /// Its pole crossings.
    pub crossings: Vec<Crossing>,
    /// Smallest |sin q_a| along it.
    pub min_abs_sin: Option<f64>,
    /// Length of the ground path ∫√(x'² + y'²) dt (polygon through the samples).
    pub path_length: f64,
    /// ∫₀ᵀ |u|² dt = λᵀ G0 λ.
    pub control_energy: f64,
    /// Time spent planning, without the observer's time.
    pub wall_time: Duration,
}

/// Samples of the watched angle and ground position along a path, for crossing detection.
pub fn path_samples<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    dt: f64,
    trajectory: &[SVector<f64, N>],
    controls: &[SVector<f64, M>],
) -> Option<Vec<PathSample>>
where
    S: ControlSystem<N, M, R> + ?Sized,
{
    let sa = sys.singular_angle()?;
    Some(
        trajectory
            .iter()
            .zip(controls)
            .enumerate()
            .map(|(j, (q, u))| {
                let dq = sys.g(q) * u;
                PathSample {
                    t: j as f64 * dt,
                    value: [q[sa.angle], q[sa.x], q[sa.y]],
                    rate: [dq[sa.angle], dq[sa.x], dq[sa.y]],
                }
            })
            .collect(),
    )
}

/// Ground path length: the polygon through (q_x, q_y) samples (0 without a watched angle).
fn path_length<S, const N: usize, const M: usize, const R: usize>(sys: &S, trajectory: &[SVector<f64, N>]) -> f64
where
    S: ControlSystem<N, M, R> + ?Sized,
{
    let Some(sa) = sys.singular_angle() else { return 0.0 };
    trajectory.windows(2).fold(0.0, |acc, w| acc + (w[1][sa.x] - w[0][sa.x]).hypot(w[1][sa.y] - w[0][sa.y]))
}

/// ‖v‖₂ computed as max|v_i|·‖v / max|v_i|‖₂, so that large finite vectors (1e300) do not
/// overflow to ∞ as the plain sum of squares would.
pub fn scaled_norm(v: &[f64]) -> f64 {
    let m = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
}

/// The last fully evaluated state, kept so a failure later loses nothing.
struct Snapshot<const N: usize, const M: usize, const R: usize> {
    lambda: DVector<f64>,
    error: SVector<f64, R>,
    trajectory: Vec<SVector<f64, N>>,
    controls: Vec<SVector<f64, M>>,
    crossings: Vec<Crossing>,
    min_abs_sin: Option<f64>,
}

/// Runs the planner (3.4) with `algorithm` from `lambda0`, calling `observer` once per
/// θ-iteration; the observer may stop the run by returning `ControlFlow::Break`.
pub fn solve<S, F, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    problem: &Problem<N, R>,
    settings: &Settings,
    algorithm: Algorithm,
    lambda0: &DVector<f64>,
    mut observer: F,
) -> Run<N, M, R>
where
    S: ControlSystem<N, M, R> + ?Sized,
    F: FnMut(&IterationRecord<'_, N, M, R>) -> ControlFlow<()>,
{
    let start = Instant::now();
    let mut observer_time = Duration::ZERO;
    let basis = FourierBasis::new(M, problem.harmonics, problem.horizon);
    let gram_matrix = basis.gram(problem.steps);
    let mut integrator = Integrator::<N, M, R>::new(basis, problem.steps);
    let dt = integrator.dt();
    let extras = algorithm.extras();
    let mut lambda = lambda0.clone();
    let mut last: Option<Snapshot<N, M, R>> = None;
    let mut iterations = 0;

    let (status, reason) = 'run: {
        let gram = match SpdFactor::new(&gram_matrix, "the Gram matrix G0") {
            Ok(g) => g,
            Err(e) => break 'run (Status::Failed, Some(format!("at iteration 0: {e}"))),
        };
        loop {
            let k = iterations;
            if let Err(e) = integrator.evaluate(sys, &problem.q0, &lambda, extras) {
                let what = match e {
                    crate::integration::IntegrationError::NonFinite { .. } => "diverged",
                    _ => "DC inverse undefined",
                };
                break 'run (Status::Failed, Some(format!("{what} at iteration {k}: {e}")));
            }
            let error = integrator.output - problem.target;
            let error_norm = scaled_norm(error.as_slice());
            let samples = path_samples(sys, dt, &integrator.trajectory, &integrator.controls);
            let crossings = samples.as_deref().map(poles::find_crossings).unwrap_or_default();
            let min_abs_sin = samples.as_deref().map(poles::min_abs_sin);
            let snap = Snapshot {
                lambda: lambda.clone(),
                error,
                trajectory: integrator.trajectory.clone(),
                controls: integrator.controls.clone(),
                crossings,
                min_abs_sin,
            };
            let sigma_min = inverse::smallest_singular_value(&integrator.jacobian);

            let done = if error_norm < settings.tol {
                Some((Status::Converged, None))
            } else if k >= settings.max_iter {
                Some((Status::NotConverged, Some(format!("iteration cap {} reached", settings.max_iter))))
            } else {
                None
            };
            let step = if done.is_none() {
                match right_inverse(algorithm, &integrator, &gram) {
                    Ok(inv) => {
                        let delta = &inv.matrix * DVector::from_column_slice(error.as_slice()) * settings.gamma;
                        if delta.iter().all(|v| v.is_finite()) {
                            Ok((delta, inv.condition))
                        } else {
                            Err(format!("diverged at iteration {k}: the step Δλ is not finite"))
                        }
                    }
                    Err(e) => Err(match algorithm {
                        Algorithm::Dc(DcVariant::Projected) => {
                            format!("singular mobility matrix at iteration {k}: {e}")
                        }
                        _ => format!("singular Jacobian at iteration {k}: {e}"),
                    }),
                }
            } else {
                Err(String::new())
            };

            let record = IterationRecord {
                index: k,
                lambda: &snap.lambda,
                error,
                error_norm,
                dt,
                trajectory: &snap.trajectory,
                controls: &snap.controls,
                crossings: &snap.crossings,
                min_abs_sin,
                sigma_min,
                condition: step.as_ref().ok().map(|s| s.1),
                step_norm: step.as_ref().ok().map(|s| scaled_norm(s.0.as_slice())),
            };
            let t_obs = Instant::now();
            let flow = observer(&record);
            observer_time += t_obs.elapsed();
            last = Some(snap);
            if let Some(done) = done {
                break 'run done;
            }
            let delta = match step {
                Ok((delta, _)) => delta,
                Err(reason) => break 'run (Status::Failed, Some(reason)),
            };
            if flow.is_break() {
                break 'run (Status::NotConverged, Some(format!("interrupted at iteration {k}")));
            }
            lambda -= delta;
            iterations += 1;
        }
    };

    let snap = last.unwrap_or_else(|| Snapshot {
        lambda: lambda0.clone(),
        error: SVector::from_element(f64::NAN),
        trajectory: Vec::new(),
        controls: Vec::new(),
        crossings: Vec::new(),
        min_abs_sin: None,
    });
    let path_length = path_length(sys, &snap.trajectory);
    let control_energy = (snap.lambda.transpose() * &gram_matrix * &snap.lambda)[(0, 0)];
    Run {
        algorithm,
        status,
        reason,
        iterations,
        error_norm: scaled_norm(snap.error.as_slice()),
        error: snap.error,
        lambda: snap.lambda,
        dt,
        trajectory: snap.trajectory,
        controls: snap.controls,
        crossings: snap.crossings,
        min_abs_sin: snap.min_abs_sin,
        path_length,
        control_energy,
        wall_time: start.elapsed().saturating_sub(observer_time),
    }
}

/// J#(λ) for `algorithm` from the integrator's last evaluation.
pub fn right_inverse<const N: usize, const M: usize, const R: usize>(
    algorithm: Algorithm,
    it: &Integrator<N, M, R>,
    gram: &SpdFactor,
) -> Result<RightInverse, inverse::SingularMatrix> {
    match algorithm {
        Algorithm::Pinv(PinvVariant::Euclidean) => inverse::weighted_right_inverse(&it.jacobian, Weight::Identity),
        Algorithm::Pinv(PinvVariant::L2) => inverse::weighted_right_inverse(&it.jacobian, Weight::Matrix(gram)),
        Algorithm::Dc(DcVariant::Restricted) => {
            let w = SpdFactor::new(&it.metric, "the DC metric ∫PᵀFP")?;
            inverse::weighted_right_inverse(&it.jacobian, Weight::Matrix(&w))
        }
        Algorithm::Dc(DcVariant::Projected) => {
            let d = DMatrix::from_column_slice(R, R, it.mobility.as_slice());
            inverse::projected_dc_inverse(gram, &it.jacobian_f, &d)
        }
    }
}
