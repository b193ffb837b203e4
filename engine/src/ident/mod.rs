//! Parameter identification (Faessler 2018, Sec. VI): Nelder–Mead over drag coefficients,
//! with the tracking RMSE E_a of repeated closed-loop runs as cost.

pub mod bootstrap;
pub mod from_log;
pub mod nelder_mead;
pub mod predict;

pub use nelder_mead::{NelderMead, NelderMeadOptions, NelderMeadResult, nelder_mead};

use crate::math::Real;
use crate::sim::ExitStatus;
use crate::sim::rigid::{RigidSetup, RigidSim};

/// A coefficient of the controller's drag model that identification may vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DragParam {
    /// d_x, 1/s.
    Dx,
    /// d_y, 1/s.
    Dy,
    /// d_z, 1/s.
    Dz,
    /// k_h, 1/m.
    KH,
}

impl DragParam {
    /// The name used in reports (`dx`, `dy`, `dz`, `k_h`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Dx => "dx",
            Self::Dy => "dy",
            Self::Dz => "dz",
            Self::KH => "k_h",
        }
    }

    /// Parses a name as written by [`DragParam::name`].
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "dx" => Some(Self::Dx),
            "dy" => Some(Self::Dy),
            "dz" => Some(Self::Dz),
            "k_h" | "kh" => Some(Self::KH),
            _ => None,
        }
    }
}

/// Options of [`identify_drag`].
#[derive(Clone, Debug, PartialEq)]
pub struct IdentOptions {
    /// Coefficients to identify (paper: d_x, d_y).
    pub params: Vec<DragParam>,
    /// Initial simplex edge for d_x, d_y, d_z (1/s); k_h uses a tenth of it (1/m).
    pub initial_step: Real,
    /// Largest number of closed-loop runs.
    pub max_runs: usize,
    /// Stop when every simplex vertex is within this of the best one (in coefficient units).
    pub x_tol: Real,
}

impl Default for IdentOptions {
    fn default() -> Self {
        Self { params: vec![DragParam::Dx, DragParam::Dy], initial_step: 0.25, max_runs: 150, x_tol: 2e-3 }
    }
}

impl IdentOptions {
    /// The default options with the coefficients named in `params` (dx, dy, dz, k_h, each
    /// once, at least one) and at most `max_runs` runs (at least one more than the
    /// coefficients, for the initial simplex): the one check of the command line's and
    /// Python's arguments. `names` are the two arguments as the caller spells them (e.g.
    /// `("--params", "--max-runs")`), for the message.
    pub fn from_names<S: AsRef<str>>(params: &[S], max_runs: usize, names: (&str, &str)) -> Result<Self, String> {
        let (p_name, runs_name) = names;
        let mut parsed = Vec::new();
        for p in params {
            let p = p.as_ref();
            let dp = DragParam::parse(p.trim()).ok_or_else(|| {
                format!("invalid `{p_name}`: unknown coefficient `{p}` (choose from dx, dy, dz, k_h)")
            })?;
            if parsed.contains(&dp) {
                return Err(format!("invalid `{p_name}`: `{p}` given twice"));
            }
            parsed.push(dp);
        }
        if parsed.is_empty() {
            return Err(format!("invalid `{p_name}`: name at least one of dx, dy, dz, k_h"));
        }
        if max_runs < parsed.len() + 1 {
            return Err(format!(
                "invalid `{runs_name}`: needs at least {} runs for the initial simplex",
                parsed.len() + 1
            ));
        }
        Ok(Self { params: parsed, max_runs, ..Self::default() })
    }
}

/// Progress report after each closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentProgress {
    /// Runs so far.
    pub runs: usize,
    /// Largest number of runs.
    pub max_runs: usize,
    /// Best coefficients so far, in the order of [`IdentOptions::params`].
    pub best: Vec<Real>,
    /// Best cost so far (E_a, m).
    pub best_rmse_m: Real,
}

