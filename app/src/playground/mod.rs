//! The playground's model, independent of any window: the scenario being edited, its plan,
//! the closed-loop run and a pinned run to compare with, and the edits a person makes —
//! drag a waypoint, change its time, add or delete one, move a slider. Every edit replans
//! and reruns at once; an edit the engine refuses leaves the last valid state in place and
//! says why. The GUI draws this model; tests drive it directly.
//!
//! A long run (an hour of flight, thousands of waypoints) is flown in slices: with
//! [`Playground::set_slicing`] an edit flies what fits a first budget at once and the rest
//! in [`Playground::advance`] calls, one per frame, with [`Playground::progress`] and
//! [`Playground::cancel_run`]; the trace keeps a bounded number of samples.

use quadflat_engine::math::Real;
use quadflat_engine::scenario::{PathSpec, Scenario, Setup, WaypointTimes, overrides, presets};
use quadflat_engine::sim::{Checkpoints, DynSimulation, ExitStatus, Metrics, Outcome, Warning};
use quadflat_engine::traj::planner::{TimeFit, Waypoint};

pub use crate::trace::Trace;

/// One closed-loop run and its summary.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutcome {
    /// The samples.
    pub trace: Trace,
    /// How it went: status, metrics and the model's details, the numbers `quadflat run`
    /// prints.
    pub outcome: Outcome,
    /// Rotor speed limits (min, max), rad/s.
    pub rotor_limits: (Real, Real),
    /// Reference samples where the rotors would leave their limits: (t, feasible).
    pub feasibility: Vec<(Real, bool)>,
    /// What the run planned as it flew (a hopping run's stances and flights), for the
    /// inspector.
    pub planned: Vec<quadflat_engine::control::hopping::Planned>,
}

impl RunOutcome {
    /// Tracking metrics.
    pub fn metrics(&self) -> Metrics {
        self.outcome.metrics
    }

    /// How it ended.
    pub fn status(&self) -> ExitStatus {
        self.outcome.status()
    }

    /// Spring leg: the stances and flights that could not be planned as asked.
    pub fn plan_failures(&self) -> impl Iterator<Item = &quadflat_engine::control::hopping::PlanFailure> {
        self.outcome.warnings.iter().filter_map(|w| match w {
            Warning::Plan(p) => Some(p),
            Warning::Proposition1(_) | Warning::MetricsWindow { .. } => None,
        })
    }
}

/// What the planner made, for drawing the control polygon.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanView {
    /// Control points, m.
    pub control_points: Vec<[Real; 3]>,
    /// Cost (length in m, or ∫‖z⁽ᵏ⁾‖²).
    pub cost: Real,
    /// The planned reference position at each waypoint's time, m (equals the waypoint).
    pub at_waypoints: Vec<[Real; 3]>,
    /// With free times: the times found and the constraint that binds.
    pub timing: Option<quadflat_engine::traj::planner::TimeFit>,
    /// With obstacles: the corridor's polytopes, each as its faces' vertices in order, m.
    pub corridor: Vec<Vec<Vec<[Real; 3]>>>,
    /// The times bounding each polytope's share of the plan, s (empty without a corridor).
    pub corridor_times: Vec<Real>,
}

/// The playground's state.
#[derive(Debug)]
pub struct Playground {
    scenario: Scenario,
    setup: Setup,
    plan: Option<PlanView>,
    run: RunOutcome,
    compare: Option<(String, RunOutcome)>,
    message: Option<String>,
    revision: u64,
    last_evaluation_s: Option<Real>,
    slicing: Option<Slicing>,
    in_flight: Option<InFlight>,
    checkpoints: Checkpoints,
    last_restart_s: Option<Real>,
    /// The edit being tried is a move (a drag's step).
    moving: bool,
}

/// Physics steps between two checkpoints of the playground's runs: a late edit re-flies
/// from the last one before what it changed (see [`quadflat_engine::sim::checkpoint`]).
pub const CHECKPOINT_EVERY: u64 = 1024;

