//! How the rolling ball is shown: the paper's Fig. 2 curves, and its drawing, a solid core with
//! the octant pattern and the red North and blue South caps, inside a see-through wire sphere,
//! at the ball's centre and orientation.

pub mod orientation;
pub mod sphere;

use endoplan_core::systems::ball::{RollingBall, M, N, R};

use crate::output::presentation::{CurvePanel, Presentation};
use crate::output::presentation::drawing::{Drawing, Part, Pose, Shape};

impl Presentation<N, M, R> for RollingBall {
    /// The curves of the paper's Fig. 2: q1 and q2, q4 (with the poles), q5.
    fn panels(&self) -> &'static [CurvePanel] {
        &[
            CurvePanel { frame: "position", title: "q1 (red), q2 (blue) [m]", coordinates: &[0, 1], marks_pi: false },
            CurvePanel { frame: "q4", title: "q4 = θ [rad]; poles at kπ", coordinates: &[3], marks_pi: true },
            CurvePanel { frame: "q5", title: "q5 = ψ [rad]", coordinates: &[4], marks_pi: false },
        ]
    }

    /// ψ, the output's third coordinate.
    fn heading(&self) -> Option<usize> {
        Some(2)
    }

    fn drawing(&self) -> &dyn Drawing {
        self
    }
}

impl Drawing for RollingBall {
    /// The ball: a solid core (radius 0.4 R, octants, red North and blue South caps) and a
    /// see-through wire sphere of radius R, both in the body frame of [`orientation`].
    fn parts(&self) -> Vec<Part> {
        let r = self.radius as f32;
        let (strips, colors) = sphere::wireframe(r);
        let core = Shape::Mesh(sphere::sphere(sphere::BALL_CORE * r));
        vec![Part {
            name: "ball",
            shapes: vec![("mesh", core), ("wire", Shape::Lines { strips, colors, width: 0.75 })],
        }]
    }

    /// The centre (x, y, R) and the orientation Rz(q5) Ry(q4) Rz(q3).
    fn poses(&self, q: &[f64]) -> Vec<Pose> {
        let o = orientation::orientation_of_state(q);
        let (x, y) = (q.first().copied().unwrap_or(0.0), q.get(1).copied().unwrap_or(0.0));
        vec![Pose { translation: [x as f32, y as f32, self.radius as f32], rotation: o.to_array() }]
    }

    /// The path is the ball's centre's, R above the contact point.
    fn lift(&self) -> f64 {
        self.radius
    }
}
