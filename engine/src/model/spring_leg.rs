//! A body of mass m on a massless spring leg (seed 000: stance-phase flatness of a
//! spring-legged quadrotor). The leg (stiffness k, rest length l0, optional viscous damping
//! c along the leg) is joined freely at the body; in stance its foot is pinned at a contact
//! point on the ground. The quadrotor's thrust force F (world) acts on the body.
//!
//! Two forms of the same stance dynamics:
//! - Cartesian, singularity-free, the one the engine integrates: with r the body position
//!   relative to the foot, l = ‖r‖, e_l = r / l,
//!   m r̈ = F − k (l − l0) e_l − c l̇ e_l − m g e_z;
//! - the seed's polar (2D, eqs. 1a–1b) and spherical (3D, eqs. 9a–9c) equations, with the
//!   errata of `docs/errata.md` applied (1b: −2 m l l̇ θ̇), kept to check the Cartesian form
//!   and the flatness maps against the paper's own equations.
//!
//! Spherical coordinates: θ from the vertical (x = l sin θ cos φ, y = l sin θ sin φ,
//! z = l cos θ), φ the azimuth from x. 2D: θ signed in the x–z plane (x = l sin θ).

use crate::math::{Real, Vec3};

/// Leg and body parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegParams {
    /// Mass of the body (the whole vehicle; the leg is massless), kg.
    pub mass: Real,
    /// Spring stiffness k, N/m.
    pub stiffness: Real,
    /// Rest length l0, m.
    pub rest_length: Real,
    /// Viscous damping along the leg c, N·s/m (0: the seed's lossless leg).
    pub damping: Real,
    /// Gravitational acceleration, m/s².
    pub gravity: Real,
}

impl LegParams {
    /// The hopper the presets, tests and benchmarks use: the 0.61 kg vehicle of Faessler et
    /// al. on a 0.30 m leg with k = 450 N/m, so the leg's natural frequency √(k/m) is
    /// 27 rad/s (a stance of about 0.12 s, a static deflection m g / k of 1.3 cm), and
    /// c = 0.5 N·s/m (1.5 % of critical damping). Published hopping quadrotors with passive
    /// legs (PogoX, Hopcopter) sit in the same range of stance times and leg lengths; these
    /// are our round numbers, not theirs.
    pub fn reference_hopper() -> Self {
        Self { mass: 0.61, stiffness: 450.0, rest_length: 0.3, damping: 0.5, gravity: 9.81 }
    }

    /// Force of the leg on the body, world, N: −k (l − l0) e_l − c l̇ e_l (pushes the body
    /// away from the foot while compressed). Zero at l = 0, where the direction is undefined.
    pub fn leg_force(&self, r: &Vec3, v: &Vec3) -> Vec3 {
        let l = r.norm();
        if l <= 0.0 {
            return Vec3::zeros();
        }
        let l_dot = r.dot(v) / l;
        r * (-(self.stiffness * (l - self.rest_length) + self.damping * l_dot) / l)
    }

    /// Stance acceleration of the body under thrust force `thrust` (world, N).
    pub fn stance_accel(&self, r: &Vec3, v: &Vec3, thrust: &Vec3) -> Vec3 {
        (thrust + self.leg_force(r, v)) / self.mass - Vec3::new(0.0, 0.0, self.gravity)
    }

    /// Kinetic + spring + gravitational energy of a stance state, J (z relative to the
    /// foot, which is on the ground).
    pub fn stance_energy(&self, r: &Vec3, v: &Vec3) -> Real {
        let dl = r.norm() - self.rest_length;
        0.5 * self.mass * v.norm_squared() + 0.5 * self.stiffness * dl * dl + self.mass * self.gravity * r.z
    }

    /// The seed's spherical stance equations (9a)–(9c), with damping −c l̇ added to the
    /// radial one: from `q` = (l, θ, φ), `q_dot` and the inputs (f, τθ, τφ), returns
    /// (l̈, θ̈, φ̈). Singular at θ = 0 (9c divides by sin²θ) and l = 0, as in the paper.
    pub fn spherical_accel(
        &self,
        q: [Real; 3],
        q_dot: [Real; 3],
        f: Real,
        tau_theta: Real,
        tau_phi: Real,
    ) -> [Real; 3] {
        let (m, g, k, l0, c) = (self.mass, self.gravity, self.stiffness, self.rest_length, self.damping);
        let [l, th, _] = q;
        let [ld, thd, phd] = q_dot;
        let (s, co) = libm::sincos(th);
        let l_dd = l * thd * thd + l * phd * phd * s * s + (k * (l0 - l) - c * ld + f) / m - g * co;
        let th_dd = (tau_theta + m * g * l * s) / (m * l * l) - 2.0 * ld * thd / l + phd * phd * s * co;
        let ph_dd = tau_phi / (m * l * l * s * s) - 2.0 * phd * thd * co / s - 2.0 * ld * phd / l;
        [l_dd, th_dd, ph_dd]
    }

