//! What a panel is ([`Panel`]), what it sees besides the controller ([`View`]) and what it can
//! ask the window for ([`Action`]).

use std::path::PathBuf;

use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::egui;

use crate::controller::presets::Preset;
use crate::controller::{Controller, Pick};
use crate::frame_stats::FrameStats;

/// What a panel asks the window to do (the window carries it out after the panel is drawn).
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Start a plan of the fields.
    Plan,
    /// Preview the fields (a drag on the target pad): final paths and the table only.
    Preview,
    /// Cancel the running plan.
    Stop,
    /// Open the viewer's save dialog for a plan's recording (.rrd).
    SaveRecording(StoreId),
    /// Every field back to the CLI's defaults.
    Reset,
    /// Apply a preset's fields.
    Preset(Preset),
    /// Put the `i`-th kept plan's fields back (oldest first) and show its recording.
    Restore(usize),
    /// Read a plan file into the fields.
    OpenPlan(PathBuf),
    /// Write the fields' plan to a plan file.
    SavePlan(PathBuf),
    /// Copy the `endoplan …` line and the Python call of the fields to the clipboard.
    CopyCommands,
    /// Write the last plan to `STEM.json`, `STEM.path.csv`, `STEM.iterations.csv`.
    Export(PathBuf),
    /// Start the sweep tab's sweep.
    RunSweep,
    /// Stop the running sweep.
    StopSweep,
    /// Pin the results table's plan as the reference of the later plans.
    Pin,
    /// Unpin the reference.
    Unpin,
    /// Pin the last sweep (its maps beside the later sweeps').
    PinSweep,
    /// Unpin the sweep.
    UnpinSweep,
}

/// What a panel shows besides the controller: the window's own measurements.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// The UI thread's frame times.
    pub stats: &'a FrameStats,
    /// The last click the viewer reported.
    pub last_pick: Option<&'a Pick>,
    /// The recording the viewer shows.
    pub shown: Option<&'a StoreId>,
}

/// One tab of the control panel.
pub trait Panel {
    /// Draws the panel from `controller` (its fields are edited in place); what the user asks
    /// for beyond editing goes to `actions`.
    fn ui(&mut self, ui: &mut egui::Ui, controller: &mut Controller, view: &View<'_>, actions: &mut Vec<Action>);
}
