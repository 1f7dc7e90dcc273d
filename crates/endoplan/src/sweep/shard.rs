//! Shards of a sweep (`--shard K/N`: the problems whose index i in the full, deterministic
//! problem list has i mod N = K − 1) and the fingerprint that tells whether two documents come
//! from the same sweep: a hash of everything that decides which problems are solved and how
//! (the parameters below and every problem's target and horizon, in order), and of nothing else
//! (not the thread count, not the output paths, not the shard).

use serde::{Deserialize, Serialize};

use endoplan_core::config::Config;
use endoplan_core::method::inverse::Damping;
use endoplan_core::method::planner::{Family, Variant};
use endoplan_core::model::ControlSystem;
use endoplan_core::sweep::SweepProblem;
use endoplan_core::systems::SystemKey;

pub use endoplan_core::config::ranges::{SHARDS_MAX, SHARD_FORM};
pub use endoplan_core::sweep::Shard;

/// One run of the sweep, as the document records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunParameters {
    /// Its name ("pinv", "dc+guard", …).
    pub name: String,
    /// "pinv" or "dc".
    pub algorithm: Family,
    /// Its variant.
    pub variant: Variant,
    /// Pole guard on.
    pub pole_guard: bool,
}

/// Everything of a sweep's problems that is shared: the settings every problem is solved with
/// (each problem adds its target and horizon).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    /// The endoplan version that solved them.
    pub endoplan: String,
    /// The system (`--system` key).
    pub system: SystemKey,
    /// The runs, in order.
    pub runs: Vec<RunParameters>,
    /// q0.
    pub q0: Vec<f64>,
    /// h.
    pub harmonics: usize,
    /// RK4 steps N.
    pub steps: usize,
    /// γ.
    pub gamma: f64,
    /// Tolerance.
    pub tol: f64,
    /// Iteration cap.
    pub max_iter: usize,
    /// Damping: "none", "adaptive(ε, μ_max)" or the fixed μ.
    pub damping: String,
    /// Gain of the pole guard's barrier.
    pub pole_kappa: f64,
    /// `--theta-step`, as the flag writes it ("fixed", "adaptive:0.01", "adaptive-heun:1e-6").
    pub theta_step: String,
    /// λ0.
    pub lambda0: Vec<f64>,
    /// `--check-resolution`: every run solved a second time at a tighter θ-step (absent, and
    /// out of the fingerprint, without it).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub check_resolution: bool,
}

impl Parameters {
    /// The shared parameters of `base`, the validated base configuration of a sweep of `system`.
    pub fn of<S, const N: usize, const M: usize, const R: usize>(system: SystemKey, base: &Config<S, N, M, R>) -> Self
    where
        S: ControlSystem<N, M, R>,
    {
        let damping = match base.settings.damping {
            Damping::None => "none".to_string(),
            Damping::Adaptive { epsilon, mu_max } => format!("adaptive({epsilon:?}, {mu_max:?})"),
            Damping::Fixed(mu) => format!("{mu:?}"),
        };
        Self {
            endoplan: env!("CARGO_PKG_VERSION").to_string(),
            system,
            runs: base
                .runs
                .iter()
                .map(|r| RunParameters {
                    name: r.name.clone(),
                    algorithm: r.algorithm.family(),
                    variant: r.algorithm.variant(),
                    pole_guard: r.pole_guard,
                })
                .collect(),
            q0: base.problem.q0.iter().copied().collect(),
            harmonics: base.problem.harmonics,
            steps: base.problem.steps,
            gamma: base.settings.gamma,
            tol: base.settings.tol,
            max_iter: base.settings.max_iter,
            damping,
            pole_kappa: base.settings.pole_kappa,
            theta_step: base.settings.theta_step.to_string(),
            lambda0: base.lambda0.iter().copied().collect(),
            check_resolution: base.check_resolution,
        }
    }
}

/// FNV-1a, 128 bits: small, fixed and portable, so the same sweep has the same fingerprint on
/// every machine.
#[derive(Debug, Clone)]
struct Fnv128(u128);

impl Fnv128 {
    const OFFSET: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;

    fn new() -> Self {
        Self(Self::OFFSET)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u128::from(b);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }
}

