//! The Euler-angle quadcopter (Nguyen, Prodan, Lefèvre, Sec. 2): ZYX angles η = (φ, θ, ψ)
//! with ω = W(η) η̇ (2), rotors in plus configuration (3)–(8), translation (9) with the wind
//! drag (12)–(13), rotation I ω̇ + ω × Iω = τ (27; eq. 11's ω̇ × (Iω̇) is a typo).

use super::wind::WindField;
use crate::math::{Real, Vec3, Vec4};

/// Aerodynamic drag of the airframe (12)–(13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aero {
    /// Drag coefficient C_D.
    pub cd: Real,
    /// Air density ρ, kg/m³.
    pub rho: Real,
    /// Projected areas (A_x, A_y, A_z) on the body YZ, XZ, XY planes, m².
    pub area: Vec3,
}

/// Parameters of the Euler model.
#[derive(Clone, Debug, PartialEq)]
pub struct EulerParams {
    /// Mass, kg.
    pub mass: Real,
    /// Diagonal inertia, kg·m².
    pub inertia: Vec3,
    /// Gravity, m/s².
    pub gravity: Real,
    /// Arm length L, m.
    pub arm: Real,
    /// Thrust coefficient K_T, N/(rad/s)².
    pub k_t: Real,
    /// Yaw-torque coefficient b, N·m/(rad/s)².
    pub b: Real,
    /// Rotor speed bound, rad/s.
    pub speed_max: Real,
    /// Rotor angular-acceleration bound, rad/s² (∞: none).
    pub accel_max: Real,
    /// Airframe drag.
    pub aero: Aero,
}

impl EulerParams {
    /// Thrust (N) and torques (N·m) from rotor speeds (5)–(8).
    pub fn wrench(&self, w: &Vec4) -> (Real, Vec3) {
        let u = w.map(|x| x * x);
        let t = self.k_t * (u[0] + u[1] + u[2] + u[3]);
        let tau = Vec3::new(
            self.arm * self.k_t * (u[3] - u[1]),
            self.arm * self.k_t * (u[2] - u[0]),
            self.b * (-u[0] + u[1] - u[2] + u[3]),
        );
        (t, tau)
    }

    /// The squared rotor speeds ϖᵢ² (rad²/s², negative where no speed gives the demand) for
    /// thrust `t` and torques `tau`, inverting (5)–(8).
    pub fn speed_squares(&self, t: Real, tau: &Vec3) -> Vec4 {
        let s = t / self.k_t;
        let y = tau.z / self.b;
        let (s24, s13) = (0.5 * (s + y), 0.5 * (s - y));
        let lk = self.arm * self.k_t;
        Vec4::new(
            0.5 * (s13 - tau.y / lk),
            0.5 * (s24 - tau.x / lk),
            0.5 * (s13 + tau.y / lk),
            0.5 * (s24 + tau.x / lk),
        )
    }

    /// Rotor speeds (rad/s, clipped to [0, speed_max]) for thrust `t` and torques `tau`,
    /// inverting (5)–(8). The second value is true when a speed was clipped.
    pub fn speeds_for(&self, t: Real, tau: &Vec3) -> (Vec4, bool) {
        let u = self.speed_squares(t, tau);
        let mut clipped = false;
        let w = u.map(|ui| {
            let wi = libm::sqrt(ui.max(0.0));
            if ui < 0.0 || wi > self.speed_max {
                clipped = true;
            }
            wi.min(self.speed_max)
        });
        (w, clipped)
    }

    /// Wind drag force F_D = ½ C_D ρ |V_r| A V_r, V_r = wind − ξ̇, with A from (13), N.
    pub fn drag_force(&self, r: &crate::math::Mat3, vel: &Vec3, wind: &Vec3) -> Vec3 {
        let vr = wind - vel;
        let a = &self.aero;
        // |V_r| A = A_x |x_B·V_r| + A_y |y_B·V_r| + A_z |z_B·V_r|
        let proj = a.area.x * r.column(0).dot(&vr).abs()
            + a.area.y * r.column(1).dot(&vr).abs()
            + a.area.z * r.column(2).dot(&vr).abs();
        vr * (0.5 * a.cd * a.rho * proj)
    }

