//! Guards the playground's model without a window: dragging a waypoint changes the
//! scenario, the plan passes through the new position and the run is redone; a gain change
//! changes the run; a bad value is refused with a message and the last valid state stays.

use quadflat::playground::Playground;
use quadflat_engine::traj::planner::PlanCost;

fn near(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() < 1e-9)
}

#[test]
fn dragging_a_waypoint_replans_and_reruns() {
    let mut pg = Playground::from_preset("nguyen-waypoints").unwrap();
    let before = pg.run().clone();
    let target = [1.0, 1.6, 6.2];
    pg.move_waypoint(2, target).unwrap();
    assert!(pg.message().is_none());
    assert_eq!(pg.waypoints().unwrap()[2].p, target);
    // The new plan passes through the dragged waypoint: the reference sample at t = 5.5 s.
    let tr = &pg.run().trace;
    let k = tr.t().iter().position(|&t| (t - 5.5).abs() < 1e-9).unwrap();
    assert!(near(tr.pos_ref(k), target), "{:?}", tr.pos_ref(k));
    // And the closed loop was flown again: it now follows the new reference closely.
    assert_ne!(before.trace.points(quadflat::trace::POSITION), tr.points(quadflat::trace::POSITION));
    let p = tr.pos(k);
    assert!((0..3).map(|i| (p[i] - target[i]).powi(2)).sum::<f64>().sqrt() < 0.01);
    assert!(pg.plan().unwrap().control_points.len() == 12);
}

#[test]
fn waypoint_edits_keep_the_plan_consistent() {
    let mut pg = Playground::from_preset("faessler-waypoints").unwrap();
    pg.insert_waypoint_after(1).unwrap();
    assert_eq!(pg.waypoints().unwrap().len(), 6);
    assert_eq!(pg.waypoints().unwrap()[2].t, 3.0);
    pg.set_waypoint_time(5, 9.0).unwrap();
    assert_eq!(pg.scenario().sim.duration, 9.0, "the run follows the plan's end");
    assert!((pg.run().trace.t().last().unwrap() - 9.0).abs() < 1e-9);
    pg.delete_waypoint(2).unwrap();
    assert_eq!(pg.waypoints().unwrap().len(), 5);
    // Out-of-order times are refused, naming the waypoint; the last valid plan stays.
    let kept = pg.scenario().clone();
    let e = pg.set_waypoint_time(2, 0.5).unwrap_err();
    assert!(e.contains("waypoint 2") && e.contains("is not after waypoint 1"), "{e}");
    assert_eq!(pg.scenario(), &kept);
    assert_eq!(pg.message(), Some(e.as_str()));
    // A plan too small for its waypoints says so.
    let e = pg.set("trajectory.path.control_points", "7").unwrap_err();
    assert!(e.contains("7 control points cannot meet 9 conditions"), "{e}");
    let e = pg.delete_waypoint(9).unwrap_err();
    assert!(e.contains("no waypoint 9"));
    // Editing waypoints needs a waypoint path.
    let mut circle = Playground::from_preset("faessler-circle").unwrap();
    assert!(circle.move_waypoint(0, [0.0; 3]).unwrap_err().contains("not a waypoint plan"));
}

