//! The inspector's chain as data: a model's flatness map at one instant, stage by stage
//! from the flat outputs to the rotor speeds, with the papers' equation numbers, the
//! reference's values (those of its reference row at that time) and the run's columns that
//! hold the flown counterpart. The playground draws it without knowing the model.

use crate::math::{Quat, Real, Vec3};

/// How a flown value follows from the run columns' values (`None` where it is undefined).
pub type Derive = fn(&[Real]) -> Option<Vec<Real>>;

/// One quantity of the chain.
#[derive(Clone, Debug)]
pub struct Quantity {
    /// Its symbol, e.g. `c_cmd` or `ω`.
    pub symbol: &'static str,
    /// Where it comes from: the paper's equation, e.g. `(15)`.
    pub eq: &'static str,
    /// Unit of every component.
    pub unit: &'static str,
    /// What it is, in words.
    pub what: &'static str,
    /// The reference's value (one entry per component).
    pub reference: Vec<Real>,
    /// The reference row's column of each component; `None` for a quantity the row does not
    /// hold (computed from the map's values).
    pub columns: Option<Vec<&'static str>>,
    /// The run's columns that hold the flown value (empty: none).
    pub trace_columns: Vec<&'static str>,
    /// How the flown value follows from [`Self::trace_columns`]'s values; `None`: they are
    /// the value itself, component by component.
    pub derive: Option<Derive>,
    /// The closed loop's value at the same instant, once [`Inspection::fill_flown`] has
    /// read it from a run.
    pub flown: Option<Vec<Real>>,
    /// Limits of each component (rotor speeds), for a bar: (min, max).
    pub limits: Option<(Real, Real)>,
}

impl Quantity {
    /// A quantity with no flown counterpart and no limits.
    pub fn new(
        symbol: &'static str,
        eq: &'static str,
        unit: &'static str,
        what: &'static str,
        reference: Vec<Real>,
    ) -> Self {
        Self {
            symbol,
            eq,
            unit,
            what,
            reference,
            columns: None,
            trace_columns: Vec::new(),
            derive: None,
            flown: None,
            limits: None,
        }
    }

    /// Its components are the reference row's `columns`.
    pub fn row(mut self, columns: &[&'static str]) -> Self {
        self.columns = Some(columns.to_vec());
        self
    }

    /// The run logs it in `columns`.
    pub fn flown_in(mut self, columns: &[&'static str]) -> Self {
        self.trace_columns = columns.to_vec();
        self
    }

    /// Its components are also the reference row's columns and the run's, by the same
    /// names.
    pub fn logged(self, columns: &[&'static str]) -> Self {
        self.row(columns).flown_in(columns)
    }

    /// The flown value follows from the run's `columns` through `derive`.
    pub fn flown_from(mut self, columns: &[&'static str], derive: Derive) -> Self {
        self.trace_columns = columns.to_vec();
        self.derive = Some(derive);
        self
    }

    /// Bounds for a bar.
    pub fn bounded(mut self, lo: Real, hi: Real) -> Self {
        self.limits = Some((lo, hi));
        self
    }
}

/// A stage of the chain: a title and its quantities.
#[derive(Clone, Debug)]
pub struct Stage {
    /// Title, with the equations it covers.
    pub title: &'static str,
    /// Quantities in order.
    pub quantities: Vec<Quantity>,
}

/// The chain at one instant.
#[derive(Clone, Debug)]
pub struct Inspection {
    /// The instant, s.
    pub t: Real,
    /// Which map: a title naming the paper.
    pub title: &'static str,
    /// The stages, from the flat outputs to the inputs.
    pub stages: Vec<Stage>,
}

impl Inspection {
    /// Fills in every quantity's flown value from a run: `read` gives a run column's value at
    /// the instant (`None` where the run does not log it).
    pub fn fill_flown(&mut self, read: impl Fn(&str) -> Option<Real>) {
        for q in self.stages.iter_mut().flat_map(|s| &mut s.quantities) {
            if q.trace_columns.is_empty() {
                continue;
            }
            let values: Option<Vec<Real>> = q.trace_columns.iter().map(|c| read(c)).collect();
            q.flown = match (values, q.derive) {
                (Some(v), Some(f)) => f(&v),
                (v, _) => v,
            };
        }
    }
}

/// A vector's components.
pub(crate) fn v3(v: &Vec3) -> Vec<Real> {
    vec![v.x, v.y, v.z]
}

/// A quaternion's components (w, x, y, z).
pub(crate) fn quat(q: &Quat) -> Vec<Real> {
    vec![q.w, q.i, q.j, q.k]
}

/// The flat-output stage of a world path: position and its derivatives to the snap.
pub(crate) fn flat_stage(f: &crate::flat::FlatOutput) -> Stage {
    let q = vec![
        Quantity::new("p", "flat", "m", "position, the first flat output", v3(&f.pos)).logged(&["px", "py", "pz"]),
        Quantity::new("v", "dp/dt", "m/s", "velocity", v3(&f.vel)).logged(&["vx", "vy", "vz"]),
        Quantity::new("a", "d²p/dt²", "m/s²", "acceleration", v3(&f.acc)).row(&["ax", "ay", "az"]),
        Quantity::new("j", "d³p/dt³", "m/s³", "jerk: it sets the body rates", v3(&f.jerk)).row(&["jx", "jy", "jz"]),
        Quantity::new("s", "d⁴p/dt⁴", "m/s⁴", "snap: it sets dω/dt and the torques", v3(&f.snap))
            .row(&["sx", "sy", "sz"]),
    ];
    Stage { title: "Flat outputs", quantities: q }
}
