//! `quadflat identify --log`: rotor drag from real flights ([`quadflat_engine::ident::from_log`]),
//! the logs read from files here (the engine parses bytes), the report as one JSON object.

use anyhow::Context;
use quadflat_engine::flightlog::{FlightLog, LogFormat};
use quadflat_engine::ident::from_log::{LogFit, LogFitOptions, LogReport, fit};
use std::path::PathBuf;

/// Reads the log at `path` (gzip or plain), in `format` or the one its content shows.
pub fn read_log(path: &std::path::Path, format: Option<LogFormat>) -> anyhow::Result<FlightLog> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read the log `{}`", path.display()))?;
    let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    FlightLog::read(&name, &bytes, format).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// Drag from `logs`, scored on `holdout`, as the command prints it.
pub fn identify(logs: &[PathBuf], holdout: &[PathBuf], format: Option<LogFormat>) -> anyhow::Result<serde_json::Value> {
    let read = |paths: &[PathBuf]| paths.iter().map(|p| read_log(p, format)).collect::<anyhow::Result<Vec<_>>>();
    let (fitted, held) = (read(logs)?, read(holdout)?);
    let r = fit(&fitted, &held, &LogFitOptions::default())?;
    Ok(report(&r))
}

/// The command's JSON for a fit.
pub fn report(r: &LogFit) -> serde_json::Value {
    let rejected: Vec<serde_json::Value> = r
        .logs
        .iter()
        .chain(&r.holdout)
        .flat_map(|l| {
            l.rejected.iter().map(move |s| {
                serde_json::json!({"log": l.name, "from_s": s.from_s, "to_s": s.to_s, "rows": s.rows, "why": s.why})
            })
        })
        .collect();
    let per_log = |ls: &[LogReport]| -> Vec<serde_json::Value> {
        ls.iter()
            .map(|l| {
                serde_json::json!({
                    "log": l.name,
                    "samples_used": l.samples_used,
                    "samples_total": l.samples_total,
                    "max_body_speed_m_s": l.max_body_speed_m_s,
                    "specific_force_rms_m_s2": l.specific_force_rms_m_s2,
                })
            })
            .collect()
    };
    let c = &r.constant;
    serde_json::json!({
        "source": "logs",
        "drag": {"dx": c.dx, "dy": c.dy, "model": "constant", "unit": "1/s"},
        "samples_used": r.logs.iter().map(|l| l.samples_used).sum::<usize>(),
        "samples_total": r.logs.iter().map(|l| l.samples_total).sum::<usize>(),
        "rejected": rejected,
        "specific_force_rms_m_s2": {
            "fitted": c.fitted_rms_m_s2,
            "holdout": c.holdout_rms_m_s2,
        },
        "max_body_speed_m_s": r.logs.iter().map(|l| l.max_body_speed_m_s).fold(0.0, f64::max),
        "logs": per_log(&r.logs),
        "holdout": per_log(&r.holdout),
        "models": {"constant": r.constant, "per_rotor": r.per_rotor, "better": r.better},
    })
}

/// The vehicle's drag block for a scenario (`--set vehicle.drag=…` or `controller.drag`).
pub fn drag_block(r: &serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "dx": r["drag"]["dx"]["value"],
        "dy": r["drag"]["dy"]["value"],
        "dz": 0.0,
        "k_h": 0.0,
    })
}
