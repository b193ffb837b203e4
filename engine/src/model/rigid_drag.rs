//! Rigid-body quadrotor with linear rotor drag (Faessler, Franchi, Scaramuzza 2018, eqs. 1–5).
//!
//! ```text
//! ṗ = v                                                        (1)
//! v̇ = −g z_W + c z_B − R D Rᵀ v                                (2)
//! Ṙ = R [ω]×                                                   (3)
//! ω̇ = J⁻¹ (τ − ω × Jω − τ_g − A Rᵀ v − B ω)                    (4)
//! c = c_cmd + k_h v_h²,  v_h = vᵀ(x_B + y_B)                    (5)
//! ```
//! Under it sits the rotor layer of [`super::rotors`]: the collective thrust and torques
//! come from four rotor speeds that lag their commands with a first-order time constant.

use super::rotor_drag::RotorDrag;
use super::rotors::RotorParams;
use crate::math::{Mat3, Quat, Real, Vec3, Vec4, matrix_from_quat, normalize_quat};
use nalgebra::Quaternion;

/// Physical parameters of the rigid body and its drag (mass-normalised where stated).
#[derive(Clone, Debug, PartialEq)]
pub struct RigidDragParams {
    /// Mass, kg (Faessler 2018 platform: 0.61).
    pub mass: Real,
    /// Inertia matrix J about the centre of mass in body axes, kg·m².
    pub inertia: Mat3,
    /// Mass-normalised rotor-drag coefficients (d_x, d_y, d_z), 1/s; D = diag(d).
    pub drag: Vec3,
    /// Thrust-model coefficient k_h of (5), 1/m.
    pub k_h: Real,
    /// Matrix A of (4): torque from body velocity, N·s.
    pub a_matrix: Mat3,
    /// Matrix B of (4): torque from body rates, N·m·s.
    pub b_matrix: Mat3,
    /// Gravitational acceleration, m/s².
    pub gravity: Real,
}

impl RigidDragParams {
    /// Applies R D Rᵀ to `v` without forming the product (world coordinates).
    #[inline]
    pub fn drag_accel(&self, r: &Mat3, v: &Vec3) -> Vec3 {
        let vb = r.transpose() * v;
        r * Vec3::new(self.drag.x * vb.x, self.drag.y * vb.y, self.drag.z * vb.z)
    }
}

/// State of the rigid-body plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidState {
    /// Position of the centre of mass in world, m.
    pub pos: Vec3,
    /// Velocity in world, m/s.
    pub vel: Vec3,
    /// Attitude, body → world.
    pub att: Quat,
    /// Body rates in body coordinates, rad/s.
    pub rates: Vec3,
    /// Rotor speeds, rad/s (unused with ideal actuation).
    pub rotor_speeds: Vec4,
}

impl RigidState {
    /// At rest at `pos` with attitude `att`, rotors at `rotor_speeds`.
    pub fn at_rest(pos: Vec3, att: Quat, rotor_speeds: Vec4) -> Self {
        Self { pos, vel: Vec3::zeros(), att, rates: Vec3::zeros(), rotor_speeds }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.pos.iter().all(|x| x.is_finite())
            && self.vel.iter().all(|x| x.is_finite())
            && self.att.coords.iter().all(|x| x.is_finite())
            && self.rates.iter().all(|x| x.is_finite())
            && self.rotor_speeds.iter().all(|x| x.is_finite())
    }
}

/// Time derivative of [`RigidState`]; the quaternion part is q̇ = ½ q ⊗ (0, ω).
#[derive(Clone, Copy, Debug)]
pub struct RigidDeriv {
    pos: Vec3,
    vel: Vec3,
    att: Quaternion<Real>,
    rates: Vec3,
    rotor_speeds: Vec4,
}

/// What drives the plant over one integration step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Actuation {
    /// Collective thrust (N, before the k_h v_h² term) and body torques (N·m) applied
    /// directly: no rotors, no limits, no lag.
    Ideal {
        /// Commanded collective thrust m·c_cmd, N.
        thrust_n: Real,
        /// Body torques, N·m.
        torque: Vec3,
    },
    /// Rotor speed commands, rad/s; the rotors follow with the motor time constant.
    Rotors {
        /// Commanded speed of each rotor, rad/s.
        speed_cmd: Vec4,
    },
}

