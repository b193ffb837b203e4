//! `quadflat sweep`: every variant of a grid or list flown on a pool of threads, one row
//! per variant. The table depends only on the scenario and the variants: rows are in
//! variant order and hold no wall time, so `--jobs 1` and `--jobs 16` write the same
//! bytes; progress and timing go to stderr.

use quadflat_engine::scenario::Scenario;
use quadflat_engine::sweep::{Variant, prepare};
use serde_json::{Map, Value};

/// Flies every variant of `base` on `jobs` threads, up to `lanes` at a time together on
/// one thread (batched lanes; the rows do not depend on it); `progress(done, total)` is called on
/// the calling thread as variants finish (the workers send their counts over a channel), so
/// it may write to a stream the caller holds locked. Every variant is validated first: one
/// that is refused stops the sweep before anything is flown, naming it.
pub fn run_all(
    base: &Scenario,
    variants: &[Variant],
    jobs: usize,
    lanes: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> anyhow::Result<Vec<Map<String, Value>>> {
    let prepared = variants.iter().enumerate().map(|(i, v)| prepare(base, i, v)).collect::<Result<Vec<_>, _>>()?;
    let n = prepared.len();
    let (tx, rx) = std::sync::mpsc::channel::<usize>();
    std::thread::scope(|scope| {
        let flying = scope.spawn(move || {
            // The receiver lives until every worker is done.
            quadflat_engine::sweep::fly_all(prepared, jobs, lanes, &|done| {
                let _ = tx.send(done);
            })
        });
        // The channel closes when the pool (holding the last sender) is done.
        for done in rx {
            progress(done, n);
        }
        flying.join().map_err(|_| anyhow::anyhow!("a sweep worker thread panicked"))?.map_err(|e| anyhow::anyhow!(e))
    })
}

/// The default worker count: every core.
pub fn all_cores() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
}
