//! Real flights in: NanoBench's Crazyflie CSVs (tests/data/nanobench, BSD-3-Clause, Ullah
//! and Baca 2026) read as flight logs, and rotor drag identified from them the paper's way
//! (Faessler et al. Sec. VI, through (2) and (5)): against an independent least-squares
//! computation, by predicting held-out flights, with the broken stretch of a flight
//! rejected and named, and a flight that does not move refused.

use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use quadflat_engine::flightlog::{FlightLog, LogError, LogFormat};
use quadflat_engine::ident::from_log::{LogFitError, LogFitOptions, fit, samples};
use std::path::PathBuf;

/// The usable shipped flights (the others: the trefoil with a broken accelerometer, the
/// ramp that never moves).
const USABLE: [&str; 3] = ["B2_circle_fast_rep2", "B3_figure8_fast_rep2", "B7_oval_fast_rep2"];

pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/nanobench").join(format!("{name}.csv.gz"))
}

/// A shipped PX4 ULog (tests/data/ulog, pyulog's samples, BSD-3-Clause).
pub fn ulog(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/ulog").join(format!("{name}.ulg"))
}

pub fn read(name: &str) -> FlightLog {
    let bytes = std::fs::read(data(name)).unwrap();
    FlightLog::read(name, &bytes, None).unwrap()
}

#[test]
fn a_nanobench_flight_reads_in_the_engines_units_and_frames() {
    let log = read("B2_circle_fast_rep2");
    assert_eq!(log.format, LogFormat::Nanobench);
    assert_eq!(log.len(), 4225);
    assert_eq!(log.t[0], 0.0);
    assert!((log.time_base.median_dt_s - 0.01).abs() < 1e-3, "{:?}", log.time_base);
    assert!((log.time_base.duration_s - 42.2).abs() < 1.0, "{:?}", log.time_base);
    // Unit quaternions, scalar first: level at the start, so w ≈ 1.
    assert!(log.attitude.iter().all(|q| (q.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-3));
    assert!(log.attitude[0][0] > 0.99);
    // On the ground before take-off the accelerometer reads +g along body z, in m/s².
    let f = log.specific_force.as_ref().unwrap();
    let fz: f64 = f[..50].iter().map(|f| f[2]).sum::<f64>() / 50.0;
    assert!((fz - 9.81).abs() < 0.1, "{fz}");
    // Motor commands as a fraction (PWM 0–65535), zero before take-off.
    let m = log.motors.as_ref().unwrap();
    assert_eq!(m[0], [0.0; 4]);
    assert!(m.iter().flatten().all(|&x| (0.0..=1.0).contains(&x)));
    // The circle: 1 m radius about the origin at 1 m high, its setpoint's heading in radians.
    let sp = log.setpoint.as_ref().unwrap();
    let mid = &sp[2000];
    assert!(((mid[0].hypot(mid[1])) - 1.0).abs() < 0.05 && (mid[2] - 1.0).abs() < 0.05, "{mid:?}");
    assert!(sp.iter().all(|s| s[3].abs() < 7.0), "yaw in radians");
    // The columns say their units and frames.
    let cols = log.columns();
    let fx = cols.iter().find(|(c, _)| c.name == "fx").unwrap();
    assert_eq!((fx.0.unit, fx.0.frame), ("m/s²", "body FLU, specific force"));
    assert_eq!(fx.1.len(), log.len());
}

/// The body velocity and specific force of the rows the fit uses, computed here with
/// nalgebra's quaternion (not the engine's rotation), and the least squares of each axis
/// with its own offset solved by SVD on the full design matrix.
fn independent_drag(log: &FlightLog, used_t: &[f64]) -> [f64; 2] {
    let f = log.specific_force.as_ref().unwrap();
    let rows: Vec<usize> = used_t.iter().map(|t| log.t.iter().position(|x| x == t).unwrap()).collect();
    let mut out = [0.0; 2];
    for (k, d) in out.iter_mut().enumerate() {
        let a = DMatrix::from_fn(rows.len(), 2, |r, c| {
            if c == 1 {
                return 1.0;
            }
            let i = rows[r];
            let q = log.attitude[i];
            let uq = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
            uq.inverse_transform_vector(&Vector3::from(log.velocity[i]))[k]
        });
        let b = DVector::from_iterator(rows.len(), rows.iter().map(|&i| f[i][k]));
        let x = a.svd(true, true).solve(&b, 1e-12).unwrap();
        *d = -x[0];
    }
    out
}

#[test]
fn drag_from_each_flight_equals_an_independent_least_squares() {
    let opts = LogFitOptions { resamples: 20, ..LogFitOptions::default() };
    for name in USABLE {
        let log = read(name);
        let r = fit(std::slice::from_ref(&log), &[], &opts).unwrap();
        let used = samples(&log, &opts).unwrap();
        let want = independent_drag(&log, &used.t);
        for (got, want) in [r.constant.dx.value, r.constant.dy.value].into_iter().zip(want) {
            assert!(((got - want) / want).abs() < 1e-9, "{name}: {got} vs {want}");
        }
        // A Crazyflie's drag is a few tenths per second, with an error bar well under it.
        for e in [r.constant.dx, r.constant.dy] {
            assert!(e.value > 0.2 && e.value < 0.7 && e.std_err > 0.0 && e.std_err < 0.1 * e.value, "{name}: {e:?}");
        }
        assert_eq!(r.logs[0].samples_total, log.len());
        assert!(r.logs[0].samples_used > 3000, "{name}: {}", r.logs[0].samples_used);
    }
}

#[test]
fn drag_fitted_on_the_others_predicts_each_flights_specific_force() {
    let logs: Vec<FlightLog> = USABLE.iter().map(|n| read(n)).collect();
    let opts = LogFitOptions { resamples: 20, ..LogFitOptions::default() };
    for (i, name) in USABLE.iter().enumerate() {
        let others: Vec<FlightLog> = logs.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, l)| l.clone()).collect();
        let r = fit(&others, std::slice::from_ref(&logs[i]), &opts).unwrap();
        let rms = r.constant.holdout_rms_m_s2.unwrap();
        assert!(rms.with_drag <= 0.4 * rms.without_drag, "{name}: {rms:?}");
        assert_eq!(r.holdout[0].name, *name);
    }
}

