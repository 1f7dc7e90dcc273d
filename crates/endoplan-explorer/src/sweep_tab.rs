//! The sweep tab's logic: a small grid or random sweep of the panel's problem on a worker thread
//! (the CLI's `endoplan sweep`, without files), its recording (the CLI's outcome maps) sent into
//! the embedded viewer (beside a pinned sweep's maps, if one is pinned), and the problem nearest
//! a clicked map point.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

use endoplan::sweep::{rrd, SweepRequest, SweepResults};
use endoplan_core::config::params::ParamId;
use endoplan_core::config::parse_count;
use endoplan_core::config::Request;
use endoplan_core::sweep::spec::{parse_box, parse_grid};
use endoplan_core::sweep::ProblemSet;
use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::external::parking_lot::Mutex;
use rerun::RecordingStreamBuilder;

use crate::sink::{Sender, ViewerSink};

/// Most problems of the explorer's sweep (it is for a quick look; `endoplan sweep` does more).
pub const MAX_PROBLEMS: usize = 400;

/// The sweep tab's fields, as typed.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepFields {
    /// `--grid`, or empty for none.
    pub grid: String,
    /// `--random N`, or empty for none.
    pub random: String,
    /// `--box` of the random targets.
    pub random_box: String,
}

impl Default for SweepFields {
    /// A 6 × 6 grid over the sweep's default box.
    fn default() -> Self {
        Self {
            grid: "0.2:2:6,0.2:2:6".into(),
            random: String::new(),
            random_box: endoplan_core::config::Defaults::BOX.into(),
        }
    }
}

impl SweepFields {
    /// The sweep of `base` (the plan tab's request) these fields ask for, or the CLI's message.
    pub fn request(&self, base: &Request) -> Result<SweepRequest, String> {
        let text = |s: &str| Some(s.trim().to_string()).filter(|s| !s.is_empty());
        let random = match text(&self.random) {
            Some(n) => {
                let n = parse_count(ParamId::Random, &n, 1, MAX_PROBLEMS as u64).map_err(|e| e.to_string())?;
                Some(usize::try_from(n).map_err(|e| e.to_string())?)
            }
            None => None,
        };
        let names = endoplan_core::systems::registry::info(base.system).output;
        let grid = match text(&self.grid) {
            Some(g) => Some(parse_grid(&g, names).map_err(|e| e.to_string())?),
            None => None,
        };
        let random_box = match (random, text(&self.random_box)) {
            (Some(_), Some(b)) => Some(parse_box(&b, names).map_err(|e| e.to_string())?),
            _ => None,
        };
        let count = grid.as_ref().map_or(0, |g| g.len()) + random.unwrap_or(0);
        if count == 0 || count > MAX_PROBLEMS {
            return Err(format!(
                "{count} problems: the explorer's sweep takes 1 to {MAX_PROBLEMS} (a grid and/or random targets)"
            ));
        }
        let problems = ProblemSet {
            base: base.clone(),
            grid,
            random,
            seed: 0,
            random_box,
            horizons: None,
            threads: None,
            shard: None,
        };
        Ok(SweepRequest { problems, quiet: true, ..SweepRequest::default() })
    }
}

/// A pinned sweep: its name and results (its maps are shown beside every later sweep's).
#[derive(Debug, Clone)]
pub struct PinnedSweep {
    /// The pinned sweep's recording name.
    pub name: String,
    /// Its results.
    pub results: SweepResults,
}

/// What the sweep's worker shares with the UI.
#[derive(Debug, Default)]
pub struct SweepShared {
    /// The results, once solved.
    pub results: Option<SweepResults>,
    /// Why it failed.
    pub error: Option<String>,
    /// When the worker ended.
    pub finished_at: Option<Instant>,
    /// The sweep recording's store id, once it exists.
    pub store_id: Option<StoreId>,
}

/// A running (or finished) sweep.
pub struct Sweep {
    /// The recording's name.
    pub name: String,
    /// Raised to stop solving (problems not yet solved are left out).
    pub cancel: Arc<AtomicBool>,
    /// Results and end.
    pub shared: Arc<Mutex<SweepShared>>,
    /// When it started.
    pub started: Instant,
    thread: Option<JoinHandle<()>>,
}

