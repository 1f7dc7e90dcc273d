//! The planar 3R arm, drawn: three links with their joints, and the base.

use endoplan_core::systems::arm3::{Arm3, M, N, R};
use nalgebra::SVector;

use crate::output::presentation::{CurvePanel, Presentation};
use crate::output::presentation::drawing::{rectangle, Drawing, Part, Pose, Shape};

impl Presentation<N, M, R> for Arm3 {
    fn panels(&self) -> &'static [CurvePanel] {
        &[CurvePanel {
            frame: "joints",
            title: "q1 (red), q2 (blue), q3 (yellow) [rad]",
            coordinates: &[0, 1, 2],
            marks_pi: false,
        }]
    }

    /// None: the output is the end effector's position only.
    fn heading(&self) -> Option<usize> {
        None
    }

    fn drawing(&self) -> &dyn Drawing {
        self
    }
}

impl Drawing for Arm3 {
    /// Three links, each a segment from its joint (the part's origin) along its x axis to the
    /// next joint, with a joint point at the origin; and a base marker.
    fn parts(&self) -> Vec<Part> {
        const NAMES: [&str; 3] = ["link1", "link2", "link3"];
        const COLORS: [[u8; 3]; 3] = [[230, 120, 40], [60, 150, 220], [90, 190, 90]];
        let mut parts: Vec<Part> = NAMES
            .iter()
            .zip(COLORS)
            .zip(self.lengths)
            .map(|((&name, color), l)| Part {
                name,
                shapes: vec![
                    (
                        "segment",
                        Shape::Lines {
                            strips: vec![vec![[0.0; 3], [l as f32, 0.0, 0.0]]],
                            colors: vec![color],
                            width: 4.0,
                        },
                    ),
                    ("joint", Shape::Points { positions: vec![[0.0; 3]], radius: 0.03, color: [40, 40, 40] }),
                ],
            })
            .collect();
        parts.push(Part {
            name: "base",
            shapes: vec![(
                "outline",
                Shape::Lines { strips: vec![rectangle(0.08, 0.08, 0.0)], colors: vec![[120, 120, 120]], width: 2.0 },
            )],
        });
        parts
    }

    /// Link i at joint p_{i−1}, turned by θ_i; the base at the origin.
    fn poses(&self, q: &[f64]) -> Vec<Pose> {
        let Ok(q) = <[f64; 3]>::try_from(q) else { return Vec::new() };
        let q = SVector::from(q);
        let th = Arm3::absolute_angles(&q);
        let p = self.joints(&q);
        let mut poses: Vec<Pose> = (0..3).map(|i| Pose::planar(p[i][0], p[i][1], 0.0, th[i])).collect();
        poses.push(Pose::planar(0.0, 0.0, 0.0, 0.0));
        poses
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_link_ends_on_the_next_joint() {
        let arm = Arm3::default();
        let parts = arm.parts();
        let names: Vec<_> = parts.iter().map(|p| p.name).collect();
        assert_eq!(names, ["link1", "link2", "link3", "base"]);
        let q = [0.3, -1.1, 2.0];
        let poses = arm.poses(&q);
        assert_eq!(poses.len(), parts.len());
        // Each link's far end, (L_i, 0, 0) in its frame, lands on the next joint.
        let p = arm.joints(&SVector::from(q));
        for i in 0..3 {
            let pose = poses[i];
            let rot = glam::Quat::from_array(pose.rotation);
            let end = rot * glam::Vec3::new(arm.lengths[i] as f32, 0.0, 0.0) + glam::Vec3::from_array(pose.translation);
            assert!((end.x as f64 - p[i + 1][0]).abs() < 1e-5 && (end.y as f64 - p[i + 1][1]).abs() < 1e-5);
        }
        assert_eq!(arm.lift(), 0.0, "the path is the end effector's, on the ground");
    }
}
