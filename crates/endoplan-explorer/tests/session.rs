//! A long session (issue 25.8): many plans through the window's own paths — Plan, live mode, a
//! drag on the target pad with its previews, Pin as reference / Unpin, a history click — with
//! what each store of the controller and the embedded viewer holds counted along the way.
//!
//! By default (CI) 8 plans at `--max-plans 3` and `max-iter` 3, then 4 sweeps, asserting the
//! structural bounds: the recordings the viewer still holds, of those the session made, are
//! exactly the history's (at most `--max-plans`; every drag's preview closed), one default
//! blueprint is left for the run set, and the oldest sweep beyond `--max-plans` is closed. With
//! `EXPLORER_SESSION_N=200` it makes 200 plans of the paper's problem at the default
//! `--max-plans` 20 and prints the process's resident memory (VmRSS) and the allocator's count
//! after 20, 100, 200 and 300 plans and at the end, with what the controller's lists and egui's
//! memory hold and the threads, then
//! renders as many frames again without a plan (the harness's share of VmRSS); with
//! `EXPLORER_SESSION_RENDER=0` no frame is rendered; with `EXPLORER_SESSION_TRACK=DIR` the
//! allocator's live callstacks and the viewer's memory tree are written there at each census
//! (`session_probe`; docs/explorer.md, "A long session"). Not timed, no threshold on memory.

use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable as _;
use egui_kittest::Harness;
use endoplan_core::config::{Defaults, Request};
use endoplan_explorer::app::Tab;
use endoplan_explorer::headless::step_until;
use endoplan_explorer::panels::pad::POINT_LABEL;
use endoplan_explorer::{ExplorerApp, ExplorerOptions, Fields};
use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::external::re_memory::{accounting_allocator, AccountingAllocator};

mod common;
mod session_probe;
use common::{handle_at, new_harness, preview_counts, settle, TIMEOUT};

// As the binary's: the viewer limits its memory by what this allocator counts.
#[global_allocator]
static GLOBAL: AccountingAllocator<std::alloc::System> = AccountingAllocator::new(std::alloc::System);

/// What the session holds at one moment.
#[derive(Debug, Clone)]
struct Census {
    plans: usize,
    /// VmRSS of /proc/self/status, KiB; then again after `malloc_trim(0)` (the heap's free
    /// pages handed back to the system).
    rss_kib: Option<u64>,
    rss_trimmed_kib: Option<u64>,
    /// Of the resident memory: anonymous, file-backed and shared (RssAnon, RssFile, RssShmem), KiB.
    rss_parts: [Option<u64>; 3],
    /// Bytes live by the accounting allocator's count.
    counted: Option<usize>,
    /// The session's recordings (plans and previews) the viewer still holds.
    open: Vec<StoreId>,
    /// The default blueprints sent that the viewer has not been told to close.
    blueprints: usize,
    history: usize,
    notes: usize,
    live_latencies: usize,
    /// Entries of the frame statistics (all four series).
    frames: usize,
    picked: usize,
    /// egui's memory: entries of its `data` map, and the textures allocated.
    egui_data: usize,
    textures: usize,
    /// The process's threads, and of them the SDK's recording streams' forwarding threads
    /// ("RecordingStream": one per stream not yet closed).
    threads: (usize, usize),
    elapsed: Duration,
}

impl std::fmt::Display for Census {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mib = |b: Option<f64>| b.map_or("?".into(), |b| format!("{:.1} MiB", b / 1048576.0));
        write!(
            f,
            "after {} plans ({:.0} s): VmRSS {} ({} trimmed; anon {}, file {}, shmem {}), counted {}; recordings in the viewer {}, blueprints {}, history {}, notes {}, \
             live latencies {}, frame stats {}, picks {}, egui data {}, textures {}, threads {} ({} recording streams)",
            self.plans,
            self.elapsed.as_secs_f64(),
            mib(self.rss_kib.map(|k| k as f64 * 1024.0)),
            mib(self.rss_trimmed_kib.map(|k| k as f64 * 1024.0)),
            mib(self.rss_parts[0].map(|k| k as f64 * 1024.0)),
            mib(self.rss_parts[1].map(|k| k as f64 * 1024.0)),
            mib(self.rss_parts[2].map(|k| k as f64 * 1024.0)),
            mib(self.counted.map(|c| c as f64)),
            self.open.len(),
            self.blueprints,
            self.history,
            self.notes,
            self.live_latencies,
            self.frames,
            self.picked,
            self.egui_data,
            self.textures,
            self.threads.0,
            self.threads.1
        )
    }
}

