//! Guards the rigid-drag flatness map end to end: feeding its thrust and torque inputs to
//! the plant open loop (no feedback, ideal actuation) reproduces the reference trajectory.

use quadflat_engine::flat::rigid_drag::{AxisHint, flat_map, rotor_inputs};
use quadflat_engine::math::{Mat3, Real, Vec3, Vec4, angle_between};
use quadflat_engine::model::rigid_drag::{Actuation, RigidDragPlant, RigidState, rk4_step};
use quadflat_engine::model::{Mixer, RigidDragParams, RotorParams};
use quadflat_engine::traj::{Circle, Lemniscate, PhaseProfile, Shape, ShapeTrajectory, Trajectory, YawProfile};

fn plant() -> RigidDragPlant {
    let params = RigidDragParams {
        mass: 0.61,
        inertia: Mat3::new(2.5e-3, 1e-5, 0.0, 1e-5, 2.1e-3, 0.0, 0.0, 0.0, 4.3e-3),
        drag: Vec3::new(0.544, 0.386, 0.1),
        k_h: 0.009,
        // Non-zero A and B so the torque formula (4) is exercised in full.
        a_matrix: Mat3::new(1e-4, 0.0, 0.0, 0.0, -2e-4, 0.0, 0.0, 0.0, 5e-5),
        b_matrix: Mat3::from_diagonal(&Vec3::new(1e-4, 1e-4, 2e-4)),
        gravity: 9.81,
    };
    let rotors = RotorParams {
        arm_length: 0.125,
        thrust_coeff: 7.6e-7,
        torque_coeff: 1.2e-8,
        speed_min: 0.0,
        speed_max: 1e6,
        time_constant: 0.0,
        rotor_inertia: 0.0,
    };
    RigidDragPlant::new(params, rotors).unwrap()
}

/// Flies `traj` open loop from `t0` for `span` seconds; returns the largest position error.
fn open_loop_error(traj: &dyn Trajectory, t0: Real, span: Real) -> (Real, Real) {
    let p = plant();
    let mut hint = AxisHint::default();
    let f0 = traj.eval(t0);
    let m0 = flat_map(&p.params, &f0, &hint);
    let mut x = RigidState { pos: f0.pos, vel: f0.vel, att: m0.att, rates: m0.rates, rotor_speeds: Vec4::zeros() };
    let h = 1e-3;
    let n = (span / h).round() as usize;
    let mut worst: Real = 0.0;
    let mut worst_att: Real = 0.0;
    for k in 0..n {
        let t = t0 + k as Real * h;
        let input = |s: Real| {
            let m = flat_map(&p.params, &traj.eval(s), &hint);
            Actuation::Ideal { thrust_n: p.params.mass * m.thrust_cmd, torque: m.torque }
        };
        x = rk4_step(&p, &x, t, h, input);
        let f = traj.eval(t + h);
        let m = flat_map(&p.params, &f, &hint);
        hint = AxisHint::from_matrix(&m.rot);
        worst = worst.max((x.pos - f.pos).norm());
        worst_att = worst_att.max(angle_between(&x.att, &m.att));
    }
    (worst, worst_att)
}

fn circle(yaw: YawProfile) -> ShapeTrajectory {
    ShapeTrajectory {
        shape: Shape::Circle(Circle { center: Vec3::new(0.0, 0.0, 1.0), radius: 1.8 }),
        phase: PhaseProfile::constant(4.0 / 1.8, 2.0),
        yaw,
        duration: 30.0,
    }
}

#[test]
fn circle_round_trip_below_a_micrometre() {
    let (e, a) = open_loop_error(&circle(YawProfile::Constant(0.3)), 0.0, 3.0);
    assert!(e < 1e-6, "position error {e} m");
    assert!(a < 1e-6, "attitude error {a} rad");
    // and in full motion, past the smooth start
    let (e, _) = open_loop_error(&circle(YawProfile::Constant(0.3)), 4.0, 3.0);
    assert!(e < 1e-6, "position error {e} m");
}

#[test]
fn lemniscate_round_trip_below_a_micrometre() {
    let lem = ShapeTrajectory {
        shape: Shape::Lemniscate(Lemniscate { center: Vec3::new(0.0, 0.0, 1.0), a: 2.0 }),
        phase: PhaseProfile::constant(core::f64::consts::SQRT_2, 2.0),
        yaw: YawProfile::Constant(0.0),
        duration: 30.0,
    };
    let (e, a) = open_loop_error(&lem, 1.0, 3.0);
    assert!(e < 1e-6, "position error {e} m");
    assert!(a < 1e-6, "attitude error {a} rad");
}

#[test]
fn yawing_round_trip_below_a_micrometre() {
    let t = circle(YawProfile::Sine { mean: 0.2, amplitude: 1.2, period: 2.5 });
    let (e, a) = open_loop_error(&t, 3.0, 3.0);
    assert!(e < 1e-6, "position error {e} m");
    assert!(a < 1e-6, "attitude error {a} rad");
    let t = circle(YawProfile::Spin { initial: 0.0, rate: 2.0, start_time: 1.0 });
    let (e, _) = open_loop_error(&t, 0.5, 3.0);
    assert!(e < 1e-6, "position error {e} m");
}

#[test]
fn round_trip_detects_a_wrong_map() {
    // The same flight with the plant's drag doubled must drift far: the check can fail.
    let traj = circle(YawProfile::Constant(0.0));
    let mut p = plant();
    let f0 = traj.eval(4.0);
    let m0 = flat_map(&p.params, &f0, &AxisHint::default());
    let params = p.params.clone();
    p.params.drag *= 2.0;
    let mut x = RigidState { pos: f0.pos, vel: f0.vel, att: m0.att, rates: m0.rates, rotor_speeds: Vec4::zeros() };
    for k in 0..3000 {
        let t = 4.0 + k as Real * 1e-3;
        x = rk4_step(&p, &x, t, 1e-3, |s| {
            let m = flat_map(&params, &traj.eval(s), &AxisHint::default());
            Actuation::Ideal { thrust_n: params.mass * m.thrust_cmd, torque: m.torque }
        });
    }
    assert!((x.pos - traj.eval(7.0).pos).norm() > 0.1);
}

#[test]
fn round_trip_through_the_rotor_layer_with_gyroscopic_torque() {
    // Rotor speeds from the map's mixer, with rotor inertia: the plant's own wrench and
    // τ_g must reproduce the reference as the ideal inputs do.
    let mut p = plant();
    p.rotors.rotor_inertia = 3e-5;
    let mixer = Mixer::new(p.rotors.clone()).unwrap();
    let traj = circle(YawProfile::Sine { mean: 0.0, amplitude: 0.7, period: 2.0 });
    let t0 = 3.0;
    let f0 = traj.eval(t0);
    let m0 = flat_map(&p.params, &f0, &AxisHint::default());
    let (_, w0) = rotor_inputs(&m0, p.params.mass, &mixer);
    let mut x = RigidState { pos: f0.pos, vel: f0.vel, att: m0.att, rates: m0.rates, rotor_speeds: w0 };
    let h = 1e-3;
    let mut worst: Real = 0.0;
    for k in 0..3000 {
        let t = t0 + k as Real * h;
        x = rk4_step(&p, &x, t, h, |s| {
            let m = flat_map(&p.params, &traj.eval(s), &AxisHint::default());
            Actuation::Rotors { speed_cmd: rotor_inputs(&m, p.params.mass, &mixer).1 }
        });
        worst = worst.max((x.pos - traj.eval(t + h).pos).norm());
    }
    assert!(worst < 1e-6, "position error {worst} m");
}
