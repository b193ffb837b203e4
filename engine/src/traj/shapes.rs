//! Geometric paths p(θ) and their derivatives with respect to the phase θ.

use crate::math::{Real, Vec3, cos, sin};

/// Hovering in place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hover {
    /// Hover position, m.
    pub position: Vec3,
}

/// Horizontal circle p(θ) = c + r (cos θ, sin θ, 0); speed = r θ̇.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre, m.
    pub center: Vec3,
    /// Radius, m.
    pub radius: Real,
}

/// Horizontal Gerono lemniscate p(θ) = c + (a cos θ, a sin θ cos θ, 0)
/// (Faessler 2018 Sec. VII-B: a = 2 m, θ̇ = √2 rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lemniscate {
    /// Centre, m.
    pub center: Vec3,
    /// Half-width a, m.
    pub a: Real,
}

/// A path parametrised by phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Constant position.
    Hover(Hover),
    /// Horizontal circle.
    Circle(Circle),
    /// Horizontal Gerono lemniscate.
    Lemniscate(Lemniscate),
}

impl Shape {
    /// p and dᵏp/dθᵏ for k = 1..4 at phase `th`.
    pub fn eval(&self, th: Real) -> [Vec3; 5] {
        match *self {
            Shape::Hover(h) => [h.position, Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), Vec3::zeros()],
            Shape::Circle(c) => {
                let (s, co) = (sin(th), cos(th));
                let r = c.radius;
                [
                    c.center + Vec3::new(r * co, r * s, 0.0),
                    Vec3::new(-r * s, r * co, 0.0),
                    Vec3::new(-r * co, -r * s, 0.0),
                    Vec3::new(r * s, -r * co, 0.0),
                    Vec3::new(r * co, r * s, 0.0),
                ]
            }
            Shape::Lemniscate(l) => {
                let a = l.a;
                let (s, co) = (sin(th), cos(th));
                let (s2, c2) = (sin(2.0 * th), cos(2.0 * th));
                // x = a cos θ, y = (a/2) sin 2θ
                [
                    l.center + Vec3::new(a * co, 0.5 * a * s2, 0.0),
                    Vec3::new(-a * s, a * c2, 0.0),
                    Vec3::new(-a * co, -2.0 * a * s2, 0.0),
                    Vec3::new(a * s, -4.0 * a * c2, 0.0),
                    Vec3::new(a * co, 8.0 * a * s2, 0.0),
                ]
            }
        }
    }

    /// Largest |dp/dθ| over the path, m/rad: the speed per unit phase rate.
    pub fn max_speed_per_rate(&self) -> Real {
        match *self {
            Shape::Hover(_) => 0.0,
            Shape::Circle(c) => c.radius,
            // |p′|² = a²(sin²θ + cos²2θ), largest at θ = π/2: a√2.
            Shape::Lemniscate(l) => l.a * core::f64::consts::SQRT_2,
        }
    }

    /// Phase of one full lap, rad.
    pub fn lap_phase(&self) -> Real {
        2.0 * core::f64::consts::PI
    }
}
