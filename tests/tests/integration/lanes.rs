//! Batched lanes (`quadflat_engine::sim::lanes`): each lane of a batch of variants flies
//! its single run bit for bit — every logged row and the outcome — for batches of 1 to 8
//! variants of `faessler-circle` (gains, drag, mass, seeds, the reference's speed), with a
//! lane made to diverge ending as its single run does while its neighbours complete, and
//! with a lane the batched step does not cover (the per-rotor drag plant) flown alone in
//! the same lockstep.

use quadflat_engine::scenario::presets;
use quadflat_engine::sim::{DynSimulation, RigidSim, lanes};

/// The variants, each a preset with `--set` overrides.
fn variants() -> Vec<(&'static str, Vec<String>)> {
    let base = |extra: &[&str]| {
        let mut v = vec!["sim.duration=1.5".to_string()];
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    vec![
        ("faessler-circle", base(&[])),
        ("faessler-circle", base(&["controller.k_tilt=8"])),
        ("faessler-circle", base(&["vehicle.drag.dx=0.3", "vehicle.drag.dz=0.1", "sim.seed=7"])),
        ("faessler-circle", base(&["vehicle.mass=0.7"])),
        // Diverges: a tiny speed limit ends it early, its neighbours fly on.
        ("faessler-circle", base(&["sim.limits.max_speed=0.5"])),
        ("faessler-circle", base(&["controller.kp=[6,6,9]", "sim.seed=99"])),
        ("faessler-circle-rotor-drag", base(&[])),
        ("faessler-circle", base(&["controller.drag_compensation=false", "sim.noise.gyro=0.02"])),
    ]
}

fn sim_of(preset: &str, sets: &[String]) -> RigidSim {
    let sc = presets::get(preset).unwrap().with_assignments(sets).unwrap();
    RigidSim::new(sc.validate().unwrap().into_rigid().unwrap())
}

/// Every row of a single run, and its summary.
fn single(preset: &str, sets: &[String]) -> (Vec<Vec<u64>>, String) {
    let mut sim = sim_of(preset, sets);
    let mut rows = Vec::new();
    DynSimulation::run_rows(&mut sim, &mut |r| rows.push(r.iter().map(|x| x.to_bits()).collect()));
    (rows, serde_json::Value::Object(DynSimulation::outcome(&sim).summary()).to_string())
}

#[test]
fn each_lane_of_a_batch_flies_its_single_run_bit_for_bit() {
    let all = variants();
    let singles: Vec<_> = all.iter().map(|(p, s)| single(p, s)).collect();
    // The diverging variant does diverge, early; the others complete.
    assert!(singles[4].1.contains("diverged"), "{}", singles[4].1);
    assert!(singles[4].0.len() < singles[0].0.len() / 2);
    for n in 1..=all.len() {
        let sims: Vec<RigidSim> = all[..n].iter().map(|(p, s)| sim_of(p, s)).collect();
        let mut rows: Vec<Vec<Vec<u64>>> = vec![Vec::new(); n];
        let (done, statuses) = lanes::run_rows(sims, &mut |i, r| rows[i].push(r.iter().map(|x| x.to_bits()).collect()));
        for i in 0..n {
            assert_eq!(rows[i].len(), singles[i].0.len(), "batch of {n}, lane {i}: rows");
            if let Some(k) = (0..rows[i].len()).find(|&k| rows[i][k] != singles[i].0[k]) {
                panic!("batch of {n}, lane {i} ({:?}): row {k} differs from its single run", all[i].1);
            }
            let summary = serde_json::Value::Object(DynSimulation::outcome(&done[i]).summary()).to_string();
            assert_eq!(summary, singles[i].1, "batch of {n}, lane {i}: outcome");
            assert_eq!(Some(statuses[i]), DynSimulation::outcome(&done[i]).status);
        }
    }
}

/// A batch whose lanes are already ended, or empty, returns at once.
#[test]
fn an_empty_batch_and_ended_lanes_return_at_once() {
    let (done, statuses) = lanes::run_rows(Vec::new(), &mut |_, _| {});
    assert!(done.is_empty() && statuses.is_empty());
    let mut sim = sim_of("faessler-circle", &["sim.duration=0.2".into()]);
    DynSimulation::run_rows(&mut sim, &mut |_| {});
    let mut rows = 0;
    let (_, statuses) = lanes::run_rows(vec![sim], &mut |_, _| rows += 1);
    assert_eq!(rows, 0);
    assert_eq!(statuses.len(), 1);
}
