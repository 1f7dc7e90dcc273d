//! The recording's metric series: one typed list ([`Metric`]) of every scalar series a run logs,
//! with its entity name and its label, which the recording and the blueprint both read; the
//! values of an iterate ([`of_iterate`]); and the buffer that sends a run's values as columns
//! ([`MetricBuffer`], [`send`]).

use rerun::{AsComponents, Color, Scalars, SeriesLines, SeriesPoints, TimeColumn};

use endoplan_core::method::planner::IterationRecord;

use super::entities;
use super::stream::Stream;

/// Iterations whose metrics are sent together (as columns, one chunk per metric).
pub const METRIC_BATCH: usize = 500;
/// Runs with at most this many iterates get point markers on their metric series.
pub const SHORT_SERIES: usize = 60;

/// Generates [`Metric`] from one line per series: its variant, entity name and label.
macro_rules! metrics {
    ($($variant:ident => $name:literal, $label:literal;)*) => {
        /// A metric series of a run, `/ALG/metrics/NAME`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Metric {
            $(
                #[doc = concat!("`", $name, "`: ", $label, ".")]
                $variant,
            )*
        }

        impl Metric {
            /// Every series, in the order their styles are logged.
            pub const ALL: &'static [Metric] = &[$(Metric::$variant),*];

            /// The entity name under `/ALG/metrics/`.
            pub fn name(self) -> &'static str {
                match self {
                    $(Metric::$variant => $name,)*
                }
            }

            /// The label, with `{margin}` where the watched set's margin is named.
            fn template(self) -> &'static str {
                match self {
                    $(Metric::$variant => $label,)*
                }
            }
        }
    };
}

metrics! {
    ErrorNorm => "error_norm", "‖e‖";
    Log10Error => "log10_error", "log10 ‖e‖";
    MinMargin => "min_margin", "min {margin}";
    Log10MinMargin => "log10_min_margin", "log10 min {margin}";
    SigmaMin => "sigma_min", "σ_min(J)";
    Log10SigmaMin => "log10_sigma_min", "log10 σ_min(J)";
    Log10Condition => "log10_condition", "log10 cond";
    StepNorm => "step_norm", "‖Δλ‖";
    Damping => "damping", "damping μ";
    DeltaTheta => "delta_theta", "Δθ";
    Log10DeltaTheta => "log10_delta_theta", "log10 Δθ";
    Stop => "stop", "stopped";
}

impl Metric {
    /// What the series shows, for its legend and its view's title ("log10 min |sin q4|").
    pub fn label(self, margin: &str) -> String {
        self.template().replace("{margin}", margin)
    }

    /// Its entity path under run `key`: `/{key}/metrics/{name}`.
    pub fn path(self, key: &str) -> String {
        format!("{}/{}", entities::of(key, entities::METRICS), self.name())
    }
}

/// The metric values of one run not yet sent, and the last value of each (for the `t`
/// timeline).
#[derive(Debug, Default)]
pub struct MetricBuffer {
    /// The last value of each metric, in the order first logged.
    last: Vec<(Metric, f64)>,
    /// Per metric, the iterations and the values not yet sent.
    pending: Vec<(Metric, Vec<i64>, Vec<f64>)>,
    /// Iterations seen since the metrics were last sent.
    unsent: usize,
}

impl MetricBuffer {
    /// Buffers the value `v` of `metric` at iteration `k`, if it is finite.
    pub fn push(&mut self, metric: Metric, k: usize, v: Option<f64>) {
        let Some(v) = v.filter(|v| v.is_finite()) else { return };
        match self.last.iter_mut().find(|(m, _)| *m == metric) {
            Some(slot) => slot.1 = v,
            None => self.last.push((metric, v)),
        }
        match self.pending.iter_mut().find(|(m, _, _)| *m == metric) {
            Some((_, ks, vs)) => {
                ks.push(k as i64);
                vs.push(v);
            }
            None => self.pending.push((metric, vec![k as i64], vec![v])),
        }
    }

    /// Counts one iteration; true when a batch of [`METRIC_BATCH`] is full.
    pub fn count_iteration(&mut self) -> bool {
        self.unsent += 1;
        self.unsent >= METRIC_BATCH
    }

    /// The buffered columns, leaving the buffer empty.
    pub fn take(&mut self) -> Vec<(Metric, Vec<i64>, Vec<f64>)> {
        self.unsent = 0;
        std::mem::take(&mut self.pending)
    }