/// Result of an identification.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentResult {
    /// Identified coefficients, paired with their names.
    pub values: Vec<(DragParam, Real)>,
    /// Nelder–Mead iterations.
    pub iterations: usize,
    /// Closed-loop runs.
    pub runs: usize,
    /// E_a at the identified values, m.
    pub rmse_m: Real,
    /// True when the simplex shrank below the tolerance before the run budget.
    pub converged: bool,
    /// True when the progress callback asked to stop.
    pub cancelled: bool,
}

/// Cost of a diverged run: larger than any tracking error a completed run reaches.
const DIVERGED_COST: Real = 1e3;

/// A drag identification advanced one closed-loop run at a time, so a caller without
/// threads (the browser) can spread it over frames; [`identify_drag`] loops over it.
#[derive(Clone, Debug)]
pub struct DragIdentification {
    setup: RigidSetup,
    opts: IdentOptions,
    search: NelderMead,
    best: (Real, Vec<Real>),
    cancelled: bool,
}

impl DragIdentification {
    /// Identification of `opts.params` on `setup`, from zero; an error naming the model when
    /// the scenario does not fly the rigid body with rotor drag.
    pub fn new(setup: &crate::scenario::Setup, opts: &IdentOptions) -> Result<Self, crate::scenario::ScenarioError> {
        let setup = setup.rigid()?;
        let steps: Vec<Real> = opts
            .params
            .iter()
            .map(|p| if *p == DragParam::KH { 0.1 * opts.initial_step } else { opts.initial_step })
            .collect();
        let search = NelderMead::new(
            &vec![0.0; opts.params.len()],
            &NelderMeadOptions { initial_step: steps, x_tol: opts.x_tol, max_evals: opts.max_runs },
        );
        Ok(Self {
            setup: setup.clone(),
            opts: opts.clone(),
            search,
            best: (Real::INFINITY, vec![0.0; opts.params.len()]),
            cancelled: false,
        })
    }

    /// Flies one closed-loop run and returns the progress after it, or `None` when the
    /// search has converged, spent its runs or was cancelled.
    pub fn step(&mut self) -> Option<IdentProgress> {
        if self.cancelled {
            return None;
        }
        let x = self.search.ask()?.to_vec();
        let (rmse, penalty) = evaluate(&self.setup, &self.opts.params, &x);
        let c = rmse + penalty;
        if c < self.best.0 {
            self.best = (c, x);
        }
        self.search.tell(c);
        Some(self.progress())
    }

    /// Progress so far.
    pub fn progress(&self) -> IdentProgress {
        IdentProgress {
            runs: self.search.evaluations(),
            max_runs: self.opts.max_runs,
            best: self.best.1.clone(),
            best_rmse_m: self.best.0,
        }
    }

    /// Stops the search; [`Self::result`] then reports the best point so far.
    pub fn cancel(&mut self) {
        self.cancelled = true;
    }

    /// True once [`Self::step`] has nothing left to do.
    pub fn is_finished(&self) -> bool {
        self.cancelled || self.search.ask().is_none()
    }

    /// The identified coefficients (negative ones clamped to zero).
    pub fn result(&self) -> IdentResult {
        let nm = self.search.result();
        let x: Vec<Real> = nm.x.iter().map(|v| v.max(0.0)).collect();
        IdentResult {
            values: self.opts.params.iter().copied().zip(x.iter().copied()).collect(),
            iterations: nm.iterations,
            runs: nm.evaluations,
            rmse_m: nm.fx,
            converged: nm.converged,
            cancelled: self.cancelled,
        }
    }
}

/// Identifies the controller's drag coefficients from zero by Nelder–Mead, each cost
/// evaluation a whole closed-loop run of `setup` with drag compensation on. Negative
/// coefficients are evaluated at zero with a quadratic penalty. `progress` is called after
/// every run; returning `false` cancels. An error names the model when the scenario does
/// not fly the rigid body with rotor drag.
pub fn identify_drag(
    setup: &crate::scenario::Setup,
    opts: &IdentOptions,
    mut progress: impl FnMut(&IdentProgress) -> bool,
) -> Result<IdentResult, crate::scenario::ScenarioError> {
    let mut job = DragIdentification::new(setup, opts)?;
    while let Some(p) = job.step() {
        if !progress(&p) {
            job.cancel();
        }
    }
    Ok(job.result())
}

