//! Batched lanes: many variants of one rigid-drag scenario (other gains, drag, mass, seeds,
//! references) flown in lockstep, the physics of [`WIDTH`] lanes at a time in
//! structure-of-arrays form, so that the compiler steps them with SIMD instructions (SSE2's
//! two lanes on baseline x86-64, WebAssembly's SIMD128 in the browser).
//!
//! Each lane computes exactly what its single run computes: the same operations in the
//! same order on each lane's numbers (IEEE additions, multiplications, divisions and square
//! roots are correctly rounded whether one lane or several are computed at once; there are
//! no fused multiply-adds), with the sums of nalgebra's products written out in nalgebra's
//! order. So each lane's rows and outcome are its single run's, bit for bit
//! (`tests/tests/integration/lanes.rs` holds them to it). The loops around the physics —
//! the high-level controller at its ticks, the body-rate loop, the mixer, the noise, the
//! checks and the log grid — are each lane's own [`RigidSim`], run as in the single run. A
//! lane that ends (completes, diverges, hits an obstacle) stops and the others fly on.
//!
//! Speed, measured on the project's 2-core machine on 2026-12-24 (criterion bench
//! `lanes`): eight `faessler-circle` variants fly at 3.61 M lane-steps per second in
//! lanes against 2.84 M one after another (1.27×; four lanes at a time spill registers:
//! 3.37 M against 3.00 M). The physics alone is 1.45× (7.3 M against 5.0 M lane-steps per
//! second); the loops each lane still runs alone — the body-rate loop, the mixer, the
//! noise, the high level — are now most of a lane's step.
//!
//! A lane whose plant the batched step does not cover (`RigidSim::lane_plant`: the
//! per-rotor drag plant, no motor lag, gyroscopic torque, A or B, ideal actuation) is
//! stepped alone, in the same lockstep.

use super::rigid::RigidSim;
use super::{Column, ExitStatus, LogGrid, Simulation, emit, rows_into};
use crate::math::{Mat3, Real};
use crate::model::rigid_drag::{Actuation, RigidDragPlant, RigidState};
use crate::model::rotors::YAW_SIGN;
use core::ops::{Add, Div, Mul, Sub};

/// Lanes stepped together.
pub const WIDTH: usize = 2;

/// One number per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
struct F([Real; WIDTH]);