/// The rigid-body plant: parameters plus an optional rotor layer.
#[derive(Clone, Debug)]
pub struct RigidDragPlant {
    /// Body and drag parameters.
    pub params: RigidDragParams,
    /// Rotor layer; required for [`Actuation::Rotors`].
    pub rotors: RotorParams,
    inertia_inv: Mat3,
    has_ab: bool,
    /// A spring leg with its foot pinned at a ground point: its force acts at the centre of
    /// mass (seed 000's stance, with the full rigid body above it).
    pub contact: Option<LegContact>,
    /// Thrust-dependent rotor drag in place of the in-plane (x, y) part of D; D's z part
    /// stays. `None`: the constant D of (2) (the controller's model).
    pub rotor_drag: Option<RotorDrag>,
}

/// A spring leg whose foot is pinned at `foot` (world, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegContact {
    /// The leg.
    pub leg: crate::model::spring_leg::LegParams,
    /// The contact point, m.
    pub foot: Vec3,
}

impl RigidDragPlant {
    /// Builds the plant; `None` when the inertia is singular.
    pub fn new(params: RigidDragParams, rotors: RotorParams) -> Option<Self> {
        let inertia_inv = params.inertia.try_inverse()?;
        let has_ab = params.a_matrix != Mat3::zeros() || params.b_matrix != Mat3::zeros();
        Some(Self { params, rotors, inertia_inv, has_ab, contact: None, rotor_drag: None })
    }

    /// True when the aerodynamic matrices A or B of (4) are non-zero.
    pub fn has_ab(&self) -> bool {
        self.has_ab
    }

    /// J⁻¹, kg⁻¹·m⁻².
    pub fn inertia_inv(&self) -> &Mat3 {
        &self.inertia_inv
    }

    /// The same plant with per-rotor drag ([`RotorDrag`]) for the in-plane part of D.
    pub fn with_rotor_drag(mut self, drag: Option<RotorDrag>) -> Self {
        self.rotor_drag = drag;
        self
    }

    /// Mass-normalised thrust c of (5) for commanded thrust `thrust_n` (N) at attitude `r`.
    #[inline]
    pub fn total_thrust(&self, thrust_n: Real, r: &Mat3, vel: &Vec3) -> Real {
        let vh = vel.dot(&(r.column(0) + r.column(1)));
        thrust_n / self.params.mass + self.params.k_h * vh * vh
    }

    /// The time derivative of `x` under `u`.
    pub fn deriv(&self, x: &RigidState, u: &Actuation) -> RigidDeriv {
        self.deriv_with(x, u, self.contact.as_ref())
    }

    /// What an accelerometer at the centre of mass measures at `x` under `u`: the specific
    /// force R^T(v̇ + g e_z), body frame, m/s², from the plant's own v̇ (so thrust, the k_h
    /// term, drag and the leg's force, and not gravity).
    pub fn specific_force(&self, x: &RigidState, u: &Actuation, contact: Option<&LegContact>) -> Vec3 {
        let d = self.deriv_with(x, u, contact);
        matrix_from_quat(&x.att).tr_mul(&(d.vel + Vec3::new(0.0, 0.0, self.params.gravity)))
    }

    /// The time derivative of `x` under `u` with the leg `contact` (in place of the plant's
    /// own): the hybrid hopping simulation pins and frees the foot without copying the plant.
    pub fn deriv_with(&self, x: &RigidState, u: &Actuation, contact: Option<&LegContact>) -> RigidDeriv {
        let p = &self.params;
        let r = matrix_from_quat(&x.att);
        let (thrust_n, torque, gyro, speed_dot, speeds) = match *u {
            Actuation::Ideal { thrust_n, torque } => (thrust_n, torque, Vec3::zeros(), Vec4::zeros(), None),
            Actuation::Rotors { speed_cmd } => {
                // Without motor lag the rotor speeds are algebraic: they equal the command.
                let tc = self.rotors.time_constant;
                let speeds = if tc > 0.0 { x.rotor_speeds } else { speed_cmd };
                let (t, tau) = self.rotors.wrench(&speeds);
                let gyro = self.rotors.gyroscopic_torque(&speeds, &x.rates);
                let sd = if tc > 0.0 { (speed_cmd - x.rotor_speeds) / tc } else { Vec4::zeros() };
                (t, tau, gyro, sd, Some(speeds))
            }
        };
        let vb = r.tr_mul(&x.vel);
        let c = thrust_n / p.mass + p.k_h * (vb.x + vb.y) * (vb.x + vb.y);
        let z_b = r.column(2).into_owned();
        let w = x.rates;
        let (drag_b, drag_moment) = match &self.rotor_drag {
            None => (Vec3::new(p.drag.x * vb.x, p.drag.y * vb.y, p.drag.z * vb.z), None),
            Some(rd) => {
                // Ideal actuation has no rotors: four equal speeds giving the thrust.
                let speeds = speeds
                    .unwrap_or_else(|| Vec4::repeat(libm::sqrt(thrust_n.max(0.0) / (4.0 * self.rotors.thrust_coeff))));
                let (f, m) = rd.wrench(&self.rotors, &speeds, &vb, &w);
                (Vec3::new(0.0, 0.0, p.drag.z * vb.z) - f / p.mass, Some(m))
            }
        };
        let mut acc = c * z_b - Vec3::new(0.0, 0.0, p.gravity) - r * drag_b;
        if let Some(lc) = contact {
            acc += lc.leg.leg_force(&(x.pos - lc.foot), &x.vel) / p.mass;
        }
        let mut rhs = torque - w.cross(&(p.inertia * w)) - gyro;
        if let Some(m) = drag_moment {
            rhs += m;
        }
        if self.has_ab {
            rhs -= p.a_matrix * vb + p.b_matrix * w;
        }
        let w_dot = self.inertia_inv * rhs;
        let q = x.att.into_inner();
        let q_dot = q * Quaternion::new(0.0, 0.5 * w.x, 0.5 * w.y, 0.5 * w.z);
        RigidDeriv { pos: x.vel, vel: acc, att: q_dot, rates: w_dot, rotor_speeds: speed_dot }
    }

