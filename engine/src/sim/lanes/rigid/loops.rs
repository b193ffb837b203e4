//! The rigid-drag lanes' whole step in structure of arrays: the body-rate loop (its P and
//! PD forms), the mixer, the physics and a first look at the divergence checks run on
//! the lanes' state kept across steps. Only what falls due at an instant goes back to the
//! lane's own run: the high-level tick, the capture of a delayed state, a logged row, a
//! check that may fire, the end. Each lane computes what its single run computes,
//! operation for operation (`CascadeLoops::rate_loop`, `Mixer::mix`, `rk4_step`), so its
//! rows and outcome stay its single run's. Gathering the loops' state from the runs each
//! step instead cost what the packed arithmetic saved (measured, and dropped).

use super::{Plant, State, gather, lane_plant, normalized, quat_rate, rotation, scatter};
use crate::math::{Quat, Real, Vec3, Vec4};
use crate::model::rigid_drag::RigidState;
use crate::sim::ExitStatus;
use crate::sim::lanes::{F, Flown, Kernel, M3, WIDTH, cross, each, kernel_fn, mat_tr_vec, mat_vec, start_lanes};
use crate::sim::rigid::RigidSim;
use core::array::from_fn;

/// One flag per lane.
type Mask = [bool; WIDTH];

/// One flag per lane as 0 or 1 in 64 bits: the f64 lanes' compares stay in their vector
/// registers, where flags as bytes would be packed and unpacked.
type Bits = [u64; WIDTH];

/// `a` where `m` is 1, `b` elsewhere, lane by lane.
#[inline(always)]
fn pick(m: &Bits, a: F, b: F) -> F {
    F(each(|l| if m[l] != 0 { a.0[l] } else { b.0[l] }))
}

/// The gains, models and limits of the lanes' loops.
#[derive(Clone, Copy, Debug)]
struct Params {
    k_rate: [F; 3],
    k_rate_d: [F; 3],
    /// The body-rate loop has its derivative part (`rate_loop_is_pd`).
    pd: Bits,
    /// The controller model's inertia.
    inertia: M3,
    /// The controller model's gravity, k_h and drag coefficients (the prediction's).
    gravity: F,
    k_h: F,
    drag: [F; 3],
    /// The body-rate loop's period, s.
    period: F,
    /// The plant's mass, kg (the thrust command's newtons).
    mass: F,
    /// The mixer's inverse allocation.
    inverse: [[F; 4]; 4],
    f_min: F,
    f_max: F,
    thrust_coeff: F,
    /// The squared speed, body rate and distance from the reference above which the lane's
    /// own checks decide: a relative margin of 10⁻⁶ below the limits', far beyond the
    /// rounding of the squares summed here in another order than the run's norms.
    speed2: F,
    rate2: F,
    distance2: F,
}

impl Params {
    fn of(sims: [&RigidSim; WIDTH]) -> Self {
        let f = |g: &dyn Fn(&RigidSim) -> Real| F(from_fn(|l| g(sims[l])));
        let below = |x: Real| x * (1.0 - 1e-6) * (x * (1.0 - 1e-6));
        let mixer = |s: &RigidSim| s.setup().mixer.params().clone();
        Params {
            k_rate: from_fn(|i| f(&|s| s.setup().controller.gains.k_rate[i])),
            k_rate_d: from_fn(|i| f(&|s| s.setup().controller.gains.k_rate_d[i])),
            pd: sims.map(|s| u64::from(s.setup().controller.rate_loop_is_pd())),
            inertia: from_fn(|i| from_fn(|j| f(&|s| s.setup().controller.model.inertia[(i, j)]))),
            gravity: f(&|s| s.setup().controller.model.gravity),
            k_h: f(&|s| s.setup().controller.model.k_h),
            drag: from_fn(|i| f(&|s| s.setup().controller.model.drag[i])),
            period: f(&|s| s.setup().sim.rate_loop_every.max(1) as Real * s.setup().sim.physics_dt),
            mass: f(&|s| s.setup().plant.params.mass),
            inverse: from_fn(|i| from_fn(|j| f(&|s| s.setup().mixer.inverse()[(i, j)]))),
            f_min: f(&|s| {
                let p = mixer(s);
                p.thrust_coeff * p.speed_min * p.speed_min
            }),
            f_max: f(&|s| {
                let p = mixer(s);
                p.thrust_coeff * p.speed_max * p.speed_max
            }),
            thrust_coeff: f(&|s| mixer(s).thrust_coeff),
            speed2: f(&|s| below(s.setup().sim.limits.max_speed)),
            rate2: f(&|s| below(s.setup().sim.limits.max_body_rate)),
            distance2: f(&|s| below(s.setup().sim.limits.max_distance)),
        }
    }
}

