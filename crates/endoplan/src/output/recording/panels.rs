//! The Fig. 2 curve panels of one iteration, drawn as 2D line strips in one `Spatial2DView` per
//! run: four panels in one row (one or two runs) or a 2 × 2 grid (three or four runs, whose
//! columns are narrow) — q1, q2 | q4 | q5 | u1, u2 against t — each scaled to the
//! values of its own iteration, with a frame, horizontal grid lines at round values labelled on
//! the left, vertical grid lines at t = 0, T/2, T labelled below, and its title above the frame
//! (clear of the data). The q4 panel always includes 0 and marks every multiple of π in range
//! (the ball's poles: 2kπ North, (2k+1)π South, labelled by the watched set's kinds). Rerun's 2D views point y down, so the stored y
//! coordinates are flipped panel coordinates, not the raw values.

use rerun::components::{LineStrip2D, Position2D, Radius, ShowLabels, Text};
use rerun::{Color, LineStrips2D, Points2D};

use super::gather::Row;
use super::simplify::{simplify_curve, CURVE_TOLERANCE};
use super::stream::Stream;

/// Width of a curve panel (t over [0, T]) in 2D view units.
pub const PANEL_W: f32 = 1.5;
/// Height of a curve panel.
pub const PANEL_H: f32 = 0.8;
/// Horizontal gap between panels (room for the value labels).
pub const GAP_X: f32 = 0.55;
/// The viewer draws a 2D label below its point: half a label's height, to centre tick labels.
const LABEL_DY: f32 = 0.09;
/// Vertical gap between panels (room for the t labels and the next title).
pub const GAP_Y: f32 = 0.75;

/// Panel slots of a run (the system's state panels from slot 0, the controls in the last).
pub const SLOTS: usize = 4;
/// Entity names of state curves.
pub const Q_NAMES: [&str; 9] = ["q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9"];
/// Entity names of control curves.
pub const U_NAMES: [&str; 6] = ["u1", "u2", "u3", "u4", "u5", "u6"];

/// Panels per row for a session of `runs` runs side by side.
pub fn columns_for(runs: usize) -> usize {
    if runs <= 2 {
        4
    } else {
        2
    }
}

/// The 2D bounds `[x0, y0, x1, y1]` that show all four panels, `cols` per row, with their labels.
pub fn bounds(cols: usize) -> [f32; 4] {
    let cols = cols.clamp(1, 4);
    let rows = 4usize.div_ceil(cols);
    let w = cols as f32 * PANEL_W + (cols - 1) as f32 * GAP_X;
    let h = rows as f32 * PANEL_H + (rows - 1) as f32 * GAP_Y;
    [-0.4, -0.45, w + 0.35, h + 0.4]
}

/// One panel: its entity base, slot (0..4, row-major), title, and curves (name, colour, values).
pub struct Panel<'a> {
    /// Entity path of the panel's curves (`/ALG/curves/q4`, …: `{base}/{name}`).
    pub base: String,
    /// Name of the frame entity (`{base}/frame/{frame}`).
    pub frame: &'a str,
    /// Position in the grid, row-major.
    pub slot: usize,
    /// Panels per row.
    pub cols: usize,
    /// The title above the frame.
    pub title: String,
    /// Whether to mark the multiples of π (and always include 0).
    pub marks_pi: bool,
    /// The labels of the even and the odd multiples of π (the ball's "N" and "S").
    pub pi_labels: [&'a str; 2],
    /// The curves: name, colour, and the values at the samples drawn (`idx` of [`log_panel`];
    /// NaN where a curve has no sample).
    pub curves: Vec<(&'a str, Color, Vec<f64>)>,
}

/// Round tick values covering [lo, hi], about `n` of them.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return Vec::new();
    }
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// A compact tick label.
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.0e}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The multiples of π in [lo, hi] with their labels, `kinds[0]` for the even and `kinds[1]` for
/// the odd ones (the ball's "N 0", "S π", "S −π", "N 2π", …).
pub fn pi_lines(lo: f64, hi: f64, kinds: [&str; 2]) -> Vec<(f64, String)> {
    let (a, b) = ((lo / std::f64::consts::PI).ceil() as i64, (hi / std::f64::consts::PI).floor() as i64);
    if b - a > 12 {
        return Vec::new();
    }
    (a..=b)
        .map(|k| {
            let kind = if k % 2 == 0 { kinds[0] } else { kinds[1] };
            let text = match k {
                0 => "0".to_string(),
                1 => "π".to_string(),
                -1 => "−π".to_string(),
                k if k < 0 => format!("−{}π", -k),
                k => format!("{k}π"),
            };
            (k as f64 * std::f64::consts::PI, format!("{kind} {text}"))
        })
        .collect()
}