impl F {
    fn splat(x: Real) -> Self {
        Self([x; WIDTH])
    }
    fn map(self, f: impl Fn(Real) -> Real) -> Self {
        Self(self.0.map(f))
    }
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: F) -> F {
                F(core::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
        impl $tr<Real> for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: Real) -> F {
                F(core::array::from_fn(|i| self.0[i] $op o))
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

/// A 3 × 3 matrix per lane, row-major.
type M3 = [[F; 3]; 3];

/// `m v`, each row's products summed left to right (nalgebra's matrix-vector order).
#[inline(always)]
fn mat_vec(m: &M3, v: &[F; 3]) -> [F; 3] {
    core::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// `a × b` as nalgebra forms it.
#[inline(always)]
fn cross(a: &[F; 3], b: &[F; 3]) -> [F; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The rigid state of the lanes: position, velocity, attitude (w, i, j, k), body rates,
/// rotor speeds (also the derivative's layout).
#[derive(Clone, Copy, Debug)]
struct State {
    pos: [F; 3],
    vel: [F; 3],
    att: [F; 4],
    rates: [F; 3],
    rotors: [F; 4],
}

impl State {
    /// `self + h d`, componentwise (the quaternion as a plain 4-vector).
    #[inline(always)]
    fn add_scaled(&self, d: &State, h: Real) -> State {
        fn axpy<const N: usize>(x: &[F; N], d: &[F; N], h: Real) -> [F; N] {
            core::array::from_fn(|i| x[i] + d[i] * h)
        }
        State {
            pos: axpy(&self.pos, &d.pos, h),
            vel: axpy(&self.vel, &d.vel, h),
            att: axpy(&self.att, &d.att, h),
            rates: axpy(&self.rates, &d.rates, h),
            rotors: axpy(&self.rotors, &d.rotors, h),
        }
    }
}

/// `k1 + 2 (k2 + k3) + k4`, componentwise.
#[inline(always)]
fn rk4_sum(k1: &State, k2: &State, k3: &State, k4: &State) -> State {
    fn sum<const N: usize>(a: &[F; N], b: &[F; N], c: &[F; N], d: &[F; N]) -> [F; N] {
        core::array::from_fn(|i| a[i] + (b[i] + c[i]) * 2.0 + d[i])
    }
    State {
        pos: sum(&k1.pos, &k2.pos, &k3.pos, &k4.pos),
        vel: sum(&k1.vel, &k2.vel, &k3.vel, &k4.vel),
        att: sum(&k1.att, &k2.att, &k3.att, &k4.att),
        rates: sum(&k1.rates, &k2.rates, &k3.rates, &k4.rates),
        rotors: sum(&k1.rotors, &k2.rotors, &k3.rotors, &k4.rotors),
    }
}

/// The plant parameters of the lanes.
#[derive(Clone, Copy, Debug)]
struct Plant {
    mass: F,
    gravity: F,
    k_h: F,
    drag: [F; 3],
    inertia: M3,
    inertia_inv: M3,
    thrust_coeff: F,
    torque_coeff: F,
    /// The rotors' body-frame x and y, m.
    rotor_xy: [[F; 2]; 4],
    time_constant: F,
}

impl Plant {
    fn of(plants: &[&RigidDragPlant; WIDTH]) -> Self {
        let f = |g: &dyn Fn(&RigidDragPlant) -> Real| F(core::array::from_fn(|l| g(plants[l])));
        let m3 = |g: &dyn Fn(&RigidDragPlant) -> &Mat3| -> M3 {
            core::array::from_fn(|i| core::array::from_fn(|j| F(core::array::from_fn(|l| g(plants[l])[(i, j)]))))
        };
        Plant {
            mass: f(&|p| p.params.mass),
            gravity: f(&|p| p.params.gravity),
            k_h: f(&|p| p.params.k_h),
            drag: core::array::from_fn(|i| f(&|p| p.params.drag[i])),
            inertia: m3(&|p| &p.params.inertia),
            inertia_inv: m3(&|p| p.inertia_inv()),
            thrust_coeff: f(&|p| p.rotors.thrust_coeff),
            torque_coeff: f(&|p| p.rotors.torque_coeff),
            rotor_xy: core::array::from_fn(|r| [f(&|p| p.rotors.position(r).x), f(&|p| p.rotors.position(r).y)]),
            time_constant: f(&|p| p.rotors.time_constant),
        }
    }

    /// The time derivative of `x` under the rotor speed commands `cmd`: the rigid-drag
    /// plant's `deriv_with` for rotors with a lag, no gyroscopic torque, the constant D, no
    /// A, B and no leg, operation for operation.
    #[inline(always)]
    fn deriv(&self, x: &State, cmd: &[F; 4]) -> State {
        let [w, qi, qj, qk] = x.att;
        // matrix_from_quat
        let (xx, yy, zz) = (qi * qi, qj * qj, qk * qk);
        let (xy, xz, yz) = (qi * qj, qi * qk, qj * qk);
        let (wx, wy, wz) = (w * qi, w * qj, w * qk);
        let (one, two) = (F::splat(1.0), F::splat(2.0));
        let r: M3 = [
            [one - two * (yy + zz), two * (xy - wz), two * (xz + wy)],
            [two * (xy + wz), one - two * (xx + zz), two * (yz - wx)],
            [two * (xz - wy), two * (yz + wx), one - two * (xx + yy)],
        ];
        // The rotors' wrench at their speeds.
        let zero = F::splat(0.0);
        let (mut thrust_n, mut tau) = (zero, [zero; 3]);
        for (i, xy) in self.rotor_xy.iter().enumerate() {
            let w2 = x.rotors[i] * x.rotors[i];
            let f = self.thrust_coeff * w2;
            thrust_n = thrust_n + f;
            tau[0] = tau[0] + xy[1] * f;
            tau[1] = tau[1] - xy[0] * f;
            tau[2] = tau[2] + F::splat(YAW_SIGN[i]) * self.torque_coeff * w2;
        }
        let speed_dot: [F; 4] = core::array::from_fn(|i| (cmd[i] - x.rotors[i]) / self.time_constant);
        // Rᵀ v, each column's dot product left to right.
        let vb: [F; 3] = core::array::from_fn(|j| r[0][j] * x.vel[0] + r[1][j] * x.vel[1] + r[2][j] * x.vel[2]);
        let c = thrust_n / self.mass + self.k_h * (vb[0] + vb[1]) * (vb[0] + vb[1]);
        let z_b = [r[0][2], r[1][2], r[2][2]];
        let drag_b = [self.drag[0] * vb[0], self.drag[1] * vb[1], self.drag[2] * vb[2]];
        let rd = mat_vec(&r, &drag_b);
        let acc = [c * z_b[0] - 0.0 - rd[0], c * z_b[1] - 0.0 - rd[1], c * z_b[2] - self.gravity - rd[2]];
        let jw = mat_vec(&self.inertia, &x.rates);
        let wjw = cross(&x.rates, &jw);
        // torque − ω × Jω − τ_g, with τ_g = 0.
        let rhs: [F; 3] = core::array::from_fn(|i| tau[i] - wjw[i] - 0.0);
        let w_dot = mat_vec(&self.inertia_inv, &rhs);
        // q ⊗ (0, ω/2), nalgebra's product.
        let h = [x.rates[0] * 0.5, x.rates[1] * 0.5, x.rates[2] * 0.5];
        let q_dot = [
            w * 0.0 - qi * h[0] - qj * h[1] - qk * h[2],
            w * h[0] + qi * 0.0 + qj * h[2] - qk * h[1],
            w * h[1] - qi * h[2] + qj * 0.0 + qk * h[0],
            w * h[2] + qi * h[1] - qj * h[0] + qk * 0.0,
        ];
        State { pos: x.vel, vel: acc, att: q_dot, rates: w_dot, rotors: speed_dot }
    }

    /// One RK4 step of length `h` under the constant commands `cmd`, the quaternion
    /// renormalised: `rk4_step` of the single run. (Kept out of line: inlined into the
    /// lanes' loop it loses its registers to the loop's.)
    #[inline(never)]
    fn rk4(&self, x: &State, h: Real, cmd: &[F; 4]) -> State {
        let k1 = self.deriv(x, cmd);
        let k2 = self.deriv(&x.add_scaled(&k1, 0.5 * h), cmd);
        let k3 = self.deriv(&x.add_scaled(&k2, 0.5 * h), cmd);
        let k4 = self.deriv(&x.add_scaled(&k3, h), cmd);
        let mut next = x.add_scaled(&rk4_sum(&k1, &k2, &k3, &k4), h / 6.0);
        // normalize_quat
        let [w, i, j, k] = next.att;
        let n = (w * w + i * i + j * j + k * k).map(Real::sqrt);
        let s = F(core::array::from_fn(|l| if w.0[l] < 0.0 { -1.0 / n.0[l] } else { 1.0 / n.0[l] }));
        next.att = [w * s, i * s, j * s, k * s];
        next
    }
}

/// The lanes' states gathered from their runs.
fn gather(states: &[&RigidState; WIDTH]) -> State {
    let f = |g: &dyn Fn(&RigidState) -> Real| F(core::array::from_fn(|l| g(states[l])));
    State {
        pos: core::array::from_fn(|i| f(&|s| s.pos[i])),
        vel: core::array::from_fn(|i| f(&|s| s.vel[i])),
        att: [f(&|s| s.att.w), f(&|s| s.att.i), f(&|s| s.att.j), f(&|s| s.att.k)],
        rates: core::array::from_fn(|i| f(&|s| s.rates[i])),
        rotors: core::array::from_fn(|i| f(&|s| s.rotor_speeds[i])),
    }
}

/// Lane `l` of `x` as a run's state.
fn scatter(x: &State, l: usize) -> RigidState {
    let v3 = |a: &[F; 3]| crate::math::Vec3::new(a[0].0[l], a[1].0[l], a[2].0[l]);
    let q = nalgebra::Quaternion::new(x.att[0].0[l], x.att[1].0[l], x.att[2].0[l], x.att[3].0[l]);
    RigidState {
        pos: v3(&x.pos),
        vel: v3(&x.vel),
        att: crate::math::Quat::new_unchecked(q),
        rates: v3(&x.rates),
        rotor_speeds: crate::math::Vec4::new(x.rotors[0].0[l], x.rotors[1].0[l], x.rotors[2].0[l], x.rotors[3].0[l]),
    }
}

/// One lane's run with its place on its log grid.
struct Lane {
    sim: RigidSim,
    columns: Vec<Column<super::RigidSample>>,
    row: Vec<Real>,
    grid: LogGrid,
    status: Option<ExitStatus>,
    batched: bool,
}

impl Lane {
    /// After a step that answered `status`: the log grid, rows to `sink` as lane `i`.
    fn finish_step(&mut self, status: Option<ExitStatus>, i: usize, sink: &mut dyn FnMut(usize, &[Real])) {
        let mut to = |r: &[Real]| sink(i, r);
        let mut rows = rows_into(&self.columns, &mut self.row, &mut to);
        self.status = self.grid.after_step(&mut self.sim, status, &mut rows);
    }
}

/// Flies `sims` to their ends in lockstep, as [`super::DynSimulation::run_rows`] flies each
/// alone: lane `i`'s rows go to `sink(i, row)` in order, and the runs are left ended (their
/// outcomes are the single runs'). The runs must share one physics step (one scenario's
/// variants do); a run with another step is flown alone first. Returns each lane's status.
pub fn run_rows(sims: Vec<RigidSim>, sink: &mut dyn FnMut(usize, &[Real])) -> (Vec<RigidSim>, Vec<ExitStatus>) {
    let dt = sims.first().map_or(0.0, |s| s.setup().sim.physics_dt);
    let mut lanes = Vec::with_capacity(sims.len());
    // Where each lane starts: ended already, or its first sample logged; then its grid.
    for (i, mut sim) in sims.into_iter().enumerate() {
        let columns = Simulation::columns(&sim);
        let mut row = Vec::with_capacity(columns.len());
        let mut status = Simulation::outcome(&sim).status;
        if status.is_none() && sim.steps() == 0 {
            let mut to = |r: &[Real]| sink(i, r);
            status = emit(&mut sim, &mut rows_into(&columns, &mut row, &mut to));
        }
        let batched = sim.lane_plant().is_some() && sim.setup().sim.physics_dt == dt;
        lanes.push(Lane { grid: LogGrid::new(&sim), row, columns, sim, status, batched });
    }
    let mut stepping: Vec<(usize, [Real; 4])> = Vec::with_capacity(lanes.len());
    let mut plants: Vec<([usize; WIDTH], Plant)> = Vec::new();
    loop {
        // The loops up to the physics, lane by lane; a lane stepped alone finishes its step.
        stepping.clear();
        let mut any = false;
        for (i, lane) in lanes.iter_mut().enumerate() {
            if lane.status.is_some() {
                continue;
            }
            any = true;
            let status = match lane.sim.before_physics() {
                Ok(Actuation::Rotors { speed_cmd }) if lane.batched => {
                    stepping.push((i, [speed_cmd[0], speed_cmd[1], speed_cmd[2], speed_cmd[3]]));
                    continue;
                }
                Ok(u) => {
                    let next = lane.sim.physics(u);
                    lane.sim.after_physics(next)
                }
                Err(status) => Some(status),
            };
            lane.finish_step(status, i, sink);
        }
        if !any {
            break;
        }
        // The physics of the batched lanes, WIDTH at a time (a short last group padded
        // with its first lane, whose copies are dropped), then the rest of their step.
        for (c, group) in stepping.chunks(WIDTH).enumerate() {
            let pick = |k: usize| if k < group.len() { group[k] } else { group[0] };
            let ids: [usize; WIDTH] = core::array::from_fn(|k| pick(k).0);
            // The group's parameters, gathered again only when its lanes change.
            if plants.get(c).is_none_or(|(key, _)| *key != ids) {
                let Some(of) = ids.iter().map(|&i| lanes[i].sim.lane_plant()).collect::<Option<Vec<_>>>() else {
                    for &(i, cmd) in group {
                        let next = lanes[i].sim.physics(Actuation::Rotors { speed_cmd: cmd.into() });
                        let status = lanes[i].sim.after_physics(next);
                        lanes[i].finish_step(status, i, sink);
                    }
                    continue;
                };
                let plant = Plant::of(&core::array::from_fn(|k| of[k]));
                if c < plants.len() {
                    plants[c] = (ids, plant);
                } else {
                    plants.push((ids, plant));
                }
            }
            let x = {
                let states: [&RigidState; WIDTH] = core::array::from_fn(|k| lanes[ids[k]].sim.state());
                let cmd: [F; 4] = core::array::from_fn(|r| F(core::array::from_fn(|k| pick(k).1[r])));
                plants[c].1.rk4(&gather(&states), dt, &cmd)
            };
            for (k, &(i, _)) in group.iter().enumerate() {
                let status = lanes[i].sim.after_physics(scatter(&x, k));
                lanes[i].finish_step(status, i, sink);
            }
        }
    }
    let statuses = lanes.iter().map(|l| l.status.unwrap_or(ExitStatus::Completed)).collect();
    (lanes.into_iter().map(|l| l.sim).collect(), statuses)
}

/// Flies validated setups together: the rigid-drag ones in lanes ([`run_rows`]), the
/// others one after another. Setup `i`'s rows (its own run's columns) go to `sink(i, row)`;
/// the outcomes are returned in order, each its single run's.
pub fn run_setups(setups: Vec<crate::scenario::Setup>, sink: &mut dyn FnMut(usize, &[Real])) -> Vec<super::Outcome> {
    use super::DynSimulation;
    let mut out: Vec<Option<super::Outcome>> = vec![None; setups.len()];
    let (mut places, mut sims) = (Vec::new(), Vec::new());
    for (k, setup) in setups.into_iter().enumerate() {
        match setup {
            crate::scenario::Setup::Rigid(r) => {
                places.push(k);
                sims.push(RigidSim::new(r));
            }
            other => {
                let mut sim = other.simulate();
                sim.run_rows(&mut |r| sink(k, r));
                out[k] = Some(sim.outcome());
            }
        }
    }
    let (done, _) = run_rows(sims, &mut |i, r| sink(places[i], r));
    for (k, sim) in places.iter().zip(done) {
        out[*k] = Some(DynSimulation::outcome(&sim));
    }
    out.into_iter().flatten().collect()
}