#[test]
fn the_broken_stretch_is_rejected_and_named_and_what_is_left_agrees() {
    let opts = LogFitOptions { resamples: 20, ..LogFitOptions::default() };
    let others: Vec<FlightLog> = USABLE.iter().map(|n| read(n)).collect();
    let reference = fit(&others, &[], &opts).unwrap().constant;
    let trefoil = read("B9_trefoil_fast_rep2");
    let r = fit(std::slice::from_ref(&trefoil), &[], &opts).unwrap();
    // The accelerometer's stretch: caught by its disagreement with the motion capture
    // seconds before its readings grow implausible by their size.
    let acc: Vec<_> = r.logs[0].rejected.iter().filter(|s| s.why.contains("accelerometer")).collect();
    let first = acc.first().expect("a rejected stretch");
    assert!(first.why.contains("disagrees") && first.from_s > 10.0 && first.from_s < 14.0, "{first:?}");
    let size = acc.iter().find(|s| s.why.contains("implausible")).expect("implausible readings later");
    assert!(size.from_s > first.from_s + 2.0, "{first:?} then {size:?}");
    assert!(acc.iter().map(|s| s.rows).sum::<usize>() > 2000, "{acc:?}");
    for (got, want) in [(r.constant.dx.value, reference.dx.value), (r.constant.dy.value, reference.dy.value)] {
        assert!(((got - want) / want).abs() < 0.1, "trefoil {got} vs the others' {want}");
    }
    // Without the rejection the broken stretch spoils it.
    let raw = fit(std::slice::from_ref(&trefoil), &[], &LogFitOptions { reject: false, ..opts }).unwrap().constant;
    let off = ((raw.dx.value - reference.dx.value) / reference.dx.value)
        .abs()
        .max(((raw.dy.value - reference.dy.value) / reference.dy.value).abs());
    assert!(
        off > 0.25,
        "without rejection: dx {} dy {} against {} {}",
        raw.dx.value,
        raw.dy.value,
        reference.dx.value,
        reference.dy.value
    );
}

#[test]
fn a_flight_that_does_not_move_is_refused_naming_its_speed() {
    let ramp = read("B6_linear_ramp_rep1");
    let e = fit(&[ramp], &[], &LogFitOptions::default()).unwrap_err();
    match &e {
        LogFitError::NotExcited { speed, .. } => assert!(*speed < 0.3, "{e}"),
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("largest horizontal speed is 0."), "{e}");
}

