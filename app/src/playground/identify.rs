//! Drag identification in the playground: a few closed-loop runs per frame, and the
//! coefficients found put into the controller.

use quadflat_engine::math::Real;
use quadflat_engine::scenario::Scenario;

/// A drag identification (Faessler Sec. VI) the UI advances a few closed-loop runs per
/// frame, with progress and cancellation. No thread: the same code runs in the browser.
#[derive(Clone, Debug)]
pub struct Identification {
    job: quadflat_engine::ident::DragIdentification,
}

impl Identification {
    /// Starts identifying `params` on `scenario` (rigid-drag model only), at most
    /// `max_runs` closed-loop runs, from zero drag.
    pub fn start(
        scenario: &Scenario,
        params: Vec<quadflat_engine::ident::DragParam>,
        max_runs: usize,
    ) -> Result<Self, String> {
        let setup = scenario.validate().map_err(|e| e.to_string())?;
        if params.is_empty() || max_runs < params.len() + 1 {
            return Err(format!("identification needs at least one coefficient and {} runs", params.len() + 1));
        }
        let opts = quadflat_engine::ident::IdentOptions { params, max_runs, ..Default::default() };
        let job = quadflat_engine::ident::DragIdentification::new(&setup, &opts).map_err(|e| e.to_string())?;
        Ok(Self { job })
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

/// `scenario` with identified coefficients in the controller's drag model and drag
/// compensation on.
pub fn with_identified(scenario: &Scenario, r: &quadflat_engine::ident::IdentResult) -> Scenario {
    let mut c = scenario.clone();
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
    c
}
