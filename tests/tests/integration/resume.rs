//! A run resumed from a checkpoint after an edit is the edited run flown whole, bit for bit
//! (every logged row, the outcome, the CSV digest), and it restarts where the edit first
//! reaches it: a late foothold or a late change of the plan from its checkpoint, a gain or
//! the seed from 0.

use quadflat_engine::math::Real;
use quadflat_engine::scenario::leg::LegTaskSpec;
use quadflat_engine::scenario::{PathSpec, Scenario, presets};
use quadflat_engine::sim::checkpoint::Resumed;
use quadflat_engine::sim::{Checkpoints, DynSimulation, run_checkpointed};

/// Physics steps between two checkpoints in these tests (the playground's interval).
const EVERY: u64 = 1024;

/// A run's rows, bit for bit, and its summary.
struct Flown {
    rows: Vec<Vec<u64>>,
    summary: String,
}

fn fly_on(sim: &mut dyn DynSimulation, checkpoints: &mut Checkpoints, rows: &mut Vec<Vec<u64>>) -> String {
    let mut sink = |row: &[Real]| {
        rows.push(row.iter().map(|v| v.to_bits()).collect());
        Ok::<(), std::convert::Infallible>(())
    };
    let status = run_checkpointed(sim, checkpoints, &mut sink, &mut || false).unwrap();
    assert!(status.is_some(), "a run without a stop flies to its end");
    serde_json::Value::Object(sim.outcome().summary()).to_string()
}

/// `scenario` flown whole with checkpoints: its rows, summary, checkpoints and final run.
fn fly(scenario: &Scenario) -> (Flown, Checkpoints, Box<dyn DynSimulation>) {
    let setup = scenario.validate().unwrap();
    let mut sim = setup.vehicle().simulate();
    let mut checkpoints = Checkpoints::new(EVERY);
    let mut rows = Vec::new();
    let summary = fly_on(&mut *sim, &mut checkpoints, &mut rows);
    assert_eq!(checkpoints.rows(), rows.len());
    (Flown { rows, summary }, checkpoints, sim)
}

/// `after` flown from a checkpoint of `before`'s run: its rows and summary, where it
/// restarted, and when the old run first read what the edit changed.
fn resumed(before: &Scenario, after: &Scenario) -> (Flown, Resumed, Real) {
    let (old, mut checkpoints, old_sim) = fly(before);
    let (before_setup, after_setup) = (before.validate().unwrap(), after.validate().unwrap());
    let change = quadflat_engine::scenario::change(before, &before_setup, after, &after_setup);
    // When the old run first read what changed, from its end (the checkpoints ask their last).
    let t0 = old_sim.first_affected(&change);
    let mut sim = after_setup.vehicle().simulate();
    let at = checkpoints.resume(&change, after.sim.physics_dt, &mut *sim);
    assert_eq!(sim.steps_taken(), at.steps);
    let mut rows = old.rows[..at.rows].to_vec();
    let summary = fly_on(&mut *sim, &mut checkpoints, &mut rows);
    (Flown { rows, summary }, at, t0)
}

/// What an edit of a preset is, and where its run must restart.
enum Restart {
    /// From 0: the edit changes the run's beginning.
    FromZero,
    /// From the checkpoint before the first instant the edit reaches, at least this far
    /// into the run (a share of its length).
    Late(Real),
    /// From wherever the plan's own difference says (a waypoint plan couples every waypoint:
    /// moving one changes the plan's bits from the start, or later for a local plan).
    AsThePlanSays,
}

fn check(name: &str, what: &str, before: &Scenario, after: &Scenario, restart: Restart) -> Real {
    let whole = fly(after).0;
    let (resumed, at, t0) = resumed(before, after);
    let dt = after.sim.physics_dt;
    assert_eq!(resumed.rows.len(), whole.rows.len(), "{name}, {what}: rows");
    if let Some(i) = (0..whole.rows.len()).find(|&i| resumed.rows[i] != whole.rows[i]) {
        panic!("{name}, {what}: row {i} differs (restarted at step {}, t0 = {t0})", at.steps);
    }
    assert_eq!(resumed.summary, whole.summary, "{name}, {what}: outcome");
    // The restart is the last checkpoint (one every EVERY steps, before the run's last
    // step) a whole step before t0; 0 where there is none.
    let steps = serde_json::from_str::<serde_json::Value>(&whole.summary).unwrap()["steps"].as_u64().unwrap();
    let old_steps =
        serde_json::from_str::<serde_json::Value>(&fly(before).0.summary).unwrap()["steps"].as_u64().unwrap();
    let expected = (1..=old_steps.saturating_sub(1) / EVERY)
        .map(|m| m * EVERY)
        .rfind(|&c| (c + 1) as Real * dt <= t0)
        .unwrap_or(0);
    assert!(steps >= at.steps);
    assert_eq!(at.steps, expected, "{name}, {what}: restarted at step {}, expected {expected} (t0 = {t0})", at.steps);
    let restart_s = at.steps as Real * dt;
    match restart {
        Restart::FromZero => assert_eq!(at.steps, 0, "{name}, {what}: restarted at {restart_s} s, not 0"),
        Restart::Late(share) => {
            let end = whole.rows.len() as Real;
            assert!(
                at.rows as Real >= share * end,
                "{name}, {what}: restarted at {restart_s} s (row {} of {end}), t0 = {t0}",
                at.rows
            );
        }
        Restart::AsThePlanSays => {}
    }
    eprintln!("{name:28} {what:24} t0 = {t0:>10.4} s, restart at {restart_s:>8.4} s (row {})", at.rows);
    restart_s
}

