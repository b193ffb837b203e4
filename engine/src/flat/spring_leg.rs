//! Stance-phase flatness of the spring-legged quadrotor (seed 000).
//!
//! Flat outputs: the body position relative to the foot, r = (x, y, z) (2D: (x, z)), and the
//! heading ψ. The engine's map is the Cartesian one, free of the θ = 0 singularity:
//!
//!   F = m (a + g e_z) + k (l − l0) r / l + c l̇ r / l,
//!
//! the thrust force the rotors must produce. The seed's spherical quantities are derived
//! from it — l, θ, φ and their rates from r, ṙ (13); f = F·e_l, τθ = l F·e_θ,
//! τφ = l sin θ F·e_φ (the components of F = f e_l + (τθ / l) e_θ + (τφ / (l sin θ)) e_φ) —
//! and [`seed_map_3d`] / [`seed_map_2d`] transcribe the paper's closed forms (7)–(8) and
//! (13)–(20) so tests can show that both agree.
//!
//! [`vehicle_map`] is the full quadrotor on its leg: the rigid-body map of
//! [`crate::flat::rigid_drag`] with the leg force added to the acceleration, differentiated
//! exactly (forward-mode jets) up to the snap the body rates and angular accelerations need.

use crate::flat::FlatOutput;
use crate::flat::jet::Jet;
use crate::flat::rigid_drag::{AxisHint, RigidFlatState, flat_map};
use crate::math::{Real, Vec3};
use crate::model::rigid_drag::RigidDragParams;
use crate::model::spring_leg::{LegParams, spherical_basis};

/// Below this horizontal distance from the leg's vertical (m) the azimuth φ is taken from
/// the horizontal velocity instead of the position (θ → 0).
const VERTICAL_EPS: Real = 1e-12;

/// What the stance map gives at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StanceState {
    /// Thrust force the rotors must produce, world, N.
    pub thrust_force: Vec3,
    /// Force of the leg on the body, world, N (the ground reaction, through the massless leg).
    pub leg_force: Vec3,
    /// Leg length l, m.
    pub l: Real,
    /// l̇, m/s.
    pub l_dot: Real,
    /// Leg angle from the vertical θ, rad (≥ 0 in 3D; signed in the x–z plane in 2D).
    pub theta: Real,
    /// θ̇, rad/s.
    pub theta_dot: Real,
    /// Azimuth φ, rad (0 in 2D).
    pub phi: Real,
    /// φ̇, rad/s.
    pub phi_dot: Real,
    /// Thrust along the leg f = F·e_l, N.
    pub f: Real,
    /// τθ = l F·e_θ, N·m.
    pub tau_theta: Real,
    /// τφ = l sin θ F·e_φ, N·m.
    pub tau_phi: Real,
    /// Yaw torque τψ = M_zz ψ̈ (9d), N·m.
    pub tau_psi: Real,
}

/// The Cartesian stance map (3D): `out.pos` is r (body relative to foot); `yaw_inertia` is
/// M_zz of (9d). `planar` reports θ signed in the x–z plane and φ = 0 (2D, y must be 0).
pub fn stance_map(leg: &LegParams, out: &FlatOutput, yaw_inertia: Real, planar: bool) -> StanceState {
    let (r, v, a) = (out.pos, out.vel, out.acc);
    let leg_force = leg.leg_force(&r, &v);
    let thrust_force = (a + Vec3::new(0.0, 0.0, leg.gravity)) * leg.mass - leg_force;
    let l = r.norm();
    let l_dot = if l > 0.0 { r.dot(&v) / l } else { 0.0 };
    let rho = libm::hypot(r.x, r.y);
    let (theta, theta_dot, phi, phi_dot) = if planar {
        (libm::atan2(r.x, r.z), if l > 0.0 { (r.z * v.x - r.x * v.z) / (l * l) } else { 0.0 }, 0.0, 0.0)
    } else if rho > VERTICAL_EPS {
        let rho_dot = (r.x * v.x + r.y * v.y) / rho;
        (
            libm::atan2(rho, r.z),
            (r.z * rho_dot - v.z * rho) / (l * l),
            libm::atan2(r.y, r.x),
            (r.x * v.y - r.y * v.x) / (rho * rho),
        )
    } else {
        // On the vertical: θ = 0, the leg leaves it in the direction of the horizontal
        // velocity (φ from ṙ), at θ̇ = ‖(ẋ, ẏ)‖ / l; φ̇ is the limit 0.
        let vh = libm::hypot(v.x, v.y);
        (0.0, if l > 0.0 { vh / l } else { 0.0 }, if vh > 0.0 { libm::atan2(v.y, v.x) } else { 0.0 }, 0.0)
    };
    let (f, tau_theta, tau_phi) = if planar {
        let (s, c) = libm::sincos(theta);
        let (el, et) = (Vec3::new(s, 0.0, c), Vec3::new(c, 0.0, -s));
        (thrust_force.dot(&el), l * thrust_force.dot(&et), 0.0)
    } else {
        let [el, et, ep] = spherical_basis(theta, phi);
        (thrust_force.dot(&el), l * thrust_force.dot(&et), l * libm::sin(theta) * thrust_force.dot(&ep))
    };
    StanceState {
        thrust_force,
        leg_force,
        l,
        l_dot,
        theta,
        theta_dot,
        phi,
        phi_dot,
        f,
        tau_theta,
        tau_phi,
        tau_psi: yaw_inertia * out.yaw_acc,
    }
}

