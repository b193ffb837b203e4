//! The headless command line: the scripting contract the book's *Command line* chapter (`docs/src/cli.md`) documents.
//!
//! `run` and `identify` print one line of JSON on stdout. Errors go to stderr, name the
//! field or argument and what is wrong, exit non-zero and leave no output file.

use crate::cli_args::{Cli, Command, ExportFrame, emit_text};
use crate::csv::write_atomic;
pub use crate::csv::{csv_width, fly_into, fly_into_reporting, write_reference};
use anyhow::{Context, bail};
use clap::Parser;
use quadflat_engine::ident::{IdentOptions, identify_drag};
use quadflat_engine::scenario::{Scenario, Setup, presets};
use quadflat_engine::sim::{ColumnInfo, Destination, ExitStatus, Outcome};
use std::io::Write;
use std::path::PathBuf;

/// Exit code of a run that diverged (its CSV up to the divergence is still written).
pub const EXIT_DIVERGED: i32 = 3;
/// Exit code for bad input.
pub const EXIT_ERROR: i32 = 1;
/// Exit code for a malformed command line.
pub const EXIT_USAGE: i32 = 2;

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

/// What `quadflat run --out FILE.mcap` returns: the outcome and the log's report.
type McapRun = anyhow::Result<(Outcome, serde_json::Value)>;

/// `quadflat run --out FILE.mcap` (native builds: the `mcap` crate).
#[cfg(not(target_arch = "wasm32"))]
fn mcap_run((sc, setup): (&Scenario, Setup), path: &std::path::Path, progress: &mut dyn FnMut(f64)) -> McapRun {
    let entities = crate::mcap_log::obstacle_entities(sc);
    crate::csv::write_atomic_file(path, |w| crate::mcap_log::fly_mcap(setup.vehicle(), entities, w, progress))
}

#[cfg(target_arch = "wasm32")]
fn mcap_run(_: (&Scenario, Setup), _: &std::path::Path, _: &mut dyn FnMut(f64)) -> McapRun {
    bail!("MCAP logs are written by the native command line")
}

fn load(spec: &str, sets: &[String]) -> anyhow::Result<(Scenario, Setup)> {
    let sc = load_scenario(spec)?.with_assignments(sets)?;
    let setup = sc.validate().with_context(|| format!("scenario `{spec}`"))?;
    Ok((sc, setup))
}

/// Flies a validated scenario, streaming its CSV to `file` when given (atomically).
pub fn fly(setup: Setup, file: Option<&PathBuf>) -> anyhow::Result<Outcome> {
    fly_reporting(setup, file, &mut |_| {})
}

/// [`fly`], calling `progress` with the time of every logged row.
pub fn fly_reporting(setup: Setup, file: Option<&PathBuf>, progress: &mut dyn FnMut(f64)) -> anyhow::Result<Outcome> {
    match file {
        None => fly_into_reporting(setup.vehicle(), None, progress),
        Some(path) => write_atomic(path, |w| fly_into_reporting(setup.vehicle(), Some(w), progress)),
    }
}

/// The arguments of `quadflat sweep` (see [`Command::Sweep`]).
#[derive(Debug)]
#[cfg_attr(target_arch = "wasm32", allow(dead_code, reason = "the browser refuses a sweep before reading them"))]
struct SweepArgs {
    scenario: String,
    set: Vec<String>,
    grid: Vec<String>,
    list: Option<PathBuf>,
    jobs: Option<usize>,
    lanes: usize,
    file: Option<PathBuf>,
}

