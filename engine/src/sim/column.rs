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
        Self { name, unit, meaning, destination: Destination::Csv, read }
    }

    /// A derived signal (plots and arrays only).
    pub const fn derived(name: &'static str, unit: &'static str, meaning: &'static str, read: fn(&S) -> Real) -> Self {
        Self { name, unit, meaning, destination: Destination::Derived, read }
    }

    /// The description without the reader.
    pub fn info(&self) -> ColumnInfo {
        ColumnInfo { name: self.name, unit: self.unit, meaning: self.meaning, destination: self.destination }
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