/// The field `key` (KiB) of /proc/self/status.
fn status_kib(key: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// VmRSS of this process, KiB.
fn vm_rss_kib() -> Option<u64> {
    status_kib("VmRSS:")
}

/// The process's threads, and those named "RecordingStream" (the SDK's forwarding threads).
fn threads() -> (usize, usize) {
    let names: Vec<String> = std::fs::read_dir("/proc/self/task")
        .map(|d| d.flatten().filter_map(|t| std::fs::read_to_string(t.path().join("comm")).ok()).collect())
        .unwrap_or_default();
    (names.len(), names.iter().filter(|n| n.trim() == "RecordingStream").count())
}

/// Hands the heap's free pages back to the system (glibc's `malloc_trim`), so that the VmRSS
/// after it is what the process holds, not what its allocator keeps for reuse.
fn trim_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn malloc_trim(pad: usize) -> i32;
        }
        // SAFETY: glibc's malloc_trim takes any pad and only returns free memory to the system.
        unsafe {
            malloc_trim(0);
        }
    }
}

/// The session: the window, the plans made, every recording it made (plans and previews).
struct Session {
    h: Harness<'static, ExplorerApp>,
    plans: usize,
    made: Vec<StoreId>,
    started: Instant,
    render: bool,
}

impl Session {
    fn new(request: &Request, max_plans: usize) -> Self {
        let fields = Fields::from_request(request, Defaults::RECORD_EVERY);
        let h = new_harness(ExplorerOptions { fields, max_plans, ..ExplorerOptions::default() });
        let render = std::env::var("EXPLORER_SESSION_RENDER").map_or(true, |v| v != "0");
        Self { h, plans: 0, made: Vec::new(), started: Instant::now(), render }
    }

    fn click(&mut self, label: &str) {
        self.h.get_by_label(label).click();
        self.h.step();
    }

    /// Sets the target's x and y to the `k`-th point of a grid around the paper's target, each
    /// point's recording name its own (two decimals).
    fn set_target(&mut self, k: usize) {
        let (x, y) = (0.7 + 0.01 * (k % 60) as f64, 0.9 + 0.02 * (k / 60) as f64);
        let target = &mut self.h.state_mut().controller.fields.target;
        target[0] = format!("{x:.2}");
        target[1] = format!("{y:.2}");
    }

    /// Makes the `k`-th plan, by the `k`-th of the window's five ways, and waits until it is in
    /// the viewer; its recording (and the drag's preview's) are noted.
    fn plan(&mut self, k: usize) {
        let before = self.h.state().controller.store_id();
        match k % 5 {
            0 => self.plan_button(k),
            1 => self.live(k),
            2 => self.drag(),
            3 => self.pin_or_unpin(k),
            _ => self.history_click(k),
        }
        settle(&mut self.h, "the plan");
        let id = self.h.state().controller.store_id().expect("the plan's recording");
        assert_ne!(Some(&id), before.as_ref(), "plan {k} made no new recording");
        self.made.push(id);
        self.plans += 1;
        // One rendered frame per plan: the GPU's side (software Vulkan) is in the process too
        // (`EXPLORER_SESSION_RENDER=0`: none, to tell the renderer's share apart).
        if self.render {
            self.h.render().expect("render");
        }
    }

    fn plan_button(&mut self, k: usize) {
        self.set_target(k);
        self.click("Plan");
    }

