//! Closed-loop simulation speed of the rigid-drag model (target: ≥ 2 million physics steps
//! per second on one core): RK4 at 4 kHz, body-rate loop and mixer every step, high-level
//! loop at 55 Hz with latency compensation, seeded sensor noise; and the same on the
//! per-rotor drag plant (target: at most 25 % slower than the constant D).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use quadflat_engine::scenario::{overrides, presets};
use quadflat_engine::sim::{EulerSim, RigidSim};
use std::hint::black_box;

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop");
    for name in
        ["faessler-circle", "faessler-lemniscate", "faessler-circle-rotor-drag", "faessler-lemniscate-rotor-drag"]
    {
        let s = presets::get(name).and_then(|s| overrides::apply(&s, "sim.duration", "2.0"));
        let Ok(setup) = s.and_then(|s| s.validate()).and_then(|s| s.into_rigid()) else { return };
        let steps = RigidSim::new(setup.clone()).total_steps();
        group.throughput(Throughput::Elements(steps));
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut sim = RigidSim::new(black_box(setup.clone()));
                black_box(sim.run(|_| {}));
                black_box(sim.metrics())
            })
        });
    }
    group.finish();
}

/// Euler model (target ≥ 2 M steps/s): RK4 at 1 kHz with wind drag and seeded turbulence,
/// rotor acceleration bounds, the combined strategy at 100 Hz with the flatness map.
fn euler_closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("euler_closed_loop");
    for name in ["nguyen-waypoints", "nguyen-waypoints-wind"] {
        let Ok(setup) = presets::get(name).and_then(|s| s.validate()).and_then(|s| s.into_euler()) else { return };
        let steps = EulerSim::new(setup.clone()).total_steps();
        group.throughput(Throughput::Elements(steps));
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut sim = EulerSim::new(black_box(setup.clone()));
                black_box(sim.run(|_| {}));
                black_box(sim.metrics())
            })
        });
    }
    group.finish();
}

/// The playground's edit loop (issue target ≤ 5 ms native): after a waypoint drag, replan
/// the 10 s `nguyen-waypoints` scenario and fly it at 1 kHz, keeping every 100 Hz sample.
fn replan_and_rerun(c: &mut Criterion) {
    let base = presets::nguyen_waypoints();
    let mut k = 0u32;
    c.bench_function("interactive/replan_and_rerun_nguyen_10s_1khz", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let mut s = base.clone();
            if let Some(tr) = &mut s.trajectory
                && let quadflat_engine::scenario::PathSpec::Waypoints { waypoints, .. } = &mut tr.path
            {
                waypoints[2].p[1] = 1.2 + 1e-3 * (k % 100) as f64;
            }
            let Ok(setup) = s.validate().and_then(|s| s.into_euler()) else { return 0 };
            let mut sim = EulerSim::new(setup);
            let mut samples = Vec::with_capacity(1001);
            sim.run(|x| samples.push(x.state.pos));
            black_box(samples.len())
        })
    });
}

/// The path `quadflat run` and the playground take: every model through
/// [`quadflat_engine::sim::DynSimulation::run_rows`], rows built and checked finite.
fn rows(c: &mut Criterion) {
    let mut group = c.benchmark_group("rows");
    for name in ["faessler-circle", "nguyen-waypoints-wind", "leg-hopping"] {
        let s = presets::get(name).and_then(|s| overrides::apply(&s, "sim.duration", "2.0"));
        let Ok(setup) = s.and_then(|s| s.validate()) else { return };
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut sim = black_box(setup.clone()).simulate();
                let mut n = 0usize;
                black_box(sim.run_rows(&mut |row| n += row.len()));
                black_box(n)
            })
        });
    }
    group.finish();
}

/// The variants of a bench: `preset` for 2 s with `key` = `value(i)` for variant `i`.
fn variants(preset: &str, key: &str, value: fn(usize) -> String, n: usize) -> Vec<quadflat_engine::scenario::Setup> {
    (0..n)
        .filter_map(|i| {
            let s = presets::get(preset).ok()?;
            let s = overrides::apply(&s, "sim.duration", "2.0").ok()?;
            let s = overrides::apply(&s, key, &value(i)).ok()?;
            s.validate().ok()
        })
        .collect()
}

/// Batched lanes (`sim::lanes`): 4 and 8 `faessler-circle` variants (k_tilt 8 … 15) and 8
/// `nguyen-waypoints-wind` variants (roll and pitch attitude gains 18 … 25) flown in
/// lockstep with each kernel the machine has, against the same variants one after
/// another (throughput: every lane's steps).
fn lanes(c: &mut Criterion) {
    use quadflat_engine::sim::lanes;
    let mut group = c.benchmark_group("lanes");
    let k_tilt: fn(usize) -> String = |i| format!("{}", 8 + i);
    let kp: fn(usize) -> String = |i| format!("[{0},{0},9]", 18 + i);
    let cases = [
        ("faessler-circle", "controller.k_tilt", k_tilt, 4usize),
        ("faessler-circle", "controller.k_tilt", k_tilt, 8),
        ("nguyen-waypoints-wind", "controller.attitude_gains.kp", kp, 8),
    ];
    for (preset, key, value, n) in cases {
        let setups = variants(preset, key, value, n);
        assert_eq!(setups.len(), n, "{preset}: {key}");
        let steps: u64 = setups
            .iter()
            .map(|s| {
                let mut sim = s.clone().simulate();
                sim.run_rows(&mut |_| {});
                sim.outcome().steps
            })
            .sum();
        group.throughput(Throughput::Elements(steps));
        for kernel in lanes::Kernel::available() {
            group.bench_function(format!("{preset}_x{n}_batched_{}", kernel.name()), |b| {
                b.iter(|| {
                    let mut rows = 0u64;
                    black_box(lanes::run_setups_with(black_box(setups.clone()), kernel, &mut |_, _| rows += 1));
                    rows
                })
            });
        }
        group.bench_function(format!("{preset}_x{n}_one_by_one"), |b| {
            b.iter(|| {
                for s in &setups {
                    let mut sim = black_box(s.clone()).simulate();
                    black_box(sim.run_rows(&mut |_| {}));
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, closed_loop, euler_closed_loop, replan_and_rerun, rows, lanes);
criterion_main!(benches);
