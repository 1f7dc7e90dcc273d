//! The single plan's keyboard shortcuts, while the pointer is over the control panel: Enter
//! plans, Esc stops, the arrow keys move the target's x and y by [`NUDGE`] (not while a text
//! field has the keyboard: there they move its cursor). Elsewhere the keys stay the viewer's
//! (its arrow keys step the time cursor, Esc clears the selection).
//!
//! The viewer takes the arrow keys at the start of each frame, before any panel is drawn, so
//! the keys are taken from the frame's input by a hook that runs before the viewer's
//! ([`install`], called before the viewer is created) and handed to the panel ([`take`]).

use std::sync::Arc;

use rerun::external::re_viewer::external::egui::{self, Key, Modifiers};

/// The step of one arrow key press: the target's x or y moves by this much (in the system's
/// output units: metres for the ball's contact point, the car's and the unicycle's position,
/// the arm's end effector).
pub const NUDGE: f64 = 0.05;

/// What a key asks of the single plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shortcut {
    /// Enter: start a plan of the fields.
    Plan,
    /// Esc: cancel the running plan.
    Stop,
    /// An arrow key: move the target's (x, y) by this many steps of [`NUDGE`] each way.
    Nudge(i32, i32),
}

/// Where the control panel was on the last frame (set by the window).
fn panel_rect_id() -> egui::Id {
    egui::Id::new("endoplan_panel_rect")
}

/// The shortcuts taken from this frame's input.
fn taken_id() -> egui::Id {
    egui::Id::new("endoplan_shortcuts")
}

/// Registers the hook that takes the shortcuts from each frame's input; call it before the
/// viewer is created, so that it runs before the viewer's own hook.
pub fn install(ctx: &egui::Context) {
    ctx.on_begin_pass("endoplan-shortcuts", Arc::new(|ui: &mut egui::Ui| take_keys(ui.ctx())));
}

/// Notes where the single plan's panel is (the shortcuts act while the pointer is over it);
/// `None` while another tab is shown (no shortcuts).
pub fn set_panel_rect(ctx: &egui::Context, rect: Option<egui::Rect>) {
    ctx.data_mut(|d| d.insert_temp(panel_rect_id(), rect));
}

/// The shortcuts of this frame (each handed out once).
pub fn take(ctx: &egui::Context) -> Vec<Shortcut> {
    ctx.data_mut(|d| d.remove_temp::<Vec<Shortcut>>(taken_id())).unwrap_or_default()
}

/// The hook: with the pointer over the panel, consumes Enter, Esc and (unless a text field has
/// the keyboard) the arrow keys, and keeps what they ask for.
fn take_keys(ctx: &egui::Context) {
    let panel = ctx.data(|d| d.get_temp::<Option<egui::Rect>>(panel_rect_id())).flatten();
    let over = panel.zip(ctx.pointer_hover_pos()).is_some_and(|(r, p)| r.contains(p));
    let mut taken = Vec::new();
    if over {
        let typing = ctx.text_edit_focused();
        ctx.input_mut(|i| {
            if i.consume_key(Modifiers::NONE, Key::Enter) {
                taken.push(Shortcut::Plan);
            }
            if i.consume_key(Modifiers::NONE, Key::Escape) {
                taken.push(Shortcut::Stop);
            }
            if !typing {
                let mut count = |key| i32::try_from(i.count_and_consume_key(Modifiers::NONE, key)).unwrap_or(i32::MAX);
                let dx = count(Key::ArrowRight).saturating_sub(count(Key::ArrowLeft));
                let dy = count(Key::ArrowUp).saturating_sub(count(Key::ArrowDown));
                if (dx, dy) != (0, 0) {
                    taken.push(Shortcut::Nudge(dx, dy));
                }
            }
        });
    }
    ctx.data_mut(|d| d.insert_temp(taken_id(), taken));
}
