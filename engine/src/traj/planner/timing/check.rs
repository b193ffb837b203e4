//! The fit's check: samples of a plan mapped at a time scaling, the control polygon
//! against the plan's bounds, and the search for the smallest feasible scale.

use super::super::{Plan, PlanError, PlanRequest};
use super::FlatLimits;
use crate::flat::FlatOutput;
use crate::math::Real;
use crate::traj::Trajectory;

/// Points per knot span at which the search maps the plan.
pub(super) const SAMPLES_PER_SPAN: usize = 8;
/// Relative width at which the bisection on the scale stops.
pub(super) const SCALE_RTOL: Real = 2e-4;
/// One sample of the plan at its own times, with its neighbour +[`RATE_STEP`] for the rates,
/// and −[`RATE_STEP`] at a knot (the rotor acceleration jumps there: the fifth derivative of
/// a degree-5 curve is piecewise constant).
pub(super) struct Sample {
    pub(super) s: Real,
    pub(super) flat: FlatOutput,
    pub(super) around: [Option<FlatOutput>; 2],
    pub(super) segment: usize,
}

/// Step of the one-sided differences for the rates, s (at the plan's own times).
pub(super) const RATE_STEP: Real = 1e-6;
/// Samples the bisection watches (the worst at the last full check), before a full check.
pub(super) const WATCHED: usize = 8;

/// The usage of a sample: the largest share of a band, which quantity, whether a rate.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Worst {
    pub(super) usage: Real,
    pub(super) sample: usize,
    pub(super) quantity: usize,
    pub(super) rate: bool,
}

/// The map's usage of a plan's samples under time scalings. The margin m lets a quantity
/// move the fraction m of the way from its hover value to each of its limits: the band is
/// [h − m (h − lo), h + m (hi − h)], not a band centred in the range (a vehicle that hovers
/// at 10 % of its rotor range keeps its whole way up).
pub(super) struct Checker<'a> {
    pub(super) limits: &'a dyn FlatLimits,
    /// Each quantity's value at hover.
    pub(super) hover: Vec<Real>,
    /// How far above its hover value each quantity may go (after the margin).
    pub(super) up: Vec<Real>,
    /// How far below.
    pub(super) down: Vec<Real>,
    pub(super) rate: Vec<Option<Real>>,
    pub(super) has_rates: bool,
    pub(super) values: Vec<Real>,
    centre: Vec<Real>,
    side: Vec<Real>,
}

impl<'a> Checker<'a> {
    /// The checker of `limits` with `margin`, its bands measured from `hover` (the values at
    /// a hover, each within its range: see [`hover_values`]).
    pub(super) fn new(limits: &'a dyn FlatLimits, margin: Real, hover: Vec<Real>) -> Self {
        let q = limits.quantities();
        let rate: Vec<Option<Real>> = q.iter().map(|q| q.rate_max.map(|r| r * margin)).collect();
        Self {
            limits,
            up: q.iter().zip(&hover).map(|(q, h)| margin * (q.hi - h)).collect(),
            down: q.iter().zip(&hover).map(|(q, h)| margin * (h - q.lo)).collect(),
            hover,
            has_rates: rate.iter().any(Option::is_some),
            rate,
            values: vec![0.0; q.len()],
            centre: vec![0.0; q.len()],
            side: vec![0.0; q.len()],
        }
    }

    /// The band's end on the side of `v` for quantity `i`.
    pub(super) fn limit_towards(&self, i: usize, v: Real) -> Real {
        if v >= self.hover[i] { self.hover[i] + self.up[i] } else { self.hover[i] - self.down[i] }
    }

    /// The usage of every quantity at `f` (values into `values`); infinite where the map is
    /// undefined or not finite.
    pub(super) fn usage_at(&mut self, f: &FlatOutput) -> (Real, usize) {
        if !self.limits.values(f, &mut self.values) {
            return (Real::INFINITY, 0);
        }
        let mut worst = (0.0, 0);
        for (i, v) in self.values.iter().enumerate() {
            let d = v - self.hover[i];
            let room = if d >= 0.0 { self.up[i] } else { self.down[i] };
            let u = if d == 0.0 { 0.0 } else { d.abs() / room };
            if u > worst.0 || u.is_nan() {
                worst = (if u.is_nan() { Real::INFINITY } else { u }, i);
            }
        }
        worst
    }