/// The fingerprint of a sweep: FNV-1a (128 bits, as 32 hex digits) of its parameters (as JSON)
/// and of every problem's target and horizon (their IEEE bits), in problem order.
pub fn fingerprint<S, const N: usize, const M: usize, const R: usize>(
    parameters: &Parameters,
    problems: &[SweepProblem<S, N, M, R>],
) -> String {
    let mut h = Fnv128::new();
    // Serialising plain numbers, strings and vectors cannot fail; an empty string would only
    // weaken the hash, never break the sweep.
    h.write(serde_json::to_string(parameters).unwrap_or_default().as_bytes());
    h.write(&(problems.len() as u64).to_le_bytes());
    for p in problems {
        for v in p.target.iter().chain(std::iter::once(&p.horizon)) {
            h.write(&v.to_bits().to_le_bytes());
        }
    }
    format!("{:032x}", h.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use endoplan_core::sweep::ProblemSet;

    fn grid(text: &str) -> Option<endoplan_core::sweep::Grid> {
        endoplan_core::sweep::spec::parse_grid(text, &["x", "y", "ψ"]).ok()
    }

    fn fingerprint_of(f: impl FnOnce(&mut crate::sweep::SweepRequest)) -> String {
        let problems = ProblemSet { grid: grid("0:1:2,0:1:2"), random: Some(3), seed: 5, ..Default::default() };
        let mut r = crate::sweep::SweepRequest { problems, ..Default::default() };
        r.problems.base.algorithm = "pinv".parse().unwrap();
        f(&mut r);
        r.validate_for(endoplan_core::systems::ball::RollingBall::default()).unwrap().meta.fingerprint
    }

    #[test]
    fn the_fingerprint_covers_the_problems_and_settings_only() {
        let dir = tempfile::tempdir().unwrap();
        let base = fingerprint_of(|_| {});
        assert_eq!(base.len(), 32);
        // Not: threads, outputs, progress bar, shard, spelling of the same runs.
        assert_eq!(fingerprint_of(|r| r.problems.threads = Some(3)), base);
        assert_eq!(fingerprint_of(|r| r.json = Some(dir.path().join("x.json"))), base);
        assert_eq!(fingerprint_of(|r| r.quiet = true), base);
        assert_eq!(fingerprint_of(|r| r.problems.shard = Some(Shard { k: 2, n: 5 })), base);
        assert_eq!(
            fingerprint_of(|r| r.problems.base.algorithm = "both".parse().unwrap()),
            fingerprint_of(|r| r.problems.base.algorithm = "pinv,dc".parse().unwrap())
        );
        // But every problem and setting.
        let changed = [
            fingerprint_of(|r| r.problems.grid = grid("0:1:2,0:1:3")),
            fingerprint_of(|r| r.problems.seed = 6),
            fingerprint_of(|r| r.problems.random = Some(4)),
            fingerprint_of(|r| r.problems.horizons = Some(vec![2.0, 3.0])),
            fingerprint_of(|r| r.problems.base.algorithm = "pinv,dc".parse().unwrap()),
            fingerprint_of(|r| r.problems.base.pole_guard = true),
            fingerprint_of(|r| r.problems.base.steps = 999),
            fingerprint_of(|r| r.problems.base.harmonics = 1),
            fingerprint_of(|r| r.problems.base.gamma = 0.021),
            fingerprint_of(|r| r.problems.base.tol = 1e-5),
            fingerprint_of(|r| r.problems.base.max_iter = 7),
            fingerprint_of(|r| r.problems.base.damping = "adaptive".parse().unwrap()),
            fingerprint_of(|r| r.problems.base.pole_kappa = 0.5),
            fingerprint_of(|r| r.problems.base.check_resolution = true),
            fingerprint_of(|r| r.problems.base.q0 = Some(vec![0.0, 0.0, 0.0, 0.7, 0.0])),
            fingerprint_of(|r| r.problems.base.target = Some(vec![1.0, 1.0, 0.5])),
            fingerprint_of(|r| r.problems.base.lambda0 = Some(vec![2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])),
        ];
        for (i, f) in changed.iter().enumerate() {
            assert_ne!(f, &base, "change {i}");
        }
    }

    #[test]
    fn a_shard_keeps_its_problems_with_their_global_indices() {
        let problems = ProblemSet { grid: grid("0:1:3,0:1:3"), ..Default::default() };
        let full = crate::sweep::SweepRequest { problems, ..Default::default() };
        let all = full.validate_for(endoplan_core::systems::ball::RollingBall::default()).unwrap();
        let mut part = full.clone();
        part.problems.shard = Some(Shard { k: 2, n: 4 });
        let part = part.validate_for(endoplan_core::systems::ball::RollingBall::default()).unwrap();
        let idx: Vec<usize> = part.problems.iter().map(|p| p.index).collect();
        assert_eq!(idx, vec![1, 5]);
        for p in &part.problems {
            assert_eq!(p.target, all.problems[p.index].target);
        }
        assert_eq!(part.meta.problem_count, 9);
        assert_eq!(part.meta.shard, Some(Shard { k: 2, n: 4 }));
        assert_eq!(part.meta.fingerprint, all.meta.fingerprint);
    }

    #[test]
    fn fnv128_matches_the_reference() {
        // FNV-1a 128 of "" is the offset basis; of "a", the published test vector.
        let h = Fnv128::new();
        assert_eq!(h.0, Fnv128::OFFSET);
        let mut h = Fnv128::new();
        h.write(b"a");
        assert_eq!(format!("{:032x}", h.0), "d228cb696f1a8caf78912b704e4a8964");
    }
}