#[test]
fn cut_and_changed_logs_give_clear_errors() {
    let bytes = std::fs::read(data("B2_circle_fast_rep2")).unwrap();
    // A gzip cut short.
    let e = FlightLog::read("cut.csv.gz", &bytes[..bytes.len() / 2], None).unwrap_err();
    assert!(matches!(e, LogError::Format(ref m) if m.contains("gzip")), "{e}");
    let text = String::from_utf8(read_gz(&bytes)).unwrap();
    // A row cut in the middle.
    let cut = &text[..text.len() / 3];
    let e = FlightLog::read("cut.csv", cut.as_bytes(), None).unwrap_err();
    assert!(matches!(e, LogError::Ragged { .. }), "{e}");
    // A number changed into a word.
    let changed = text.replacen("0.014107000", "zero", 1);
    let e = FlightLog::read("changed.csv", changed.as_bytes(), None).unwrap_err();
    assert_eq!(e.to_string(), "row 2, column `px`: `zero` is not a number");
    // Not a log at all.
    let e = FlightLog::read("notes.txt", b"hello\nworld\n", None).unwrap_err();
    assert!(e.to_string().contains("not a log this reader knows"), "{e}");
    // A NanoBench file without its position.
    let header_end = text.find('\n').unwrap();
    let renamed = format!("{}{}", text[..header_end].replacen(",px,", ",p_x,", 1), &text[header_end..]);
    let e = FlightLog::read("renamed.csv", renamed.as_bytes(), Some(LogFormat::Nanobench)).unwrap_err();
    assert_eq!(e.to_string(), "the log has no `px` column (the Vicon position)");
}

#[test]
fn both_ulogs_read_and_neither_moves_enough_to_fit_drag() {
    for (name, rows) in [("sample_log_small", 636), ("sample_px4_events", 313)] {
        let log = FlightLog::read(name, &std::fs::read(ulog(name)).unwrap(), None).unwrap();
        assert_eq!(log.format, LogFormat::Ulog);
        // On the local position's time base (pyulog counts the same samples: the Python tests).
        assert_eq!(log.len(), rows, "{name}");
        let lp = log.topics.iter().find(|t| t.name == "vehicle_local_position" && t.multi_id == 0).unwrap();
        assert_eq!(lp.samples, rows);
        assert!(log.specific_force.is_some() && log.motors.is_some(), "{name}");
        let e = fit(&[log], &[], &LogFitOptions::default()).unwrap_err();
        match &e {
            LogFitError::NotExcited { speed, .. } => assert!(*speed < 0.1, "{e}"),
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains("largest horizontal speed is 0.0"), "{e}");
    }
    // Named as a ULog, a CSV is refused as one.
    let csv = std::fs::read(data("B2_circle_fast_rep2")).unwrap();
    let e = FlightLog::read("circle.csv.gz", &csv, Some(LogFormat::Ulog)).unwrap_err();
    assert!(e.to_string().contains("not a ULog"), "{e}");
}

#[test]
fn px4s_attitude_turns_into_the_engines_frames() {
    use quadflat_engine::math::enu_ned_turn;
    // R_ENU←FLU = T R_NED←FRD S, with T swapping x, y and flipping z (NED to ENU) and S
    // flipping y and z (FLU to FRD): matrices, not the quaternion products the reader uses.
    let t = nalgebra::Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
    let s = nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    for (roll, pitch, yaw) in [(0.0, 0.0, 0.0), (0.3, -0.2, 1.0), (-1.0, 0.7, -2.5), (2.0, 0.1, 3.0)] {
        let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let w = q.quaternion();
        let got = enu_ned_turn([w.w, w.i, w.j, w.k]);
        // Its own inverse (the ULog writer turns back with it), up to the quaternion's sign.
        let back = enu_ned_turn(got);
        let sign = if w.w < 0.0 { -1.0 } else { 1.0 };
        let q0 = [w.w, w.i, w.j, w.k];
        assert!((0..4).all(|k| (back[k] - sign * q0[k]).abs() < 1e-12), "{back:?} against {q0:?}");
        let got = UnitQuaternion::from_quaternion(Quaternion::new(got[0], got[1], got[2], got[3]));
        let want = t * q.to_rotation_matrix().matrix() * s;
        assert!((got.to_rotation_matrix().matrix() - want).norm() < 1e-12, "{roll} {pitch} {yaw}");
        // Heading from north, clockwise, becomes heading from east, anticlockwise.
        if roll == 0.0 && pitch == 0.0 {
            assert!((got.euler_angles().2 - (std::f64::consts::FRAC_PI_2 - yaw)).abs() < 1e-12);
        }
    }
}

