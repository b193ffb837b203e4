//! The convex pieces obstacles are made of, with what the corridor planner and the
//! collision check need of a convex set: the nearest point (projection), the support
//! function, a cheap lower bound on the distance, and the closest points to a segment.

use crate::math::{Real, Vec3};

/// A convex piece of an obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Piece {
    /// A box turned about the vertical: centre, half extents along its own axes, and the
    /// cosine and sine of its heading.
    Cuboid {
        /// Centre, m.
        center: Vec3,
        /// Half extents along its own x, y, z, m.
        half: Vec3,
        /// (cos, sin) of its heading.
        heading: [Real; 2],
    },
    /// A vertical cylinder.
    Cylinder {
        /// Axis (x, y), m.
        center: [Real; 2],
        /// m.
        radius: Real,
        /// Bottom, m.
        z_min: Real,
        /// Top, m.
        z_max: Real,
    },
    /// The half-space below the height `z`.
    Below {
        /// m.
        z: Real,
    },
}

/// √(x² + y²). The pieces' coordinates are metres, far from where the squares overflow or
/// underflow, and a square root is correctly rounded on every target (the same bits
/// everywhere), at a fraction of `hypot`'s cost: the corridor's search takes tens of
/// thousands a plan.
fn planar_norm(x: Real, y: Real) -> Real {
    (x * x + y * y).sqrt()
}

/// Golden-section steps of [`Piece::closest_to_segment`] (the bracket shrinks to
/// 0.618⁶⁰ ≈ 3·10⁻¹³ of the segment).
const GOLDEN_STEPS: usize = 60;

impl Piece {
    /// A box of half extents `half` at `center`, turned by `yaw_deg`.
    pub fn cuboid(center: Vec3, half: Vec3, yaw_deg: Real) -> Self {
        let (s, c) = libm::sincos(yaw_deg.to_radians());
        Self::Cuboid { center, half, heading: [c, s] }
    }

    /// The point of the piece nearest `p` (`p` itself inside).
    pub fn project(&self, p: Vec3) -> Vec3 {
        match *self {
            Self::Cuboid { center, half, heading: [c, s] } => {
                let d = p - center;
                let (x, y) = (c * d.x + s * d.y, -s * d.x + c * d.y);
                let (x, y, z) = (x.clamp(-half.x, half.x), y.clamp(-half.y, half.y), d.z.clamp(-half.z, half.z));
                center + Vec3::new(c * x - s * y, s * x + c * y, z)
            }
            Self::Cylinder { center, radius, z_min, z_max } => {
                let (dx, dy) = (p.x - center[0], p.y - center[1]);
                let r = planar_norm(dx, dy);
                let k = if r > radius { radius / r } else { 1.0 };
                Vec3::new(center[0] + k * dx, center[1] + k * dy, p.z.clamp(z_min, z_max))
            }
            Self::Below { z } => Vec3::new(p.x, p.y, p.z.min(z)),
        }
    }

    /// Distance from `p` to the piece, m (0 inside).
    pub fn distance(&self, p: Vec3) -> Real {
        match *self {
            // The projection's offset, formed directly: radially the way beyond the radius,
            // vertically the way beyond the heights.
            Self::Cylinder { center, radius, z_min, z_max } => {
                let radial = (planar_norm(p.x - center[0], p.y - center[1]) - radius).max(0.0);
                planar_norm(radial, p.z - p.z.clamp(z_min, z_max))
            }
            Self::Below { z } => (p.z - z).max(0.0),
            Self::Cuboid { .. } => (p - self.project(p)).norm(),
        }
    }

    /// max over the piece of n·x (+∞ where the piece is unbounded in that direction).
    pub fn support(&self, n: Vec3) -> Real {
        match *self {
            Self::Cuboid { center, half, heading: [c, s] } => {
                let (nx, ny) = (c * n.x + s * n.y, -s * n.x + c * n.y);
                n.dot(&center) + half.x * nx.abs() + half.y * ny.abs() + half.z * n.z.abs()
            }
            Self::Cylinder { center, radius, z_min, z_max } => {
                n.x * center[0]
                    + n.y * center[1]
                    + 0.5 * (z_min + z_max) * n.z
                    + radius * planar_norm(n.x, n.y)
                    + 0.5 * (z_max - z_min) * n.z.abs()
            }
            Self::Below { z } => {
                if n.x == 0.0 && n.y == 0.0 && n.z >= 0.0 {
                    n.z * z
                } else {
                    Real::INFINITY
                }
            }
        }
    }

    /// The vertical prism holding a bounded piece: the disc's centre and radius (a box's
    /// footprint's circumscribed circle), and the heights; `None` for the half-space.
    fn prism(&self) -> Option<([Real; 2], Real, Real, Real)> {
        match *self {
            Self::Cuboid { center, half, .. } => {
                Some(([center.x, center.y], planar_norm(half.x, half.y), center.z - half.z, center.z + half.z))
            }
            Self::Cylinder { center, radius, z_min, z_max } => Some((center, radius, z_min, z_max)),
            Self::Below { .. } => None,
        }
    }