/// A run being flown in slices: the accepted edit's simulation, and the last complete
/// state, which a cancel brings back.
#[derive(Debug)]
struct InFlight {
    sim: Box<dyn DynSimulation>,
    spent_s: Real,
    previous: Box<Settled>,
}

/// A complete state: scenario, setup, plan and run.
#[derive(Debug)]
struct Settled {
    scenario: Scenario,
    setup: Setup,
    plan: Option<PlanView>,
    run: RunOutcome,
    checkpoints: Checkpoints,
}

mod identify;
mod leg;
mod resume;
mod slicing;
mod times;
mod waypoints;

pub use identify::Identification;
pub use slicing::{RunProgress, Slicing};

/// A validated and planned scenario: its setup, plan, an empty run (status `None`) and
/// the simulation that will fill it.
struct Prepared {
    setup: Setup,
    plan: Option<PlanView>,
    run: RunOutcome,
    sim: Box<dyn DynSimulation>,
}

/// Validates and plans `scenario`.
fn prepare(scenario: &Scenario) -> Result<Prepared, String> {
    let (setup, planned) = scenario.validate_and_plan().map_err(|e| e.to_string())?;
    let timing = planned.as_ref().and_then(|p| p.timing.clone());
    let at_waypoints: Vec<[Real; 3]> = match scenario.trajectory.as_ref().map(|t| &t.path) {
        Some(PathSpec::Waypoints { waypoints, .. }) => waypoints
            .iter()
            .enumerate()
            .map(|(i, w)| {
                let t = timing.as_ref().map_or(w.t, |f| f.times[i]);
                setup.trajectory().eval(t).pos.into()
            })
            .collect(),
        _ => Vec::new(),
    };
    let plan = planned.map(|p| PlanView {
        control_points: p.trajectory.position.control_points.clone(),
        cost: p.cost,
        at_waypoints,
        timing,
        corridor: p.corridor.as_ref().map_or_else(Vec::new, |c| c.polytopes.iter().map(|q| q.faces()).collect()),
        corridor_times: p.corridor.as_ref().map_or_else(Vec::new, |c| c.times.clone()),
    });
    let rotor_limits = setup.rotor_speed_limits();
    let duration = setup.trajectory().duration().min(scenario.sim.duration);
    let mut reference = setup.reference().ok();
    let feasibility = (0..=200)
        .map(|k| {
            let t = duration * k as Real / 200.0;
            (t, reference.as_mut().and_then(|r| r.rotor_speeds(t)).is_some_and(|(_, ok)| ok))
        })
        .collect();
    drop(reference);
    let sim = setup.clone().simulate();
    let trace = Trace::new(sim.columns());
    let run = RunOutcome { trace, outcome: sim.outcome(), rotor_limits, feasibility, planned: Vec::new() };
    Ok(Prepared { setup, plan, run, sim })
}

/// Flies `sim` into `run` through the run harness ([`quadflat_engine::sim::run_into_until`]),
/// slice by slice until `elapsed_s()` reaches `budget_s` (at least one slice) or the run
/// ends; true when it has ended.
fn fly_for(
    sim: &mut dyn DynSimulation,
    checkpoints: &mut Checkpoints,
    run: &mut RunOutcome,
    budget_s: Real,
    elapsed_s: &dyn Fn() -> Real,
) -> bool {
    let trace = &mut run.trace;
    // The trace cannot fail: it keeps a bounded number of rows.
    let mut push = |row: &[Real]| {
        trace.push(row);
        Ok::<(), core::convert::Infallible>(())
    };
    let stop = &mut || elapsed_s() >= budget_s;
    let done = match quadflat_engine::sim::run_checkpointed(sim, checkpoints, &mut push, stop) {
        Ok(status) => status.is_some(),
        Err(never) => match never {},
    };
    if done {
        trace.finish();
    }
    run.outcome = sim.outcome();
    // The run's record only grows: take what is new, not a copy of it all per slice.
    let planned = sim.planned();
    if let Some(new) = planned.get(run.planned.len()..) {
        run.planned.extend_from_slice(new);
    }
    done
}

