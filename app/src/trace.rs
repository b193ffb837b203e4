//! A run sampled for plotting and playback, in bounded memory. Every logged row is kept
//! while the run is short; past [`MAX_SAMPLES`] samples the trace halves itself (two
//! neighbouring samples become one, twice as many rows per sample), so an hour-long run
//! holds as many samples as a minute's. A sample that stands for several rows keeps the
//! first row's values (a state the vehicle was in: playback stays consistent) and, per
//! signal, the lowest and highest value over its rows (plots draw the envelope, so peaks
//! and spikes stay visible). The full-resolution run is the CSV, flown again on export.

use quadflat_engine::math::Real;
use quadflat_engine::sim::column::{write_csv_header, write_csv_row};
use quadflat_engine::sim::{ColumnInfo, Destination, Role};

/// The most samples a trace holds (a power of two). Every preset's run fits whole (the
/// longest logs 9,635 rows); with its envelope a full trace of 60 signals takes 24 MB.
pub const MAX_SAMPLES: usize = 1 << 14;

/// The body's position, x y z.
pub const POSITION: [Role; 3] = [Role::Position(0), Role::Position(1), Role::Position(2)];
/// The reference position, x y z.
pub const REFERENCE: [Role; 3] = [Role::ReferencePosition(0), Role::ReferencePosition(1), Role::ReferencePosition(2)];
/// The spring leg's foot, x y z.
pub const FOOT: [Role; 3] = [Role::Foot(0), Role::Foot(1), Role::Foot(2)];

/// Rows not yet a sample: the bucket being filled, `stride` rows long when full.
#[derive(Clone, Debug, Default, PartialEq)]
struct Bucket {
    first: Vec<Real>,
    last: Vec<Real>,
    lo: Vec<Real>,
    hi: Vec<Real>,
    rows: usize,
}

/// A run sampled for plotting and playback: every signal of the model's column schema
/// (the run CSV's columns, then the derived ones), one value per sample; a sample stands
/// for [`Trace::stride`] logged rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    columns: Vec<ColumnInfo>,
    data: Vec<Vec<Real>>,
    /// Per signal, the lowest and highest value over each sample's rows; empty while every
    /// sample is one row.
    lo: Vec<Vec<Real>>,
    hi: Vec<Vec<Real>>,
    stride: usize,
    rows: usize,
    max_samples: usize,
    bucket: Bucket,
}

impl Trace {
    /// An empty trace with the signals `columns`, holding at most [`MAX_SAMPLES`] samples.
    pub fn new(columns: Vec<ColumnInfo>) -> Self {
        Self::bounded(columns, MAX_SAMPLES)
    }

    /// An empty trace holding at most `max_samples` samples (rounded up to an even number,
    /// at least 4).
    pub fn bounded(columns: Vec<ColumnInfo>, max_samples: usize) -> Self {
        let n = columns.len();
        Self {
            columns,
            data: vec![Vec::new(); n],
            lo: Vec::new(),
            hi: Vec::new(),
            stride: 1,
            rows: 0,
            max_samples: max_samples.max(4).next_multiple_of(2),
            bucket: Bucket::default(),
        }
    }

    /// Appends one logged row (a value per signal, in schema order).
    pub fn push(&mut self, row: &[Real]) {
        self.rows += 1;
        if self.stride == 1 {
            for (col, v) in self.data.iter_mut().zip(row) {
                col.push(*v);
            }
            self.halve_if_full();
            return;
        }
        let b = &mut self.bucket;
        if b.rows == 0 {
            b.first.clear();
            b.first.extend_from_slice(row);
            b.lo.clear();
            b.lo.extend_from_slice(row);
            b.hi.clear();
            b.hi.extend_from_slice(row);
        } else {
            for ((lo, hi), v) in b.lo.iter_mut().zip(&mut b.hi).zip(row) {
                *lo = lo.min(*v);
                *hi = hi.max(*v);
            }
        }
        b.last.clear();
        b.last.extend_from_slice(row);
        b.rows += 1;
        if b.rows == self.stride {
            self.store_bucket(false);
            self.halve_if_full();
        }
    }

    /// Keeps the first `rows` rows and drops the rest (a run resumed from a checkpoint
    /// re-flies what follows); false, and nothing changed, unless every row is a sample
    /// and there are that many.
    pub fn truncate(&mut self, rows: usize) -> bool {
        if self.stride != 1 || rows > self.rows {
            return false;
        }
        for col in &mut self.data {
            col.truncate(rows);
        }
        self.rows = rows;
        true
    }

    /// Ends the run: rows still waiting for a full sample become the last sample, with
    /// the last row's values (playback ends where the run ended).
    pub fn finish(&mut self) {
        if self.bucket.rows > 0 {
            self.store_bucket(true);
        }
    }