    /// The usage of sample `k` at scale `alpha` (its values stay in `values`).
    pub(super) fn sample_usage(&mut self, samples: &[Sample], k: usize, alpha: Real) -> Worst {
        let smp = &samples[k];
        let (u, q) = self.usage_at(&scaled(&smp.flat, alpha));
        let mut here = Worst { usage: u, sample: k, quantity: q, rate: false };
        if self.has_rates && u.is_finite() {
            core::mem::swap(&mut self.values, &mut self.centre);
            for f in smp.around.iter().flatten() {
                if !self.limits.values(&scaled(f, alpha), &mut self.side) {
                    return Worst { usage: Real::INFINITY, ..here };
                }
                for i in 0..self.centre.len() {
                    if let Some(r) = self.rate[i] {
                        let ur = (self.side[i] - self.centre[i]).abs() / (alpha * RATE_STEP * r);
                        if ur > here.usage || ur.is_nan() {
                            let usage = if ur.is_nan() { Real::INFINITY } else { ur };
                            here = Worst { usage, sample: k, quantity: i, rate: true };
                        }
                    }
                }
            }
            core::mem::swap(&mut self.values, &mut self.centre);
        }
        here
    }

    /// The largest usage over the samples `which` (all when `None`) at scale `alpha`, and per
    /// segment when `per_segment` is given.
    pub(super) fn worst(
        &mut self,
        samples: &[Sample],
        which: Option<&[usize]>,
        alpha: Real,
        mut per_segment: Option<&mut [Real]>,
    ) -> Worst {
        let mut worst = Worst::default();
        let mut visit = |k: usize| {
            let here = self.sample_usage(samples, k, alpha);
            if let Some(seg) = per_segment.as_deref_mut() {
                let s = samples[k].segment;
                seg[s] = seg[s].max(here.usage);
            }
            if here.usage > worst.usage {
                worst = here;
            }
        };
        match which {
            Some(w) => w.iter().for_each(|&k| visit(k)),
            None => (0..samples.len()).for_each(&mut visit),
        }
        worst
    }

    /// The `n` samples of largest usage at `alpha`.
    pub(super) fn watch(&mut self, samples: &[Sample], alpha: Real, n: usize) -> Vec<usize> {
        let mut u: Vec<(Real, usize)> =
            (0..samples.len()).map(|k| (self.sample_usage(samples, k, alpha).usage, k)).collect();
        u.sort_by(|a, b| b.0.total_cmp(&a.0));
        u.into_iter().take(n).map(|x| x.1).collect()
    }
}

/// `f` re-timed by t ↦ t₀ + α (t − t₀): the k-th derivatives scaled by α⁻ᵏ.
pub(super) fn scaled(f: &FlatOutput, alpha: Real) -> FlatOutput {
    let r = 1.0 / alpha;
    let (r2, r3) = (r * r, r * r * r);
    FlatOutput {
        pos: f.pos,
        vel: f.vel * r,
        acc: f.acc * r2,
        jerk: f.jerk * r3,
        snap: f.snap * (r2 * r2),
        yaw: f.yaw,
        yaw_rate: f.yaw_rate * r,
        yaw_acc: f.yaw_acc * r2,
    }
}

/// Samples of a plan at its own times (every knot span at [`SAMPLES_PER_SPAN`] points, the
/// waypoints, and `extra`), each with its waypoint segment.
pub(super) fn samples_of(plan: &Plan, times: &[Real], extra: &[Real], rates: bool) -> Vec<Sample> {
    let knots = &plan.trajectory.position.knots;
    let p = plan.trajectory.position.degree;
    // (time, at a knot)
    let mut s_all: Vec<(Real, bool)> = Vec::new();
    for w in knots[p..knots.len() - p].windows(2) {
        if w[1] > w[0] {
            for k in 0..SAMPLES_PER_SPAN {
                s_all.push((w[0] + (w[1] - w[0]) * k as Real / SAMPLES_PER_SPAN as Real, k == 0));
            }
        }
    }
    s_all.push((knots[knots.len() - 1], true));
    s_all.extend(times.iter().chain(extra).map(|&t| (t, false)));
    s_all.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
    s_all.dedup_by(|a, b| a.0 == b.0);
    let traj = &plan.trajectory;
    let (start, end) = (traj.position.t_start(), traj.position.t_end());
    s_all
        .into_iter()
        .map(|(s, knot)| Sample {
            s,
            flat: traj.eval(s),
            // At either end only the difference inside: outside the plan holds a hover.
            around: [
                (rates && knot && s - RATE_STEP >= start).then(|| traj.eval(s - RATE_STEP)),
                (rates && s + RATE_STEP <= end).then(|| traj.eval(s + RATE_STEP)),
            ],
            segment: times.partition_point(|&t| t <= s).clamp(1, times.len() - 1) - 1,
        })
        .collect()
}

