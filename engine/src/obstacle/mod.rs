//! Obstacles: axis-aligned and rotated boxes, vertical cylinders, the ground, and gates (a
//! box frame with a rectangular opening), each with an exact signed distance (negative
//! inside), and the convex pieces they are made of ([`Piece`]: a gate is four bars) with
//! the projection and support function the corridor planner and the collision check use.
//! The scenario holds them (`scenario.obstacles`); this module knows no scenario.

mod piece;

pub use piece::Piece;

use crate::math::{Real, Vec3};
use serde::{Deserialize, Serialize};

/// One obstacle. Sizes are full extents; `yaw_deg` turns a box or a gate about the
/// vertical through its centre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A box.
    Box {
        /// Shown in messages.
        #[serde(default)]
        name: String,
        /// Centre, m.
        center: [Real; 3],
        /// Extents along its own x, y, z, m.
        #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
        size: [Real; 3],
        /// Heading of its x axis from the world's, degrees.
        #[serde(default)]
        yaw_deg: Real,
    },
    /// A vertical cylinder.
    Cylinder {
        /// Shown in messages.
        #[serde(default)]
        name: String,
        /// Axis position (x, y), m.
        center: [Real; 2],
        /// m.
        #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
        radius: Real,
        /// Bottom, m.
        z_min: Real,
        /// Top, m.
        z_max: Real,
    },
    /// Everything below the height `z`.
    Ground {
        /// Shown in messages.
        #[serde(default)]
        name: String,
        /// m.
        #[serde(default)]
        z: Real,
    },
    /// A gate: a frame of outer extents `size` (its own x is the thin axis flown through)
    /// with an opening of `opening` = (width along its y, height along z) at its centre.
    Gate {
        /// Shown in messages.
        #[serde(default)]
        name: String,
        /// Centre, m.
        center: [Real; 3],
        /// Outer extents (thickness, width, height), m.
        #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
        size: [Real; 3],
        /// The opening (width, height), m.
        #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
        opening: [Real; 2],
        /// Heading of its x axis from the world's, degrees.
        #[serde(default)]
        yaw_deg: Real,
    },
}

/// Signed distance from `p` to an axis-aligned box of half extents `h` at the origin.
fn box_distance(p: Vec3, h: Vec3) -> Real {
    let q = Vec3::new(p.x.abs() - h.x, p.y.abs() - h.y, p.z.abs() - h.z);
    let outside = Vec3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0)).norm();
    outside + q.x.max(q.y).max(q.z).min(0.0)
}

/// `p` in the frame of an obstacle centred at `c` and turned by `yaw_deg`.
pub(crate) fn local(p: Vec3, c: [Real; 3], yaw_deg: Real) -> Vec3 {
    let (s, co) = libm::sincos(yaw_deg.to_radians());
    let d = p - Vec3::from(c);
    Vec3::new(co * d.x + s * d.y, -s * d.x + co * d.y, d.z)
}

impl ObstacleSpec {
    /// Its name, or its kind and index when it has none.
    pub fn label(&self, index: usize) -> String {
        let (name, kind) = match self {
            Self::Box { name, .. } => (name, "box"),
            Self::Cylinder { name, .. } => (name, "cylinder"),
            Self::Ground { name, .. } => (name, "ground"),
            Self::Gate { name, .. } => (name, "gate"),
        };
        if name.is_empty() {
            format!("obstacles[{index}] (a {kind})")
        } else {
            format!("obstacles[{index}] `{name}` (a {kind})")
        }
    }

    /// Signed distance from `p`, m: positive outside, negative inside (exact for the box,
    /// the cylinder and the ground; for a gate the least of its four bars').
    pub fn distance(&self, p: Vec3) -> Real {
        match self {
            Self::Box { center, size, yaw_deg, .. } => {
                box_distance(local(p, *center, *yaw_deg), Vec3::from(*size) * 0.5)
            }
            Self::Cylinder { center, radius, z_min, z_max, .. } => {
                let radial = libm::hypot(p.x - center[0], p.y - center[1]) - radius;
                let half = 0.5 * (z_max - z_min);
                let vertical = (p.z - 0.5 * (z_min + z_max)).abs() - half;
                let outside = libm::hypot(radial.max(0.0), vertical.max(0.0));
                outside + radial.max(vertical).min(0.0)
            }
            Self::Ground { z, .. } => p.z - z,
            Self::Gate { center, size, opening, yaw_deg, .. } => {
                let q = local(p, *center, *yaw_deg);
                gate_bars(*size, *opening)
                    .iter()
                    .map(|(c, half)| box_distance(q - c, *half))
                    .fold(Real::INFINITY, Real::min)
            }
        }
    }

    /// The convex pieces it is made of: one for a box, a cylinder or the ground, the four
    /// bars of a gate. The obstacle is their union.
    pub fn pieces(&self) -> Vec<Piece> {
        match self {
            Self::Box { center, size, yaw_deg, .. } => {
                vec![Piece::cuboid(Vec3::from(*center), Vec3::from(*size) * 0.5, *yaw_deg)]
            }
            Self::Cylinder { center, radius, z_min, z_max, .. } => {
                vec![Piece::Cylinder { center: [center[0], center[1]], radius: *radius, z_min: *z_min, z_max: *z_max }]
            }
            Self::Ground { z, .. } => vec![Piece::Below { z: *z }],
            Self::Gate { center, size, opening, yaw_deg, .. } => gate_bars(*size, *opening)
                .iter()
                .map(|(c, half)| {
                    let (s, co) = libm::sincos(yaw_deg.to_radians());
                    let world = Vec3::new(co * c.x - s * c.y, s * c.x + co * c.y, c.z) + Vec3::from(*center);
                    Piece::cuboid(world, *half, *yaw_deg)
                })
                .collect(),
        }
    }
}

