//! The CLI's arguments (clap's derive: the subcommands, their options and value enums), and
//! the one writer of a command's text output.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// `quadflat identify --format`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormatArg {
    /// NanoBench's Crazyflie CSV.
    Nanobench,
    /// PX4's ULog.
    Ulog,
    /// quadflat's run CSV.
    Quadflat,
}

impl From<LogFormatArg> for quadflat_engine::flightlog::LogFormat {
    fn from(f: LogFormatArg) -> Self {
        match f {
            LogFormatArg::Nanobench => Self::Nanobench,
            LogFormatArg::Ulog => Self::Ulog,
            LogFormatArg::Quadflat => Self::Quadflat,
        }
    }
}

/// `quadflat export --frame`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFrame {
    /// World east-north-up, body forward-left-up.
    Enu,
    /// World north-east-down, body forward-right-down (PX4).
    Ned,
}

/// Writes `text` and a newline to `file` (whole or not at all) or, without one, to `out`;
/// the command's exit code.
pub fn emit_text(text: &str, file: Option<std::path::PathBuf>, out: &mut dyn std::io::Write) -> anyhow::Result<i32> {
    match file {
        Some(path) => crate::csv::write_atomic(&path, |w| Ok(writeln!(w, "{text}")?))?,
        None => writeln!(out, "{text}")?,
    }
    Ok(0)
}

