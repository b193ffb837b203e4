//! The playground's model, independent of any window: the scenario being edited, its plan,
//! the closed-loop run and a pinned run to compare with, and the edits a person makes —
//! drag a waypoint, change its time, add or delete one, move a slider. Every edit replans
//! and reruns at once; an edit the engine refuses leaves the last valid state in place and
//! says why. The GUI draws this model; tests drive it directly.

use quadflat_engine::math::{Real, Vec3};
use quadflat_engine::scenario::{PathSpec, Scenario, Setup, YawSpec, overrides, presets};
use quadflat_engine::sim::column::{write_csv_header, write_csv_row};
use quadflat_engine::sim::{ColumnInfo, Destination, ExitStatus, Metrics, Outcome, Warning};
use quadflat_engine::traj::planner::Waypoint;

/// A run sampled for plotting and playback: every signal of the model's column schema
/// (the run CSV's columns, then the derived ones), one value per logged sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    columns: Vec<ColumnInfo>,
    data: Vec<Vec<Real>>,
}

impl Trace {
    /// An empty trace with the signals `columns`.
    pub fn new(columns: Vec<ColumnInfo>) -> Self {
        let data = vec![Vec::new(); columns.len()];
        Self { columns, data }
    }

    /// Appends one row (a value per signal, in schema order).
    pub fn push(&mut self, row: &[Real]) {
        for (col, v) in self.data.iter_mut().zip(row) {
            col.push(*v);
        }
    }

    /// The signals, in schema order.
    pub fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The signal `name`, or `None` when the model has no such signal.
    pub fn column(&self, name: &str) -> Option<&[Real]> {
        self.columns.iter().position(|c| c.name == name).map(|i| self.data[i].as_slice())
    }

    /// The description of signal `name`.
    pub fn info(&self, name: &str) -> Option<&ColumnInfo> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// Time, s.
    pub fn t(&self) -> &[Real] {
        self.column("t").unwrap_or(&[])
    }

    /// Signals `names` at sample `k`, or `None` when one is missing.
    pub fn at<const N: usize>(&self, names: [&str; N], k: usize) -> Option<[Real; N]> {
        let mut out = [0.0; N];
        for (o, n) in out.iter_mut().zip(names) {
            *o = *self.column(n)?.get(k)?;
        }
        Some(out)
    }

    /// Position at sample `k`, m (zeros past the end).
    pub fn pos(&self, k: usize) -> [Real; 3] {
        self.at(["px", "py", "pz"], k).unwrap_or_default()
    }

    /// Reference position at sample `k`, m.
    pub fn pos_ref(&self, k: usize) -> [Real; 3] {
        self.at(["px_ref", "py_ref", "pz_ref"], k).unwrap_or_default()
    }

    /// Every position of signals `names` (x, y, z); empty when one is missing. The columns
    /// are looked up once, not per sample (the viewport calls this every frame).
    pub fn points(&self, names: [&str; 3]) -> Vec<[Real; 3]> {
        match (self.column(names[0]), self.column(names[1]), self.column(names[2])) {
            (Some(x), Some(y), Some(z)) => x.iter().zip(y).zip(z).map(|((x, y), z)| [*x, *y, *z]).collect(),
            _ => Vec::new(),
        }
    }

    /// Attitude (w, x, y, z) at sample `k`, body to world (identity where the model has
    /// none).
    pub fn att(&self, k: usize) -> [Real; 4] {
        self.at(["qw", "qx", "qy", "qz"], k).unwrap_or([1.0, 0.0, 0.0, 0.0])
    }

    /// The ghost's attitude at sample `k`: the flatness map's, or the one the feed-forward
    /// asks for.
    pub fn att_ff(&self, k: usize) -> [Real; 4] {
        self.at(["qw_ff", "qx_ff", "qy_ff", "qz_ff"], k).unwrap_or([1.0, 0.0, 0.0, 0.0])
    }