/// The loops' state in lanes: the high-level command, the body-rate loop's and the
/// mixer's outputs, the gyro of the last update (the PD form's difference), the reference
/// position of the last tick (the distance check's).
#[derive(Clone, Copy, Debug)]
struct Loops {
    thrust_cmd: F,
    rates_des: [F; 3],
    rates_dot_des: [F; 3],
    torque: [F; 3],
    rotor_cmd: [F; 4],
    saturated: Bits,
    last_gyro: [F; 3],
    have_last: Bits,
    ref_pos: [F; 3],
    /// Rate-loop updates at which each lane's mixer saturated.
    saturated_updates: [u64; WIDTH],
}

impl Loops {
    fn of(sims: [&RigidSim; WIDTH]) -> Self {
        let f = |g: &dyn Fn(&RigidSim) -> Real| F(from_fn(|l| g(sims[l])));
        let c = |s: &RigidSim| s.loops.command;
        Loops {
            thrust_cmd: f(&|s| c(s).thrust_cmd),
            rates_des: from_fn(|i| f(&|s| c(s).rates_des[i])),
            rates_dot_des: from_fn(|i| f(&|s| c(s).rates_dot_des[i])),
            torque: from_fn(|i| f(&|s| s.loops.torque_cmd[i])),
            rotor_cmd: from_fn(|i| f(&|s| s.loops.rotor_cmd[i])),
            saturated: sims.map(|s| u64::from(s.loops.saturated)),
            last_gyro: from_fn(|i| f(&|s| s.loops.last_gyro.map_or(0.0, |g| g[i]))),
            have_last: sims.map(|s| u64::from(s.loops.last_gyro.is_some())),
            ref_pos: from_fn(|i| f(&|s| s.last_ref_pos[i])),
            saturated_updates: sims.map(|s| s.loops.saturated_updates),
        }
    }

    /// Lane `l`'s new high-level command and reference position, from its run.
    fn load_command(&mut self, l: usize, sim: &RigidSim) {
        let c = &sim.loops.command;
        self.thrust_cmd.0[l] = c.thrust_cmd;
        for i in 0..3 {
            self.rates_des[i].0[l] = c.rates_des[i];
            self.rates_dot_des[i].0[l] = c.rates_dot_des[i];
            self.ref_pos[i].0[l] = sim.last_ref_pos[i];
        }
    }

    /// Lane `l`'s run brought up to date: its state `x`, the loops' outputs.
    fn sync(&self, sim: &mut RigidSim, x: &State, l: usize) {
        let v3 = |a: &[F; 3]| Vec3::new(a[0].0[l], a[1].0[l], a[2].0[l]);
        sim.state = scatter(x, l);
        let loops = &mut sim.loops;
        loops.torque_cmd = v3(&self.torque);
        loops.rotor_cmd = Vec4::from_fn(|i, _| self.rotor_cmd[i].0[l]);
        loops.saturated = self.saturated[l] != 0;
        loops.saturated_updates = self.saturated_updates[l];
        loops.last_gyro = (self.have_last[l] != 0).then(|| v3(&self.last_gyro));
    }
}

/// What one step of the lanes gives besides the state: the lanes whose mixer saturated at
/// this update, and the lanes whose own checks must decide.
struct Flags {
    saturated: Bits,
    check: Bits,
}

/// The body-rate loop's inputs at a step: the lanes where it runs, their gyros' noise.
struct Update {
    due: Bits,
    noise: [F; 3],
}

