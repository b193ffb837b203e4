//! Numeric aliases and small helpers shared by the whole engine.
//!
//! Transcendental functions are taken from [`libm`] rather than `std` so that results do
//! not depend on the platform's C library: the same scenario gives the same bytes natively
//! and in the browser.

pub use nalgebra;

/// The engine's scalar type.
pub type Real = f64;
/// A 3-vector (world or body coordinates; the name of the binding says which).
pub type Vec3 = nalgebra::Vector3<Real>;
/// A 3×3 matrix.
pub type Mat3 = nalgebra::Matrix3<Real>;
/// A 4×4 matrix (rotor allocation).
pub type Mat4 = nalgebra::Matrix4<Real>;
/// A 4-vector (rotor speeds or per-rotor thrusts).
pub type Vec4 = nalgebra::Vector4<Real>;
/// A unit quaternion, Hamilton convention, body → world.
pub type Quat = nalgebra::UnitQuaternion<Real>;

/// Standard gravity, m/s².
pub const GRAVITY: Real = 9.81;

/// `sin` through libm.
#[inline]
pub fn sin(x: Real) -> Real {
    libm::sin(x)
}
/// `cos` through libm.
#[inline]
pub fn cos(x: Real) -> Real {
    libm::cos(x)
}
/// `atan2` through libm.
#[inline]
pub fn atan2(y: Real, x: Real) -> Real {
    libm::atan2(y, x)
}
/// `asin` through libm, with the argument clamped to [−1, 1].
#[inline]
pub fn asin(x: Real) -> Real {
    libm::asin(x.clamp(-1.0, 1.0))
}
/// Square root (IEEE correctly rounded on every platform).
#[inline]
pub fn sqrt(x: Real) -> Real {
    libm::sqrt(x)
}

