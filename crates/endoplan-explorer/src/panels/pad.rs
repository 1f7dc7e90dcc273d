//! The target pad (issue 25.5): a top-down view of the ground (x →, y ↑, one scale for both)
//! drawn with egui's painter, in the single plan's panel. The target point drags in x and y;
//! where the system's output has a heading (the ball's ψ, the unicycle's and the car's θ: the
//! output coordinate its presentation draws as an arrow, `Presentation::heading`) a handle on a
//! circle around the point drags the heading. The pad edits the target's text fields (the one
//! source of truth); while dragging it asks for a preview of each new position, and on release
//! for the full plan.

use endoplan::output::presentation::{self, Presentation, Visit};
use endoplan_core::model::SpeedHooks;
use endoplan_core::systems::SystemKey;
use nalgebra::SVector;
use rerun::external::re_viewer::external::egui::{self, Color32, Pos2, Rect, Sense, Stroke, Vec2};

use crate::controller::Controller;
use crate::panels::interface::Action;

/// The pad's size in points.
pub const PAD_SIZE: Vec2 = egui::vec2(330.0, 150.0);
/// The heading handle's distance from the target point, in points.
pub const HANDLE_RADIUS: f32 = 30.0;
/// The accessible labels of the pad's two handles (the UI tests find them by these).
pub const POINT_LABEL: &str = "target point";
/// See [`POINT_LABEL`].
pub const HEADING_LABEL: &str = "target heading";

/// The pad's mapping between the ground (metres) and the screen (points): the ranges fitted
/// into the rectangle with one scale, y up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadFrame {
    rect: Rect,
    centre: [f64; 2],
    /// Points per metre.
    scale: f64,
}

impl PadFrame {
    /// The frame showing x in `xs` and y in `ys` (each widened by 10 % of the larger span) in
    /// `rect`.
    pub fn new(rect: Rect, xs: (f64, f64), ys: (f64, f64)) -> Self {
        let span = (xs.1 - xs.0).max(ys.1 - ys.0).max(1e-6);
        let (w, h) = ((xs.1 - xs.0) + 0.2 * span, (ys.1 - ys.0) + 0.2 * span);
        let scale = (f64::from(rect.width()) / w).min(f64::from(rect.height()) / h);
        Self { rect, centre: [0.5 * (xs.0 + xs.1), 0.5 * (ys.0 + ys.1)], scale }
    }

    /// The screen point of ground point (x, y).
    pub fn to_screen(&self, x: f64, y: f64) -> Pos2 {
        let c = self.rect.center();
        egui::pos2(c.x + ((x - self.centre[0]) * self.scale) as f32, c.y - ((y - self.centre[1]) * self.scale) as f32)
    }

    /// The ground point of screen point `p` (the inverse of [`Self::to_screen`]).
    pub fn to_ground(&self, p: Pos2) -> [f64; 2] {
        let c = self.rect.center();
        [self.centre[0] + f64::from(p.x - c.x) / self.scale, self.centre[1] - f64::from(p.y - c.y) / self.scale]
    }
}

/// The heading `angle` (rad, from +x towards +y) pointed at from `from` to `to` on the screen,
/// taken within π of `previous`, so that a drag across ±π does not jump by 2π.
pub fn heading_towards(from: Pos2, to: Pos2, previous: f64) -> f64 {
    let raw = f64::from(-(to.y - from.y)).atan2(f64::from(to.x - from.x));
    let tau = std::f64::consts::TAU;
    previous + (raw - previous + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI
}

/// What is being dragged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Grab {
    Point,
    Heading,
}

/// The pad's own state: the drag under way, if any.
#[derive(Debug, Default)]
pub struct Pad {
    grab: Option<Grab>,
    moved: bool,
}

/// What the pad needs of the system: its heading coordinate and q0's ground position.
struct PadInfo(Option<Vec<f64>>);

impl Visit for PadInfo {
    type Output = (Option<usize>, Option<[f64; 2]>);
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static,
    {
        let start =
            self.0.filter(|q| q.len() == N).map(|q| sys.ground_position(&SVector::<f64, N>::from_column_slice(&q)));
        (sys.heading(), start)
    }
}

/// The heading coordinate of `system`'s output (None: it has none, the arm).
pub fn heading_of(system: SystemKey) -> Option<usize> {
    presentation::with_system(system, PadInfo(None)).0
}

