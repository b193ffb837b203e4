//! The rigid-drag model's batched physics: the plant's RK4 step for [`WIDTH`] lanes,
//! operation for operation the single run's `rk4_step` (rotors with a lag, no gyroscopic
//! torque, the constant D of (2), no A, B and no leg; `lane_plant`).

mod loops;

use super::{F, Kernel, Laned, M3, WIDTH, cross, kernel_fn, lane_state, mat_vec};
use crate::math::{Mat3, Real, Vec3};
use crate::model::rigid_drag::{Actuation, RigidDragPlant, RigidState};
use crate::model::rotors::YAW_SIGN;
use crate::sim::ExitStatus;
use crate::sim::rigid::RigidSim;

lane_state! {
    /// The rigid state of the lanes: position, velocity, attitude (w, i, j, k) taken as a
    /// plain 4-vector, body rates, rotor speeds.
    struct State { pos: 3, vel: 3, att: 4, rates: 3, rotors: 4 }
}

/// The plant parameters of the lanes.
#[derive(Clone, Copy, Debug)]
pub(super) struct Plant {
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
    pub(super) fn of(plants: &[&RigidDragPlant; WIDTH]) -> Self {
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
        let r = rotation(&x.att);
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
        let speed_dot: [F; 4] = super::each(|i| (cmd[i] - x.rotors[i]) / self.time_constant);
        let vb = super::mat_tr_vec(&r, &x.vel);
        let c = thrust_n / self.mass + self.k_h * (vb[0] + vb[1]) * (vb[0] + vb[1]);
        let z_b = [r[0][2], r[1][2], r[2][2]];
        let drag_b = [self.drag[0] * vb[0], self.drag[1] * vb[1], self.drag[2] * vb[2]];
        let rd = mat_vec(&r, &drag_b);
        let acc = [c * z_b[0] - 0.0 - rd[0], c * z_b[1] - 0.0 - rd[1], c * z_b[2] - self.gravity - rd[2]];
        let jw = mat_vec(&self.inertia, &x.rates);
        let wjw = cross(&x.rates, &jw);
        // torque − ω × Jω − τ_g, with τ_g = 0.
        let rhs: [F; 3] = super::each(|i| tau[i] - wjw[i] - 0.0);
        let w_dot = mat_vec(&self.inertia_inv, &rhs);
        let q_dot = quat_rate(&x.att, &[x.rates[0] * 0.5, x.rates[1] * 0.5, x.rates[2] * 0.5]);
        State { pos: x.vel, vel: acc, att: q_dot, rates: w_dot, rotors: speed_dot }
    }

    /// One RK4 step of length `h` under the constant commands `cmd`, the quaternion
    /// renormalised: `rk4_step` of the single run.
    #[inline(always)]
    pub(super) fn rk4(&self, x: &State, h: Real, cmd: &[F; 4]) -> State {
        let k1 = self.deriv(x, cmd);
        let k2 = self.deriv(&x.add_scaled(&k1, 0.5 * h), cmd);
        let k3 = self.deriv(&x.add_scaled(&k2, 0.5 * h), cmd);
        let k4 = self.deriv(&x.add_scaled(&k3, h), cmd);
        let mut next = x.add_scaled(&State::rk4_sum(&k1, &k2, &k3, &k4), h / 6.0);
        next.att = normalized(next.att);
        next
    }
}

/// `matrix_from_quat` of the attitudes (w, i, j, k), row-major.
#[inline(always)]
pub(super) fn rotation(att: &[F; 4]) -> M3 {
    let [w, qi, qj, qk] = *att;
    let (xx, yy, zz) = (qi * qi, qj * qj, qk * qk);
    let (xy, xz, yz) = (qi * qj, qi * qk, qj * qk);
    let (wx, wy, wz) = (w * qi, w * qj, w * qk);
    let (one, two) = (F::splat(1.0), F::splat(2.0));
    [
        [one - two * (yy + zz), two * (xy - wz), two * (xz + wy)],
        [two * (xy + wz), one - two * (xx + zz), two * (yz - wx)],
        [two * (xz - wy), two * (yz + wx), one - two * (xx + yy)],
    ]
}

/// `q ⊗ (0, h)`, nalgebra's product (with h = ω/2, the attitude's rate).
#[inline(always)]
pub(super) fn quat_rate(att: &[F; 4], h: &[F; 3]) -> [F; 4] {
    let [w, qi, qj, qk] = *att;
    [
        w * 0.0 - qi * h[0] - qj * h[1] - qk * h[2],
        w * h[0] + qi * 0.0 + qj * h[2] - qk * h[1],
        w * h[1] - qi * h[2] + qj * 0.0 + qk * h[0],
        w * h[2] + qi * h[1] - qj * h[0] + qk * 0.0,
    ]
}