fn edited(s: &Scenario, f: impl FnOnce(&mut Scenario)) -> Scenario {
    let mut s = s.clone();
    f(&mut s);
    s
}

#[test]
fn every_preset_resumed_after_an_edit_is_the_edited_run_flown_whole() {
    for name in presets::names() {
        let s = presets::get(name).unwrap();
        check(name, "the seed", &s, &edited(&s, |s| s.sim.seed += 1), Restart::FromZero);
        check(name, "nothing", &s, &s, Restart::Late(0.5));
        let gain = edited(&s, |s| s.controller.kp[0] *= 1.1);
        if gain.validate().is_ok() {
            check(name, "a gain", &s, &gain, Restart::FromZero);
        }
        if let Some(PathSpec::Waypoints { waypoints, .. }) = s.trajectory.as_ref().map(|t| &t.path) {
            let n = waypoints.len();
            for (i, what) in [(n - 1, "the last waypoint"), (n / 2, "a middle waypoint")] {
                let after = edited(&s, |s| {
                    if let Some(PathSpec::Waypoints { waypoints, .. }) = s.trajectory.as_mut().map(|t| &mut t.path) {
                        waypoints[i].p[2] += 0.05;
                    }
                });
                if after.validate().is_ok() {
                    check(name, what, &s, &after, Restart::AsThePlanSays);
                }
            }
        }
        if let Some(LegTaskSpec::Hopping { footholds, .. }) = s.leg.as_ref().map(|l| &l.task) {
            let n = footholds.len();
            let moved = |i: usize| {
                edited(&s, |s| {
                    if let Some(LegTaskSpec::Hopping { footholds, .. }) = s.leg.as_mut().map(|l| &mut l.task) {
                        footholds[i][1] += 0.05;
                    }
                })
            };
            if n > 1 {
                check(name, "the last foothold", &s, &moved(n - 1), Restart::Late(0.5));
            }
            check(name, "the first foothold", &s, &moved(0), Restart::FromZero);
        }
        if let Some(LegTaskSpec::Stance { .. }) = s.leg.as_ref().map(|l| &l.task) {
            let after = edited(&s, |s| {
                if let Some(LegTaskSpec::Stance { liftoff, .. }) = s.leg.as_mut().map(|l| &mut l.task) {
                    liftoff.v[2] *= 1.02;
                }
            });
            check(name, "a stance end", &s, &after, Restart::FromZero);
        }
    }
}

/// A plan changed only from its last spans on (one control point moved: a B-spline's local
/// support) is resumed from the checkpoint before the first span it reaches, on the rigid
/// body and on the Euler model, bit for bit.
#[test]
fn a_plan_changed_late_is_resumed_late_on_the_rigid_and_the_euler_model() {
    use quadflat_engine::traj::bspline::{BSpline, BSplineTrajectory};
    for name in ["faessler-waypoints", "nguyen-waypoints-wind"] {
        let s = presets::get(name).unwrap();
        let setup = s.validate().unwrap();
        let plan = (setup.trajectory().as_ref() as &dyn std::any::Any).downcast_ref::<BSplineTrajectory>().unwrap();
        let p = &plan.position;
        let mut points = p.control_points.clone();
        let last = points.len() - 2;
        points[last][1] += 0.02;
        let moved = BSplineTrajectory {
            position: BSpline::new(p.degree, p.knots.clone(), points).unwrap(),
            z4: plan.z4.clone(),
        };
        // Control point i reaches the spans from knot i on: the first difference is there,
        // and the plan's values before it are the same bits.
        let t0 = moved.first_difference(plan);
        assert_eq!(t0, p.knots[last], "{name}");
        let edited = setup.with_trajectory(std::sync::Arc::new(moved));
        for k in 0..400 {
            let t = t0 * k as Real / 400.0;
            assert_eq!(format!("{:?}", edited.trajectory().eval(t)), format!("{:?}", setup.trajectory().eval(t)));
        }
        assert_ne!(edited.trajectory().eval(t0 + 0.3).pos, setup.trajectory().eval(t0 + 0.3).pos);

        let mut whole = Vec::new();
        let mut sim = edited.vehicle().simulate();
        let whole_summary = fly_on(&mut *sim, &mut Checkpoints::new(EVERY), &mut whole);
        let mut old = setup.vehicle().simulate();
        let mut checkpoints = Checkpoints::new(EVERY);
        let mut rows = Vec::new();
        fly_on(&mut *old, &mut checkpoints, &mut rows);
        let change = quadflat_engine::sim::Change { reference_from: t0, foothold: None };
        let mut sim = edited.vehicle().simulate();
        let at = checkpoints.resume(&change, s.sim.physics_dt, &mut *sim);
        let restart_s = at.steps as Real * s.sim.physics_dt;
        assert!(
            restart_s > t0 - EVERY as Real * s.sim.physics_dt - 1e-9 && restart_s < t0,
            "{name}: {restart_s} s for {t0}"
        );
        rows.truncate(at.rows);
        let summary = fly_on(&mut *sim, &mut checkpoints, &mut rows);
        assert_eq!(rows, whole, "{name}: the rows");
        assert_eq!(summary, whole_summary, "{name}: the outcome");
        eprintln!("{name}: the plan changed from {t0:.3} s, the run restarted at {restart_s:.3} s");
    }
}
