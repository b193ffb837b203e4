//! Free waypoint times: the fastest plan through the waypoints whose reference the vehicle
//! can fly, judged through the model's full flatness map (rotor speeds, and for the Euler
//! model the rotors' acceleration bound) and the plan's own velocity and acceleration bounds.
//!
//! The planner's costs are invariant under a uniform time scaling: with every time
//! t ↦ t₀ + α (t − t₀), the optimal curve is the old one re-timed, its k-th derivative
//! scaled by α⁻ᵏ. So for a given split of the total time between the segments, one plan
//! gives the whole family, and the smallest feasible α is found by bisection on samples of
//! that one plan, mapped at their scaled derivatives. The split is then improved: segments
//! whose constraints stay slack at that α are shortened (by the square root of their
//! headroom), and the plan is made again, keeping the fastest feasible one. Pinned
//! waypoints keep their times; a section between pins keeps its length, and only the part
//! after the last pin is scaled (by bisection with a plan per step, as scaling no longer
//! leaves the curve's shape alone).
//!
//! The result is checked a last time on the reference grid of the plan itself, at its own
//! times, and lengthened by 0.1 % steps until it passes: the plan returned is the plan that
//! [`super::plan`] makes with the times found (so fixing them reproduces it bit for bit).

use super::{Plan, PlanError, PlanRequest, Waypoint, plan};
use crate::flat::FlatOutput;
use crate::math::Real;

/// A quantity the flatness map yields from the flat outputs, with its band.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// What it is, e.g. "rotor 2 speed".
    pub name: String,
    /// Unit, e.g. "rad/s".
    pub unit: &'static str,
    /// Lowest value the vehicle gives.
    pub lo: Real,
    /// Highest value.
    pub hi: Real,
    /// Bound on |d/dt| of the quantity (a rotor's angular acceleration).
    pub rate_max: Option<Real>,
    /// Unit of the rate, e.g. "rad/s²".
    pub rate_unit: &'static str,
}

/// The model's flatness map as the fit sees it: constrained quantities of a flat output.
pub trait FlatLimits {
    /// The quantities, in the order [`FlatLimits::values`] writes them.
    fn quantities(&self) -> &[Quantity];
    /// Their values at `f`; false where the map is undefined (zero thrust).
    fn values(&self, f: &FlatOutput, out: &mut [Real]) -> bool;
}

/// How the times are fitted.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSpec {
    /// Fraction of the way from hover to each limit that the plan may use: a rotor speed
    /// within [h − m (h − lo), h + m (hi − h)] about its hover value h, and |rate| within m
    /// times its bound, the plan's velocity and acceleration bounds likewise (1: the whole
    /// range).
    pub margin: Real,
    /// Waypoints whose times are kept (the first one always is).
    pub pinned: Vec<usize>,
    /// Spacing of the final check on the plan's own reference grid, s.
    pub check_dt: Real,
}

/// The constraint that binds in a fitted plan.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Binding {
    /// The quantity, e.g. "rotor 2 speed" or "velocity bound, axis 1 (control polygon)".
    pub quantity: String,
    /// Unit of `value` and `limit`.
    pub unit: &'static str,
    /// Where it binds, s.
    pub t: Real,
    /// The reference's position there, m.
    pub position: [Real; 3],
    /// The value there.
    pub value: Real,
    /// The limit it approaches (after the margin).
    pub limit: Real,
    /// Share of the allowed band in use, 1 at the limit.
    pub usage: Real,
}

/// What the fit found.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TimeFit {
    /// The waypoints' times, s.
    pub times: Vec<Real>,
    /// The yaw waypoints' times, moved with the waypoints (piecewise linearly), s.
    pub yaw_times: Vec<Real>,
    /// The plan's length, s.
    pub duration: Real,
    /// The length with the times as given, s.
    pub given_duration: Real,
    /// The margin used.
    pub margin: Real,
    /// The tightest constraint of the plan, on its reference grid.
    pub binding: Binding,
    /// Plans made.
    pub plans: usize,
    /// The closed-loop check of the fitted plan, when the scenario flew it (see
    /// [`FlownCheck`]); `None` from [`fit_times`] alone.
    pub flown: Option<FlownCheck>,
}

