//! The explorer's binary: a window (default), or `--screenshot-to FILE.png` headless; both take
//! every single-run flag of the `endoplan` CLI as the panel's first values.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context as _};
use clap::Parser;
use endoplan::cli::args::PlanArgs;
use endoplan_core::config::{Defaults, RecordEvery};
use endoplan_explorer::{headless, ExplorerApp, ExplorerOptions, Fields};
use rerun::external::re_viewer::external::re_memory::AccountingAllocator;
use rerun::external::re_viewer::external::{eframe, egui};
use rerun::external::re_viewer::{self, MainThreadToken};

// The viewer limits its memory by what this allocator counts (else it falls back to the RSS).
#[global_allocator]
static GLOBAL: AccountingAllocator<std::alloc::System> = AccountingAllocator::new(std::alloc::System);

/// endoplan's explorer: the Rerun viewer with a control panel; plans stream in live.
#[derive(Debug, Parser)]
#[command(name = "endoplan-explorer", version, about)]
struct Args {
    /// The panel's first values: the `endoplan` CLI's single-run flags.
    #[command(flatten)]
    plan: PlanArgs,
    /// Which iterates the recording keeps in full (as the CLI's --record-every).
    #[arg(long, value_name = "K|auto", default_value_t = Defaults::RECORD_EVERY, allow_hyphen_values = true)]
    record_every: RecordEvery,
    /// Without a window: press Plan, wait for every run, render one frame to this PNG, exit.
    #[arg(long, value_name = "FILE.png")]
    screenshot_to: Option<PathBuf>,
    /// The window's size in points, WxH.
    #[arg(long, value_name = "WxH", default_value = "1600x1000")]
    window_size: String,
    /// Most plans kept in the viewer; the oldest are dropped (with a note in the panel).
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u16).range(1..=1000))]
    max_plans: u16,
    /// Start with "re-plan on change" on.
    #[arg(long)]
    live: bool,
    /// In the window: press Plan at start.
    #[arg(long)]
    auto_plan: bool,
    /// In the window: close 2 s after the first plan, printing the frame times.
    #[arg(long)]
    quit_after_plan: bool,
    /// Print every frame's logic and ui time on stderr.
    #[arg(long)]
    frame_log: bool,
    /// No pickable ground plane (a click on empty ground then gives no position).
    #[arg(long)]
    no_pick_plane: bool,
}

/// `WxH` in points, each 200..=8000.
fn size(text: &str) -> anyhow::Result<egui::Vec2> {
    let (w, h) = text.split_once('x').context("--window-size needs WxH, e.g. 1600x1000")?;
    let parse = |v: &str| v.trim().parse::<f32>().ok().filter(|v| (200.0..=8000.0).contains(v));
    match (parse(w), parse(h)) {
        (Some(w), Some(h)) => Ok(egui::vec2(w, h)),
        _ => bail!("--window-size {text} is out of range: expected WxH with 200..8000 each way"),
    }
}

/// The explorer's options of the flags; the CLI's messages for bad values.
fn options(args: &Args) -> anyhow::Result<ExplorerOptions> {
    let fields = Fields::from_request(&args.plan.request(), args.record_every);
    if let Err(errors) = fields.check() {
        bail!("{}", errors.into_values().collect::<Vec<_>>().join("; "));
    }
    Ok(ExplorerOptions {
        fields,
        pick_plane: !args.no_pick_plane,
        max_plans: usize::from(args.max_plans),
        quit_after_plan: args.quit_after_plan,
        frame_log: args.frame_log,
        live: args.live,
    })
}

/// `--screenshot-to`: the headless run and what it measured, on stderr.
fn screenshot(path: &std::path::Path, size: egui::Vec2, options: ExplorerOptions) -> anyhow::Result<()> {
    let r = headless::screenshot(path, size, options, Duration::from_secs(600))?;
    let show = |s: Option<endoplan_explorer::frame_stats::Summary>| s.map_or("none".into(), |s| s.to_string());
    eprintln!("saved {}", path.display());
    eprintln!("results: {}", r.table);
    eprintln!("plan: {:?}", r.plan);
    eprintln!("UI frame while planning: {}", show(r.planning));
    eprintln!("UI frame after the plan: {}", show(r.idle));
    eprintln!("the panel's own part of a frame: {}", show(r.own));
    eprintln!("render + readback (ms): {:?}", r.render_ms.iter().map(|v| v.round()).collect::<Vec<_>>());
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let token = MainThreadToken::i_promise_i_am_on_the_main_thread();
    rerun::external::re_log::setup_logging();
    let args = Args::parse();
    let size = size(&args.window_size)?;
    let options = options(&args)?;
    if let Some(path) = &args.screenshot_to {
        return screenshot(path, size, options);
    }
    let auto_plan = args.auto_plan;
    let mut native = re_viewer::native::eframe_options(None);
    native.viewport = native.viewport.with_inner_size(size).with_app_id("endoplan_explorer");
    eframe::run_native(
        "endoplan explorer",
        native,
        Box::new(move |cc| {
            re_viewer::customize_eframe_and_setup_renderer(cc)?;
            let mut app = ExplorerApp::new(cc, token, options)?;
            if auto_plan {
                let _ = app.start_plan();
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("{e}"))
}