    /// The seed's 2D stance equations (1a)–(1b) (1b corrected to −2 m l l̇ θ̇; damping added
    /// to 1a): from (l, θ), (l̇, θ̇) and the inputs (f, τ), returns (l̈, θ̈).
    pub fn polar_accel(&self, q: [Real; 2], q_dot: [Real; 2], f: Real, tau: Real) -> [Real; 2] {
        let (m, g, k, l0, c) = (self.mass, self.gravity, self.stiffness, self.rest_length, self.damping);
        let [l, th] = q;
        let [ld, thd] = q_dot;
        let (s, co) = libm::sincos(th);
        let l_dd = l * thd * thd + (k * (l0 - l) - c * ld + f) / m - g * co;
        let th_dd = (m * g * l * s - 2.0 * m * l * ld * thd + tau) / (m * l * l);
        [l_dd, th_dd]
    }
}

/// Unit vectors of the spherical frame at (θ, φ): e_l, e_θ, e_φ.
pub fn spherical_basis(theta: Real, phi: Real) -> [Vec3; 3] {
    let (st, ct) = libm::sincos(theta);
    let (sp, cp) = libm::sincos(phi);
    [Vec3::new(st * cp, st * sp, ct), Vec3::new(ct * cp, ct * sp, -st), Vec3::new(-sp, cp, 0.0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> LegParams {
        LegParams { mass: 1.2, stiffness: 900.0, rest_length: 0.3, damping: 2.0, gravity: 9.81 }
    }

    /// The spherical equations and the Cartesian ones are the same dynamics: map a state and
    /// inputs through the spherical frame and compare accelerations.
    #[test]
    fn spherical_and_cartesian_dynamics_agree() {
        let p = params();
        for &(l, th, ph, ld, thd, phd) in
            &[(0.27, 0.3, 0.8, -0.4, 1.1, -0.7), (0.25, -0.2, 2.5, 0.9, -0.3, 0.4), (0.31, 1.2, -1.0, 0.1, 0.2, 2.0)]
        {
            let [el, et, ep] = spherical_basis(th, ph);
            let r = el * l;
            let v = el * ld + et * (l * thd) + ep * (l * libm::sin(th) * phd);
            let (f, tt, tp) = (14.0, 0.8, -0.5);
            let thrust = el * f + et * (tt / l) + ep * (tp / (l * libm::sin(th)));
            let a = p.stance_accel(&r, &v, &thrust);
            let [ldd, thdd, phdd] = p.spherical_accel([l, th, ph], [ld, thd, phd], f, tt, tp);
            // r̈ in the spherical frame.
            let (s, c) = libm::sincos(th);
            let a_l = ldd - l * thd * thd - l * phd * phd * s * s;
            let a_t = l * thdd + 2.0 * ld * thd - l * phd * phd * s * c;
            let a_p = l * s * phdd + 2.0 * ld * phd * s + 2.0 * l * thd * phd * c;
            let a_sph = el * a_l + et * a_t + ep * a_p;
            assert!((a - a_sph).norm() < 1e-9, "{a:?} vs {a_sph:?}");
        }
    }

    #[test]
    fn polar_equations_are_the_spherical_ones_in_the_x_z_plane() {
        let p = params();
        let (q, qd, f, tau) = ([0.28, 0.35], [-0.5, 1.3], 13.0, 0.4);
        let [ldd, thdd] = p.polar_accel(q, qd, f, tau);
        let s = p.spherical_accel([q[0], q[1], 0.0], [qd[0], qd[1], 0.0], f, tau, 0.0);
        assert!((ldd - s[0]).abs() < 1e-12 && (thdd - s[1]).abs() < 1e-12 && s[2].abs() < 1e-12);
    }

    #[test]
    fn the_leg_pushes_when_compressed_and_is_silent_at_rest() {
        let p = LegParams { damping: 0.0, ..params() };
        let f = p.leg_force(&Vec3::new(0.0, 0.0, 0.2), &Vec3::zeros());
        assert!((f - Vec3::new(0.0, 0.0, 90.0)).norm() < 1e-9, "{f:?}");
        assert_eq!(p.leg_force(&Vec3::new(0.0, 0.3, 0.0), &Vec3::zeros()), Vec3::zeros());
        assert_eq!(p.leg_force(&Vec3::zeros(), &Vec3::new(1.0, 0.0, 0.0)), Vec3::zeros());
    }
}
