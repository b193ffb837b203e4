//! The front end: a collision-free polyline between two waypoints. The straight segment
//! when it is clear; otherwise A* on a grid of cells over the pair's neighbourhood (as
//! Liu et al. search before building their corridors), coarse first and refined, a cell
//! free when its centre clears the inflated obstacles and an edge clear when its ends'
//! clearances prove it (distance is 1-Lipschitz), then shortened by keeping only the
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

/// A level's path is good enough when at most this many times the straight segment.
const DETOUR_RATIO: Real = 1.5;
/// The next level's bound: this many times the shortened length found (a grid path is
/// longer than its shortening by at most the 26-connected metric's excess over the
/// Euclidean, about 8 %).
const GRID_SLACK: Real = 1.1;
/// A finer level's path replaces a coarser one's only when at most this fraction of its
/// length: a route through a gap the coarser grid closed. The same route traced on a finer
/// grid hugs the obstacles a little closer for a few per cent, at the price of more and
/// sharper corners for the plan to follow.
const REFINE_GAIN: Real = 0.9;
/// The next level's budget of expansions when it looks for a shorter path: a path through
/// a gap the coarser grid closed is found in a few hundred; a search that would have to
/// flood the domain for one is abandoned.
const REFINE_BUDGET: usize = 8000;

/// What bounds a level's search: the grid length a path must beat, and the expansions.
#[derive(Clone, Copy)]
struct Limit {
    bound: Real,
    budget: usize,
}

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

/// The box the search between `a` and `b` runs in (within the position bounds
/// [`bounds_lo`, `bounds_hi`]), and how far from it a piece can matter to it: a cell's
/// clearance is capped at the required clearance plus a cell diagonal (at most
/// radius + margin + 2 coarsest cells), and an end's own clearance matters up to
/// radius + 2 (margin + a quarter cell).
pub(super) fn domain(
    a: Vec3,
    b: Vec3,
    radius: Real,
    margin: Real,
    bounds_lo: Vec3,
    bounds_hi: Vec3,
) -> (Vec3, Vec3, Real) {
    let span = (b - a).norm();
    let pad = (0.5 * span).max(1.0).max(4.0 * radius);
    let lo = Vec3::new(a.x.min(b.x) - pad, a.y.min(b.y) - pad, a.z.min(b.z) - pad).sup(&bounds_lo);
    let hi = Vec3::new(a.x.max(b.x) + pad, a.y.max(b.y) + pad, a.z.max(b.z) + pad).inf(&bounds_hi);
    let coarsest = (hi - lo).max() * COARSE_FRACTION;
    (lo, hi, radius + 2.0 * margin + 2.1 * coarsest + 0.05)
}

