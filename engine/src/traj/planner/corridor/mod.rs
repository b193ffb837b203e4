//! Safe flight corridors around obstacles (after Liu, Watterson, Mohta, Sun, Bhattacharya,
//! Taylor, Kumar, "Planning Dynamically Feasible Trajectories for Quadrotors Using Safe
//! Flight Corridors in 3-D Complex Environments", RA-L 2017): a front-end search finds a
//! collision-free polyline between consecutive waypoints (`search.rs`); along each of its
//! segments a convex polytope of free space is built; each knot span of the B-spline is
//! given one polytope and its degree + 1 control points must lie in it, so by the convex
//! hull property the whole curve does.
//!
//! The polytopes follow Liu et al.'s construction with one change. They grow an ellipsoid
//! from the segment against a point cloud and take a tangent plane where it touches; our
//! obstacles are analytic convex pieces, so the exact closest points of the segment and
//! each piece give the plane directly: tangent to the piece inflated by the vehicle radius,
//! normal to the line of closest approach. It separates exactly (the piece's point is a
//! projection, so the plane supports the piece whatever the search's last digits), and it
//! leaves all the room on the segment's side. Pieces are taken nearest first and skipped
//! when a plane already excludes them (their support function says so exactly), as Liu
//! et al. prune, and a box around the segment bounds the polytope. FIRI (Wang et al.
//! 2022) would give larger polytopes by maximising an inscribed ellipsoid, at the price of
//! an SDP per polytope; the closest-point planes already hold every segment with its
//! clearance margin, which is what the planner needs to be feasible.

mod faces;
mod ipm;
mod ldl;
pub(super) mod qp;
mod search;

use super::{PlanBounds, PlanError, Waypoint};
use crate::math::{Real, Vec3};
use crate::obstacle::{ObstacleSpec, Piece};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::{Arc, Mutex};

/// Obstacles a plan must clear, with the vehicle's radius.
#[derive(Clone, Debug)]
pub struct CorridorSpec {
    /// The obstacles.
    pub obstacles: Vec<ObstacleSpec>,
    /// Vehicle radius they are inflated by, m: the plan clears every obstacle by it.
    pub radius: Real,
    /// Clearance kept beyond the radius where there is room (for the tracking error), m:
    /// the front end searches with it and the planes are placed with it, short of where a
    /// segment of the path passes closer (near a waypoint close to an obstacle: half way).
    pub margin: Real,
    /// The geometry last built (it does not depend on the waypoints' times, which the free
    /// times search changes): the waypoints' positions it was built for, and what it gave.
    cache: Arc<Mutex<Option<Cached>>>,
}

/// The waypoints' positions a geometry was built for, and what it gave.
type Cached = (Vec<[Real; 3]>, Result<Geometry, PlanError>);

impl PartialEq for CorridorSpec {
    fn eq(&self, other: &Self) -> bool {
        self.obstacles == other.obstacles && self.radius == other.radius && self.margin == other.margin
    }
}

impl CorridorSpec {
    /// The obstacles and the radius.
    pub fn new(obstacles: Vec<ObstacleSpec>, radius: Real) -> Self {
        Self { obstacles, radius, margin: 0.0, cache: Arc::default() }
    }

    /// With a clearance `margin` beyond the radius, m.
    pub fn with_margin(self, margin: Real) -> Self {
        Self { margin, cache: Arc::default(), ..self }
    }
}

/// A convex polytope {x : aᵢ·x ≤ bᵢ}, unit normals.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Polytope {
    /// Outward unit normals.
    pub a: Vec<[Real; 3]>,
    /// Offsets, m.
    pub b: Vec<Real>,
}

impl Polytope {
    /// The largest aᵢ·x − bᵢ: ≤ 0 inside.
    pub fn violation(&self, x: [Real; 3]) -> Real {
        self.a
            .iter()
            .zip(&self.b)
            .map(|(a, b)| a[0] * x[0] + a[1] * x[1] + a[2] * x[2] - b)
            .fold(Real::NEG_INFINITY, Real::max)
    }

