//! Batched lanes: many variants of one scenario (other gains, drag, mass, seeds, wind,
//! references) flown in lockstep, the physics of [`WIDTH`] lanes at a time in
//! structure-of-arrays form, so that the compiler steps them with SIMD instructions. The
//! rigid-drag model (`faessler-*` presets) and the Euler-angle quadcopter (`nguyen-*`) have
//! batched physics; the leg models are flown alone (their contact events branch per lane,
//! and a hop's step is mostly the event search, which lanes would not speed up).
//!
//! Each lane computes exactly what its single run computes: the same operations in the
//! same order on each lane's numbers (IEEE additions, multiplications, divisions and square
//! roots are correctly rounded whether one lane or several are computed at once; there are
//! no fused multiply-adds; the sines and cosines are the same libm calls, lane by lane),
//! with the sums of nalgebra's products written out in nalgebra's order. So each lane's rows
//! and outcome are its single run's, bit for bit (`tests/tests/integration/lanes.rs` holds
//! them to it, for every [`Kernel`] the machine has). The loops around the physics — the
//! controllers at their ticks, the body-rate loop, the mixer, the noise, the checks and the
//! log grid — are each lane's own run, as in the single run. A lane that ends (completes,
//! diverges, hits an obstacle) stops and the others fly on.
//!
//! On x86-64 the build targets the baseline (SSE2, two lanes per instruction); where the
//! CPU has AVX2 the physics runs in a copy compiled for it ([`Kernel::best`]: four lanes per
//! instruction, VEX's three-operand form). In the browser it is WebAssembly's SIMD128.
//! The performance chapter of the book has the figures.

mod euler;
mod rigid;

use super::euler::EulerSim;
use super::rigid::RigidSim;
use super::{Column, ExitStatus, LogGrid, Simulation, emit, rows_into};
use crate::math::Real;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes stepped together: four (an AVX register of f64) on x86-64, two elsewhere
/// (WebAssembly's SIMD128).
#[cfg(target_arch = "x86_64")]
pub const WIDTH: usize = 4;
/// Lanes stepped together: four (an AVX register of f64) on x86-64, two elsewhere
/// (WebAssembly's SIMD128).
#[cfg(not(target_arch = "x86_64"))]
pub const WIDTH: usize = 2;

/// One number per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct F([Real; WIDTH]);

/// `[f(0), …, f(N − 1)]`, always inlined: a kernel compiled for AVX2 keeps it in its own
/// instructions, where `core::array::from_fn` can be left out of line (in the baseline's).
#[inline(always)]
fn each<T: Copy + Default, const N: usize>(mut f: impl FnMut(usize) -> T) -> [T; N] {
    let mut a = [T::default(); N];
    for (i, x) in a.iter_mut().enumerate() {
        *x = f(i);
    }
    a
}

