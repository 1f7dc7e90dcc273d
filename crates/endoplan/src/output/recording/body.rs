//! A system's body in the recording: its parts' shapes once (static), and their poses per kept
//! iterate and along the final solution's `t` timeline. The system says what it looks like
//! ([`crate::output::presentation`]); this file only turns that into Rerun archetypes.

use rerun::{
    Arrows3D, Color, LineStrips3D, Mesh3D, Points3D, RecordingStream, RecordingStreamError, TimeColumn, Transform3D,
};

use super::stream::Stream;
use crate::output::presentation::drawing::{Part, Pose, Shape};

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

/// Logs `shape` statically at `path`.
pub fn log_shape(rec: &RecordingStream, path: String, shape: &Shape) -> Result<(), RecordingStreamError> {
    match shape {
        Shape::Mesh(m) => rec.log_static(
            path,
            &Mesh3D::new(m.positions.iter().copied())
                .with_vertex_normals(m.normals.iter().copied())
                .with_vertex_colors(m.colors.iter().copied())
                .with_triangle_indices(m.triangles.iter().copied()),
        ),
        Shape::Lines { strips, colors, width } => rec.log_static(
            path,
            &LineStrips3D::new(strips.clone())
                .with_colors(colors.iter().copied().map(rgb))
                .with_radii([rerun::Radius::new_ui_points(*width)]),
        ),
        Shape::Arrows { origins, vectors, color } => rec.log_static(
            path,
            &Arrows3D::from_vectors(vectors.clone()).with_origins(origins.clone()).with_colors([rgb(*color)]),
        ),
        Shape::Points { positions, radius, color } => {
            rec.log_static(path, &Points3D::new(positions.clone()).with_radii([*radius]).with_colors([rgb(*color)]))
        }
    }
}

/// Logs every part's shapes of a run's body under `/{key}/PART/SHAPE`.
pub fn log_parts(rec: &RecordingStream, key: &str, parts: &[Part]) -> Result<(), RecordingStreamError> {
    for part in parts {
        for (name, shape) in &part.shapes {
            log_shape(rec, format!("/{key}/{}/{name}", part.name), shape)?;
        }
    }
    Ok(())
}

/// Logs the poses of the parts (at the stream's current time) as `/{key}/PART` transforms.
pub fn log_poses(out: &mut Stream, key: &str, parts: &[Part], poses: &[Pose]) {
    for (part, pose) in parts.iter().zip(poses) {
        let rotation = glam::Quat::from_array(pose.rotation);
        out.log(format!("/{key}/{}", part.name), &Transform3D::from_translation_rotation(pose.translation, rotation));
    }
}

/// Sends the parts' poses at `times` (seconds on `t`) as columns: `poses[i]` holds every part's
/// pose at `times[i]`.
pub fn send_pose_columns(
    rec: &RecordingStream,
    key: &str,
    parts: &[Part],
    times: &[f64],
    poses: &[Vec<Pose>],
) -> Result<(), String> {
    for (p, part) in parts.iter().enumerate() {
        let translations: Vec<[f32; 3]> = poses.iter().map(|ps| ps[p].translation).collect();
        let rotations: Vec<glam::Quat> = poses.iter().map(|ps| glam::Quat::from_array(ps[p].rotation)).collect();
        let columns = Transform3D::update_fields()
            .with_many_translation(translations)
            .with_many_quaternion(rotations)
            .columns_of_unit_batches()
            .map_err(|e| e.to_string())?;
        rec.send_columns(
            format!("/{key}/{}", part.name),
            [TimeColumn::new_duration_secs("t", times.iter().copied())],
            columns,
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}