/// A planar search's polyline (at one height) given the height that rises evenly along it,
/// by horizontal length, from `a`'s to `b`'s, its ends `a` and `b` themselves.
fn rising(v: &[Vec3], a: Vec3, b: Vec3) -> Vec<Vec3> {
    let run: Vec<Real> = std::iter::once(0.0)
        .chain(v.windows(2).scan(0.0, |s, w| {
            *s += (w[1].xy() - w[0].xy()).norm();
            Some(*s)
        }))
        .collect();
    let total = run[run.len() - 1].max(Real::MIN_POSITIVE);
    let last = v.len() - 1;
    v.iter()
        .zip(&run)
        .enumerate()
        .map(|(i, (p, s))| match i {
            0 => a,
            i if i == last => b,
            _ => Vec3::new(p.x, p.y, a.z + (b.z - a.z) * (s / total)),
        })
        .collect()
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
        let (mut lo, mut hi, _) = domain(a, b, self.radius, self.margin, self.lo, self.hi);
        let extent = (hi - lo).max();
        let mut cell = extent * COARSE_FRACTION;
        // Where every piece near the box stands through its whole height (trunks, poles, the
        // ground), a path can be moved to the heights between the two ends, give or take
        // the radius, without coming closer to any: search that slab only.
        // (Below the highest ground everything is solid: the heights that matter start there.)
        let upright = self.pieces.upright_through(lo.z.max(self.pieces.floor()), hi.z);
        if upright {
            lo.z = lo.z.max(a.z.min(b.z) - self.radius.max(cell));
            hi.z = hi.z.min(a.z.max(b.z) + self.radius.max(cell));
        }
        let margin0 = 0.25 * cell;
        let end_req = self.required(margin0, ca.min(cb));
        if self.pieces.segment_clear(a, b, end_req) {
            return Some(Found { vertices: vec![a, b], cell: 0.0 });
        }
        // Where, besides, the ground lies below both ends by more than any level asks, the
        // search is planar: on the upright pieces alone, at a height inside all of them (a
        // point's distance there is its horizontal clearance), with the height of the path
        // then rising evenly along it from one end's to the other's. A path's horizontal
        // clearance does not depend on its height, its height over the ground is at least
        // the lower end's, and of the paths over one ground track the even rise is the
        // shortest: nothing is lost, and a plane has far fewer cells than a slab.
        let planar = upright
            .then(|| self.pieces.upright())
            .filter(|_| a.z.min(b.z) - self.pieces.floor() >= self.radius + self.margin + margin0);
        let z_mid = 0.5 * (lo.z + hi.z);
        let flat = planar.as_ref().map(|pieces| Search { pieces, ..*self });
        let (area, depth) = ((hi.x - lo.x) * (hi.y - lo.y), hi.z - lo.z);
        let finest = if flat.is_some() {
            Real::sqrt(area / MAX_CELLS as Real)
        } else {
            libm::cbrt(area * depth / MAX_CELLS as Real)
        };
        // Coarse first. A level that finds a path much longer than the straight segment (a
        // coarse grid closes the gaps a finer one passes) hands its length on as a bound: the
        // next level looks only for a path shorter by `REFINE_GAIN`, within a budget of
        // expansions.
        let mut best: Option<(Found, Real)> = None;
        let mut limit = Limit { bound: Real::INFINITY, budget: usize::MAX };
        for _ in 0..LEVELS {
            if cell < finest {
                break;
            }
            let found = match &flat {
                Some(flat) => {
                    let at = |p: Vec3| Vec3::new(p.x, p.y, z_mid);
                    let (lo, hi) = (at(lo) - Vec3::z() * (0.5 * cell), at(hi) + Vec3::z() * (0.5 * cell));
                    flat.grid(at(a), at(b), ca, cb, lo, hi, cell, limit).map(|v| rising(&v, a, b))
                }
                None => self.grid(a, b, ca, cb, lo, hi, cell, limit),
            };
            if let Some(v) = found {
                let length: Real = v.windows(2).map(|s| (s[1] - s[0]).norm()).sum();
                if best.as_ref().is_some_and(|(_, l)| length > REFINE_GAIN * *l) {
                    break; // the same route, traced finer: the coarser one stands
                }
                best = Some((Found { vertices: v, cell }, length));
                if length <= DETOUR_RATIO * span {
                    break;
                }
                limit = Limit { bound: GRID_SLACK * REFINE_GAIN * length, budget: REFINE_BUDGET };
            } else if best.is_some() {
                break;
            }
            cell *= 0.5;
        }
        best.map(|(f, _)| f)
    }

    /// A* on cells of size `cell` over [lo, hi], then shortened, within `limit`.
    #[allow(clippy::too_many_arguments, reason = "the search's inputs, each used once")]
    fn grid(
        &self,
        a: Vec3,
        b: Vec3,
        ca: Real,
        cb: Real,
        lo: Vec3,
        hi: Vec3,
        cell: Real,
        limit: Limit,
    ) -> Option<Vec<Vec3>> {
        let dims = [0, 1, 2].map(|i| (((hi[i] - lo[i]) / cell).floor() as usize).max(1));
        let count = dims[0] * dims[1] * dims[2];
        if count > MAX_CELLS {
            return None;
        }
        let margin = 0.25 * cell;
        let (req, req_a, req_b) =
            (self.radius + self.margin + margin, self.required(margin, ca), self.required(margin, cb));
        // A cell's coordinates from its index (two integer divisions: the search carries
        // coordinates where it can), and its centre from them.
        let coords = |i: usize| {
            let (x, rest) = (i % dims[0], i / dims[0]);
            [x, rest % dims[1], rest / dims[1]]
        };
        let center_at =
            |c: [usize; 3]| lo + Vec3::new(c[0] as Real + 0.5, c[1] as Real + 0.5, c[2] as Real + 0.5) * cell;
        let center = |i: usize| center_at(coords(i));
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
        // The clearance of each cell's centre, found when first needed and capped at what
        // any test below asks for. A cell is free when its centre clears by
        // `req`; an edge of length L between centres of clearance cᵢ and cⱼ is clear when
        // (cᵢ + cⱼ − L)/2 ≥ `req`, since the distance to the obstacles is 1-Lipschitz along
        // it. Each tile of TILE³ cells asks only the pieces that can come within the cap of it.
        const TILE: usize = 4;
        let cap = req + Real::sqrt(3.0) * cell;
        let tiles = dims.map(|d| d.div_ceil(TILE));
        let tile_reach = 0.5 * Real::sqrt(3.0) * (TILE as Real) * cell;
        let mut tile_span: Vec<Option<(u32, u32)>> = vec![None; tiles[0] * tiles[1] * tiles[2]];
        let mut tile_pieces: Vec<u32> = Vec::new();
        // Per cell, zero-filled so that the pages of a large grid the search never reaches
        // are never touched: flags (1 clearance known, 2 reached, 4 expanded), then the
        // clearance, the cost g and the parent, each valid under its flag.
        const KNOWN: u8 = 1;
        const REACHED: u8 = 2;
        const CLOSED: u8 = 4;
        let mut flags = vec![0u8; count];
        let mut clearance = vec![0.0; count];
        let mut clearance_at = |i: usize, c: [usize; 3], clearance: &mut Vec<Real>, flags: &mut Vec<u8>| {
            if flags[i] & KNOWN == 0 {
                flags[i] |= KNOWN;
                let t = [c[0] / TILE, c[1] / TILE, c[2] / TILE];
                let ti = t[0] + tiles[0] * (t[1] + tiles[1] * t[2]);
                let (start, end) = *tile_span[ti].get_or_insert_with(|| {
                    let start = tile_pieces.len() as u32;
                    let mid = lo
                        + Vec3::new(t[0] as Real + 0.5, t[1] as Real + 0.5, t[2] as Real + 0.5) * (TILE as Real * cell);
                    self.pieces.near(mid, tile_reach, cap, &mut tile_pieces);
                    (start, tile_pieces.len() as u32)
                });
                clearance[i] =
                    self.pieces.clearance_among(center_at(c), &tile_pieces[start as usize..end as usize], cap);
            }
            clearance[i]
        };
        // The heuristic: the grid's own distance to the goal where nothing is in the way (the
        // 26-connected metric), so that in the open A* expands little more than the path.
        let h = |p: Vec3| {
            let (x, y, z) = ((b.x - p.x).abs(), (b.y - p.y).abs(), (b.z - p.z).abs());
            let (hi, lo) = (x.max(y).max(z), x.min(y).min(z));
            let mid = x + y + z - hi - lo;
            (hi - mid) + Real::sqrt(2.0) * (mid - lo) + Real::sqrt(3.0) * lo
        };
        let mut g = vec![0.0; count];
        let mut parent = vec![0u32; count];
        let g_of = |i: usize, g: &[Real], flags: &[u8]| if flags[i] & REACHED != 0 { g[i] } else { Real::INFINITY };
        const NO_PARENT: u32 = u32::MAX;
        // Ordered by f, then by h (deeper first among equals), then by cell.
        let mut heap: BinaryHeap<Reverse<(u64, u64, usize)>> = BinaryHeap::new();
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
        let near_goal = |c: [usize; 3]| goal_cell.is_some_and(|g| (0..3).all(|k| c[k].abs_diff(g[k]) <= 2));
        for i in near(a) {
            let p = center(i);
            if clearance_at(i, coords(i), &mut clearance, &mut flags) >= req
                && self.pieces.segment_clear(a, p, req_a.min(req))
            {
                let d = (p - a).norm();
                if d < g_of(i, &g, &flags) {
                    g[i] = d;
                    parent[i] = NO_PARENT;
                    flags[i] |= REACHED;
                    let hp = h(p);
                    heap.push(Reverse(((d + hp).to_bits(), hp.to_bits(), i)));
                }
            }
        }
        let mut goal_g = Real::INFINITY;
        let mut goal_parent = usize::MAX;
        // The 26 moves: offsets per axis, the flat offset, the length.
        let steps: Vec<([i64; 3], isize, Real)> = (-1i64..=1)
            .flat_map(|dz| (-1i64..=1).flat_map(move |dy| (-1i64..=1).map(move |dx| [dx, dy, dz])))
            .filter(|d| *d != [0, 0, 0] && (0..3).all(|k| d[k] == 0 || dims[k] > 1))
            .map(|d| {
                let flat = d[0] as isize + dims[0] as isize * (d[1] as isize + dims[1] as isize * d[2] as isize);
                (d, flat, cell * Real::sqrt((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as Real))
            })
            .collect();
        // The heuristic is consistent (a norm, equal to the cost of each move), so a cell
        // once expanded is final. (A weighted heuristic would expand fewer cells, but its
        // paths gave `nguyen-forest` plans its vehicle could not fly.)
        let mut expanded = 0;
        while let Some(Reverse((f, hb, i))) = heap.pop() {
            if i == GOAL {
                break;
            }
            if flags[i] & CLOSED != 0 || f != (g[i] + Real::from_bits(hb)).to_bits() {
                continue; // a stale entry: the cell was reached more cheaply since
            }
            if Real::from_bits(f) >= limit.bound.min(goal_g) || expanded >= limit.budget {
                break; // nothing shorter than the bound (or the goal's path) is left, or no time
            }
            expanded += 1;
            flags[i] |= CLOSED;
            let c = coords(i);
            let p = center_at(c);
            if near_goal(c) && g[i] + (b - p).norm() < goal_g && self.pieces.segment_clear(p, b, req_b.min(req)) {
                goal_g = g[i] + (b - p).norm();
                goal_parent = i;
                heap.push(Reverse((goal_g.to_bits(), 0, GOAL)));
            }
            let (ci, gi) = (clearance[i], g[i]);
            let inside = |k: usize, d: i64| {
                let q = c[k] as i64 + d;
                q >= 0 && q < dims[k] as i64
            };
            for &(d, offset, step) in &steps {
                if !(inside(0, d[0]) && inside(1, d[1]) && inside(2, d[2])) {
                    continue;
                }
                let j = (i as isize + offset) as usize;
                let cj = [0, 1, 2].map(|k| (c[k] as i64 + d[k]) as usize);
                if flags[j] & CLOSED == 0
                    && gi + step < g_of(j, &g, &flags)
                    && ci + clearance_at(j, cj, &mut clearance, &mut flags) - step >= 2.0 * req
                {
                    g[j] = gi + step;
                    parent[j] = i as u32;
                    flags[j] |= REACHED;
                    let hj = h(center_at(cj));
                    heap.push(Reverse(((g[j] + hj).to_bits(), hj.to_bits(), j)));
                }
            }
        }
        if goal_parent == usize::MAX {
            return None;
        }
        let mut cells = vec![goal_parent];
        while parent[cells[cells.len() - 1]] != NO_PARENT {
            cells.push(parent[cells[cells.len() - 1]] as usize);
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
