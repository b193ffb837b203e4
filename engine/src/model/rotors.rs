//! The rotor layer: four rotors in X configuration, a mixer from collective thrust and
//! torques to rotor speeds, speed limits with saturation and a first-order motor lag.
//!
//! Rotor `i` sits at azimuth 45° + 90°·i in the body x–y plane (0 front-left, 1 rear-left,
//! 2 rear-right, 3 front-right). Rotors 0 and 2 spin clockwise seen from above, so their
//! drag reaction torque on the body is about +z; rotors 1 and 3 spin counter-clockwise.

use crate::math::{Mat4, Real, Vec3, Vec4, sqrt};

/// Yaw-reaction sign of each rotor (+1: drag torque on the body about +z_B).
pub const YAW_SIGN: [Real; 4] = [1.0, -1.0, 1.0, -1.0];

/// Parameters of the four rotors and their motors.
#[derive(Clone, Debug, PartialEq)]
pub struct RotorParams {
    /// Distance from the centre of mass to each rotor axis, m (typical 0.12 for a 6" racer).
    pub arm_length: Real,
    /// Thrust coefficient k_f in f = k_f ϖ², N/(rad/s)².
    pub thrust_coeff: Real,
    /// Drag-torque coefficient k_m in τ = k_m ϖ², N·m/(rad/s)².
    pub torque_coeff: Real,
    /// Lowest rotor speed the ESC holds in flight, rad/s.
    pub speed_min: Real,
    /// Highest rotor speed, rad/s.
    pub speed_max: Real,
    /// First-order motor time constant, s (0 = instantaneous).
    pub time_constant: Real,
    /// Rotor + motor-bell inertia about the spin axis, kg·m² (0 = no gyroscopic torque τ_g).
    pub rotor_inertia: Real,
}

impl RotorParams {
    /// Body-frame position of rotor `i`, m.
    pub fn position(&self, i: usize) -> Vec3 {
        let d = self.arm_length * core::f64::consts::FRAC_1_SQRT_2;
        let (x, y) = match i % 4 {
            0 => (d, d),
            1 => (-d, d),
            2 => (-d, -d),
            _ => (d, -d),
        };
        Vec3::new(x, y, 0.0)
    }

    /// Largest thrust one rotor gives, N.
    pub fn max_rotor_thrust_n(&self) -> Real {
        self.thrust_coeff * self.speed_max * self.speed_max
    }

    /// Collective thrust (N) and body torques (N·m) produced by rotor speeds `speeds`
    /// (rad/s), excluding gyroscopic effects.
    pub fn wrench(&self, speeds: &Vec4) -> (Real, Vec3) {
        let mut thrust = 0.0;
        let mut tau = Vec3::zeros();
        for i in 0..4 {
            let w2 = speeds[i] * speeds[i];
            let f = self.thrust_coeff * w2;
            let r = self.position(i);
            thrust += f;
            tau.x += r.y * f;
            tau.y -= r.x * f;
            tau.z += YAW_SIGN[i] * self.torque_coeff * w2;
        }
        (thrust, tau)
    }

    /// Gyroscopic torque of the spinning rotors τ_g = Σ J_r ϖ_i s_i (ω × e_z), N·m.
    pub fn gyroscopic_torque(&self, speeds: &Vec4, body_rates: &Vec3) -> Vec3 {
        if self.rotor_inertia == 0.0 {
            return Vec3::zeros();
        }
        // A clockwise rotor (YAW_SIGN +1) has angular momentum along −z_B.
        let h: Real = (0..4).map(|i| -YAW_SIGN[i] * speeds[i]).sum::<Real>() * self.rotor_inertia;
        body_rates.cross(&Vec3::new(0.0, 0.0, h))
    }
}

/// Maps (collective thrust, torques) to rotor speeds through the inverse allocation matrix.
#[derive(Clone, Debug)]
pub struct Mixer {
    params: RotorParams,
    /// Per-rotor thrusts from [T, τx, τy, τz].
    inverse: Mat4,
}

/// What the mixer did with a demand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MixOutput {
    /// Rotor speed commands, rad/s, within the limits.
    pub speeds: Vec4,
    /// True when a rotor hit a speed limit or the yaw torque had to be reduced.
    pub saturated: bool,
}

impl Mixer {
    /// Builds the mixer; `None` when the allocation matrix is singular (zero arm or
    /// coefficients — rejected earlier by scenario validation).
    pub fn new(params: RotorParams) -> Option<Self> {
        let mut m = Mat4::zeros();
        for i in 0..4 {
            let r = params.position(i);
            m[(0, i)] = 1.0;
            m[(1, i)] = r.y;
            m[(2, i)] = -r.x;
            m[(3, i)] = YAW_SIGN[i] * params.torque_coeff / params.thrust_coeff;
        }
        let inverse = m.try_inverse()?;
        Some(Self { params, inverse })
    }

    /// The rotor parameters this mixer allocates for.
    pub fn params(&self) -> &RotorParams {
        &self.params
    }

    /// The inverse allocation matrix: per-rotor thrusts from [T, τx, τy, τz].
    pub(crate) fn inverse(&self) -> &Mat4 {
        &self.inverse
    }

