//! The value enums of the CLI's arguments, and the one writer of a command's text output.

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