/// E_a of one closed-loop run with the controller's coefficients set to `x` (clamped at
/// zero), and the penalty for negative entries.
pub fn evaluate(setup: &RigidSetup, params: &[DragParam], x: &[Real]) -> (Real, Real) {
    let mut s = setup.clone();
    let mut penalty = 0.0;
    for (p, &v) in params.iter().zip(x) {
        if v < 0.0 {
            penalty += 10.0 * v * v;
        }
        let v = v.max(0.0);
        let m = &mut s.controller.model;
        match p {
            DragParam::Dx => m.drag.x = v,
            DragParam::Dy => m.drag.y = v,
            DragParam::Dz => m.drag.z = v,
            DragParam::KH => m.k_h = v,
        }
    }
    let mut sim = RigidSim::new(s);
    let status = sim.run(|_| {});
    let rmse = sim.metrics().rmse_m;
    match status {
        ExitStatus::Completed => (rmse, penalty),
        ExitStatus::Diverged { .. } | ExitStatus::Collided { .. } => (DIVERGED_COST + rmse, penalty),
    }
}

/// The summary `quadflat identify` prints for `res` on scenario `sc`: the identified
/// coefficients, iterations, runs, the final `rmse_m`, `converged`, the true values and,
/// with per-rotor drag, the true drag model.
pub fn summary(sc: &crate::scenario::Scenario, res: &IdentResult) -> serde_json::Map<String, serde_json::Value> {
    let mut summary = serde_json::Map::new();
    summary.insert("scenario".into(), sc.name.clone().into());
    for (p, v) in &res.values {
        summary.insert(p.name().into(), (*v).into());
    }
    summary.insert("iterations".into(), res.iterations.into());
    summary.insert("runs".into(), res.runs.into());
    summary.insert("rmse_m".into(), res.rmse_m.into());
    summary.insert("converged".into(), res.converged.into());
    let truth = &sc.vehicle.drag;
    summary
        .insert("true".into(), serde_json::json!({"dx": truth.dx, "dy": truth.dy, "dz": truth.dz, "k_h": truth.k_h}));
    // With per-rotor drag the plant's dx, dy hold at hover only: say so.
    if !sc.vehicle.drag_model.is_constant() {
        summary.insert(
            "true_drag_model".into(),
            serde_json::to_value(sc.vehicle.drag_model).unwrap_or(serde_json::Value::Null),
        );
    }
    summary
}

#[cfg(test)]
mod option_tests {
    use super::*;

    /// The one check of `--params` / `--max-runs` (and Python's `params` / `max_runs`).
    #[test]
    fn options_from_names_accept_each_coefficient_once_and_enough_runs() {
        let names = ("--params", "--max-runs");
        let o = IdentOptions::from_names(&["dx", " k_h", "dz"], 4, names).unwrap();
        assert_eq!(o.params, [DragParam::Dx, DragParam::KH, DragParam::Dz]);
        assert_eq!((o.max_runs, o.initial_step), (4, IdentOptions::default().initial_step));
        for (params, runs, want) in [
            (vec!["dq"], 10, "invalid `--params`: unknown coefficient `dq`"),
            (vec!["dx", "dx"], 10, "invalid `--params`: `dx` given twice"),
            (vec![], 10, "invalid `--params`: name at least one"),
            (vec!["dx", "dy"], 2, "invalid `--max-runs`: needs at least 3 runs"),
        ] {
            let e = IdentOptions::from_names(&params, runs, names).unwrap_err();
            assert!(e.starts_with(want), "{params:?}, {runs}: {e}");
        }
        let e = IdentOptions::from_names(&["x"], 5, ("params", "max_runs")).unwrap_err();
        assert!(e.starts_with("invalid `params`"), "{e}");
    }
}
