//! Spring-leg speed: the hybrid hopping simulation with its controller and events (target
//! ≥ 1 million steps per second), planning one stance (target ≤ 1 ms, so the playground
//! can replan on every drag), and a drag of `leg-hopping-path`'s last foothold from the edit
//! to its completed flight (validate, what changed, resume from the checkpoint, fly to the
//! end; target ≤ 16 ms), beside the same run flown from 0.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use quadflat_engine::control::hopping::{HopController, HopControllerParams};
use quadflat_engine::math::Vec3;
use quadflat_engine::model::spring_leg::LegParams;
use quadflat_engine::sim::hopping::{HopSim, ThrustPilot, run_hopping};
use quadflat_engine::traj::stance::{StanceRequest, plan_stance};
use std::hint::black_box;

fn hopping(c: &mut Criterion) {
    let leg = LegParams::reference_hopper();
    let fly = || {
        let mut sim = HopSim::new(leg, 0.8, 1e-4, Vec3::new(0.0, 0.0, 0.6), Vec3::zeros(), Vec3::z());
        let mut ctrl = HopController::new(leg, HopControllerParams::reference(vec![[0.0, 0.0]]));
        run_hopping(&mut sim, &mut ctrl, &mut ThrustPilot, 20.0, 10, |s| {
            black_box(s);
        })
    };
    let steps = fly().steps as u64;
    let mut g = c.benchmark_group("hopping");
    g.throughput(Throughput::Elements(steps));
    g.bench_function("ten_hops_in_place_10khz", |b| b.iter(|| black_box(fly().hops)));
    g.finish();

    // The full vehicle: rigid body with rotors, the cascade at 1 kHz, body rates and mixer
    // at 10 kHz (the `leg-hopping` preset).
    let setup = match quadflat_engine::scenario::presets::leg_hopping().validate() {
        Ok(quadflat_engine::scenario::Setup::Leg(setup)) => setup,
        other => {
            eprintln!("the leg-hopping preset does not give a leg setup: {:?}", other.err());
            return;
        }
    };
    let fly_vehicle = || {
        quadflat_engine::sim::leg::run_leg(&setup, |s| {
            black_box(s);
        })
    };
    let steps = fly_vehicle().steps as u64;
    let mut g = c.benchmark_group("hopping");
    g.throughput(Throughput::Elements(steps));
    g.bench_function("vehicle_ten_hops_in_place_10khz", |b| b.iter(|| black_box(fly_vehicle().hops)));
    g.finish();

    let l0 = leg.rest_length;
    let a = 0.02f64;
    let (r0, v0) = (Vec3::new(-l0 * libm::sin(a), 0.0, l0 * libm::cos(a)), Vec3::new(0.1, 0.0, -1.4));
    let (r1, v1) = (Vec3::new(l0 * libm::sin(a), 0.0, l0 * libm::cos(a)), Vec3::new(0.1, 0.0, 1.4));
    let bias = Vec3::new(0.0, 0.0, 0.6 * leg.mass * leg.gravity);
    let req = StanceRequest::with_end_thrust(&leg, [(r0, v0), (r1, v1)], &bias, 0.125);
    let limits = HopControllerParams::reference(Vec::new()).limits;
    if let Err(e) = plan_stance(&leg, &limits, &req) {
        eprintln!(
            "warning: the benchmark's stance is infeasible ({e}); the figure times the check up to the violation"
        );
    }
    let mut g = c.benchmark_group("stance");
    g.bench_function("plan_and_check_200_samples", |b| {
        b.iter(|| black_box(plan_stance(&leg, &limits, black_box(&req)).map(|p| p.peak_thrust_n)))
    });
    g.finish();
}

fn foothold_drag(c: &mut Criterion) {
    use quadflat_engine::scenario::leg::LegTaskSpec;
    use quadflat_engine::sim::{Checkpoints, run_checkpointed};
    let before = quadflat_engine::scenario::presets::leg_hopping_path();
    let mut after = before.clone();
    if let Some(LegTaskSpec::Hopping { footholds, .. }) = after.leg.as_mut().map(|l| &mut l.task)
        && let Some(f) = footholds.last_mut()
    {
        f[1] += 0.05;
    }
    let Ok(before_setup) = before.validate() else {
        eprintln!("leg-hopping-path does not validate");
        return;
    };
    // The run before the drag, with its checkpoints (the playground's interval).
    let mut checkpoints = Checkpoints::new(1024);
    let mut rows = Vec::new();
    let fly = |sim: &mut dyn quadflat_engine::sim::DynSimulation, ck: &mut Checkpoints, rows: &mut Vec<f64>| {
        let mut sink = |row: &[f64]| {
            rows.extend_from_slice(row);
            Ok::<(), std::convert::Infallible>(())
        };
        matches!(run_checkpointed(sim, ck, &mut sink, &mut || false), Ok(Some(_)))
    };
    let mut old = before_setup.vehicle().simulate();
    let width = old.columns().len();
    fly(&mut *old, &mut checkpoints, &mut rows);
    let mut g = c.benchmark_group("foothold_drag");
    g.bench_function("leg_hopping_path_last_foothold_resumed", |b| {
        b.iter(|| {
            let Ok(setup) = after.validate() else { return false };
            let change = quadflat_engine::scenario::change(&before, &before_setup, &after, &setup);
            let mut sim = setup.vehicle().simulate();
            let mut ck = checkpoints.clone();
            let at = ck.resume(&change, after.sim.physics_dt, &mut *sim);
            let mut kept = rows[..at.rows * width].to_vec();
            black_box(fly(&mut *sim, &mut ck, &mut kept))
        })
    });
    g.bench_function("leg_hopping_path_last_foothold_from_0", |b| {
        b.iter(|| {
            let Ok(setup) = after.validate() else { return false };
            let mut sim = setup.vehicle().simulate();
            let mut ck = Checkpoints::new(1024);
            let mut all = Vec::new();
            black_box(fly(&mut *sim, &mut ck, &mut all))
        })
    });
    g.finish();
}

criterion_group!(benches, hopping, foothold_drag);
criterion_main!(benches);