/// The fit's last check: the scenario's closed loop (its controller, rotors, delay and
/// noise) flown on the fitted plan, which is lengthened until the run completes with a
/// maximum position error within [`FlownCheck::tolerance_m`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FlownCheck {
    /// The flown run's largest position error, m (of the plan returned).
    pub max_error_m: Real,
    /// The same with the times as given, m; `None` when that run did not complete.
    pub given_max_error_m: Option<Real>,
    /// The error allowed: 5 cm or twice the given times' error, whichever is larger, m.
    pub tolerance_m: Real,
    /// The plan's length as the reference check alone fitted it, s.
    pub fitted_duration: Real,
    /// The factor the segments after the last pin were lengthened by (1: not at all).
    pub lengthened_by: Real,
    /// Closed-loop runs flown (the given times' one included).
    pub runs: usize,
}

/// The largest position error the closed-loop check of the fit allows at least, m.
pub const FLOWN_TOLERANCE_M: Real = 0.05;

mod check;

use check::{Checker, Hull, hover_values, samples_of, smallest_scale};

/// The length cost's reweighting tolerance in the search's plans.
const SEARCH_LENGTH_RTOL: Real = 1e-3;
/// Split improvements tried.
const MAX_SPLITS: usize = 6;
/// The split improvements stop when one shortens the plan by less than this fraction.
const MIN_GAIN: Real = 0.01;
/// A final plan using at least this share of its tightest band is taken as it is.
const TIGHT: Real = 0.995;

/// `r` with its waypoint times replaced by `times`, the yaw waypoints moved with them
/// (piecewise linearly between the waypoints).
fn retimed(r: &PlanRequest, times: &[Real]) -> PlanRequest {
    let old: Vec<Real> = r.waypoints.iter().map(|w| w.t).collect();
    let warp = |t: Real| -> Real {
        let n = old.len();
        if t <= old[0] {
            return times[0] + (t - old[0]);
        }
        if t >= old[n - 1] {
            return times[n - 1] + (t - old[n - 1]);
        }
        let i = old.partition_point(|&x| x <= t).clamp(1, n - 1);
        let f = (t - old[i - 1]) / (old[i] - old[i - 1]);
        times[i - 1] + f * (times[i] - times[i - 1])
    };
    let mut out = r.clone();
    out.waypoints = r.waypoints.iter().zip(times).map(|(w, &t)| Waypoint { t, p: w.p }).collect();
    out.yaw = r.yaw.iter().map(|&(t, y)| (warp(t), y)).collect();
    // Velocity and acceleration bounds are checked on the control polygon by the fit (they
    // depend on the scale); the box does not, and stays with the planner.
    out.bounds.velocity = None;
    out.bounds.acceleration = None;
    out
}

/// Times from a start and segment lengths.
fn times_of(t0: Real, d: &[Real]) -> Vec<Real> {
    let mut t = vec![t0];
    for x in d {
        t.push(t[t.len() - 1] + x);
    }
    t
}

fn check_fit(r: &PlanRequest, spec: &FitSpec, limits: &dyn FlatLimits) -> Result<Vec<bool>, PlanError> {
    let n = r.waypoints.len();
    if !(spec.margin > 0.0 && spec.margin <= 1.0) {
        return Err(PlanError::BadBound { bound: "times.margin (0 < margin ≤ 1)".into(), value: spec.margin });
    }
    if !(spec.check_dt > 0.0 && spec.check_dt.is_finite()) {
        return Err(PlanError::BadBound { bound: "check period".into(), value: spec.check_dt });
    }
    let mut pinned = vec![false; n];
    pinned[0] = true;
    for &i in &spec.pinned {
        if i >= n {
            return Err(PlanError::TimesInfeasible {
                detail: format!("pinned waypoint {i} does not exist: the path has {n} waypoints (0 to {})", n - 1),
            });
        }
        pinned[i] = true;
    }
    if limits.quantities().iter().any(|q| q.hi.is_nan() || q.lo.is_nan() || q.hi <= q.lo) {
        return Err(PlanError::TimesInfeasible { detail: "a quantity's band is empty".into() });
    }
    Ok(pinned)
}