    /// Rotor speeds at sample `k`, rad/s.
    pub fn rotor_speeds(&self, k: usize) -> [Real; 4] {
        self.at(["rotor_speed_0", "rotor_speed_1", "rotor_speed_2", "rotor_speed_3"], k).unwrap_or_default()
    }

    /// Spring leg: the foot at sample `k`.
    pub fn foot(&self, k: usize) -> Option<[Real; 3]> {
        self.at(["foot_x", "foot_y", "foot_z"], k)
    }

    /// Spring leg: in stance at sample `k`.
    pub fn in_stance(&self, k: usize) -> bool {
        self.at(["phase"], k).is_some_and(|[p]| p > 0.5)
    }

    /// Spring leg: the ground reaction at sample `k`, N.
    pub fn ground_reaction(&self, k: usize) -> Option<[Real; 3]> {
        self.at(["grf_x", "grf_y", "grf_z"], k)
    }

    /// The run CSV: its header and the CSV columns of every sample, the bytes
    /// `quadflat run --out` writes for the same run.
    pub fn csv(&self) -> Vec<u8> {
        let n = self.columns.iter().take_while(|c| c.destination == Destination::Csv).count();
        let mut out = Vec::new();
        // Writing into a Vec cannot fail.
        let _header = write_csv_header(&mut out, self.columns[..n].iter().map(|c| c.name));
        let mut row = Vec::with_capacity(n);
        for k in 0..self.len() {
            row.clear();
            row.extend(self.data[..n].iter().map(|c| c[k]));
            let _row = write_csv_row(&mut out, &row);
        }
        out
    }
}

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
}

/// The playground's state.
#[derive(Clone, Debug)]
pub struct Playground {
    scenario: Scenario,
    setup: Setup,
    plan: Option<PlanView>,
    run: RunOutcome,
    compare: Option<(String, RunOutcome)>,
    message: Option<String>,
    revision: u64,
    last_evaluation_s: Option<Real>,
}

/// Validates, plans and flies `scenario`.
pub fn evaluate(scenario: &Scenario) -> Result<(Setup, Option<PlanView>, RunOutcome), String> {
    let (setup, planned) = scenario.validate_and_plan().map_err(|e| e.to_string())?;
    let at_waypoints: Vec<[Real; 3]> = match scenario.trajectory.as_ref().map(|t| &t.path) {
        Some(PathSpec::Waypoints { waypoints, .. }) => {
            waypoints.iter().map(|w| setup.trajectory().eval(w.t).pos.into()).collect()
        }
        _ => Vec::new(),
    };
    let plan = planned.map(|p| PlanView {
        control_points: p.trajectory.position.control_points.clone(),
        cost: p.cost,
        at_waypoints,
    });
    let rotor_limits = setup.rotor_speed_limits();
    let duration = setup.trajectory().duration().min(scenario.sim.duration);
    let feasibility = (0..=200)
        .map(|k| {
            let t = duration * k as Real / 200.0;
            (t, setup.reference_rotor_speeds(t).is_some_and(|(_, ok)| ok))
        })
        .collect();
    let mut sim = setup.clone().simulate();
    let mut trace = Trace::new(sim.columns());
    sim.run_rows(&mut |row| trace.push(row));
    Ok((setup, plan, RunOutcome { trace, outcome: sim.outcome(), rotor_limits, feasibility }))
}

impl Playground {
    /// A playground on `scenario`; an error when it cannot be flown.
    pub fn new(scenario: Scenario) -> Result<Self, String> {
        let (setup, plan, run) = evaluate(&scenario)?;
        Ok(Self { scenario, setup, plan, run, compare: None, message: None, revision: 0, last_evaluation_s: None })
    }

    /// A playground on the preset `name`.
    pub fn from_preset(name: &str) -> Result<Self, String> {
        Self::new(presets::get(name).map_err(|e| e.to_string())?)
    }

    /// The scenario as last accepted.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The validated setup the current run flew.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }
    /// The current plan (waypoint paths only).
    pub fn plan(&self) -> Option<&PlanView> {
        self.plan.as_ref()
    }
    /// The current run.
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

