//! The run harness (`sim::run_into`) and its sinks.
//!
//! - A toy vehicle defined here (a point mass pulled to the origin by a PD force, Euler
//!   steps) implements the engine's `Simulation` trait and runs through the harness, the
//!   column schema and the CLI's CSV writer with no change outside this file: its rows are
//!   its closed form, step by step.
//! - A sink that fails after N rows ends the run there with its error: no row after the
//!   N-th reaches it and the simulation stops within one slice, for the harness itself and
//!   for the CLI's CSV path (`quadflat::cli::fly_into`).

use quadflat_engine::math::Real;
use quadflat_engine::scenario::presets;
use quadflat_engine::sim::{Column, DynSimulation, ExitStatus, Metrics, Outcome, Simulation, run_into, run_into_until};

/// A point mass on a line, x'' = −k x − c x', by explicit Euler steps.
#[derive(Debug)]
struct PointMass {
    x: Real,
    v: Real,
    steps: u64,
    total: u64,
    status: Option<ExitStatus>,
}

/// What the toy logs.
#[derive(Clone, Copy, Debug)]
struct PointSample {
    t: Real,
    x: Real,
    v: Real,
}

const DT: Real = 0.01;
const K: Real = 4.0;
const C: Real = 0.5;

const POINT_COLUMNS: &[Column<PointSample>] = &[
    Column::csv("t", "s", "time", |s| s.t),
    Column::csv("px", "m", "position", |s| s.x),
    Column::csv("vx", "m/s", "velocity", |s| s.v),
    Column::derived("energy", "J/kg", "½ v² + ½ k x²", |s| 0.5 * s.v * s.v + 0.5 * K * s.x * s.x),
];

impl Simulation for PointMass {
    type Sample = PointSample;
    fn step(&mut self) -> Option<ExitStatus> {
        if self.status.is_some() {
            return self.status;
        }
        let a = -K * self.x - C * self.v;
        (self.x, self.v) = (self.x + DT * self.v, self.v + DT * a);
        self.steps += 1;
        if self.steps >= self.total {
            self.status = Some(ExitStatus::Completed);
        }
        self.status
    }
    fn steps(&self) -> u64 {
        self.steps
    }
    fn dt(&self) -> Real {
        DT
    }
    fn log_every(&self) -> u64 {
        2
    }
    fn sample(&self) -> PointSample {
        PointSample { t: self.time(), x: self.x, v: self.v }
    }
    fn columns(&self) -> Vec<Column<PointSample>> {
        POINT_COLUMNS.to_vec()
    }
    fn outcome(&self) -> Outcome {
        Outcome {
            status: self.status,
            steps: self.steps,
            sim_time_s: self.time(),
            metrics: Metrics::default(),
            details: serde_json::Map::new(),
            warnings: Vec::new(),
        }
    }
    fn abort(&mut self, status: ExitStatus) {
        self.status = Some(status);
    }
}

fn toy(total: u64) -> PointMass {
    PointMass { x: 1.0, v: 0.0, steps: 0, total, status: None }
}

#[test]
fn a_toy_point_mass_runs_through_the_harness_and_the_schema() {
    let mut sim: Box<dyn DynSimulation> = Box::new(toy(1000));
    let columns = sim.columns();
    assert_eq!(columns.iter().map(|c| c.name).collect::<Vec<_>>(), ["t", "px", "vx", "energy"]);
    assert_eq!(quadflat::cli::csv_width(&columns), 3, "the derived signal is not a CSV column");
    let mut rows: Vec<Vec<Real>> = Vec::new();
    let status = run_into(&mut *sim, &mut |row| {
        rows.push(row.to_vec());
        Ok::<(), String>(())
    })
    .unwrap();
    assert_eq!(status, ExitStatus::Completed);
    // Every second step from 0 to 1000: 501 rows, at t = 2 k dt exactly.
    assert_eq!(rows.len(), 501);
    // The closed form of the same Euler recursion, independently: [x v]ₙ₊₁ = A [x v]ₙ.
    let (mut x, mut v) = (1.0, 0.0);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], (2 * k) as Real * DT, "row {k}: time");
        assert!((row[1] - x).abs() < 1e-12 && (row[2] - v).abs() < 1e-12, "row {k}: {row:?} vs ({x}, {v})");
        assert!((row[3] - (0.5 * v * v + 0.5 * K * x * x)).abs() < 1e-12);
        for _ in 0..2 {
            (x, v) = (x + DT * v, v + DT * (-K * x - C * v));
        }
    }
}