    fn push(&mut self, a: Vec3, b: Real) {
        self.a.push([a.x, a.y, a.z]);
        self.b.push(b);
    }
}

/// The corridor of a plan: the front end's paths, a polytope per path segment, and the
/// times at which the plan passes from one to the next.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Corridor {
    /// Per pair of consecutive waypoints, the polyline found (both waypoints included).
    pub paths: Vec<Vec<[Real; 3]>>,
    /// One polytope per polyline segment, in order along the path.
    pub polytopes: Vec<Polytope>,
    /// The times bounding each polytope's share of the plan (one more than polytopes).
    pub times: Vec<Real>,
    /// For each knot span of the plan, in order, the polytope its control points lie in.
    pub span_polytope: Vec<usize>,
    /// The search grid's finest cell used, m (0 when every pair was a straight segment).
    pub cell_m: Real,
}

/// The time-independent part: paths and polytopes.
#[derive(Clone, Debug)]
struct Geometry {
    paths: Vec<Vec<Vec3>>,
    polytopes: Vec<Polytope>,
    cell: Real,
}

/// The obstacles' convex pieces, each with its obstacle's index.
pub(super) struct Pieces {
    pieces: Vec<(usize, Piece)>,
}

impl Pieces {
    fn new(obstacles: &[ObstacleSpec]) -> Self {
        Self {
            pieces: obstacles
                .iter()
                .enumerate()
                .flat_map(|(i, o)| o.pieces().into_iter().map(move |p| (i, p)))
                .collect(),
        }
    }

    /// The pieces that may come within `reach` of the box [`lo`, `hi`], in order.
    fn near_box(&self, lo: Vec3, hi: Vec3, reach: Real) -> Pieces {
        Pieces { pieces: self.pieces.iter().filter(|(_, p)| p.box_distance_bound(lo, hi) < reach).copied().collect() }
    }

    /// Whether every piece is the half-space below a height or stands from `z_lo` or below
    /// to `z_hi` or above: then a point's clearance from them, at any height in between, is
    /// its horizontal clearance from the upright ones and its height over the ground.
    pub(super) fn upright_through(&self, z_lo: Real, z_hi: Real) -> bool {
        self.pieces.iter().all(|(_, p)| match *p {
            Piece::Below { .. } => true,
            Piece::Cylinder { z_min, z_max, .. } => z_min <= z_lo && z_max >= z_hi,
            Piece::Cuboid { center, half, .. } => center.z - half.z <= z_lo && center.z + half.z >= z_hi,
        })
    }

    /// The pieces that are not half-spaces below a height.
    pub(super) fn upright(&self) -> Pieces {
        Pieces { pieces: self.pieces.iter().filter(|(_, p)| !matches!(p, Piece::Below { .. })).copied().collect() }
    }

    /// The highest of the half-spaces below a height (−∞ when there is none), m.
    pub(super) fn floor(&self) -> Real {
        self.pieces
            .iter()
            .filter_map(|(_, p)| match *p {
                Piece::Below { z } => Some(z),
                _ => None,
            })
            .fold(Real::NEG_INFINITY, Real::max)
    }

    /// Distance from `p` to the nearest piece.
    pub(super) fn clearance(&self, p: Vec3) -> Real {
        self.pieces.iter().map(|(_, piece)| piece.distance(p)).fold(Real::INFINITY, Real::min)
    }

    /// The pieces that may come within `reach` of some point within `within` of `p`:
    /// their indices, pushed onto `out`.
    pub(super) fn near(&self, p: Vec3, within: Real, reach: Real, out: &mut Vec<u32>) {
        for (k, (_, piece)) in self.pieces.iter().enumerate() {
            if piece.distance_bound(p, p) < reach + within {
                out.push(k as u32);
            }
        }
    }

