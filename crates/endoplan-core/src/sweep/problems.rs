//! The problem set of a sweep: the single run's request with its targets swept over a grid and/or
//! random targets, and over one or more horizons, validated into one configuration per problem;
//! with the shard to solve and the worker threads. Every sweep parameter is typed (a parsed
//! [`Grid`], [`TargetBox`], [`Shard`]) and read and written by id ([`ProblemSet::get`],
//! [`ProblemSet::set`]), as the single run's parameters are by [`Request`].

use crate::config::params::ParamType;
use crate::config::ranges::{HORIZONS_MAX, HORIZON_RANGE};
use crate::config::{check_count, check_range, Config, ConfigError, Defaults, ParamId, Request, Value};
use crate::model::ControlSystem;
use crate::sweep::error::SweepError;
use crate::sweep::shard::Shard;
use crate::sweep::spec::{self, Grid, TargetBox};
use crate::systems::registry;

/// The problems of a sweep, before validation: the single run's request (the system, the target's
/// coordinates that are not swept, q0, horizon, runs, …), what is swept, the shard and the
/// threads.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProblemSet {
    /// The problem flags shared with the single run.
    pub base: Request,
    /// `--grid A0:A1:NA,B0:B1:NB[,…]` over the output's coordinates.
    pub grid: Option<Grid>,
    /// `--random N`.
    pub random: Option<usize>,
    /// `--seed S`.
    pub seed: u64,
    /// `--box A0:A1,B0:B1[,…]` for the random targets.
    pub random_box: Option<TargetBox>,
    /// `--horizons T1,T2,…` (else the base horizon).
    pub horizons: Option<Vec<f64>>,
    /// `--threads N` (else rayon's default, which honours `RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
    /// `--shard K/N`: solve only the problems with index i mod N = K − 1 (the application
    /// keeps them, after the fingerprint of the whole list).
    pub shard: Option<Shard>,
}

/// One problem of a sweep of system `S`.
#[derive(Debug, Clone)]
pub struct SweepProblem<S, const N: usize, const M: usize, const R: usize> {
    /// Its index in the full problem list (0-based).
    pub index: usize,
    /// y_d.
    pub target: Vec<f64>,
    /// T.
    pub horizon: f64,
    /// The validated single-run configuration of this problem.
    pub config: Config<S, N, M, R>,
}

/// The validated problems of a sweep, in order, with the base configuration they share.
#[derive(Debug, Clone)]
pub struct Problems<S, const N: usize, const M: usize, const R: usize> {
    /// The base configuration (the single run's, before the targets and horizons are swept).
    pub base: Config<S, N, M, R>,
    /// Every problem, in order.
    pub problems: Vec<SweepProblem<S, N, M, R>>,
}

impl ProblemSet {
    /// Checks every value against `system` — the base problem's first, then the sweep's own —
    /// and builds every problem's configuration, in order: the targets of the grid (first axis
    /// slowest), then the random ones, each with every horizon.
    pub fn build<S, const N: usize, const M: usize, const R: usize>(
        &self,
        system: S,
    ) -> Result<Problems<S, N, M, R>, SweepError>
    where
        S: ControlSystem<N, M, R> + Clone,
    {
        let base = self.base.validate_for(system.clone())?;
        if let Some(t) = self.threads {
            ParamId::Threads.check_count(t)?;
        }
        let names = system.info().output;
        let base_target: Vec<f64> = base.problem.target.iter().copied().collect();
        let targets = self.targets(&base_target, names)?;
        let horizons = self.horizons(base.problem.horizon)?;
        let count = targets.len().saturating_mul(horizons.len());
        if count > spec::PROBLEMS_MAX {
            return Err(SweepError::TooMany {
                count,
                targets: targets.len(),
                horizons: horizons.len(),
                max: spec::PROBLEMS_MAX,
            });
        }
        let mut problems = Vec::with_capacity(count);
        for target in &targets {
            for &horizon in &horizons {
                let mut req = self.base.clone();
                req.target = Some(target.clone());
                req.horizon = Some(horizon);
                let index = problems.len();
                let config = req.validate_for(system.clone())?;
                problems.push(SweepProblem { index, target: target.clone(), horizon, config });
            }
        }
        Ok(Problems { base, problems })
    }

    /// The targets of `--grid` and `--random` (else the default grid) over the output
    /// coordinates `names`, with `base`'s values where they are not swept.
    fn targets(&self, base: &[f64], names: &[&str]) -> Result<Vec<Vec<f64>>, SweepError> {
        if let (Some(b), None) = (&self.random_box, self.random) {
            return Err(SweepError::BadSpec {
                flag: ParamId::Box,
                spec: b.to_string(),
                problem: "a box needs random targets".into(),
                expected: "--random N with it".into(),
            });
        }
        let mut targets = Vec::new();
        if let Some(g) = &self.grid {
            // Parsed for the system it was set with: read again for this one's coordinates.
            targets.extend(spec::parse_grid(&g.to_string(), names)?.targets(base));
        }
        if let Some(n) = self.random {
            check_count(ParamId::Random, n, 1, spec::RANDOM_MAX)?;
            let text = self.random_box.as_ref().map_or_else(|| Defaults::BOX.to_string(), TargetBox::to_string);
            targets.extend(spec::parse_box(&text, names)?.draw(n, self.seed, base));
        }
        if self.grid.is_none() && self.random.is_none() {
            targets.extend(spec::parse_grid(Defaults::GRID, names)?.targets(base));
        }
        Ok(targets)
    }

