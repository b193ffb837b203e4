//! Thrust-dependent rotor drag: each rotor's in-plane drag force is proportional to its
//! speed times the in-plane air velocity of its hub (blade flapping and induced drag, the
//! physics behind Faessler 2018 eq. 2, which lumps it into a constant D "independent of
//! the thrust. This is not true in reality", Sec. VII-D).
//!
//! ```text
//! v_i = Rᵀ v + ω × r_i                      hub velocity in body axes (still air)
//! f_i = −ϖ_i (k_x v_i,x, k_y v_i,y, 0)      in the rotor plane, body axes
//! F = Σ f_i,   M = Σ r_i × f_i              force on the body, moment about the centre of mass
//! ```
//! `r_i` is the hub: the rotor's arm position raised by the hub height above the centre of
//! mass, so the drag also pitches and rolls the body (the A matrix of eq. 4 in effect).
//! At hover, with all four rotors at ϖ_h and no rotation, F = −m diag(d_x, d_y, 0) Rᵀ v with
//! d = 4 ϖ_h k / m: [`RotorDrag::equivalent_to`] picks k from the D the paper identifies.

use super::rotors::RotorParams;
use crate::math::{Real, Vec3, Vec4};

/// Per-rotor drag coefficients and the rotor plane's height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorDrag {
    /// (k_x, k_y): in-plane drag per rotor per unit rotor speed, N·s/m per rad/s.
    pub coeff: [Real; 2],
    /// Height of the rotor hubs above the centre of mass, m.
    pub hub_height: Real,
}

impl RotorDrag {
    /// Coefficients whose drag at hover equals the constant D = diag(`dx`, `dy`, ·)
    /// (mass-normalised, 1/s) of a vehicle of `mass` kg hovering with every rotor at
    /// `hover_speed` rad/s.
    pub fn equivalent_to(dx: Real, dy: Real, mass: Real, hover_speed: Real, hub_height: Real) -> Self {
        let per = mass / (4.0 * hover_speed);
        Self { coeff: [dx * per, dy * per], hub_height }
    }

    /// The mass-normalised D this drag amounts to when every rotor turns at `speed`.
    pub fn equivalent_d(&self, mass: Real, speed: Real) -> [Real; 2] {
        [4.0 * speed * self.coeff[0] / mass, 4.0 * speed * self.coeff[1] / mass]
    }

    /// Hub `i` in body axes, m.
    pub fn hub(&self, rotors: &RotorParams, i: usize) -> Vec3 {
        rotors.position(i) + Vec3::new(0.0, 0.0, self.hub_height)
    }

