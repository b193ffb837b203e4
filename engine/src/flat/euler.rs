//! Flatness map of the Euler-angle quadcopter (Nguyen, Prodan, Lefèvre, eqs. 28–33) with
//! flat output z = [x, y, z, z₄ = tan(ψ/2)].
//!
//! Roll, pitch and yaw come from (29)–(31), thrust from (32). The torques are computed as
//! τ = I ω̇ + ω × Iω with ω = W(η) η̇ and ω̇ = W η̈ + Ẇ η̇, where η̇ and η̈ are exact
//! derivatives of (29)–(31) by second-order jets — the paper's appendix formulas are not
//! transcribed (they are garbled in the available text; `docs/errata.md`).

use super::FlatOutput;
use super::jet::Jet;
use crate::math::{Mat3, Real, Vec3};

/// Parameters the Euler map needs.
#[derive(Clone, Debug, PartialEq)]
pub struct EulerMapParams {
    /// Mass, kg.
    pub mass: Real,
    /// Diagonal inertia (I_xx, I_yy, I_zz), kg·m².
    pub inertia: Vec3,
    /// Gravity, m/s².
    pub gravity: Real,
}

/// Reference states and inputs of the Euler model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerFlatState {
    /// η = (φ, θ, ψ), rad (ZYX).
    pub eta: Vec3,
    /// η̇, rad/s.
    pub eta_dot: Vec3,
    /// η̈, rad/s².
    pub eta_ddot: Vec3,
    /// Body rates ω = W(η) η̇, rad/s.
    pub rates: Vec3,
    /// ω̇, rad/s².
    pub rates_dot: Vec3,
    /// Thrust T, N (32).
    pub thrust_n: Real,
    /// Torques (τ_φ, τ_θ, τ_ψ), N·m (33).
    pub torque: Vec3,
}

/// z₄ = tan(ψ/2) with its first two derivatives, from ψ, ψ̇, ψ̈.
pub fn z4_from_yaw(yaw: Real, yaw_rate: Real, yaw_acc: Real) -> Jet {
    let z = libm::tan(0.5 * yaw);
    let q = 0.5 * (1.0 + z * z);
    let z1 = yaw_rate * q;
    Jet::new(z, z1, yaw_acc * q + yaw_rate * z * z1)
}

/// W(η) of (2): ω = W η̇.
pub fn w_matrix(eta: &Vec3) -> Mat3 {
    let (sp, cp) = libm::sincos(eta.x);
    let (st, ct) = libm::sincos(eta.y);
    Mat3::new(1.0, 0.0, -st, 0.0, cp, sp * ct, 0.0, -sp, cp * ct)
}

/// Ẇ(η, η̇).
pub fn w_dot_matrix(eta: &Vec3, eta_dot: &Vec3) -> Mat3 {
    let (sp, cp) = libm::sincos(eta.x);
    let (st, ct) = libm::sincos(eta.y);
    let (pd, td) = (eta_dot.x, eta_dot.y);
    Mat3::new(
        0.0,
        0.0,
        -ct * td,
        0.0,
        -sp * pd,
        cp * ct * pd - sp * st * td,
        0.0,
        -cp * pd,
        -sp * ct * pd - cp * st * td,
    )
}

/// Roll and pitch of (29)–(30) for an acceleration `acc` (m/s², jets) and z₄ (jet).
pub fn roll_pitch(acc: [Jet; 3], z4: Jet, g: Real) -> (Jet, Jet, Jet) {
    let [ax, ay, az] = acc;
    let azg = az.plus(Jet::constant(g));
    let norm = ax.times(ax).plus(ay.times(ay)).plus(azg.times(azg)).sqrt();
    let one = Jet::constant(1.0);
    let z2 = z4.times(z4);
    let (one_m, one_p) = (one.minus(z2), one.plus(z2));
    // (29): φ = asin((2 z₄ ẍ − (1 − z₄²) ÿ) / ((1 + z₄²) ‖t‖))
    let phi = z4.scale(2.0).times(ax).minus(one_m.times(ay)).over(one_p.times(norm)).asin();
    // (30): θ = atan((1 − z₄²) ẍ + 2 z₄ ÿ) / ((1 + z₄²)(z̈ + g))), as atan2 for z̈ + g < 0.
    let theta = one_m.times(ax).plus(z4.scale(2.0).times(ay)).atan2(one_p.times(azg));
    (phi, theta, norm)
}

/// The map at flat outputs `f` (yaw taken as z₄ = tan(ψ/2)). `None` when the thrust would
/// vanish (free fall) or |ψ| ≥ π, where (29)–(31) are undefined.
pub fn euler_map(p: &EulerMapParams, f: &FlatOutput) -> Option<EulerFlatState> {
    if f.yaw.abs() >= core::f64::consts::PI {
        return None;
    }
    let z4 = z4_from_yaw(f.yaw, f.yaw_rate, f.yaw_acc);
    let acc = [
        Jet::new(f.acc.x, f.jerk.x, f.snap.x),
        Jet::new(f.acc.y, f.jerk.y, f.snap.y),
        Jet::new(f.acc.z, f.jerk.z, f.snap.z),
    ];
    let (phi, theta, norm) = roll_pitch(acc, z4, p.gravity);
    if norm.v <= 1e-9 {
        return None;
    }
    let psi = z4.atan().scale(2.0); // (31)
    let eta = Vec3::new(phi.v, theta.v, psi.v);
    let eta_dot = Vec3::new(phi.d1, theta.d1, psi.d1);
    let eta_ddot = Vec3::new(phi.d2, theta.d2, psi.d2);
    let w = w_matrix(&eta);
    let rates = w * eta_dot;
    let rates_dot = w * eta_ddot + w_dot_matrix(&eta, &eta_dot) * eta_dot;
    let i = p.inertia;
    let torque = i.component_mul(&rates_dot) + rates.cross(&i.component_mul(&rates));
    Some(EulerFlatState { eta, eta_dot, eta_ddot, rates, rates_dot, thrust_n: p.mass * norm.v, torque })
}

/// R = R_z(ψ) R_y(θ) R_x(φ) of (1).
pub fn rotation(eta: &Vec3) -> Mat3 {
    let (sp, cp) = libm::sincos(eta.x);
    let (st, ct) = libm::sincos(eta.y);
    let (ss, cs) = libm::sincos(eta.z);
    Mat3::new(
        ct * cs,
        sp * st * cs - cp * ss,
        cp * st * cs + sp * ss,
        ct * ss,
        sp * st * ss + cp * cs,
        cp * st * ss - sp * cs,
        -st,
        sp * ct,
        cp * ct,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{euler_from_quat, quat_from_matrix};

    /// `math::euler_from_quat` inverts the ZYX matrix of (2).
    #[test]
    fn euler_angles_round_trip_through_the_zyx_matrix() {
        let eta = Vec3::new(0.3, -0.4, 2.5);
        let r = rotation(&eta);
        let back = euler_from_quat(&quat_from_matrix(&r));
        assert!((back - eta).norm() < 1e-12, "{back:?}");
    }
}