/// `quadflat sweep`: the variants, flown on `jobs` threads (every core by default), the
/// table written atomically (or to `out`); progress and wall time on stderr.
#[cfg(not(target_arch = "wasm32"))]
fn sweep(args: SweepArgs, out: &mut dyn Write, err: &mut dyn Write) -> anyhow::Result<i32> {
    use quadflat_engine::sweep;
    let SweepArgs { scenario, set, grid, list, jobs, lanes, file } = args;
    let (scenario, set, grid) = (scenario.as_str(), set.as_slice(), grid.as_slice());
    let (base, _) = load(scenario, set)?;
    let variants = match (&list, grid.is_empty()) {
        (Some(_), false) => bail!("give either --grid or --list, not both"),
        (Some(path), true) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| anyhow::anyhow!("cannot read `--list {}`: {e}", path.display()))?;
            sweep::variants_from_json(&text)?
        }
        (None, _) => {
            let axes = grid.iter().map(|g| sweep::parse_axis(g)).collect::<Result<Vec<_>, _>>()?;
            sweep::cartesian(&axes)
        }
    };
    if variants.is_empty() {
        bail!("the sweep has no variants (an empty --list)");
    }
    let jobs = match jobs {
        Some(0) => bail!("invalid `--jobs 0`: at least one worker thread"),
        Some(j) => j,
        None => crate::sweep::all_cores(),
    };
    let started = std::time::Instant::now();
    if lanes == 0 {
        bail!("invalid `--lanes 0`: at least one variant at a time");
    }
    let tenth = variants.len().div_ceil(10);
    // A line each time a tenth is passed (a batch of lanes finishes several at once).
    let mut shown = 0;
    let mut progress = |done: usize, n: usize| {
        if done / tenth > shown / tenth || done == n {
            shown = done;
            let _ = writeln!(err, "sweep: {done}/{n} variants");
        }
    };
    let summaries = crate::sweep::run_all(&base, &variants, jobs, lanes, &mut progress)?;
    let text = match &file {
        Some(p) if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) => {
            format!("{}\n", serde_json::to_string_pretty(&sweep::to_json(&variants, &summaries))?)
        }
        _ => sweep::to_csv(&variants, &summaries),
    };
    match &file {
        Some(path) => write_atomic(path, |w| Ok(w.write_all(text.as_bytes())?))?,
        None => out.write_all(text.as_bytes())?,
    }
    let kernel = quadflat_engine::sim::lanes::Kernel::best().name();
    let secs = started.elapsed().as_secs_f64();
    writeln!(
        err,
        "sweep: {} variants on {jobs} threads in {secs:.3} s (up to {lanes} in lanes, {kernel})",
        variants.len()
    )?;
    Ok(0)
}

/// The browser has no worker threads for a sweep.
#[cfg(target_arch = "wasm32")]
fn sweep(_: SweepArgs, _: &mut dyn Write, _: &mut dyn Write) -> anyhow::Result<i32> {
    bail!("`sweep` runs on the command line, not in the browser")
}

/// A scenario from a preset name or a `.json` / `.toml` file path (the engine does no I/O:
/// files are read here).
pub fn load_scenario(spec: &str) -> Result<Scenario, LoadError> {
    let lower = spec.to_ascii_lowercase();
    if lower.ends_with(".json") || lower.ends_with(".toml") {
        let text = std::fs::read_to_string(spec)
            .map_err(|e| LoadError::Io { path: spec.to_string(), message: e.to_string() })?;
        let sc = if lower.ends_with(".json") { Scenario::from_json(&text) } else { Scenario::from_toml(&text) };
        sc.map_err(|e| LoadError::Scenario { source_name: spec.to_string(), error: e })
    } else {
        presets::get(spec).map_err(|e| LoadError::Scenario { source_name: spec.to_string(), error: e })
    }
}

/// Why [`load_scenario`] failed.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read `{path}`: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        message: String,
    },
    /// The text or preset is not a valid scenario.
    #[error("{source_name}: {error}")]
    Scenario {
        /// File or preset name.
        source_name: String,
        /// The error.
        error: quadflat_engine::scenario::ScenarioError,
    },
}

/// Builds the app (the preset flown once, `--tab`/`--open` checked against it) before any
/// window, then opens the window on it.
#[cfg(not(target_arch = "wasm32"))]
fn open_window(launch: crate::gui::LaunchOptions) -> anyhow::Result<()> {
    let app = launch.app().map_err(|e| {
        let asked = launch.shown != crate::gui::layout::Shown::default();
        let what = if asked { "invalid `--tab`/`--open` for" } else { "cannot open" };
        anyhow::anyhow!("{what} {}: {e}", launch.preset)
    })?;
    crate::gui::run_native(launch, app)
        .map_err(|e| anyhow::anyhow!("cannot open the playground window: {e} (the subcommands work without a display)"))
}

#[cfg(target_arch = "wasm32")]
fn open_window(launch: crate::gui::LaunchOptions) -> anyhow::Result<()> {
    bail!("the browser starts the playground through the `web` crate, not `gui` ({launch:?})")
}