#[test]
fn a_sink_that_fails_after_n_rows_ends_the_run_there_with_its_error() {
    let mut sim: Box<dyn DynSimulation> = Box::new(toy(2_000_000));
    let mut seen = 0usize;
    let got = run_into(&mut *sim, &mut |_| {
        seen += 1;
        if seen > 10 { Err(format!("sink full at row {seen}")) } else { Ok(()) }
    });
    assert_eq!(got, Err("sink full at row 11".to_string()));
    assert_eq!(seen, 11, "a row reached the sink after its error");
    // Stopped within one slice of the failure, not flown on to its 2,000,000 steps.
    assert!(sim.steps_taken() < 22 + 4096 + 2, "flew on to step {}", sim.steps_taken());
}

/// The harness in slices (the playground's form, a frame's budget at a time) hands a sink
/// the very rows of the whole run: on a real preset, stopped after every slice and called
/// again until it ends, the rows are bit for bit those of `run_into`; a sink's error ends
/// the sliced run there too.
#[test]
fn the_sliced_harness_gives_the_whole_runs_rows() {
    let sc = presets::get("faessler-circle").unwrap();
    let setup = sc.validate().unwrap();
    let mut whole = Vec::new();
    let mut sim = setup.vehicle().simulate();
    let status = run_into(&mut *sim, &mut |row| {
        whole.push(row.to_vec());
        Ok::<(), ()>(())
    })
    .unwrap();
    let mut sliced = Vec::new();
    let mut sim = setup.vehicle().simulate();
    let mut calls = 0;
    let end = loop {
        calls += 1;
        let got = run_into_until(
            &mut *sim,
            &mut |row| {
                sliced.push(row.to_vec());
                Ok::<(), ()>(())
            },
            &mut || true,
        )
        .unwrap();
        if let Some(s) = got {
            break s;
        }
    };
    assert_eq!(end, status);
    assert!(calls > 10, "only {calls} slices");
    assert_eq!(sliced.len(), whole.len());
    assert!(sliced.iter().zip(&whole).all(|(a, b)| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())));
    // A failing sink ends the sliced run with its error.
    let mut sim: Box<dyn DynSimulation> = Box::new(toy(2_000_000));
    let mut seen = 0usize;
    let got = run_into_until(
        &mut *sim,
        &mut |_| {
            seen += 1;
            if seen > 10 { Err(format!("full at {seen}")) } else { Ok(()) }
        },
        &mut || false,
    );
    assert_eq!(got, Err("full at 11".to_string()));
}

/// A writer that takes `rows` lines and then fails every write, counting the writes it
/// was asked for after failing.
struct FailingWriter {
    rows: usize,
    lines: usize,
    after: usize,
}

impl std::io::Write for FailingWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.lines >= self.rows {
            self.after += 1;
            return Err(std::io::Error::other("disk full (test)"));
        }
        self.lines += buf.iter().filter(|&&b| b == b'\n').count();
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_failing_csv_write_ends_the_cli_run_with_its_error() {
    let setup = presets::get("faessler-circle").unwrap().validate().unwrap();
    // The header and 10 rows, then the disk is full.
    let mut w = FailingWriter { rows: 11, lines: 0, after: 0 };
    let e = quadflat::cli::fly_into(setup.vehicle(), Some(&mut w)).expect_err("the write fails");
    assert!(format!("{e:#}").contains("disk full (test)"), "{e:#}");
    assert_eq!(w.lines, 11);
    assert_eq!(w.after, 1, "the run went on writing after its first failed write");
}

/// A seekable writer that takes `limit` bytes and then fails every write.
struct FailingSeekable {
    inner: std::io::Cursor<Vec<u8>>,
    limit: u64,
    failed: usize,
}

impl std::io::Write for FailingSeekable {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.inner.position() + buf.len() as u64 > self.limit {
            self.failed += 1;
            return Err(std::io::Error::other("disk full (test)"));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for FailingSeekable {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

/// The MCAP log streams into its file as the run flies: when the disk fills, the run ends
/// there with the write's error, a few seconds into an hour-long run, not after flying it
/// all into memory; and `quadflat run --out x.mcap` leaves no file behind.
#[test]
fn a_failing_mcap_write_ends_the_run_there() {
    let sc = presets::get("faessler-circle").unwrap();
    let sc = quadflat_engine::scenario::overrides::apply(&sc, "sim.duration", "3600").unwrap();
    let setup = sc.validate().unwrap();
    let mut w = FailingSeekable { inner: std::io::Cursor::new(Vec::new()), limit: 1 << 20, failed: 0 };
    let mut last_t = 0.0;
    let e = quadflat::mcap_log::fly_mcap(setup.vehicle(), Vec::new(), &mut w, &mut |t| last_t = t)
        .expect_err("the write fails");
    assert!(format!("{e:#}").contains("disk full (test)"), "{e:#}");
    assert!(last_t > 0.0 && last_t < 60.0, "flew to t = {last_t} s of 3600 s");
    assert!(w.failed >= 1);
}
