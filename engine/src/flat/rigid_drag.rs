//! Flatness map of the quadrotor with linear rotor drag (Faessler, Franchi, Scaramuzza
//! 2018, Sec. IV; technical report Sec. 3), with the special cases of the report's Sec. 4.
//!
//! Flat outputs: position p and heading ψ. Outputs: attitude R, mass-normalised thrust c
//! and its command c_cmd, ċ, body rates ω, angular accelerations ω̇ and torques τ.

use super::FlatOutput;
use crate::math::{Mat3, Quat, Real, Vec3, quat_from_matrix};
use crate::model::RigidDragParams;
use crate::model::rotors::Mixer;

/// Norms below this are treated as zero by the special-case logic.
pub const SINGULAR_EPS: Real = 1e-9;

/// The report's Sec. 4 rule for a vanishing A₂ or B₁C₃ − B₃C₁ (both of the order of the
/// thrust c), relative to the problem's scale: below this fraction of g the body rates and
/// angular accelerations are set to zero. An absolute 10⁻⁹ would let a reference passing
/// through free fall ask for ω ≈ ⃛p / c, millions of rad/s, a sample away from the zero.
pub const SINGULAR_THRUST_FRACTION: Real = 1e-3;

/// Which special cases of the report's Sec. 4 were hit for one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Singularities {
    /// y_C × α = 0: x_B was taken from the hint projected into the x_C–z_C plane (109),
    /// or set to x_C.
    pub x_axis_fallback: bool,
    /// β × x_B = 0: y_B was taken from the hint's z_B (110), or set to y_C.
    pub y_axis_fallback: bool,
    /// z_Wᵀα < 0: inverted flight; the heading of the result is off by 180° (report Sec. 4).
    pub inverted: bool,
    /// A₂ = 0 or B₁C₃ − B₃C₁ = 0: ω and ω̇ set to zero (ballistic flight).
    pub rates_zeroed: bool,
}

impl Singularities {
    /// True when any special case was hit.
    pub fn any(&self) -> bool {
        self.x_axis_fallback || self.y_axis_fallback || self.inverted || self.rates_zeroed
    }
}

/// The estimated body axes (world coordinates) used to resolve the x_B and y_B
/// ambiguities of the special cases; hover axes when nothing better is known.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisHint {
    /// Estimated body x-axis.
    pub x_b: Vec3,
    /// Estimated body z-axis.
    pub z_b: Vec3,
}

impl Default for AxisHint {
    fn default() -> Self {
        Self { x_b: Vec3::x(), z_b: Vec3::z() }
    }
}

impl AxisHint {
    /// Axes of the rotation matrix `r`.
    pub fn from_matrix(r: &Mat3) -> Self {
        Self { x_b: r.column(0).into_owned(), z_b: r.column(2).into_owned() }
    }
}

/// Reference states and inputs of the rigid-drag model along a flat trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidFlatState {
    /// Attitude R = [x_B y_B z_B], body → world.
    pub rot: Mat3,
    /// The same attitude as a unit quaternion.
    pub att: Quat,
    /// Mass-normalised collective thrust c, m/s² (14).
    pub thrust: Real,
    /// Commanded mass-normalised thrust c_cmd = c − k_h v_h², m/s² (15).
    pub thrust_cmd: Real,
    /// ċ, m/s³ (29).
    pub thrust_dot: Real,
    /// Body rates ω, rad/s (66)–(68).
    pub rates: Vec3,
    /// Angular accelerations ω̇, rad/s² (103)–(105).
    pub rates_dot: Vec3,
    /// Torque input τ = Jω̇ + ω × Jω + A Rᵀv + Bω (4), N·m, without the rotors' τ_g.
    pub torque: Vec3,
    /// Special cases met.
    pub singular: Singularities,
}

