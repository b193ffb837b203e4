//! Soak: every preset flown many times with a new seed each time, through the path
//! `quadflat run` takes (rows built and checked). Every outcome must be finite and typed,
//! and the process's resident memory must stay flat (no growth from one round to the
//! next beyond a small allowance).
//!
//! Not part of the suite (it takes minutes): `SOAK_ROUNDS=200 cargo test --release -p
//! quadflat-tests --test integration soak:: -- --ignored --nocapture` prints its figures.

use quadflat_engine::scenario::presets;

/// Resident memory of this process, kB (Linux; 0 elsewhere).
fn rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmRSS:")).and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

#[test]
#[ignore = "minutes long: run by hand, see the module docs"]
fn every_preset_many_seeds_finite_outcomes_flat_memory() {
    let rounds: u64 = std::env::var("SOAK_ROUNDS").ok().and_then(|r| r.parse().ok()).unwrap_or(50);
    let started = std::time::Instant::now();
    let (mut runs, mut rows, mut diverged) = (0u64, 0u64, 0u64);
    let mut rss = Vec::new();
    for round in 0..rounds {
        for p in presets::PRESETS {
            let mut s = presets::get(p.name).unwrap();
            s.sim.seed = 1 + round * 7919;
            let setup = s.validate().unwrap();
            let mut sim = setup.simulate();
            let mut bad = 0u64;
            let status = sim.run_rows(&mut |row| {
                rows += 1;
                bad += u64::from(row.iter().any(|x| !x.is_finite()));
            });
            assert_eq!(bad, 0, "{} seed {}: non-finite rows", p.name, s.sim.seed);
            let o = sim.outcome();
            assert!(o.sim_time_s.is_finite() && o.metrics.rmse_m.is_finite(), "{}: {:?}", p.name, o.summary());
            diverged += u64::from(status.name() != "completed");
            runs += 1;
        }
        rss.push(rss_kb());
    }
    let wall = started.elapsed().as_secs_f64();
    // After a warm-up round, memory stays within 8 MB of where it was.
    let (first, last) = (rss[1.min(rss.len() - 1)], *rss.last().unwrap());
    let peak = rss.iter().copied().max().unwrap_or(0);
    println!(
        "soak: {runs} runs ({rounds} rounds × {} presets), {rows} rows, {diverged} diverged, {wall:.1} s; \
         RSS after round 2 {first} kB, at the end {last} kB, peak {peak} kB",
        presets::PRESETS.len()
    );
    assert!(last <= first + 8 * 1024, "memory grew from {first} kB to {last} kB");
}