    /// Distance from `p` to the nearest of the pieces `among`, at most `cap`.
    pub(super) fn clearance_among(&self, p: Vec3, among: &[u32], cap: Real) -> Real {
        among.iter().map(|&k| self.pieces[k as usize].1.distance(p)).fold(cap, Real::min)
    }

    /// Whether the segment clears every piece by at least `need`.
    pub(super) fn segment_clear(&self, a: Vec3, b: Vec3, need: Real) -> bool {
        self.pieces.iter().all(|(_, piece)| piece.segment_clears(a, b, need))
    }

    /// The obstacle nearest the segment (deepest into it): the one in the way.
    fn in_the_way(&self, a: Vec3, b: Vec3) -> Option<usize> {
        let mut best = (Real::INFINITY, None);
        for (i, piece) in &self.pieces {
            let d = piece.closest_to_segment(a, b).2;
            if d < best.0 {
                best = (d, Some(*i));
            }
        }
        best.1
    }
}

/// The samples [`clear`] checks: `samples` + 1 instants `dt` apart from `t0`, the curve's
/// speed bound (its velocity curve's largest control point), and the clearance each sample
/// needs (the radius, the margin, and half the way the curve can go between samples).
struct Sampling {
    t0: Real,
    dt: Real,
    samples: usize,
    speed: Real,
    need: Real,
}

fn sampling(curve: &crate::traj::bspline::BSpline<3>, spec: &CorridorSpec) -> Sampling {
    /// Samples checked at most; a plan that needs more to be sure goes to the corridor.
    const MAX_SAMPLES: usize = 20_000;
    let (t0, t1) = (curve.knots[0], curve.knots[curve.knots.len() - 1]);
    let p = curve.degree;
    let speed = (0..curve.control_points.len() - 1)
        .map(|i| {
            let den = curve.knots[i + p + 1] - curve.knots[i + 1];
            if den <= 0.0 {
                return 0.0;
            }
            let (a, b) = (Vec3::from(curve.control_points[i]), Vec3::from(curve.control_points[i + 1]));
            (b - a).norm() * p as Real / den
        })
        .fold(0.0, Real::max);
    let step = 0.2 * spec.radius.max(1e-3);
    let samples = libm::ceil((t1 - t0) * speed / step).clamp(1.0, MAX_SAMPLES as Real) as usize;
    let dt = (t1 - t0) / samples as Real;
    Sampling { t0, dt, samples, speed, need: spec.radius + spec.margin + 0.5 * speed * dt }
}

/// Whether the curve clears every obstacle by the radius and the margin, exactly: sampled
/// so densely that between samples it cannot move more than a tenth of the radius (its speed
/// is bounded by its velocity curve's largest control point, by the convex hull property),
/// and each sample asked for that much more.
pub(super) fn clear(curve: &crate::traj::bspline::BSpline<3>, spec: &CorridorSpec) -> bool {
    let pieces = Pieces::new(&spec.obstacles);
    let Sampling { t0, dt, samples, speed, need } = sampling(curve, spec);
    // A sample with clearance c vouches for the next ones while c less the way the curve
    // can have come since (speed · time) is still at least `need`: they are skipped, and
    // the answer is every sample's.
    let mut i = 0;
    while i <= samples {
        let c = pieces.clearance(Vec3::from(curve.eval_derivs::<1>(t0 + dt * i as Real)[0]));
        if c < need {
            return false;
        }
        let mut j = i + 1;
        while j <= samples && c - speed * dt * (j - i) as Real >= need + 1e-9 {
            j += 1;
        }
        i = j;
    }
    true
}

/// How far the box around a segment reaches beyond it, m: `LOCAL_RANGE` plus twice the
/// radius.
const LOCAL_RANGE: Real = 1.0;