/// A scenario from a file's text: TOML for a `.toml` name, JSON otherwise; the error
/// names the file.
pub fn scenario_from_file(name: &str, text: &str) -> Result<Scenario, String> {
    if name.to_ascii_lowercase().ends_with(".toml") { Scenario::from_toml(text) } else { Scenario::from_json(text) }
        .map_err(|e| format!("{name}: {e}"))
}

/// Validates, plans and flies `scenario` to the end.
pub fn evaluate(scenario: &Scenario) -> Result<(Setup, Option<PlanView>, RunOutcome), String> {
    evaluate_checkpointed(scenario).map(|(setup, plan, run, _)| (setup, plan, run))
}

/// [`evaluate`], with the run's checkpoints.
fn evaluate_checkpointed(scenario: &Scenario) -> Result<(Setup, Option<PlanView>, RunOutcome, Checkpoints), String> {
    let Prepared { setup, plan, mut run, mut sim } = prepare(scenario)?;
    let mut checkpoints = Checkpoints::new(CHECKPOINT_EVERY);
    fly_for(&mut *sim, &mut checkpoints, &mut run, Real::INFINITY, &|| 0.0);
    Ok((setup, plan, run, checkpoints))
}

impl Playground {
    /// A playground on `scenario`, its run flown to the end; an error when it cannot be
    /// flown.
    pub fn new(scenario: Scenario) -> Result<Self, String> {
        let (setup, plan, run, checkpoints) = evaluate_checkpointed(&scenario)?;
        Ok(Self {
            scenario,
            setup,
            plan,
            run,
            compare: None,
            message: None,
            revision: 0,
            last_evaluation_s: None,
            slicing: None,
            in_flight: None,
            checkpoints,
            last_restart_s: None,
            moving: false,
        })
    }

    /// A playground on the preset `name`.
    pub fn from_preset(name: &str) -> Result<Self, String> {
        Self::new(presets::get(name).map_err(|e| e.to_string())?)
    }

    /// Flies the runs of later edits in slices with these budgets (`None`, the default:
    /// every edit's run is flown to its end at once).
    pub fn set_slicing(&mut self, slicing: Option<Slicing>) {
        self.slicing = slicing;
    }

    /// The slicing budgets (`None`: whole runs).
    pub fn slicing(&self) -> Option<Slicing> {
        self.slicing
    }

    /// The scenario as last accepted.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The validated setup the current run flies.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }
    /// The current plan (waypoint paths only).
    pub fn plan(&self) -> Option<&PlanView> {
        self.plan.as_ref()
    }
    /// The current run: while it is in flight, what has been flown so far (its status
    /// `None`).
    pub fn run(&self) -> &RunOutcome {
        &self.run
    }
    /// The pinned run, with its label.
    pub fn compare(&self) -> Option<&(String, RunOutcome)> {
        self.compare.as_ref()
    }
    /// Why the last edit was refused (cleared by the next accepted edit).
    pub fn message(&self) -> Option<&str> {
        self.message.as_deref()
    }

    /// Counts accepted edits: changes whenever the scenario, plan and run are replaced (and
    /// when a run in flight lands or is cancelled).
    pub fn revision(&self) -> u64 {
        self.revision
    }
    /// Wall time of the last replan + rerun (validate, plan, feed-forward, closed loop, all
    /// slices of a sliced run), s.
    pub fn last_evaluation_s(&self) -> Option<Real> {
        self.last_evaluation_s
    }

    /// The complete run the run in flight replaces (drawn faded until it lands); `None` when
    /// no run is in flight.
    pub fn superseded(&self) -> Option<&RunOutcome> {
        self.in_flight.as_ref().map(|f| &f.previous.run)
    }