impl Sweep {
    /// Starts `request` on a worker thread; its recording goes to `tx`, named `name`, with the
    /// maps of the `pinned` sweep (if any) beside its own.
    pub fn start(
        request: SweepRequest,
        name: String,
        (tx, ctx): (Sender, egui::Context),
        pinned: Option<Arc<PinnedSweep>>,
    ) -> Self {
        let cancel = Arc::new(AtomicBool::new(false));
        let shared = Arc::new(Mutex::new(SweepShared::default()));
        let (c, s, n) = (cancel.clone(), shared.clone(), name.clone());
        let thread = std::thread::Builder::new().name("endoplan-sweep".into()).spawn(move || {
            let outcome = solve_and_send(&request, (&n, tx), pinned.as_deref(), &c, &s);
            let mut g = s.lock();
            match outcome {
                Ok(results) => g.results = Some(results),
                Err(e) => g.error = Some(e),
            }
            g.finished_at = Some(Instant::now());
            drop(g);
            ctx.request_repaint();
        });
        let thread = thread.map_err(|e| shared.lock().error = Some(format!("could not start the sweep: {e}"))).ok();
        Self { name, cancel, shared, started: Instant::now(), thread }
    }

    /// Whether the worker has ended.
    pub fn is_finished(&self) -> bool {
        self.shared.lock().finished_at.is_some() || self.thread.is_none()
    }

    /// Asks the worker to stop (never waits).
    pub fn stop(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// The target of the problem nearest the map point (x, y) of the first layer, if one lies
    /// within half the grid's spacing (a click on a target marker).
    pub fn target_near(&self, x: f64, y: f64) -> Option<Vec<f64>> {
        let s = self.shared.lock();
        let problems = &s.results.as_ref()?.problems;
        let d = |t: &[f64]| (t[0] - x).hypot(t[1] - y);
        let best =
            problems.iter().filter(|p| p.target.len() >= 2).min_by(|a, b| d(&a.target).total_cmp(&d(&b.target)))?;
        let spacing = 2.0 / (problems.len() as f64).sqrt().max(1.0);
        (d(&best.target) < 0.5 * spacing.max(0.05)).then(|| best.target.clone())
    }
}

/// Solves the sweep and sends its recording (named `name`) into the viewer through `tx`.
fn solve_and_send(
    request: &SweepRequest,
    (name, tx): (&str, Sender),
    pinned: Option<&PinnedSweep>,
    cancel: &AtomicBool,
    shared: &Mutex<SweepShared>,
) -> Result<SweepResults, String> {
    let (results, _) = request.run(Some(cancel)).map_err(|e| e.to_string())?;
    let rec = RecordingStreamBuilder::new(rrd::APPLICATION_ID)
        .recording_name(name)
        .set_sinks(vec![Box::new(ViewerSink::new(tx)) as Box<dyn rerun::sink::LogSink>])
        .map_err(|e| e.to_string())?;
    shared.lock().store_id = rec.store_info().map(|i| i.store_id);
    rrd::send_with_pinned(&rec, &results, pinned.map(|p| &p.results))?;
    rec.flush_with_timeout(std::time::Duration::from_secs(30)).map_err(|e| e.to_string())?;
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fields_make_the_clis_sweep_request_and_bad_ones_say_so() {
        let r = SweepFields::default().request(&Request::default()).unwrap();
        let names = endoplan_core::systems::registry::info(Request::default().system).output;
        assert_eq!(r.problems.grid, Some(parse_grid("0.2:2:6,0.2:2:6", names).unwrap()));
        assert_eq!(r.problems.grid.as_ref().map(|g| g.len()), Some(36));
        assert_eq!(r.problems.random, None);
        let bad = SweepFields { random: "0".into(), ..SweepFields::default() };
        assert!(bad.request(&Request::default()).unwrap_err().contains("--random"));
        let big = SweepFields { grid: "0:2:30,0:2:30".into(), ..SweepFields::default() };
        assert!(big.request(&Request::default()).unwrap_err().starts_with("900 problems"));
    }
}
