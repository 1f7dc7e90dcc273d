//! How the car with a trailer is shown: its position, heading and hitch angle against t, and
//! the car's box and the trailer's box with its hitch bar.

use endoplan_core::systems::car_trailer::{CarTrailer, M, N, R};
use nalgebra::SVector;

use crate::output::presentation::{CurvePanel, Presentation};
use crate::output::presentation::drawing::{rectangle, Drawing, Part, Pose, Shape};

/// The drawn car: a box 0.4 m × 0.2 m from 0.1 m behind its rear axle (the reference point) to
/// 0.3 m ahead of it.
const CAR_BOX: (f32, f32, f32) = (-0.1, 0.3, 0.1);
/// The drawn trailer: a box 0.3 m × 0.2 m centred on its axle.
const TRAILER_BOX: (f32, f32) = (0.15, 0.1);

impl Presentation<N, M, R> for CarTrailer {
    fn panels(&self) -> &'static [CurvePanel] {
        &[
            CurvePanel { frame: "position", title: "x (red), y (blue) [m]", coordinates: &[0, 1], marks_pi: false },
            CurvePanel { frame: "heading", title: "θ [rad]", coordinates: &[2], marks_pi: false },
            CurvePanel { frame: "hitch", title: "β [rad]; jackknife at ±π/2", coordinates: &[3], marks_pi: false },
        ]
    }

    /// The car's θ, the output's third coordinate.
    fn heading(&self) -> Option<usize> {
        Some(2)
    }

    fn drawing(&self) -> &dyn Drawing {
        self
    }
}

impl Drawing for CarTrailer {
    /// The car's box (rear axle at the part's origin) and the trailer's box (centred on its
    /// axle) with the hitch bar from the axle to the hitch, d ahead along the trailer's axis.
    fn parts(&self) -> Vec<Part> {
        let (rear, front, half_width) = CAR_BOX;
        let shift = 0.5 * (rear + front);
        let car: Vec<[f32; 3]> =
            rectangle(0.5 * (front - rear), half_width, 0.0).into_iter().map(|[x, y, z]| [x + shift, y, z]).collect();
        let (hx, hy) = TRAILER_BOX;
        let d = self.hitch as f32;
        vec![
            Part {
                name: "car",
                shapes: vec![("box", Shape::Lines { strips: vec![car], colors: vec![[80, 160, 220]], width: 1.5 })],
            },
            Part {
                name: "trailer",
                shapes: vec![
                    (
                        "box",
                        Shape::Lines { strips: vec![rectangle(hx, hy, 0.0)], colors: vec![[220, 160, 60]], width: 1.5 },
                    ),
                    (
                        "hitch",
                        Shape::Lines {
                            strips: vec![vec![[0.0, 0.0, 0.0], [d, 0.0, 0.0]]],
                            colors: vec![[160, 160, 160]],
                            width: 1.0,
                        },
                    ),
                ],
            },
        ]
    }

    /// The car at (x, y) turned by θ, the trailer at p_t turned by θ_t = θ − β.
    fn poses(&self, q: &[f64]) -> Vec<Pose> {
        let Ok(q) = <[f64; 4]>::try_from(q) else { return Vec::new() };
        let q = SVector::from(q);
        let [xt, yt] = self.trailer_position(&q);
        vec![Pose::planar(q[0], q[1], 0.0, q[2]), Pose::planar(xt, yt, 0.0, self.trailer_heading(&q))]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drawing_places_the_trailer_behind_the_hitch() {
        let sys = CarTrailer::default();
        assert_eq!(sys.parts().len(), 2);
        let poses = sys.poses(&[1.0, 2.0, 0.4, 0.3]);
        assert_eq!(poses.len(), 2);
        // The hitch bar's far end, (d, 0) in the trailer's frame, is the car's reference point.
        let p = poses[1];
        let rot = glam::Quat::from_xyzw(p.rotation[0], p.rotation[1], p.rotation[2], p.rotation[3]);
        let hitch = glam::Vec3::from(p.translation) + rot * glam::Vec3::new(sys.hitch as f32, 0.0, 0.0);
        assert!((hitch - glam::Vec3::new(1.0, 2.0, 0.0)).length() < 1e-5, "{hitch}");
    }
}