    /// How far the run in flight is; `None` when the run is complete.
    pub fn progress(&self) -> Option<RunProgress> {
        self.in_flight.as_ref().map(|f| RunProgress {
            t_s: f.sim.steps_taken() as Real * self.scenario.sim.physics_dt,
            duration_s: self.scenario.sim.duration,
        })
    }

    /// Flies the run in flight on until `elapsed_s()` reaches `budget_s` (at least one
    /// slice of a few thousand steps); true when it landed in this call.
    pub fn advance(&mut self, budget_s: Real, elapsed_s: impl Fn() -> Real) -> bool {
        let Some(f) = &mut self.in_flight else { return false };
        let started = web_time::Instant::now();
        let done = fly_for(&mut *f.sim, &mut self.checkpoints, &mut self.run, budget_s, &elapsed_s);
        f.spent_s += started.elapsed().as_secs_f64();
        if done {
            self.last_evaluation_s = Some(f.spent_s);
            self.in_flight = None;
            self.revision += 1;
        }
        done
    }

    /// Flies the run in flight to its end (what a script or test that needs the whole run
    /// does).
    pub fn finish_run(&mut self) {
        while self.in_flight.is_some() {
            self.advance(Real::INFINITY, || 0.0);
        }
    }

    /// Stops the run in flight and brings the last complete state back (its scenario, plan
    /// and run): the edit is withdrawn, and the message says so. False when no run is in
    /// flight.
    pub fn cancel_run(&mut self) -> bool {
        let Some(f) = self.in_flight.take() else { return false };
        let t = f.sim.steps_taken() as Real * self.scenario.sim.physics_dt;
        let duration = self.scenario.sim.duration;
        let Settled { scenario, setup, plan, run, checkpoints } = *f.previous;
        (self.scenario, self.setup, self.plan, self.run, self.checkpoints) = (scenario, setup, plan, run, checkpoints);
        self.revision += 1;
        self.message = Some(format!(
            "run cancelled at t = {t:.1} s of {duration:.1} s: the edit is withdrawn and the last complete run is back"
        ));
        true
    }

    /// The run's CSV, the bytes `quadflat run --out` writes: the run the playground has
    /// when its trace holds every row, otherwise flown again (same setup, same bytes). An
    /// error while the run is in flight.
    pub fn run_csv(&self) -> Result<Vec<u8>, String> {
        if let Some(p) = self.progress() {
            return Err(format!(
                "the run is still being flown (t = {:.1} s of {:.1} s): wait for it, or cancel it",
                p.t_s, p.duration_s
            ));
        }
        if let Some(csv) = self.run.trace.csv() {
            return Ok(csv);
        }
        let mut out = Vec::new();
        crate::csv::fly_into(self.setup.vehicle(), Some(&mut out)).map_err(|e| e.to_string())?;
        Ok(out)
    }

    /// The waypoints of a waypoint path.
    pub fn waypoints(&self) -> Option<&[Waypoint]> {
        match self.scenario.trajectory.as_ref().map(|t| &t.path) {
            Some(PathSpec::Waypoints { waypoints, .. }) => Some(waypoints),
            _ => None,
        }
    }