    fn store_bucket(&mut self, last: bool) {
        let b = &mut self.bucket;
        let values = if last { &b.last } else { &b.first };
        for (((col, lo), hi), i) in self.data.iter_mut().zip(&mut self.lo).zip(&mut self.hi).zip(0..) {
            col.push(values[i]);
            lo.push(b.lo[i]);
            hi.push(b.hi[i]);
        }
        b.rows = 0;
    }

    /// Two neighbouring samples become one once the trace is full.
    fn halve_if_full(&mut self) {
        if self.len() < self.max_samples {
            return;
        }
        if self.stride == 1 {
            self.lo.clone_from(&self.data);
            self.hi.clone_from(&self.data);
        }
        for ((col, lo), hi) in self.data.iter_mut().zip(&mut self.lo).zip(&mut self.hi) {
            let half = col.len() / 2;
            for i in 0..half {
                col[i] = col[2 * i];
                lo[i] = lo[2 * i].min(lo[2 * i + 1]);
                hi[i] = hi[2 * i].max(hi[2 * i + 1]);
            }
            col.truncate(half);
            lo.truncate(half);
            hi.truncate(half);
        }
        self.stride *= 2;
    }

    /// The signals, in schema order.
    pub fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Logged rows per sample (1 while every row is kept).
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Logged rows pushed in all.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// True while every logged row is a sample: the trace is the whole run.
    pub fn is_whole(&self) -> bool {
        self.stride == 1
    }

    /// Bytes the samples take (capacity included): bounded by [`MAX_SAMPLES`] whatever the
    /// run's length.
    pub fn heap_bytes(&self) -> usize {
        let per = |v: &Vec<Vec<Real>>| v.iter().map(|c| c.capacity()).sum::<usize>();
        let b = &self.bucket;
        let bucket = b.first.capacity() + b.last.capacity() + b.lo.capacity() + b.hi.capacity();
        (per(&self.data) + per(&self.lo) + per(&self.hi) + bucket) * std::mem::size_of::<Real>()
    }

    /// The signal `name`, or `None` when the model has no such signal.
    pub fn column(&self, name: &str) -> Option<&[Real]> {
        self.columns.iter().position(|c| c.name == name).map(|i| self.data[i].as_slice())
    }

    /// The lowest and highest value of signal `name` over each sample's rows (the values
    /// themselves while every row is a sample).
    pub fn envelope(&self, name: &str) -> Option<(&[Real], &[Real])> {
        let i = self.columns.iter().position(|c| c.name == name)?;
        if self.stride == 1 { Some((&self.data[i], &self.data[i])) } else { Some((&self.lo[i], &self.hi[i])) }
    }

    /// The description of signal `name`.
    pub fn info(&self, name: &str) -> Option<&ColumnInfo> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// The signal with `role`, or `None` when the model has none.
    pub fn role(&self, role: Role) -> Option<&[Real]> {
        quadflat_engine::sim::column::find(&self.columns, role).map(|i| self.data[i].as_slice())
    }

    /// The description of the signal with `role`.
    pub fn info_of(&self, role: Role) -> Option<&ColumnInfo> {
        self.columns.iter().find(|c| c.role == Some(role))
    }

    /// Time, s.
    pub fn t(&self) -> &[Real] {
        self.role(Role::Time).unwrap_or(&[])
    }

    /// The signals with `roles` at sample `k`, or `None` when one is missing.
    pub fn at<const N: usize>(&self, roles: [Role; N], k: usize) -> Option<[Real; N]> {
        let mut out = [0.0; N];
        for (o, r) in out.iter_mut().zip(roles) {
            *o = *self.role(r)?.get(k)?;
        }
        Some(out)
    }

    /// Position at sample `k`, m (zeros past the end).
    pub fn pos(&self, k: usize) -> [Real; 3] {
        self.at(POSITION, k).unwrap_or_default()
    }

    /// Reference position at sample `k`, m.
    pub fn pos_ref(&self, k: usize) -> [Real; 3] {
        self.at(REFERENCE, k).unwrap_or_default()
    }

    /// Every point of the signals with `roles` (x, y, z); empty when one is missing. The
    /// columns are looked up once, not per sample (the viewport calls this every frame).
    pub fn points(&self, roles: [Role; 3]) -> Vec<[Real; 3]> {
        match (self.role(roles[0]), self.role(roles[1]), self.role(roles[2])) {
            (Some(x), Some(y), Some(z)) => x.iter().zip(y).zip(z).map(|((x, y), z)| [*x, *y, *z]).collect(),
            _ => Vec::new(),
        }
    }

    /// Attitude (w, x, y, z) at sample `k`, body to world (identity where the model has
    /// none).
    pub fn att(&self, k: usize) -> [Real; 4] {
        self.at([0, 1, 2, 3].map(Role::Attitude), k).unwrap_or([1.0, 0.0, 0.0, 0.0])
    }

