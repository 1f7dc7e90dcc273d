//! The ball's sphere mesh and wire sphere, in body coordinates (see [`super::orientation`]): eight coloured
//! octants so rolling is visible, a red cap around the North Pole (body −e_z, the contact point at
//! q4 = 0) and a blue cap around the South Pole (body +e_z).

use glam::Vec3;

use crate::output::presentation::ball::orientation::{NORTH_POLE_BODY, SOUTH_POLE_BODY};
use crate::output::presentation::drawing::Mesh;

/// Radius of the ball's solid core, as a fraction of R: the ball is drawn as a wire sphere of
/// radius R (see-through, so that a short path under it stays visible) around a small solid core
/// with the octant pattern and the red North / blue South caps.
pub const BALL_CORE: f32 = 0.4;

/// Latitude bands of the UV sphere.
const BANDS: u32 = 12;
/// Longitude segments of the UV sphere.
const SEGMENTS: u32 = 16;
/// Angular radius of the pole caps (rad).
const CAP: f32 = 0.35;

/// The colour of the surface at unit direction `d` of the body frame.
pub fn color_at(d: Vec3) -> [u8; 3] {
    let (north, south) = (NORTH_POLE_BODY, SOUTH_POLE_BODY);
    if d.angle_between(north) < CAP {
        return [220, 30, 30];
    }
    if d.angle_between(south) < CAP {
        return [30, 80, 230];
    }
    // Octant checkerboard: light and dark by the parity of the signs of x, y, z.
    let parity = (d.x >= 0.0) as u8 ^ (d.y >= 0.0) as u8 ^ (d.z >= 0.0) as u8;
    if parity == 1 {
        [240, 200, 60]
    } else {
        [70, 70, 80]
    }
}

/// A UV sphere of `radius` with its poles on the body z axis. Vertices are duplicated per
/// triangle so that each triangle has one flat colour (sharp octant borders).
pub fn sphere(radius: f32) -> Mesh {
    let point = |band: u32, seg: u32| {
        let theta = std::f32::consts::PI * band as f32 / BANDS as f32;
        let phi = 2.0 * std::f32::consts::PI * seg as f32 / SEGMENTS as f32;
        Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
    };
    let mut m = Mesh { positions: Vec::new(), normals: Vec::new(), colors: Vec::new(), triangles: Vec::new() };
    let mut push_triangle = |a: Vec3, b: Vec3, c: Vec3| {
        let centre = ((a + b + c) / 3.0).normalize();
        let color = color_at(centre);
        let base = m.positions.len() as u32;
        for v in [a, b, c] {
            m.positions.push((v * radius).to_array());
            m.normals.push(v.to_array());
            m.colors.push(color);
        }
        m.triangles.push([base, base + 1, base + 2]);
    };
    for band in 0..BANDS {
        for seg in 0..SEGMENTS {
            let (p00, p01) = (point(band, seg), point(band, seg + 1));
            let (p10, p11) = (point(band + 1, seg), point(band + 1, seg + 1));
            if band != 0 {
                push_triangle(p00, p10, p01);
            }
            if band != BANDS - 1 {
                push_triangle(p01, p10, p11);
            }
        }
    }
    m
}

/// A see-through wire sphere of radius `r` in the body frame: 6 meridians (grey) and 5 parallels —
/// the two nearest the North Pole (body −z) red, the two nearest the South Pole blue, the equator
/// grey — as (strips, colours).
pub fn wireframe(r: f32) -> (Vec<Vec<[f32; 3]>>, Vec<[u8; 3]>) {
    use std::f32::consts::PI;
    let (mut strips, mut colors) = (Vec::new(), Vec::new());
    let n = 48;
    for m in 0..6 {
        let a = m as f32 * PI / 6.0;
        let strip = (0..=n)
            .map(|i| {
                let b = i as f32 * 2.0 * PI / n as f32;
                [r * b.sin() * a.cos(), r * b.sin() * a.sin(), r * b.cos()]
            })
            .collect();
        strips.push(strip);
        colors.push([150, 150, 150]);
    }
    for (z, color) in [
        (-0.9, [230, 40, 40]),
        (-0.5, [230, 40, 40]),
        (0.0, [150, 150, 150]),
        (0.5, [40, 90, 240]),
        (0.9, [40, 90, 240]),
    ] {
        let rr = r * (1.0f32 - z * z).sqrt();
        let strip = (0..=n)
            .map(|i| {
                let b = i as f32 * 2.0 * PI / n as f32;
                [rr * b.cos(), rr * b.sin(), r * z]
            })
            .collect();
        strips.push(strip);
        colors.push(color);
    }
    (strips, colors)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mesh_is_a_sphere_with_the_north_cap_at_body_minus_z() {
        let m = sphere(0.1);
        assert!(m.positions.iter().all(|p| (Vec3::from_array(*p).length() - 0.1).abs() < 1e-6));
        assert!(m.triangles.iter().flatten().all(|&i| (i as usize) < m.positions.len()));
        // The vertex at body −e_z (the bottom when q4 = 0) is red, the one at +e_z blue.
        let red_at = |d: Vec3| {
            m.positions
                .iter()
                .zip(&m.colors)
                .filter(|(p, _)| Vec3::from_array(**p).normalize().dot(d) > 0.999)
                .all(|(_, c)| *c == [220, 30, 30])
        };
        assert!(red_at(Vec3::NEG_Z));
        assert!(!red_at(Vec3::Z));
    }
}
