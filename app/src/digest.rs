//! Golden digests: the SHA-256 of the exact bytes `quadflat run --out` and
//! `quadflat reference --out` write, computed the same way natively and in the browser's
//! wasm engine. `tests/digests.json` commits every preset's; `tests/tests/integration/digests.rs` and the
//! browser test check them.

pub use crate::csv::Tee;
use crate::csv::{fly_into, write_reference};
use quadflat_engine::scenario::Scenario;

/// SHA-256 of the run CSV `quadflat run SCENARIO --out` writes.
pub fn run_digest(scenario: &Scenario) -> Result<String, String> {
    let setup = scenario.validate().map_err(|e| e.to_string())?;
    let mut tee = Tee::new(None);
    fly_into(setup.vehicle(), Some(&mut tee)).map_err(|e| e.to_string())?;
    Ok(tee.hex())
}

/// SHA-256 of the run CSV of each of `scenarios`, flown together
/// ([`quadflat_engine::sim::lanes::run_setups`]: the rigid-drag and Euler ones in batched
/// lanes):
/// each equals the scenario's [`run_digest`].
pub fn lane_digests(scenarios: &[Scenario]) -> Result<Vec<String>, String> {
    use quadflat_engine::sim::column::{write_csv_header, write_csv_row};
    let setups = scenarios
        .iter()
        .map(|s| s.validate().map_err(|e| format!("{}: {e}", s.name)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut widths = Vec::new();
    let mut tees: Vec<Tee<'static>> = Vec::new();
    for setup in &setups {
        let columns = setup.vehicle().simulate().columns();
        let width = crate::csv::csv_width(&columns);
        let mut tee = Tee::new(None);
        write_csv_header(&mut tee, columns[..width].iter().map(|c| c.name)).map_err(|e| e.to_string())?;
        widths.push(width);
        tees.push(tee);
    }
    let mut failed = None;
    quadflat_engine::sim::lanes::run_setups(setups, &mut |i, row| {
        if let Err(e) = write_csv_row(&mut tees[i], &row[..widths[i]]) {
            failed.get_or_insert(e.to_string());
        }
    });
    match failed {
        Some(e) => Err(e),
        None => Ok(tees.into_iter().map(Tee::hex).collect()),
    }
}

/// SHA-256 of the reference CSV `quadflat reference SCENARIO --out` writes (default
/// `--dt` 0.01 s); `None` for a hopping scenario, which has no single reference.
pub fn reference_digest(scenario: &Scenario) -> Result<Option<String>, String> {
    let setup = scenario.validate().map_err(|e| e.to_string())?;
    if quadflat_engine::reference::columns(setup.vehicle()).is_err() {
        return Ok(None);
    }
    let mut tee = Tee::new(None);
    write_reference(setup.vehicle(), 0.01, &mut tee).map_err(|e| e.to_string())?;
    Ok(Some(tee.hex()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// Variants flown in lanes give their single runs' digests (the browser test checks
    /// the same in the wasm engine).
    #[test]
    fn lanes_give_each_variants_own_digest() {
        let base = quadflat_engine::scenario::presets::get("faessler-circle").unwrap();
        let variants: Vec<Scenario> = ["sim.duration=1", "controller.k_tilt=9", "sim.seed=3"]
            .iter()
            .scan(Vec::new(), |sets, s| {
                sets.push(s.to_string());
                Some(base.with_assignments(sets).unwrap())
            })
            .collect();
        let lanes = lane_digests(&variants).unwrap();
        let single: Vec<String> = variants.iter().map(|v| run_digest(v).unwrap()).collect();
        assert_eq!(lanes, single);
        assert!(single[0] != single[1] && single[1] != single[2]);
        // Another model's variant flies alone among them, with its own digest.
        let euler = quadflat_engine::scenario::presets::get("nguyen-waypoints").unwrap();
        let mixed = [variants[0].clone(), euler.clone(), variants[2].clone()];
        assert_eq!(lane_digests(&mixed).unwrap(), [single[0].clone(), run_digest(&euler).unwrap(), single[2].clone()]);
        let mut bad = euler;
        bad.vehicle.mass = -1.0;
        assert!(lane_digests(&[bad]).unwrap_err().contains("nguyen-waypoints"));
    }

    /// Against the standard's own test vector, and the tee passes the bytes on unchanged.
    #[test]
    fn sha256_of_abc_is_the_standards_and_the_tee_writes_on() {
        let mut out = Vec::new();
        let mut tee = Tee::new(Some(&mut out));
        tee.write_all(b"abc").unwrap();
        assert_eq!(tee.hex(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        assert_eq!(out, b"abc");
    }
}
