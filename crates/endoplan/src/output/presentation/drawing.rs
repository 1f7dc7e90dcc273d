//! What a system's body looks like, without the recording's types: rigid parts with their
//! geometry in their own frames ([`Part`]), and where each part is in a state ([`Pose`]). The
//! recording logs the parts once and the poses per iteration and per time step. A system
//! without a body of its own is drawn as its path only ([`PathOnly`]).

/// How a system is drawn: its rigid parts and where they are in a state.
pub trait Drawing {
    /// The body's rigid parts, in their own frames, with their geometry (logged once; none by
    /// default: only the path is drawn).
    fn parts(&self) -> Vec<Part> {
        Vec::new()
    }

    /// Where each of [`Self::parts`] is in state `q` (the n state coordinates), in the same order.
    fn poses(&self, _q: &[f64]) -> Vec<Pose> {
        Vec::new()
    }

    /// The height of the drawn path above the ground position (the ball's centre: R); 0 by
    /// default.
    fn lift(&self) -> f64 {
        0.0
    }
}

/// The drawing of a system without its own: the path of its ground position, nothing else.
#[derive(Debug, Clone, Copy, Default)]
pub struct PathOnly;

impl Drawing for PathOnly {}

/// One rigid part of a body: a name (the entity under the run, e.g. `ball`, `car`) and its
/// shapes, in the part's own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// Entity name under the run (`/ALG/NAME`).
    pub name: &'static str,
    /// Named shapes (`/ALG/NAME/SHAPE`).
    pub shapes: Vec<(&'static str, Shape)>,
}

/// A triangle mesh: vertex positions, normals, colours and triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Vertex positions in the part's frame.
    pub positions: Vec<[f32; 3]>,
    /// Unit outward normals.
    pub normals: Vec<[f32; 3]>,
    /// RGB per vertex.
    pub colors: Vec<[u8; 3]>,
    /// Triangles (indices into positions).
    pub triangles: Vec<[u32; 3]>,
}

/// A shape in a part's frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A triangle mesh with per-vertex normals and colours.
    Mesh(Mesh),
    /// Line strips with one colour each, `width` in UI points.
    Lines { strips: Vec<Vec<[f32; 3]>>, colors: Vec<[u8; 3]>, width: f32 },
    /// Arrows from `origins` along `vectors`.
    Arrows { origins: Vec<[f32; 3]>, vectors: Vec<[f32; 3]>, color: [u8; 3] },
    /// Points of one radius (m).
    Points { positions: Vec<[f32; 3]>, radius: f32, color: [u8; 3] },
}

/// Where a part is: world-from-part translation and rotation (a unit quaternion x, y, z, w).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Translation (m).
    pub translation: [f32; 3],
    /// Rotation quaternion (x, y, z, w).
    pub rotation: [f32; 4],
}

impl Pose {
    /// A part at `(x, y, z)` turned by `yaw` about the vertical.
    pub fn planar(x: f64, y: f64, z: f64, yaw: f64) -> Self {
        let (s, c) = (0.5 * yaw).sin_cos();
        Self { translation: [x as f32, y as f32, z as f32], rotation: [0.0, 0.0, s as f32, c as f32] }
    }
}

/// The outline of an axis-aligned box of half sizes `(hx, hy)` at height `z`, as a closed strip.
pub fn rectangle(hx: f32, hy: f32, z: f32) -> Vec<[f32; 3]> {
    vec![[-hx, -hy, z], [hx, -hy, z], [hx, hy, z], [-hx, hy, z], [-hx, -hy, z]]
}

/// A circle of radius `r` at height `z` around the part's origin, as a closed strip of `n` sides.
pub fn circle(r: f32, z: f32, n: usize) -> Vec<[f32; 3]> {
    (0..=n)
        .map(|i| {
            let a = i as f32 * std::f32::consts::TAU / n as f32;
            [r * a.cos(), r * a.sin(), z]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_planar_pose_turns_the_x_axis_to_the_heading() {
        let p = Pose::planar(1.0, 2.0, 0.0, 0.7);
        let q = glam::Quat::from_xyzw(p.rotation[0], p.rotation[1], p.rotation[2], p.rotation[3]);
        let x = q * glam::Vec3::X;
        assert!((x - glam::Vec3::new(0.7f32.cos(), 0.7f32.sin(), 0.0)).length() < 1e-6);
    }

    #[test]
    fn outlines_close() {
        let r = rectangle(1.0, 0.5, 0.0);
        assert_eq!(r.first(), r.last());
        let c = circle(0.2, 0.1, 12);
        assert_eq!(c.len(), 13);
        assert!((c[0][0] - c[12][0]).abs() < 1e-6 && (c[0][1] - c[12][1]).abs() < 1e-6);
    }
}