    /// Tries `candidate`: on success it becomes the scenario with a fresh plan and run; on
    /// failure the last valid state stays and the reason is kept in [`Playground::message`].
    /// With slicing on, a run that does not fit the first budget goes on in flight (see
    /// [`Playground::advance`]).
    pub fn try_scenario(&mut self, candidate: Scenario) -> Result<(), String> {
        let started = web_time::Instant::now();
        let Prepared { setup, plan, mut run, mut sim } = match prepare(&candidate) {
            Ok(p) => p,
            Err(e) => {
                self.last_evaluation_s = Some(started.elapsed().as_secs_f64());
                self.message = Some(e.clone());
                return Err(e);
            }
        };
        let budget = match self.slicing {
            None => Real::INFINITY,
            Some(s) if self.in_flight.is_some() || self.moving => s.busy_s,
            Some(s) => s.first_s,
        };
        let current = resume::Current {
            scenario: &self.scenario,
            setup: &self.setup,
            trace: &self.run.trace,
            planned: &self.run.planned,
            checkpoints: &self.checkpoints,
        };
        let mut checkpoints = match resume::resume(current, &candidate, &setup, &mut *sim) {
            Some(r) => {
                (run.trace, run.planned) = (r.trace, r.planned);
                self.last_restart_s = Some(r.restart_s);
                r.checkpoints
            }
            None => {
                self.last_restart_s = Some(0.0);
                Checkpoints::new(CHECKPOINT_EVERY)
            }
        };
        let done = fly_for(&mut *sim, &mut checkpoints, &mut run, budget, &|| started.elapsed().as_secs_f64());
        let spent_s = started.elapsed().as_secs_f64();
        let old = Settled {
            scenario: std::mem::replace(&mut self.scenario, candidate),
            setup: std::mem::replace(&mut self.setup, setup),
            plan: std::mem::replace(&mut self.plan, plan),
            run: std::mem::replace(&mut self.run, run),
            checkpoints: std::mem::replace(&mut self.checkpoints, checkpoints),
        };
        self.message = None;
        self.revision += 1;
        if done {
            self.in_flight = None;
            self.last_evaluation_s = Some(spent_s);
        } else {
            let previous = match self.in_flight.take() {
                Some(f) => f.previous,
                None => Box::new(old),
            };
            self.in_flight = Some(InFlight { sim, spent_s, previous });
        }
        Ok(())
    }

    /// Where the last accepted edit's run restarted, s: 0 for a run flown from its start, the
    /// checkpoint's time for one resumed after a late edit; `None` before any edit.
    pub fn last_restart_s(&self) -> Option<Real> {
        self.last_restart_s
    }

    /// Sets a field by its dotted path (sliders, text fields), e.g.
    /// `controller.kp[0]` = `8` or `controller.strategy` = `"flat_angle"`.
    pub fn set(&mut self, path: &str, value: &str) -> Result<(), String> {
        match overrides::apply(&self.scenario, path, value) {
            Ok(c) => self.try_scenario(c),
            Err(e) => {
                let e = e.to_string();
                self.message = Some(e.clone());
                Err(e)
            }
        }
    }

    /// Takes `candidate` (an edit's scenario) through [`Playground::try_scenario`]; an edit
    /// that could not be made keeps the last valid state, and its reason is the message.
    fn propose(&mut self, candidate: Result<Scenario, String>) -> Result<(), String> {
        match candidate {
            Ok(c) => self.try_scenario(c),
            Err(e) => {
                self.message = Some(e.clone());
                Err(e)
            }
        }
    }

    /// Moves waypoint `i` to `p` (a drag).
    pub fn move_waypoint(&mut self, i: usize, p: [Real; 3]) -> Result<(), String> {
        self.propose_move(waypoints::move_waypoint(&self.scenario, i, p))
    }

    /// [`Playground::propose`] for a move: with slicing on, its re-flight gets the frame's
    /// budget ([`Slicing::busy_s`]).
    fn propose_move(&mut self, candidate: Result<Scenario, String>) -> Result<(), String> {
        self.moving = true;
        let r = self.propose(candidate);
        self.moving = false;
        r
    }

    /// Sets the time of waypoint `i`, s.
    pub fn set_waypoint_time(&mut self, i: usize, t: Real) -> Result<(), String> {
        self.propose(waypoints::set_time(&self.scenario, i, t))
    }

    /// Inserts a waypoint half-way (in time and space) between waypoints `i` and `i + 1`.
    pub fn insert_waypoint_after(&mut self, i: usize) -> Result<(), String> {
        self.propose(waypoints::insert_after(&self.scenario, i))
    }

