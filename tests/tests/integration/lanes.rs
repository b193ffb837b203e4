//! Batched lanes (`quadflat_engine::sim::lanes`): each lane of a batch of variants flies
//! its single run bit for bit — every logged row and the outcome — for batches of 1 to 8
//! variants of `faessler-circle` (gains, the body-rate loop's P and PD forms, drag, a
//! saturating mixer, mass, seeds, noise; four at a time with their loops in lanes too) and of
//! `nguyen-waypoints-wind` (gains, airframe drag, mass, seeds, wind, ideal actuation), with
//! every kernel the machine has (the baseline build and, where the CPU has it, AVX2). In
//! each set a lane made to diverge ends as its single run does while its neighbours
//! complete, and a lane the batched step does not cover (the per-rotor drag plant; an Euler
//! airframe without drag beside ones with it) flies in the same lockstep.

use quadflat_engine::scenario::{Setup, presets};
use quadflat_engine::sim::{RigidSim, lanes};

type Variant = (&'static str, Vec<String>);

fn with(preset: &'static str, sets: &[&str]) -> Variant {
    let mut v = vec!["sim.duration=1.5".to_string()];
    v.extend(sets.iter().map(|s| s.to_string()));
    (preset, v)
}

fn rigid_variants() -> Vec<Variant> {
    let c = "faessler-circle";
    vec![
        with(c, &[]),
        // The body-rate loop's P form (the preset's is PD); the lowest rotor speed above the
        // hover speed, so the mixer clips rotors to it at nearly every update.
        with(c, &["controller.k_tilt=8", "controller.k_rate_d=[0,0,0]", "vehicle.rotors.speed_min=1450"]),
        // The mixer saturates at more than half of its updates, at the highest speed.
        with(c, &["vehicle.drag.dx=0.3", "vehicle.drag.dz=0.1", "sim.seed=7", "vehicle.rotors.speed_max=1480"]),
        // Another delay: its prediction's substeps are not its neighbours'; the body-rate
        // loop at every fourth step, where its neighbours' run at every step.
        with(c, &["vehicle.mass=0.7", "sim.state_delay=0.0205", "sim.rate_loop_hz=1000"]),
        // Diverges: a tiny speed limit ends it early, its neighbours fly on.
        with(c, &["sim.limits.max_speed=0.5"]),
        // No latency compensation: no prediction.
        with(c, &["controller.kp=[6,6,9]", "sim.seed=99", "controller.latency_compensation=false"]),
        with("faessler-circle-rotor-drag", &[]),
        with(c, &["controller.drag_compensation=false", "sim.noise.gyro=0.02"]),
    ]
}

fn euler_variants() -> Vec<Variant> {
    let n = "nguyen-waypoints-wind";
    vec![
        with(n, &["sim.duration=3"]),
        with(
            n,
            &["sim.duration=3", "controller.attitude_gains.kp=[16,16,9]", "controller.torque_gains.kp=[150,150,150]"],
        ),
        with(n, &["sim.duration=3", "vehicle.aero.area=[0.03,0.02,0.08]", "wind.turbulence=2"]),
        with(n, &["sim.duration=3", "vehicle.mass=0.6", "sim.seed=5"]),
        // Diverges: a tiny speed limit ends it early, its neighbours fly on.
        with(n, &["sim.duration=3", "sim.limits.max_speed=0.3"]),
        with(n, &["sim.duration=3", "wind.speed=5", "wind.from_deg=90"]),
        // No airframe drag: not grouped with the lanes that have it.
        with(n, &["sim.duration=3", "vehicle.aero.area=[0,0,0]"]),
        with(n, &["sim.duration=3", "sim.actuation=ideal", "controller.strategy=flat_angle"]),
    ]
}

fn setup(preset: &str, sets: &[String]) -> Setup {
    presets::get(preset).unwrap().with_assignments(sets).unwrap().validate().unwrap()
}

fn bits(r: &[f64]) -> Vec<u64> {
    r.iter().map(|x| x.to_bits()).collect()
}

/// Every row of a single run, and its summary.
fn single(v: &Variant) -> (Vec<Vec<u64>>, String) {
    let mut sim = setup(v.0, &v.1).simulate();
    let mut rows = Vec::new();
    sim.run_rows(&mut |r| rows.push(bits(r)));
    (rows, serde_json::Value::Object(sim.outcome().summary()).to_string())
}

fn each_lane_flies_its_single_run(all: &[Variant]) {
    let singles: Vec<_> = all.iter().map(single).collect();
    // The diverging variant does diverge, early; the others complete.
    assert!(singles[4].1.contains("diverged"), "{}", singles[4].1);
    assert!(singles[4].0.len() < singles[0].0.len() / 2);
    for (i, s) in singles.iter().enumerate().filter(|(i, _)| *i != 4) {
        assert!(s.1.contains("\"completed\""), "variant {i}: {}", s.1);
    }
    // Every variant flies differently: a lane that read a neighbour's numbers would show.
    for i in 0..all.len() {
        for j in 0..i {
            assert!(singles[i].0 != singles[j].0, "variants {j} and {i} fly alike");
        }
    }
    let kernels = lanes::Kernel::available();
    for kernel in kernels {
        for n in 1..=all.len() {
            let setups: Vec<Setup> = all[..n].iter().map(|(p, s)| setup(p, s)).collect();
            let mut rows: Vec<Vec<Vec<u64>>> = vec![Vec::new(); n];
            let outcomes = lanes::run_setups_with(setups, kernel, &mut |i, r| rows[i].push(bits(r)));
            let k = kernel.name();
            for i in 0..n {
                assert_eq!(rows[i].len(), singles[i].0.len(), "{k}, batch of {n}, lane {i}: rows");
                if let Some(r) = (0..rows[i].len()).find(|&r| rows[i][r] != singles[i].0[r]) {
                    panic!("{k}, batch of {n}, lane {i} ({:?}): row {r} differs from its single run", all[i].1);
                }
                let summary = serde_json::Value::Object(outcomes[i].summary()).to_string();
                assert_eq!(summary, singles[i].1, "{k}, batch of {n}, lane {i}: outcome");
            }
        }
    }
}

#[test]
fn each_lane_of_a_rigid_batch_flies_its_single_run_bit_for_bit() {
    each_lane_flies_its_single_run(&rigid_variants());
}

#[test]
fn each_lane_of_an_euler_batch_flies_its_single_run_bit_for_bit() {
    each_lane_flies_its_single_run(&euler_variants());
}

/// A rigid batch and an Euler batch mixed in one call keep each setup's place.
#[test]
fn mixed_models_keep_their_places() {
    let all = [rigid_variants()[1].clone(), euler_variants()[1].clone(), rigid_variants()[3].clone()];
    let singles: Vec<_> = all.iter().map(single).collect();
    let mut rows: Vec<Vec<Vec<u64>>> = vec![Vec::new(); all.len()];
    let setups = all.iter().map(|(p, s)| setup(p, s)).collect();
    lanes::run_setups(setups, &mut |i, r| rows[i].push(bits(r)));
    for i in 0..all.len() {
        assert!(rows[i] == singles[i].0, "setup {i}");
    }
}

/// The machine's kernels: the baseline always, first; the best is the last.
#[test]
fn the_baseline_kernel_is_always_there() {
    let k = lanes::Kernel::available();
    assert_eq!(k[0], lanes::Kernel::BASELINE);
    assert_eq!(lanes::Kernel::best(), *k.last().unwrap());
    assert!(k.iter().all(|k| ["baseline", "avx2"].contains(&k.name())));
}

/// A batch whose lanes are already ended, or empty, returns at once.
#[test]
fn an_empty_batch_and_ended_lanes_return_at_once() {
    let kernel = lanes::Kernel::best();
    let (done, statuses) = lanes::run_rows(Vec::new(), kernel, &mut |_, _| {});
    assert!(done.is_empty() && statuses.is_empty());
    let rigid = setup("faessler-circle", &["sim.duration=0.2".into()]).into_rigid().unwrap();
    let mut sim = RigidSim::new(rigid);
    quadflat_engine::sim::DynSimulation::run_rows(&mut sim, &mut |_| {});
    let mut rows = 0;
    let (_, statuses) = lanes::run_rows(vec![sim], kernel, &mut |_, _| rows += 1);
    assert_eq!(rows, 0);
    assert_eq!(statuses.len(), 1);
}
