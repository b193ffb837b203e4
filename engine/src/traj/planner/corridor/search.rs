//! The front end: a collision-free polyline between two waypoints. The straight segment
//! when it is clear; otherwise A* on a grid of cells over the pair's neighbourhood (as
//! Liu et al. search before building their corridors), coarse first and refined, the cells
//! free when their centres clear the inflated obstacles by enough that every edge to a
//! neighbour does too (distance is 1-Lipschitz), then shortened by keeping only the
//! vertices a clear straight segment cannot skip.

use super::Pieces;
use crate::math::{Real, Vec3};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Cells at most in one search grid (memory and time bound, also in the browser).
const MAX_CELLS: usize = 1 << 20;
/// Grid levels tried, each half the cell of the one before.
const LEVELS: usize = 4;
/// The coarsest cell: this fraction of the domain's largest extent.
const COARSE_FRACTION: Real = 1.0 / 24.0;
/// The heuristic's weight: 1, plain A*. A weight of 2 expands fewer cells (a path at most
/// twice the shortest), but its shortened paths gave `nguyen-forest` a plan its vehicle
/// could not fly in the wind.
const WEIGHT: Real = 1.0;

/// What a search needs: the pieces, the vehicle radius, and the clearance each end has.
pub(super) struct Search<'a> {
    pub(super) pieces: &'a Pieces,
    pub(super) radius: Real,
    /// Clearance beyond the radius sought where there is room, m.
    pub(super) margin: Real,
    /// The box the path must stay in (the plan's position bounds), if any.
    pub(super) lo: Vec3,
    pub(super) hi: Vec3,
}

/// A polyline found, with the cell size of the grid that found it (0 for a straight
/// segment).
pub(super) struct Found {
    pub(super) vertices: Vec<Vec3>,
    pub(super) cell: Real,
}

