//! The playground's model, independent of any window: the scenario being edited, its plan,
//! the closed-loop run and a pinned run to compare with, and the edits a person makes —
//! drag a waypoint, change its time, add or delete one, move a slider. Every edit replans
//! and reruns at once; an edit the engine refuses leaves the last valid state in place and
//! says why. The GUI draws this model; tests drive it directly.

use quadflat_engine::flat::euler::rotation;
use quadflat_engine::math::{Real, Vec3, euler_from_quat, quat_from_matrix};
use quadflat_engine::scenario::{PathSpec, Scenario, Setup, YawSpec, overrides, presets};
use quadflat_engine::sim::{EulerSim, ExitStatus, Metrics, RigidSim};
use quadflat_engine::traj::planner::Waypoint;

/// A run sampled for plotting and playback (one entry per logged sample).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Time, s.
    pub t: Vec<Real>,
    /// Position, m.
    pub pos: Vec<[Real; 3]>,
    /// Reference position, m.
    pub pos_ref: Vec<[Real; 3]>,
    /// Attitude quaternion (w, x, y, z), body → world.
    pub att: Vec<[Real; 4]>,
    /// Reference attitude from the flatness map (the ghost).
    pub att_ref: Vec<[Real; 4]>,
    /// Roll, pitch, yaw (ZYX), rad.
    pub euler: Vec<[Real; 3]>,
    /// Reference roll, pitch, yaw, rad.
    pub euler_ref: Vec<[Real; 3]>,
    /// Commanded collective thrust, N.
    pub thrust_n: Vec<Real>,
    /// Body rates, rad/s.
    pub rates: Vec<[Real; 3]>,
    /// Commanded torques, N·m.
    pub torque: Vec<[Real; 3]>,
    /// Rotor speeds, rad/s.
    pub rotor_speeds: Vec<[Real; 4]>,
    /// ‖p − p_ref‖, m.
    pub error_m: Vec<Real>,
    /// Wind, m/s.
    pub wind: Vec<[Real; 3]>,
    /// Spring leg only: the foot, m (empty for the other models).
    pub foot: Vec<[Real; 3]>,
    /// Spring leg only: in stance.
    pub stance: Vec<bool>,
    /// Spring leg only: ground reaction force, N.
    pub ground_reaction: Vec<[Real; 3]>,
}

/// One closed-loop run and its summary.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutcome {
    /// The samples.
    pub trace: Trace,
    /// RMSE, max, σ, IAE.
    pub metrics: Metrics,
    /// How it ended.
    pub status: ExitStatus,
    /// Rotor speed limits (min, max), rad/s.
    pub rotor_limits: (Real, Real),
    /// Reference samples where the rotors would leave their limits: (t, feasible).
    pub feasibility: Vec<(Real, bool)>,
    /// Spring leg: stances that could not be planned, (touchdown time s, touchdown index,
    /// why); they are flown on the bias thrust alone.
    pub stance_failures: Vec<(Real, usize, String)>,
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
    plan: Option<PlanView>,
    run: RunOutcome,
    compare: Option<(String, RunOutcome)>,
    message: Option<String>,
    revision: u64,
    last_evaluation_s: Option<Real>,
}