#[test]
fn a_gain_change_changes_the_run_and_bad_values_are_refused() {
    let mut pg = Playground::from_preset("nguyen-waypoints-wind").unwrap();
    let iae = pg.run().metrics().iae_m_s;
    pg.set("controller.attitude_gains.kp[0]", "5").unwrap();
    assert_ne!(pg.run().metrics().iae_m_s, iae);
    pg.set("controller.strategy", "\"flat_angle\"").unwrap();
    assert!(pg.run().metrics().iae_m_s > 10.0 * iae, "flat angle in wind drifts");
    pg.pin_compare("flat angle");
    pg.set("controller.strategy", "\"combined\"").unwrap();
    let (label, pinned) = pg.compare().unwrap();
    assert_eq!(label, "flat angle");
    assert!(pinned.metrics().iae_m_s > pg.run().metrics().iae_m_s);

    let kept = pg.scenario().clone();
    for (path, value, needle) in [
        ("vehicle.mass", "-1", "vehicle.mass"),
        ("vehicle.mass", "NaN", "not a finite number"),
        ("sim.physics_dt", "0", "sim.physics_dt"),
        ("controller.nope", "1", "no field `nope`"),
        ("trajectory.path.cost", "\"shortest\"", "length"),
    ] {
        let e = pg.set(path, value).unwrap_err();
        assert!(e.contains(needle), "{path}={value}: {e}");
        assert_eq!(pg.scenario(), &kept, "{path}={value} changed the scenario");
        assert_eq!(pg.message(), Some(e.as_str()));
    }
    pg.set("trajectory.path.cost", "\"snap\"").unwrap();
    assert!(pg.message().is_none());
    assert!(matches!(
        pg.scenario().trajectory.as_ref().map(|t| &t.path),
        Some(quadflat_engine::scenario::PathSpec::Waypoints { cost: PlanCost::Snap, .. })
    ));
}

#[test]
fn feasibility_marks_where_the_rotors_would_saturate() {
    let mut pg = Playground::from_preset("faessler-waypoints").unwrap();
    assert!(pg.run().feasibility.iter().all(|&(_, ok)| ok));
    // Squeeze the same path into a fifth of the time: the rotors cannot follow everywhere.
    for i in 1..5 {
        let t = pg.waypoints().unwrap()[i].t;
        pg.set_waypoint_time(i, t / 5.0).unwrap();
    }
    let bad = pg.run().feasibility.iter().filter(|&&(_, ok)| !ok).count();
    assert!(bad > 0, "no infeasible sample on a 1.6 s plan");
    assert!(pg.run().rotor_limits.1 > 0.0);
}