    /// The ghost's attitude at sample `k`: the flatness map's, or the one the feed-forward
    /// asks for.
    pub fn att_ff(&self, k: usize) -> [Real; 4] {
        self.at([0, 1, 2, 3].map(Role::FeedForwardAttitude), k).unwrap_or([1.0, 0.0, 0.0, 0.0])
    }

    /// Rotor speeds at sample `k`, rad/s.
    pub fn rotor_speeds(&self, k: usize) -> [Real; 4] {
        self.at([0, 1, 2, 3].map(Role::RotorSpeed), k).unwrap_or_default()
    }

    /// Spring leg: the foot at sample `k`.
    pub fn foot(&self, k: usize) -> Option<[Real; 3]> {
        self.at(FOOT, k)
    }

    /// True when the run has a foot (the spring leg).
    pub fn has_foot(&self) -> bool {
        self.role(Role::Foot(0)).is_some()
    }

    /// Spring leg: in stance at sample `k`.
    pub fn in_stance(&self, k: usize) -> bool {
        self.at([Role::Stance], k).is_some_and(|[p]| p > 0.5)
    }

    /// Spring leg: the ground reaction at sample `k`, N.
    pub fn ground_reaction(&self, k: usize) -> Option<[Real; 3]> {
        self.at([0, 1, 2].map(Role::GroundReaction), k)
    }

    /// The run CSV, the bytes `quadflat run --out` writes for the same run: its header and
    /// the CSV columns of every sample; `None` once the trace holds fewer samples than the
    /// run logged rows (fly the run again for its CSV).
    pub fn csv(&self) -> Option<Vec<u8>> {
        if !self.is_whole() {
            return None;
        }
        let n = self.columns.iter().take_while(|c| c.destination == Destination::Csv).count();
        let mut out = Vec::new();
        // Writing into a Vec cannot fail.
        let _header = write_csv_header(&mut out, self.columns[..n].iter().map(|c| c.name));
        let mut row = Vec::with_capacity(n);
        for k in 0..self.len() {
            row.clear();
            row.extend(self.data[..n].iter().map(|c| c[k]));
            let _row = write_csv_row(&mut out, &row);
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn columns() -> Vec<ColumnInfo> {
        ["t", "x"]
            .into_iter()
            .zip([Some(Role::Time), None])
            .map(|(name, role)| ColumnInfo { name, unit: "", meaning: "", destination: Destination::Csv, role })
            .collect()
    }

    /// Rows pushed one by one into a small trace: the samples stay under the bound, each
    /// sample is its bucket's first row (the last sample the run's last row), and each
    /// envelope is the true minimum and maximum over the rows it stands for, found here by
    /// brute force.
    #[test]
    fn a_long_run_is_halved_keeping_first_rows_and_true_envelopes() {
        let rows: Vec<[Real; 2]> =
            (0..1003).map(|k| [k as Real, libm::sin(0.37 * k as Real) + if k == 501 { 20.0 } else { 0.0 }]).collect();
        let mut tr = Trace::bounded(columns(), 16);
        for (k, r) in rows.iter().enumerate() {
            tr.push(r);
            assert!(tr.len() <= 16, "after row {k}: {} samples", tr.len());
        }
        tr.finish();
        assert_eq!((tr.rows(), tr.stride()), (1003, 64));
        assert!(tr.csv().is_none());
        let (t, x) = (tr.t(), tr.column("x").unwrap());
        let (lo, hi) = tr.envelope("x").unwrap();
        assert_eq!(tr.len(), 1003usize.div_ceil(64));
        for k in 0..tr.len() {
            let span = &rows[k * 64..((k + 1) * 64).min(rows.len())];
            let last = k + 1 == tr.len();
            let row = if last { span[span.len() - 1] } else { span[0] };
            assert_eq!((t[k], x[k]), (row[0], row[1]), "sample {k}");
            assert_eq!(lo[k], span.iter().map(|r| r[1]).fold(Real::INFINITY, Real::min), "sample {k}");
            assert_eq!(hi[k], span.iter().map(|r| r[1]).fold(Real::NEG_INFINITY, Real::max), "sample {k}");
        }
        // The spike at row 501 survives in its sample's envelope.
        assert!(hi.iter().any(|&h| h > 15.0));
    }

    /// A run that fits is kept whole: every row, its CSV, envelopes equal to the values.
    #[test]
    fn a_short_run_is_kept_whole() {
        let mut tr = Trace::bounded(columns(), 16);
        for k in 0..15 {
            tr.push(&[k as Real * 0.5, 2.0 * k as Real]);
        }
        tr.finish();
        assert_eq!((tr.len(), tr.stride()), (15, 1));
        let (lo, hi) = tr.envelope("x").unwrap();
        assert_eq!((lo, hi), (tr.column("x").unwrap(), tr.column("x").unwrap()));
        let csv = String::from_utf8(tr.csv().unwrap()).unwrap();
        assert_eq!(csv.lines().count(), 16);
        assert_eq!(csv.lines().next(), Some("t,x"));
    }
}
