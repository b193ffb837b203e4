//! Real flights in (targets: read and identify one 40 s NanoBench flight, about 4,000 rows
//! and 2.8 MB of CSV, within 50 ms; read a 1.5 MB ULog within 100 ms). The logs are the
//! project's own test fixtures (`tests/data`): the gzipped circle and the PX4 SITL ULog.

// A bench with a missing fixture or a log that no longer reads has nothing to measure: it
// stops with the reason.
#![allow(clippy::expect_used, clippy::panic)]

use criterion::{Criterion, criterion_group, criterion_main};
use quadflat_engine::flightlog::FlightLog;
use quadflat_engine::ident::from_log::{LogFitOptions, fit};
use std::hint::black_box;
use std::path::PathBuf;

fn fixture(rel: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/data").join(rel);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn bench(c: &mut Criterion) {
    let gz = fixture("nanobench/B2_circle_fast_rep2.csv.gz");
    let text = {
        use std::io::Read;
        let mut out = Vec::new();
        flate2::read::GzDecoder::new(&gz[..]).read_to_end(&mut out).expect("gzip");
        out
    };
    let ulg = fixture("ulog/sample_px4_events.ulg");
    let opts = LogFitOptions::default();
    c.bench_function("flightlog/read_and_identify_nanobench_csv", |b| {
        b.iter(|| {
            let log = FlightLog::read("circle.csv", black_box(&text), None).expect("reads");
            fit(&[log], &[], &opts).expect("fits")
        })
    });
    c.bench_function("flightlog/read_and_identify_nanobench_gzip", |b| {
        b.iter(|| {
            let log = FlightLog::read("circle.csv.gz", black_box(&gz), None).expect("reads");
            fit(&[log], &[], &opts).expect("fits")
        })
    });
    c.bench_function("flightlog/read_ulog_1_5_mb", |b| {
        b.iter(|| FlightLog::read("events.ulg", black_box(&ulg), None).expect("reads"))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