/// One whole step of the lanes: the body-rate loop and mixer where they are due, then the
/// physics, its state into `x`; the loops' outputs into `lp`.
#[inline(always)]
fn whole_step(p: &Params, plant: &Plant, lp: &mut Loops, x: &mut State, update: &Update, h: Real) -> Flags {
    let (zero, due, noise) = (F::splat(0.0), &update.due, &update.noise);
    // The body-rate loop on the gyro: `CascadedController::rate_loop` and `rate_loop_pd`.
    let gyro: [F; 3] = each(|i| x.rates[i] + noise[i]);
    let rates_dot: [F; 3] = each(|i| pick(&lp.have_last, (gyro[i] - lp.last_gyro[i]) / p.period, zero));
    let acc: [F; 3] = each(|i| {
        let acc = p.k_rate[i] * (lp.rates_des[i] - gyro[i]) + lp.rates_dot_des[i];
        pick(&p.pd, acc + p.k_rate_d[i] * (lp.rates_dot_des[i] - rates_dot[i]), acc)
    });
    let (ja, wjw) = (mat_vec(&p.inertia, &acc), cross(&gyro, &mat_vec(&p.inertia, &gyro)));
    let torque: [F; 3] = each(|i| ja[i] + wjw[i]);
    // The mixer (`Mixer::mix`): the yaw torque scaled down first, then each rotor clipped.
    let thrust = p.mass * lp.thrust_cmd;
    let m = &p.inverse;
    let base: [F; 4] = each(|i| m[i][0] * thrust + m[i][1] * torque[0] + m[i][2] * torque[1]);
    let yaw: [F; 4] = each(|i| m[i][3] * torque[2]);
    let mut s = F::splat(1.0);
    for (b, y) in base.iter().zip(&yaw) {
        let t = *b + *y;
        let up: Bits = each(|l| u64::from(y.0[l] > 0.0) & u64::from(t.0[l] > p.f_max.0[l]));
        let down: Bits = each(|l| (up[l] ^ 1) & u64::from(y.0[l] < 0.0) & u64::from(t.0[l] < p.f_min.0[l]));
        // The divisions only where a lane's yaw torque must be scaled down (seldom).
        if up.iter().zip(&down).fold(0, |any, (u, d)| any | u | d) != 0 {
            let (to_max, to_min) = ((p.f_max - *b) / *y, (p.f_min - *b) / *y);
            for l in 0..WIDTH {
                if up[l] != 0 {
                    s.0[l] = s.0[l].min(to_max.0[l].max(0.0));
                } else if down[l] != 0 {
                    s.0[l] = s.0[l].min(to_min.0[l].max(0.0));
                }
            }
        }
    }
    let mut saturated: Bits = each(|l| u64::from(s.0[l] < 1.0));
    let mut f = [zero; 4];
    for i in 0..4 {
        let fi = base[i] + s * yaw[i];
        let high: Bits = each(|l| u64::from(fi.0[l] > p.f_max.0[l]));
        let low: Bits = each(|l| u64::from(fi.0[l] < p.f_min.0[l]));
        saturated = each(|l| saturated[l] | high[l] | low[l]);
        f[i] = pick(&high, p.f_max, pick(&low, p.f_min, fi));
    }
    let speeds: [F; 4] = each(|i| (f[i] / p.thrust_coeff).map(Real::sqrt));
    // The outputs where the loop ran.
    let pd_due: Bits = each(|l| due[l] & p.pd[l]);
    for i in 0..3 {
        lp.torque[i] = pick(due, torque[i], lp.torque[i]);
        lp.last_gyro[i] = pick(&pd_due, gyro[i], lp.last_gyro[i]);
    }
    for (cmd, speed) in lp.rotor_cmd.iter_mut().zip(speeds) {
        *cmd = pick(due, speed, *cmd);
    }
    lp.have_last = each(|l| lp.have_last[l] | pd_due[l]);
    lp.saturated = each(|l| if due[l] != 0 { saturated[l] } else { lp.saturated[l] });
    // The physics, and what the checks look at.
    let next = plant.rk4(x, h, &lp.rotor_cmd);
    let sq = |a: &[F; 3]| a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    let (v2, w2) = (sq(&next.vel), sq(&next.rates));
    let d2 = sq(&each(|i| next.pos[i] - lp.ref_pos[i]));
    let sum = [&next.pos[..], &next.vel, &next.att, &next.rates, &next.rotors]
        .iter()
        .flat_map(|a| a.iter())
        .fold(zero, |s, x| s + *x);
    let check = each(|l| {
        u64::from(
            !sum.0[l].is_finite() || v2.0[l] > p.speed2.0[l] || w2.0[l] > p.rate2.0[l] || d2.0[l] > p.distance2.0[l],
        )
    });
    *x = next;
    Flags { saturated: each(|l| due[l] & saturated[l]), check }
}