    /// Force and moment about the centre of mass (body axes, N and N·m) for rotor speeds
    /// `speeds` (rad/s), body velocity `vb` (m/s, still air) and body rates `w` (rad/s).
    ///
    /// Summed in closed form over the hubs (x_i, y_i, h) from S = Σϖ_i, S_x = Σϖ_i x_i,
    /// S_y = Σϖ_i y_i, S_xx = Σϖ_i x_i², S_yy = Σϖ_i y_i², not by four cross products per
    /// rotor (the test sums rotor by rotor).
    #[inline]
    pub fn wrench(&self, rotors: &RotorParams, speeds: &Vec4, vb: &Vec3, w: &Vec3) -> (Vec3, Vec3) {
        let h = self.hub_height;
        let (mut s, mut sx, mut sy, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..4 {
            let r = rotors.position(i);
            let si = speeds[i].abs();
            s += si;
            sx += si * r.x;
            sy += si * r.y;
            sxx += si * r.x * r.x;
            syy += si * r.y * r.y;
        }
        let [kx, ky] = self.coeff;
        // Hub i's in-plane air velocity: (u_x − w_z y_i, u_y + w_z x_i) with
        // u = (v_x + w_y h, v_y − w_x h).
        let (ux, uy) = (vb.x + w.y * h, vb.y - w.x * h);
        let fx = -kx * (s * ux - w.z * sy);
        let fy = -ky * (s * uy + w.z * sx);
        // Σ (x_i f_iy − y_i f_ix)
        let mz = -ky * (uy * sx + w.z * sxx) + kx * (ux * sy - w.z * syy);
        (Vec3::new(fx, fy, 0.0), Vec3::new(-h * fy, h * fx, mz))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotors() -> RotorParams {
        RotorParams {
            arm_length: 0.125,
            thrust_coeff: 7.6e-7,
            torque_coeff: 1.2e-8,
            speed_min: 200.0,
            speed_max: 2800.0,
            time_constant: 0.02,
            rotor_inertia: 0.0,
        }
    }

    /// One state worked by hand, rotor by rotor, in the world frame's terms.
    #[test]
    fn force_and_moment_match_a_hand_computation() {
        let p = rotors();
        let drag = RotorDrag { coeff: [2e-4, 1e-4], hub_height: 0.03 };
        let speeds = Vec4::new(1000.0, 1200.0, 1400.0, 1100.0);
        let (vb, w) = (Vec3::new(3.0, -2.0, 0.5), Vec3::new(0.4, -0.3, 1.5));
        let (force, moment) = drag.wrench(&p, &speeds, &vb, &w);
        // Hubs at (±a, ±a, h) with a = 0.125/√2 = 0.0883883; rotor 0 front-left (+a, +a).
        let a = 0.125 / 2f64.sqrt();
        let h = 0.03;
        let hubs = [(a, a), (-a, a), (-a, -a), (a, -a)];
        let (mut fx, mut fy, mut mx, mut my, mut mz) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (i, (x, y)) in hubs.iter().enumerate() {
            // ω × r = (w_y h − w_z y, w_z x − w_x h, w_x y − w_y x)
            let vx = 3.0 + (-0.3 * h - 1.5 * y);
            let vy = -2.0 + (1.5 * x - 0.4 * h);
            let (f_x, f_y) = (-speeds[i] * 2e-4 * vx, -speeds[i] * 1e-4 * vy);
            fx += f_x;
            fy += f_y;
            // r × f with f = (f_x, f_y, 0): (−h f_y, h f_x, x f_y − y f_x)
            mx += -h * f_y;
            my += h * f_x;
            mz += x * f_y - y * f_x;
        }
        assert!((force - Vec3::new(fx, fy, 0.0)).norm() < 1e-12, "{force:?}");
        assert!((moment - Vec3::new(mx, my, mz)).norm() < 1e-12, "{moment:?}");
        // Spot value: Σϖ = 4700, so at ω = 0 the force would be (−2.82, +0.94) N; the rates
        // change it by their hub velocities.
        assert!((fx + 2.82).abs() < 0.1 && (fy - 0.94).abs() < 0.1, "{fx}, {fy}");
    }

    /// At hover speed, level and without rotation the drag is the constant D it stands for.
    #[test]
    fn at_hover_it_is_the_constant_d() {
        let p = rotors();
        let (m, hover) = (0.61, 1400.0);
        let drag = RotorDrag::equivalent_to(0.544, 0.386, m, hover, 0.0);
        let vb = Vec3::new(2.5, -1.5, 0.7);
        let (force, moment) = drag.wrench(&p, &Vec4::repeat(hover), &vb, &Vec3::zeros());
        let expected = Vec3::new(-0.544 * vb.x, -0.386 * vb.y, 0.0) * m;
        assert!((force - expected).norm() < 1e-12, "{force:?} vs {expected:?}");
        assert!(moment.norm() < 1e-12, "level, equal speeds, hubs in the centre-of-mass plane: no moment");
        let d = drag.equivalent_d(m, hover);
        assert!((d[0] - 0.544).abs() < 1e-12 && (d[1] - 0.386).abs() < 1e-12, "{d:?}");
        // Faster rotors (more thrust) drag more: the thrust dependence the constant D lacks.
        let d = drag.equivalent_d(m, 1.2 * hover);
        assert!((d[0] - 1.2 * 0.544).abs() < 1e-12);
    }
}