impl F {
    #[inline(always)]
    fn splat(x: Real) -> Self {
        Self([x; WIDTH])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(Real) -> Real) -> Self {
        Self(each(|l| f(self.0[l])))
    }
    /// Lane `l` of each run's value.
    #[inline(always)]
    fn gather(f: impl Fn(usize) -> Real) -> Self {
        Self(each(f))
    }
    /// The sine and cosine of each lane (libm's, as the single run calls it).
    #[inline(always)]
    fn sincos(self) -> (F, F) {
        let (mut s, mut c) = ([0.0; WIDTH], [0.0; WIDTH]);
        for l in 0..WIDTH {
            (s[l], c[l]) = libm::sincos(self.0[l]);
        }
        (F(s), F(c))
    }
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: F) -> F {
                F(each(|i| self.0[i] $op o.0[i]))
            }
        }
        impl $tr<Real> for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: Real) -> F {
                F(each(|i| self.0[i] $op o))
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F {
    type Output = F;
    #[inline(always)]
    fn neg(self) -> F {
        F(each(|l| -self.0[l]))
    }
}

/// A 3 × 3 matrix per lane, row-major.
type M3 = [[F; 3]; 3];

/// `m v`, each row's products summed left to right (nalgebra's matrix-vector order).
#[inline(always)]
fn mat_vec(m: &M3, v: &[F; 3]) -> [F; 3] {
    each(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// `mᵀ v`, each column's dot product left to right (nalgebra's `tr_mul` and `dot` order).
#[inline(always)]
fn mat_tr_vec(m: &M3, v: &[F; 3]) -> [F; 3] {
    each(|j| m[0][j] * v[0] + m[1][j] * v[1] + m[2][j] * v[2])
}

/// `a × b` as nalgebra forms it.
#[inline(always)]
fn cross(a: &[F; 3], b: &[F; 3]) -> [F; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `x + d h`, componentwise.
#[inline(always)]
fn axpy<const N: usize>(x: &[F; N], d: &[F; N], h: Real) -> [F; N] {
    each(|i| x[i] + d[i] * h)
}

/// `a + 2 (b + c) + d`, componentwise (RK4's weighted sum).
#[inline(always)]
fn rk4_sum<const N: usize>(a: &[F; N], b: &[F; N], c: &[F; N], d: &[F; N]) -> [F; N] {
    each(|i| a[i] + (b[i] + c[i]) * 2.0 + d[i])
}

/// A model's state in the lanes, `[F; N]` per field (also its derivative's layout), with
/// RK4's two componentwise forms: `x + h d` and `k1 + 2 (k2 + k3) + k4`.
macro_rules! lane_state {
    ($(#[$m:meta])* struct $name:ident { $($field:ident: $n:literal),* $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug)]
        pub(super) struct $name {
            $(pub(super) $field: [super::F; $n]),*
        }

        impl $name {
            /// `self + h d`, componentwise.
            #[inline(always)]
            fn add_scaled(&self, d: &Self, h: Real) -> Self {
                Self { $($field: super::axpy(&self.$field, &d.$field, h)),* }
            }

            /// `k1 + 2 (k2 + k3) + k4`, componentwise.
            #[inline(always)]
            fn rk4_sum(k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
                Self { $($field: super::rk4_sum(&k1.$field, &k2.$field, &k3.$field, &k4.$field)),* }
            }
        }
    };
}
use lane_state;

/// The instructions the batched physics runs on. Every kernel gives the same bits; a
/// faster one only computes more lanes per instruction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Kernel(Isa);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Isa {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Kernel {
    /// The build's own target (SSE2 on x86-64, SIMD128 in the browser): every machine that
    /// runs the build has it.
    pub const BASELINE: Kernel = Kernel(Isa::Baseline);

    /// The kernels this machine can run, the baseline first.
    pub fn available() -> Vec<Kernel> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return vec![Self::BASELINE, Kernel(Isa::Avx2)];
        }
        vec![Self::BASELINE]
    }

    /// The fastest kernel this machine can run.
    pub fn best() -> Kernel {
        Self::available().pop().unwrap_or(Self::BASELINE)
    }

    /// Its name: `baseline` or `avx2`.
    pub fn name(self) -> &'static str {
        match self.0 {
            Isa::Baseline => "baseline",
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => "avx2",
        }
    }
}

/// `fn NAME(kernel, args…) -> R { body }`: the body compiled once for each [`Kernel`] and
/// the copy for `kernel` called. The AVX2 copy is a `#[target_feature]` function, whose
/// call is the one `unsafe` of the project: a `Kernel` holding `Isa::Avx2` is made only by
/// [`Kernel::available`], after the CPU has said it has AVX2.
macro_rules! kernel_fn {
    ($(#[$m:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty $body:block) => {
        $(#[$m])*
        #[allow(unsafe_code)]
        fn $name(kernel: $crate::sim::lanes::Kernel, $($arg: $ty),*) -> $ret {
            #[inline(never)]
            fn baseline($($arg: $ty),*) -> $ret $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            #[inline(never)]
            fn avx2($($arg: $ty),*) -> $ret $body
            match kernel.0 {
                $crate::sim::lanes::Isa::Baseline => baseline($($arg),*),
                // SAFETY: `Isa::Avx2` exists only where the CPU has AVX2 (`Kernel::available`).
                #[cfg(target_arch = "x86_64")]
                $crate::sim::lanes::Isa::Avx2 => unsafe { avx2($($arg),*) },
            }
        }
    };
}
use kernel_fn;

/// A run the lanes can fly: its step split around the physics, and the physics of
/// [`WIDTH`] runs at once.
trait Laned: Simulation + Sized {
    /// What the loops before the physics hand it (the actuation over the step).
    type Input: Copy;
    /// The state the physics steps.
    type State: Copy;
    /// The parameters of a group of lanes, gathered.
    type Plant;
    /// The step up to the physics; the status of a run that has ended.
    fn before(&mut self) -> Result<Self::Input, ExitStatus>;
    /// The physics of this run alone.
    fn alone(&self, u: Self::Input) -> Self::State;
    /// The step after the physics; the status once the run has ended.
    fn after(&mut self, next: Self::State) -> Option<ExitStatus>;
    /// Whether the batched physics covers this run.
    fn batchable(&self) -> bool;
    /// The parameters of `group`; `None` where its runs cannot share a step.
    fn plant(group: [&Self; WIDTH]) -> Option<Self::Plant>;
    /// The next state of each run of `group`; `None` where an input is not one the batch
    /// covers.
    fn step_group(
        plant: &Self::Plant,
        group: [&Self; WIDTH],
        inputs: [Self::Input; WIDTH],
        kernel: Kernel,
    ) -> Option<[Self::State; WIDTH]>;
    /// Flies a group of at most [`WIDTH`] runs to their ends with their loops in lanes too,
    /// where the model has that form and it covers them; gives them back otherwise.
    fn fly_whole(
        sims: Vec<Self>,
        _kernel: Kernel,
        _sink: &mut dyn FnMut(usize, &[Real]),
    ) -> Result<Flown<Self>, Vec<Self>> {
        Err(sims)
    }
}

/// Runs flown to their ends, and each one's status.
type Flown<S> = (Vec<S>, Vec<ExitStatus>);

/// One lane's run with its place on its log grid.
struct Lane<S: Simulation> {
    sim: S,
    columns: Vec<Column<S::Sample>>,
    row: Vec<Real>,
    grid: LogGrid,
    status: Option<ExitStatus>,
    batched: bool,
}

impl<S: Laned> Lane<S> {
    /// After a step that answered `status`: the log grid, rows to `sink` as lane `i`.
    fn finish_step(&mut self, status: Option<ExitStatus>, i: usize, sink: &mut dyn FnMut(usize, &[Real])) {
        let mut to = |r: &[Real]| sink(i, r);
        let mut rows = rows_into(&self.columns, &mut self.row, &mut to);
        self.status = self.grid.after_step(&mut self.sim, status, &mut rows);
    }

    /// The rest of a step whose physics gave `next`.
    fn after(&mut self, next: S::State, i: usize, sink: &mut dyn FnMut(usize, &[Real])) {
        let status = self.sim.after(next);
        self.finish_step(status, i, sink);
    }
}

/// Flies `sims` to their ends with `kernel`, [`WIDTH`] at a time in lockstep (a group's
/// runs stay in the cache while it flies): lane `i`'s rows go to `sink(i, row)` in order,
/// and the runs are left ended.
fn fly<S: Laned>(mut sims: Vec<S>, kernel: Kernel, sink: &mut dyn FnMut(usize, &[Real])) -> Flown<S> {
    let (mut done, mut statuses) = (Vec::with_capacity(sims.len()), Vec::with_capacity(sims.len()));
    while !sims.is_empty() {
        let rest = sims.split_off(sims.len().min(WIDTH));
        let from = done.len();
        let mut to = |i: usize, r: &[Real]| sink(from + i, r);
        let (d, s) = match S::fly_whole(sims, kernel, &mut to) {
            Ok(flown) => flown,
            Err(sims) => fly_group(sims, kernel, &mut to),
        };
        done.extend(d);
        statuses.extend(s);
        sims = rest;
    }
    (done, statuses)
}

/// Where each lane starts: ended already, or its first sample logged (to `sink(i, row)`
/// as lane `i`); then its grid. A lane is batched where the batched physics covers it at
/// the first lane's step.
fn start_lanes<S: Laned>(sims: Vec<S>, sink: &mut dyn FnMut(usize, &[Real])) -> Vec<Lane<S>> {
    let dt = sims.first().map_or(0.0, |s| s.dt());
    let mut lanes = Vec::with_capacity(sims.len());
    for (i, mut sim) in sims.into_iter().enumerate() {
        let columns = Simulation::columns(&sim);
        let mut row = Vec::with_capacity(columns.len());
        let mut status = Simulation::outcome(&sim).status;
        if status.is_none() && sim.steps() == 0 {
            let mut to = |r: &[Real]| sink(i, r);
            status = emit(&mut sim, &mut rows_into(&columns, &mut row, &mut to));
        }
        let batched = sim.batchable() && sim.dt() == dt;
        lanes.push(Lane { grid: LogGrid::new(&sim), row, columns, sim, status, batched });
    }
    lanes
}

/// Flies at most [`WIDTH`] `sims` to their ends in lockstep with `kernel`: lane `i`'s rows
/// go to `sink(i, row)` in order, and the runs are left ended.
fn fly_group<S: Laned>(sims: Vec<S>, kernel: Kernel, sink: &mut dyn FnMut(usize, &[Real])) -> Flown<S> {
    let mut lanes = start_lanes(sims, sink);
    let mut group: Vec<(usize, S::Input)> = Vec::with_capacity(WIDTH);
    let mut plant: Option<([usize; WIDTH], Option<S::Plant>)> = None;
    loop {
        // The loops up to the physics, lane by lane; a lane stepped alone finishes its step.
        group.clear();
        let mut any = false;
        for (i, lane) in lanes.iter_mut().enumerate() {
            if lane.status.is_some() {
                continue;
            }
            any = true;
            match lane.sim.before() {
                Ok(u) if lane.batched => group.push((i, u)),
                Ok(u) => {
                    let next = lane.sim.alone(u);
                    lane.after(next, i, sink);
                }
                Err(status) => lane.finish_step(Some(status), i, sink),
            }
        }
        if !any {
            break;
        }
        let Some(&first) = group.first() else { continue };
        // The physics of the batched lanes at once (a short group padded with its first
        // lane, whose copies are dropped), then the rest of their step.
        let pick = |k: usize| group.get(k).copied().unwrap_or(first);
        let ids: [usize; WIDTH] = core::array::from_fn(|k| pick(k).0);
        // The group's parameters, gathered again only when its lanes change.
        if plant.as_ref().is_none_or(|(key, _)| *key != ids) {
            plant = Some((ids, S::plant(ids.map(|i| &lanes[i].sim))));
        }
        // A lane left alone is stepped alone: padding it would compute WIDTH lanes for one.
        let next =
            plant.as_ref().and_then(|(_, p)| p.as_ref()).filter(|_| group.len() > 1).and_then(|p| {
                S::step_group(p, ids.map(|i| &lanes[i].sim), core::array::from_fn(|k| pick(k).1), kernel)
            });
        for (k, &(i, u)) in group.iter().enumerate() {
            let x = match &next {
                Some(x) => x[k],
                None => lanes[i].sim.alone(u),
            };
            lanes[i].after(x, i, sink);
        }
    }
    let statuses = lanes.iter().map(|l| l.status.unwrap_or(ExitStatus::Completed)).collect();
    (lanes.into_iter().map(|l| l.sim).collect(), statuses)
}

/// Flies rigid-drag runs to their ends in lockstep with `kernel`, as
/// [`super::DynSimulation::run_rows`] flies each alone: lane `i`'s rows go to `sink(i, row)`
/// in order, and the runs are left ended (their outcomes are the single runs'). The runs
/// must share one physics step (one scenario's variants do); a run with another step, or
/// a plant the batched step does not cover (the per-rotor drag plant, no motor lag,
/// gyroscopic torque, A or B, ideal actuation), is stepped alone in the same lockstep.
/// Returns each lane's status.
pub fn run_rows(sims: Vec<RigidSim>, kernel: Kernel, sink: &mut dyn FnMut(usize, &[Real])) -> Flown<RigidSim> {
    fly(sims, kernel, sink)
}

/// Flies validated setups together with the [`Kernel::best`] kernel: the rigid-drag ones in
/// lanes ([`run_rows`]), the Euler ones in lanes too, the others one after
/// another. Setup `i`'s rows (its own run's columns) go to `sink(i, row)`; the outcomes are
/// returned in order, each its single run's.
pub fn run_setups(setups: Vec<crate::scenario::Setup>, sink: &mut dyn FnMut(usize, &[Real])) -> Vec<super::Outcome> {
    run_setups_with(setups, Kernel::best(), sink)
}

/// [`run_setups`] with the given kernel.
pub fn run_setups_with(
    setups: Vec<crate::scenario::Setup>,
    kernel: Kernel,
    sink: &mut dyn FnMut(usize, &[Real]),
) -> Vec<super::Outcome> {
    use crate::scenario::Setup;
    let mut out: Vec<Option<super::Outcome>> = vec![None; setups.len()];
    let (mut rigid, mut euler) = ((Vec::new(), Vec::new()), (Vec::new(), Vec::new()));
    for (k, setup) in setups.into_iter().enumerate() {
        match setup {
            Setup::Rigid(r) => {
                rigid.0.push(k);
                rigid.1.push(RigidSim::new(r));
            }
            Setup::Euler(e) => {
                euler.0.push(k);
                euler.1.push(EulerSim::new(e));
            }
            other => {
                let mut sim = other.simulate();
                sim.run_rows(&mut |r| sink(k, r));
                out[k] = Some(sim.outcome());
            }
        }
    }
    fly_into(rigid, kernel, sink, &mut out);
    fly_into(euler, kernel, sink, &mut out);
    out.into_iter().flatten().collect()
}

/// Flies one model's runs in lanes, run `i` being setup `places[i]`: its rows to
/// `sink(places[i], row)`, its outcome into `out[places[i]]`.
fn fly_into<S: Laned>(
    (places, sims): (Vec<usize>, Vec<S>),
    kernel: Kernel,
    sink: &mut dyn FnMut(usize, &[Real]),
    out: &mut [Option<super::Outcome>],
) {
    let (done, _) = fly(sims, kernel, &mut |i, r| sink(places[i], r));
    for (k, sim) in places.iter().zip(done) {
        out[*k] = Some(Simulation::outcome(&sim));
    }
}