    /// Inserts a waypoint on the planned path at time `t` (between the two waypoints around
    /// it): where the reference is at `t`, so the path does not move until it is dragged.
    pub fn insert_waypoint_at(&mut self, t: Real) -> Result<(), String> {
        let p: [Real; 3] = self.setup.trajectory().eval(t).pos.into();
        self.propose(waypoints::insert_at(&self.scenario, t, p))
    }

    /// Deletes waypoint `i`.
    pub fn delete_waypoint(&mut self, i: usize) -> Result<(), String> {
        self.propose(waypoints::delete(&self.scenario, i))
    }

    /// The footholds of a hopping scenario, (x, y) on the ground.
    pub fn footholds(&self) -> Option<&[[Real; 2]]> {
        leg::footholds(&self.scenario)
    }

    /// The two ends of a stance scenario's plan, world, m: the body at touchdown and at
    /// liftoff (foot + r).
    pub fn stance_ends(&self) -> Option<[[Real; 3]; 2]> {
        leg::stance_ends(&self.scenario)
    }

    /// Moves the body at a stance's touchdown (`end` 0) or liftoff (1) towards the world
    /// point `p`: the leg keeps its rest length there (the body above the foot; a planar
    /// stance stays in the x–z plane), the velocity is kept. The stance is replanned and
    /// flown; one the planner refuses is not taken, and the message says what it violates.
    pub fn move_stance_end(&mut self, end: usize, p: [Real; 3]) -> Result<(), String> {
        self.propose_move(leg::move_stance_end(&self.scenario, end, p))
    }

    /// Moves foothold `i` to `p` (a drag on the ground); the hops are replanned and rerun.
    pub fn move_foothold(&mut self, i: usize, p: [Real; 2]) -> Result<(), String> {
        self.propose_move(leg::move_foothold(&self.scenario, i, p))
    }

    /// How the waypoint path's times are chosen; `None` without a waypoint path.
    pub fn waypoint_times(&self) -> Option<&WaypointTimes> {
        times::waypoint_times(&self.scenario)
    }

    /// The times the plan passes the waypoints: fitted with free times, else the given ones.
    pub fn waypoint_times_planned(&self) -> Option<Vec<Real>> {
        match self.time_fit() {
            Some(fit) => Some(fit.times.clone()),
            None => self.waypoints().map(|w| w.iter().map(|w| w.t).collect()),
        }
    }

    fn time_fit(&self) -> Option<&TimeFit> {
        self.plan.as_ref().and_then(|p| p.timing.as_ref())
    }

    /// Frees the times (keeping any pins) with `margin` of the rotor range.
    pub fn fit_times(&mut self, margin: Real) -> Result<(), String> {
        self.propose(times::fit_times(&self.scenario, self.time_fit(), margin))
    }

    /// Pins waypoint `i` at the time the fit gave it (`on`), or frees it again.
    pub fn pin_time(&mut self, i: usize, on: bool) -> Result<(), String> {
        self.propose(times::pin_time(&self.scenario, self.time_fit(), i, on))
    }

    /// Fixes the times the fit found.
    pub fn fix_times(&mut self) -> Result<(), String> {
        self.propose(times::fix_times(&self.scenario, self.time_fit()))
    }

    /// Puts identified coefficients into the controller's drag model and turns drag
    /// compensation on, then replans and reruns.
    pub fn apply_identified(&mut self, r: &quadflat_engine::ident::IdentResult) -> Result<(), String> {
        self.propose(Ok(identify::with_identified(&self.scenario, r)))
    }

    /// Pins the current run for comparison under `label`.
    pub fn pin_compare(&mut self, label: &str) {
        self.compare = Some((label.to_string(), self.run.clone()));
    }

    /// Drops the pinned run.
    pub fn clear_compare(&mut self) {
        self.compare = None;
    }
}