fn dispatch(cli: Cli, out: &mut dyn Write, err: &mut dyn Write) -> anyhow::Result<i32> {
    let command = cli.command.unwrap_or(Command::Gui {
        preset: "nguyen-waypoints".into(),
        screenshot: None,
        frames: 20,
        no_inspector: false,
        tab: None,
        open: Vec::new(),
    });
    match command {
        Command::Gui { preset, screenshot, frames, no_inspector, tab, open } => {
            presets::get(&preset)?;
            let mut shown = crate::gui::layout::Shown::default();
            for (key, value) in tab.iter().map(|t| ("tab", t)).chain(open.iter().map(|o| ("open", o))) {
                shown.set(key, value).map_err(|e| anyhow::anyhow!("invalid `--{key}`: {e}"))?;
            }
            if let Some(p) = &screenshot {
                let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
                if !dir.is_dir() {
                    bail!("invalid `--screenshot`: directory `{}` does not exist", dir.display());
                }
            }
            let launch = crate::gui::LaunchOptions {
                preset,
                screenshot: screenshot.clone(),
                frames,
                inspector: !no_inspector,
                shown,
            };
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
        Command::ExportPreset { name, out: file } => emit_text(&presets::get(&name)?.to_json()?, file, out),
        Command::Serve { port, dir } => crate::serve::serve(&dir, port, out),
        Command::Schema { out: file, markdown } => {
            use quadflat_engine::scenario::schema::{scenario_schema, schema_markdown};
            let text = if markdown {
                schema_markdown(&scenario_schema())
            } else {
                serde_json::to_string_pretty(&scenario_schema())?
            };
            emit_text(text.trim_end(), file, out)
        }
        Command::Reference { scenario, dt, set, out: file } => {
            if !dt.is_finite() || dt <= 0.0 {
                bail!("invalid `--dt`: must be a positive number of seconds, got {dt}");
            }
            let (_, setup) = load(&scenario, &set)?;
            quadflat_engine::reference::columns(setup.vehicle())?;
            write_atomic(&file, |w| write_reference(setup.vehicle(), dt, w))?;
            Ok(0)
        }
        Command::Columns { scenario, reference, derived, set } => {
            let (_, setup) = load(&scenario, &set)?;
            let columns = if reference {
                quadflat_engine::reference::columns(setup.vehicle())?
            } else {
                setup.simulate().columns()
            };
            let shown: Vec<&ColumnInfo> =
                columns.iter().filter(|c| derived || c.destination == Destination::Csv).collect();
            let width = shown.iter().map(|c| c.name.chars().count()).max().unwrap_or(0);
            let unit_width = shown.iter().map(|c| c.unit.chars().count()).max().unwrap_or(0);
            for c in shown {
                let tag = if c.destination == Destination::Derived { " (derived, not in the CSV)" } else { "" };
                let pad = |s: &str, n: usize| format!("{s}{}", " ".repeat(n.saturating_sub(s.chars().count())));
                writeln!(out, "{}  {}  {}{tag}", pad(c.name, width), pad(c.unit, unit_width), c.meaning)?;
            }
            Ok(0)
        }
        Command::Run { scenario, set, out: file, digest, progress } => {
            let (sc, setup) = load(&scenario, &set)?;
            let started = std::time::Instant::now();
            // `--progress`: a line on stderr at every tenth of the run.
            let duration = sc.sim.duration.max(f64::MIN_POSITIVE);
            let mut next = 1u32;
            // The last step lands within one physics step of the duration: a 0.1 % slack.
            let mark = move |k: u32| duration * (f64::from(k) / 10.0 - 1e-3);
            let mut report = |t: f64| {
                if progress && next <= 10 && t >= mark(next) {
                    let _ = writeln!(err, "progress: {:>3} % (t = {t:.3} of {duration:.3} s)", 10 * next);
                    while next <= 10 && t >= mark(next) {
                        next += 1;
                    }
                }
            };
            let ext = |x: &str| file.as_ref().is_some_and(|f| f.extension().is_some_and(|e| e.eq_ignore_ascii_case(x)));
            let (is_mcap, is_ulog) = (ext("mcap"), ext("ulg"));
            let mut log_report = None;
            let (outcome, sha) = if is_mcap || is_ulog {
                if digest {
                    bail!("invalid `--digest`: it hashes the run CSV; write a .csv with --out (or none) to hash it");
                }
                let path = file.as_ref().context("an --out file")?;
                let (o, r) = if is_mcap {
                    mcap_run((&sc, setup), path, &mut report)?
                } else {
                    write_atomic(path, |w| crate::ulog_log::fly_ulog(setup.vehicle(), w, &mut report))?
                };
                log_report = Some((if is_mcap { "mcap" } else { "ulog" }, r));
                (o, None)
            } else if digest {
                // The same bytes `--out` writes, hashed on their way (or without a file).
                let hashed = move |w: Option<&mut dyn Write>, report: &mut dyn FnMut(f64)| {
                    let mut tee = crate::csv::Tee::new(w);
                    let o = fly_into_reporting(setup.vehicle(), Some(&mut tee), report)?;
                    Ok::<_, anyhow::Error>((o, tee.hex()))
                };
                let (o, h) = match &file {
                    None => hashed(None, &mut report)?,
                    Some(path) => write_atomic(path, |w| hashed(Some(w), &mut report))?,
                };
                (o, Some(h))
            } else {
                (fly_reporting(setup, file.as_ref(), &mut report)?, None)
            };
            for w in &outcome.warnings {
                writeln!(err, "warning: {w}")?;
            }
            let wall_s = started.elapsed().as_secs_f64();
            let mut summary = outcome.summary();
            summary.insert("scenario".into(), sc.name.clone().into());
            summary.insert("wall_s".into(), wall_s.into());
            if let Some(h) = sha {
                summary.insert("csv_sha256".into(), h.into());
            }
            if let Some((key, r)) = log_report {
                summary.insert(key.into(), r);
            }
            writeln!(out, "{}", serde_json::Value::Object(summary))?;
            Ok(if matches!(outcome.status(), ExitStatus::Completed) { 0 } else { EXIT_DIVERGED })
        }
        Command::Export { scenario, format, rate, frame, tolerance_mm, tolerance_deg, set, out: file } => {
            use quadflat_engine::export::{Frame, crazyflie::Tolerance};
            let frame = match frame {
                ExportFrame::Enu => Frame::Enu,
                ExportFrame::Ned => Frame::Ned,
            };
            let tol = Tolerance { position: tolerance_mm * 1e-3, yaw: tolerance_deg.to_radians() };
            let format = format.with(rate, frame, tol);
            let sc = load_scenario(&scenario)?.with_assignments(&set)?;
            let (setup, plan) = sc.validate_and_plan().with_context(|| format!("scenario `{scenario}`"))?;
            let report = write_atomic(&file, |w| crate::export::write(&setup, plan.as_ref(), format, w))?;
            writeln!(out, "{report}")?;
            Ok(0)
        }
        Command::Sweep { scenario, set, grid, list, jobs, lanes, out: file } => {
            sweep(SweepArgs { scenario, set, grid, list, jobs, lanes, file }, out, err)
        }
        Command::Plan { scenario, set, out: file } => {
            let sc = load_scenario(&scenario)?.with_assignments(&set)?;
            let Some(req) = sc.plan_request()? else {
                bail!(
                    "scenario `{scenario}` has an analytic path, not waypoints: `plan` needs trajectory.path.kind = \"waypoints\""
                );
            };
            let started = std::time::Instant::now();
            let plan = sc.plan()?.context("a waypoint path plans")?;
            let solve_time_s = started.elapsed().as_secs_f64();
            let json = quadflat_engine::traj::planner::summary(&sc.name, &req, &plan, solve_time_s)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            let text = serde_json::to_string_pretty(&json)?;
            write_atomic(&file, |w| Ok(writeln!(w, "{text}")?))?;
            Ok(0)
        }
        Command::Replay { log, scenario, format, set, scenario_out } => {
            let base = load_scenario(&scenario)?;
            let log = crate::flight_logs::read_log(&log, format.map(Into::into))?;
            let (sc, replay) = crate::flight_logs::replay(&log, &base, &set)?;
            if let Some(path) = scenario_out {
                let json = sc.to_json()?;
                write_atomic(&path, |w| Ok(writeln!(w, "{json}")?))?;
            }
            writeln!(out, "{}", serde_json::to_string(&replay)?)?;
            Ok(if replay.outcome == ExitStatus::Completed.name() { 0 } else { EXIT_DIVERGED })
        }
        Command::Identify { scenario: None, log, holdout, format, vehicle_out, .. } => {
            let fit = crate::flight_logs::identify(&log, &holdout, format.map(Into::into))?;
            let json = fit.report();
            if let Some(path) = vehicle_out {
                let block = serde_json::to_string_pretty(&fit.drag_block())?;
                write_atomic(&path, |w| Ok(writeln!(w, "{block}")?))?;
            }
            writeln!(out, "{json}")?;
            Ok(0)
        }
        Command::Identify { scenario: Some(scenario), set, params, max_runs, progress, .. } => {
            let opts = IdentOptions::from_names(&params, max_runs, ("--params", "--max-runs"))
                .map_err(|e| anyhow::anyhow!(e))?;
            let (sc, setup) = load(&scenario, &set)?;
            let res = identify_drag(&setup, &opts, |p| {
                if progress {
                    let _ = writeln!(
                        err,
                        "run {}/{}: best rmse {:.5} m at {:?}",
                        p.runs, p.max_runs, p.best_rmse_m, p.best
                    );
                }
                true
            })
            .context("identify")?;
            let summary = quadflat_engine::ident::summary(&sc, &res);
            writeln!(out, "{}", serde_json::Value::Object(summary))?;
            Ok(0)
        }
    }
}
