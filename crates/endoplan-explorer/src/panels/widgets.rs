//! The panels' widgets: labelled text fields (red with their error), pairs of short fields,
//! choices.

use rerun::external::re_viewer::external::egui;

use crate::fields::{Field, FieldErrors};

/// Red text for a field's error.
pub fn error_label(ui: &mut egui::Ui, errors: &FieldErrors, field: Field) {
    if let Some(m) = errors.get(&field) {
        error_text(ui, m);
    }
}

/// A message in red.
pub fn error_text(ui: &mut egui::Ui, message: &str) {
    ui.label(egui::RichText::new(message).color(ui.visuals().error_fg_color));
}

/// One labelled text field (the label names it for screen readers and tests), red when bad.
pub fn field(ui: &mut egui::Ui, label: &str, value: &mut String, errors: &FieldErrors, which: Field) {
    ui.horizontal(|ui| {
        let l = ui.add_sized([92.0, 18.0], egui::Label::new(label));
        text_edit(ui, l.id, value, errors.contains_key(&which), 230.0);
    });
    error_label(ui, errors, which);
}

/// A labelled text field without an error of its own (a file name).
pub fn plain_field(ui: &mut egui::Ui, label: &str, value: &mut String, width: f32) {
    let l = ui.add_sized([92.0, 18.0], egui::Label::new(label));
    text_edit(ui, l.id, value, false, width);
}

/// A text edit named by the label `label_id`, red when `bad`.
pub fn text_edit(ui: &mut egui::Ui, label_id: egui::Id, value: &mut String, bad: bool, width: f32) {
    let mut edit = egui::TextEdit::singleline(value).desired_width(width);
    if bad {
        edit = edit.text_color(ui.visuals().error_fg_color);
    }
    ui.add(edit).labelled_by(label_id);
}

/// Pairs of short labelled fields side by side (label, field, label, field per row).
pub fn field_pairs(ui: &mut egui::Ui, id: &str, fields: Vec<(&str, &mut String, Field)>, errors: &FieldErrors) {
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
pub fn choice<T: PartialEq + Copy>(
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
