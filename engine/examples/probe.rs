use quadflat_engine::scenario::{overrides, presets};
use quadflat_engine::sim::RigidSim;
fn main() {
    for name in ["faessler-circle", "faessler-lemniscate", "faessler-circle-ramp", "faessler-lemniscate-ramp"] {
        for comp in [false, true] {
            let s = presets::get(name).unwrap();
            let s = overrides::apply(&s, "controller.drag_compensation", if comp { "true" } else { "false" }).unwrap();
            let setup = s.validate().unwrap();
            let mut sim = RigidSim::new(setup.rigid);
            let t0 = std::time::Instant::now();
            let st = sim.run(|_| {});
            let m = sim.metrics();
            println!("{name} comp={comp} {:?} rmse={:.4} max={:.4} std={:.4} steps={} sat={:.3} {:.2}s", st.name(), m.rmse_m, m.max_error_m, m.std_error_m, sim.steps(), sim.saturation_fraction(), t0.elapsed().as_secs_f64());
        }
    }
}
