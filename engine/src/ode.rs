//! The one fixed-step integrator: classical fourth-order Runge–Kutta over a typed state and
//! its derivative function. Every plant (the rigid body with its rotors, the Euler-angle
//! quadcopter, the point mass on its leg) is stepped by [`rk4`].

use crate::math::Real;

/// A state that RK4 can advance: a point plus a scaled derivative, and the weighted sum of
/// the four stage derivatives.
pub trait OdeState: Copy {
    /// The time derivative of the state.
    type Deriv: Copy;
    /// `self + h·d`, componentwise (no projection; the stages use it as is).
    fn add_scaled(&self, d: &Self::Deriv, h: Real) -> Self;
    /// `k1 + 2 (k2 + k3) + k4`, componentwise.
    fn rk4_sum(k: [&Self::Deriv; 4]) -> Self::Deriv;
    /// Back onto the state's manifold after a step (a quaternion renormalised); the
    /// identity for a plain vector state.
    fn project(self) -> Self {
        self
    }
}

/// One RK4 step of length `h` from `x`; `f(τ, x)` is the derivative at the stage time τ into
/// the step (0, h/2 twice, then h).
#[inline]
pub fn rk4<X: OdeState>(x: &X, h: Real, mut f: impl FnMut(Real, &X) -> X::Deriv) -> X {
    let k1 = f(0.0, x);
    let k2 = f(0.5 * h, &x.add_scaled(&k1, 0.5 * h));
    let k3 = f(0.5 * h, &x.add_scaled(&k2, 0.5 * h));
    let k4 = f(h, &x.add_scaled(&k3, h));
    x.add_scaled(&X::rk4_sum([&k1, &k2, &k3, &k4]), h / 6.0).project()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Scalar(Real);

    impl OdeState for Scalar {
        type Deriv = Real;
        fn add_scaled(&self, d: &Real, h: Real) -> Self {
            Scalar(self.0 + d * h)
        }
        fn rk4_sum(k: [&Real; 4]) -> Real {
            k[0] + (k[1] + k[2]) * 2.0 + k[3]
        }
    }

    /// ẋ = λ x: one step multiplies by the degree-4 Taylor polynomial of e^{λh}, and a
    /// polynomial in time up to degree 4 is integrated exactly.
    #[test]
    fn rk4_is_the_fourth_order_taylor_step() {
        let (lambda, h) = (-1.7, 0.1);
        let z: Real = lambda * h;
        let x1 = rk4(&Scalar(1.0), h, |_, x| lambda * x.0);
        let taylor = 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
        assert!((x1.0 - taylor).abs() < 1e-15, "{} vs {taylor}", x1.0);
        let x1 = rk4(&Scalar(0.0), 0.5, |t, _| 4.0 * t * t * t);
        assert!((x1.0 - 0.0625).abs() < 1e-15, "{}", x1.0);
    }
}