    /// A lower bound on the distance from the segment `a`–`b` to the piece: cheap, for
    /// skipping far pieces. Every piece lies in a vertical prism over a disc (its own, or
    /// the one round a box's footprint) and between two heights; dropping the height and
    /// dropping the plane are both 1-Lipschitz, so the distance is at least the hypotenuse
    /// of the horizontal gap to the disc and the vertical gap to the heights (exact for the
    /// half-space below a height).
    pub fn distance_bound(&self, a: Vec3, b: Vec3) -> Real {
        let Some((center, radius, z_min, z_max)) = self.prism() else {
            return self.box_distance_bound(a.inf(&b), a.sup(&b));
        };
        let vertical = (z_min - a.z.max(b.z)).max(a.z.min(b.z) - z_max).max(0.0);
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let (cx, cy) = (center[0] - a.x, center[1] - a.y);
        let len2 = dx * dx + dy * dy;
        let s = if len2 > 0.0 { ((cx * dx + cy * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let horizontal = (planar_norm(cx - s * dx, cy - s * dy) - radius).max(0.0);
        planar_norm(horizontal, vertical)
    }

    /// A lower bound on the distance from the box [`lo`, `hi`] to the piece, as
    /// [`Piece::distance_bound`] bounds a segment's: the horizontal gap from the disc to the
    /// box's footprint and the vertical gap, together.
    pub fn box_distance_bound(&self, lo: Vec3, hi: Vec3) -> Real {
        let Some((center, radius, z_min, z_max)) = self.prism() else {
            return match *self {
                Self::Below { z } => (lo.z - z).max(0.0),
                _ => 0.0,
            };
        };
        let vertical = (z_min - hi.z).max(lo.z - z_max).max(0.0);
        let dx = (lo.x - center[0]).max(center[0] - hi.x).max(0.0);
        let dy = (lo.y - center[1]).max(center[1] - hi.y).max(0.0);
        let horizontal = (planar_norm(dx, dy) - radius).max(0.0);
        planar_norm(horizontal, vertical)
    }

    /// The closest points of the segment `a`–`b` and the piece: (point of the segment,
    /// point of the piece, distance). The distance to a convex set is convex along a
    /// segment, so a golden-section search finds its minimum; the piece's point is the
    /// projection of the segment's, so the plane through it normal to their difference
    /// supports the piece exactly whatever the search's last digits.
    pub fn closest_to_segment(&self, a: Vec3, b: Vec3) -> (Vec3, Vec3, Real) {
        if let Self::Below { z } = *self {
            let p = if a.z <= b.z { a } else { b };
            let q = Vec3::new(p.x, p.y, p.z.min(z));
            return (p, q, (p - q).norm());
        }
        let at = |s: Real| a + (b - a) * s;
        let f = |s: Real| self.distance(at(s));
        let g = 0.5 * (Real::sqrt(5.0) - 1.0);
        let (mut lo, mut hi) = (0.0, 1.0);
        let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (f(x1), f(x2));
        for _ in 0..GOLDEN_STEPS {
            if f1 <= f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - g * (hi - lo);
                f1 = f(x1);
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + g * (hi - lo);
                f2 = f(x2);
            }
        }
        // The ends too: the minimum of a convex function on [0, 1] may sit at either.
        let mut best = (0.5 * (lo + hi), f(0.5 * (lo + hi)));
        for s in [0.0, 1.0] {
            let d = f(s);
            if d < best.1 {
                best = (s, d);
            }
        }
        let p = at(best.0);
        let q = self.project(p);
        (p, q, best.1)
    }
}

impl Piece {
    /// Whether the segment `a`–`b` keeps at least `need` from the piece: the golden-section
    /// search of [`Piece::closest_to_segment`], stopped as soon as a probe comes closer
    /// (not clear) or the probes prove it clear (the distance is convex along the segment
    /// and changes by at most the segment's length times the change of the parameter, so
    /// no point of the bracket left can be closer than the best probe less that).
    pub fn segment_clears(&self, a: Vec3, b: Vec3, need: Real) -> bool {
        if self.distance_bound(a, b) >= need {
            return true;
        }
        let len = (b - a).norm();
        let at = |s: Real| a + (b - a) * s;
        let f = |s: Real| self.distance(at(s));
        let (fa, fb) = (f(0.0), f(1.0));
        if fa < need || fb < need {
            return false;
        }
        let g = 0.5 * (Real::sqrt(5.0) - 1.0);
        let (mut lo, mut hi) = (0.0, 1.0);
        let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (f(x1), f(x2));
        for _ in 0..GOLDEN_STEPS {
            let best = f1.min(f2);
            if best < need {
                return false;
            }
            // The minimum lies in [lo, hi]; from the nearest probe it is at most the
            // bracket away.
            if best - len * (hi - lo) >= need {
                return true;
            }
            if f1 <= f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - g * (hi - lo);
                f1 = f(x1);
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + g * (hi - lo);
                f2 = f(x2);
            }
        }
        f1.min(f2) >= need
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Projections, supports and segment distances against values worked by hand, and the
    /// support function against the projection's defining property on random directions.
    #[test]
    fn the_pieces_geometry_is_exact() {
        let b = Piece::cuboid(Vec3::new(1.0, 0.0, 1.0), Vec3::new(1.0, 0.5, 1.0), 90.0);
        // Turned 90°: its long half extent (1) lies along the world's y.
        assert!((b.project(Vec3::new(1.0, 3.0, 1.0)) - Vec3::new(1.0, 1.0, 1.0)).norm() < 1e-12);
        assert!((b.support(Vec3::new(0.0, 1.0, 0.0)) - 1.0).abs() < 1e-12);
        assert!((b.support(Vec3::new(1.0, 0.0, 0.0)) - 1.5).abs() < 1e-12);
        let c = Piece::Cylinder { center: [0.0, 0.0], radius: 0.5, z_min: 0.0, z_max: 2.0 };
        assert!((c.distance(Vec3::new(1.5, 0.0, 3.0)) - Real::sqrt(2.0)).abs() < 1e-12);
        assert!((c.support(Vec3::new(0.6, 0.8, 0.0)) - 0.5).abs() < 1e-12);
        assert!((c.support(Vec3::new(0.0, 0.0, -1.0))).abs() < 1e-12);
        let ground = Piece::Below { z: 0.2 };
        assert_eq!(ground.support(Vec3::new(0.0, 0.0, 1.0)), 0.2);
        assert_eq!(ground.support(Vec3::new(0.1, 0.0, 1.0)), Real::INFINITY);
        // A segment passing the cylinder at 1 m from its axis, level with its middle.
        let (p, q, d) = c.closest_to_segment(Vec3::new(-3.0, 1.0, 1.0), Vec3::new(2.0, 1.0, 1.0));
        assert!((d - 0.5).abs() < 1e-9 && (p - Vec3::new(0.0, 1.0, 1.0)).norm() < 1e-6, "{p} {q} {d}");
        // The support function bounds every projected point, and is reached.
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as Real / (1u64 << 53) as Real) * 8.0 - 4.0
        };
        // The distance, formed directly for the cylinder and the half-space, is the
        // projection's offset, outside and inside (0).
        for piece in [b, c, ground] {
            for _ in 0..200 {
                let x = Vec3::new(rnd(), rnd(), rnd());
                let offset = (x - piece.project(x)).norm();
                assert!((piece.distance(x) - offset).abs() <= 1e-12 * offset.max(1.0), "{piece:?} {x}");
            }
        }
        for piece in [b, c] {
            for _ in 0..200 {
                let n = Vec3::new(rnd(), rnd(), rnd()).normalize();
                let h = piece.support(n);
                let x = piece.project(Vec3::new(rnd(), rnd(), rnd()));
                assert!(n.dot(&x) <= h + 1e-12);
                // Far along n, the projection reaches the support.
                let far = piece.project(n * 1e6);
                assert!((n.dot(&far) - h).abs() < 1e-3 * h.abs().max(1.0), "{piece:?} {n}");
            }
        }
    }

