//! Flatness-map speed (target: ≥ 5 million evaluations per second): the full rigid-drag
//! map — attitude, thrust, body rates, angular accelerations, torques — at 1000 points of
//! the lemniscate, drag on.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use quadflat_engine::flat::FlatOutput;
use quadflat_engine::flat::rigid_drag::{AxisHint, flat_map};
use quadflat_engine::scenario::presets;
use std::hint::black_box;

fn map(c: &mut Criterion) {
    let Ok(setup) = presets::faessler_lemniscate().validate().and_then(|s| s.into_rigid()) else { return };
    let traj = setup.trajectory.clone();
    let points: Vec<FlatOutput> = (0..1000).map(|k| traj.eval(3.0 + k as f64 * 0.013)).collect();
    let model = setup.controller.model.clone();
    let hint = AxisHint::default();
    let mut group = c.benchmark_group("flat_map");
    group.throughput(Throughput::Elements(points.len() as u64));
    group.bench_function("rigid_drag", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for f in &points {
                let m = flat_map(black_box(&model), black_box(f), &hint);
                acc += m.torque.x;
            }
            black_box(acc)
        })
    });
    group.bench_function("trajectory_eval_plus_map", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for k in 0..1000 {
                let f = traj.eval(black_box(3.0 + k as f64 * 0.013));
                acc += flat_map(&model, &f, &hint).torque.x;
            }
            black_box(acc)
        })
    });
    group.finish();
}

criterion_group!(benches, map);
criterion_main!(benches);