impl Search<'_> {
    /// The clearance each segment of a path must keep: the radius, the clearance margin and
    /// the grid's margin `margin`, less near a waypoint that is itself closer than that (half
    /// its own spare clearance beyond the radius).
    fn required(&self, margin: Real, end_clearance: Real) -> Real {
        (self.radius + self.margin + margin).min(self.radius + 0.5 * (end_clearance - self.radius).max(0.0))
    }

    /// The path from `a` to `b`; `None` when no grid level finds one.
    pub(super) fn path(&self, a: Vec3, b: Vec3) -> Option<Found> {
        let (ca, cb) = (self.pieces.clearance(a), self.pieces.clearance(b));
        let span = (b - a).norm();
        let pad = (0.5 * span).max(1.0).max(4.0 * self.radius);
        let lo = Vec3::new(a.x.min(b.x) - pad, a.y.min(b.y) - pad, a.z.min(b.z) - pad).sup(&self.lo);
        let hi = Vec3::new(a.x.max(b.x) + pad, a.y.max(b.y) + pad, a.z.max(b.z) + pad).inf(&self.hi);
        let extent = (hi - lo).max();
        let mut cell = extent * COARSE_FRACTION;
        let volume = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
        let finest = libm::cbrt(volume / MAX_CELLS as Real);
        let margin0 = 0.25 * cell;
        let end_req = self.required(margin0, ca.min(cb));
        if self.pieces.segment_clear(a, b, end_req) {
            return Some(Found { vertices: vec![a, b], cell: 0.0 });
        }
        for _ in 0..LEVELS {
            if cell < finest {
                break;
            }
            if let Some(v) = self.grid(a, b, ca, cb, lo, hi, cell) {
                return Some(Found { vertices: v, cell });
            }
            cell *= 0.5;
        }
        None
    }

    /// A* on cells of size `cell` over [lo, hi], then shortened.
    #[allow(clippy::too_many_arguments, reason = "the search's inputs, each used once")]
    fn grid(&self, a: Vec3, b: Vec3, ca: Real, cb: Real, lo: Vec3, hi: Vec3, cell: Real) -> Option<Vec<Vec3>> {
        let dims = [0, 1, 2].map(|i| (((hi[i] - lo[i]) / cell).floor() as usize).max(1));
        let count = dims[0] * dims[1] * dims[2];
        if count > MAX_CELLS {
            return None;
        }
        let margin = 0.25 * cell;
        let (req, req_a, req_b) =
            (self.radius + self.margin + margin, self.required(margin, ca), self.required(margin, cb));
        // Free centres clear by the margin plus half a cell's diagonal: every edge to a
        // neighbour (at most a diagonal long) then clears by the margin.
        let free_clearance = req + 0.5 * Real::sqrt(3.0) * cell;
        let center = |i: usize| {
            let (x, y, z) = (i % dims[0], (i / dims[0]) % dims[1], i / (dims[0] * dims[1]));
            lo + Vec3::new(x as Real + 0.5, y as Real + 0.5, z as Real + 0.5) * cell
        };
        let index_of = |p: Vec3| -> Option<[usize; 3]> {
            let q = (p - lo) / cell;
            let c = [q.x, q.y, q.z];
            let mut out = [0; 3];
            for k in 0..3 {
                if c[k] < 0.0 || c[k] >= dims[k] as Real {
                    return None;
                }
                out[k] = c[k] as usize;
            }
            Some(out)
        };
        let flat = |c: [usize; 3]| c[0] + dims[0] * (c[1] + dims[1] * c[2]);
        // 0 unknown, 1 free, 2 blocked.
        let mut state = vec![0u8; count];
        let is_free = |i: usize, state: &mut Vec<u8>| {
            if state[i] == 0 {
                state[i] = if self.pieces.clearance(center(i)) >= free_clearance { 1 } else { 2 };
            }
            state[i] == 1
        };
        let mut g = vec![Real::INFINITY; count];
        let mut parent = vec![usize::MAX; count];
        let mut heap: BinaryHeap<Reverse<(u64, usize)>> = BinaryHeap::new();
        const GOAL: usize = usize::MAX;
        // Cells within reach of an end: its own and the two rings around it.
        let near = |p: Vec3| -> Vec<usize> {
            let Some(c) = index_of(p) else { return Vec::new() };
            let mut out = Vec::new();
            for dz in -2i64..=2 {
                for dy in -2i64..=2 {
                    for dx in -2i64..=2 {
                        let q = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                        if (0..3).all(|k| q[k] >= 0 && (q[k] as usize) < dims[k]) {
                            out.push(flat([q[0] as usize, q[1] as usize, q[2] as usize]));
                        }
                    }
                }
            }
            out
        };
        // Cells within two of the goal's on every axis (the goal may lie outside the grid).
        let goal_cell = index_of(b);
        let near_goal = |i: usize| {
            let c = [i % dims[0], (i / dims[0]) % dims[1], i / (dims[0] * dims[1])];
            goal_cell.is_some_and(|g| (0..3).all(|k| c[k].abs_diff(g[k]) <= 2))
        };
        for i in near(a) {
            let p = center(i);
            if is_free(i, &mut state) && self.pieces.segment_clear(a, p, req_a.min(req)) {
                let d = (p - a).norm();
                if d < g[i] {
                    g[i] = d;
                    heap.push(Reverse(((d + WEIGHT * (b - p).norm()).to_bits(), i)));
                }
            }
        }
        let mut goal_g = Real::INFINITY;
        let mut goal_parent = usize::MAX;
        while let Some(Reverse((f, i))) = heap.pop() {
            if i == GOAL {
                break;
            }
            let p = center(i);
            if f != (g[i] + WEIGHT * (b - p).norm()).to_bits() {
                continue; // a stale entry: the cell was reached more cheaply since
            }
            if near_goal(i) && g[i] + (b - p).norm() < goal_g && self.pieces.segment_clear(p, b, req_b.min(req)) {
                goal_g = g[i] + (b - p).norm();
                goal_parent = i;
                heap.push(Reverse((goal_g.to_bits(), GOAL)));
            }
            let c = [i % dims[0], (i / dims[0]) % dims[1], i / (dims[0] * dims[1])];
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        if dx == 0 && dy == 0 && dz == 0 {
                            continue;
                        }
                        let q = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                        if !(0..3).all(|k| q[k] >= 0 && (q[k] as usize) < dims[k]) {
                            continue;
                        }
                        let j = flat([q[0] as usize, q[1] as usize, q[2] as usize]);
                        let step = cell * Real::sqrt((dx * dx + dy * dy + dz * dz) as Real);
                        if g[i] + step < g[j] && is_free(j, &mut state) {
                            g[j] = g[i] + step;
                            parent[j] = i;
                            heap.push(Reverse(((g[j] + WEIGHT * (b - center(j)).norm()).to_bits(), j)));
                        }
                    }
                }
            }
        }
        if goal_parent == usize::MAX {
            return None;
        }
        let mut cells = vec![goal_parent];
        while parent[cells[cells.len() - 1]] != usize::MAX {
            cells.push(parent[cells[cells.len() - 1]]);
        }
        let mut raw = vec![a];
        raw.extend(cells.iter().rev().map(|&i| center(i)));
        raw.push(b);
        Some(self.shortened(&raw, req, req_a, req_b))
    }

    /// The polyline's vertices that a clear segment cannot skip, from the start: from each
    /// vertex kept, forward as far as the straight segment stays clear.
    fn shortened(&self, raw: &[Vec3], req: Real, req_a: Real, req_b: Real) -> Vec<Vec3> {
        let last = raw.len() - 1;
        let need = |i: usize, j: usize| {
            let mut r = req;
            if i == 0 {
                r = r.min(req_a);
            }
            if j == last {
                r = r.min(req_b);
            }
            r
        };
        let mut out = vec![raw[0]];
        let mut i = 0;
        while i < last {
            // Forward while the straight segment stays clear.
            let mut next = i + 1;
            while next < last && self.pieces.segment_clear(raw[i], raw[next + 1], need(i, next + 1)) {
                next += 1;
            }
            out.push(raw[next]);
            i = next;
        }
        out
    }
}
