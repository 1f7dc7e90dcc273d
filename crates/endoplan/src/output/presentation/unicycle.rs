//! How the unicycle is shown: its position and heading against t, and a disc with a heading
//! arrow.

use endoplan_core::systems::unicycle::{Unicycle, M, N, R};

use crate::output::presentation::{CurvePanel, Presentation};
use crate::output::presentation::drawing::{circle, Drawing, Part, Pose, Shape};

/// Radius of the drawn disc (m): drawing only, it does not enter the kinematics.
const DRAWN_RADIUS: f32 = 0.1;

impl Presentation<N, M, R> for Unicycle {
    fn panels(&self) -> &'static [CurvePanel] {
        &[
            CurvePanel { frame: "position", title: "x (red), y (blue) [m]", coordinates: &[0, 1], marks_pi: false },
            CurvePanel { frame: "heading", title: "θ [rad]", coordinates: &[2], marks_pi: false },
        ]
    }

    /// θ, the output's third coordinate.
    fn heading(&self) -> Option<usize> {
        Some(2)
    }

    fn drawing(&self) -> &dyn Drawing {
        self
    }
}

impl Drawing for Unicycle {
    /// The disc of radius 0.1 m (a circle) with a heading arrow along its x axis.
    fn parts(&self) -> Vec<Part> {
        let r = DRAWN_RADIUS;
        let z = 0.0;
        vec![Part {
            name: "body",
            shapes: vec![
                ("disc", Shape::Lines { strips: vec![circle(r, z, 32)], colors: vec![[80, 160, 220]], width: 1.5 }),
                (
                    "heading",
                    Shape::Arrows {
                        origins: vec![[0.0, 0.0, z]],
                        vectors: vec![[1.5 * r, 0.0, 0.0]],
                        color: [230, 120, 40],
                    },
                ),
            ],
        }]
    }

    fn poses(&self, q: &[f64]) -> Vec<Pose> {
        vec![Pose::planar(q[0], q[1], 0.0, q[2])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drawing_has_one_planar_body() {
        let sys = Unicycle::default();
        assert_eq!(sys.parts().len(), sys.poses(&[0.0; 3]).len());
        let p = sys.poses(&[1.0, 2.0, 0.7])[0];
        assert_eq!(p, Pose::planar(1.0, 2.0, 0.0, 0.7));
    }
}
