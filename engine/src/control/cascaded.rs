//! Faessler's drag-aware cascaded controller (Faessler, Franchi, Scaramuzza 2018, Sec. V).
//!
//! High level (paper: 55 Hz): position control (31)–(36) with the rotor-drag acceleration
//! a_rd and the thrust model, tilt-prioritised attitude control for ω_fb, feed-forward
//! ω_ref and ω̇_ref from the flatness map: ω_des = ω_fb + ω_ref (37), ω̇_des = ω̇_ref (38).
//! Low level (paper: 4 kHz): body-rate control to torques with ω̇ feed-forward and the
//! gyroscopic term, τ = J (K_ω (ω_des − ω) + ω̇_des) + ω × Jω.

use crate::flat::FlatOutput;
use crate::flat::rigid_drag::{AxisHint, RigidFlatState, SINGULAR_EPS, flat_map};
use crate::math::{Mat3, Quat, Real, Vec3, matrix_from_quat, quat_from_matrix, sqrt};
use crate::model::RigidDragParams;
use crate::model::rigid_drag::RigidState;

/// Gains of the cascade. Defaults after the open-source controller that accompanies the
/// paper (rpg_quadrotor_control): K_pos = diag(10, 10, 15), K_vel = diag(4, 4, 6).
#[derive(Clone, Debug, PartialEq)]
pub struct CascadedGains {
    /// Position gains K_pos (32), 1/s².
    pub kp: Vec3,
    /// Velocity gains K_vel (32), 1/s.
    pub kd: Vec3,
    /// Tilt (roll/pitch) attitude gain, 1/s.
    pub k_tilt: Real,
    /// Yaw attitude gain, 1/s.
    pub k_yaw: Real,
    /// Body-rate loop gains K_ω, 1/s.
    pub k_rate: Vec3,
    /// Body-rate loop derivative gains (on ω̇_ref − ω̇); zero: P plus feed-forward.
    pub k_rate_d: Vec3,
}

impl Default for CascadedGains {
    fn default() -> Self {
        Self {
            kp: Vec3::new(10.0, 10.0, 15.0),
            kd: Vec3::new(4.0, 4.0, 6.0),
            k_tilt: 12.0,
            k_yaw: 5.0,
            k_rate: Vec3::new(30.0, 30.0, 12.0),
            k_rate_d: Vec3::zeros(),
        }
    }
}

/// What the high-level loop sends to the body-rate loop, with the reference it used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HighLevelCommand {
    /// Commanded mass-normalised collective thrust c_cmd (36), m/s², ≥ 0.
    pub thrust_cmd: Real,
    /// Desired attitude R_des (33)–(35).
    pub att_des: Quat,
    /// Desired body rates ω_des (37), rad/s.
    pub rates_des: Vec3,
    /// Desired angular accelerations ω̇_des (38), rad/s².
    pub rates_dot_des: Vec3,
    /// Desired acceleration a_des (31) including g z_W, m/s².
    pub acc_des: Vec3,
    /// Flatness-map reference at the controller's model.
    pub reference: RigidFlatState,
}

/// The cascaded controller and the model it believes in.
#[derive(Clone, Debug)]
pub struct CascadedController {
    /// Gains.
    pub gains: CascadedGains,
    /// The controller's model: inertia, gravity and — when drag compensation is on — the
    /// drag coefficients and k_h; with it off they are zero.
    pub model: RigidDragParams,
    /// Largest tilt of the desired thrust from the vertical, rad: a desired acceleration
    /// outside that cone (or pointing down) keeps its vertical part and has its horizontal
    /// part shortened. π (the default, as in the paper) leaves it alone.
    pub max_tilt: Real,
}

impl CascadedController {
    /// Builds a controller with `gains` and model `model`.
    pub fn new(gains: CascadedGains, model: RigidDragParams) -> Self {
        Self { gains, model, max_tilt: core::f64::consts::PI }
    }

    /// The same controller with the desired thrust kept within `max_tilt` (rad) of the
    /// vertical.
    pub fn with_max_tilt(self, max_tilt: Real) -> Self {
        Self { max_tilt, ..self }
    }

