//! The rolling ball's orientation as a quaternion, from its Euler angles (q3, q4, q5) = (φ, θ, ψ).
//!
//! world-from-body = Rz(ψ) · Ry(θ) · Rz(φ) (ZYZ Euler angles). This matches the kinematics of
//! [`endoplan_core::systems::ball`]: with φ' = u1, θ' = u2, ψ' = −u1 cos θ the world angular velocity is
//!
//! ω = ψ' e_z + θ' Rz(ψ) e_y + φ' Rz(ψ) Ry(θ) e_z
//!   = (u1 sin θ cos ψ − u2 sin ψ,  u1 sin θ sin ψ + u2 cos ψ,  0),
//!
//! so the ball never spins about the vertical (ω_z = 0) and rolls without slipping:
//! (x', y') = R · (ω_y, −ω_x), which is q1', q2' of the model.
//!
//! At θ = 0 the rotation is a pure rotation about z, so the body point −e_z is the contact point:
//! that is the marked **North Pole** ([`NORTH_POLE_BODY`]). At θ = π the body point +e_z touches the
//! ground: the **South Pole** ([`SOUTH_POLE_BODY`]). In general the world direction of the North
//! Pole has vertical component −cos θ, so it touches the ground exactly when θ ≡ 0 (mod 2π), which
//! are the North crossings of [`endoplan_core::watch::find_crossings`]. The sphere mesh of the recording is
//! built in these body coordinates, so no extra mesh rotation is needed.

use glam::{DQuat, Quat, Vec3};

/// The marked North Pole in body coordinates: the contact point when q4 ≡ 0 (mod 2π).
pub const NORTH_POLE_BODY: Vec3 = Vec3::NEG_Z;
/// The South Pole in body coordinates: the contact point when q4 ≡ π (mod 2π).
pub const SOUTH_POLE_BODY: Vec3 = Vec3::Z;

/// world-from-body rotation Rz(q5) · Ry(q4) · Rz(q3) in double precision.
pub fn orientation_f64(q3: f64, q4: f64, q5: f64) -> DQuat {
    (DQuat::from_rotation_z(q5) * DQuat::from_rotation_y(q4) * DQuat::from_rotation_z(q3)).normalize()
}

/// world-from-body rotation Rz(q5) · Ry(q4) · Rz(q3), as the `glam::Quat` the recording logs.
pub fn orientation(q3: f64, q4: f64, q5: f64) -> Quat {
    orientation_f64(q3, q4, q5).as_quat().normalize()
}

/// The orientation of the ball in state `q` = (x, y, φ, θ, ψ).
pub fn orientation_of_state(q: &[f64]) -> Quat {
    match q {
        [_, _, phi, theta, psi, ..] => orientation(*phi, *theta, *psi),
        _ => Quat::IDENTITY,
    }
}

