//! `quadflat sweep` throughput: eight variants of `faessler-circle` (10 s each, 40,000
//! physics steps) on one worker thread and on two (target: two at least 1.8× one on a
//! 2-core machine), in batched lanes (the default) and each alone (`--lanes 1`); and 64
//! variants of 10 s circles on one thread, both ways (target: 2.5× the single runs).
//! Criterion reports variants per second; × 40,000 gives steps per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use quadflat_engine::scenario::{overrides, presets};
use quadflat_engine::sweep::{cartesian, parse_axis};
use std::hint::black_box;

fn sweep(c: &mut Criterion) {
    let Ok(base) = presets::get("faessler-circle") else { return };
    let Ok(base) = overrides::apply(&base, "sim.duration", "10") else { return };
    let Ok(axis) = parse_axis("controller.kp[0]=6,7,8,9,10,11,12,13") else { return };
    let variants = cartesian(&[axis]);
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.throughput(Throughput::Elements(variants.len() as u64));
    for jobs in [1, 2] {
        for lanes in [quadflat_engine::sweep::DEFAULT_LANES, 1] {
            g.bench_function(format!("8_circles_10s_jobs_{jobs}_lanes_{lanes}"), |b| {
                b.iter(|| {
                    black_box(quadflat::sweep::run_all(&base, &variants, jobs, lanes, &mut |_, _| {}).map(|r| r.len()))
                })
            });
        }
    }
    g.finish();
    let Ok(axis) = parse_axis(&format!(
        "controller.kp[0]={}",
        (0..64).map(|i| format!("{}", 6.0 + 0.1 * f64::from(i))).collect::<Vec<_>>().join(",")
    )) else {
        return;
    };
    let variants = cartesian(&[axis]);
    let mut g = c.benchmark_group("sweep64");
    g.sample_size(10);
    g.throughput(Throughput::Elements(variants.len() as u64));
    for lanes in [quadflat_engine::sweep::DEFAULT_LANES, 1] {
        g.bench_function(format!("64_circles_10s_jobs_1_lanes_{lanes}"), |b| {
            b.iter(|| black_box(quadflat::sweep::run_all(&base, &variants, 1, lanes, &mut |_, _| {}).map(|r| r.len())))
        });
    }
    g.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