    /// The high-level loop: position, thrust and attitude control for the estimated state
    /// `est` and the reference flat outputs `r`.
    pub fn high_level(&self, est: &RigidState, r: &FlatOutput) -> HighLevelCommand {
        let rot_est = matrix_from_quat(&est.att);
        let reference = flat_map(&self.model, r, &AxisHint::from_matrix(&rot_est));
        let g = &self.gains;
        // (32)
        let e_p = est.pos - r.pos;
        let e_v = est.vel - r.vel;
        let a_fb = -g.kp.component_mul(&e_p) - g.kd.component_mul(&e_v);
        // a_rd = −R_ref D R_refᵀ v_ref
        let a_rd = -self.model.drag_accel(&reference.rot, &r.vel);
        // (31)
        let mut acc_des = a_fb + r.acc - a_rd + Vec3::new(0.0, 0.0, self.model.gravity);
        if self.max_tilt < core::f64::consts::FRAC_PI_2 {
            // Never ask to fly upside down; at most max_tilt from the vertical.
            acc_des.z = acc_des.z.max(1e-3 * self.model.gravity);
            let h = libm::hypot(acc_des.x, acc_des.y);
            let h_max = acc_des.z * libm::tan(self.max_tilt);
            if h > h_max {
                acc_des.x *= h_max / h;
                acc_des.y *= h_max / h;
            }
        }

        // (33)–(35)
        let (sy, cy) = libm::sincos(r.yaw);
        let y_c = Vec3::new(-sy, cy, 0.0);
        let n = acc_des.norm();
        let z_des = if n > SINGULAR_EPS { acc_des / n } else { Vec3::z() };
        let xt = y_c.cross(&z_des);
        let x_des = if xt.norm() > SINGULAR_EPS {
            xt.normalize()
        } else {
            // As (109): the estimated x-axis projected off y_C, else x_C.
            let xe = rot_est.column(0).into_owned();
            let proj = xe - xe.dot(&y_c) * y_c;
            if proj.norm() > SINGULAR_EPS { proj.normalize() } else { Vec3::new(cy, sy, 0.0) }
        };
        let y_des = z_des.cross(&x_des);
        let att_des = quat_from_matrix(&Mat3::from_columns(&[x_des, y_des, z_des]));

        // (36) with the estimated body axes.
        let x_b = rot_est.column(0).into_owned();
        let y_b = rot_est.column(1).into_owned();
        let z_b = rot_est.column(2).into_owned();
        let vh = est.vel.dot(&(x_b + y_b));
        let thrust_cmd = (acc_des.dot(&z_b) - self.model.k_h * vh * vh).max(0.0);

        let rates_fb = tilt_prioritized(&est.att, &att_des, g.k_tilt, g.k_yaw);
        HighLevelCommand {
            thrust_cmd,
            att_des,
            rates_des: rates_fb + reference.rates,
            rates_dot_des: reference.rates_dot,
            acc_des,
            reference,
        }
    }

    /// The body-rate loop: torque for measured body rates `rates` (rad/s).
    #[inline]
    pub fn rate_loop(&self, rates: &Vec3, cmd: &HighLevelCommand) -> Vec3 {
        let j = &self.model.inertia;
        let e = cmd.rates_des - rates;
        j * (self.gains.k_rate.component_mul(&e) + cmd.rates_dot_des) + rates.cross(&(j * rates))
    }

    /// The body-rate loop in its PD form, with the measured angular acceleration
    /// `rates_dot` (rad/s²): the P loop's torque plus J K_d (ω̇_ref − ω̇). With K_d = 0 it is
    /// [`Self::rate_loop`] to the bit.
    #[inline]
    pub fn rate_loop_pd(&self, rates: &Vec3, rates_dot: &Vec3, cmd: &HighLevelCommand) -> Vec3 {
        let j = &self.model.inertia;
        let e = cmd.rates_des - rates;
        let mut acc = self.gains.k_rate.component_mul(&e) + cmd.rates_dot_des;
        if self.gains.k_rate_d != Vec3::zeros() {
            acc += self.gains.k_rate_d.component_mul(&(cmd.rates_dot_des - rates_dot));
        }
        j * acc + rates.cross(&(j * rates))
    }

    /// True when the rate loop has a derivative part.
    pub fn rate_loop_is_pd(&self) -> bool {
        self.gains.k_rate_d != Vec3::zeros()
    }
}

/// Tilt-prioritised attitude control (Brescianini, Hehn, D'Andrea 2013; used by Faessler,
/// Fontana, Forster, Scaramuzza 2015): the error quaternion q_e = q⁻¹ ⊗ q_des is split into
/// a tilt part q_e,rp and a yaw part q_e,y, and ω_fb = 2 k_tilt (q_rp,x, q_rp,y, 0) +
/// 2 k_yaw (0, 0, q_y,z). Body rates in body coordinates, rad/s.
pub fn tilt_prioritized(att: &Quat, att_des: &Quat, k_tilt: Real, k_yaw: Real) -> Vec3 {
    let mut qe = (att.inverse() * att_des).into_inner();
    if qe.w < 0.0 {
        qe = -qe;
    }
    let (w, x, y, z) = (qe.w, qe.i, qe.j, qe.k);
    let nn = w * w + z * z;
    if nn < 1e-12 {
        // A pure 180° tilt error: no yaw part is defined; turn about the tilt axis.
        return Vec3::new(2.0 * k_tilt * x, 2.0 * k_tilt * y, 0.0);
    }
    let n = sqrt(nn);
    let (rx, ry) = ((w * x - y * z) / n, (w * y + x * z) / n);
    let yz = z / n;
    Vec3::new(2.0 * k_tilt * rx, 2.0 * k_tilt * ry, 2.0 * k_yaw * yz)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{quat_from_rotation_vector, quat_from_yaw};

    #[test]
    fn tilt_prioritized_is_zero_at_target_and_points_to_it() {
        let q = quat_from_rotation_vector(&Vec3::new(0.1, -0.2, 0.3));
        assert!(tilt_prioritized(&q, &q, 12.0, 5.0).norm() < 1e-12);
        // small error about body x → rate about +x
        let q2 = q * quat_from_rotation_vector(&Vec3::new(0.01, 0.0, 0.0));
        let w = tilt_prioritized(&q, &q2, 12.0, 5.0);
        assert!((w.x - 12.0 * 0.01).abs() < 1e-6 && w.y.abs() < 1e-9 && w.z.abs() < 1e-9);
        // pure yaw error → rate about z only
        let q3 = q * quat_from_yaw(0.02);
        let w = tilt_prioritized(&q, &q3, 12.0, 5.0);
        assert!(w.x.abs() < 1e-12 && w.y.abs() < 1e-12 && (w.z - 5.0 * 0.02).abs() < 1e-5);
    }
}
