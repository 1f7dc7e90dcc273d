//! The single plan's panel: the presets, one widget per single-run CLI flag, the buttons, the
//! plan's status, the results table with the preset's expectations beside it. Plan files,
//! commands, export and history are the next tab's ([`super::round_trip`]).

use endoplan_core::config::{ParamId, Request, RunName};
use endoplan_core::method::planner::{DcVariant, PinvVariant};
use endoplan_core::systems::{registry, SystemKey};
use rerun::external::re_viewer::external::egui;

use crate::controller::presets::Preset;
use crate::controller::Controller;
use crate::fields::{label, run_choices, Field, FieldErrors, Fields, RUN_SLOTS};
use crate::panels::interface::{Action, Panel, View};
use crate::panels::pad::Pad;
use crate::panels::round_trip::notes_ui;
use crate::panels::shortcuts::{self, Shortcut, NUDGE};
use crate::panels::widgets::{choice, error_label, field, field_pairs, text_edit};
use crate::worker::Row;

/// The results table's header (the UI test finds the table by it).
pub const TABLE_HEADER: [&str; 6] = ["run", "status", "iter", "‖e‖", "crossings", "min margin"];

/// The start of the line that names the fields without effect ([`inert_ui`]; the UI test finds
/// it by this).
pub const INERT_PREFIX: &str = "no effect with these runs: ";

/// The single plan's panel (its target pad's drag state).
#[derive(Debug, Default)]
pub struct SinglePlan {
    pad: Pad,
}

impl Panel for SinglePlan {
    /// Presets, fields, buttons, plan status, results table, history, notes.
    fn ui(&mut self, ui: &mut egui::Ui, c: &mut Controller, view: &View<'_>, actions: &mut Vec<Action>) {
        presets_ui(ui, c, actions);
        let pad = egui::CollapsingHeader::new("target pad").default_open(true).show(ui, |ui| self.pad.ui(ui, c, actions));
        pad.header_response.on_hover_text("drag the point (x, y) or the handle (heading): previews, then plans on release");
        let check = c.fields.check();
        let errors = check.as_ref().err().cloned().unwrap_or_default();
        egui::ScrollArea::vertical().id_salt("fields").max_height(ui.available_height() * 0.55).show(ui, |ui| {
            problem_ui(&mut c.fields, ui, &errors);
            ui.separator();
            runs_ui(&mut c.fields, ui, &errors);
            ui.separator();
            settings_ui(&mut c.fields, ui, &errors);
        });
        if let Ok(checked) = &check {
            inert_ui(ui, &checked.request);
        }
        ui.separator();
        ui.checkbox(&mut c.replan_on_pick, "re-plan on a click on the ground");
        ui.checkbox(&mut c.live, "re-plan on change (live)");
        buttons_ui(c, ui, check.is_ok(), actions);
        pin_ui(c, ui, actions);
        shortcuts_ui(c, ui, check.is_ok(), actions);
        status_ui(c, ui);
        ui.separator();
        let rows = c.rows();
        results_table(ui, &rows);
        verdicts_ui(ui, c, &rows);
        ui.separator();
        frames_ui(c, view, ui);
        if let Some(p) = view.last_pick {
            let at = p.position.map_or_else(|| "no position".to_string(), |[x, y, z]| format!("({x:.3}, {y:.3}, {z:.3})"));
            ui.small(format!("last click: {} at {at}", p.what));
        }
        notes_ui(ui, c);
    }
}

/// The preset choice: applying one sets the fields (and its expectation for the table).
fn presets_ui(ui: &mut egui::Ui, c: &Controller, actions: &mut Vec<Action>) {
    let shown = c.preset.map_or_else(|| "—".to_string(), Preset::label);
    egui::ComboBox::from_label("preset").selected_text(shown).width(240.0).show_ui(ui, |ui| {
        for p in Preset::all() {
            if ui.selectable_label(c.preset == Some(p), p.label()).clicked() {
                actions.push(Action::Preset(p));
            }
        }
    });
}

