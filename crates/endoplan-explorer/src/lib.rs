//! endoplan's interactive explorer (issue 18): the official Rerun viewer embedded in an eframe
//! window, with an egui control panel on the left holding one widget per single-run flag of the
//! `endoplan` CLI. Plans run on worker threads and stream into the embedded viewer through an
//! in-process log channel; each plan is a new recording, named by what it is.
//!
//! Layers: [`fields`] (the panel's logic: fields → the CLI's validated request, the command
//! line, no UI) and [`export`] (a finished plan's files), [`worker`] (a plan on a thread: the
//! CLI's recorder on a channel sink, the live table, cancelling) and [`sweep_tab`],
//! [`controller`] (no UI: the fields being edited, the plans, live mode, the history, presets,
//! plan files, the sweep, clicks → target), [`panels`] (one file per tab behind the `Panel`
//! trait: they draw from the controller and return actions), [`app`] (the window: the viewer,
//! the tabs, carrying out the panels' actions, the frame timing), [`headless`] (the same app in
//! a kittest harness: `--screenshot-to`, the UI tests); [`bounded`] keeps the per-frame
//! and per-plan lists to their newest entries.
#![warn(missing_docs)]

pub mod app;
pub mod bounded;
pub mod controller;
pub mod export;
pub mod fields;
pub mod frame_stats;
pub mod headless;
pub mod panels;
pub mod preview;
pub mod reference;
pub mod sink;
pub mod sweep_tab;
pub mod worker;

pub use app::{ExplorerApp, ExplorerOptions};
pub use fields::Fields;