/// The skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
#[inline]
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Unit quaternion from a rotation matrix whose columns are orthonormal (Shepperd's method,
/// square roots only).
pub fn quat_from_matrix(r: &Mat3) -> Quat {
    let (m00, m11, m22) = (r[(0, 0)], r[(1, 1)], r[(2, 2)]);
    let tr = m00 + m11 + m22;
    let q = if tr > 0.0 {
        let s = sqrt(tr + 1.0) * 2.0;
        nalgebra::Quaternion::new(
            0.25 * s,
            (r[(2, 1)] - r[(1, 2)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(1, 0)] - r[(0, 1)]) / s,
        )
    } else if m00 > m11 && m00 > m22 {
        let s = sqrt(1.0 + m00 - m11 - m22) * 2.0;
        nalgebra::Quaternion::new(
            (r[(2, 1)] - r[(1, 2)]) / s,
            0.25 * s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
        )
    } else if m11 > m22 {
        let s = sqrt(1.0 + m11 - m00 - m22) * 2.0;
        nalgebra::Quaternion::new(
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            0.25 * s,
            (r[(1, 2)] + r[(2, 1)]) / s,
        )
    } else {
        let s = sqrt(1.0 + m22 - m00 - m11) * 2.0;
        nalgebra::Quaternion::new(
            (r[(1, 0)] - r[(0, 1)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            0.25 * s,
        )
    };
    normalize_quat(q)
}

/// Normalises a quaternion with a plain square root (no trigonometry), keeping `w ≥ 0`.
#[inline]
pub fn normalize_quat(q: nalgebra::Quaternion<Real>) -> Quat {
    let n = sqrt(q.w * q.w + q.i * q.i + q.j * q.j + q.k * q.k);
    let s = if q.w < 0.0 { -1.0 / n } else { 1.0 / n };
    Quat::new_unchecked(nalgebra::Quaternion::new(q.w * s, q.i * s, q.j * s, q.k * s))
}

/// Rotation about world z by `yaw` radians, built with libm trigonometry.
pub fn quat_from_yaw(yaw: Real) -> Quat {
    let h = 0.5 * yaw;
    Quat::new_unchecked(nalgebra::Quaternion::new(cos(h), 0.0, 0.0, sin(h)))
}

/// Small-angle rotation `exp(θ/2)` for a rotation vector `theta` (rad), libm only.
pub fn quat_from_rotation_vector(theta: &Vec3) -> Quat {
    let angle = theta.norm();
    if angle < 1e-12 {
        return normalize_quat(nalgebra::Quaternion::new(1.0, 0.5 * theta.x, 0.5 * theta.y, 0.5 * theta.z));
    }
    let h = 0.5 * angle;
    let s = sin(h) / angle;
    Quat::new_unchecked(nalgebra::Quaternion::new(cos(h), theta.x * s, theta.y * s, theta.z * s))
}

/// Rotation matrix of a unit quaternion (products only).
#[inline]
pub fn matrix_from_quat(q: &Quat) -> Mat3 {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    let (wx, wy, wz) = (w * x, w * y, w * z);
    Mat3::new(
        1.0 - 2.0 * (yy + zz),
        2.0 * (xy - wz),
        2.0 * (xz + wy),
        2.0 * (xy + wz),
        1.0 - 2.0 * (xx + zz),
        2.0 * (yz - wx),
        2.0 * (xz - wy),
        2.0 * (yz + wx),
        1.0 - 2.0 * (xx + yy),
    )
}

/// ZYX Euler angles (roll φ, pitch θ, yaw ψ) of an attitude, R = R_z(ψ) R_y(θ) R_x(φ).
pub fn euler_from_quat(q: &Quat) -> Vec3 {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Vec3::new(
        atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
        asin(2.0 * (w * y - z * x)),
        atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
    )
}

/// The quaternion product a ⊗ b of (w, x, y, z) arrays.
pub fn quat_mul(a: [Real; 4], b: [Real; 4]) -> [Real; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// An attitude (w, x, y, z) between this project's frames (body FLU to world ENU) and
/// PX4's (body FRD to world NED), either way (the turn is its own inverse):
/// q_NED←ENU ⊗ q ⊗ q_FLU←FRD, the half turns about (1, 1, 0)/√2 and about x, with a
/// non-negative scalar part. The setpoint export, the ULog reader and the ULog writer.
pub fn enu_ned_turn(q: [Real; 4]) -> [Real; 4] {
    let h = core::f64::consts::FRAC_1_SQRT_2;
    let r = quat_mul(quat_mul([0.0, h, h, 0.0], q), [0.0, 1.0, 0.0, 0.0]);
    if r[0] < 0.0 { r.map(|x| -x) } else { r }
}

/// The ZYX Euler angles η = (φ, θ, ψ) as a unit quaternion (w, x, y, z), body → world, by
/// the half-angle products: the one formula for every quaternion of Euler angles (the Euler
/// run's `qw…` signals, the setpoint export, the MCAP pose).
pub fn quat_zyx(eta: Vec3) -> [Real; 4] {
    let (sr, cr) = (libm::sin(0.5 * eta.x), libm::cos(0.5 * eta.x));
    let (sp, cp) = (libm::sin(0.5 * eta.y), libm::cos(0.5 * eta.y));
    let (sy, cy) = (libm::sin(0.5 * eta.z), libm::cos(0.5 * eta.z));
    [cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr, cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr]
}

/// An angle wrapped to (−π, π]: the one wrap of headings and heading errors.
pub fn wrap_pi(a: Real) -> Real {
    let pi = core::f64::consts::PI;
    let w = a - 2.0 * pi * libm::floor((a + pi) / (2.0 * pi));
    if w <= -pi { w + 2.0 * pi } else { w }
}

/// Rotation angle between two attitudes, rad, in [0, π].
pub fn angle_between(a: &Quat, b: &Quat) -> Real {
    let d = (a.w * b.w + a.i * b.i + a.j * b.j + a.k * b.k).abs().min(1.0);
    2.0 * libm::acos(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The half-angle quaternion of ZYX angles is the rotation R = R_z(ψ) R_y(θ) R_x(φ)
    /// (built here by nalgebra, independently), to rounding and up to sign; the two
    /// formulas the MCAP pose and the Euler run's `qw…` once used differ by at most this.
    #[test]
    fn quat_zyx_is_the_rotation_of_the_zyx_angles() {
        let mut worst: Real = 0.0;
        for k in 0..2000 {
            let f = k as Real;
            let eta = Vec3::new(1.5 * libm::sin(0.37 * f), 1.4 * libm::sin(0.23 * f + 1.0), 3.1 * libm::sin(0.11 * f));
            let r = nalgebra::Rotation3::from_euler_angles(eta.x, eta.y, eta.z).into_inner();
            let m = quat_from_matrix(&r);
            let q = quat_zyx(eta);
            let s = if q[0] * m.w + q[1] * m.i + q[2] * m.j + q[3] * m.k < 0.0 { -1.0 } else { 1.0 };
            for (a, b) in q.iter().zip([m.w, m.i, m.j, m.k]) {
                worst = worst.max((a - s * b).abs());
            }
            assert!(
                (wrap_pi(eta.z + 7.0 * core::f64::consts::PI) - wrap_pi(eta.z + core::f64::consts::PI)).abs() < 1e-12
            );
        }
        eprintln!("quat_zyx against the rotation matrix's quaternion: at most {worst:e}");
        assert!(worst < 1e-15, "the two formulas differ by {worst}");
        // The wrap's interval: (−π, π].
        assert_eq!(wrap_pi(core::f64::consts::PI), core::f64::consts::PI);
        assert_eq!(wrap_pi(-core::f64::consts::PI), core::f64::consts::PI);
        assert!((wrap_pi(3.0 * core::f64::consts::PI / 2.0) + core::f64::consts::PI / 2.0).abs() < 1e-15);
    }

    #[test]
    fn quaternion_matrix_round_trip() {
        for (i, v) in
            [Vec3::new(0.3, -0.2, 1.1), Vec3::new(3.0, 0.1, 0.0), Vec3::new(0.0, -3.1, 0.2), Vec3::new(0.1, 0.2, -3.0)]
                .iter()
                .enumerate()
        {
            let q = quat_from_rotation_vector(v);
            let r = matrix_from_quat(&q);
            let q2 = quat_from_matrix(&r);
            assert!(angle_between(&q, &q2) < 1e-7, "case {i}");
            let r_na = q.to_rotation_matrix().into_inner();
            assert!((r - r_na).norm() < 1e-12, "case {i}");
        }
    }

    #[test]
    fn skew_is_cross_product() {
        let a = Vec3::new(1.0, -2.0, 0.5);
        let b = Vec3::new(0.3, 0.7, -1.1);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