    /// Counts accepted edits: changes whenever the scenario, plan and run are replaced.
    pub fn revision(&self) -> u64 {
        self.revision
    }
    /// Wall time of the last replan + rerun (validate, plan, feed-forward, closed loop), s.
    pub fn last_evaluation_s(&self) -> Option<Real> {
        self.last_evaluation_s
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
    pub fn try_scenario(&mut self, candidate: Scenario) -> Result<(), String> {
        let started = web_time::Instant::now();
        let result = evaluate(&candidate);
        self.last_evaluation_s = Some(started.elapsed().as_secs_f64());
        match result {
            Ok((setup, plan, run)) => {
                self.scenario = candidate;
                self.setup = setup;
                self.plan = plan;
                self.run = run;
                self.message = None;
                self.revision += 1;
                Ok(())
            }
            Err(e) => {
                self.message = Some(e.clone());
                Err(e)
            }
        }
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

    fn edit_waypoints(&mut self, f: impl FnOnce(&mut Vec<Waypoint>) -> Result<(), String>) -> Result<(), String> {
        let mut c = self.scenario.clone();
        let Some(tr) = &mut c.trajectory else {
            let e = "this scenario has no trajectory of its own (the spring leg plans its own)".to_string();
            self.message = Some(e.clone());
            return Err(e);
        };
        let PathSpec::Waypoints { waypoints, .. } = &mut tr.path else {
            let e = "this scenario's path is not a waypoint plan".to_string();
            self.message = Some(e.clone());
            return Err(e);
        };
        let span = |w: &Vec<Waypoint>| w.first().zip(w.last()).map(|(a, b)| (a.t, b.t));
        let old = span(waypoints);
        if let Err(e) = f(waypoints) {
            self.message = Some(e.clone());
            return Err(e);
        }
        // What was pinned to the plan's ends follows them: the run's length and the first
        // and last heading waypoints.
        if let (Some((a0, a1)), Some((b0, b1))) = (old, span(waypoints)) {
            if (c.sim.duration - a1).abs() < 1e-9 {
                c.sim.duration = b1;
            }
            if let YawSpec::Waypoints { waypoints: yaw } = &mut tr.yaw {
                for y in yaw.iter_mut() {
                    if (y.t - a0).abs() < 1e-9 {
                        y.t = b0;
                    } else if (y.t - a1).abs() < 1e-9 {
                        y.t = b1;
                    }
                }
            }
        }
        self.try_scenario(c)
    }

    /// The footholds of a hopping scenario, (x, y) on the ground.
    pub fn footholds(&self) -> Option<&[[Real; 2]]> {
        match &self.scenario.leg {
            Some(quadflat_engine::scenario::leg::LegSpec {
                task: quadflat_engine::scenario::leg::LegTaskSpec::Hopping { footholds, .. },
                ..
            }) => Some(footholds),
            _ => None,
        }
    }

    /// The two ends of a stance scenario's plan, world, m: the body at touchdown and at
    /// liftoff (foot + r).
    pub fn stance_ends(&self) -> Option<[[Real; 3]; 2]> {
        match &self.scenario.leg {
            Some(quadflat_engine::scenario::leg::LegSpec {
                task: quadflat_engine::scenario::leg::LegTaskSpec::Stance { foot, touchdown, liftoff, .. },
                ..
            }) => {
                let at = |r: &[Real; 3]| [foot[0] + r[0], foot[1] + r[1], r[2]];
                Some([at(&touchdown.r), at(&liftoff.r)])
            }
            _ => None,
        }
    }

    /// Moves the body at the touchdown (`end` 0) or liftoff (`end` 1) of a stance scenario
    /// towards the world point `p`: the leg keeps its rest length there (|r| = l0, the body
    /// above the foot; a planar stance stays in the x–z plane), the velocity is kept. The
    /// stance is replanned and flown; one the planner refuses is not taken, and the message
    /// says what it violates.
    pub fn move_stance_end(&mut self, end: usize, p: [Real; 3]) -> Result<(), String> {
        let mut c = self.scenario.clone();
        let Some(quadflat_engine::scenario::leg::LegSpec {
            rest_length,
            task: quadflat_engine::scenario::leg::LegTaskSpec::Stance { planar, foot, touchdown, liftoff, .. },
            ..
        }) = &mut c.leg
        else {
            let e = "this scenario is not a single stance".to_string();
            self.message = Some(e.clone());
            return Err(e);
        };
        let state = match end {
            0 => touchdown,
            1 => liftoff,
            _ => {
                let e = format!("no stance end {end} (0 touchdown, 1 liftoff)");
                self.message = Some(e.clone());
                return Err(e);
            }
        };
        let mut r =
            Vec3::new(p[0] - foot[0], if *planar { 0.0 } else { p[1] - foot[1] }, p[2].max(1e-3 * *rest_length));
        let n = r.norm();
        if !n.is_finite() || n == 0.0 {
            let e = format!("cannot put the stance's end at {p:?}");
            self.message = Some(e.clone());
            return Err(e);
        }
        r *= *rest_length / n;
        state.r = r.into();
        self.try_scenario(c)
    }

    /// Moves foothold `i` to `p` (a drag on the ground); the hops are replanned and rerun.
    pub fn move_foothold(&mut self, i: usize, p: [Real; 2]) -> Result<(), String> {
        let mut c = self.scenario.clone();
        let Some(quadflat_engine::scenario::leg::LegSpec {
            task: quadflat_engine::scenario::leg::LegTaskSpec::Hopping { footholds, .. },
            ..
        }) = &mut c.leg
        else {
            let e = "this scenario has no footholds".to_string();
            self.message = Some(e.clone());
            return Err(e);
        };
        let n = footholds.len();
        let Some(f) = footholds.get_mut(i) else {
            let e = format!("no foothold {i} (there are {n})");
            self.message = Some(e.clone());
            return Err(e);
        };
        *f = p;
        self.try_scenario(c)
    }

    /// Moves waypoint `i` to `p` (a drag).
    pub fn move_waypoint(&mut self, i: usize, p: [Real; 3]) -> Result<(), String> {
        self.edit_waypoints(|w| {
            let n = w.len();
            let wp = w.get_mut(i).ok_or_else(|| format!("no waypoint {i} (there are {n})"))?;
            wp.p = p;
            Ok(())
        })
    }

    /// Sets the time of waypoint `i`, s.
    pub fn set_waypoint_time(&mut self, i: usize, t: Real) -> Result<(), String> {
        self.edit_waypoints(|w| {
            let n = w.len();
            let wp = w.get_mut(i).ok_or_else(|| format!("no waypoint {i} (there are {n})"))?;
            wp.t = t;
            Ok(())
        })
    }

    /// Inserts a waypoint half-way (in time and space) between waypoints `i` and `i + 1`.
    pub fn insert_waypoint_after(&mut self, i: usize) -> Result<(), String> {
        self.edit_waypoints(|w| {
            if i + 1 >= w.len() {
                return Err(format!("a waypoint goes between two others: {i} is the last"));
            }
            let (a, b) = (w[i], w[i + 1]);
            let mid = Waypoint {
                t: 0.5 * (a.t + b.t),
                p: [0.5 * (a.p[0] + b.p[0]), 0.5 * (a.p[1] + b.p[1]), 0.5 * (a.p[2] + b.p[2])],
            };
            w.insert(i + 1, mid);
            Ok(())
        })
    }

    /// Inserts a waypoint on the planned path at time `t` (between the two waypoints around
    /// it): where the reference is at `t`, so the path does not move until it is dragged.
    pub fn insert_waypoint_at(&mut self, t: Real) -> Result<(), String> {
        let p: [Real; 3] = self.setup.trajectory().eval(t).pos.into();
        self.edit_waypoints(|w| {
            let i = w.partition_point(|wp| wp.t < t);
            if i == 0 || i >= w.len() {
                return Err(format!("a waypoint goes between two others: t = {t:.3} s is outside the path"));
            }
            if (w[i].t - t).abs() < 1e-3 || (t - w[i - 1].t).abs() < 1e-3 {
                return Err(format!("a waypoint is already at t = {t:.3} s"));
            }
            w.insert(i, Waypoint { t, p });
            Ok(())
        })
    }

    /// Deletes waypoint `i`.
    pub fn delete_waypoint(&mut self, i: usize) -> Result<(), String> {
        self.edit_waypoints(|w| {
            if i >= w.len() {
                return Err(format!("no waypoint {i} (there are {})", w.len()));
            }
            w.remove(i);
            Ok(())
        })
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

/// A drag identification (Faessler Sec. VI) the UI advances a few closed-loop runs per
/// frame, with progress and cancellation. No thread: the same code runs in the browser.
#[derive(Clone, Debug)]
pub struct Identification {
    job: quadflat_engine::ident::DragIdentification,
}

impl Identification {
    /// Starts identifying `params` on the playground's scenario (rigid-drag model only), at
    /// most `max_runs` closed-loop runs, from zero drag.
    pub fn start(
        pg: &Playground,
        params: Vec<quadflat_engine::ident::DragParam>,
        max_runs: usize,
    ) -> Result<Self, String> {
        let setup = pg.scenario.validate().map_err(|e| e.to_string())?.into_rigid().map_err(|e| e.to_string())?;
        if params.is_empty() || max_runs < params.len() + 1 {
            return Err(format!("identification needs at least one coefficient and {} runs", params.len() + 1));
        }
        let opts = quadflat_engine::ident::IdentOptions { params, max_runs, ..Default::default() };
        Ok(Self { job: quadflat_engine::ident::DragIdentification::new(&setup, &opts) })
    }

    /// Flies closed-loop runs until `budget_s` seconds of wall time have passed (at least
    /// one run), measured by `elapsed_s`; returns the runs flown.
    pub fn advance(&mut self, budget_s: Real, elapsed_s: impl Fn() -> Real) -> usize {
        let mut runs = 0;
        while self.job.step().is_some() {
            runs += 1;
            if elapsed_s() >= budget_s {
                break;
            }
        }
        runs
    }

    /// (runs done, run budget, best RMSE so far in m).
    pub fn progress(&self) -> (usize, usize, Real) {
        let p = self.job.progress();
        (p.runs, p.max_runs, p.best_rmse_m)
    }

    /// Stops after the runs flown so far.
    pub fn cancel(&mut self) {
        self.job.cancel();
    }

    /// True once there is nothing left to fly.
    pub fn is_finished(&self) -> bool {
        self.job.is_finished()
    }

    /// Runs to the end and returns the result (the command line's behaviour; tests).
    pub fn finish(mut self) -> quadflat_engine::ident::IdentResult {
        while self.job.step().is_some() {}
        self.job.result()
    }

    /// The result so far.
    pub fn result(&self) -> quadflat_engine::ident::IdentResult {
        self.job.result()
    }
}

impl Playground {
    /// Puts identified coefficients into the controller's drag model and turns drag
    /// compensation on, then replans and reruns.
    pub fn apply_identified(&mut self, r: &quadflat_engine::ident::IdentResult) -> Result<(), String> {
        let mut c = self.scenario.clone();
        for (p, v) in &r.values {
            let d = &mut c.controller.drag;
            match p {
                quadflat_engine::ident::DragParam::Dx => d.dx = *v,
                quadflat_engine::ident::DragParam::Dy => d.dy = *v,
                quadflat_engine::ident::DragParam::Dz => d.dz = *v,
                quadflat_engine::ident::DragParam::KH => d.k_h = *v,
            }
        }
        c.controller.drag_compensation = true;
        self.try_scenario(c)
    }
}
