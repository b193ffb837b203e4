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