impl Pad {
    /// Draws the pad for the controller's fields; a drag edits the target's fields and pushes
    /// [`Action::Preview`] per new position, and [`Action::Plan`] on release.
    pub fn ui(&mut self, ui: &mut egui::Ui, c: &mut Controller, actions: &mut Vec<Action>) {
        let f = &c.fields;
        let q0: Option<Vec<f64>> = f.q0.split(',').map(|v| v.trim().parse().ok()).collect();
        let (heading, start) = presentation::with_system(f.system, PadInfo(q0));
        let number = |i: usize| f.target.get(i).and_then(|t| t.trim().parse::<f64>().ok());
        let (rect, _) = ui.allocate_exact_size(PAD_SIZE, Sense::hover());
        let frame = PadFrame::new(rect, f.target_range(0), f.target_range(1));
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 4.0, Color32::from_gray(28));
        draw_grid(&painter, &frame, rect);
        if let Some([x, y]) = start {
            painter.circle_filled(frame.to_screen(x, y), 4.0, Color32::from_rgb(60, 200, 60));
        }
        let pinned = c.pinned().filter(|r| r.system == f.system).map(|r| r.target.clone());
        if let Some(t) = pinned.filter(|t| t.len() >= 2) {
            painter.circle_stroke(frame.to_screen(t[0], t[1]), 6.0, Stroke::new(1.5, Color32::from_gray(170)));
        }
        let (Some(x), Some(y)) = (number(0), number(1)) else {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "type a number in x and y",
                egui::FontId::proportional(12.0),
                Color32::GRAY,
            );
            return;
        };
        let point = frame.to_screen(x, y);
        let id = ui.id().with("target_pad");
        let point_response = handle(ui, id.with("point"), point, 10.0, POINT_LABEL);
        let heading = heading.and_then(|h| number(h).map(|v| (h, v)));
        let heading_response = heading.map(|(_, psi)| {
            let at = point + HANDLE_RADIUS * egui::vec2(psi.cos() as f32, -(psi.sin() as f32));
            painter.circle_stroke(point, HANDLE_RADIUS, Stroke::new(1.0, Color32::from_gray(90)));
            painter.line_segment([point, at], Stroke::new(2.0, Color32::from_rgb(230, 60, 220)));
            painter.circle_filled(at, 5.0, Color32::from_rgb(250, 180, 245));
            handle(ui, id.with("heading"), at, 8.0, HEADING_LABEL)
        });
        painter.circle_filled(point, 6.0, Color32::from_rgb(230, 60, 220));
        self.drag(ui, c, (&frame, point), (&point_response, heading_response.as_ref(), heading), actions);
    }

    /// Follows the drag of the point or the heading handle: edits the fields, previews each new
    /// position, plans on release.
    fn drag(
        &mut self,
        ui: &egui::Ui,
        c: &mut Controller,
        (frame, point): (&PadFrame, Pos2),
        (point_response, heading_response, heading): (&egui::Response, Option<&egui::Response>, Option<(usize, f64)>),
        actions: &mut Vec<Action>,
    ) {
        if point_response.drag_started() {
            self.grab = Some(Grab::Point);
        } else if heading_response.is_some_and(egui::Response::drag_started) {
            self.grab = Some(Grab::Heading);
        }
        let Some(grab) = self.grab else { return };
        let pointer = ui.ctx().pointer_latest_pos();
        let before = c.fields.target.clone();
        match (grab, pointer, heading) {
            (Grab::Point, Some(p), _) => {
                // A move below the fields' 3 decimals (the press itself) changes nothing.
                let [x, y] = frame.to_ground(p);
                let old = |i: usize| c.fields.target[i].trim().parse::<f64>().ok();
                let moved = |v: f64, i: usize| old(i).is_none_or(|o| (o - v).abs() >= 5e-4);
                if moved(x, 0) || moved(y, 1) {
                    c.fields.target[0] = format!("{x:.3}");
                    c.fields.target[1] = format!("{y:.3}");
                }
            }
            (Grab::Heading, Some(p), Some((h, psi))) => {
                let turned = heading_towards(point, p, psi);
                if (turned - psi).abs() >= 5e-4 {
                    c.fields.target[h] = format!("{turned:.3}");
                }
            }
            _ => {}
        }
        if c.fields.target != before {
            self.moved = true;
            actions.push(Action::Preview);
        }
        let released = point_response.drag_stopped() || heading_response.is_some_and(egui::Response::drag_stopped);
        if released || !ui.ctx().input(|i| i.pointer.primary_down()) {
            if std::mem::take(&mut self.moved) {
                actions.push(Action::Plan);
            }
            self.grab = None;
        }
    }
}