    /// Time derivative of [`Self::drag_force`] (N/s) for body rates `rates` (Ṙ = R ω̂, ω̂ the cross-product matrix of ω),
    /// acceleration `acc` and wind rate `wind_rate`.
    pub fn drag_force_rate(
        &self,
        r: &crate::math::Mat3,
        rates: &Vec3,
        vel: &Vec3,
        acc: &Vec3,
        wind: &Vec3,
        wind_rate: &Vec3,
    ) -> Vec3 {
        let (vr, vr_dot) = (wind - vel, wind_rate - acc);
        let a = &self.aero;
        let (mut proj, mut proj_dot) = (0.0, 0.0);
        for (i, area) in a.area.iter().enumerate() {
            let e = r.column(i);
            let e_dot = r * rates.cross(&Vec3::ith(i, 1.0));
            let c = e.dot(&vr);
            proj += area * c.abs();
            proj_dot += area * c.signum() * (e_dot.dot(&vr) + e.dot(&vr_dot));
        }
        (vr_dot * proj + vr * proj_dot) * (0.5 * a.cd * a.rho)
    }
}

/// State of the Euler model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerState {
    /// Position ξ, m.
    pub pos: Vec3,
    /// Velocity ξ̇, m/s.
    pub vel: Vec3,
    /// η = (φ, θ, ψ), rad.
    pub eta: Vec3,
    /// Body rates ω, rad/s.
    pub rates: Vec3,
}

impl EulerState {
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        [self.pos, self.vel, self.eta, self.rates].iter().all(|v| v.iter().all(|x| x.is_finite()))
    }
}

/// Time derivative of the state for thrust `t` (N), torques `tau` (N·m) and wind `wind`.
pub fn deriv(p: &EulerParams, x: &EulerState, t: Real, tau: &Vec3, wind: &Vec3) -> EulerState {
    let (sp, cp) = libm::sincos(x.eta.x);
    let (st, ct) = libm::sincos(x.eta.y);
    let (ss, cs) = libm::sincos(x.eta.z);
    // z_B of R = R_z(ψ) R_y(θ) R_x(φ), eq. (1).
    let z_b = Vec3::new(cp * st * cs + sp * ss, cp * st * ss - sp * cs, cp * ct);
    let mut acc = z_b * (t / p.mass) - Vec3::new(0.0, 0.0, p.gravity);
    if p.aero.area != Vec3::zeros() {
        let r = crate::math::Mat3::new(
            ct * cs,
            sp * st * cs - cp * ss,
            z_b.x,
            ct * ss,
            sp * st * ss + cp * cs,
            z_b.y,
            -st,
            sp * ct,
            z_b.z,
        );
        acc += p.drag_force(&r, &x.vel, wind) / p.mass;
    }
    let w = x.rates;
    // η̇ = W⁻¹ ω (singular at θ = ±π/2: the simulation stops before).
    let q = (sp * w.y + cp * w.z) / ct;
    let eta_dot = Vec3::new(w.x + q * st, cp * w.y - sp * w.z, q);
    let i = p.inertia;
    let w_dot = (tau - w.cross(&i.component_mul(&w))).component_div(&i);
    EulerState { pos: x.vel, vel: acc, eta: eta_dot, rates: w_dot }
}

fn axpy(x: &EulerState, d: &EulerState, h: Real) -> EulerState {
    EulerState { pos: x.pos + d.pos * h, vel: x.vel + d.vel * h, eta: x.eta + d.eta * h, rates: x.rates + d.rates * h }
}

/// One RK4 step with inputs and wind given per stage time.
pub fn rk4_step(
    p: &EulerParams,
    x: &EulerState,
    t0: Real,
    h: Real,
    mut input: impl FnMut(Real) -> (Real, Vec3),
    wind: &WindField,
) -> EulerState {
    // Stages 2 and 3 share their time: the wind and inputs are evaluated three times.
    let (w0, wm, w1) = (wind.at(t0), wind.at(t0 + 0.5 * h), wind.at(t0 + h));
    let (u0, um, u1) = (input(t0), input(t0 + 0.5 * h), input(t0 + h));
    crate::ode::rk4(x, h, |tau, xs| {
        let (u, w) = if tau == 0.0 {
            (&u0, &w0)
        } else if tau < h {
            (&um, &wm)
        } else {
            (&u1, &w1)
        };
        deriv(p, xs, u.0, &u.1, w)
    })
}

