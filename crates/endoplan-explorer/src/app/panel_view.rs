//! The control panel's widgets: one per single-run CLI flag, the buttons, the results table.

use endoplan_core::config::{ParamId, RunName};
use endoplan_core::method::planner::{DcVariant, PinvVariant};
use endoplan_core::systems::{registry, SystemKey};
use rerun::external::re_viewer::external::egui;

use super::{ExplorerApp, Tab};
use crate::fields::{label, run_choices, Field, FieldErrors, Fields, RUN_SLOTS};
use crate::worker::Row;

/// The results table's header (the UI test finds the table by it).
pub const TABLE_HEADER: [&str; 6] = ["run", "status", "iter", "‖e‖", "crossings", "min margin"];

/// Red text for a field's error.
fn error_label(ui: &mut egui::Ui, errors: &FieldErrors, field: Field) {
    if let Some(m) = errors.get(&field) {
        ui.label(egui::RichText::new(m).color(ui.visuals().error_fg_color));
    }
}

/// One labelled text field (the label names it for screen readers and tests), red when bad.
fn field(ui: &mut egui::Ui, label: &str, value: &mut String, errors: &FieldErrors, which: Field) {
    ui.horizontal(|ui| {
        let l = ui.add_sized([92.0, 18.0], egui::Label::new(label));
        text_edit(ui, l.id, value, errors.contains_key(&which), 230.0);
    });
    error_label(ui, errors, which);
}

/// A text edit named by the label `label_id`, red when `bad`.
fn text_edit(ui: &mut egui::Ui, label_id: egui::Id, value: &mut String, bad: bool, width: f32) {
    let mut edit = egui::TextEdit::singleline(value).desired_width(width);
    if bad {
        edit = edit.text_color(ui.visuals().error_fg_color);
    }
    ui.add(edit).labelled_by(label_id);
}

/// Pairs of short labelled fields side by side (label, field, label, field per row).
fn field_pairs(ui: &mut egui::Ui, id: &str, fields: Vec<(&str, &mut String, Field)>, errors: &FieldErrors) {
    let which: Vec<Field> = fields.iter().map(|f| f.2).collect();
    egui::Grid::new(id).num_columns(4).spacing([6.0, 4.0]).show(ui, |ui| {
        for (i, (label, value, f)) in fields.into_iter().enumerate() {
            let l = ui.label(label);
            text_edit(ui, l.id, value, errors.contains_key(&f), 88.0);
            if i % 2 == 1 {
                ui.end_row();
            }
        }
    });
    for f in which {
        error_label(ui, errors, f);
    }
}

/// A combo box of `choices` (shown by `name`) for `value`.
fn choice<T: PartialEq + Copy>(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut T,
    choices: &[T],
    name: impl Fn(T) -> String,
) {
    egui::ComboBox::from_label(label).selected_text(name(*value)).show_ui(ui, |ui| {
        for &c in choices {
            ui.selectable_value(value, c, name(c));
        }
    });
}

/// The panel: fields, buttons, plan status, results table, notes.
pub fn panel_ui(app: &mut ExplorerApp, ui: &mut egui::Ui) {
    ui.add_space(6.0);
    ui.heading("endoplan explorer");
    ui.horizontal(|ui| {
        ui.selectable_value(&mut app.tab, Tab::Plan, "single plan");
        ui.selectable_value(&mut app.tab, Tab::Sweep, "sweep");
    });
    if app.tab == Tab::Sweep {
        sweep_ui(app, ui);
        return;
    }
    let check = app.controller.fields.check();
    let errors = check.as_ref().err().cloned().unwrap_or_default();
    egui::ScrollArea::vertical().max_height(ui.available_height() * 0.66).show(ui, |ui| {
        problem_ui(&mut app.controller.fields, ui, &errors);
        ui.separator();
        runs_ui(&mut app.controller.fields, ui, &errors);
        ui.separator();
        settings_ui(&mut app.controller.fields, ui, &errors);
    });
    ui.separator();
    ui.checkbox(&mut app.controller.replan_on_pick, "re-plan on a click on the ground");
    ui.checkbox(&mut app.controller.live, "re-plan on change (live)");
    buttons_ui(app, ui, check.is_ok());
    status_ui(app, ui);
    ui.separator();
    results_table(ui, &app.rows());
    ui.separator();
    frames_ui(app, ui);
    if let Some(p) = app.picked.last() {
        let at = p.position.map_or_else(|| "no position".to_string(), |[x, y, z]| format!("({x:.3}, {y:.3}, {z:.3})"));
        ui.small(format!("last click: {} at {at}", p.what));
    }
    for n in app.controller.notes.iter().rev().take(4) {
        ui.small(n);
    }
}