    /// Linear acceleration (world, m/s²) of state `x` under `u`.
    pub fn accel(&self, x: &RigidState, u: &Actuation) -> Vec3 {
        self.deriv(x, u).vel
    }
}

/// `x + h·d`, with the quaternion taken as a plain 4-vector (renormalised by the caller).
#[inline]
pub fn add_scaled(x: &RigidState, d: &RigidDeriv, h: Real) -> RigidState {
    let q = x.att.into_inner() + d.att * h;
    RigidState {
        pos: x.pos + d.pos * h,
        vel: x.vel + d.vel * h,
        att: Quat::new_unchecked(q),
        rates: x.rates + d.rates * h,
        rotor_speeds: x.rotor_speeds + d.rotor_speeds * h,
    }
}

/// One classical RK4 step of length `h` with the actuation given per stage by `u(t)`,
/// followed by quaternion renormalisation. With a motor time constant of zero the rotor
/// speeds follow their command at every stage.
pub fn rk4_step(
    plant: &RigidDragPlant,
    x: &RigidState,
    t: Real,
    h: Real,
    u: impl FnMut(Real) -> Actuation,
) -> RigidState {
    rk4_step_with(plant, plant.contact.as_ref(), x, t, h, u)
}

/// [`rk4_step`] with the leg `contact` in place of the plant's own.
pub fn rk4_step_with(
    plant: &RigidDragPlant,
    contact: Option<&LegContact>,
    x: &RigidState,
    t: Real,
    h: Real,
    mut u: impl FnMut(Real) -> Actuation,
) -> RigidState {
    let (u0, um, u1) = (u(t), u(t + 0.5 * h), u(t + h));
    let next = crate::ode::rk4(x, h, |tau, xs| {
        let us = if tau == 0.0 {
            &u0
        } else if tau < h {
            &um
        } else {
            &u1
        };
        plant.deriv_with(xs, us, contact)
    });
    match (plant.rotors.time_constant > 0.0, u1) {
        // Without motor lag the rotor speeds are algebraic: they equal the command.
        (false, Actuation::Rotors { speed_cmd }) => RigidState { rotor_speeds: speed_cmd, ..next },
        _ => next,
    }
}