/// Item 10's must-show: the translational model, integrated from each logged state with
/// the logged attitude and the thrust of the logged motor commands, predicts each held-out
/// flight's velocity 0.5 s ahead better with the drag fitted on the other flights than
/// without drag.
#[test]
fn the_drag_improves_the_half_second_velocity_prediction_of_held_out_flights() {
    for held in USABLE {
        let others: Vec<FlightLog> = USABLE.iter().filter(|n| **n != held).map(|n| read(n)).collect();
        let r = fit(&others, &[read(held)], &LogFitOptions::default()).unwrap();
        let map = r.thrust_map.as_ref().expect("the flights carry motor commands");
        assert!(map.rms_m_s2 < 0.3, "{map:?}");
        let p = r.prediction.iter().find(|p| p.holdout).expect("a prediction of the held-out flight");
        assert_eq!(p.horizons_s, [0.2, 0.5, 1.0]);
        assert!(p.starts > 2000, "{p:?}");
        let (with, without) = (p.velocity_rms_m_s.with_drag[1], p.velocity_rms_m_s.without_drag[1]);
        assert!(with < 0.9 * without, "{held}: 0.5 s velocity error {with} with drag, {without} without");
        // The errors grow with the horizon.
        assert!(p.velocity_rms_m_s.with_drag.windows(2).all(|w| w[0] < w[1]), "{p:?}");
        assert!(p.position_rms_m.with_drag[2] < p.position_rms_m.without_drag[2], "{p:?}");
    }
}

/// On a run's own log, where the plant is the model and the drag is known, the same
/// prediction is close: what is left is the thrust map's (mean rotor speed in place of
/// the four), so the integrator and its frames are checked against the simulator's RK4.
#[test]
fn the_prediction_of_a_simulated_flight_with_its_own_drag_is_close() {
    let sc = quadflat_engine::scenario::presets::get("faessler-circle").unwrap();
    let setup = sc.validate().unwrap();
    let mut csv = Vec::new();
    quadflat::csv::fly_into(setup.vehicle(), Some(&mut csv)).unwrap();
    let log = FlightLog::read("circle.csv", &csv, None).unwrap();
    assert_eq!(log.format, LogFormat::Quadflat);
    let r = fit(&[log], &[], &LogFitOptions::default()).unwrap();
    assert!((r.constant.dx.value - sc.vehicle.drag.dx).abs() < 1e-9, "{:?}", r.constant);
    let p = &r.prediction[0];
    assert!(p.velocity_rms_m_s.with_drag[1] < 0.1, "{p:?}");
    assert!(p.velocity_rms_m_s.with_drag[1] < 0.1 * p.velocity_rms_m_s.without_drag[1], "{p:?}");
    assert!(p.position_rms_m.with_drag[0] < 0.005, "{p:?}");
}

/// The real vehicle against its setpoint (item 5's real half): the circle's setpoint leads
/// the Vicon position by about 0.55 s, and removing that lead explains most of the raw
/// error; a setpoint made of the log's own positions 30 rows ahead gives exactly that lag
/// and no error.
#[test]
fn the_setpoints_lead_is_found_and_removed() {
    use quadflat_engine::flightlog::tracking::tracking;
    let circle = read("B2_circle_fast_rep2");
    let t = tracking(&circle).expect("the circle logs its setpoint");
    assert!((0.45..=0.65).contains(&t.lag_s), "{t:?}");
    assert!(t.lag_removed_rms_m < 0.3 * t.raw_rms_m, "{t:?}");
    let mut shifted = circle.clone();
    let n = shifted.len();
    shifted.setpoint = Some(
        (0..n)
            .map(|i| match shifted.position.get(i + 30) {
                Some(p) => [p[0], p[1], p[2], 0.0],
                None => [f64::NAN; 4],
            })
            .collect(),
    );
    let s = tracking(&shifted).unwrap();
    assert_eq!(s.lag_s, 30.0 * shifted.time_base.median_dt_s, "{s:?}");
    assert!(s.lag_removed_rms_m < 1e-12 && s.raw_rms_m > 0.1, "{s:?}");
    // A log without a setpoint has no tracking to report.
    let mut none = circle;
    none.setpoint = None;
    assert!(tracking(&none).is_none());
}

fn read_gz(bytes: &[u8]) -> Vec<u8> {
    use std::io::Read;
    let mut out = Vec::new();
    flate2::read::GzDecoder::new(bytes).read_to_end(&mut out).unwrap();
    out
}