/// A draggable round handle of `radius` at `at`, named `label` for screen readers and tests.
fn handle(ui: &mut egui::Ui, id: egui::Id, at: Pos2, radius: f32, label: &str) -> egui::Response {
    let r = ui.interact(Rect::from_center_size(at, Vec2::splat(2.0 * radius)), id, Sense::drag());
    let label = label.to_string();
    r.widget_info(|| egui::WidgetInfo::labeled(egui::WidgetType::Other, true, &label));
    r.on_hover_cursor(egui::CursorIcon::Grab)
}

/// Grid lines every 0.5 m (the axes brighter) and their labels at whole metres.
fn draw_grid(painter: &egui::Painter, frame: &PadFrame, rect: Rect) {
    let [x0, y1] = frame.to_ground(rect.left_top());
    let [x1, y0] = frame.to_ground(rect.right_bottom());
    let (lo_x, hi_x) = ((x0 / 0.5).ceil() as i64, (x1 / 0.5).floor() as i64);
    let (lo_y, hi_y) = ((y0 / 0.5).ceil() as i64, (y1 / 0.5).floor() as i64);
    let font = egui::FontId::proportional(9.0);
    for i in lo_x..=hi_x {
        let x = 0.5 * i as f64;
        let s = frame.to_screen(x, 0.0).x;
        let gray = if i == 0 { 110 } else { 55 };
        painter.vline(s, rect.y_range(), Stroke::new(1.0, Color32::from_gray(gray)));
        if i % 2 == 0 {
            painter.text(
                egui::pos2(s + 2.0, rect.bottom() - 2.0),
                egui::Align2::LEFT_BOTTOM,
                format!("{x}"),
                font.clone(),
                Color32::GRAY,
            );
        }
    }
    for i in lo_y..=hi_y {
        let y = 0.5 * i as f64;
        let s = frame.to_screen(0.0, y).y;
        let gray = if i == 0 { 110 } else { 55 };
        painter.hline(rect.x_range(), s, Stroke::new(1.0, Color32::from_gray(gray)));
        if i % 2 == 0 && i != 0 {
            painter.text(
                egui::pos2(rect.left() + 2.0, s - 1.0),
                egui::Align2::LEFT_BOTTOM,
                format!("{y}"),
                font.clone(),
                Color32::GRAY,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_maps_the_ground_to_the_screen_and_back_with_y_up_and_one_scale() {
        let rect = Rect::from_min_size(egui::pos2(10.0, 20.0), PAD_SIZE);
        let f = PadFrame::new(rect, (0.0, 2.0), (0.0, 2.0));
        let (a, b) = (f.to_screen(0.0, 0.0), f.to_screen(1.0, 1.0));
        assert!(b.x > a.x && b.y < a.y, "x right, y up: {a:?} {b:?}");
        assert!(((b.x - a.x) - (a.y - b.y)).abs() < 1e-3, "one scale for x and y");
        for p in [[0.3, 1.7], [-0.2, 2.1], [1.0, 1.0]] {
            let back = f.to_ground(f.to_screen(p[0], p[1]));
            assert!((back[0] - p[0]).abs() < 1e-5 && (back[1] - p[1]).abs() < 1e-5, "{p:?} → {back:?}");
        }
        // The whole box and its margin fit inside the rectangle.
        for (x, y) in [(-0.2, -0.2), (2.2, 2.2)] {
            assert!(rect.expand(0.01).contains(f.to_screen(x, y)), "({x}, {y})");
        }
    }

    #[test]
    fn the_heading_points_from_the_point_to_the_pointer_without_jumps() {
        let o = egui::pos2(100.0, 100.0);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(heading_towards(o, o + egui::vec2(10.0, 0.0), 0.0), 0.0));
        assert!(
            close(heading_towards(o, o + egui::vec2(0.0, -10.0), 0.0), std::f64::consts::FRAC_PI_2),
            "screen up is +y"
        );
        // Just below the −x axis (atan2 gives about −π + 0.01) from 3.1: the same direction
        // taken near 3.1 (π + 0.01), not −3.13.
        let left_below = o + egui::vec2(-10.0, 0.1);
        let h = heading_towards(o, left_below, 3.1);
        let raw = (-0.1f64).atan2(-10.0);
        assert!((h - (raw + std::f64::consts::TAU)).abs() < 1e-5, "{h} against {raw}");
    }

    #[test]
    fn the_systems_with_a_heading_are_those_whose_output_has_an_angle() {
        for key in SystemKey::ALL {
            let output = endoplan_core::systems::registry::info(*key).output;
            let angle = output.iter().position(|n| *n == "ψ" || *n == "θ");
            assert_eq!(heading_of(*key), angle, "{key}: output {output:?}");
        }
    }
}
