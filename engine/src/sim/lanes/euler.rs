//! The Euler-angle quadcopter's batched physics: the model's RK4 step (`euler_quad::deriv`
//! under constant thrust and torques, the wind at the stage times) for [`WIDTH`] lanes,
//! operation for operation the single run's. The sines and cosines are libm's, lane by
//! lane; lanes flying the same wind field share its three evaluations per step.

use super::{F, Kernel, Laned, M3, WIDTH, cross, kernel_fn, lane_state};
use crate::math::{Real, Vec3};
use crate::model::euler_quad::EulerState;
use crate::sim::ExitStatus;
use crate::sim::euler::EulerSim;

lane_state! {
    /// The Euler state of the lanes: position, velocity, η, body rates.
    struct State { pos: 3, vel: 3, eta: 3, rates: 3 }
}

impl State {
    fn gather(states: &[&EulerState; WIDTH]) -> State {
        let v =
            |g: &dyn Fn(&EulerState) -> Vec3| -> [F; 3] { core::array::from_fn(|i| F::gather(|l| g(states[l])[i])) };
        State { pos: v(&|s| s.pos), vel: v(&|s| s.vel), eta: v(&|s| s.eta), rates: v(&|s| s.rates) }
    }

    fn scatter(&self, l: usize) -> EulerState {
        let v3 = |a: &[F; 3]| Vec3::new(a[0].0[l], a[1].0[l], a[2].0[l]);
        EulerState { pos: v3(&self.pos), vel: v3(&self.vel), eta: v3(&self.eta), rates: v3(&self.rates) }
    }
}

/// The model's parameters in the lanes.
#[derive(Clone, Copy, Debug)]
pub(super) struct Plant {
    mass: F,
    gravity: F,
    inertia: [F; 3],
    cd: F,
    rho: F,
    area: [F; 3],
    /// The airframe drag is on (in every lane of the group).
    drag: bool,
    /// For each lane, the first lane of the group flying the same wind field.
    wind_from: [usize; WIDTH],
}

/// The thrust (N) and torques (N·m) of the lanes over a step.
#[derive(Clone, Copy, Debug)]
struct Input {
    thrust: F,
    tau: [F; 3],
}

impl Plant {
    /// `euler_quad::deriv`, operation for operation.
    #[inline(always)]
    fn deriv(&self, x: &State, u: &Input, wind: &[F; 3]) -> State {
        let (sp, cp) = x.eta[0].sincos();
        let (st, ct) = x.eta[1].sincos();
        let (ss, cs) = x.eta[2].sincos();
        let z_b = [cp * st * cs + sp * ss, cp * st * ss - sp * cs, cp * ct];
        let tm = u.thrust / self.mass;
        let mut acc = [z_b[0] * tm - 0.0, z_b[1] * tm - 0.0, z_b[2] * tm - self.gravity];
        if self.drag {
            let r: M3 = [
                [ct * cs, sp * st * cs - cp * ss, z_b[0]],
                [ct * ss, sp * st * ss + cp * cs, z_b[1]],
                [-st, sp * ct, z_b[2]],
            ];
            // drag_force: ½ C_D ρ (Σ A_j |e_j · V_r|) V_r, V_r = wind − ξ̇.
            let vr: [F; 3] = super::each(|i| wind[i] - x.vel[i]);
            let dot = |j: usize| (r[0][j] * vr[0] + r[1][j] * vr[1] + r[2][j] * vr[2]).map(Real::abs);
            let proj = self.area[0] * dot(0) + self.area[1] * dot(1) + self.area[2] * dot(2);
            let k = self.cd * 0.5 * self.rho * proj;
            acc = super::each(|i| acc[i] + vr[i] * k / self.mass);
        }
        let w = x.rates;
        let q = (sp * w[1] + cp * w[2]) / ct;
        let eta_dot = [w[0] + q * st, cp * w[1] - sp * w[2], q];
        let iw: [F; 3] = super::each(|i| self.inertia[i] * w[i]);
        let c = cross(&w, &iw);
        let w_dot = super::each(|i| (u.tau[i] - c[i]) / self.inertia[i]);
        State { pos: x.vel, vel: acc, eta: eta_dot, rates: w_dot }
    }