/// The seed's 3D closed forms (13a)–(13c), the first-order rates of Sec. 2.2 and
/// (20a)–(20c), transcribed (undamped): returns (l, θ, φ, l̇, θ̇, φ̇, f, τθ, τφ). Singular
/// on the vertical (x = y = 0), where the paper divides by √(x² + y²).
pub fn seed_map_3d(leg: &LegParams, r: Vec3, v: Vec3, a: Vec3) -> [Real; 9] {
    let (m, g, k, l0) = (leg.mass, leg.gravity, leg.stiffness, leg.rest_length);
    let (x, y, z) = (r.x, r.y, r.z);
    let (xd, yd, zd) = (v.x, v.y, v.z);
    let (xdd, ydd, zdd) = (a.x, a.y, a.z);
    let rho2 = x * x + y * y;
    let rho = libm::sqrt(rho2);
    let l2 = rho2 + z * z;
    let l = libm::sqrt(l2);
    let phi = libm::atan2(y, x);
    let theta = libm::atan2(rho, z);
    let l_dot = (x * xd + y * yd + z * zd) / l;
    let theta_dot = z / l2 * (x * xd + y * yd) / rho - zd * rho / l2;
    let phi_dot = (x * yd - y * xd) / rho2;
    let f = m * (x * xdd + y * ydd + z * zdd + g * z) / l + k * (l - l0);
    let tau_theta = m * (x * xdd * z + y * ydd * z - rho2 * zdd - g * rho2) / rho;
    let tau_phi = -m * y * xdd + m * x * ydd;
    [l, theta, phi, l_dot, theta_dot, phi_dot, f, tau_theta, tau_phi]
}

/// The seed's 2D closed forms (7a)–(7d) and (8a)–(8b), with the errata (7c: l = √(x² + z²);
/// 8b: m g x), θ = atan2(x, z): returns (θ, θ̇, l, l̇, f, τ) (undamped).
pub fn seed_map_2d(leg: &LegParams, x: Real, z: Real, xd: Real, zd: Real, xdd: Real, zdd: Real) -> [Real; 6] {
    let (m, g, k, l0) = (leg.mass, leg.gravity, leg.stiffness, leg.rest_length);
    let l = libm::sqrt(x * x + z * z);
    let theta = libm::atan2(x, z);
    let theta_dot = (z * xd - x * zd) / (x * x + z * z);
    let l_dot = (x * xd + z * zd) / l;
    let f = k * (l - l0) + (m * x * xdd + m * z * zdd + m * g * z) / l;
    let tau = m * z * xdd - m * x * zdd - m * g * x;
    [theta, theta_dot, l, l_dot, f, tau]
}

/// The leg force on the body and its first two time derivatives, exactly (jets), from r
/// up to snap (damping needs ṙ's derivatives: a and j).
pub fn leg_force_jets(leg: &LegParams, out: &FlatOutput) -> [Vec3; 3] {
    let rj: [Jet; 3] = std::array::from_fn(|i| Jet::new(out.pos[i], out.vel[i], out.acc[i]));
    let vj: [Jet; 3] = std::array::from_fn(|i| Jet::new(out.vel[i], out.acc[i], out.jerk[i]));
    let dot = |a: &[Jet; 3], b: &[Jet; 3]| a[0].times(b[0]).plus(a[1].times(b[1])).plus(a[2].times(b[2]));
    let l = dot(&rj, &rj).sqrt();
    if l.v <= 0.0 {
        return [Vec3::zeros(); 3];
    }
    let l_dot = dot(&rj, &vj).over(l);
    // −(k (l − l0) + c l̇) / l, times r.
    let gain =
        l.minus(Jet::constant(leg.rest_length)).scale(leg.stiffness).plus(l_dot.scale(leg.damping)).over(l).scale(-1.0);
    let comps: [Jet; 3] = std::array::from_fn(|i| gain.times(rj[i]));
    [
        Vec3::new(comps[0].v, comps[1].v, comps[2].v),
        Vec3::new(comps[0].d1, comps[1].d1, comps[2].d1),
        Vec3::new(comps[0].d2, comps[1].d2, comps[2].d2),
    ]
}

/// The flat outputs the rigid-body map needs for the vehicle on its leg: position in the
/// world (foot + r), the velocity unchanged, and a − F_leg / m with its first two
/// derivatives, exactly.
pub fn leg_compensated(leg: &LegParams, foot: Vec3, out: &FlatOutput) -> FlatOutput {
    let [fl, fl1, fl2] = leg_force_jets(leg, out);
    let m = leg.mass;
    FlatOutput {
        pos: foot + out.pos,
        acc: out.acc - fl / m,
        jerk: out.jerk - fl1 / m,
        snap: out.snap - fl2 / m,
        ..*out
    }
}

/// The full quadrotor on its leg in stance: the rigid-body flatness map (attitude, thrust,
/// body rates, angular accelerations, torques) with the leg force moved to the acceleration:
/// m (a + g e_z) − F_leg = thrust force, so the rigid map sees a − F_leg / m and its
/// derivatives. `out.pos` is r (relative to `foot`, world). The vehicle must have no rotor
/// drag (its terms would see the shifted acceleration): [`vehicle_map`] zeroes D and k_h.
pub fn vehicle_map(
    rigid: &RigidDragParams,
    leg: &LegParams,
    foot: Vec3,
    out: &FlatOutput,
    hint: &AxisHint,
) -> RigidFlatState {
    let shifted = leg_compensated(leg, foot, out);
    let params = RigidDragParams { drag: Vec3::zeros(), k_h: 0.0, mass: leg.mass, gravity: leg.gravity, ..*rigid };
    flat_map(&params, &shifted, hint)
}
