//! Nguyen, Prodan, Lefèvre, Sec. 4: the computed-torque controller (38)–(41), the attitude
//! controller by feedback linearisation (48)–(51), and the three tracking strategies:
//! flat angle tracking (4.4), flat position tracking (4.5), combined (4.6).

use crate::flat::FlatOutput;
use crate::flat::euler::{EulerFlatState, EulerMapParams, roll_pitch, w_dot_matrix, w_matrix, z4_from_yaw};
use crate::flat::jet::Jet;
use crate::math::{Real, Vec3};
use crate::model::euler_quad::EulerState;

/// Which references feed which loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// 4.4: T = T̄ and η_ref = η̄ from the flat trajectory, torque controller only.
    FlatAngle,
    /// 4.5: attitude controller for T and η_ref, torques from (33) at η_ref (no angle feedback).
    FlatPosition,
    /// 4.6: attitude controller for T and η_ref, torque controller for τ.
    Combined,
}

/// Diagonal PID gains (K_p, K_d, K_i).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pid3 {
    /// K_p diagonal.
    pub kp: Vec3,
    /// K_d diagonal.
    pub kd: Vec3,
    /// K_i diagonal.
    pub ki: Vec3,
}

impl Pid3 {
    /// Table 1, torque controller: K_p = 225, K_d = 30, K_i = 0 on every axis.
    pub fn table1_torque() -> Self {
        Self { kp: Vec3::repeat(225.0), kd: Vec3::repeat(30.0), ki: Vec3::zeros() }
    }
    /// Table 1, attitude controller: K_p = (25, 25, 9), K_d = (10, 10, 6), K_i = (1, 1, 0.3).
    pub fn table1_attitude() -> Self {
        Self { kp: Vec3::new(25.0, 25.0, 9.0), kd: Vec3::new(10.0, 10.0, 6.0), ki: Vec3::new(1.0, 1.0, 0.3) }
    }
}

/// Proposition 1 (K_p, K_d, K_i > 0 and K_p K_d > K_i) checked per axis for the error
/// dynamics (41)/(51). Returns (violations, notes); K_i = 0 is a note: the error dynamics
/// are then second order, stable for K_p, K_d > 0, and the proposition does not apply.
pub fn proposition1(name: &str, g: &Pid3) -> (Vec<String>, Vec<String>) {
    let (mut bad, mut notes) = (Vec::new(), Vec::new());
    for a in 0..3 {
        let (kp, kd, ki) = (g.kp[a], g.kd[a], g.ki[a]);
        if kp <= 0.0 || kd <= 0.0 || ki < 0.0 {
            bad.push(format!("{name} axis {a}: K_p = {kp}, K_d = {kd}, K_i = {ki} must be positive (Proposition 1)"));
        } else if ki == 0.0 {
            notes.push(format!("{name} axis {a}: K_i = 0, integral action off (PD error dynamics, stable)"));
        } else if kp * kd <= ki {
            bad.push(format!("{name} axis {a}: K_p·K_d = {} ≤ K_i = {ki} violates Proposition 1", kp * kd));
        }
    }
    (bad, notes)
}

/// One control update's outputs.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NguyenCommand {
    /// Thrust, N.
    pub thrust_n: Real,
    /// Torques (τ_φ, τ_θ, τ_ψ), N·m.
    pub torque: Vec3,
    /// Angle reference η_ref, rad.
    pub eta_ref: Vec3,
    /// Its rate estimate, rad/s.
    pub eta_ref_dot: Vec3,
    /// Its second derivative estimate, rad/s².
    pub eta_ref_ddot: Vec3,
}

/// The controller with its integrator and reference-derivative memory.
#[derive(Clone, Debug, PartialEq)]
pub struct NguyenController {
    /// Strategy.
    pub strategy: Strategy,
    /// Torque controller gains (4.2).
    pub torque: Pid3,
    /// Attitude controller gains (4.3).
    pub attitude: Pid3,
    /// The model the controller inverts.
    pub model: EulerMapParams,
    int_eta: Vec3,
    int_xi: Vec3,
    prev: Option<(Vec3, Vec3)>,
}

fn wrap(a: Real) -> Real {
    let two_pi = 2.0 * core::f64::consts::PI;
    a - two_pi * libm::floor((a + core::f64::consts::PI) / two_pi)
}

impl NguyenController {
    /// A controller at rest (integrators zero).
    pub fn new(strategy: Strategy, torque: Pid3, attitude: Pid3, model: EulerMapParams) -> Self {
        Self { strategy, torque, attitude, model, int_eta: Vec3::zeros(), int_xi: Vec3::zeros(), prev: None }
    }