/// The plan's control polygon against its velocity and acceleration bounds: per bound and
/// axis, the largest |control point| of the derivative curve over the bound.
/// With the margin m the polygon may use the fraction m of each bound (hover is at rest).
pub(super) struct Hull(Vec<(i32, usize, Real)>);

impl Hull {
    pub(super) fn new(plan: &Plan, r: &PlanRequest, margin: Real) -> Self {
        let mut out = Vec::new();
        if r.bounds.velocity.is_none() && r.bounds.acceleration.is_none() {
            return Self(out);
        }
        let d1 = plan.trajectory.position.derivative();
        let d2 = d1.as_ref().and_then(|d| d.derivative());
        for (order, bound, curve) in [(1, r.bounds.velocity, &d1), (2, r.bounds.acceleration, &d2)] {
            let (Some(b), Some(c)) = (bound, curve) else { continue };
            for a in 0..3 {
                let m = c.control_points.iter().map(|q| q[a].abs()).fold(0.0, Real::max);
                out.push((order, a, m / (margin * b[a])));
            }
        }
        Self(out)
    }

    /// The largest usage at scale α, and its name.
    pub(super) fn usage(&self, alpha: Real) -> (Real, String) {
        let mut worst = (0.0, String::new());
        for &(order, a, u1) in &self.0 {
            let u = u1 / libm::pow(alpha, order as Real);
            if u > worst.0 {
                let what = if order == 1 { "velocity" } else { "acceleration" };
                worst = (u, format!("{what}[{a}] bound (control polygon)"));
            }
        }
        worst
    }
}

/// The smallest scale α at which the plan's samples (and control polygon) stay within
/// their bands, and the usage per segment there; an error when no scale makes them. The
/// search watches the samples that used most of their bands (regula falsi on log usage
/// against log α, Illinois variant); a full check confirms each result, and a sample it
/// catches joins the watched ones.
pub(super) fn smallest_scale(
    chk: &mut Checker<'_>,
    hull: &Hull,
    plan: &Plan,
    samples: &mut Vec<Sample>,
    segments: usize,
) -> Result<(Real, Vec<Real>), PlanError> {
    let mut watched = chk.watch(samples, 1.0, WATCHED);
    let grid = samples.len();
    let mut refined = false;
    // ln of the largest usage at α = eˣ (watched samples and the polygon).
    let f = |chk: &mut Checker<'_>, samples: &[Sample], watched: &[usize], x: Real| {
        let a = libm::exp(x);
        libm::log(hull.usage(a).0.max(chk.worst(samples, Some(watched), a, None).usage))
    };
    let (mut lo, mut hi) = (0.0, 0.0);
    let mut f_hi = f(chk, samples, &watched, 0.0);
    let mut f_lo;
    if f_hi <= 0.0 {
        loop {
            lo -= core::f64::consts::LN_2;
            f_lo = f(chk, samples, &watched, lo);
            if f_lo > 0.0 {
                break;
            }
            (hi, f_hi) = (lo, f_lo);
            if lo < -30.0 {
                let mut seg = vec![0.0; segments];
                chk.worst(samples, None, libm::exp(hi), Some(&mut seg));
                return Ok((libm::exp(hi), seg));
            }
        }
    } else {
        f_lo = f_hi;
    }
    loop {
        // Grow hi until the watched samples pass.
        while f_hi > 0.0 {
            (lo, f_lo) = (hi, f_hi);
            hi += core::f64::consts::LN_2;
            if hi > 30.0 * core::f64::consts::LN_2 {
                return Err(never_feasible(chk, samples));
            }
            f_hi = f(chk, samples, &watched, hi);
        }
        // Regula falsi between lo (f > 0) and hi (f ≤ 0), Illinois: halve the weight of an
        // end kept twice.
        let mut side = 0;
        while hi - lo > SCALE_RTOL && f_hi < -SCALE_RTOL {
            let x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
            let x = if x > lo && x < hi { x } else { 0.5 * (lo + hi) };
            let fx = f(chk, samples, &watched, x);
            if fx > 0.0 {
                (lo, f_lo) = (x, fx);
                if side == -1 {
                    f_hi *= 0.5;
                }
                side = -1;
            } else {
                (hi, f_hi) = (x, fx);
                if side == 1 {
                    f_lo *= 0.5;
                }
                side = 1;
            }
        }
        let alpha = libm::exp(hi);
        if !refined {
            // The peaks between samples: a parabola through each watched local maximum and its
            // neighbours gives a new sample at its vertex, watched too.
            refined = true;
            let before = samples.len();
            refine(chk, plan, samples, &watched, grid, alpha);
            watched.extend(before..samples.len());
            f_hi = f(chk, samples, &watched, hi);
            if f_hi > 0.0 {
                continue;
            }
        }
        let mut seg = vec![0.0; segments];
        let full = chk.worst(samples, None, alpha, Some(&mut seg));
        if full.usage <= 1.0 {
            return Ok((alpha, seg));
        }
        watched.push(full.sample);
        (lo, f_lo) = (hi, libm::log(full.usage));
        f_hi = f_lo;
    }
}

