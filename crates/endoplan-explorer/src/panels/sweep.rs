//! The sweep's panel: grid, random targets, box, Run/Stop, the outcome and its summary.

use rerun::external::re_viewer::external::egui;

use crate::controller::Controller;
use crate::fields::{Field, FieldErrors};
use crate::panels::interface::{Action, Panel, View};
use crate::panels::widgets::{error_text, field};

/// The sweep's panel (its fields live in the controller).
#[derive(Debug, Default)]
pub struct SweepPanel;

impl Panel for SweepPanel {
    fn ui(&mut self, ui: &mut egui::Ui, c: &mut Controller, _view: &View<'_>, actions: &mut Vec<Action>) {
        ui.label(format!("a sweep of the single plan's problem ({}, runs {})", c.fields.system, c.fields.run_list()));
        let no_errors = FieldErrors::new();
        field(ui, "grid", &mut c.sweep_fields.grid, &no_errors, Field::Sweep);
        field(ui, "random", &mut c.sweep_fields.random, &no_errors, Field::Sweep);
        field(ui, "box", &mut c.sweep_fields.random_box, &no_errors, Field::Sweep);
        let base = c.fields.check().map_err(|_| "fix the single plan's red fields first".to_string());
        let request = base.and_then(|checked| c.sweep_fields.request(&checked.request));
        if let Err(e) = &request {
            error_text(ui, e);
        }
        ui.horizontal(|ui| {
            if ui.add_enabled(request.is_ok(), egui::Button::new("Run sweep")).clicked() {
                actions.push(Action::RunSweep);
            }
            if ui.add_enabled(c.is_sweeping(), egui::Button::new("Stop sweep")).clicked() {
                actions.push(Action::StopSweep);
            }
        });
        pin_ui(ui, c, actions);
        ui.small("click a target in a map to open it as a single plan");
        let Some(s) = &c.sweep else { return };
        ui.small(&s.name);
        let shared = s.shared.lock();
        match (&shared.results, &shared.error) {
            (_, Some(e)) => error_text(ui, e),
            (Some(r), None) => {
                ui.label(format!("{} problems in {:.1} s", r.problems.len(), r.elapsed.as_secs_f64()));
                let table = egui::RichText::new(r.table()).monospace().size(9.0);
                egui::ScrollArea::both().show(ui, |ui| ui.add(egui::Label::new(table).extend()));
            }
            (None, None) => {
                ui.label(format!("solving… {:.1} s", s.started.elapsed().as_secs_f64()));
            }
        }
    }
}

/// Pin sweep (once solved), Unpin sweep, and what is pinned.
fn pin_ui(ui: &mut egui::Ui, c: &Controller, actions: &mut Vec<Action>) {
    let solved = c.sweep.as_ref().is_some_and(|s| s.shared.lock().results.is_some());
    ui.horizontal(|ui| {
        let hint = "show this sweep's outcome maps beside every later sweep's";
        if ui.add_enabled(solved, egui::Button::new("Pin sweep")).on_hover_text(hint).clicked() {
            actions.push(Action::PinSweep);
        }
        if ui.add_enabled(c.pinned_sweep().is_some(), egui::Button::new("Unpin sweep")).clicked() {
            actions.push(Action::UnpinSweep);
        }
    });
    if let Some(p) = c.pinned_sweep() {
        ui.small(format!("pinned: {}", p.name));
    }
}
