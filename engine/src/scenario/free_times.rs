//! Planning a waypoint path, and with free times the fit: the fastest plan whose reference
//! the vehicle can fly (`traj::planner::fit_times`), then flown in closed loop and
//! lengthened until the scenario's own controller tracks it.

use super::checks::finite;
use super::*;
use crate::math::Real;
use crate::traj::planner::PlanRequest;

impl Scenario {
    /// The planning problem of a waypoint path, or `None` for analytic shapes.
    pub fn plan_request(&self) -> Result<Option<PlanRequest>, ScenarioError> {
        let Some(tr) = &self.trajectory else { return Ok(None) };
        let PathSpec::Waypoints { waypoints, control_points, degree, cost, rest_start, rest_end, bounds, .. } =
            &tr.path
        else {
            return Ok(None);
        };
        let yaw = match &tr.yaw {
            YawSpec::Constant { yaw } => {
                finite("trajectory.yaw.yaw", *yaw)?;
                match (waypoints.first(), waypoints.last()) {
                    (Some(a), Some(b)) if *yaw != 0.0 => vec![(a.t, *yaw), (b.t, *yaw)],
                    _ => Vec::new(),
                }
            }
            YawSpec::Waypoints { waypoints } => waypoints.iter().map(|w| (w.t, w.yaw)).collect(),
            _ => {
                return Err(invalid(
                    "trajectory.yaw",
                    "a waypoint path takes a `constant` or `waypoints` yaw (the z₄ = tan(ψ/2) curve)",
                ));
            }
        };
        Ok(Some(PlanRequest {
            waypoints: waypoints.clone(),
            control_points: *control_points,
            degree: *degree,
            cost: *cost,
            rest_start: *rest_start,
            rest_end: *rest_end,
            bounds: *bounds,
            yaw,
            corridor: (!self.obstacles.is_empty()).then(|| {
                crate::traj::planner::CorridorSpec::new(self.obstacles.clone(), super::obstacles::vehicle_radius(self))
                    .with_margin(super::obstacles::clearance_margin(self))
            }),
        }))
    }

    /// Plans a waypoint path; errors name the waypoint or bound at fault.
    pub fn plan(&self) -> Result<Option<crate::traj::planner::Plan>, ScenarioError> {
        self.validate_and_plan().map(|(_, plan)| plan)
    }

    /// Plans the waypoint path `req` for `vehicle` (this scenario's, built first): at the
    /// given times, or with free times fitted against the vehicle's own limits and then
    /// flown in closed loop.
    pub(super) fn plan_for(
        &self,
        vehicle: &Setup,
        req: &PlanRequest,
    ) -> Result<crate::traj::planner::Plan, ScenarioError> {
        let Some(TrajectorySpec {
            path: PathSpec::Waypoints { times: WaypointTimes::Free { margin, pinned }, .. },
            ..
        }) = &self.trajectory
        else {
            return crate::traj::planner::plan(req).map_err(|e| invalid("trajectory.path", e.to_string()));
        };
        let limits = vehicle.flat_limits().ok_or_else(|| {
            invalid(
                "trajectory.path.times",
                format!("free times need a map with rotor limits; `{}` has none", vehicle.model_name()),
            )
        })?;
        let spec =
            crate::traj::planner::FitSpec { margin: *margin, pinned: pinned.clone(), check_dt: 1.0 / self.sim.log_hz };
        let fit_error = |e: crate::traj::planner::PlanError| match e {
            crate::traj::planner::PlanError::TimesInfeasible { .. } => invalid("trajectory.path.times", e.to_string()),
            other => invalid("trajectory.path", other.to_string()),
        };
        let fitted = crate::traj::planner::fit_times(req, &spec, &*limits).map_err(fit_error)?;
        self.flown_check(vehicle, req, &spec, &*limits, fitted)
    }

    /// The fit's last check: flies the scenario's closed loop on the fitted plan and
    /// lengthens it (the segments after the last pin, by 10 % steps) until the run completes
    /// with a largest position error within 5 cm or twice that of the given times, whichever
    /// is larger. The reference check alone can leave the rotors at their bound with nothing
    /// for feedback; this is what the vehicle flies.
    fn flown_check(
        &self,
        vehicle: &Setup,
        req: &PlanRequest,
        spec: &crate::traj::planner::FitSpec,
        limits: &dyn crate::traj::planner::FlatLimits,
        fitted: crate::traj::planner::Plan,
    ) -> Result<crate::traj::planner::Plan, ScenarioError> {
        use crate::traj::planner::{FLOWN_TOLERANCE_M, FlownCheck, lengthened};
        /// Lengthening steps tried (1.1¹⁵ ≈ 4.2 times the fitted tail).
        const STEPS: usize = 15;
        let fly = |plan: crate::traj::planner::Plan| -> (bool, Real) {
            let mut sim = vehicle.with_trajectory(std::sync::Arc::new(plan.trajectory)).simulate();
            sim.run_rows(&mut |_| {});
            let o = sim.outcome();
            (matches!(o.status(), crate::sim::ExitStatus::Completed), o.metrics.max_error_m)
        };
        let given = crate::traj::planner::plan(req).map_err(|e| invalid("trajectory.path", e.to_string()))?;
        let (given_ok, given_err) = fly(given);
        let given_max_error_m = given_ok.then_some(given_err);
        let tolerance_m = given_max_error_m.map_or(FLOWN_TOLERANCE_M, |e| FLOWN_TOLERANCE_M.max(2.0 * e));
        let fitted_duration = fitted.timing.as_ref().map_or(0.0, |t| t.duration);
        let mut runs = 1;
        let mut try_factor = |factor: Real| -> Result<(crate::traj::planner::Plan, bool, Real), ScenarioError> {
            let candidate = if factor == 1.0 {
                fitted.clone()
            } else {
                lengthened(req, spec, limits, &fitted, factor)
                    .map_err(|e| invalid("trajectory.path.times", e.to_string()))?
            };
            let (ok, err) = fly(candidate.clone());
            runs += 1;
            Ok((candidate, ok && err <= tolerance_m, err))
        };
        // 10 % steps until a run passes, then bisection (in log) between the last that
        // failed and the first that passed, to about 0.6 %.
        let mut factor = 1.0;
        let mut found = None;
        let mut last_err = Real::NAN;
        for step in 0..=STEPS {
            if step > 0 {
                factor *= 1.1;
            }
            let (candidate, pass, err) = try_factor(factor)?;
            if pass {
                found = Some((factor, candidate, err));
                break;
            }
            last_err = err;
        }
        let Some((mut hi, mut best, mut best_err)) = found else {
            return Err(invalid(
                "trajectory.path.times",
                format!(
                    "the closed loop cannot fly the fitted times: lengthened {factor:.2} times, the run still ends \
                     with a largest position error of {:.3} m or does not complete (allowed {tolerance_m:.3} m); fix \
                     the times or lower the margin",
                    last_err
                ),
            ));
        };
        if hi > 1.0 {
            let mut lo = hi / 1.1;
            for _ in 0..4 {
                let mid = libm::sqrt(lo * hi);
                let (candidate, pass, err) = try_factor(mid)?;
                if pass {
                    (hi, best, best_err) = (mid, candidate, err);
                } else {
                    lo = mid;
                }
            }
        }
        if let Some(t) = best.timing.as_mut() {
            t.flown = Some(FlownCheck {
                max_error_m: best_err,
                given_max_error_m,
                tolerance_m,
                fitted_duration,
                lengthened_by: hi,
                runs,
            });
        }
        Ok(best)
    }
}