/// The polytope of the segment `a`–`b`: a box around it, cut by a tangent plane per piece
/// near enough to matter and not yet excluded.
fn polytope(pieces: &Pieces, radius: Real, margin: Real, a: Vec3, b: Vec3) -> Polytope {
    let mut out = Polytope { a: Vec::new(), b: Vec::new() };
    let d = b - a;
    let len = d.norm();
    let e1 = if len > 0.0 { d / len } else { Vec3::x() };
    let helper = if e1.z.abs() < 0.9 { Vec3::z() } else { Vec3::x() };
    let e2 = e1.cross(&helper).normalize();
    let e3 = e1.cross(&e2);
    let mid = (a + b) * 0.5;
    let reach = LOCAL_RANGE + 2.0 * radius;
    for (e, half) in [(e1, 0.5 * len + reach), (e2, reach), (e3, reach)] {
        out.push(e, e.dot(&mid) + half);
        out.push(-e, -e.dot(&mid) + half);
    }
    // Every point of the box lies within √3 · reach of the segment.
    let near = Real::sqrt(3.0) * reach + radius;
    // Nearest first, by exact distance; but a piece's exact distance (a golden-section
    // search) is found only when its cheap lower bound comes up and the planes so far do
    // not already exclude it: those planes are fewer than the ones it would meet in its
    // exact turn, so it would be skipped then too. A min-heap of (distance, exact?, index),
    // a bound ahead of an equal exact distance, gives the order of a stable sort by exact
    // distance.
    let excluded = |out: &Polytope, piece: &Piece| {
        out.a.iter().zip(&out.b).any(|(n, off)| -piece.support(-Vec3::from(*n)) - radius >= *off)
    };
    let mut queue: BinaryHeap<Reverse<(u64, bool, usize)>> = pieces
        .pieces
        .iter()
        .enumerate()
        .filter_map(|(k, (_, piece))| {
            let bound = piece.distance_bound(a, b);
            (bound < near).then_some(Reverse((order_key(bound), false, k)))
        })
        .collect();
    let mut closest: Vec<(Vec3, Vec3, Real)> = vec![(Vec3::zeros(), Vec3::zeros(), 0.0); pieces.pieces.len()];
    while let Some(Reverse((_, exact, k))) = queue.pop() {
        let piece = &pieces.pieces[k].1;
        // Excluded already: the inflated piece lies wholly beyond one of the planes.
        if excluded(&out, piece) {
            continue;
        }
        if !exact {
            closest[k] = piece.closest_to_segment(a, b);
            if closest[k].2 < near {
                queue.push(Reverse((order_key(closest[k].2), true, k)));
            }
            continue;
        }
        let (p, q, dist) = closest[k];
        if dist <= 0.0 {
            continue;
        }
        let n = (p - q) / dist;
        // Free side n·x ≥ n·q + ρ, written as (−n)·x ≤ −(n·q + ρ): ρ the radius and the
        // margin, less where the segment itself passes closer: then half the way from the
        // radius to the segment, so that the polytope keeps room around it.
        let rho = (radius + margin).min(radius + 0.5 * (dist - radius).max(0.0));
        out.push(-n, -(n.dot(&q) + rho));
    }
    out
}

/// A key whose order as an integer is `total_cmp`'s order of the numbers.
fn order_key(v: Real) -> u64 {
    let bits = v.to_bits();
    if bits >> 63 == 1 { !bits } else { bits | 1 << 63 }
}