    /// One RK4 step of length `h` under the constant input `u`, the wind at the step's
    /// start, middle and end: `euler_quad::rk4_step`.
    #[inline(always)]
    fn rk4(&self, x: &State, h: Real, u: &Input, winds: &[[F; 3]; 3]) -> State {
        let k1 = self.deriv(x, u, &winds[0]);
        let k2 = self.deriv(&x.add_scaled(&k1, 0.5 * h), u, &winds[1]);
        let k3 = self.deriv(&x.add_scaled(&k2, 0.5 * h), u, &winds[1]);
        let k4 = self.deriv(&x.add_scaled(&k3, h), u, &winds[2]);
        x.add_scaled(&State::rk4_sum(&k1, &k2, &k3, &k4), h / 6.0)
    }
}

kernel_fn! {
    /// [`Plant::rk4`] with `kernel`.
    fn rk4(plant: &Plant, x: &State, h: Real, u: &Input, winds: &[[F; 3]; 3]) -> State {
        plant.rk4(x, h, u, winds)
    }
}

impl Laned for EulerSim {
    type Input = (Real, Vec3);
    type State = EulerState;
    type Plant = Plant;
    #[inline(always)]
    fn before(&mut self) -> Result<(Real, Vec3), ExitStatus> {
        self.before_physics()
    }
    fn alone(&self, u: (Real, Vec3)) -> EulerState {
        self.physics(u)
    }
    #[inline(always)]
    fn after(&mut self, next: EulerState) -> Option<ExitStatus> {
        self.after_physics(next)
    }
    fn batchable(&self) -> bool {
        true
    }
    fn plant(group: [&Self; WIDTH]) -> Option<Plant> {
        let p = group.map(|s| &s.setup().params);
        let drag = p[0].aero.area != Vec3::zeros();
        if p.iter().any(|q| (q.aero.area != Vec3::zeros()) != drag) {
            return None;
        }
        let f = |g: &dyn Fn(&crate::model::euler_quad::EulerParams) -> Real| F::gather(|l| g(p[l]));
        Some(Plant {
            mass: f(&|q| q.mass),
            gravity: f(&|q| q.gravity),
            inertia: core::array::from_fn(|i| f(&|q| q.inertia[i])),
            cd: f(&|q| q.aero.cd),
            rho: f(&|q| q.aero.rho),
            area: core::array::from_fn(|i| f(&|q| q.aero.area[i])),
            drag,
            wind_from: core::array::from_fn(|l| {
                (0..l).find(|&j| group[j].setup().wind == group[l].setup().wind).unwrap_or(l)
            }),
        })
    }
    fn step_group(
        plant: &Plant,
        group: [&Self; WIDTH],
        inputs: [(Real, Vec3); WIDTH],
        kernel: Kernel,
    ) -> Option<[EulerState; WIDTH]> {
        let dt = group[0].setup().sim.physics_dt;
        // Each lane's wind at the stage times, once per field and start time.
        let mut winds = [[Vec3::zeros(); 3]; WIDTH];
        for l in 0..WIDTH {
            let (j, t) = (plant.wind_from[l], group[l].time());
            winds[l] = if j < l && group[j].time() == t {
                winds[j]
            } else {
                let w = &group[l].setup().wind;
                [w.at(t), w.at(t + 0.5 * dt), w.at(t + dt)]
            };
        }
        let winds: [[F; 3]; 3] = core::array::from_fn(|s| core::array::from_fn(|i| F::gather(|l| winds[l][s][i])));
        let u =
            Input { thrust: F::gather(|l| inputs[l].0), tau: core::array::from_fn(|i| F::gather(|l| inputs[l].1[i])) };
        let x = rk4(kernel, plant, &State::gather(&group.map(EulerSim::state)), dt, &u, &winds);
        Some(core::array::from_fn(|l| x.scatter(l)))
    }
}