/// The preset's expectations beside the live result, while the shown plan is the preset's.
fn verdicts_ui(ui: &mut egui::Ui, c: &Controller, rows: &[Row]) {
    let Some(preset) = c.preset else { return };
    let preset_name = preset.fields().check().ok().map(|p| p.name);
    if preset_name.is_none() || preset_name != c.plan.as_ref().map(|p| p.name.clone()) {
        return;
    }
    for v in preset.verdicts(rows) {
        let text = egui::RichText::new(v).small();
        ui.add(egui::Label::new(text).wrap());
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

/// The fields whose values change nothing with these runs ([`Request::inert`]), as the CLI's
/// notes: "no effect with these runs: kappa κ, pinv metric".
fn inert_ui(ui: &mut egui::Ui, request: &Request) {
    let inert: Vec<&str> = request.inert().into_iter().map(label).collect();
    if !inert.is_empty() {
        let hint = "κ acts only on guarded runs; the pinv metric and the dc form only on the runs named pinv and dc";
        ui.small(format!("{INERT_PREFIX}{}", inert.join(", "))).on_hover_text(hint);
    }
}

/// The keyboard shortcuts of this frame ([`shortcuts`]): Enter plans (as Plan: not while a
/// field is bad), Esc stops, the arrow keys move the target.
fn shortcuts_ui(c: &mut Controller, ui: &egui::Ui, valid: bool, actions: &mut Vec<Action>) {
    for s in shortcuts::take(ui.ctx()) {
        match s {
            Shortcut::Plan if valid => actions.push(Action::Plan),
            Shortcut::Plan => {}
            Shortcut::Stop => actions.push(Action::Stop),
            Shortcut::Nudge(dx, dy) => c.nudge_target(f64::from(dx) * NUDGE, f64::from(dy) * NUDGE),
        }
    }
}

/// Plan (disabled while a field is bad), Stop, Save .rrd…, Reset.
fn buttons_ui(c: &Controller, ui: &mut egui::Ui, valid: bool, actions: &mut Vec<Action>) {
    let planning = c.is_planning();
    ui.horizontal(|ui| {
        if ui.add_enabled(valid, egui::Button::new("Plan")).clicked() {
            actions.push(Action::Plan);
        }
        if ui.add_enabled(planning, egui::Button::new("Stop")).clicked() {
            actions.push(Action::Stop);
        }
        let store = c.store_id();
        let save = ui.add_enabled(store.is_some() && !planning, egui::Button::new("Save .rrd…"));
        if let (true, Some(id)) = (save.on_hover_text("save the shown plan's recording").clicked(), store) {
            actions.push(Action::SaveRecording(id));
        }
        if ui.button("Reset").on_hover_text("every field back to the CLI's defaults").clicked() {
            actions.push(Action::Reset);
        }
    });
}

/// Pin as reference (once the table's plan has ended), Unpin, and what is pinned.
fn pin_ui(c: &Controller, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
    let ended = c.plan.as_ref().is_some_and(|p| p.shared.lock().export.is_some());
    ui.horizontal(|ui| {
        let hint = "show this plan's final paths and its ‖e‖ and margin beside every later plan";
        if ui.add_enabled(ended, egui::Button::new("Pin as reference")).on_hover_text(hint).clicked() {
            actions.push(Action::Pin);
        }
        if ui.add_enabled(c.pinned().is_some(), egui::Button::new("Unpin")).clicked() {
            actions.push(Action::Unpin);
        }
    });
    if let Some(r) = c.pinned() {
        ui.small(format!("pinned: {}", r.name));
    }
}

fn status_ui(c: &Controller, ui: &mut egui::Ui) {
    let Some(p) = &c.plan else {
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

fn frames_ui(c: &Controller, view: &View<'_>, ui: &mut egui::Ui) {
    let (planning, idle) = view.stats.summaries();
    if let Some(s) = planning {
        ui.small(format!("UI frame while planning: {s}"));
    }
    if let Some(s) = idle {
        ui.small(format!("UI frame idle: {s}"));
    }
    if let Some(l) = c.live_latencies.last() {
        ui.small(format!("live: change → plan finished {:.0} ms", l.as_secs_f64() * 1e3));
    }
    if let Some(p) = c.preview_shared() {
        let s = p.lock();
        if let Some(t) = s.total_times.last() {
            let ms = t.as_secs_f64() * 1e3;
            ui.small(format!("preview: {} shown, {} cancelled; last {ms:.0} ms", s.finished, s.cancelled));
        }
    }
}