    /// Live mode on, a change of the target (planned after the debounce), live mode off.
    fn live(&mut self, k: usize) {
        self.click("re-plan on change (live)");
        assert!(self.h.state().controller.live, "the checkbox turned live mode on");
        let before = self.h.state().controller.store_id();
        self.set_target(k);
        let planned = |h: &Harness<'_, ExplorerApp>| {
            h.state().controller.store_id() != before && h.state().is_idle_and_ingested()
        };
        assert!(step_until(&mut self.h, TIMEOUT, planned), "live mode did not re-plan");
        self.click("re-plan on change (live)");
    }

    /// A drag of the pad's point over three positions, each previewed, released (the full plan).
    fn drag(&mut self) {
        let from = handle_at(&self.h, POINT_LABEL);
        self.h.drag_at(from);
        self.h.step();
        for d in [egui::vec2(6.0, -4.0), egui::vec2(12.0, -2.0), egui::vec2(9.0, 3.0)] {
            let shown = preview_counts(&self.h).1;
            self.h.hover_at(from + d);
            self.h.step();
            let done = |h: &Harness<'_, ExplorerApp>| preview_counts(h).1 > shown && h.state().controller.is_idle();
            assert!(step_until(&mut self.h, TIMEOUT, done), "no preview: {:?}", preview_counts(&self.h));
        }
        let preview = self.h.state().controller.preview_store_id().expect("the drag's preview recording");
        self.made.push(preview);
        self.h.drop_at(from + egui::vec2(9.0, 3.0));
        self.h.step();
    }

    /// Pin as reference when nothing is pinned, else Unpin; then Plan.
    fn pin_or_unpin(&mut self, k: usize) {
        let pinned = self.h.state().controller.pinned().is_some();
        self.click(if pinned { "Unpin" } else { "Pin as reference" });
        assert_eq!(self.h.state().controller.pinned().is_some(), !pinned, "the pin button");
        self.plan_button(k);
    }

    /// A click on the oldest kept plan in the history (its fields come back), a new target, Plan.
    fn history_click(&mut self, k: usize) {
        self.click("files & history");
        let oldest = self.h.state().controller.history().get(0).expect("a kept plan").clone();
        self.h.get_all_by_label(&oldest.name).next().expect("the history's entry").click();
        self.h.step();
        self.h.step();
        assert_eq!(self.h.state().controller.fields, oldest.fields, "the history click restores its fields");
        self.click("single plan");
        assert_eq!(self.h.state().tab, Tab::Plan);
        self.plan_button(k);
    }

    /// `n` sweeps of a 2 × 2 grid through the sweep tab's button; their recordings.
    fn sweeps(&mut self, n: usize) -> Vec<StoreId> {
        self.click("sweep");
        self.h.state_mut().controller.sweep_fields.grid = "0.8:1.2:2,0.8:1.2:2".into();
        let mut ids = Vec::new();
        for _ in 0..n {
            self.click("Run sweep");
            let done = |h: &Harness<'_, ExplorerApp>| {
                h.state().controller.sweep.as_ref().is_some_and(|s| s.is_finished()) && h.state().is_idle_and_ingested()
            };
            assert!(step_until(&mut self.h, TIMEOUT, done), "the sweep did not finish");
            self.h.step();
            ids.push(self.h.state().sweep_store_id().expect("the sweep's recording"));
        }
        self.click("single plan");
        self.made.extend(ids.iter().cloned());
        ids
    }

    /// The census now: the memory first, then the probe of the viewer's recordings.
    fn census(&mut self) -> Census {
        let (rss_kib, counted) = (vm_rss_kib(), accounting_allocator::global_allocs().map(|c| c.size));
        trim_heap();
        let rss_trimmed_kib = vm_rss_kib();
        let rss_parts = ["RssAnon:", "RssFile:", "RssShmem:"].map(status_kib);
        let open = self.open_in_viewer();
        let app = self.h.state();
        let c = &app.controller;
        let s = &app.stats;
        Census {
            plans: self.plans,
            rss_kib,
            rss_trimmed_kib,
            rss_parts,
            counted,
            open,
            blueprints: app.blueprints(),
            history: c.history().len(),
            notes: c.notes.len(),
            live_latencies: c.live_latencies.len(),
            frames: s.planning.len() + s.idle.len() + s.intervals.len() + s.own.len(),
            picked: app.picked.len(),
            egui_data: self.h.ctx.memory(|m| m.data.len()),
            textures: self.h.ctx.tex_manager().read().num_allocated(),
            threads: threads(),
            elapsed: self.started.elapsed(),
        }
    }

    /// The session's recordings the viewer still holds: each is asked for (as a history click
    /// does), and it is there when the viewer then shows it. The newest is shown again after.
    fn open_in_viewer(&mut self) -> Vec<StoreId> {
        let mut open = Vec::new();
        for id in self.made.clone() {
            self.h.state().show_plan(&id);
            self.h.step();
            self.h.step();
            if self.h.state().viewer().recording_db().map(|db| db.store_id()) == Some(&id) {
                open.push(id);
            }
        }
        if let Some(id) = self.h.state().controller.store_id() {
            self.h.state().show_plan(&id);
            self.h.step();
            self.h.step();
        }
        open
    }
}