    /// The horizons of `--horizons` (else `base`).
    fn horizons(&self, base: f64) -> Result<Vec<f64>, SweepError> {
        let Some(h) = &self.horizons else { return Ok(vec![base]) };
        if h.is_empty() || h.len() > HORIZONS_MAX {
            return Err(SweepError::OutOfRange {
                flag: ParamId::Horizons,
                value: format!("({} values)", h.len()),
                range: format!("1 to {HORIZONS_MAX} comma-separated horizons"),
            });
        }
        for &t in h {
            check_range(ParamId::Horizons, t, HORIZON_RANGE.0, HORIZON_RANGE.1, false)?;
        }
        Ok(h.clone())
    }

    /// The value of parameter `id`: a sweep parameter's, or the base request's.
    pub fn get(&self, id: ParamId) -> Value {
        use ParamId as P;
        match id {
            P::Grid => self.grid.as_ref().map_or(Value::Unset, |g| Value::Text(g.to_string())),
            P::Random => self.random.to_value(),
            P::Seed => self.seed.to_value(),
            P::Box => self.random_box.as_ref().map_or(Value::Unset, |b| Value::Text(b.to_string())),
            P::Horizons => self.horizons.to_value(),
            P::Threads => self.threads.to_value(),
            P::Shard => self.shard.as_ref().map_or(Value::Unset, |s| Value::Text(s.to_string())),
            _ => self.base.get(id).unwrap_or(Value::Unset),
        }
    }

    /// Sets parameter `id` to `value`. A grid or box is read over the output coordinates of
    /// the base request's system: set the system first.
    pub fn set(&mut self, id: ParamId, value: Value) -> Result<(), SweepError> {
        use ParamId as P;
        let names = || registry::info(self.base.system).output;
        let text = |value: &Value| -> Result<Option<String>, SweepError> {
            Ok(Option::<String>::from_value(value).map_err(|m| m.error(id, value))?)
        };
        match id {
            P::Grid => self.grid = text(&value)?.map(|t| spec::parse_grid(&t, names())).transpose()?,
            P::Box => self.random_box = text(&value)?.map(|t| spec::parse_box(&t, names())).transpose()?,
            P::Shard => self.shard = put(id, &value)?,
            P::Random => self.random = put(id, &value)?,
            P::Seed => self.seed = put(id, &value)?,
            P::Horizons => self.horizons = put(id, &value)?,
            P::Threads => self.threads = put(id, &value)?,
            _ => self.base.set(id, value)?,
        }
        Ok(())
    }
}

/// `value` as the type of parameter `id`'s field.
fn put<T: ParamType>(id: ParamId, value: &Value) -> Result<T, ConfigError> {
    T::from_value(value).map_err(|m| m.error(id, value))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scope;
    use crate::systems::SystemKey;

    #[test]
    fn every_sweep_parameter_is_held_typed_and_reads_back() {
        let d = ProblemSet::default();
        assert_eq!(d.seed, Defaults::SEED);
        for id in ParamId::of_scope(Scope::Sweep) {
            assert_eq!(d.get(id), id.default_value(), "{id}");
        }
        let mut set = ProblemSet::default();
        let given = [
            (ParamId::Grid, Value::Text("0:1:3,-1:1:2".into())),
            (ParamId::Random, Value::Int(7)),
            (ParamId::Seed, Value::Int(11)),
            (ParamId::Box, Value::Text("0:1,0:2,-1:1".into())),
            (ParamId::Horizons, Value::Numbers(vec![1.0, 2.5])),
            (ParamId::Threads, Value::Int(2)),
            (ParamId::Shard, Value::Text("2/3".into())),
            (ParamId::Gamma, Value::Number(0.05)),
        ];
        for (id, v) in &given {
            set.set(*id, v.clone()).unwrap_or_else(|e| panic!("{id}: {e}"));
            assert_eq!(&set.get(*id), v, "{id}");
        }
        assert_eq!(set.grid.as_ref().map(Grid::len), Some(6));
        assert_eq!(set.shard, Some(Shard { k: 2, n: 3 }));
        assert_eq!(set.base.gamma, 0.05);
        let mut again = ProblemSet { base: set.base.clone(), ..ProblemSet::default() };
        for id in ParamId::of_scope(Scope::Sweep) {
            again.set(id, set.get(id)).unwrap();
        }
        assert_eq!(again, set);
    }

    #[test]
    fn a_grid_is_read_over_the_systems_output_and_bad_ones_name_the_flag() {
        let mut set = ProblemSet::default();
        let e = set.set(ParamId::Grid, Value::Text("a:1:2,0:1:2".into())).unwrap_err().to_string();
        assert!(e.starts_with("--grid 'a:1:2,0:1:2': 'a' in the x range is not a number"), "{e}");
        let e = set.set(ParamId::Shard, Value::Text("0/3".into())).unwrap_err().to_string();
        assert!(e.starts_with("--shard '0/3': K = 0"), "{e}");
        let e = set.set(ParamId::Random, Value::Text("3".into())).unwrap_err().to_string();
        assert_eq!(e, "--random: expected a whole number, got a text");
        // Three ranges fit the ball's (x, y, ψ), not the arm's (x, y): also when the system changes after.
        set.set(ParamId::Grid, Value::Text("0:1:2,0:1:2,0:1:2".into())).unwrap();
        set.set(ParamId::System, Value::Text("arm3".into())).unwrap();
        assert_eq!(set.base.system, SystemKey::Arm3);
        let e = set.build(crate::systems::arm3::Arm3::default()).unwrap_err().to_string();
        assert!(e.contains("got 3 comma-separated range(s)") && e.contains("over (x, y)"), "{e}");
    }
}