/// The fastest feasible plan of `r` with its times free (see the module's text). Its
/// `timing` holds the times found and the binding constraint.
pub fn fit_times(r: &PlanRequest, spec: &FitSpec, limits: &dyn FlatLimits) -> Result<Plan, PlanError> {
    super::check_request(r)?;
    let pinned = check_fit(r, spec, limits)?;
    let n = r.waypoints.len();
    let t0 = r.waypoints[0].t;
    let given: Vec<Real> = r.waypoints.iter().map(|w| w.t).collect();
    let mut chk = checker(limits, spec, r)?;
    let mut plans = 0;
    let mut d: Vec<Real> = given.windows(2).map(|w| w[1] - w[0]).collect();
    let last_pin = (0..n).rev().find(|&i| pinned[i]).unwrap_or(0);
    // Section of each segment: the index of the pin it starts from.
    let section: Vec<usize> = (0..n - 1).map(|i| (0..=i).rev().find(|&j| pinned[j]).unwrap_or(0)).collect();

    let mut best: Option<(Real, Vec<Real>)> = None;
    for _ in 0..MAX_SPLITS {
        // The scale of the free tail (segments from the last pin on) for this split.
        let scaled = if last_pin == 0 {
            let req = retimed(r, &times_of(t0, &d));
            super::plan_with_rtol(&req, true, SEARCH_LENGTH_RTOL).and_then(|p| {
                plans += 1;
                let mut samples =
                    samples_of(&p, &req.waypoints.iter().map(|w| w.t).collect::<Vec<_>>(), &[], chk.has_rates);
                let hull = Hull::new(&p, r, spec.margin);
                let (alpha, seg) = smallest_scale(&mut chk, &hull, &p, &mut samples, n - 1)?;
                Ok((d.iter().map(|x| x * alpha).collect::<Vec<Real>>(), seg))
            })
        } else {
            tail_scale(&mut chk, r, spec.margin, &d, &section, last_pin, t0).map(|(ds, seg, made)| {
                plans += made;
                (ds, seg)
            })
        };
        // A split that squeezes segments until the plan is ill-posed (several waypoints in
        // one knot span) ends the improvements: the best split so far stands.
        let (d_scaled, usage) = match scaled {
            Ok(x) => x,
            Err(_) if best.is_some() => break,
            Err(e) => return Err(e),
        };
        let total: Real = d_scaled.iter().sum();
        let gain = best.as_ref().map_or(1.0, |(t, _)| 1.0 - total / t);
        if gain > 0.0 {
            best = Some((total, d_scaled.clone()));
        }
        if gain < MIN_GAIN {
            break;
        }
        // Shorten the slack segments by the square root of their usage.
        let mut moved = false;
        let mut next = d_scaled.clone();
        for i in 0..n - 1 {
            let f = libm::sqrt(usage[i].max(0.25)).min(1.0);
            if f < 0.98 {
                moved = true;
            }
            next[i] *= f;
        }
        if !moved {
            break;
        }
        // A pinned section keeps its length: spread what it lost over its segments.
        for s in (0..n).filter(|&j| pinned[j] && j < last_pin) {
            let segs: Vec<usize> = (0..n - 1).filter(|&i| section[i] == s).collect();
            let want: Real = segs.iter().map(|&i| d_scaled[i]).sum();
            let got: Real = segs.iter().map(|&i| next[i]).sum();
            for &i in &segs {
                next[i] *= want / got;
            }
        }
        d = next;
    }
    let (_, mut d) = best.ok_or_else(|| PlanError::TimesInfeasible { detail: "no split was tried".into() })?;

    // The final plan, made as `plan` makes it, at its own times, checked on the reference
    // grid. Without pins, a plan that is not tight (or fails) there is scaled once to its own
    // smallest feasible scale (the search planned coarsely); then it is lengthened by
    // 0.1 % steps until it passes.
    let mut rescaled = last_pin != 0;
    for _ in 0..50 {
        let times = times_of(t0, &d);
        let (mut p, yaw_times) = plan_at(r, &times)?;
        plans += 1;
        let binding = grid_binding(&mut chk, &p, r, spec, &times);
        if !rescaled && binding.as_ref().is_none_or(|b| b.usage < TIGHT) {
            rescaled = true;
            let mut samples = samples_of(&p, &times, &[], chk.has_rates);
            let (alpha, _) = smallest_scale(&mut chk, &Hull::new(&p, r, spec.margin), &p, &mut samples, n - 1)?;
            d.iter_mut().for_each(|x| *x *= alpha);
            continue;
        }
        if let Some(binding) = binding {
            let duration = times[n - 1] - t0;
            p.timing = Some(TimeFit {
                yaw_times,
                times,
                duration,
                given_duration: given[n - 1] - t0,
                margin: spec.margin,
                binding,
                plans,
                flown: None,
            });
            return Ok(p);
        }
        for (i, x) in d.iter_mut().enumerate() {
            if section[i] == last_pin {
                *x *= 1.001;
            }
        }
    }
    Err(PlanError::TimesInfeasible { detail: "the fitted plan does not pass its check on the reference grid".into() })
}