/// System, target (field + slider per output coordinate), q0, T.
fn problem_ui(f: &mut Fields, ui: &mut egui::Ui, errors: &FieldErrors) {
    let mut system = f.system;
    choice(ui, label(ParamId::System), &mut system, SystemKey::ALL, |k| k.as_str().to_string());
    if system != f.system {
        *f = f.with_system(system);
    }
    let names = registry::info(f.system).output;
    for i in 0..f.target.len() {
        let label = format!("target {}", names.get(i).copied().unwrap_or("?"));
        ui.horizontal(|ui| {
            let l = ui.add_sized([92.0, 18.0], egui::Label::new(&label));
            text_edit(ui, l.id, &mut f.target[i], errors.contains_key(&Field::Target(i)), 70.0);
            if let Ok(mut v) = f.target[i].trim().parse::<f64>() {
                let (lo, hi) = f.target_range(i);
                let slider = egui::Slider::new(&mut v, lo..=hi).clamping(egui::SliderClamping::Never).show_value(false);
                let hint = format!("{label} in the sweep box [{lo:.2}, {hi:.2}]");
                if ui.add_sized([150.0, 18.0], slider).on_hover_text(hint).changed() {
                    f.target[i] = format!("{v:.3}");
                }
            }
        });
        error_label(ui, errors, Field::Target(i));
    }
    field(ui, label(ParamId::Q0), &mut f.q0, errors, Field::Q0);
    field(ui, label(ParamId::Horizon), &mut f.horizon, errors, Field::Horizon);
}

/// The runs: up to four inverses, each with or without the guard, and the variants.
fn runs_ui(f: &mut Fields, ui: &mut egui::Ui, errors: &FieldErrors) {
    let names = run_choices();
    for i in 0..RUN_SLOTS {
        ui.horizontal(|ui| {
            let slot = &mut f.runs[i];
            choice(ui, &format!("{} {}", label(ParamId::Algorithm), i + 1), &mut slot.name, &names, |n| {
                n.map_or("—", RunName::as_str).to_string()
            });
            ui.add_enabled(slot.name.is_some(), egui::Checkbox::new(&mut slot.guard, "+guard"));
        });
    }
    error_label(ui, errors, Field::Runs);
    ui.checkbox(&mut f.pole_guard, format!("{} (--pole-guard on)", label(ParamId::PoleGuard)));
    choice(ui, label(ParamId::Pinv), &mut f.pinv, &PinvVariant::all(), |v| v.to_string());
    choice(ui, label(ParamId::Dc), &mut f.dc, &DcVariant::all(), |v| v.to_string());
}

/// The algorithm's settings: the declaration's labels, in pairs, then the long fields.
fn settings_ui(f: &mut Fields, ui: &mut egui::Ui, errors: &FieldErrors) {
    use ParamId::{Damping, Gamma, Harmonics, Lambda0, MaxIter, PoleKappa, Steps, ThetaStep, Tol};
    let pairs = vec![
        (label(Harmonics), &mut f.harmonics, Field::of_param(Harmonics)),
        (label(Steps), &mut f.steps, Field::of_param(Steps)),
        (label(Gamma), &mut f.gamma, Field::of_param(Gamma)),
        (label(Tol), &mut f.tol, Field::of_param(Tol)),
        (label(MaxIter), &mut f.max_iter, Field::of_param(MaxIter)),
        (label(PoleKappa), &mut f.kappa, Field::of_param(PoleKappa)),
    ];
    field_pairs(ui, "settings", pairs, errors);
    for id in [Damping, ThetaStep, Lambda0] {
        if let Some(text) = f.text_mut(id) {
            field(ui, label(id), text, errors, Field::of_param(id));
        }
    }
    ui.checkbox(&mut f.check_resolution, format!("{} (--check-resolution)", label(ParamId::CheckResolution)));
    field(ui, "record-every", &mut f.record_every, errors, Field::RecordEvery);
}