#[test]
fn identification_runs_frame_by_frame_reports_progress_and_applies() {
    use quadflat::playground::Identification;
    use quadflat_engine::ident::DragParam;
    let mut pg = Playground::from_preset("faessler-circle").unwrap();
    // Two loops after the smooth start, drag model wiped: the controller knows nothing.
    pg.set("sim.duration", "7.65").unwrap();
    pg.set("controller.drag", r#"{"dx":0.0,"dy":0.0,"dz":0.0,"k_h":0.009}"#).unwrap();
    let before = pg.run().metrics().rmse_m;
    // As the UI does it: a few runs per "frame" (here a budget of zero: one run per call).
    let mut job = Identification::start(pg.scenario(), vec![DragParam::Dx, DragParam::Dy], 150).unwrap();
    let mut frames = 0;
    while !job.is_finished() {
        assert_eq!(job.advance(0.0, || 1.0), 1);
        frames += 1;
        assert_eq!(job.progress().0, frames);
    }
    let r = job.result();
    // Frame by frame gives exactly what the command line's loop gives.
    let direct = Identification::start(pg.scenario(), vec![DragParam::Dx, DragParam::Dy], 150).unwrap().finish();
    assert_eq!(r, direct);
    assert_eq!(r.runs, frames);
    assert!(!r.cancelled && r.converged && r.runs <= 150);
    assert!((r.values[0].1 - 0.544).abs() < 0.0544 && (r.values[1].1 - 0.386).abs() < 0.0386, "{r:?}");
    pg.apply_identified(&r).unwrap();
    assert!(pg.scenario().controller.drag_compensation);
    assert!(pg.run().metrics().rmse_m < 0.5 * before, "{} vs {before}", pg.run().metrics().rmse_m);

    // Cancelling after three runs stops it there, with the best of those three.
    let mut job = Identification::start(pg.scenario(), vec![DragParam::Dx, DragParam::Dy], 150).unwrap();
    for _ in 0..3 {
        job.advance(0.0, || 1.0);
    }
    job.cancel();
    assert!(job.is_finished());
    assert_eq!(job.advance(10.0, || 0.0), 0);
    let r = job.result();
    assert!(r.cancelled && r.runs == 3, "{r:?}");
    assert!((r.rmse_m - job.progress().2).abs() < 1e-12);

    // The Euler model has no drag to identify.
    let euler = Playground::from_preset("nguyen-waypoints").unwrap();
    let e = Identification::start(euler.scenario(), vec![DragParam::Dx], 10).unwrap_err();
    assert!(e.contains("rigid_drag"), "{e}");
}

#[test]
fn dragging_a_foothold_moves_the_hops_and_an_unreachable_one_is_reported() {
    let mut pg = Playground::from_preset("leg-hopping-path").unwrap();
    assert!(pg.waypoints().is_none());
    let before = pg.footholds().unwrap().to_vec();
    let touchdowns = |pg: &Playground| -> Vec<[f64; 3]> {
        let tr = &pg.run().trace;
        (1..tr.len()).filter(|&k| tr.in_stance(k) && !tr.in_stance(k - 1)).filter_map(|k| tr.foot(k)).collect()
    };
    let rev = pg.revision();
    // Move foothold 4 by 5 cm: the fifth touchdown lands there, the run is redone.
    let p = [before[4][0] + 0.05, before[4][1] - 0.03];
    pg.move_foothold(4, p).unwrap();
    assert!(pg.revision() > rev);
    assert_eq!(pg.footholds().unwrap()[4], p);
    let td = touchdowns(&pg);
    assert!(td.len() >= 5);
    assert!((td[4][0] - p[0]).abs() < 1e-9 && (td[4][1] - p[1]).abs() < 1e-9, "{:?}", td[4]);
    assert_eq!(pg.run().plan_failures().count(), 0);
    // A foothold 3 m away cannot be reached within the thrust and tilt: the stance before it
    // is reported (with what is violated), the rest of the run still shown.
    pg.move_foothold(5, [3.5, 3.0]).unwrap();
    let f: Vec<String> = pg.run().plan_failures().map(|f| f.why.to_string()).collect();
    assert!(!f.is_empty(), "no failure reported");
    assert!(f.iter().any(|why| why.contains("tilt") || why.contains("thrust")), "{f:?}");
    // Out of range and on a scenario without footholds: refused with a message.
    assert!(pg.move_foothold(99, [0.0, 0.0]).unwrap_err().contains("no foothold 99"));
    let mut other = Playground::from_preset("nguyen-waypoints").unwrap();
    assert!(other.move_foothold(0, [0.0, 0.0]).unwrap_err().contains("no footholds"));
}

#[test]
fn dragging_a_stance_end_replans_the_stance_and_a_refused_one_keeps_the_last() {
    let mut pg = Playground::from_preset("leg-stance-3d").unwrap();
    let [td, lo] = pg.stance_ends().unwrap();
    let l0 = pg.scenario().leg.as_ref().unwrap().rest_length;
    // Lean the liftoff further forward, asked off the sphere: it is put back on |r| = l0.
    // (1.5 cm: with the damped leg's shorter liftoff, 2 cm asks a thrust tilt past 45°.)
    let p = [lo[0] + 0.015, lo[1] + 0.0075, lo[2] + 0.1];
    let rev = pg.revision();
    pg.move_stance_end(1, p).unwrap();
    assert!(pg.revision() > rev && pg.message().is_none());
    let [td2, lo2] = pg.stance_ends().unwrap();
    assert_eq!(td2, td);
    let r = [lo2[0], lo2[1], lo2[2]];
    assert!(((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt() - l0).abs() < 1e-12, "{r:?}");
    // Along the same direction from the foot (at the origin) as asked.
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    assert!((0..3).all(|i| (r[i] - p[i] * l0 / n).abs() < 1e-12));
    assert_eq!(pg.run().status().name(), "completed");
    // The seed's point mass leaves the ground at the new liftoff point (the rigid vehicle,
    // short of attitude authority at the stance's low thrust, misses this leaning stance
    // by about 5 cm: docs/src/playground.md).
    pg.set("leg.body", "\"point_mass\"").unwrap();
    let tr = &pg.run().trace;
    let last = (0..tr.len()).rposition(|k| tr.in_stance(k)).unwrap();
    let q = tr.pos(last);
    // The plan leaves along r where the damped leg's force vanishes, a little short of l0.
    let leg = pg.scenario().leg.as_ref().unwrap();
    let (lp, v1) = (
        quadflat_engine::model::spring_leg::LegParams::reference_hopper(),
        quadflat_engine::math::Vec3::from(match &leg.task {
            quadflat_engine::scenario::leg::LegTaskSpec::Stance { liftoff, .. } => liftoff.v,
            _ => unreachable!(),
        }),
    );
    let dir = quadflat_engine::math::Vec3::from(r) / l0;
    let l1 = quadflat_engine::traj::stance::liftoff_length(&lp, &dir, &v1);
    assert!(l1 < l0 && l1 > l0 - 3e-3, "{l1}");
    let planned = dir * l1;
    assert!((0..3).all(|i| (q[i] - planned[i]).abs() < 5e-4), "left from {q:?}, planned {planned:?}");
    let [td2, lo2] = pg.stance_ends().unwrap();
    // A touchdown far outside the friction cone is refused with what it violates; the
    // stance stays as it was.
    let rev = pg.revision();
    let e = pg.move_stance_end(0, [-0.29, 0.0, 0.05]).unwrap_err();
    assert!(e.contains("friction cone") || e.contains("tilt") || e.contains("leg"), "{e}");
    assert_eq!((pg.revision(), pg.stance_ends().unwrap()), (rev, [td2, lo2]));
    assert!(pg.message().is_some());
    // The planar stance stays in its plane; no third end; not on a hopping scenario.
    let mut flat = Playground::from_preset("leg-stance-2d").unwrap();
    flat.move_stance_end(1, [0.01, 0.3, 0.3]).unwrap();
    assert_eq!(flat.stance_ends().unwrap()[1][1], 0.0);
    assert!(flat.move_stance_end(2, [0.0, 0.0, 0.3]).unwrap_err().contains("no stance end 2"));
    let mut hop = Playground::from_preset("leg-hopping").unwrap();
    assert!(hop.stance_ends().is_none());
    assert!(hop.move_stance_end(0, [0.0, 0.0, 0.3]).unwrap_err().contains("not a single stance"));
}

/// A late edit re-flies from the checkpoint before what it changed, and the run it lands is
/// the edited scenario's flown whole (trace, outcome, what it planned): at once, in slices,
/// and when a second drag makes the first re-flight stale before it lands.
#[test]
fn a_late_foothold_drag_re_flies_from_its_checkpoint_and_lands_the_whole_run() {
    use quadflat::playground::{Slicing, evaluate};
    let same_as_whole = |pg: &Playground, what: &str| {
        let (_, _, whole) = evaluate(pg.scenario()).unwrap();
        assert!(pg.progress().is_none(), "{what}: landed");
        assert_eq!(pg.run().trace, whole.trace, "{what}: the trace");
        assert_eq!(pg.run().outcome, whole.outcome, "{what}: the outcome");
        assert_eq!(pg.run().planned, whole.planned, "{what}: the plans");
    };
    let mut pg = Playground::from_preset("leg-hopping-path").unwrap();
    let duration = pg.run().trace.t().last().copied().unwrap();
    let last = pg.footholds().unwrap().len() - 1;
    let f = pg.footholds().unwrap()[last];
    pg.move_foothold(last, [f[0], f[1] + 0.05]).unwrap();
    let restart = pg.last_restart_s().unwrap();
    assert!(restart > 0.5 * duration, "restarted at {restart} s of {duration} s");
    same_as_whole(&pg, "the last foothold");
    // A gain changes everything: from 0.
    pg.set("leg.kp", "380").unwrap();
    assert_eq!(pg.last_restart_s(), Some(0.0));
    same_as_whole(&pg, "a gain");
    // Sliced: the re-flight goes on frame by frame; a second drag drops the first.
    pg.set_slicing(Some(Slicing { first_s: 0.0, busy_s: 0.0 }));
    pg.move_foothold(last, [f[0], f[1] + 0.08]).unwrap();
    assert!(pg.progress().is_some(), "one slice does not fly the rest of the run");
    assert!(pg.last_restart_s().unwrap() > 0.5 * duration);
    pg.move_foothold(last, [f[0], f[1] + 0.1]).unwrap();
    pg.finish_run();
    same_as_whole(&pg, "two drags, sliced");
}
