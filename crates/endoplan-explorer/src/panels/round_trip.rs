//! The round trip of the single plan, a tab of its own: plan files (Open plan / Save plan), the
//! command line and Python call of the fields (Copy command), the export of the last plan, and
//! the history of kept plans (a click restores one).

use std::path::PathBuf;

use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::egui;

use crate::controller::Controller;
use crate::panels::interface::{Action, Panel, View};
use crate::panels::widgets::{error_text, plain_field};

/// The round trip's panel and the file names typed in it.
#[derive(Debug, Clone)]
pub struct RoundTrip {
    /// The plan file Open plan reads and Save plan writes.
    pub plan_path: String,
    /// The stem of the export's files (`STEM.json`, `STEM.path.csv`, `STEM.iterations.csv`).
    pub export_stem: String,
}

impl Default for RoundTrip {
    fn default() -> Self {
        Self { plan_path: "plan.toml".into(), export_stem: "endoplan-export".into() }
    }
}

impl Panel for RoundTrip {
    /// Plan file, command, export, then the history and the notes.
    fn ui(&mut self, ui: &mut egui::Ui, c: &mut Controller, view: &View<'_>, actions: &mut Vec<Action>) {
        ui.label(format!("the single plan's fields: {}, runs {}", c.fields.system, c.fields.run_list()));
        egui::CollapsingHeader::new("plan file, command, export").default_open(true).show(ui, |ui| {
            ui.horizontal(|ui| plain_field(ui, "plan file", &mut self.plan_path, 230.0));
            ui.horizontal(|ui| {
                let path = PathBuf::from(self.plan_path.trim());
                if ui.button("Open plan").on_hover_text("read a plan document, a --json document or an .rrd").clicked()
                {
                    actions.push(Action::OpenPlan(path.clone()));
                }
                if ui
                    .button("Save plan")
                    .on_hover_text("write the fields as a plan document (endoplan --plan FILE)")
                    .clicked()
                {
                    actions.push(Action::SavePlan(path));
                }
                if ui.button("Copy command").on_hover_text("the endoplan line and the Python call").clicked() {
                    actions.push(Action::CopyCommands);
                }
            });
            match c.commands() {
                Ok((line, python)) => {
                    ui.add(egui::Label::new(egui::RichText::new(line).monospace().small()).wrap());
                    ui.add(egui::Label::new(egui::RichText::new(python).monospace().small()).wrap());
                }
                Err(e) => error_text(ui, &e),
            }
            ui.horizontal(|ui| plain_field(ui, "export to", &mut self.export_stem, 150.0));
            let ready = c.plan.as_ref().is_some_and(|p| p.shared.lock().export.is_some());
            let export = ui.add_enabled(ready, egui::Button::new("Export"));
            let hint = "STEM.json (the CLI's schema, with paths and iterations), STEM.path.csv, STEM.iterations.csv";
            if export.on_hover_text(hint).clicked() {
                actions.push(Action::Export(PathBuf::from(self.export_stem.trim())));
            }
        });
        history_ui(ui, c, view.shown, actions);
        ui.separator();
        notes_ui(ui, c);
    }
}

/// The kept plans, newest first; a click puts its fields back and shows its recording.
/// The kept plans, newest first; the one the viewer shows is selected.
fn history_ui(ui: &mut egui::Ui, c: &Controller, viewed: Option<&StoreId>, actions: &mut Vec<Action>) {
    let history = c.history();
    let title = format!("history ({} of at most {})", history.len(), history.max());
    egui::CollapsingHeader::new(title).id_salt("history").default_open(true).show(ui, |ui| {
        for (i, kept) in history.iter().enumerate().rev() {
            let text = egui::RichText::new(&kept.name).small();
            let shown = viewed == Some(&kept.store_id);
            if ui.selectable_label(shown, text).on_hover_text("restore these settings").clicked() {
                actions.push(Action::Restore(i));
            }
        }
    });
}

/// The last notes, newest first (errors in red).
pub fn notes_ui(ui: &mut egui::Ui, c: &Controller) {
    for n in c.notes.iter().rev().take(4) {
        if n.starts_with("error: ") {
            error_text(ui, n);
        } else {
            ui.small(n);
        }
    }
}
