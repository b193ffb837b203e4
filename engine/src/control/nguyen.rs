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
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// 4.4: T = T̄ and η_ref = η̄ from the flat trajectory, torque controller only.
    FlatAngle,
    /// 4.5: attitude controller for T and η_ref, torques from (33) at η_ref (no angle feedback).
    FlatPosition,
    /// 4.6: attitude controller for T and η_ref, torque controller for τ.
    Combined,
}

/// How 4.5 and 4.6 obtain the rates η̇_ref, η̈_ref of the attitude controller's angles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum AngleRates {
    /// Exact time derivatives of (48): jets through the position law and (29)–(30), from
    /// the reference's derivatives up to snap and the measured acceleration and jerk.
    #[default]
    Exact,
    /// Backward differences of η_ref over the control period (the flat map's rates on the
    /// first update), as the playground did before: kept for comparison.
    BackwardDifference,
}

/// Which heading z₄ the attitude law's roll and pitch (48a)–(48b) are formed with in 4.6.
///
/// The paper writes (48a)–(48b) with z₄, the vehicle's own heading, and (48c) with the
/// reference z̄₄; of 4.5 it says the angles are those of (48) "in terms of z̄₄ instead of
/// z₄", so 4.6 is the one that uses the vehicle's. 4.5 always uses the reference's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Heading {
    /// z₄ of the vehicle: its measured ψ and ψ̇, with the reference's ψ̈ (no sensor gives
    /// the heading's acceleration, and the heading loop keeps it near the reference's).
    #[default]
    Vehicle,
    /// z̄₄ of the reference, as the playground flew 4.6 before the paper's reading was
    /// corrected: kept for comparison.
    Reference,
}

impl Heading {
    /// True for the default, [`Heading::Vehicle`].
    pub fn is_vehicle(&self) -> bool {
        *self == Self::Vehicle
    }
}

/// What the controller measures at an update (ideal sensors, as Sec. 4.6 assumes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// The vehicle's state.
    pub state: EulerState,
    /// Euler rates η̇ = W(η)⁻¹ ω, rad/s.
    pub eta_dot: Vec3,
    /// Acceleration ξ̈ (the accelerometer's specific force plus gravity), m/s².
    pub acc: Vec3,
    /// Jerk ξ⃛, m/s³.
    pub jerk: Vec3,
}

/// The attitude controller's law (48) as jets in time: a* = ξ̈_ref + K_p ε + K_d ε̇ + K_i ∫ε
/// with ε = ξ̄ − ξ, and its exact derivatives ȧ* = ξ⃛_ref + K_p ε̇ + K_d ε̈ + K_i ε,
/// ä* = ξ⁗_ref + K_p ε̈ + K_d ε⃛ + K_i ε̇, carried through (29)–(31) with
/// the heading `z4` (z̄₄ of the reference in 4.5; in 4.6 by default the vehicle's,
/// [`Heading`]); ψ_ref is the reference's (48c).
/// `kin` is the vehicle's position, velocity, acceleration and jerk, `int_e` = ∫ε.
/// Returns (φ_ref, θ_ref, ψ_ref) and ‖a* + g e₃‖ (the thrust over the mass), each a jet.
pub fn angle_reference(
    model: &EulerMapParams,
    gains: &Pid3,
    r: &FlatOutput,
    int_e: &Vec3,
    kin: &[Vec3; 4],
    z4: Jet,
) -> ([Jet; 3], Jet) {
    let [pos, vel, acc, jerk] = kin;
    let e = r.pos - pos;
    let e1 = r.vel - vel;
    let e2 = r.acc - acc;
    let e3 = r.jerk - jerk;
    let a = |i: usize| {
        let (kp, kd, ki) = (gains.kp[i], gains.kd[i], gains.ki[i]);
        Jet::new(
            r.acc[i] + kp * e[i] + kd * e1[i] + ki * int_e[i],
            r.jerk[i] + kp * e1[i] + kd * e2[i] + ki * e[i],
            r.snap[i] + kp * e2[i] + kd * e3[i] + ki * e1[i],
        )
    };
    let (phi, theta, norm) = roll_pitch([a(0), a(1), a(2)], z4, model.gravity);
    ([phi, theta, Jet::new(r.yaw, r.yaw_rate, r.yaw_acc)], norm)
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
    /// How 4.5 and 4.6 differentiate their angle reference.
    pub angle_rates: AngleRates,
    /// The heading 4.6 forms its roll and pitch references with.
    pub heading: Heading,
    int_eta: Vec3,
    int_xi: Vec3,
    prev: Option<(Vec3, Vec3)>,
}