/// A gate's four bars in its own frame: (centre, half extents) of the left and right posts
/// and the top and bottom bars.
fn gate_bars(size: [Real; 3], opening: [Real; 2]) -> [(Vec3, Vec3); 4] {
    let (t, w, h) = (0.5 * size[0], 0.5 * size[1], 0.5 * size[2]);
    let (ow, oh) = (0.5 * opening[0], 0.5 * opening[1]);
    let side = 0.5 * (w - ow);
    let cap = 0.5 * (h - oh);
    [
        (Vec3::new(0.0, ow + side, 0.0), Vec3::new(t, side, h)),
        (Vec3::new(0.0, -(ow + side), 0.0), Vec3::new(t, side, h)),
        (Vec3::new(0.0, 0.0, oh + cap), Vec3::new(t, ow, cap)),
        (Vec3::new(0.0, 0.0, -(oh + cap)), Vec3::new(t, ow, cap)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distances against values worked by hand: outside a face, an edge and a corner,
    /// inside, a turned box, the cylinder's side, top and rim, the ground, a gate's opening.
    #[test]
    fn signed_distances_are_exact() {
        let b = ObstacleSpec::Box { name: String::new(), center: [1.0, 0.0, 1.0], size: [2.0, 2.0, 2.0], yaw_deg: 0.0 };
        let close = |a: Real, b: Real| (a - b).abs() < 1e-12;
        assert!(close(b.distance(Vec3::new(3.0, 0.0, 1.0)), 1.0));
        assert!(close(b.distance(Vec3::new(3.0, 2.0, 1.0)), Real::sqrt(2.0)));
        assert!(close(b.distance(Vec3::new(3.0, 2.0, 3.0)), Real::sqrt(3.0)));
        assert!(close(b.distance(Vec3::new(1.0, 0.0, 1.5)), -0.5));
        let turned = ObstacleSpec::Box { name: String::new(), center: [0.0; 3], size: [2.0, 0.2, 1.0], yaw_deg: 90.0 };
        assert!(close(turned.distance(Vec3::new(0.0, 1.5, 0.0)), 0.5), "its long side is along y");
        assert!(close(turned.distance(Vec3::new(0.6, 0.0, 0.0)), 0.5));
        let c = ObstacleSpec::Cylinder { name: String::new(), center: [0.0, 0.0], radius: 0.5, z_min: 0.0, z_max: 2.0 };
        assert!(close(c.distance(Vec3::new(1.5, 0.0, 1.0)), 1.0));
        assert!(close(c.distance(Vec3::new(0.0, 0.0, 3.0)), 1.0));
        assert!(close(c.distance(Vec3::new(0.8, 0.0, 2.4)), 0.5));
        assert!(close(c.distance(Vec3::new(0.0, 0.1, 1.0)), -0.4));
        let g = ObstacleSpec::Ground { name: String::new(), z: 0.0 };
        assert!(close(g.distance(Vec3::new(4.0, 5.0, 0.3)), 0.3));
        let gate = ObstacleSpec::Gate {
            name: "g".into(),
            center: [0.0, 0.0, 1.0],
            size: [0.1, 2.0, 2.0],
            opening: [1.0, 1.0],
            yaw_deg: 0.0,
        };
        assert!(close(gate.distance(Vec3::new(0.0, 0.0, 1.0)), 0.5), "the opening's centre");
        assert!(close(gate.distance(Vec3::new(0.0, 0.75, 1.0)), -0.05), "inside a post");
        assert!(close(gate.distance(Vec3::new(1.0, 0.75, 1.0)), 0.95), "in front of a post");
    }

    /// Outside every obstacle, the distance is the least of its pieces' (the pieces' union
    /// is the obstacle), on a grid of points around each kind.
    #[test]
    fn the_pieces_make_up_the_obstacle() {
        let shapes = [
            ObstacleSpec::Box { name: String::new(), center: [0.5, -0.2, 1.0], size: [1.0, 2.0, 0.5], yaw_deg: 30.0 },
            ObstacleSpec::Cylinder { name: String::new(), center: [0.0, 0.3], radius: 0.4, z_min: 0.0, z_max: 1.5 },
            ObstacleSpec::Gate {
                name: String::new(),
                center: [0.0, 0.0, 1.0],
                size: [0.2, 2.0, 1.6],
                opening: [1.2, 0.8],
                yaw_deg: -50.0,
            },
            ObstacleSpec::Ground { name: String::new(), z: 0.1 },
        ];
        for o in &shapes {
            let pieces = o.pieces();
            for i in 0..9 {
                for j in 0..9 {
                    for k in 0..9 {
                        let p = Vec3::new(-2.0 + 0.5 * i as Real, -2.0 + 0.5 * j as Real, -1.0 + 0.5 * k as Real);
                        let d = o.distance(p);
                        let least = pieces.iter().map(|q| q.distance(p)).fold(Real::INFINITY, Real::min);
                        if d > 0.0 {
                            assert!((d - least).abs() < 1e-12, "{o:?} at {p}: {d} vs {least}");
                        } else {
                            assert!(least < 1e-12, "{o:?} at {p}: inside, {least}");
                        }
                    }
                }
            }
        }
    }
}