/// Adds a sample at the vertex of the parabola through each watched local maximum of usage
/// (among the first `grid` samples, in time order) and its two neighbours, at scale `alpha`.
pub(super) fn refine(
    chk: &mut Checker<'_>,
    plan: &Plan,
    samples: &mut Vec<Sample>,
    watched: &[usize],
    grid: usize,
    alpha: Real,
) {
    let rates = chk.has_rates;
    for &k in watched {
        if k == 0 || k + 1 >= grid {
            continue;
        }
        let u = [k - 1, k, k + 1].map(|i| chk.sample_usage(samples, i, alpha).usage);
        let peak = u[1] >= u[0] && u[1] >= u[2] && u.iter().all(|x| x.is_finite());
        if !peak {
            continue;
        }
        let (s0, s1, s2) = (samples[k - 1].s, samples[k].s, samples[k + 1].s);
        let (d0, d2) = (s0 - s1, s2 - s1);
        // Vertex of the parabola through (d0, u0), (0, u1), (d2, u2).
        let den = d0 * d2 * (d0 - d2);
        let a = (d2 * (u[0] - u[1]) - d0 * (u[2] - u[1])) / den;
        let b = (d0 * d0 * (u[2] - u[1]) - d2 * d2 * (u[0] - u[1])) / den;
        if a.is_nan() || a >= 0.0 {
            continue;
        }
        let x = (-b / (2.0 * a)).clamp(d0, d2);
        let s = s1 + x;
        if s == s1 {
            continue;
        }
        let traj = &plan.trajectory;
        samples.push(Sample {
            s,
            flat: traj.eval(s),
            around: [None, (rates && s + RATE_STEP <= traj.position.t_end()).then(|| traj.eval(s + RATE_STEP))],
            segment: samples[k].segment,
        });
    }
}

/// The values of `limits` at a hover at `pos` (yaw `yaw`), each checked within its range:
/// the fit measures its bands from there.
pub(super) fn hover_values(limits: &dyn FlatLimits, pos: crate::math::Vec3, yaw: Real) -> Result<Vec<Real>, PlanError> {
    let q = limits.quantities();
    let mut h = vec![0.0; q.len()];
    let at = || format!("({:.3}, {:.3}, {:.3}) m", pos.x, pos.y, pos.z);
    if !limits.values(&FlatOutput::hover(pos, yaw), &mut h) {
        return Err(PlanError::TimesInfeasible {
            detail: format!("the flatness map is undefined at a hover at {}", at()),
        });
    }
    for (q, v) in q.iter().zip(&h) {
        if !(q.lo..=q.hi).contains(v) {
            return Err(PlanError::TimesInfeasible {
                detail: format!(
                    "hovering at {} needs {} = {v:.1} {}, outside its range [{:.1}, {:.1}] {}",
                    at(),
                    q.name,
                    q.unit,
                    q.lo,
                    q.hi,
                    q.unit
                ),
            });
        }
    }
    Ok(h)
}

/// The error of a path that no time scaling makes feasible: hovering at some sample is
/// already outside the band.
pub(super) fn never_feasible(chk: &mut Checker<'_>, samples: &[Sample]) -> PlanError {
    let q = chk.limits.quantities().to_vec();
    for smp in samples {
        let hover = FlatOutput::hover(smp.flat.pos, smp.flat.yaw);
        let (u, i) = chk.usage_at(&hover);
        if u > 1.0 {
            let p = smp.flat.pos;
            return PlanError::TimesInfeasible {
                detail: format!(
                    "hovering at ({:.3}, {:.3}, {:.3}) m needs {} = {:.1} {}, outside the [{:.1}, {:.1}] {} that the margin leaves",
                    p.x,
                    p.y,
                    p.z,
                    q[i].name,
                    chk.values[i],
                    q[i].unit,
                    chk.hover[i] - chk.down[i],
                    chk.hover[i] + chk.up[i],
                    q[i].unit
                ),
            };
        }
    }
    PlanError::TimesInfeasible { detail: "no time scaling up to 10⁹ keeps the reference within its bands".into() }
}