/// Paths and polytopes for the waypoints.
fn geometry(waypoints: &[Waypoint], spec: &CorridorSpec, bounds: &PlanBounds) -> Result<Geometry, PlanError> {
    let pieces = Pieces::new(&spec.obstacles);
    let lo = bounds.box_min.map_or(Vec3::repeat(Real::NEG_INFINITY), Vec3::from);
    let hi = bounds.box_max.map_or(Vec3::repeat(Real::INFINITY), Vec3::from);
    let mut paths = Vec::new();
    let mut polytopes = Vec::new();
    let mut cell: Real = 0.0;
    for (k, pair) in waypoints.windows(2).enumerate() {
        let (a, b) = (Vec3::from(pair[0].p), Vec3::from(pair[1].p));
        // The search of a pair asks only the pieces near its domain: farther ones cannot
        // change a cell's capped clearance, a segment's test or an end's required clearance
        // (the reach `search::domain` gives).
        let (lo_k, hi_k, reach) = search::domain(a, b, spec.radius, spec.margin, lo, hi);
        let near = pieces.near_box(lo_k, hi_k, reach);
        let search = search::Search { pieces: &near, radius: spec.radius, margin: spec.margin, lo, hi };
        let Some(found) = search.path(a, b) else {
            let obstacle = pieces
                .in_the_way(a, b)
                .map_or_else(|| "the position bounds".to_string(), |i| spec.obstacles[i].label(i));
            return Err(PlanError::Blocked { from: k, to: k + 1, obstacle, radius: spec.radius });
        };
        cell = cell.max(found.cell);
        for s in found.vertices.windows(2) {
            polytopes.push(polytope(&pieces, spec.radius, spec.margin, s[0], s[1]));
        }
        paths.push(found.vertices);
    }
    Ok(Geometry { paths, polytopes, cell })
}

/// The corridor for `waypoints` (with their times) and the knots of a plan of `degree` in
/// it: each polytope's share of time split into spans of about `span` s, at least `degree`
/// of them (so that a control point's spans touch at most two polytopes, and it lies in
/// their intersection).
pub(super) fn layout(
    waypoints: &[Waypoint],
    spec: &CorridorSpec,
    bounds: &PlanBounds,
    degree: usize,
    span: Real,
) -> Result<(Corridor, Vec<Real>), PlanError> {
    let key: Vec<[Real; 3]> = waypoints.iter().map(|w| w.p).collect();
    let geometry = {
        let mut cache = spec.cache.lock().unwrap_or_else(|e| e.into_inner());
        match &*cache {
            Some((k, g)) if *k == key => g.clone(),
            _ => {
                let g = geometry(waypoints, spec, bounds);
                *cache = Some((key, g.clone()));
                g
            }
        }
    }?;
    let mut times = vec![waypoints[0].t];
    for (pair, path) in waypoints.windows(2).zip(&geometry.paths) {
        // Time shares by length, each at least half the mean: a short last step of the
        // search into a waypoint must not squeeze `degree` spans into an instant.
        let raw: Vec<Real> = path.windows(2).map(|s| (s[1] - s[0]).norm()).collect();
        let mean = raw.iter().sum::<Real>() / raw.len() as Real;
        let lengths: Vec<Real> = raw.iter().map(|l| l.max(0.5 * mean)).collect();
        let total: Real = lengths.iter().sum();
        let (t0, t1) = (pair[0].t, pair[1].t);
        let mut run = 0.0;
        for (j, l) in lengths.iter().enumerate() {
            run += l;
            times.push(if j + 1 == lengths.len() { t1 } else { t0 + (t1 - t0) * run / total.max(Real::MIN_POSITIVE) });
        }
    }
    let mut knots = vec![times[0]; degree + 1];
    let mut span_polytope = Vec::new();
    for (j, w) in times.windows(2).enumerate() {
        let m = (((w[1] - w[0]) / span).ceil() as usize).max(degree);
        for i in 1..=m {
            knots.push(if i == m { w[1] } else { w[0] + (w[1] - w[0]) * i as Real / m as Real });
            span_polytope.push(j);
        }
    }
    // The last span's end is the first of the clamped end knots.
    knots.extend(std::iter::repeat_n(times[times.len() - 1], degree));
    let corridor = Corridor {
        paths: geometry.paths.iter().map(|p| p.iter().map(|v| [v.x, v.y, v.z]).collect()).collect(),
        polytopes: geometry.polytopes,
        times,
        span_polytope,
        cell_m: geometry.cell,
    };
    Ok((corridor, knots))
}

#[cfg(test)]
mod tests;