kernel_fn! {
    /// [`whole_step`] with `kernel`.
    fn step(p: &Params, plant: &Plant, lp: &mut Loops, x: &mut State, update: &Update, h: Real) -> Flags {
        whole_step(p, plant, lp, x, update, h)
    }
}

/// The high-level tick's prediction in lanes: position, velocity, attitude (w, i, j, k).
#[derive(Clone, Copy, Debug)]
struct Predicted {
    pos: [F; 3],
    vel: [F; 3],
    att: [F; 4],
}

/// The controller model's acceleration at velocity `vel` and attitude `att` under the
/// thrust command `thrust`, as `RigidSim::predict` forms it.
#[inline(always)]
fn model_accel(p: &Params, vel: &[F; 3], att: &[F; 4], thrust: F) -> [F; 3] {
    let r = rotation(att);
    let s: [F; 3] = each(|i| r[i][0] + r[i][1]);
    let vh = vel[0] * s[0] + vel[1] * s[1] + vel[2] * s[2];
    let c = thrust + p.k_h * vh * vh;
    // `drag_accel`: R (D ∘ Rᵀ v).
    let vb = mat_tr_vec(&r, vel);
    let d = mat_vec(&r, &each(|i| p.drag[i] * vb[i]));
    [c * r[0][2] - 0.0 - d[0], c * r[1][2] - 0.0 - d[1], c * r[2][2] - p.gravity - d[2]]
}

/// `RigidSim::predict` of the lanes: midpoint substeps of length `h` under the commands
/// `cmds` (thrust, body rates), one per substep.
#[inline(always)]
fn predict_lanes(p: &Params, x: &mut Predicted, h: F, cmds: &[(F, [F; 3])]) {
    let half = h * 0.5;
    for (thrust, w) in cmds {
        let rate = [w[0] * 0.5, w[1] * 0.5, w[2] * 0.5];
        let a0 = model_accel(p, &x.vel, &x.att, *thrust);
        let mid_vel: [F; 3] = each(|i| x.vel[i] + a0[i] * half);
        let q0 = quat_rate(&x.att, &rate);
        let mid_att = normalized(each(|i| x.att[i] + q0[i] * half));
        let a1 = model_accel(p, &mid_vel, &mid_att, *thrust);
        let q1 = quat_rate(&mid_att, &rate);
        for i in 0..3 {
            x.pos[i] = x.pos[i] + mid_vel[i] * h;
            x.vel[i] = x.vel[i] + a1[i] * h;
        }
        x.att = normalized(each(|i| x.att[i] + q1[i] * h));
    }
}

kernel_fn! {
    /// [`predict_lanes`] with `kernel`.
    fn predict(p: &Params, x: &mut Predicted, h: F, cmds: &[(F, [F; 3])]) -> () {
        predict_lanes(p, x, h, cmds)
    }
}