impl crate::ode::OdeState for RigidState {
    type Deriv = RigidDeriv;
    #[inline]
    fn add_scaled(&self, d: &RigidDeriv, h: Real) -> Self {
        add_scaled(self, d, h)
    }
    #[inline]
    fn rk4_sum(k: [&RigidDeriv; 4]) -> RigidDeriv {
        let [k1, k2, k3, k4] = k;
        RigidDeriv {
            pos: k1.pos + (k2.pos + k3.pos) * 2.0 + k4.pos,
            vel: k1.vel + (k2.vel + k3.vel) * 2.0 + k4.vel,
            att: k1.att + (k2.att + k3.att) * 2.0 + k4.att,
            rates: k1.rates + (k2.rates + k3.rates) * 2.0 + k4.rates,
            rotor_speeds: k1.rotor_speeds + (k2.rotor_speeds + k3.rotor_speeds) * 2.0 + k4.rotor_speeds,
        }
    }
    #[inline]
    fn project(self) -> Self {
        RigidState { att: normalize_quat(self.att.into_inner()), ..self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> RigidDragPlant {
        RigidDragPlant::new(
            RigidDragParams {
                mass: 0.61,
                inertia: Mat3::from_diagonal(&Vec3::new(2.5e-3, 2.1e-3, 4.3e-3)),
                drag: Vec3::new(0.5, 0.4, 0.0),
                k_h: 0.0,
                a_matrix: Mat3::zeros(),
                b_matrix: Mat3::zeros(),
                gravity: 9.81,
            },
            RotorParams {
                arm_length: 0.12,
                thrust_coeff: 1e-6,
                torque_coeff: 1.6e-8,
                speed_min: 0.0,
                speed_max: 3000.0,
                time_constant: 0.0,
                rotor_inertia: 0.0,
            },
        )
        .unwrap()
    }

    #[test]
    fn free_fall_matches_closed_form() {
        let p = plant();
        let mut x = RigidState::at_rest(Vec3::zeros(), Quat::identity(), Vec4::zeros());
        let u = Actuation::Ideal { thrust_n: 0.0, torque: Vec3::zeros() };
        let h = 0.01;
        for k in 0..100 {
            x = rk4_step(&p, &x, k as Real * h, h, |_| u);
        }
        // Vertical drag d_z = 0: exact parabola.
        assert!((x.pos.z + 0.5 * 9.81).abs() < 1e-12);
        assert!((x.vel.z + 9.81).abs() < 1e-12);
    }

    #[test]
    fn horizontal_drag_decays_velocity_exponentially() {
        let p = plant();
        let mut x = RigidState::at_rest(Vec3::zeros(), Quat::identity(), Vec4::zeros());
        x.vel = Vec3::new(2.0, 0.0, 0.0);
        let u = Actuation::Ideal { thrust_n: 0.61 * 9.81, torque: Vec3::zeros() };
        let h = 0.001;
        for k in 0..1000 {
            x = rk4_step(&p, &x, k as Real * h, h, |_| u);
        }
        assert!((x.vel.x - 2.0 * libm::exp(-0.5)).abs() < 1e-10, "{}", x.vel.x);
        assert!(x.vel.z.abs() < 1e-12);
    }

    /// The per-rotor drag plant at hover speeds, level and not rotating, accelerates as the
    /// constant-D plant; raised hubs add the moment h × F about the centre of mass.
    #[test]
    fn rotor_drag_plant_at_hover_is_the_constant_d_plant() {
        use crate::model::rotor_drag::RotorDrag;
        let constant = plant();
        let hover = libm::sqrt(0.61 * 9.81 / (4.0 * constant.rotors.thrust_coeff));
        let per_rotor = |h: Real| plant().with_rotor_drag(Some(RotorDrag::equivalent_to(0.5, 0.4, 0.61, hover, h)));
        let mut x = RigidState::at_rest(Vec3::zeros(), Quat::identity(), Vec4::repeat(hover));
        x.vel = Vec3::new(2.0, -1.0, 0.5);
        let u = Actuation::Rotors { speed_cmd: Vec4::repeat(hover) };
        let (a, b) = (constant.deriv(&x, &u), per_rotor(0.0).deriv(&x, &u));
        assert!((a.vel - b.vel).norm() < 1e-12, "{:?} vs {:?}", a.vel, b.vel);
        assert!((a.rates - b.rates).norm() < 1e-12);
        // Drag (−0.5·2, +0.4·1)·m N at the hubs 3 cm up: moment (−h F_y, h F_x, 0).
        let c = per_rotor(0.03).deriv(&x, &u);
        let f = Vec3::new(-0.5 * 2.0, 0.4, 0.0) * 0.61;
        let expected = Vec3::new(-0.03 * f.y / 2.5e-3, 0.03 * f.x / 2.1e-3, 0.0);
        assert!((c.rates - expected).norm() < 1e-9, "{:?} vs {expected:?}", c.rates);
        assert!((c.vel - a.vel).norm() < 1e-12, "the moment does not change the force");
        // Ideal actuation stands for four equal rotors giving the thrust.
        let ideal = Actuation::Ideal { thrust_n: 0.61 * 9.81, torque: Vec3::zeros() };
        assert!((per_rotor(0.0).deriv(&x, &ideal).vel - constant.deriv(&x, &ideal).vel).norm() < 1e-12);
    }
}