/// World angular velocity that carries `a` into `b` in time `dt`: the rotation vector of b·a⁻¹
/// divided by `dt` (the shorter way round).
#[cfg(test)]
pub fn angular_velocity(a: DQuat, b: DQuat, dt: f64) -> glam::DVec3 {
    let mut d = b * a.conjugate();
    if d.w < 0.0 {
        d = -d;
    }
    let (axis, angle) = d.normalize().to_axis_angle();
    axis * (angle / dt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use endoplan_core::method::basis::FourierBasis;
    use endoplan_core::method::integration::{Extras, Integrator};
    use endoplan_core::watch::{self, path_samples};
    use endoplan_core::{ControlSystem, RollingBall};
    use glam::DVec3;
    use nalgebra::{DVector, SVector};

    fn simulate(lambda: &[f64], q0: SVector<f64, 5>, steps: usize) -> (Integrator<5, 2, 3>, RollingBall) {
        let ball = RollingBall::default();
        let basis = FourierBasis::new(2, 2, 2.0);
        let mut it = Integrator::<5, 2, 3>::new(basis, steps);
        it.evaluate(&ball, &q0, &DVector::from_column_slice(lambda), Extras::default()).unwrap();
        (it, ball)
    }

    #[test]
    fn quaternions_are_unit_and_match_the_euler_matrices() {
        for &(a, b, c) in &[(0.3, 0.7, -1.1), (2.0, -2.5, 0.4), (-4.0, 3.3, 6.0)] {
            let q = orientation_f64(a, b, c);
            assert!((q.length() - 1.0).abs() < 1e-12);
            // Rz(c)Ry(b)Rz(a) applied to e_z is (sin b cos c, sin b sin c, cos b).
            let v = q * DVec3::Z;
            let want = DVec3::new(b.sin() * c.cos(), b.sin() * c.sin(), b.cos());
            assert!((v - want).length() < 1e-12, "{v} vs {want}");
        }
    }

    /// (a): the angular velocity recovered from consecutive quaternions has no vertical
    /// component, and rolling without slipping holds: (x', y') = R (ω_y, −ω_x).
    #[test]
    fn recovered_angular_velocity_rolls_without_slipping_or_spinning() {
        let lambda = [1.5, -0.8, 0.6, 0.3, -0.4, 2.0, 0.9, -0.7, 0.5, 0.2];
        let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.4, std::f64::consts::FRAC_PI_4, -0.3);
        let steps = 4000;
        let (it, ball) = simulate(&lambda, q0, steps);
        let dt = it.dt();
        let quats: Vec<DQuat> = it.trajectory.iter().map(|q| orientation_f64(q[2], q[3], q[4])).collect();
        let mut worst_vertical = 0.0_f64;
        let mut worst_slip = 0.0_f64;
        let mut max_speed = 0.0_f64;
        for j in 1..steps {
            // Central difference: second order in dt.
            let w = angular_velocity(quats[j - 1], quats[j + 1], 2.0 * dt);
            let dq = ball.g(&it.trajectory[j]) * it.controls[j];
            let speed = dq[0].hypot(dq[1]);
            max_speed = max_speed.max(speed);
            worst_vertical = worst_vertical.max(w.z.abs());
            let slip = (dq[0] - ball.radius * w.y).hypot(dq[1] + ball.radius * w.x);
            worst_slip = worst_slip.max(slip);
        }
        assert!(max_speed > 0.1, "the test path must actually roll (max speed {max_speed})");
        assert!(worst_vertical < 1e-4, "spin about the vertical: {worst_vertical:e} rad/s");
        assert!(worst_slip < 1e-5, "slip speed {worst_slip:e} m/s (speed up to {max_speed})");
    }

    /// A wrong composition order must be caught by the test above: Rz(φ)Ry(θ)Rz(ψ) spins.
    #[test]
    fn the_reversed_euler_order_would_spin() {
        let lambda = [1.5, -0.8, 0.6, 0.3, -0.4, 2.0, 0.9, -0.7, 0.5, 0.2];
        let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.4, std::f64::consts::FRAC_PI_4, -0.3);
        let (it, _) = simulate(&lambda, q0, 1000);
        let dt = it.dt();
        let wrong = |q: &SVector<f64, 5>| {
            DQuat::from_rotation_z(q[2]) * DQuat::from_rotation_y(q[3]) * DQuat::from_rotation_z(q[4])
        };
        let worst = (1..1000)
            .map(|j| angular_velocity(wrong(&it.trajectory[j - 1]), wrong(&it.trajectory[j + 1]), 2.0 * dt).z.abs())
            .fold(0.0, f64::max);
        assert!(worst > 1e-2, "{worst}");
    }

    /// Cubic Hermite interpolation of the state between two samples (with their rates).
    fn hermite(
        a: &SVector<f64, 5>,
        da: &SVector<f64, 5>,
        b: &SVector<f64, 5>,
        db: &SVector<f64, 5>,
        h: f64,
        s: f64,
    ) -> SVector<f64, 5> {
        let (s2, s3) = (s * s, s * s * s);
        a * (2.0 * s3 - 3.0 * s2 + 1.0)
            + da * ((s3 - 2.0 * s2 + s) * h)
            + b * (-2.0 * s3 + 3.0 * s2)
            + db * ((s3 - s2) * h)
    }

    /// (b): the marked pole touches the ground exactly at the crossings the core detects, the
    /// other pole is then on top, and no pole touches the ground anywhere else.
    #[test]
    fn the_marked_pole_touches_the_ground_exactly_at_the_detected_crossings() {
        // u2 = 4 rad/s (constant) sweeps q4 from π/4 through π (South) and 2π (North).
        let lambda = [0.6, 0.3, -0.2, 0.1, 0.0, 4.0, 0.0, 0.0, 0.0, 0.0];
        let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0);
        let (it, ball) = simulate(&lambda, q0, 500);
        let dt = it.dt();
        let samples = path_samples(&ball, dt, &it.trajectory, &it.controls).unwrap();
        let crossings = watch::find_crossings(&samples);
        let kinds: Vec<usize> = crossings.iter().map(|c| c.kind.index()).collect();
        assert_eq!(kinds, vec![1, 0], "South, then North");
        let marker_height = |q: &SVector<f64, 5>, kind: usize| {
            let body = [NORTH_POLE_BODY, SOUTH_POLE_BODY][kind];
            // Height of the marker above the ground: R + R·(rotated marker)_z.
            let z = (orientation_f64(q[2], q[3], q[4]) * body.as_dvec3()).z;
            ball.radius * (1.0 + z)
        };
        for c in &crossings {
            let j = ((c.t / dt).floor() as usize).min(it.trajectory.len() - 2);
            let (a, b) = (&it.trajectory[j], &it.trajectory[j + 1]);
            let da = ball.g(a) * it.controls[j];
            let db = ball.g(b) * it.controls[j + 1];
            let q = hermite(a, &da, b, &db, dt, (c.t - j as f64 * dt) / dt);
            let kind = c.kind.index();
            assert!(marker_height(&q, kind) < 1e-9 * ball.radius, "pole {kind} above ground at t* = {}", c.t);
            let other = 1 - kind;
            assert!((marker_height(&q, other) - 2.0 * ball.radius).abs() < 1e-9);
            assert!((q[0] - c.x).abs() < 1e-9 && (q[1] - c.y).abs() < 1e-9, "contact point is the crossing's (x, y)");
        }
        // Away from the crossings (more than two samples), neither pole is near the ground.
        for (j, q) in it.trajectory.iter().enumerate() {
            let t = j as f64 * dt;
            if crossings.iter().all(|c| (c.t - t).abs() > 2.0 * dt) {
                for kind in [0, 1] {
                    assert!(marker_height(q, kind) > 1e-4 * ball.radius, "pole {kind} touches at t = {t} undetected");
                }
            }
        }
    }
}
