//! What the flatness-map inspector adds to a playback frame (target: at most 0.5 ms): the
//! chain at a new playhead ([`quadflat::inspector::inspect`]) and one offscreen UI pass of
//! its panel, for each model.

use criterion::{Criterion, criterion_group, criterion_main};
use egui_kittest::Harness;
use quadflat::gui::panels::inspector;
use quadflat::playground::Playground;
use std::hint::black_box;

fn inspector_frame(c: &mut Criterion) {
    let mut group = c.benchmark_group("inspector_frame");
    // The harness's own pass (accesskit included), to subtract.
    let mut empty = Harness::new_ui(|ui| {
        ui.label("empty");
    });
    group.bench_function("empty_pass", |b| b.iter(|| empty.step()));
    for preset in ["faessler-circle", "nguyen-waypoints", "leg-stance-3d"] {
        let Ok(pg) = Playground::from_preset(preset) else { return };
        let end = pg.run().trace.t().last().copied().unwrap_or(1.0);
        let mut t = 0.0;
        let mut harness = Harness::new_ui(move |ui| {
            // A new playhead every frame, as during playback.
            t = (t + 0.0167) % end;
            let ins = quadflat::inspector::inspect(&pg, t);
            black_box(inspector::ui(ui, &ins));
        });
        group.bench_function(preset, |b| b.iter(|| harness.step()));
    }
    group.finish();
}

criterion_group!(benches, inspector_frame);
criterion_main!(benches);
