//! `quadflat export` and the playground's export menu: one writer per format, streaming to
//! any `Write`, each returning a JSON report of what it wrote.

use quadflat_engine::export::crazyflie::{self, TRAJECTORY_MEMORY_BYTES, Tolerance};
use quadflat_engine::export::{Frame, columns, setpoints};
use quadflat_engine::scenario::Setup;
use quadflat_engine::sim::column::{write_csv_header, write_csv_row};
use quadflat_engine::traj::planner::Plan;
use std::io::Write;

/// What to export.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Format {
    /// The timed setpoint table at `rate` Hz.
    Setpoints {
        /// Hz.
        rate: f64,
        /// ENU/FLU or NED/FRD.
        frame: Frame,
    },
    /// The 33-column CSV of polynomial pieces.
    CrazyfliePoly(Tolerance),
    /// The firmware's compressed trajectory memory.
    CrazyflieCompressed(Tolerance),
}

/// The kinds of export, as `quadflat export --format` names them (the help text is each
/// variant's line).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FormatKind {
    /// A timed setpoint table (CSV).
    Setpoints,
    /// Crazyflie polynomial pieces (CSV: duration, x^0..x^7, y^0..y^7, z^0..z^7, yaw^0..yaw^7).
    CrazyfliePoly,
    /// The Crazyflie firmware's compressed trajectory memory (binary).
    CrazyflieCompressed,
}

impl FormatKind {
    /// Its name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            FormatKind::Setpoints => "setpoints",
            FormatKind::CrazyfliePoly => "crazyflie-poly",
            FormatKind::CrazyflieCompressed => "crazyflie-compressed",
        }
    }

    /// The format of this kind: `rate` and `frame` for setpoints, `tol` for the Crazyflie
    /// pieces.
    pub fn with(self, rate: f64, frame: Frame, tol: Tolerance) -> Format {
        match self {
            FormatKind::Setpoints => Format::Setpoints { rate, frame },
            FormatKind::CrazyfliePoly => Format::CrazyfliePoly(tol),
            FormatKind::CrazyflieCompressed => Format::CrazyflieCompressed(tol),
        }
    }
}

/// The flight exports the playground offers (the files panel's buttons and the browser
/// handle's `request_flight_export`), by name, with their labels: the command line's
/// formats at its defaults (100 Hz, 1 mm and 0.5° tolerances).
pub const FLIGHT_FORMATS: [(&str, &str); 4] = [
    ("crazyflie-poly", "Crazyflie poly…"),
    ("crazyflie-compressed", "Crazyflie compressed…"),
    ("setpoints-enu", "Setpoints ENU…"),
    ("setpoints-ned", "Setpoints NED (PX4)…"),
];

impl Format {
    /// The flight export named `name` in [`FLIGHT_FORMATS`], at the command line's defaults.
    pub fn flight(name: &str) -> Option<Format> {
        Some(match name {
            "crazyflie-poly" => Format::CrazyfliePoly(Tolerance::default()),
            "crazyflie-compressed" => Format::CrazyflieCompressed(Tolerance::default()),
            "setpoints-enu" => Format::Setpoints { rate: 100.0, frame: Frame::Enu },
            "setpoints-ned" => Format::Setpoints { rate: 100.0, frame: Frame::Ned },
            _ => return None,
        })
    }

    /// The format's name, as `--format` spells it.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    /// Its kind.
    pub fn kind(&self) -> FormatKind {
        match self {
            Format::Setpoints { .. } => FormatKind::Setpoints,
            Format::CrazyfliePoly(_) => FormatKind::CrazyfliePoly,
            Format::CrazyflieCompressed(_) => FormatKind::CrazyflieCompressed,
        }
    }

    /// The file extension of the format.
    pub fn extension(&self) -> &'static str {
        match self {
            Format::CrazyflieCompressed(_) => "bin",
            _ => "csv",
        }
    }
}

/// Writes the export of `setup` (with its waypoint `plan`, if any) in `format` to `w`.
pub fn write(
    setup: &Setup,
    plan: Option<&Plan>,
    format: Format,
    w: &mut dyn Write,
) -> anyhow::Result<serde_json::Value> {
    match format {
        Format::Setpoints { rate, frame } => {
            write_csv_header(w, columns(frame).iter().map(|c| c.0))?;
            let rows = setpoints(setup, rate, frame, &mut |row| write_csv_row(w, row).map_err(|e| e.to_string()))?;
            Ok(serde_json::json!({
                "format": format.name(),
                "rows": rows,
                "rate_hz": rate,
                "frame": match frame { Frame::Enu => "enu", Frame::Ned => "ned" },
            }))
        }
        Format::CrazyfliePoly(tol) | Format::CrazyflieCompressed(tol) => {
            let compressed = matches!(format, Format::CrazyflieCompressed(_));
            let p = crazyflie::of_setup(setup, plan, tol, compressed)?;
            let mut report = serde_json::json!({
                "format": format.name(),
                "pieces": p.pieces.len(),
                "duration_s": p.pieces.iter().map(|x| x.duration).sum::<f64>(),
                "exact_position": p.exact_position,
                "position_error_m": p.position_error,
                "yaw_error_deg": p.yaw_error.to_degrees(),
                "tolerance_mm": tol.position * 1e3,
                "tolerance_deg": tol.yaw.to_degrees(),
            });
            if compressed {
                let bytes = crazyflie::compressed(&p)?;
                w.write_all(&bytes)?;
                report["bytes"] = bytes.len().into();
                report["memory_bytes"] = TRAJECTORY_MEMORY_BYTES.into();
                report["fits_memory"] = (bytes.len() <= TRAJECTORY_MEMORY_BYTES).into();
            } else {
                write_csv_header(w, crazyflie::poly_header().iter().map(String::as_str))?;
                for piece in &p.pieces {
                    write_csv_row(w, &crazyflie::poly_row(piece))?;
                }
                report["bytes_uncompressed_memory"] = (132 * p.pieces.len()).into();
            }
            Ok(report)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    /// The command line's names of the formats are the reports' names, one per kind.
    #[test]
    fn each_kind_is_named_once_on_the_command_line_and_in_reports() {
        for kind in FormatKind::value_variants() {
            let value = kind.to_possible_value().expect("every kind is a value");
            assert_eq!(value.get_name(), kind.name());
            let f = kind.with(100.0, Frame::Enu, Tolerance::default());
            assert_eq!((f.kind(), f.name()), (*kind, kind.name()));
        }
        assert_eq!(FormatKind::value_variants().len(), 3);
    }
}