    /// The last value of each metric.
    pub fn last(&self) -> &[(Metric, f64)] {
        &self.last
    }
}

fn log10(v: Option<f64>) -> Option<f64> {
    v.filter(|v| *v > 0.0).map(f64::log10)
}

/// The metric values of iterate `r` (None where the iterate has none: the condition number,
/// the step and the damping on the last iterate).
pub fn of_iterate<const N: usize, const M: usize, const R: usize>(
    r: &IterationRecord<'_, N, M, R>,
) -> [(Metric, Option<f64>); 9] {
    [
        (Metric::ErrorNorm, Some(r.error_norm)),
        (Metric::Log10Error, log10(Some(r.error_norm))),
        (Metric::MinMargin, r.min_margin),
        (Metric::Log10MinMargin, log10(r.min_margin)),
        (Metric::SigmaMin, Some(r.sigma_min)),
        (Metric::Log10SigmaMin, log10(Some(r.sigma_min))),
        (Metric::Log10Condition, log10(r.condition)),
        (Metric::StepNorm, r.step_norm),
        (Metric::Damping, r.damping),
    ]
}

/// The metric values of the accepted step that left λ_k, of Δθ = `delta_theta`.
pub fn of_step(delta_theta: f64) -> [(Metric, Option<f64>); 2] {
    [(Metric::DeltaTheta, Some(delta_theta)), (Metric::Log10DeltaTheta, log10(Some(delta_theta)))]
}

/// The static styles of run `key`'s metric series, in its colour `color`: lines, and point
/// markers when `markers` (short runs); the stop marker is a large red cross.
pub fn log_styles(out: &mut Stream, key: &str, color: Color, margin: &str, markers: bool) {
    for &metric in Metric::ALL {
        let label = format!("{key} {}", metric.label(margin));
        let path = metric.path(key);
        if metric == Metric::Stop {
            let points = SeriesPoints::new()
                .with_names([label])
                .with_colors([Color::from_rgb(255, 60, 60)])
                .with_markers([rerun::components::MarkerShape::Cross])
                .with_marker_sizes([9.0]);
            out.log_static(path, &points);
        } else if markers {
            let lines = SeriesLines::new().with_names([label.clone()]).with_colors([color]);
            let points = SeriesPoints::new().with_names([label]).with_colors([color]).with_marker_sizes([4.0]);
            out.log_static(path, &[&lines as &dyn AsComponents, &points]);
        } else {
            let lines = SeriesLines::new().with_names([label]).with_colors([color]);
            out.log_static(path, &lines);
        }
    }
}

/// Sends run `key`'s buffered `columns` (from [`MetricBuffer::take`]) on `iteration`: one chunk
/// per metric and batch, so the file's layout does not depend on the machine's speed.
pub fn send(out: &mut Stream, key: &str, columns: Vec<(Metric, Vec<i64>, Vec<f64>)>) {
    for (metric, ks, vs) in columns {
        match Scalars::new(vs).columns_of_unit_batches() {
            Ok(c) => {
                let res = out.rec().send_columns(metric.path(key), [TimeColumn::new_sequence("iteration", ks)], c);
                out.note(res);
            }
            Err(e) => out.note::<(), _>(Err(e)),
        }
    }
}

/// Each of run `key`'s `values` at the current time.
pub fn log_values(out: &mut Stream, key: &str, values: &[(Metric, f64)]) {
    for &(metric, v) in values {
        out.log(metric.path(key), &Scalars::single(v));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_series_has_its_own_entity_under_metrics() {
        let names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "{names:?}");
        assert_eq!(Metric::Log10MinMargin.path("dc-guard"), "/dc-guard/metrics/log10_min_margin");
        assert_eq!(Metric::MinMargin.label("|sin q4|"), "min |sin q4|");
    }

    /// docs/recording.md lists every metric series under its entity paths, and only those.
    #[test]
    fn the_docs_list_every_metric_series() {
        let doc = include_str!("../../../../../docs/recording.md");
        let line = doc.lines().find(|l| l.contains("/ALG/metrics/{")).expect("the metrics row of docs/recording.md");
        let list = line.split("/ALG/metrics/{").nth(1).and_then(|s| s.split('}').next()).unwrap_or("");
        let mut documented: Vec<&str> = list.split(',').map(str::trim).collect();
        let mut names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
        documented.sort_unstable();
        names.sort_unstable();
        assert_eq!(documented, names);
    }
}