/// `normalize_quat` of each lane: unit length, w ≥ 0.
#[inline(always)]
pub(super) fn normalized(att: [F; 4]) -> [F; 4] {
    let [w, i, j, k] = att;
    let n = (w * w + i * i + j * j + k * k).map(Real::sqrt);
    let s = F(super::each(|l| if w.0[l] < 0.0 { -1.0 / n.0[l] } else { 1.0 / n.0[l] }));
    [w * s, i * s, j * s, k * s]
}

kernel_fn! {
    /// [`Plant::rk4`] with `kernel` (kept out of line: inlined into the lanes' loop it
    /// loses its registers to the loop's).
    fn rk4(plant: &Plant, x: &State, h: Real, cmd: &[F; 4]) -> State {
        plant.rk4(x, h, cmd)
    }
}

/// The plant of `sim`, where the batched lanes can step it: rotors with a motor lag and no
/// gyroscopic torque, the constant D of (2), no A, B, no leg.
pub(super) fn lane_plant(sim: &RigidSim) -> Option<&RigidDragPlant> {
    let p = &sim.setup().plant;
    let plain = p.rotor_drag.is_none()
        && p.contact.is_none()
        && p.rotors.time_constant > 0.0
        && p.rotors.rotor_inertia == 0.0
        && !p.has_ab();
    (plain && sim.setup().sim.actuation == crate::model::ActuationMode::Rotors).then_some(p)
}

/// The lanes' states gathered from their runs.
pub(super) fn gather(states: &[&RigidState; WIDTH]) -> State {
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
pub(super) fn scatter(x: &State, l: usize) -> RigidState {
    let v3 = |a: &[F; 3]| Vec3::new(a[0].0[l], a[1].0[l], a[2].0[l]);
    let q = nalgebra::Quaternion::new(x.att[0].0[l], x.att[1].0[l], x.att[2].0[l], x.att[3].0[l]);
    RigidState {
        pos: v3(&x.pos),
        vel: v3(&x.vel),
        att: crate::math::Quat::new_unchecked(q),
        rates: v3(&x.rates),
        rotor_speeds: crate::math::Vec4::new(x.rotors[0].0[l], x.rotors[1].0[l], x.rotors[2].0[l], x.rotors[3].0[l]),
    }
}

impl Laned for RigidSim {
    type Input = Actuation;
    type State = RigidState;
    type Plant = Plant;
    #[inline(always)]
    fn before(&mut self) -> Result<Actuation, ExitStatus> {
        self.before_physics()
    }
    fn alone(&self, u: Actuation) -> RigidState {
        self.physics(u)
    }
    #[inline(always)]
    fn after(&mut self, next: RigidState) -> Option<ExitStatus> {
        self.after_physics(next)
    }
    fn batchable(&self) -> bool {
        lane_plant(self).is_some()
    }
    fn fly_whole(
        sims: Vec<Self>,
        kernel: Kernel,
        sink: &mut dyn FnMut(usize, &[Real]),
    ) -> Result<super::Flown<Self>, Vec<Self>> {
        loops::fly_group(sims, kernel, sink)
    }
    fn plant(group: [&Self; WIDTH]) -> Option<Plant> {
        let mut plants = Vec::with_capacity(WIDTH);
        for sim in group {
            plants.push(lane_plant(sim)?);
        }
        Some(Plant::of(&core::array::from_fn(|l| plants[l])))
    }
    fn step_group(
        plant: &Plant,
        group: [&Self; WIDTH],
        inputs: [Actuation; WIDTH],
        kernel: Kernel,
    ) -> Option<[RigidState; WIDTH]> {
        let mut cmd = [[0.0; 4]; WIDTH];
        for (c, u) in cmd.iter_mut().zip(inputs) {
            let Actuation::Rotors { speed_cmd } = u else { return None };
            *c = [speed_cmd[0], speed_cmd[1], speed_cmd[2], speed_cmd[3]];
        }
        let cmd: [F; 4] = core::array::from_fn(|r| F::gather(|l| cmd[l][r]));
        let dt = group[0].setup().sim.physics_dt;
        let x = rk4(kernel, plant, &gather(&group.map(RigidSim::state)), dt, &cmd);
        Some(core::array::from_fn(|l| scatter(&x, l)))
    }
}