/// The high-level ticks of the lanes `pending`, whose delayed estimates are `est`: the
/// estimates predicted in lanes where their substeps are the first pending lane's (each
/// lane's own prediction elsewhere), then each lane's tick; its command into `lp`.
fn ticks(
    lanes: &mut [crate::sim::lanes::Lane<RigidSim>],
    pending: &Mask,
    est: &[RigidState; WIDTH],
    p: &Params,
    lp: &mut Loops,
    cmds: &mut Vec<(F, [F; 3])>,
    kernel: Kernel,
) {
    let Some(first) = pending.iter().position(|&p| p) else { return };
    let (n, h0) = lanes[first].sim.prediction_steps();
    let steps: [(usize, Real); WIDTH] = from_fn(|l| if pending[l] { lanes[l].sim.prediction_steps() } else { (n, h0) });
    let together: Mask = from_fn(|l| pending[l] && steps[l].0 == n);
    let pick = |l: usize| if together[l] { l } else { first };
    let h = F::gather(|l| steps[pick(l)].1);
    cmds.clear();
    {
        let ro: &[crate::sim::lanes::Lane<RigidSim>] = lanes;
        let mut walks: [_; WIDTH] = from_fn(|l| ro[pick(l)].sim.prediction_commands(n, h.0[l]));
        for _ in 0..n {
            let c: [(Real, Vec3); WIDTH] = from_fn(|l| walks[l].next().unwrap_or_default());
            cmds.push((F::gather(|l| c[l].0), from_fn(|i| F::gather(|l| c[l].1[i]))));
        }
    }
    let g = gather(&from_fn(|l| &est[pick(l)]));
    let mut x = Predicted { pos: g.pos, vel: g.vel, att: g.att };
    predict(kernel, p, &mut x, h, cmds);
    for l in (0..WIDTH).filter(|&l| pending[l]) {
        let sim = &mut lanes[l].sim;
        let predicted = if together[l] {
            let (v3, w) = (|a: &[F; 3]| Vec3::new(a[0].0[l], a[1].0[l], a[2].0[l]), &cmds[n - 1].1);
            let att = nalgebra::Quaternion::new(x.att[0].0[l], x.att[1].0[l], x.att[2].0[l], x.att[3].0[l]);
            RigidState { pos: v3(&x.pos), vel: v3(&x.vel), att: Quat::new_unchecked(att), rates: v3(w), ..est[l] }
        } else {
            sim.predict(est[l])
        };
        sim.high_level_from(&predicted);
        lp.load_command(l, sim);
    }
}