    /// Rotation dynamics (38): τ = M(η) a + V(η, η̇), M = I W, V = I Ẇ η̇ + (W η̇) × (I W η̇).
    fn rotation_dynamics(&self, eta: &Vec3, eta_dot: &Vec3, eta_acc: &Vec3) -> Vec3 {
        let i = self.model.inertia;
        let w = w_matrix(eta);
        let omega = w * eta_dot;
        i.component_mul(&(w * eta_acc))
            + i.component_mul(&(w_dot_matrix(eta, eta_dot) * eta_dot))
            + omega.cross(&i.component_mul(&omega))
    }

    /// One update, `dt` seconds after the previous: state `x` with Euler rates `eta_dot`,
    /// reference flat outputs `r` and their map `flat`.
    pub fn update(
        &mut self,
        dt: Real,
        x: &EulerState,
        eta_dot: &Vec3,
        r: &FlatOutput,
        flat: &EulerFlatState,
    ) -> NguyenCommand {
        let (thrust_n, eta_ref, eta_ref_dot, eta_ref_ddot) = match self.strategy {
            Strategy::FlatAngle => (flat.thrust_n, flat.eta, flat.eta_dot, flat.eta_ddot),
            Strategy::FlatPosition | Strategy::Combined => {
                // (48)–(50): a* = ξ̈_ref + K_p ε + K_d ε̇ + K_i ∫ε.
                let e = r.pos - x.pos;
                let e_dot = r.vel - x.vel;
                self.int_xi += e * dt;
                let g = &self.attitude;
                let a = r.acc + g.kp.component_mul(&e) + g.kd.component_mul(&e_dot) + g.ki.component_mul(&self.int_xi);
                let z4 = z4_from_yaw(r.yaw, 0.0, 0.0);
                let (phi, theta, norm) = roll_pitch(
                    [Jet::constant(a.x), Jet::constant(a.y), Jet::constant(a.z)],
                    Jet::constant(z4.v),
                    self.model.gravity,
                );
                let eta_ref = Vec3::new(phi.v, theta.v, r.yaw);
                // The reference's rates by backward differences over the control period
                // (the flat ones on the first update).
                let (d1, d2) = match self.prev {
                    Some((prev, prev_dot)) => {
                        let mut d = eta_ref - prev;
                        d.z = wrap(d.z);
                        let d1 = d / dt;
                        (d1, (d1 - prev_dot) / dt)
                    }
                    None => (flat.eta_dot, flat.eta_ddot),
                };
                self.prev = Some((eta_ref, d1));
                (self.model.mass * norm.v, eta_ref, d1, d2)
            }
        };
        let torque = match self.strategy {
            // (33) at η_ref: no angle feedback.
            Strategy::FlatPosition => self.rotation_dynamics(&eta_ref, &eta_ref_dot, &eta_ref_ddot),
            // (39)–(40): τ = M(η) τ' + V(η, η̇), τ' = η̈_ref + K_d ε̇ + K_p ε + K_i ∫ε.
            Strategy::FlatAngle | Strategy::Combined => {
                let mut e = eta_ref - x.eta;
                e.z = wrap(e.z);
                let e_dot = eta_ref_dot - eta_dot;
                self.int_eta += e * dt;
                let g = &self.torque;
                let servo = eta_ref_ddot
                    + g.kd.component_mul(&e_dot)
                    + g.kp.component_mul(&e)
                    + g.ki.component_mul(&self.int_eta);
                self.rotation_dynamics(&x.eta, eta_dot, &servo)
            }
        };
        NguyenCommand { thrust_n, torque, eta_ref, eta_ref_dot, eta_ref_ddot }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proposition1_flags_what_it_should() {
        let (bad, notes) = proposition1("torque", &Pid3::table1_torque());
        assert!(bad.is_empty() && notes.len() == 3);
        let (bad, _) = proposition1("attitude", &Pid3::table1_attitude());
        assert!(bad.is_empty());
        let g = Pid3 { kp: Vec3::new(1.0, 2.0, -1.0), kd: Vec3::new(1.0, 1.0, 1.0), ki: Vec3::new(2.0, 1.0, 0.1) };
        let (bad, _) = proposition1("attitude", &g);
        // axis 0: 1·1 ≤ 2; axis 1: 2·1 > 1 is fine; axis 2: K_p < 0.
        assert_eq!(bad.len(), 2, "{bad:?}");
        assert!(bad[0].contains("axis 0") && bad[1].contains("axis 2"));
    }
}