    /// Per-rotor thrusts (N, unclipped, possibly negative) for a collective thrust
    /// `thrust_n` (N) and body torques `tau` (N·m).
    pub fn rotor_thrusts(&self, thrust_n: Real, tau: &Vec3) -> Vec4 {
        self.inverse * Vec4::new(thrust_n, tau.x, tau.y, tau.z)
    }

    /// Rotor speeds for a collective thrust `thrust_n` (N) and body torques `tau` (N·m),
    /// without limits (negative per-rotor thrust maps to zero speed).
    pub fn speeds_unlimited(&self, thrust_n: Real, tau: &Vec3) -> Vec4 {
        self.rotor_thrusts(thrust_n, tau).map(|fi| sqrt(fi.max(0.0) / self.params.thrust_coeff))
    }

    /// Rotor speeds within [speed_min, speed_max]. Thrust and roll/pitch torques take
    /// priority: when the full demand does not fit, the yaw torque is scaled down first
    /// (after Faessler, Falanga, Scaramuzza 2017), then each rotor is clipped.
    pub fn mix(&self, thrust_n: Real, tau: &Vec3) -> MixOutput {
        let p = &self.params;
        let f_min = p.thrust_coeff * p.speed_min * p.speed_min;
        let f_max = p.thrust_coeff * p.speed_max * p.speed_max;
        // The inverse allocation of (T, τx, τy, 0) and of (0, 0, 0, τz), its products
        // summed in the order of the matrix product (the zeros' terms add nothing).
        let m = &self.inverse;
        let base: [Real; 4] = core::array::from_fn(|i| m[(i, 0)] * thrust_n + m[(i, 1)] * tau.x + m[(i, 2)] * tau.y);
        let yaw_col: [Real; 4] = core::array::from_fn(|i| m[(i, 3)] * tau.z);
        // Largest s in [0, 1] with f_min <= base + s*yaw_col <= f_max for every rotor.
        let mut s: Real = 1.0;
        for i in 0..4 {
            let (b, y) = (base[i], yaw_col[i]);
            if y > 0.0 && b + y > f_max {
                s = s.min(((f_max - b) / y).max(0.0));
            } else if y < 0.0 && b + y < f_min {
                s = s.min(((f_min - b) / y).max(0.0));
            }
        }
        let mut saturated = s < 1.0;
        let mut f = [0.0; 4];
        for i in 0..4 {
            let fi = base[i] + s * yaw_col[i];
            saturated |= fi > f_max || fi < f_min;
            f[i] = if fi > f_max {
                f_max
            } else if fi < f_min {
                f_min
            } else {
                fi
            };
        }
        // Divisions and square roots in lanes: each correctly rounded, as one at a time.
        let speeds = Vec4::from_fn(|i, _| (f[i] / p.thrust_coeff).sqrt());
        MixOutput { speeds, saturated }
    }
}

/// True when every rotor speed lies within [`min`, `max`] rad/s (to 10⁻⁹ rad/s): the one
/// feasibility test of the references, the playground's red path and the CLI's columns.
pub fn within_limits(speeds: &[Real], min: Real, max: Real) -> bool {
    speeds.iter().all(|&s| s >= min - 1e-9 && s <= max + 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> RotorParams {
        RotorParams {
            arm_length: 0.12,
            thrust_coeff: 1e-6,
            torque_coeff: 1.6e-8,
            speed_min: 100.0,
            speed_max: 2500.0,
            time_constant: 0.02,
            rotor_inertia: 0.0,
        }
    }

    #[test]
    fn mixer_inverts_the_allocation() {
        let mixer = Mixer::new(params()).unwrap();
        let tau = Vec3::new(0.05, -0.03, 0.004);
        let out = mixer.mix(8.0, &tau);
        assert!(!out.saturated);
        let (t, tau2) = mixer.params().wrench(&out.speeds);
        assert!((t - 8.0).abs() < 1e-12);
        assert!((tau2 - tau).norm() < 1e-12);
    }

    #[test]
    fn saturation_drops_yaw_before_thrust() {
        let mixer = Mixer::new(params()).unwrap();
        // Near full thrust, a yaw demand cannot be met; thrust is preserved.
        let f_max = params().max_rotor_thrust_n();
        let out = mixer.mix(3.9 * f_max, &Vec3::new(0.0, 0.0, 0.05));
        assert!(out.saturated);
        let (t, tau) = mixer.params().wrench(&out.speeds);
        assert!((t - 3.9 * f_max).abs() < 1e-9, "thrust {t}");
        assert!(tau.z > 0.0 && tau.z < 0.05);
        assert!(out.speeds.iter().all(|&w| (100.0 - 1e-9..=2500.0 + 1e-9).contains(&w)));
    }

    #[test]
    fn speeds_are_clipped_to_limits() {
        let mixer = Mixer::new(params()).unwrap();
        let out = mixer.mix(100.0, &Vec3::zeros());
        assert!(out.saturated);
        assert!(out.speeds.iter().all(|&w| (w - 2500.0).abs() < 1e-9));
        let out = mixer.mix(0.0, &Vec3::zeros());
        assert!(out.speeds.iter().all(|&w| (w - 100.0).abs() < 1e-9));
    }
}