impl NguyenController {
    /// A controller at rest (integrators zero).
    pub fn new(strategy: Strategy, torque: Pid3, attitude: Pid3, model: EulerMapParams) -> Self {
        Self {
            strategy,
            torque,
            attitude,
            model,
            angle_rates: AngleRates::Exact,
            heading: Heading::Vehicle,
            int_eta: Vec3::zeros(),
            int_xi: Vec3::zeros(),
            prev: None,
        }
    }

    /// The same controller differentiating its angle reference by `rates`.
    pub fn with_angle_rates(mut self, rates: AngleRates) -> Self {
        self.angle_rates = rates;
        self
    }

    /// The same controller forming 4.6's roll and pitch references with `heading`.
    pub fn with_heading(mut self, heading: Heading) -> Self {
        self.heading = heading;
        self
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

    /// One update, `dt` seconds after the previous, from the measurement `m`, the
    /// reference flat outputs `r` and their map `flat`.
    pub fn update(&mut self, dt: Real, m: &Measurement, r: &FlatOutput, flat: &EulerFlatState) -> NguyenCommand {
        let x = &m.state;
        let eta_dot = &m.eta_dot;
        let (thrust_n, eta_ref, eta_ref_dot, eta_ref_ddot) = match self.strategy {
            Strategy::FlatAngle => (flat.thrust_n, flat.eta, flat.eta_dot, flat.eta_ddot),
            Strategy::FlatPosition | Strategy::Combined => {
                self.int_xi += (r.pos - x.pos) * dt;
                let kin = [x.pos, x.vel, m.acc, m.jerk];
                let z4 = match (self.strategy, self.heading) {
                    (Strategy::Combined, Heading::Vehicle) => z4_from_yaw(x.eta.z, eta_dot.z, r.yaw_acc),
                    _ => z4_from_yaw(r.yaw, r.yaw_rate, r.yaw_acc),
                };
                let (eta, norm) = angle_reference(&self.model, &self.attitude, r, &self.int_xi, &kin, z4);
                let eta_ref = Vec3::new(eta[0].v, eta[1].v, eta[2].v);
                let (d1, d2) = match self.angle_rates {
                    AngleRates::Exact => {
                        (Vec3::new(eta[0].d1, eta[1].d1, eta[2].d1), Vec3::new(eta[0].d2, eta[1].d2, eta[2].d2))
                    }
                    // Backward differences over the control period (the flat ones first).
                    AngleRates::BackwardDifference => match self.prev {
                        Some((prev, prev_dot)) => {
                            let mut d = eta_ref - prev;
                            d.z = crate::math::wrap_pi(d.z);
                            let d1 = d / dt;
                            (d1, (d1 - prev_dot) / dt)
                        }
                        None => (flat.eta_dot, flat.eta_ddot),
                    },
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
                e.z = crate::math::wrap_pi(e.z);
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

    /// A reference, a vehicle that misses it by a smooth error E(t), and ∫E, in closed form.
    fn scene(t: Real) -> (FlatOutput, Vec3, [Vec3; 4]) {
        let (s, c) = libm::sincos(t);
        let (s7, c7) = libm::sincos(0.7 * t);
        let r = FlatOutput {
            pos: Vec3::new(s, c7, 0.3 * t * t),
            vel: Vec3::new(c, -0.7 * s7, 0.6 * t),
            acc: Vec3::new(-s, -0.49 * c7, 0.6),
            jerk: Vec3::new(-c, 0.343 * s7, 0.0),
            snap: Vec3::new(s, 0.2401 * c7, 0.0),
            yaw: 0.4 * libm::sin(0.5 * t),
            yaw_rate: 0.2 * libm::cos(0.5 * t),
            yaw_acc: -0.1 * libm::sin(0.5 * t),
        };
        let (s2, c2) = libm::sincos(2.0 * t);
        let e = [
            Vec3::new(0.1 * s2, 0.05 * t * t, 0.2 * c),
            Vec3::new(0.2 * c2, 0.1 * t, -0.2 * s),
            Vec3::new(-0.4 * s2, 0.1, -0.2 * c),
            Vec3::new(-0.8 * c2, 0.0, 0.2 * s),
        ];
        let int_e = Vec3::new(0.05 * (1.0 - c2), 0.05 * t * t * t / 3.0, 0.2 * s);
        let kin = [r.pos - e[0], r.vel - e[1], r.acc - e[2], r.jerk - e[3]];
        (r, int_e, kin)
    }

    /// The exact rates of η_ref and of ‖a* + g‖ against central differences of the same law
    /// (48) evaluated along the closed-form scene.
    #[test]
    fn angle_reference_rates_are_the_derivatives_of_the_law() {
        let model = EulerMapParams { mass: 0.5, inertia: Vec3::new(4.856e-3, 4.856e-3, 8.801e-3), gravity: 9.81 };
        let gains = Pid3::table1_attitude();
        let law = |t: Real| {
            let (r, int_e, kin) = scene(t);
            angle_reference(&model, &gains, &r, &int_e, &kin, z4_from_yaw(r.yaw, r.yaw_rate, r.yaw_acc))
        };
        let h = 1e-4;
        for &t in &[0.3, 1.1, 2.4, 3.7] {
            let (eta, norm) = law(t);
            let (eta_p, norm_p) = law(t + h);
            let (eta_m, norm_m) = law(t - h);
            let mut jets: Vec<(Jet, Real, Real)> = (0..3).map(|i| (eta[i], eta_p[i].v, eta_m[i].v)).collect();
            jets.push((norm, norm_p.v, norm_m.v));
            for (k, (j, vp, vm)) in jets.into_iter().enumerate() {
                let d1 = (vp - vm) / (2.0 * h);
                let d2 = (vp - 2.0 * j.v + vm) / (h * h);
                assert!((j.d1 - d1).abs() < 1e-6 * (1.0 + d1.abs()), "t {t} component {k}: d1 {} vs {d1}", j.d1);
                assert!((j.d2 - d2).abs() < 1e-4 * (1.0 + d2.abs()), "t {t} component {k}: d2 {} vs {d2}", j.d2);
            }
            assert!(eta[0].d1.abs() > 0.01 && eta[1].d2.abs() > 0.01, "a scene whose angles move: {eta:?}");
        }
    }

    /// 4.6 forms roll and pitch with the measured heading, 4.5 with the reference's: with
    /// the vehicle turned 0.3 rad off the reference, their references differ, and each
    /// equals the law (48) evaluated with its own z₄.
    #[test]
    fn combined_takes_the_vehicles_heading_and_flat_position_the_references() {
        let model = EulerMapParams { mass: 0.5, inertia: Vec3::new(4.856e-3, 4.856e-3, 8.801e-3), gravity: 9.81 };
        let (r, _, kin) = scene(0.8);
        let state =
            EulerState { pos: kin[0], vel: kin[1], eta: Vec3::new(0.05, -0.04, r.yaw + 0.3), rates: Vec3::zeros() };
        let m = Measurement { state, eta_dot: Vec3::new(0.0, 0.0, r.yaw_rate - 0.1), acc: kin[2], jerk: kin[3] };
        let flat = crate::flat::euler::euler_map(&model, &r).expect("a regular point");
        let dt = 0.01;
        let int_xi = (r.pos - kin[0]) * dt;
        let law = |z4| angle_reference(&model, &Pid3::table1_attitude(), &r, &int_xi, &kin, z4);
        let eta_of = |strategy, heading| {
            let mut c = NguyenController::new(strategy, Pid3::table1_torque(), Pid3::table1_attitude(), model.clone())
                .with_heading(heading);
            c.update(dt, &m, &r, &flat).eta_ref
        };
        let own = law(z4_from_yaw(state.eta.z, m.eta_dot.z, r.yaw_acc)).0;
        let reference = law(z4_from_yaw(r.yaw, r.yaw_rate, r.yaw_acc)).0;
        let combined = eta_of(Strategy::Combined, Heading::Vehicle);
        assert_eq!([combined.x, combined.y, combined.z], [own[0].v, own[1].v, own[2].v]);
        let position = eta_of(Strategy::FlatPosition, Heading::Vehicle);
        assert_eq!([position.x, position.y], [reference[0].v, reference[1].v]);
        assert_eq!(eta_of(Strategy::Combined, Heading::Reference), position);
        assert!((combined.x - position.x).abs() > 1e-3, "the heading matters: {combined:?} vs {position:?}");
        // ψ_ref is the reference's heading (48c) either way.
        assert_eq!(combined.z, r.yaw);
    }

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