/// The recordings the viewer holds are the history's, at most `max_plans`.
fn assert_bounded(census: &Census, session: &Session, max_plans: usize) {
    let c = &session.h.state().controller;
    let kept: Vec<StoreId> = c.history().iter().map(|k| k.store_id.clone()).collect();
    assert_eq!(census.history, census.plans.min(max_plans), "{census}");
    let mut open = census.open.clone();
    open.sort_by_key(ToString::to_string);
    let mut expected = kept.clone();
    expected.sort_by_key(ToString::to_string);
    assert_eq!(open, expected, "the viewer holds exactly the history's recordings: {census}");
    // One run set, one application: its newest blueprint only.
    assert_eq!(census.blueprints, 1, "the replaced blueprints are closed: {census}");
    // The SDK's streams still alive: one per blueprint sent (each plan's and each drag's
    // preview's), the SDK's own (`Blueprint::send` renders it in a memory stream that never
    // closes), and at most a closing one or two; the explorer's own are closed (it rendered
    // each blueprint in two more such streams: three per blueprint).
    let sent = session.made.len();
    assert!(
        census.threads.1 <= sent + 2,
        "{} of the SDK's streams alive for {sent} blueprints: {census}",
        census.threads.1
    );
}

#[test]
fn a_long_session_keeps_the_viewer_and_the_controller_bounded() {
    let full = std::env::var("EXPLORER_SESSION_N").ok().and_then(|v| v.parse::<usize>().ok());
    let (n, max_plans, request, checkpoints) = match full {
        Some(n) => (n, 20, Request::default(), vec![20, 100, 200, 300]),
        None => (8, 3, Request { max_iter: 3, ..Request::default() }, vec![4, 8]),
    };
    session_probe::start();
    let mut session = Session::new(&request, max_plans);
    let mut censuses = Vec::new();
    let mut probed = session_probe::Snapshot::default();
    for k in 0..n {
        session.plan(k);
        if checkpoints.contains(&session.plans) || session.plans == n {
            let census = session.census();
            eprintln!("{census}");
            assert_bounded(&census, &session, max_plans);
            censuses.push(census);
            if let Some(snap) = session_probe::census(session.plans, session.h.state().viewer(), &probed) {
                probed = snap;
            }
        }
    }
    // The sweeps' recordings: the newest `max_plans` stay.
    let sweeps = session.sweeps(max_plans + 1);
    let open = session.open_in_viewer();
    assert!(!open.contains(&sweeps[0]), "the oldest sweep is still in the viewer");
    assert!(sweeps[1..].iter().all(|s| open.contains(s)), "the newest sweeps are in the viewer");
    let mib = |k: Option<u64>| k.map_or("?".into(), |k| format!("{:.0}", k as f64 / 1024.0));
    eprintln!(
        "| plans | VmRSS (MiB) | after malloc_trim | counted (MiB) | recordings | egui data | recording streams |"
    );
    for c in &censuses {
        let counted = c.counted.map_or("?".into(), |b| format!("{:.0}", b as f64 / 1048576.0));
        let (rss, trimmed) = (mib(c.rss_kib), mib(c.rss_trimmed_kib));
        let (plans, open, data, streams) = (c.plans, c.open.len(), c.egui_data, c.threads.1);
        eprintln!("| {plans} | {rss} | {trimmed} | {counted} | {open} | {data} | {streams} |");
    }
    if full.is_some() {
        // The renderer alone: as many rendered frames again, no new plan.
        let (rss0, frames) = (vm_rss_kib().unwrap_or(0), session.plans);
        for _ in 0..frames {
            session.h.step();
            session.h.render().expect("render");
        }
        let grown = vm_rss_kib().unwrap_or(0) as f64 - rss0 as f64;
        eprintln!("{frames} rendered frames without a new plan: VmRSS {:+.1} MiB", grown / 1024.0);
        // What egui's own memory of widget state holds (it has no bound): the count it frees.
        let before = accounting_allocator::global_allocs().map_or(0, |c| c.size);
        session.h.ctx.memory_mut(|m| m.data.clear());
        let after = accounting_allocator::global_allocs().map_or(0, |c| c.size);
        eprintln!("egui's data map held {:.1} MiB", (before as f64 - after as f64) / 1048576.0);
    }
}