/// The plan of `r` with its waypoints at `times` (the yaw waypoints moved with them), made
/// exactly as [`plan`] makes it, so that fixing those times reproduces it; and the yaw
/// waypoints' times.
fn plan_at(r: &PlanRequest, times: &[Real]) -> Result<(Plan, Vec<Real>), PlanError> {
    let mut full = r.clone();
    let moved = retimed(r, times);
    full.waypoints = moved.waypoints;
    full.yaw = moved.yaw;
    Ok((plan(&full)?, full.yaw.iter().map(|y| y.0).collect()))
}

/// The fit's checker of `limits` for `r`, its bands measured from a hover at the first
/// waypoint.
fn checker<'a>(limits: &'a dyn FlatLimits, spec: &FitSpec, r: &PlanRequest) -> Result<Checker<'a>, PlanError> {
    let hover = hover_values(limits, r.waypoints[0].p.into(), r.yaw.first().map_or(0.0, |y| y.1))?;
    Ok(Checker::new(limits, spec.margin, hover))
}

/// `fitted` (a plan of [`fit_times`] for `r` and `spec`) with the segments after its last
/// pinned waypoint lengthened by `factor`, planned as [`fit_times`] plans its result (so
/// fixing its times reproduces it); its timing reports the new times and binding.
pub fn lengthened(
    r: &PlanRequest,
    spec: &FitSpec,
    limits: &dyn FlatLimits,
    fitted: &Plan,
    factor: Real,
) -> Result<Plan, PlanError> {
    let fit = fitted
        .timing
        .as_ref()
        .ok_or_else(|| PlanError::TimesInfeasible { detail: "the plan has no fitted times".into() })?;
    let pinned = check_fit(r, spec, limits)?;
    let n = r.waypoints.len();
    let last_pin = (0..n).rev().find(|&i| pinned[i]).unwrap_or(0);
    if last_pin == n - 1 {
        return Err(PlanError::TimesInfeasible {
            detail: "every waypoint's time is pinned: there is nothing to lengthen".into(),
        });
    }
    let t0 = fit.times[0];
    let d: Vec<Real> = fit
        .times
        .windows(2)
        .enumerate()
        .map(|(i, w)| (w[1] - w[0]) * if i >= last_pin { factor } else { 1.0 })
        .collect();
    let times = times_of(t0, &d);
    let (mut p, yaw_times) = plan_at(r, &times)?;
    let mut chk = checker(limits, spec, r)?;
    let binding = grid_binding(&mut chk, &p, r, spec, &times).ok_or_else(|| PlanError::TimesInfeasible {
        detail: format!("the fitted plan lengthened by {factor:.3} leaves its bands on the reference grid"),
    })?;
    p.timing = Some(TimeFit {
        yaw_times,
        duration: times[n - 1] - t0,
        times,
        given_duration: fit.given_duration,
        margin: spec.margin,
        binding,
        plans: fit.plans + 1,
        flown: fit.flown.clone(),
    });
    Ok(p)
}

