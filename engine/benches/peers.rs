//! quadflat's closed loop beside the peers' figures, measured in one session:
//! `cargo bench -p quadflat-engine --bench peers`. It flies `faessler-circle` for 300 s
//! (1.2 M steps of the whole closed loop: RK4 at 4 kHz, rate loop, mixer, rotor lag, gyro
//! noise, the 55 Hz high level with prediction, metrics) three times, then eight 2 s
//! variants of `faessler-circle` and of `nguyen-waypoints-wind` in batched lanes and one
//! after another, alternating seven times, and prints steps per second beside the
//! peers' figures given in `QUADFLAT_PEER_L2F` and `QUADFLAT_PEER_ROTORPY` (steps per
//! second, comma-separated, measured by you just before; the project ships no peer code).
//! The README's performance chapter says how the peers were built and run.

use quadflat_engine::scenario::{overrides, presets};
use quadflat_engine::sim::{DynSimulation, RigidSim, lanes};
use std::time::Instant;

fn setup(sets: &[(&str, String)]) -> Option<quadflat_engine::sim::rigid::RigidSetup> {
    let mut s = presets::get("faessler-circle").ok()?;
    for (path, value) in sets {
        s = overrides::apply(&s, path, value).ok()?;
    }
    s.validate().ok()?.into_rigid().ok()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn peer(var: &str) -> Vec<f64> {
    std::env::var(var).unwrap_or_default().split(',').filter_map(|x| x.trim().parse().ok()).collect()
}

fn main() {
    let Some(long) = setup(&[("sim.duration", "300".into())]) else { return };
    let mut single = Vec::new();
    for _ in 0..3 {
        let mut sim = RigidSim::new(long.clone());
        let t = Instant::now();
        DynSimulation::run_rows(&mut sim, &mut |_| {});
        single.push(sim.steps() as f64 / t.elapsed().as_secs_f64());
    }
    // Batches, alternating with the same variants one after another seven times (the
    // machine's speed drifts; each round's ratio is of two runs seconds apart).
    let batch = |preset: &str, key: &str, value: &dyn Fn(usize) -> String| -> Option<(f64, f64, f64)> {
        let variants: Vec<_> = (0..8)
            .map(|i| {
                let s = presets::get(preset).ok()?;
                let s = overrides::apply(&s, "sim.duration", "2")
                    .and_then(|s| overrides::apply(&s, key, &value(i)))
                    .ok()?;
                s.validate().ok()
            })
            .collect::<Option<_>>()?;
        let (mut laned, mut alone, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..7 {
            let t = Instant::now();
            let outcomes = lanes::run_setups(variants.clone(), &mut |_, _| {});
            let lanes_s = t.elapsed().as_secs_f64();
            let steps: u64 = outcomes.iter().map(|o| o.steps).sum();
            let t = Instant::now();
            for v in &variants {
                v.clone().simulate().run_rows(&mut |_| {});
            }
            let alone_s = t.elapsed().as_secs_f64();
            laned.push(steps as f64 / lanes_s);
            alone.push(steps as f64 / alone_s);
            ratio.push(alone_s / lanes_s);
        }
        Some((median(laned), median(alone), median(ratio)))
    };
    let rigid = batch("faessler-circle", "controller.k_tilt", &|i| format!("{}", 8 + i));
    let euler = batch("nguyen-waypoints-wind", "controller.attitude_gains.kp", &|i| format!("[{0},{0},9]", 18 + i));
    let m = |x: f64| if x >= 1e5 { format!("{:.2} M", x / 1e6) } else { format!("{x:.0}") };
    println!("| who | steps/s |\n|---|---|");
    println!(
        "| quadflat, faessler-circle 300 s, closed loop | {} |",
        single.iter().map(|&x| m(x)).collect::<Vec<_>>().join(", ")
    );
    for (name, figures) in [("faessler-circle", rigid), ("nguyen-waypoints-wind", euler)] {
        let Some((laned, alone, ratio)) = figures else { continue };
        println!(
            "| quadflat, 8 × 2 s {name} variants in lanes ({}) | {} (one after another: {}; {ratio:.2} ×, median of 7 rounds) |",
            lanes::Kernel::best().name(),
            m(laned),
            m(alone),
        );
    }
    for (name, var) in [("L2F bare step", "QUADFLAT_PEER_L2F"), ("RotorPy", "QUADFLAT_PEER_ROTORPY")] {
        let figures = peer(var);
        if figures.is_empty() {
            println!("| {name} | not given (set {var}) |");
        } else {
            let ratio = median(single.clone()) / median(figures.clone());
            println!(
                "| {name} | {} (quadflat's closed loop: {ratio:.2} ×) |",
                figures.iter().map(|&x| m(x)).collect::<Vec<_>>().join(", ")
            );
        }
    }
}
