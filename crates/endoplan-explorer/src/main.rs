//! The explorer's binary: a window (default), or `--screenshot-to FILE.png` headless; both take
//! every single-run flag of the `endoplan` CLI (and `--plan FILE`) as the panel's first values.
//! Its command line follows the CLI's exit-code table: a bad flag or value exits 2 with the
//! CLI's one-line message, an output it cannot write exits 1.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::{CommandFactory as _, FromArgMatches as _, Parser};
use endoplan::cli::args::PlanArgs;
use endoplan::cli::exit::{Exit, Failure as _};
use endoplan::cli::plan_file::{self, PlanFileError};
use endoplan::cli::run::clap_failure;
use endoplan::output::atomic_file::{AtomicFile, AtomicFileError};
use endoplan_core::config::{ConfigError, Defaults, RecordEvery, Request};
use endoplan_explorer::fields::validate;
use endoplan_explorer::headless::HeadlessError;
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
    /// Start from the plan in FILE (a plan document, or the plan a `--json` document or an .rrd
    /// recording of endoplan carries), as `endoplan --plan FILE`; flags given beside it override
    /// its values.
    #[arg(long = "plan", value_name = "FILE")]
    plan_file: Option<PathBuf>,
    /// Which iterates the recording keeps in full (as the CLI's --record-every).
    #[arg(long, value_name = "K|auto", default_value_t = Defaults::RECORD_EVERY, allow_hyphen_values = true)]
    record_every: RecordEvery,
    /// Without a window: press Plan, wait for every run, render one frame to this PNG, exit (its
    /// directory must exist).
    #[arg(long, value_name = "FILE.png")]
    screenshot_to: Option<PathBuf>,
    /// The window's size in points, WxH, each 200..=8000.
    #[arg(long, value_name = "WxH", default_value = "1600x1000", value_parser = size)]
    window_size: egui::Vec2,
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

/// Why the explorer did not run to its end, each with its row of the exit-code table.
#[derive(Debug, thiserror::Error)]
enum StartError {
    /// `--plan FILE` refused (2), as the CLI refuses it.
    #[error(transparent)]
    PlanFile(#[from] PlanFileError),
    /// A value the core refuses (2), in the CLI's words.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The panel refuses a value the CLI takes (2; should not happen).
    #[error("{0}")]
    Field(String),
    /// `--screenshot-to` is not a PNG file name (2).
    #[error("--screenshot-to {path}: {problem}")]
    BadScreenshot { path: String, problem: String },
    /// `--screenshot-to` cannot be written there (1).
    #[error("--screenshot-to {path}: {problem}")]
    Unwritable { path: String, problem: String },
    /// The headless run failed (1).
    #[error(transparent)]
    Headless(#[from] HeadlessError),
    /// The window could not be opened (1).
    #[error("the window: {0}")]
    Window(String),
}

impl StartError {
    /// Its row of the exit-code table.
    fn exit(&self) -> Exit {
        match self {
            StartError::PlanFile(e) => e.exit(),
            StartError::Config(e) => e.exit(),
            StartError::Field(_) | StartError::BadScreenshot { .. } => Exit::BadInput,
            StartError::Unwritable { .. } | StartError::Headless(_) | StartError::Window(_) => Exit::NotWritten,
        }
    }
}

/// `WxH` in points, each 200..=8000.
fn size(text: &str) -> Result<egui::Vec2, String> {
    let bad = || format!("'{text}' is out of range: expected WxH with 200..8000 each way, e.g. 1600x1000");
    let (w, h) = text.split_once('x').ok_or_else(bad)?;
    let parse = |v: &str| v.trim().parse::<f32>().ok().filter(|v| (200.0..=8000.0).contains(v));
    match (parse(w), parse(h)) {
        (Some(w), Some(h)) => Ok(egui::vec2(w, h)),
        _ => Err(bad()),
    }
}

/// The request of the flags (over `--plan FILE`'s values), validated as the CLI validates it.
fn request(args: &Args, matches: &clap::ArgMatches) -> Result<Request, StartError> {
    let request = match &args.plan_file {
        Some(path) => plan_file::request(&plan_file::read(path)?, matches)?,
        None => args.plan.request(),
    };
    validate(&request)?;
    Ok(request)
}

/// The explorer's options of the flags.
fn options(args: &Args, request: &Request) -> Result<ExplorerOptions, StartError> {
    let fields = Fields::from_request(request, args.record_every);
    if let Err(errors) = fields.check() {
        return Err(StartError::Field(errors.into_values().next().unwrap_or_default()));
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

/// Checks the screenshot's path before anything is computed: a `.png` file name (else 2) in an
/// existing directory where a file can be created (else 1), probed as the CLI probes its outputs.
fn check_screenshot(path: &Path) -> Result<(), StartError> {
    let shown = path.display().to_string();
    let png = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if path.file_name().is_none() || !png {
        return Err(StartError::BadScreenshot { path: shown, problem: "expected a file name ending in .png".into() });
    }
    let unwritable = |problem: String| StartError::Unwritable { path: shown.clone(), problem };
    match AtomicFile::create(path) {
        Ok(_probe) => Ok(()),
        Err(AtomicFileError::NoSuchDirectory { .. }) => Err(unwritable("its directory does not exist".into())),
        Err(AtomicFileError::IsDirectory { .. }) => Err(unwritable("is a directory".into())),
        Err(e) => Err(unwritable(e.to_string())),
    }
}

/// `--screenshot-to`: the headless run and what it measured, on stderr.
fn screenshot(path: &Path, size: egui::Vec2, options: ExplorerOptions) -> Result<(), StartError> {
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

/// The window, until it is closed.
fn window(token: MainThreadToken, args: &Args, options: ExplorerOptions) -> Result<(), StartError> {
    let auto_plan = args.auto_plan;
    let mut native = re_viewer::native::eframe_options(None);
    native.viewport = native.viewport.with_inner_size(args.window_size).with_app_id("endoplan_explorer");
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
    .map_err(|e| StartError::Window(e.to_string()))
}

/// Everything after the flags parsed: the plan, the outputs' checks, the headless run or the
/// window.
fn run(token: MainThreadToken, args: &Args, matches: &clap::ArgMatches) -> Result<(), StartError> {
    let request = request(args, matches)?;
    let options = options(args, &request)?;
    if let Some(path) = &args.screenshot_to {
        check_screenshot(path)?;
        return screenshot(path, args.window_size, options);
    }
    window(token, args, options)
}

fn main() -> ExitCode {
    let token = MainThreadToken::i_promise_i_am_on_the_main_thread();
    let parsed = Args::command().try_get_matches().and_then(|m| Args::from_arg_matches(&m).map(|a| (a, m)));
    let (args, matches) = match parsed {
        Ok(parsed) => parsed,
        Err(e) => return clap_failure(&e).into(),
    };
    rerun::external::re_log::setup_logging();
    match run(token, &args, &matches) {
        Ok(()) => Exit::Done.into(),
        Err(e) => {
            eprintln!("error: {e}");
            e.exit().into()
        }
    }
}