impl crate::ode::OdeState for EulerState {
    type Deriv = EulerState;
    #[inline]
    fn add_scaled(&self, d: &EulerState, h: Real) -> Self {
        axpy(self, d, h)
    }
    #[inline]
    fn rk4_sum(k: [&EulerState; 4]) -> EulerState {
        let [k1, k2, k3, k4] = k;
        EulerState {
            pos: k1.pos + (k2.pos + k3.pos) * 2.0 + k4.pos,
            vel: k1.vel + (k2.vel + k3.vel) * 2.0 + k4.vel,
            eta: k1.eta + (k2.eta + k3.eta) * 2.0 + k4.eta,
            rates: k1.rates + (k2.rates + k3.rates) * 2.0 + k4.rates,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> EulerParams {
        EulerParams {
            mass: 0.5,
            inertia: Vec3::new(4.856e-3, 4.856e-3, 8.801e-3),
            gravity: 9.81,
            arm: 0.225,
            k_t: 2.98e-6,
            b: 1.14e-7,
            speed_max: 6157.5,
            accel_max: 1000.0,
            aero: Aero { cd: 1.0, rho: 1.225, area: Vec3::new(0.015, 0.015, 0.05) },
        }
    }

    #[test]
    fn mixer_inverts_the_rotor_model() {
        let p = params();
        let (w, clipped) = p.speeds_for(5.2, &Vec3::new(0.01, -0.02, 0.001));
        assert!(!clipped);
        let (t, tau) = p.wrench(&w);
        assert!((t - 5.2).abs() < 1e-9);
        assert!((tau - Vec3::new(0.01, -0.02, 0.001)).norm() < 1e-12);
    }

    #[test]
    fn drag_opposes_relative_motion() {
        let p = params();
        let r = crate::math::Mat3::identity();
        let f = p.drag_force(&r, &Vec3::new(2.0, 0.0, 0.0), &Vec3::zeros());
        // ½·1·1.225·(0.015·2)·(−2) = −0.03675 N along x
        assert!((f.x + 0.03675).abs() < 1e-12 && f.y == 0.0 && f.z == 0.0);
        let f = p.drag_force(&r, &Vec3::zeros(), &Vec3::new(0.0, 0.0, -3.0));
        assert!((f.z + 0.5 * 1.225 * 0.05 * 9.0).abs() < 1e-12);
    }

    /// The drag force's rate against central differences along a tumbling, accelerating
    /// motion through a changing wind.
    #[test]
    fn drag_rate_is_the_derivative_of_the_drag() {
        use crate::flat::euler::{rotation, w_matrix};
        let p = params();
        let (eta0, eta_dot) = (Vec3::new(0.3, -0.2, 1.1), Vec3::new(0.7, -1.3, 0.4));
        let (v0, acc) = (Vec3::new(1.0, -2.0, 0.5), Vec3::new(-3.0, 1.0, 2.0));
        let (w0, w_rate) = (Vec3::new(4.0, 3.0, -0.5), Vec3::new(0.5, -2.0, 0.3));
        let force = |t: Real| p.drag_force(&rotation(&(eta0 + eta_dot * t)), &(v0 + acc * t), &(w0 + w_rate * t));
        let h = 1e-6;
        let fd = (force(h) - force(-h)) / (2.0 * h);
        let rates = w_matrix(&eta0) * eta_dot;
        let exact = p.drag_force_rate(&rotation(&eta0), &rates, &v0, &acc, &w0, &w_rate);
        assert!((exact - fd).norm() < 1e-6 * (1.0 + fd.norm()), "{exact:?} vs {fd:?}");
        assert!(fd.norm() > 0.01, "a motion that changes the drag");
    }
}