#[derive(Parser, Debug)]
#[command(name = "quadflat", version, about = "Differential-flatness playground for quadrotors", long_about = None)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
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
        /// Start with the flatness-map inspector closed.
        #[arg(long)]
        no_inspector: bool,
        /// Plot tab to show: position, attitude, thrust, body-rates, torques, rotor-speeds, leg.
        #[arg(long)]
        tab: Option<String>,
        /// Side-panel section to open (repeatable): controller, leg, vehicle, wind,
        /// simulation, obstacles, waypoints.
        #[arg(long = "open", value_name = "SECTION")]
        open: Vec<String>,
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
    /// Serve a built site (`bash web/build.sh` writes dist/) on 127.0.0.1 for a browser.
    Serve {
        /// The port (0: a free one; the first line printed names it).
        #[arg(long, default_value_t = 8080)]
        port: u16,
        /// The built site's directory.
        #[arg(long, default_value = "dist")]
        dir: PathBuf,
    },
    /// Write the scenario format's JSON Schema (stdout, or --out FILE), for editors: a
    /// scenario file names it with a top-level "$schema" key.
    Schema {
        /// Output file.
        #[arg(long)]
        out: Option<PathBuf>,
        /// The fields as a Markdown reference (the book's scenario-fields page) instead.
        #[arg(long)]
        markdown: bool,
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
        /// Output file: the run CSV (sampled at sim.log_hz); with a `.mcap` name an MCAP log
        /// for Foxglove and PlotJuggler; with a `.ulg` name a PX4 ULog (Flight Review, pyulog).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Add `csv_sha256`, the SHA-256 of the exact CSV bytes `--out` writes, to the
        /// summary (with or without --out).
        #[arg(long)]
        digest: bool,
        /// Report progress on stderr at every tenth of the run (long runs).
        #[arg(long)]
        progress: bool,
    },
    /// Print the columns a run CSV (or with --reference, a reference CSV) of the scenario
    /// will hold: name, unit, meaning.
    Columns {
        /// Preset name or .json/.toml scenario file.
        scenario: String,
        /// The reference CSV's columns instead of the run's.
        #[arg(long)]
        reference: bool,
        /// Also the derived signals the playground plots (not in the CSV).
        #[arg(long)]
        derived: bool,
        /// Override a scenario field: --set PATH=VALUE (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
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
    /// Fly every variant of a grid (a Cartesian product of --grid values) or of a list, on
    /// every core; one row per variant: its overrides, status and summary metrics.
    Sweep {
        /// Preset name or .json/.toml scenario file.
        scenario: String,
        /// Override a scenario field for every variant: --set PATH=VALUE (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// A grid axis: --grid PATH=V1,V2,… (repeatable; the variants are the Cartesian
        /// product, the last axis varying fastest; values in JSON syntax).
        #[arg(long = "grid", value_name = "PATH=V1,V2,…")]
        grid: Vec<String>,
        /// A JSON file listing the variants: [{"PATH": value, …}, …] (instead of --grid).
        #[arg(long)]
        list: Option<PathBuf>,
        /// Worker threads (default: every core). The results do not depend on it.
        #[arg(long)]
        jobs: Option<usize>,
        /// Variants flown together on one thread in batched lanes (1: each alone). The
        /// results do not depend on it.
        #[arg(long, default_value_t = quadflat_engine::sweep::DEFAULT_LANES, value_parser = clap::value_parser!(usize))]
        lanes: usize,
        /// Results file: .json (a list of {variant, set, summary}) or CSV (anything else);
        /// CSV on stdout without it.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Export the reference for a flight stack: `setpoints`, a timed table of position,
    /// velocity, acceleration, jerk, yaw and the flatness feed-forward (attitude, thrust,
    /// body rates), in ENU/FLU or, with --frame ned, PX4's NED/FRD and field names;
    /// `crazyflie-poly`, the 33-column CSV of degree-7 pieces; `crazyflie-compressed`, the
    /// firmware's compressed trajectory memory. Prints a JSON report.
    Export {
        /// Preset name or .json/.toml scenario file.
        scenario: String,
        /// Output format.
        #[arg(long, value_enum)]
        format: crate::export::FormatKind,
        /// Sample rate, Hz.
        #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
        rate: f64,
        /// Frames: enu (world ENU, body FLU) or ned (world NED, body FRD, PX4's names).
        #[arg(long, value_enum, default_value_t = ExportFrame::Enu)]
        frame: ExportFrame,
        /// Crazyflie formats: largest position miss of a fitted piece, mm.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        tolerance_mm: f64,
        /// Crazyflie formats: largest yaw miss of a fitted piece, degrees.
        #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
        tolerance_deg: f64,
        /// Override a scenario field: --set PATH=VALUE (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Output file (CSV; binary for crazyflie-compressed).
        #[arg(long)]
        out: PathBuf,
    },
    /// Fly a flight log's setpoints in simulation (`trajectory.path.kind = "log"`) with a
    /// scenario's vehicle and controller; print both vehicles' tracking of them.
    Replay {
        /// The flight log: NanoBench CSV (plain or gzip), PX4 ULog or a quadflat run CSV.
        log: PathBuf,
        /// Preset name or .json/.toml scenario file whose vehicle and controller fly it.
        #[arg(long, default_value = "crazyflie-circle")]
        scenario: String,
        /// The log's format (otherwise told from its content).
        #[arg(long, value_enum)]
        format: Option<LogFormatArg>,
        /// Override a field of the scenario flown: --set PATH=VALUE (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Write the scenario flown (its path the log's setpoints) to this JSON file.
        #[arg(long, value_name = "FILE.json")]
        scenario_out: Option<PathBuf>,
    },
    /// Identify the drag coefficients: by Nelder–Mead over closed-loop runs of a scenario,
    /// from zero; or from real flight logs (--log), by least squares through (2) and (5).
    Identify {
        /// Preset name or .json/.toml scenario file (not with --log).
        #[arg(required_unless_present = "log", conflicts_with_all = ["log", "holdout", "format", "vehicle_out"])]
        scenario: Option<String>,
        /// A flight log to fit (repeatable): NanoBench CSV (plain or gzip) or a quadflat
        /// run CSV.
        #[arg(long, value_name = "FILE")]
        log: Vec<PathBuf>,
        /// A flight log to score the fit on, not fitted (repeatable).
        #[arg(long, value_name = "FILE", requires = "log")]
        holdout: Vec<PathBuf>,
        /// The logs' format (otherwise told from their content).
        #[arg(long, value_enum)]
        format: Option<LogFormatArg>,
        /// Write the identified drag block (the value of `vehicle.drag`) to this JSON file.
        #[arg(long, value_name = "FILE.json", requires = "log")]
        vehicle_out: Option<PathBuf>,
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
