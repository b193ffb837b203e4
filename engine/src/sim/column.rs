//! The column schema: every model describes each signal of its log once — name, unit, a
//! one-line meaning and how it is read from a sample — and every consumer (the CSV writer,
//! the playground's plots, the CLI summary, the tests' lookups, `quadflat columns`) reads
//! that description instead of listing columns itself.

use crate::math::Real;

/// Where a signal goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Destination {
    /// A column of the run CSV (`quadflat run --out`), in the schema's order.
    Csv,
    /// Derived from the sample for plots and arrays, not written to the CSV (e.g. the
    /// Euler angles of a quaternion the CSV already holds).
    Derived,
}

/// What a signal is, whatever the model names it: the consumers that draw, export or
/// compare a run (the MCAP writer, the playground's trace, viewport and plots) find their
/// signals by role. Indices count components: x, y, z (0–2); a quaternion's w, x, y, z (0–3);
/// roll, pitch, yaw (0–2); rotors 0–3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    /// Time, s.
    Time,
    /// Body position, world, m.
    Position(u8),
    /// Body velocity, world, m/s.
    Velocity(u8),
    /// Attitude quaternion, body to world (w, x, y, z).
    Attitude(u8),
    /// ZYX Euler angles of the attitude, rad.
    Euler(u8),
    /// Body rates, rad/s.
    BodyRate(u8),
    /// What the accelerometer reads: specific force, body frame, m/s².
    SpecificForce(u8),
    /// The reference position the controller tracks, world, m.
    ReferencePosition(u8),
    /// The attitude the flatness map (the feed-forward) asks for (w, x, y, z).
    FeedForwardAttitude(u8),
    /// ZYX Euler angles of the feed-forward attitude, rad.
    FeedForwardEuler(u8),
    /// Distance from the reference position, m.
    PositionError,
    /// Collective thrust, N.
    Thrust,
    /// Torques, N·m (the model's axes).
    Torque(u8),
    /// Rotor speeds, rad/s.
    RotorSpeed(u8),
    /// Wind, world, m/s.
    Wind(u8),
    /// Spring leg: the foot, world, m.
    Foot(u8),
    /// Spring leg: the ground reaction, world, N.
    GroundReaction(u8),
    /// Spring leg: 1 in stance, 0 in flight.
    Stance,
    /// Spring leg: its length, m.
    LegLength,
}

/// One signal of a model's samples `S`.
#[derive(Debug)]
pub struct Column<S> {
    /// snake_case name, the CSV header.
    pub name: &'static str,
    /// SI unit ("1" for a pure number or a flag).
    pub unit: &'static str,
    /// What it is, in one line.
    pub meaning: &'static str,
    /// CSV column or derived signal.
    pub destination: Destination,
    /// How it is read from a sample.
    pub read: fn(&S) -> Real,
    /// What it is for the consumers that look signals up by role.
    pub role: Option<Role>,
}

impl<S> Clone for Column<S> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<S> Copy for Column<S> {}

impl<S> Column<S> {
    /// A CSV column.
    pub const fn csv(name: &'static str, unit: &'static str, meaning: &'static str, read: fn(&S) -> Real) -> Self {
        Self { name, unit, meaning, destination: Destination::Csv, read, role: None }
    }

    /// A derived signal (plots and arrays only).
    pub const fn derived(name: &'static str, unit: &'static str, meaning: &'static str, read: fn(&S) -> Real) -> Self {
        Self { name, unit, meaning, destination: Destination::Derived, read, role: None }
    }

    /// The description without the reader.
    pub fn info(&self) -> ColumnInfo {
        ColumnInfo {
            name: self.name,
            unit: self.unit,
            meaning: self.meaning,
            destination: self.destination,
            role: self.role,
        }
    }
}

/// A column's description, without its sample type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ColumnInfo {
    /// snake_case name, the CSV header.
    pub name: &'static str,
    /// SI unit ("1" for a pure number or a flag).
    pub unit: &'static str,
    /// What it is, in one line.
    pub meaning: &'static str,
    /// CSV column or derived signal.
    pub destination: Destination,
    /// What it is for the consumers that look signals up by role.
    #[serde(skip)]
    pub role: Option<Role>,
}

/// `column` with its role (a function rather than a method, so that a table's element type
/// still infers each reader's sample type).
pub const fn role<S>(role: Role, mut column: Column<S>) -> Column<S> {
    column.role = Some(role);
    column
}

/// The index of the column with `role` in `columns`.
pub fn find(columns: &[ColumnInfo], role: Role) -> Option<usize> {
    columns.iter().position(|c| c.role == Some(role))
}

/// 1 for true, 0 for false: flags in a numeric table.
pub fn flag(b: bool) -> Real {
    if b { 1.0 } else { 0.0 }
}

/// Appends one row of CSV text: every value in Rust's shortest round-trip form (`{:?}`),
/// comma separated, newline terminated.
pub fn write_csv_row(w: &mut dyn std::io::Write, values: &[Real]) -> std::io::Result<()> {
    let mut first = true;
    for v in values {
        if !first {
            w.write_all(b",")?;
        }
        first = false;
        write!(w, "{v:?}")?;
    }
    w.write_all(b"\n")
}

/// Writes the header row: the names, comma separated.
pub fn write_csv_header<'a>(
    w: &mut dyn std::io::Write,
    names: impl IntoIterator<Item = &'a str>,
) -> std::io::Result<()> {
    let names: Vec<&str> = names.into_iter().collect();
    w.write_all(names.join(",").as_bytes())?;
    w.write_all(b"\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_use_the_shortest_round_trip_form() {
        let mut out = Vec::new();
        write_csv_header(&mut out, ["t", "x"]).unwrap();
        write_csv_row(&mut out, &[0.0, 0.1 + 0.2]).unwrap();
        write_csv_row(&mut out, &[1e-7, -2.5]).unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), "t,x\n0.0,0.30000000000000004\n1e-7,-2.5\n");
        let c = Column::<Real>::csv("x", "m", "it", |s| *s);
        assert_eq!(((c.read)(&3.0), c.info().destination), (3.0, Destination::Csv));
    }
}
