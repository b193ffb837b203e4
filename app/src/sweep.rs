//! `quadflat sweep`: every variant of a grid or list flown on a pool of threads, one row
//! per variant. The table depends only on the scenario and the variants: rows are in
//! variant order and hold no wall time, so `--jobs 1` and `--jobs 16` write the same
//! bytes; progress and timing go to stderr.

use quadflat_engine::scenario::Scenario;
use quadflat_engine::sweep::{Variant, fly, prepare};
use rayon::prelude::*;
use serde_json::{Map, Value};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Flies every variant of `base` on `jobs` threads; `progress(done, total)` is called on
/// the calling thread as variants finish (the workers send their counts over a channel), so
/// it may write to a stream the caller holds locked. Every variant is validated first: one
/// that is refused stops the sweep before anything is flown, naming it.
pub fn run_all(
    base: &Scenario,
    variants: &[Variant],
    jobs: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> anyhow::Result<Vec<Map<String, Value>>> {
    let prepared = variants.iter().enumerate().map(|(i, v)| prepare(base, i, v)).collect::<Result<Vec<_>, _>>()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start {jobs} worker threads: {e}"))?;
    let n = prepared.len();
    let (tx, rx) = std::sync::mpsc::channel::<usize>();
    std::thread::scope(|scope| {
        let flying = scope.spawn(move || {
            let done = AtomicUsize::new(0);
            pool.install(|| {
                prepared
                    .into_par_iter()
                    .map(|(sc, setup)| {
                        let summary = fly(&sc, setup);
                        // The receiver lives until every worker is done.
                        let _ = tx.send(done.fetch_add(1, Ordering::Relaxed) + 1);
                        summary
                    })
                    .collect::<Vec<_>>()
            })
        });
        // The channel closes when the pool (holding the last sender) is done.
        for done in rx {
            progress(done, n);
        }
        flying.join().map_err(|_| anyhow::anyhow!("a sweep worker thread panicked"))
    })
}

/// The default worker count: every core.
pub fn all_cores() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
}