/// The value range [lo, hi] of a panel's finite values, padded by 5 %.
fn range(panel: &Panel<'_>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, _, v) in &panel.curves {
        for x in v.iter().filter(|x| x.is_finite()) {
            lo = lo.min(*x);
            hi = hi.max(*x);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    if panel.marks_pi {
        (lo, hi) = (lo.min(0.0), hi.max(0.0));
    }
    if hi - lo < 1e-9 {
        (lo, hi) = (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Logs one panel of the current iteration (`dt`: sample spacing, `horizon`: T, `idx`: the
/// samples drawn, whose values the panel's curves hold); each curve is simplified at [`CURVE_TOLERANCE`].
pub fn log_panel(out: &mut Stream, panel: &Panel<'_>, dt: f64, horizon: f64, idx: &[usize]) {
    let cols = panel.cols.max(1);
    let x0 = (panel.slot % cols) as f32 * (PANEL_W + GAP_X);
    let y0 = (panel.slot / cols) as f32 * (PANEL_H + GAP_Y);
    let (lo, hi) = range(panel);
    let to_y = |v: f64| y0 + ((hi - v) / (hi - lo)) as f32 * PANEL_H;
    let to_x = |t: f64| x0 + (t / horizon) as f32 * PANEL_W;
    for (name, color, v) in &panel.curves {
        let mut pts: Vec<[f32; 2]> = Vec::with_capacity(idx.len());
        pts.extend(idx.iter().zip(v).filter(|(_, x)| x.is_finite()).map(|(&j, &x)| [to_x(j as f64 * dt), to_y(x)]));
        let pts = simplify_curve(pts, CURVE_TOLERANCE);
        out.send(
            Row::new(format!("{}/{name}", panel.base))
                .with_strips::<LineStrip2D, 2>(LineStrips2D::descriptor_strips(), &[pts])
                .with(LineStrips2D::descriptor_colors(), vec![*color])
                .with(LineStrips2D::descriptor_radii(), vec![Radius::new_ui_points(1.5)]),
        );
    }
    let (x1, y1) = (x0 + PANEL_W, y0 + PANEL_H);
    let grey = Color::from_rgb(150, 150, 150);
    let faint = Color::from_rgb(70, 70, 70);
    let pi_color = Color::from_rgb(220, 60, 60);
    let mut grid = Vec::new();
    let mut grid_colors = Vec::new();
    let mut labels: Vec<(String, [f32; 2], Color)> = Vec::new();
    for v in nice_ticks(lo, hi, 4) {
        grid.push(vec![[x0, to_y(v)], [x1, to_y(v)]]);
        grid_colors.push(faint);
        labels.push((tick_label(v), [x0 - 0.16, to_y(v) - LABEL_DY], grey));
    }
    for (f, text) in [(0.0, "0".to_string()), (0.5, format!("{}", horizon / 2.0)), (1.0, format!("t = {horizon} s"))] {
        let x = x0 + f * PANEL_W;
        grid.push(vec![[x, y0], [x, y1]]);
        grid_colors.push(faint);
        labels.push((text, [x, y1 + 0.02], grey));
    }
    if panel.marks_pi {
        for (v, text) in pi_lines(lo, hi, panel.pi_labels) {
            grid.push(vec![[x0, to_y(v)], [x1, to_y(v)]]);
            grid_colors.push(pi_color);
            labels.push((text, [x1 + 0.16, to_y(v) - LABEL_DY], pi_color));
        }
    }
    grid.push(vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]);
    grid_colors.push(grey);
    out.send(
        Row::new(format!("{}/frame/{}", panel.base, panel.frame))
            .with_strips::<LineStrip2D, 2>(LineStrips2D::descriptor_strips(), &grid)
            .with(LineStrips2D::descriptor_colors(), grid_colors)
            .with(LineStrips2D::descriptor_radii(), vec![Radius::new_ui_points(0.5)]),
    );
    labels.push((panel.title.clone(), [x0 + 0.5 * PANEL_W, y0 - 0.3], Color::from_rgb(220, 220, 220)));
    let (texts, positions, colors) = (
        labels.iter().map(|l| Text::from(l.0.as_str())).collect(),
        labels.iter().map(|l| Position2D::from(l.1)).collect(),
        labels.iter().map(|l| l.2).collect(),
    );
    out.send(
        Row::new(format!("{}/frame/{}/labels", panel.base, panel.frame))
            .with::<Position2D>(Points2D::descriptor_positions(), positions)
            .with::<Text>(Points2D::descriptor_labels(), texts)
            .with::<Color>(Points2D::descriptor_colors(), colors)
            .with(Points2D::descriptor_radii(), vec![Radius::new_ui_points(0.5)])
            .with(Points2D::descriptor_show_labels(), vec![ShowLabels::from(true)]),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let t = nice_ticks(-0.193, 1.075, 4);
        assert_eq!(t, vec![0.0, 0.5, 1.0]);
        let t = nice_ticks(-213.3, 29.7, 4);
        assert_eq!(t, vec![-200.0, -100.0, 0.0]);
        assert!(nice_ticks(1.0, 1.0, 4).is_empty());
    }

    #[test]
    fn pi_lines_are_the_multiples_of_pi() {
        let l = pi_lines(-3.5, 3.5, ["N", "S"]);
        let names: Vec<&str> = l.iter().map(|(_, s)| s.as_str()).collect();
        assert_eq!(names, ["S −π", "N 0", "S π"]);
        assert!((l[2].0 - std::f64::consts::PI).abs() < 1e-15);
    }
}
