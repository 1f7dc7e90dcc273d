//! The explorer without a window: an `egui_kittest::Harness` on wgpu (software Vulkan works),
//! as `re_viewer::run_headless_app` does for the plain viewer. Used by `--screenshot-to` and by
//! the UI tests.

use std::path::Path;
use std::time::{Duration, Instant};

use egui_kittest::Harness;
use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::{self, MainThreadToken};

use crate::app::{ExplorerApp, ExplorerOptions};
use crate::frame_stats::{summary, Summary};

/// Why the headless explorer could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum HeadlessError {
    /// The renderer or the app could not be created.
    #[error("could not start the explorer headless: {0}")]
    Start(String),
    /// The plan did not finish in time.
    #[error("the plan did not finish within {0:?}")]
    Timeout(Duration),
    /// Rendering or writing the picture failed.
    #[error("the screenshot: {0}")]
    Picture(String),
}

/// A harness of the explorer of `options`, `size` points large, on the viewer's wgpu setup.
pub fn harness(
    size: egui::Vec2,
    token: MainThreadToken,
    options: ExplorerOptions,
) -> Result<Harness<'static, ExplorerApp>, HeadlessError> {
    let wgpu_setup = re_viewer::native::eframe_options(None).wgpu_options.wgpu_setup;
    let mut failure = None;
    let failure_ref = &mut failure;
    let harness = Harness::<ExplorerApp>::builder().with_size(size).wgpu_setup(wgpu_setup).build_eframe(move |cc| {
        if let Err(e) = re_viewer::customize_eframe_and_setup_renderer(cc) {
            *failure_ref = Some(e.to_string());
        }
        match ExplorerApp::new(cc, token, options) {
            Ok(app) => app,
            Err(e) => panic!("the explorer's async runtime: {e}"),
        }
    });
    match failure {
        Some(e) => Err(HeadlessError::Start(e)),
        None => Ok(harness),
    }
}

/// Steps (10 ms apart) until `done` holds or `timeout` passes; whether it held.
pub fn step_until(
    h: &mut Harness<'_, ExplorerApp>,
    timeout: Duration,
    mut done: impl FnMut(&Harness<'_, ExplorerApp>) -> bool,
) -> bool {
    let start = Instant::now();
    loop {
        h.step();
        if done(h) {
            return true;
        }
        if start.elapsed() > timeout {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// What a headless run measured.
#[derive(Debug, Clone)]
pub struct ShotReport {
    /// UI-thread frame times while planning.
    pub planning: Option<Summary>,
    /// UI-thread frame times after the plan.
    pub idle: Option<Summary>,
    /// The explorer's own part of the frames (panel and polling), every frame.
    pub own: Option<Summary>,
    /// GPU render + readback of the final frame, ms (software Vulkan).
    pub render_ms: Vec<f64>,
    /// The plan's duration.
    pub plan: Option<Duration>,
    /// The results table as text.
    pub table: String,
}

/// Presses Plan, steps until the runs are done and in the viewer, renders one frame to `path`
/// (its directory must exist: the binary checks it before planning, as the CLI checks its
/// outputs).
pub fn screenshot(
    path: &Path,
    size: egui::Vec2,
    options: ExplorerOptions,
    timeout: Duration,
) -> Result<ShotReport, HeadlessError> {
    let token = MainThreadToken::i_promise_i_am_on_the_main_thread();
    let mut h = harness(size, token, options)?;
    h.step();
    h.state_mut().start_plan().map_err(|e| HeadlessError::Start(format!("{e:?}")))?;
    if !step_until(&mut h, timeout, |h| h.state().is_idle_and_ingested()) {
        return Err(HeadlessError::Timeout(timeout));
    }
    // A few frames for the viewer to settle (time cursor to the end, layout, textures); the
    // renders make the GPU work (and its readbacks) happen.
    let mut render_ms = Vec::new();
    for _ in 0..6 {
        h.step();
        let t0 = Instant::now();
        h.render().map_err(HeadlessError::Picture)?;
        render_ms.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    h.step();
    let image = h.render().map_err(HeadlessError::Picture)?;
    image.save(path).map_err(|e| HeadlessError::Picture(format!("{}: {e}", path.display())))?;
    let app = h.state();
    let table = app
        .rows()
        .iter()
        .map(|r| format!("{} {} iter {} ‖e‖ {:.3e}", r.run, r.status, r.iteration, r.error_norm))
        .collect::<Vec<_>>()
        .join("; ");
    Ok(ShotReport {
        planning: summary(&app.stats.planning),
        idle: summary(&app.stats.idle),
        own: summary(&app.stats.own),
        render_ms,
        plan: app.controller.plan.as_ref().and_then(|p| p.duration()),
        table,
    })
}