/// Evaluates the flatness map for model `params` at flat outputs `f`.
///
/// `hint` resolves the axis ambiguities of the special cases (pass the estimated attitude
/// in a controller, the previous reference attitude along a trajectory). Never returns
/// NaN for finite input.
///
/// ```
/// use quadflat_engine::flat::FlatOutput;
/// use quadflat_engine::flat::rigid_drag::{AxisHint, flat_map};
/// use quadflat_engine::math::Vec3;
/// use quadflat_engine::scenario::presets;
///
/// let setup = presets::faessler_circle().validate().unwrap();
/// let model = &setup.rigid().unwrap().plant.params;
/// // Hovering: level attitude, thrust = g, no rates.
/// let m = flat_map(model, &FlatOutput::hover(Vec3::new(0.0, 0.0, 1.0), 0.0), &AxisHint::default());
/// assert!((m.thrust - 9.81).abs() < 1e-12);
/// assert!(m.rates.norm() < 1e-12 && !m.singular.any());
/// ```
pub fn flat_map(params: &RigidDragParams, f: &FlatOutput, hint: &AxisHint) -> RigidFlatState {
    let d = params.drag;
    let g_vec = Vec3::new(0.0, 0.0, params.gravity);
    let (sy, cy) = libm::sincos(f.yaw);
    let x_c = Vec3::new(cy, sy, 0.0);
    let y_c = Vec3::new(-sy, cy, 0.0);
    let mut singular = Singularities::default();

    // (7), (8)
    let alpha = f.acc + g_vec + d.x * f.vel;
    let beta = f.acc + g_vec + d.y * f.vel;
    singular.inverted = alpha.z < 0.0;

    // (11) with the fallback (109)
    let xt = y_c.cross(&alpha);
    let xt_n = xt.norm();
    let x_b = if xt_n > SINGULAR_EPS {
        xt / xt_n
    } else {
        singular.x_axis_fallback = true;
        let proj = hint.x_b - hint.x_b.dot(&y_c) * y_c;
        let n = proj.norm();
        if n > SINGULAR_EPS { proj / n } else { x_c }
    };
    // (12) with the fallback (110)
    let yt = beta.cross(&x_b);
    let yt_n = yt.norm();
    let y_b = if yt_n > SINGULAR_EPS {
        yt / yt_n
    } else {
        singular.y_axis_fallback = true;
        let c = hint.z_b.cross(&x_b);
        let n = c.norm();
        if n > SINGULAR_EPS {
            c / n
        } else {
            // y_C is perpendicular to x_B by construction of x_B.
            y_c
        }
    };
    let z_b = x_b.cross(&y_b); // (13)
    let rot = Mat3::from_columns(&[x_b, y_b, z_b]);

    // (14), (15)
    let c = z_b.dot(&(f.acc + g_vec + d.z * f.vel));
    let vh = f.vel.dot(&(x_b + y_b));
    let c_cmd = c - params.k_h * vh * vh;

    // Body rates, (63)–(77) with the corrected denominator B₁C₃ − B₃C₁.
    let (xv, yv, zv) = (x_b.dot(&f.vel), y_b.dot(&f.vel), z_b.dot(&f.vel));
    let b1 = c - (d.z - d.x) * zv;
    let c1 = -(d.x - d.y) * yv;
    let d1 = x_b.dot(&f.jerk) + d.x * x_b.dot(&f.acc);
    let a2 = c + (d.y - d.z) * zv;
    let c2 = (d.x - d.y) * xv;
    let d2 = -y_b.dot(&f.jerk) - d.y * y_b.dot(&f.acc);
    let b3 = -y_c.dot(&z_b);
    let c3 = y_c.cross(&z_b).norm();
    let d3 = f.yaw_rate * x_c.dot(&x_b);
    let den = b1 * c3 - b3 * c1;

    let solve = |e1: Real, e2: Real, e3: Real| -> Vec3 {
        let wy = (-c1 * e3 + c3 * e1) / den;
        let wz = (b1 * e3 - b3 * e1) / den;
        let wx = (e2 - c2 * wz) / a2;
        Vec3::new(wx, wy, wz)
    };

    let small = SINGULAR_THRUST_FRACTION * params.gravity;
    let (rates, rates_dot, c_dot) = if a2.abs() > small && den.abs() > small {
        let w = solve(d1, d2, d3);
        // (99)
        let c_dot = z_b.dot(&f.jerk) + w.x * (d.y - d.z) * yv + w.y * (d.z - d.x) * xv + d.z * z_b.dot(&f.acc);
        // ξ of (79) in body coordinates, with [ω]× x = ω × x and [ω]×ᵀ x = −ω × x:
        // Rᵀξ = (ω̂²D + Dω̂² + 2ω̂Dω̂ᵀ) Rᵀv + 2(ω̂D + Dω̂ᵀ) Rᵀa + D Rᵀj.
        let dm = |x: Vec3| Vec3::new(d.x * x.x, d.y * x.y, d.z * x.z);
        let vb = Vec3::new(xv, yv, zv);
        let ab = rot.tr_mul(&f.acc);
        let jb = rot.tr_mul(&f.jerk);
        let wxv = w.cross(&vb);
        let xi_b = w.cross(&w.cross(&dm(vb))) + dm(w.cross(&wxv)) - 2.0 * w.cross(&dm(wxv))
            + 2.0 * (w.cross(&dm(ab)) - dm(w.cross(&ab)))
            + dm(jb);
        let (xi_x, xi_y) = (xi_b.x, xi_b.y);
        // (106)–(108)
        let e1 = x_b.dot(&f.snap) - 2.0 * c_dot * w.y - c * w.x * w.z + xi_x;
        let e2 = -y_b.dot(&f.snap) - 2.0 * c_dot * w.x + c * w.y * w.z - xi_y;
        let e3 = f.yaw_acc * x_c.dot(&x_b) + 2.0 * f.yaw_rate * w.z * x_c.dot(&y_b)
            - 2.0 * f.yaw_rate * w.y * x_c.dot(&z_b)
            - w.x * w.y * y_c.dot(&y_b)
            - w.x * w.z * y_c.dot(&z_b);
        (w, solve(e1, e2, e3), c_dot)
    } else {
        singular.rates_zeroed = true;
        (Vec3::zeros(), Vec3::zeros(), z_b.dot(&f.jerk))
    };

    let torque = params.inertia * rates_dot
        + rates.cross(&(params.inertia * rates))
        + params.a_matrix * (rot.transpose() * f.vel)
        + params.b_matrix * rates;

    RigidFlatState {
        rot,
        att: quat_from_matrix(&rot),
        thrust: c,
        thrust_cmd: c_cmd,
        thrust_dot: c_dot,
        rates,
        rates_dot,
        torque,
        singular,
    }
}

