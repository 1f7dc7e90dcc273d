//! "Pin as reference" (issue 25.4): a finished plan kept so that every later plan's recording
//! also shows it — its runs' final paths as ghosts (thin, dim lines) in the 3D views, its target,
//! and its ‖e‖ and margin series in the plots of the new plan's own, on the shared `iteration`
//! timeline (one time cursor shows both). Everything is logged under `/reference`
//! ([`entities::reference`]), which the blueprint of the new plan
//! ([`blueprint::default_blueprint_with_reference`]) adds to its views. No UI here.

use endoplan::output::presentation::Presentation;
use endoplan::output::recording::{
    blueprint::REFERENCE_METRICS, decimate, entities, run_color, Metric, MAX_CURVE_POINTS,
};
use endoplan_core::config::Request;
use endoplan_core::systems::{registry, SystemKey};
use nalgebra::SVector;
use rerun::{Color, LineStrips3D, Points3D, RecordingStream, RecordingStreamError, Scalars, SeriesLines, TimeColumn};

use crate::export::{Export, Trace};

/// A pinned plan: its name, system, target and each run's final path and iterations.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The pinned plan's recording name.
    pub name: String,
    /// Its system (a later plan of another system does not show it).
    pub system: SystemKey,
    /// Its target y_d.
    pub target: Vec<f64>,
    /// Its runs, in its order.
    pub traces: Vec<Trace>,
}

/// The ghost colour of pinned run `i`: its run colour, faded towards grey and half transparent.
pub fn ghost_color(i: usize) -> Color {
    let [r, g, b, _] = run_color(i).to_array();
    let fade = |c: u8| ((u16::from(c) + 2 * 150) / 3) as u8;
    Color::from_unmultiplied_rgba(fade(r), fade(g), fade(b), 150)
}

impl Reference {
    /// The reference of the finished plan `name` of `request`, from its export.
    pub fn of(name: &str, request: &Request, export: &Export) -> Self {
        let target = request.target.clone().unwrap_or_else(|| registry::info(request.system).target);
        Self { name: name.to_string(), system: request.system, target, traces: export.traces.clone() }
    }

    /// Each pinned run's entity key under `/reference` (`pinv`, `dc-guard`).
    pub fn keys(&self) -> Vec<String> {
        self.traces.iter().map(|t| t.run.replace('+', "-")).collect()
    }

    /// Every entity path it logs (the runs' paths and series, the target).
    pub fn entity_paths(&self) -> Vec<String> {
        let mut out = vec![entities::reference_target()];
        for key in self.keys() {
            let key = entities::reference(&key);
            out.push(entities::of(&key, entities::PATH));
            out.extend(REFERENCE_METRICS.iter().map(|m| m.path(&key)));
        }
        out
    }

    /// Logs the reference into `rec`, a recording of a plan of `system` (which must be the
    /// reference's: its paths are drawn with that system's ground position and lift).
    pub fn log<S, const N: usize, const M: usize, const R: usize>(
        &self,
        rec: &RecordingStream,
        system: &S,
    ) -> Result<(), RecordingStreamError>
    where
        S: Presentation<N, M, R>,
    {
        let lift = system.drawing().lift() as f32;
        if self.target.len() == R {
            let [x, y] = system.target_position(&SVector::<f64, R>::from_column_slice(&self.target));
            let marker = Points3D::new([[x as f32, y as f32, 0.0]])
                .with_labels(["pinned target"])
                .with_colors([Color::from_unmultiplied_rgba(200, 200, 200, 170)])
                .with_radii([0.025]);
            rec.log_static(entities::reference_target(), &marker)?;
        }
        for (i, (trace, key)) in self.traces.iter().zip(self.keys()).enumerate() {
            let key = entities::reference(&key);
            let rows: Vec<&Vec<f64>> = trace.q.iter().filter(|q| q.len() == N).collect();
            let points: Vec<[f32; 3]> = decimate(rows.len(), MAX_CURVE_POINTS)
                .into_iter()
                .map(|j| {
                    let [x, y] = system.ground_position(&SVector::<f64, N>::from_column_slice(rows[j]));
                    [x as f32, y as f32, lift]
                })
                .collect();
            let ghost = LineStrips3D::new([points])
                .with_colors([ghost_color(i)])
                .with_radii([rerun::Radius::new_ui_points(1.0)])
                .with_labels([format!("pinned {}", trace.run)]);
            rec.log_static(entities::of(&key, entities::PATH), &ghost)?;
            self.log_series(rec, i, trace, &key)?;
        }
        Ok(())
    }

    /// The pinned run's ‖e‖ and margin series ([`REFERENCE_METRICS`]) on `iteration`, each with
    /// a thin ghost-coloured line style named "pinned RUN …".
    fn log_series(
        &self,
        rec: &RecordingStream,
        i: usize,
        trace: &Trace,
        key: &str,
    ) -> Result<(), RecordingStreamError> {
        let log10 = |v: f64| (v > 0.0).then(|| v.log10());
        for metric in REFERENCE_METRICS {
            let value = |p: &crate::export::IterationPoint| match metric {
                Metric::ErrorNorm => Some(p.error_norm),
                Metric::Log10Error => log10(p.error_norm),
                Metric::MinMargin => p.min_margin,
                Metric::Log10MinMargin => p.min_margin.and_then(log10),
                _ => None,
            };
            let (ks, vs): (Vec<i64>, Vec<f64>) = trace
                .iterations
                .iter()
                .filter_map(|p| value(p).filter(|v| v.is_finite()).map(|v| (p.iteration as i64, v)))
                .unzip();
            if ks.is_empty() {
                continue;
            }
            let path = metric.path(key);
            let style = SeriesLines::new()
                .with_names([format!("pinned {} {}", trace.run, metric.name())])
                .with_colors([ghost_color(i)])
                .with_widths([1.0]);
            rec.log_static(path.clone(), &style)?;
            rec.send_columns(
                path,
                [TimeColumn::new_sequence("iteration", ks)],
                Scalars::new(vs).columns_of_unit_batches()?,
            )?;
        }
        Ok(())
    }
}
