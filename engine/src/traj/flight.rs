//! A hopper's flight as a trajectory of flat outputs: ballistic under the reduced gravity
//! g' = g − F_b / m in z (the rotors hold the bias thrust), and in x, y either ballistic too
//! or a degree-7 travel from the liftoff state to rest over the next foothold (a steered
//! flight). The controller plans it at liftoff ([`crate::control::hopping`]); the flight
//! ends at the touchdown, an event of the simulation that the curve does not know.

use crate::flat::FlatOutput;
use crate::math::{Real, Vec3};

/// A flight: ballistic under the reduced gravity in z; in x, y a degree-7 travel to rest
/// over a foothold (when steering) or ballistic too.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flight {
    /// Liftoff (or start) time, s, on the run's clock.
    pub t0: Real,
    /// Position at `t0`, world, m.
    pub p0: Vec3,
    /// Velocity at `t0`, world, m/s.
    pub v0: Vec3,
    /// Reduced gravity g', m/s².
    pub g: Real,
    /// Where to (on the ground) and in how long, s; `None` when ballistic in x, y too.
    pub to: Option<(Vec3, Real)>,
}

impl Flight {
    /// Largest horizontal acceleration of the travel, m/s² (sampled; zero when ballistic).
    pub fn peak_horizontal_accel(&self) -> Real {
        let Some((_, duration)) = self.to else { return 0.0 };
        (0..=64)
            .map(|k| {
                let a = self.eval(self.t0 + duration * k as Real / 64.0).acc;
                libm::hypot(a.x, a.y)
            })
            .fold(0.0, Real::max)
    }

    /// The flat outputs at `t` on the run's clock (ballistic in z however long it lasts).
    pub fn eval(&self, t: Real) -> FlatOutput {
        let tau = t - self.t0;
        let down = Vec3::new(0.0, 0.0, -self.g);
        let mut out = FlatOutput {
            pos: self.p0 + self.v0 * tau + down * (0.5 * tau * tau),
            vel: self.v0 + down * tau,
            acc: down,
            ..FlatOutput::default()
        };
        if let Some((f, duration)) = self.to {
            for i in 0..2 {
                let [x, v, a, j, s] = travel_to_rest(self.p0[i], self.v0[i], f[i], duration, tau);
                out.pos[i] = x;
                out.vel[i] = v;
                out.acc[i] = a;
                out.jerk[i] = j;
                out.snap[i] = s;
            }
        }
        out
    }
}

/// Position and its first four derivatives at `tau` of the degree-7 polynomial from `x0`
/// at speed `v0` (acceleration and jerk 0) to rest at `x1` (velocity, acceleration and jerk
/// 0) in `duration`; held at `x1` after. Zero jerk at both ends means zero body rates from
/// the feed-forward there: the vehicle leaves and arrives level without a jump in its rate
/// reference.
pub fn travel_to_rest(x0: Real, v0: Real, x1: Real, duration: Real, tau: Real) -> [Real; 5] {
    if tau >= duration {
        return [x1, 0.0, 0.0, 0.0, 0.0];
    }
    let t = duration;
    let w = v0 * t;
    let h = x1 - x0 - w;
    let (a, b, c, d) = (35.0 * h + 15.0 * w, -84.0 * h - 39.0 * w, 70.0 * h + 34.0 * w, -20.0 * h - 10.0 * w);
    let u = tau.max(0.0) / t;
    let u2 = u * u;
    let u3 = u2 * u;
    [
        x0 + w * u + u3 * u * (a + u * (b + u * (c + u * d))),
        (w + u3 * (4.0 * a + u * (5.0 * b + u * (6.0 * c + u * 7.0 * d)))) / t,
        u2 * (12.0 * a + u * (20.0 * b + u * (30.0 * c + u * 42.0 * d))) / (t * t),
        u * (24.0 * a + u * (60.0 * b + u * (120.0 * c + u * 210.0 * d))) / (t * t * t),
        (24.0 * a + u * (120.0 * b + u * (360.0 * c + u * 840.0 * d))) / (t * t * t * t),
    ]
}

impl super::Trajectory for Flight {
    /// Flat outputs at `t`, on the run's clock (the flight starts at [`Flight::t0`]).
    fn eval(&self, t: Real) -> FlatOutput {
        Flight::eval(self, t)
    }
    /// The end of the travel to rest, on the run's clock (the liftoff time for a ballistic
    /// flight); the vertical fall goes on after it until the touchdown.
    fn duration(&self) -> Real {
        self.t0 + self.to.map_or(0.0, |(_, d)| d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_travel_meets_its_ends_and_its_derivatives_are_consistent() {
        let (x0, v0, x1, t) = (0.3, -0.4, 1.1, 0.7);
        let at = |tau: Real| travel_to_rest(x0, v0, x1, t, tau);
        let [p, v, a, j, _] = at(0.0);
        assert!((p - x0).abs() < 1e-15 && (v - v0).abs() < 1e-15 && a.abs() < 1e-15 && j.abs() < 1e-15);
        let [p, v, a, j, _] = at(t * (1.0 - 1e-12));
        assert!((p - x1).abs() < 1e-9 && v.abs() < 1e-9 && a.abs() < 1e-8 && j.abs() < 1e-6, "{p} {v} {a} {j}");
        assert_eq!(at(t + 0.1), [x1, 0.0, 0.0, 0.0, 0.0]);
        // Each derivative is the central difference of the one before.
        let h = 1e-5;
        for tau in [0.1, 0.33, 0.5, 0.61] {
            let (lo, hi, mid) = (at(tau - h), at(tau + h), at(tau));
            for k in 0..4 {
                let fd = (hi[k] - lo[k]) / (2.0 * h);
                assert!(
                    (fd - mid[k + 1]).abs() < 1e-6 * (1.0 + mid[k + 1].abs()),
                    "d{k} at {tau}: {fd} vs {}",
                    mid[k + 1]
                );
            }
        }
    }
}