fn q4(q: &quadflat_engine::math::Quat) -> [Real; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Validates, plans and flies `scenario`.
pub fn evaluate(scenario: &Scenario) -> Result<(Option<PlanView>, RunOutcome), String> {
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
    let mut trace = Trace::default();
    let mut stance_failures = Vec::new();
    let (status, metrics) = match setup {
        Setup::Rigid(r) => {
            let mass = r.plant.params.mass;
            let mut sim = RigidSim::new(r);
            let status = sim.run(|s| {
                let x = &s.state;
                trace.t.push(s.t);
                trace.pos.push(x.pos.into());
                trace.pos_ref.push(s.reference.pos.into());
                trace.att.push(q4(&x.att));
                trace.att_ref.push(q4(&s.command.reference.att));
                trace.euler.push(euler_from_quat(&x.att).into());
                trace.euler_ref.push(euler_from_quat(&s.command.reference.att).into());
                trace.thrust_n.push(s.command.thrust_cmd * mass);
                trace.rates.push(x.rates.into());
                trace.torque.push(s.torque_cmd.into());
                trace.rotor_speeds.push(x.rotor_speeds.into());
                trace.error_m.push((x.pos - s.reference.pos).norm());
                trace.wind.push([0.0; 3]);
            });
            (status, sim.metrics())
        }
        Setup::Euler(e) => {
            let mut sim = EulerSim::new(e);
            let status = sim.run(|s| {
                let x = &s.state;
                let att = quat_from_matrix(&rotation(&x.eta));
                let eta_ref = s.flat.map_or(Vec3::new(0.0, 0.0, s.reference.yaw), |f| f.eta);
                trace.t.push(s.t);
                trace.pos.push(x.pos.into());
                trace.pos_ref.push(s.reference.pos.into());
                trace.att.push(q4(&att));
                trace.att_ref.push(q4(&quat_from_matrix(&rotation(&eta_ref))));
                trace.euler.push(x.eta.into());
                trace.euler_ref.push(eta_ref.into());
                trace.thrust_n.push(s.command.thrust_n);
                trace.rates.push(x.rates.into());
                trace.torque.push(s.command.torque.into());
                trace.rotor_speeds.push(s.rotor_speeds.into());
                trace.error_m.push((x.pos - s.reference.pos).norm());
                trace.wind.push(s.wind.into());
            });
            (status, sim.metrics())
        }
        Setup::Leg(l) => leg_trace(&l, &mut trace, &mut stance_failures),
    };
    Ok((plan, RunOutcome { trace, metrics, status, rotor_limits, feasibility, stance_failures }))
}

/// Flies a spring-leg setup into `trace`: the full vehicle's attitude, rates and rotors, or
/// for the point mass the thrust force's direction (heading 0) with all four rotors alike;
/// error against the planned stance, or none when hopping.
fn leg_trace(
    l: &quadflat_engine::sim::hopping::LegSetup,
    trace: &mut Trace,
    failures: &mut Vec<(Real, usize, String)>,
) -> (ExitStatus, Metrics) {
    use quadflat_engine::flat::spring_leg::stance_map;
    use quadflat_engine::math::Quat;
    use quadflat_engine::sim::ErrorStats;
    use quadflat_engine::sim::hopping::{LegTask, Phase, run_leg};
    let att_of = |f: &Vec3| Quat::rotation_between(&Vec3::z(), f).unwrap_or_else(Quat::identity);
    let mut stats = ErrorStats::default();
    let log_dt = l.dt * l.log_every as Real;
    let out = run_leg(l, |s| {
        let st = &s.state;
        let stance = st.phase == Phase::Stance;
        let (att, att_ref, rates, rotors) = match &s.vehicle {
            Some(v) => (v.att, v.att_des, v.rates.into(), v.rotor_speeds.into()),
            None => {
                let f_ref = match (&l.task, s.since_touchdown) {
                    (LegTask::Stance { plan, .. }, Some(tau)) => {
                        stance_map(&l.leg, &plan.eval(tau), 0.0, false).thrust_force
                    }
                    _ => s.thrust,
                };
                (att_of(&s.thrust), att_of(&f_ref), [0.0; 3], [l.rotor_speed_for(s.thrust.norm()); 4])
            }
        };
        let e = (st.pos - s.reference).norm();
        if stance {
            stats.push(e, log_dt);
        }
        trace.t.push(st.t);
        trace.pos.push(st.pos.into());
        trace.pos_ref.push(s.reference.into());
        trace.att.push(q4(&att));
        trace.att_ref.push(q4(&att_ref));
        trace.euler.push(euler_from_quat(&att).into());
        trace.euler_ref.push(euler_from_quat(&att_ref).into());
        trace.thrust_n.push(s.thrust.norm());
        trace.rates.push(rates);
        trace.torque.push([0.0; 3]);
        trace.rotor_speeds.push(rotors);
        trace.error_m.push(e);
        trace.wind.push([0.0; 3]);
        trace.foot.push(st.foot.into());
        trace.stance.push(stance);
        trace.ground_reaction.push(s.ground_reaction.into());
    });
    for f in &out.plan_failures {
        failures.push((f.t, f.foothold, f.why.clone()));
    }
    (out.status(), stats.metrics())
}

impl Playground {
    /// A playground on `scenario`; an error when it cannot be flown.
    pub fn new(scenario: Scenario) -> Result<Self, String> {
        let (plan, run) = evaluate(&scenario)?;
        Ok(Self { scenario, plan, run, compare: None, message: None, revision: 0, last_evaluation_s: None })
    }

    /// A playground on the preset `name`.
    pub fn from_preset(name: &str) -> Result<Self, String> {
        Self::new(presets::get(name).map_err(|e| e.to_string())?)
    }

    /// The scenario as last accepted.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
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
            Ok((plan, run)) => {
                self.scenario = candidate;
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