/// Flies `sims` (at most [`WIDTH`], at least two) to their ends with their loops in lanes,
/// where the batched step covers every one of them, without obstacles, at one physics
/// step and from one step; gives them back otherwise. Lane `i`'s rows go to
/// `sink(i, row)` in order.
pub(super) fn fly_group(
    sims: Vec<RigidSim>,
    kernel: Kernel,
    sink: &mut dyn FnMut(usize, &[Real]),
) -> Result<Flown<RigidSim>, Vec<RigidSim>> {
    let n = sims.len();
    let Some(first) = sims.first() else { return Err(sims) };
    let (dt, from) = (first.setup().sim.physics_dt, first.step);
    let covered = |s: &RigidSim| {
        lane_plant(s).is_some()
            && s.obstacles.is_none()
            && s.status.is_none()
            && s.step == from
            && s.setup().sim.physics_dt == dt
    };
    if !(2..=WIDTH).contains(&n) || !sims.iter().all(covered) {
        return Err(sims);
    }
    // A short group padded with its first lane, whose copies are never flown.
    let pad = |l: usize| if l < n { l } else { 0 };
    let group: [&RigidSim; WIDTH] = from_fn(|l| &sims[pad(l)]);
    let plants: Vec<_> = group.iter().filter_map(|s| lane_plant(s)).collect();
    let Ok(plants) = <[_; WIDTH]>::try_from(plants) else { return Err(sims) };
    let plant = Plant::of(&plants);
    let params = Params::of(group);
    let mut lp = Loops::of(group);
    let mut x = gather(&group.map(|s| &s.state));
    let mut capture: [u64; WIDTH] = group.map(|s| s.delayed_step(s.capture_tick));
    let mut est: [RigidState; WIDTH] = group.map(|s| s.state);
    let mut cmds = Vec::new();
    let mut lanes = start_lanes(sims, sink);
    let mut alive: Mask = from_fn(|l| l < n && lanes[l].status.is_none());
    loop {
        // What falls due before the physics, lane by lane: the end, the high-level tick,
        // the gyro's noise.
        let (mut due, mut noise, mut pending) = ([0; WIDTH], [F::splat(0.0); 3], [false; WIDTH]);
        for l in 0..n {
            if !alive[l] {
                continue;
            }
            let lane = &mut lanes[l];
            let sim = &mut lane.sim;
            if sim.step >= sim.total_steps {
                sim.status = Some(ExitStatus::Completed);
                lp.sync(sim, &x, l);
                lane.finish_step(Some(ExitStatus::Completed), l, sink);
                alive[l] = false;
                continue;
            }
            if sim.loops.high_level_due(sim.step) {
                sim.state = scatter(&x, l);
                if sim.predicts() {
                    est[l] = sim.delayed_estimate();
                    pending[l] = true;
                } else {
                    sim.high_level();
                    lp.load_command(l, sim);
                }
            }
            if sim.loops.rate_loop_due(sim.step) {
                due[l] = 1;
                let g = sim.gyro_noise();
                for (n, g) in noise.iter_mut().zip(g.iter()) {
                    n.0[l] = *g;
                }
            }
        }
        if !alive.contains(&true) {
            break;
        }
        ticks(&mut lanes, &pending, &est, &params, &mut lp, &mut cmds, kernel);
        let update = Update { due, noise };
        let flags = step(kernel, &params, &plant, &mut lp, &mut x, &update, dt);
        // What falls due after it: the delayed state's capture, the checks, the log.
        for l in 0..n {
            if !alive[l] {
                continue;
            }
            let lane = &mut lanes[l];
            let sim = &mut lane.sim;
            lp.saturated_updates[l] += flags.saturated[l];
            sim.step += 1;
            if sim.step == capture[l] {
                sim.state = scatter(&x, l);
                sim.capture_delayed();
                capture[l] = sim.delayed_step(sim.capture_tick);
            }
            let mut status = None;
            if flags.check[l] != 0 {
                sim.state = scatter(&x, l);
                status = sim.check_divergence().map(|cause| ExitStatus::Diverged { t: sim.time(), cause });
            }
            if status.is_none() && sim.step >= sim.total_steps {
                status = Some(ExitStatus::Completed);
            }
            if status.is_some() {
                sim.status = status;
            }
            // A row falls due on the grid or at the end; on the other steps the grid counts.
            if lane.grid.until_log == 1 || status.is_some() {
                lp.sync(sim, &x, l);
                lane.finish_step(status, l, sink);
                alive[l] = lane.status.is_none();
            } else {
                lane.grid.until_log -= 1;
            }
        }
    }
    let statuses = lanes.iter().map(|l| l.status.unwrap_or(ExitStatus::Completed)).collect();
    Ok((lanes.into_iter().map(|l| l.sim).collect(), statuses))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::presets;

    fn of(preset: &str, sets: &[&str]) -> RigidSim {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let setup = presets::get(preset).ok().and_then(|s| s.with_assignments(&sets).ok());
        let rigid = setup.and_then(|s| s.validate().ok()).and_then(|s| s.into_rigid().ok());
        RigidSim::new(rigid.expect("the preset with these assignments is a valid rigid-drag run"))
    }

    fn sim(sets: &[&str]) -> RigidSim {
        of("faessler-circle", sets)
    }

    /// The preset's variants fly with their loops in lanes (so the lanes tests hold this
    /// form to the single runs); a group it does not cover comes back whole, untouched.
    #[test]
    fn covers_the_circles_variants_and_gives_back_the_others() {
        let mut rows = 0;
        let group = vec![sim(&["sim.duration=0.1"]), sim(&["sim.duration=0.1", "controller.k_tilt=8"])];
        let flown = fly_group(group, Kernel::best(), &mut |_, _| rows += 1);
        let Ok((sims, statuses)) = flown else { panic!("the circle's variants are covered") };
        assert_eq!(statuses, [ExitStatus::Completed; 2]);
        assert!(sims.iter().all(|s| s.step == 400) && rows == 2 * 11);
        let lone = vec![sim(&["sim.duration=0.1"])];
        let drag = vec![sim(&[]), of("faessler-circle-rotor-drag", &[])];
        for group in [lone, drag] {
            let n = group.len();
            let Err(back) = fly_group(group, Kernel::best(), &mut |_, _| rows += 1) else { panic!("not covered") };
            assert!(back.len() == n && back.iter().all(|s| s.step == 0) && rows == 22);
        }
    }
}