/// The tail scale with pins: bisection on the factor of the segments after the last pin,
/// a plan per step. Returns the scaled lengths, the usage per segment and the plans made.
fn tail_scale(
    chk: &mut Checker<'_>,
    r: &PlanRequest,
    margin: Real,
    d: &[Real],
    section: &[usize],
    last_pin: usize,
    t0: Real,
) -> Result<(Vec<Real>, Vec<Real>, usize), PlanError> {
    let n = d.len() + 1;
    let mut made = 0;
    let mut eval = |beta: Real| -> Result<(Real, Vec<Real>, Vec<Real>), PlanError> {
        let ds: Vec<Real> =
            d.iter().enumerate().map(|(i, x)| if section[i] == last_pin { x * beta } else { *x }).collect();
        let req = retimed(r, &times_of(t0, &ds));
        let p = plan(&req)?;
        made += 1;
        let samples = samples_of(&p, &req.waypoints.iter().map(|w| w.t).collect::<Vec<_>>(), &[], chk.has_rates);
        let mut seg = vec![0.0; n - 1];
        let u = chk.worst(&samples, None, 1.0, Some(&mut seg)).usage.max(Hull::new(&p, r, margin).usage(1.0).0);
        Ok((u, ds, seg))
    };
    let tail = last_pin < n - 1;
    let (u1, ds1, seg1) = eval(1.0)?;
    if !tail {
        if u1 > 1.0 {
            return Err(PlanError::TimesInfeasible {
                detail: format!(
                    "the pinned times leave the path too fast: the map's tightest quantity uses {:.0} % of its band",
                    100.0 * u1
                ),
            });
        }
        return Ok((ds1, seg1, made));
    }
    let (mut lo, mut hi) = (1.0, 1.0);
    let mut at_hi = (ds1, seg1);
    if u1 <= 1.0 {
        loop {
            lo *= 0.5;
            let (u, ds, seg) = eval(lo)?;
            if u > 1.0 || lo < 1e-6 {
                break;
            }
            hi = lo;
            at_hi = (ds, seg);
        }
    } else {
        loop {
            lo = hi;
            hi *= 2.0;
            if hi > 1e6 {
                return Err(PlanError::TimesInfeasible {
                    detail: format!(
                        "no length of the segments after pinned waypoint {last_pin} makes the path feasible"
                    ),
                });
            }
            let (u, ds, seg) = eval(hi)?;
            if u <= 1.0 {
                at_hi = (ds, seg);
                break;
            }
        }
    }
    while hi - lo > 1e-3 * hi {
        let mid = libm::sqrt(lo * hi);
        let (u, ds, seg) = eval(mid)?;
        if u <= 1.0 {
            hi = mid;
            at_hi = (ds, seg);
        } else {
            lo = mid;
        }
    }
    Ok((at_hi.0, at_hi.1, made))
}

/// The binding constraint of `p` on the grid t₀ + k·dt (and the knot-span samples), or
/// `None` when a constraint is exceeded there.
fn grid_binding(chk: &mut Checker<'_>, p: &Plan, r: &PlanRequest, spec: &FitSpec, times: &[Real]) -> Option<Binding> {
    let dt = spec.check_dt;
    let traj = &p.trajectory;
    let t0 = traj.position.t_start();
    let t1 = traj.position.t_end();
    let steps = libm::floor((t1 - t0) / dt) as usize;
    let grid: Vec<Real> = (0..=steps).map(|k| t0 + k as Real * dt).collect();
    let samples = samples_of(p, times, &grid, chk.has_rates);
    let w = chk.worst(&samples, None, 1.0, None);
    let (hull, hull_name) = Hull::new(p, r, spec.margin).usage(1.0);
    if w.usage > 1.0 || hull > 1.0 {
        return None;
    }
    let smp = &samples[w.sample];
    let pos = [smp.flat.pos.x, smp.flat.pos.y, smp.flat.pos.z];
    if hull > w.usage {
        return Some(Binding {
            quantity: hull_name,
            unit: "",
            t: t0,
            position: pos,
            value: hull,
            limit: 1.0,
            usage: hull,
        });
    }
    let q = &chk.limits.quantities()[w.quantity];
    // The values at the binding sample.
    chk.usage_at(&smp.flat);
    let v = chk.values[w.quantity];
    let (name, unit, value, limit) = if w.rate {
        let r = chk.rate[w.quantity].unwrap_or(Real::INFINITY);
        (format!("{} rate (magnitude)", q.name), q.rate_unit, w.usage * r, r)
    } else {
        (q.name.clone(), q.unit, v, chk.limit_towards(w.quantity, v))
    };
    Some(Binding { quantity: name, unit, t: smp.s, position: pos, value, limit, usage: w.usage })
}