/// Plan (disabled while a field is bad), Stop, Save .rrd…, Reset.
fn buttons_ui(app: &mut ExplorerApp, ui: &mut egui::Ui, valid: bool) {
    let planning = app.is_planning();
    ui.horizontal(|ui| {
        if ui.add_enabled(valid, egui::Button::new("Plan")).clicked() {
            let _ = app.start_plan();
        }
        if ui.add_enabled(planning, egui::Button::new("Stop")).clicked() {
            app.stop();
        }
        let store = app.controller.plan.as_ref().and_then(|p| p.shared.lock().store_id.clone());
        let save = ui.add_enabled(store.is_some() && !planning, egui::Button::new("Save .rrd…"));
        if let (true, Some(id)) = (save.on_hover_text("save the shown plan's recording").clicked(), store) {
            app.save_plan(id);
        }
        if ui.button("Reset").on_hover_text("every field back to the CLI's defaults").clicked() {
            app.controller.fields = Fields::default();
        }
    });
}

fn status_ui(app: &ExplorerApp, ui: &mut egui::Ui) {
    let Some(p) = &app.controller.plan else {
        ui.label("no plan yet");
        return;
    };
    ui.small(&p.name);
    let error = p.shared.lock().error.clone();
    match (p.duration(), error) {
        (_, Some(e)) => {
            ui.label(egui::RichText::new(e).color(ui.visuals().error_fg_color));
        }
        (Some(d), None) => {
            ui.label(format!("plan done in {:.3} s", d.as_secs_f64()));
        }
        (None, None) => {
            ui.label(format!("planning… {:.1} s", p.started.elapsed().as_secs_f64()));
        }
    }
}

/// The table: one row per run (status, iteration, ‖e‖, crossings, min margin).
fn results_table(ui: &mut egui::Ui, rows: &[Row]) {
    egui::Grid::new("results").striped(true).num_columns(6).show(ui, |ui| {
        for h in TABLE_HEADER {
            ui.strong(h);
        }
        ui.end_row();
        for r in rows {
            ui.label(&r.run);
            ui.label(&r.status);
            ui.label(r.iteration.to_string());
            ui.label(format!("{:.3e}", r.error_norm));
            ui.label(r.crossings.to_string());
            ui.label(r.min_margin.map_or_else(|| "–".into(), |m| format!("{m:.1e}")));
            ui.end_row();
        }
    });
}

fn frames_ui(app: &ExplorerApp, ui: &mut egui::Ui) {
    let (planning, idle) = app.stats.summaries();
    if let Some(s) = planning {
        ui.small(format!("UI frame while planning: {s}"));
    }
    if let Some(s) = idle {
        ui.small(format!("UI frame idle: {s}"));
    }
    if let Some(l) = app.controller.live_latencies.last() {
        ui.small(format!("live: change → plan finished {:.0} ms", l.as_secs_f64() * 1e3));
    }
}

/// The sweep tab: grid, random targets, box, Run/Stop, the outcome and its summary.
fn sweep_ui(app: &mut ExplorerApp, ui: &mut egui::Ui) {
    ui.label(format!(
        "a sweep of the single plan's problem ({}, runs {})",
        app.controller.fields.system,
        app.controller.fields.run_list()
    ));
    let no_errors = FieldErrors::new();
    field(ui, "grid", &mut app.sweep_fields.grid, &no_errors, Field::Runs);
    field(ui, "random", &mut app.sweep_fields.random, &no_errors, Field::Runs);
    field(ui, "box", &mut app.sweep_fields.random_box, &no_errors, Field::Runs);
    let base = app.controller.fields.check().map_err(|_| "fix the single plan's red fields first".to_string());
    let request = base.and_then(|c| app.sweep_fields.request(&c.request));
    if let Err(e) = &request {
        ui.label(egui::RichText::new(e).color(ui.visuals().error_fg_color));
    }
    let sweeping = app.is_sweeping();
    ui.horizontal(|ui| {
        if ui.add_enabled(request.is_ok(), egui::Button::new("Run sweep")).clicked() {
            if let Err(e) = app.start_sweep() {
                app.controller.notes.push(e);
            }
        }
        if ui.add_enabled(sweeping, egui::Button::new("Stop sweep")).clicked() {
            if let Some(s) = &app.sweep {
                s.stop();
            }
        }
    });
    ui.small("click a target in a map to open it as a single plan");
    let Some(s) = &app.sweep else { return };
    ui.small(&s.name);
    let shared = s.shared.lock();
    match (&shared.results, &shared.error) {
        (_, Some(e)) => {
            ui.label(egui::RichText::new(e).color(ui.visuals().error_fg_color));
        }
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