/// Torque including the rotors' gyroscopic term, and the rotor speeds (rad/s, unlimited)
/// that realise the reference `state` for a vehicle of mass `mass`.
///
/// τ_g = ω × (0, 0, h) depends on the speeds through the rotors' angular momentum
/// h = −J_r Σ sᵢ ϖᵢ, and the speeds depend on τ_g: the scalar h is solved by Newton's method.
pub fn rotor_inputs(state: &RigidFlatState, mass: Real, mixer: &Mixer) -> (Vec3, nalgebra::Vector4<Real>) {
    let thrust_n = mass * state.thrust_cmd;
    let rotors = mixer.params();
    if rotors.rotor_inertia == 0.0 {
        return (state.torque, mixer.speeds_unlimited(thrust_n, &state.torque));
    }
    let w = state.rates;
    let dir = Vec3::new(w.y, -w.x, 0.0); // τ_g = h · dir
    let jr = rotors.rotor_inertia;
    let f0 = mixer.rotor_thrusts(thrust_n, &state.torque);
    let g = mixer.rotor_thrusts(0.0, &dir);
    let momentum = |h: Real| -> (Real, Real) {
        // h − J_r Σ(−sᵢ ϖᵢ(h)) and its derivative in h.
        let (mut sum, mut dsum) = (0.0, 0.0);
        for i in 0..4 {
            let fi = (f0[i] + h * g[i]).max(0.0);
            let wi = libm::sqrt(fi / rotors.thrust_coeff);
            sum += -crate::model::rotors::YAW_SIGN[i] * wi;
            if wi > 0.0 {
                dsum += -crate::model::rotors::YAW_SIGN[i] * g[i] / (2.0 * rotors.thrust_coeff * wi);
            }
        }
        (h - jr * sum, 1.0 - jr * dsum)
    };
    let mut h = 0.0;
    for _ in 0..30 {
        let (r, dr) = momentum(h);
        let step = if dr.abs() > 1e-12 { r / dr } else { r };
        h -= step;
        if step.abs() <= 1e-15 * (1.0 + h.abs()) {
            break;
        }
    }
    let torque = state.torque + h * dir;
    (torque, mixer.speeds_unlimited(thrust_n, &torque))
}
