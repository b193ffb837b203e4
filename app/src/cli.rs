//! The headless command line (the scripting contract of DESIGN.md).
//!
//! `run` and `identify` print one line of JSON on stdout. Errors go to stderr, name the
//! field or argument and what is wrong, exit non-zero and leave no output file.

use crate::csv::{
    EULER_RUN_COLUMNS, RUN_COLUMNS, euler_run_row, leg_run_columns, leg_run_row, run_row, write_atomic,
    write_euler_reference, write_header, write_leg_reference, write_reference,
};
use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use quadflat_engine::control::nguyen::proposition1;
use quadflat_engine::ident::{DragParam, IdentOptions, identify_drag};
use quadflat_engine::scenario::{self, Scenario, Setup, overrides, presets};
use quadflat_engine::sim::EulerSim;
use quadflat_engine::sim::{ExitStatus, RigidSim};
use std::io::Write;
use std::path::PathBuf;

/// Exit code of a run that diverged (its CSV up to the divergence is still written).
pub const EXIT_DIVERGED: i32 = 3;
/// Exit code for bad input.
pub const EXIT_ERROR: i32 = 1;
/// Exit code for a malformed command line.
pub const EXIT_USAGE: i32 = 2;

#[derive(Parser, Debug)]
#[command(name = "quadflat", version, about = "Differential-flatness playground for quadrotors", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Open the playground window (the default with no subcommand).
    Gui {
        /// Preset to open.
        #[arg(long, default_value = "nguyen-waypoints")]
        preset: String,
        /// Save a PNG screenshot here after --frames frames, then close.
        #[arg(long)]
        screenshot: Option<PathBuf>,
        /// Frames to render before the screenshot.
        #[arg(long, default_value_t = 20)]
        frames: u32,
    },
    /// List the built-in scenarios.
    Presets,
    /// Write a preset as JSON (stdout, or --out FILE).
    ExportPreset {
        /// Preset name (see `quadflat presets`).
        name: String,
        /// Output file.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write the reference and its flatness-map feed-forward as CSV.
    Reference {
        /// Preset name or .json/.toml scenario file.
        scenario: String,
        /// Sample period, s.
        #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
        dt: f64,
        /// Override a scenario field: --set PATH=VALUE (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run the closed loop; print a JSON summary; optionally stream the log as CSV.
    Run {
        /// Preset name or .json/.toml scenario file.
        scenario: String,
        /// Override a scenario field: --set PATH=VALUE (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Output CSV file (sampled at sim.log_hz).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Plan a waypoint path and write the B-spline as JSON.
    Plan {
        /// Preset name or .json/.toml scenario file.
        scenario: String,
        /// Override a scenario field: --set PATH=VALUE (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Output JSON file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Identify the drag coefficients by Nelder–Mead over closed-loop runs, from zero.
    Identify {
        /// Preset name or .json/.toml scenario file.
        scenario: String,
        /// Override a scenario field: --set PATH=VALUE (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Coefficients to identify, comma separated: dx, dy, dz, k_h.
        #[arg(long, default_value = "dx,dy", value_delimiter = ',')]
        params: Vec<String>,
        /// Largest number of closed-loop runs.
        #[arg(long, default_value_t = 150)]
        max_runs: usize,
        /// Print one progress line per run on stderr.
        #[arg(long)]
        progress: bool,
    },
}

/// Runs the CLI with `args` (including the program name), writing to `out` and `err`.
/// Returns the process exit code.
pub fn run(args: Vec<String>, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let text = e.render().to_string();
            return if e.use_stderr() {
                let _ = write!(err, "{text}");
                EXIT_USAGE
            } else {
                let _ = write!(out, "{text}");
                0
            };
        }
    };
    match dispatch(cli, out, err) {
        Ok(code) => code,
        Err(e) => {
            let _ = writeln!(err, "error: {e:#}");
            EXIT_ERROR
        }
    }
}

fn load(spec: &str, sets: &[String]) -> anyhow::Result<(Scenario, Setup)> {
    let mut sc = scenario::load(spec)?;
    for s in sets {
        sc = overrides::apply_assignment(&sc, s)?;
    }
    let setup = sc.validate().with_context(|| format!("scenario `{spec}`"))?;
    Ok((sc, setup))
}

/// A finished closed-loop run.
#[derive(Debug)]
pub struct Flight {
    /// How it ended.
    pub status: ExitStatus,
    /// Physics steps.
    pub steps: u64,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Tracking metrics.
    pub metrics: quadflat_engine::sim::Metrics,
    /// Model-specific summary fields.
    pub extra: serde_json::Value,
    /// Warnings for the user (Proposition 1 violations).
    pub warnings: Vec<String>,
}

/// Flies a validated scenario, streaming its CSV to `file` when given (atomically).
pub fn fly(setup: Setup, file: Option<&PathBuf>) -> anyhow::Result<Flight> {
    match file {
        None => fly_into(setup, None),
        Some(path) => write_atomic(path, |w| fly_into(setup, Some(w))),
    }
}

/// Flies a validated scenario, writing its CSV (header and rows) into `out` when given:
/// the same bytes as `quadflat run --out` (the playground's export uses it).
pub fn fly_into(setup: Setup, mut out: Option<&mut dyn Write>) -> anyhow::Result<Flight> {
    Ok(match setup {
        Setup::Rigid(rigid) => {
            let mut sim = RigidSim::new(rigid);
            let status = stream(&mut out, RUN_COLUMNS, |sink| sim.run(|s| sink(&|w| run_row(w, s))))?;
            let extra = serde_json::json!({ "saturation_fraction": sim.saturation_fraction() });
            Flight {
                status,
                steps: sim.steps(),
                sim_time: sim.time(),
                metrics: sim.metrics(),
                extra,
                warnings: Vec::new(),
            }
        }
        Setup::Euler(euler) => {
            let mut warnings = Vec::new();
            let mut notes = Vec::new();
            for (name, g) in [("torque", &euler.controller.torque), ("attitude", &euler.controller.attitude)] {
                let (bad, note) = proposition1(name, g);
                warnings.extend(bad);
                notes.extend(note);
            }
            let strategy = serde_json::to_value(euler.controller.strategy)?;
            let mut sim = EulerSim::new(euler);
            let status = stream(&mut out, EULER_RUN_COLUMNS, |sink| sim.run(|s| sink(&|w| euler_run_row(w, s))))?;
            let extra = serde_json::json!({
                "strategy": strategy,
                "proposition1_violations": warnings,
                "proposition1_notes": notes,
            });
            Flight { status, steps: sim.steps(), sim_time: sim.time(), metrics: sim.metrics(), extra, warnings }
        }
        Setup::Leg(leg) => fly_leg(&leg, &mut out)?,
    })
}

/// A spring-leg run. Metrics: for a stance, the body's distance from the planned stance at
/// each logged sample; for hopping, the foot's distance from its foothold at each touchdown.
fn fly_leg(leg: &quadflat_engine::sim::hopping::LegSetup, out: &mut Option<&mut dyn Write>) -> anyhow::Result<Flight> {
    use quadflat_engine::sim::ErrorStats;
    use quadflat_engine::sim::hopping::{HopEvent, LegTask, run_leg};
    let mut stats = ErrorStats::default();
    let log_dt = leg.dt * leg.log_every as f64;
    let mut last_t = 0.0;
    let columns = leg_run_columns(leg.vehicle.is_some());
    let outcome = stream(out, &columns, |sink| {
        run_leg(leg, |s| {
            last_t = s.state.t;
            if let (LegTask::Stance { .. }, Some(_)) = (&leg.task, s.since_touchdown) {
                stats.push((s.state.pos - s.reference).norm(), log_dt);
            }
            sink(&|w| leg_run_row(w, s));
        })
    })?;
    if let LegTask::Hopping { params, .. } = &leg.task {
        let mut i = 0;
        for e in &outcome.events {
            if let HopEvent::Touchdown { foot, .. } = e {
                let f = params.footholds.get(i).or(params.footholds.last()).copied().unwrap_or([0.0, 0.0]);
                stats.push((foot[0] - f[0]).hypot(foot[1] - f[1]), 1.0);
                i += 1;
            }
        }
    }
    let touchdowns = outcome.events.iter().filter(|e| matches!(e, HopEvent::Touchdown { .. })).count();
    let extra = serde_json::json!({
        "hops": outcome.hops,
        "touchdowns": touchdowns,
        "min_body_height_m": outcome.min_body_height,
        "max_friction_ratio": outcome.max_friction_ratio,
        "max_stance_error_m": outcome.max_stance_error,
        "body": if leg.vehicle.is_some() { "rigid" } else { "point_mass" },
        "plan_failures": outcome.plan_failures.iter().map(|f| serde_json::json!({"t": f.t, "foothold": f.foothold, "why": f.why})).collect::<Vec<_>>(),
        "events": outcome.events,
    });
    let warnings =
        outcome.plan_failures.iter().map(|f| format!("t = {:.4} s, foothold {}: {}", f.t, f.foothold, f.why)).collect();
    Ok(Flight {
        status: outcome.status(),
        steps: outcome.steps as u64,
        sim_time: last_t,
        metrics: stats.metrics(),
        extra,
        warnings,
    })
}

type RowWriter<'a> = &'a dyn Fn(&mut dyn Write) -> std::io::Result<()>;

/// Runs `body` with a sink for rows: into `out` (after a header) or nowhere.
fn stream<T>(
    out: &mut Option<&mut dyn Write>,
    columns: &[&str],
    body: impl FnOnce(&mut dyn FnMut(RowWriter<'_>)) -> T,
) -> anyhow::Result<T> {
    match out {
        None => Ok(body(&mut |_row| {})),
        Some(w) => {
            write_header(*w, columns)?;
            let mut io_err = None;
            let value = body(&mut |row| {
                if io_err.is_none() {
                    io_err = row(*w).err();
                }
            });
            match io_err {
                Some(e) => Err(e.into()),
                None => Ok(value),
            }
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn open_window(launch: crate::gui::LaunchOptions) -> anyhow::Result<()> {
    crate::gui::run_native(launch)
        .map_err(|e| anyhow::anyhow!("cannot open the playground window: {e} (the subcommands work without a display)"))
}

#[cfg(target_arch = "wasm32")]
fn open_window(launch: crate::gui::LaunchOptions) -> anyhow::Result<()> {
    bail!("the browser starts the playground through the `web` crate, not `gui` ({launch:?})")
}

fn dispatch(cli: Cli, out: &mut dyn Write, err: &mut dyn Write) -> anyhow::Result<i32> {
    let command =
        cli.command.unwrap_or(Command::Gui { preset: "nguyen-waypoints".into(), screenshot: None, frames: 20 });
    match command {
        Command::Gui { preset, screenshot, frames } => {
            presets::get(&preset)?;
            if let Some(p) = &screenshot {
                let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
                if !dir.is_dir() {
                    bail!("invalid `--screenshot`: directory `{}` does not exist", dir.display());
                }
            }
            let launch = crate::gui::LaunchOptions { preset, screenshot: screenshot.clone(), frames };
            open_window(launch)?;
            if let Some(p) = screenshot.filter(|p| !p.is_file()) {
                bail!("the window closed before the screenshot `{}` was saved", p.display());
            }
            Ok(0)
        }
        Command::Presets => {
            for p in presets::PRESETS {
                writeln!(out, "{:<28} {}", p.name, p.summary)?;
            }
            Ok(0)
        }
        Command::ExportPreset { name, out: file } => {
            let sc = presets::get(&name)?;
            let json = sc.to_json();
            match file {
                Some(path) => write_atomic(&path, |w| Ok(writeln!(w, "{json}")?))?,
                None => writeln!(out, "{json}")?,
            }
            Ok(0)
        }
        Command::Reference { scenario, dt, set, out: file } => {
            if !dt.is_finite() || dt <= 0.0 {
                bail!("invalid `--dt`: must be a positive number of seconds, got {dt}");
            }
            let (_, setup) = load(&scenario, &set)?;
            if setup.trajectory().duration() / dt > 1e8 {
                bail!("invalid `--dt`: {dt} s gives more than 10⁸ rows");
            }
            match &setup {
                Setup::Rigid(r) => write_atomic(&file, |w| Ok(write_reference(w, r, dt)?))?,
                Setup::Euler(e) => write_atomic(&file, |w| Ok(write_euler_reference(w, e, dt)?))?,
                Setup::Leg(l) => write_atomic(&file, |w| write_leg_reference(w, l, dt))?,
            };
            Ok(0)
        }
        Command::Run { scenario, set, out: file } => {
            let (sc, setup) = load(&scenario, &set)?;
            let started = std::time::Instant::now();
            let Flight { status, steps, sim_time, metrics, extra, warnings } = fly(setup, file.as_ref())?;
            for w in &warnings {
                writeln!(err, "warning: {w}")?;
            }
            let wall_s = started.elapsed().as_secs_f64();
            let mut summary = serde_json::json!({
                "scenario": sc.name,
                "status": status.name(),
                "rmse_m": metrics.rmse_m,
                "max_error_m": metrics.max_error_m,
                "std_error_m": metrics.std_error_m,
                "iae_m_s": metrics.iae_m_s,
                "steps": steps,
                "sim_time_s": sim_time,
                "wall_s": wall_s,
            });
            if let (Some(obj), serde_json::Value::Object(more)) = (summary.as_object_mut(), extra) {
                obj.extend(more);
            }
            if let ExitStatus::Diverged { t, cause } = status {
                summary["diverged_at_s"] = serde_json::json!(t);
                summary["cause"] = serde_json::to_value(cause)?;
            }
            writeln!(out, "{summary}")?;
            Ok(if matches!(status, ExitStatus::Completed) { 0 } else { EXIT_DIVERGED })
        }
        Command::Plan { scenario, set, out: file } => {
            let mut sc = scenario::load(&scenario)?;
            for s in &set {
                sc = overrides::apply_assignment(&sc, s)?;
            }
            let Some(req) = sc.plan_request()? else {
                bail!(
                    "scenario `{scenario}` has an analytic path, not waypoints: `plan` needs trajectory.path.kind = \"waypoints\""
                );
            };
            let started = std::time::Instant::now();
            let plan = quadflat_engine::traj::planner::plan(&req)
                .map_err(|e| anyhow::anyhow!("invalid `trajectory.path`: {e}"))?;
            let solve_time_s = started.elapsed().as_secs_f64();
            let pos = &plan.trajectory.position;
            let json = serde_json::json!({
                "scenario": sc.name,
                "degree": pos.degree,
                "knots": pos.knots,
                "control_points": pos.control_points,
                "waypoints": req.waypoints,
                "cost": plan.cost,
                "cost_kind": req.cost,
                "solver": plan.solver,
                "status": "solved",
                "iterations": plan.iterations,
                "max_waypoint_error_m": plan.max_waypoint_error,
                "solve_time_s": solve_time_s,
                "z4": { "knots": plan.trajectory.z4.knots, "control_points": plan.trajectory.z4.control_points.iter().map(|c| c[0]).collect::<Vec<_>>() },
            });
            let text = serde_json::to_string_pretty(&json)?;
            write_atomic(&file, |w| Ok(writeln!(w, "{text}")?))?;
            Ok(0)
        }
        Command::Identify { scenario, set, params, max_runs, progress } => {
            let mut parsed = Vec::new();
            for p in &params {
                let Some(dp) = DragParam::parse(p.trim()) else {
                    bail!("invalid `--params`: unknown coefficient `{p}` (choose from dx, dy, dz, k_h)");
                };
                if parsed.contains(&dp) {
                    bail!("invalid `--params`: `{p}` given twice");
                }
                parsed.push(dp);
            }
            if parsed.is_empty() {
                bail!("invalid `--params`: name at least one of dx, dy, dz, k_h");
            }
            if max_runs < parsed.len() + 1 {
                bail!("invalid `--max-runs`: needs at least {} runs for the initial simplex", parsed.len() + 1);
            }
            let (sc, setup) = load(&scenario, &set)?;
            let rigid = setup.rigid().context("identify")?;
            let opts = IdentOptions { params: parsed, max_runs, ..IdentOptions::default() };
            let res = identify_drag(rigid, &opts, |p| {
                if progress {
                    let _ = writeln!(
                        err,
                        "run {}/{}: best rmse {:.5} m at {:?}",
                        p.runs, p.max_runs, p.best_rmse_m, p.best
                    );
                }
                true
            });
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
            summary.insert(
                "true".into(),
                serde_json::json!({"dx": truth.dx, "dy": truth.dy, "dz": truth.dz, "k_h": truth.k_h}),
            );
            writeln!(out, "{}", serde_json::Value::Object(summary))?;
            Ok(0)
        }
    }
}