    /// The cheap bound never exceeds the exact segment distance (golden section), and it is
    /// tight for a segment level with a cylinder's middle passing beside it.
    #[test]
    fn the_distance_bound_is_a_lower_bound() {
        let mut seed = 11u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as Real / (1u64 << 53) as Real) * 6.0 - 3.0
        };
        let pieces = [
            Piece::cuboid(Vec3::new(0.5, -0.2, 1.0), Vec3::new(0.4, 0.7, 0.3), 35.0),
            Piece::Cylinder { center: [-0.3, 0.4], radius: 0.2, z_min: 0.5, z_max: 2.5 },
            Piece::Below { z: -1.0 },
        ];
        for _ in 0..2000 {
            let (a, b) = (Vec3::new(rnd(), rnd(), rnd()), Vec3::new(rnd(), rnd(), rnd()));
            for piece in &pieces {
                let exact = piece.closest_to_segment(a, b).2;
                assert!(piece.distance_bound(a, b) <= exact + 1e-12, "{piece:?} {a} {b}");
                assert_eq!(piece.segment_clears(a, b, 0.3), exact >= 0.3, "{piece:?} {a} {b} {exact}");
                // Every point of the segment lies in its bounding box.
                assert!(piece.box_distance_bound(a.inf(&b), a.sup(&b)) <= exact + 1e-12, "{piece:?} {a} {b}");
            }
        }
        let c = pieces[1];
        let (a, b) = (Vec3::new(-3.0, 1.4, 1.5), Vec3::new(3.0, 1.4, 1.5));
        assert!((c.distance_bound(a, b) - 0.8).abs() < 1e-12);
    }
}
