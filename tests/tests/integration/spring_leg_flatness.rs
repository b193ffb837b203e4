//! Stance-phase flatness of the spring-legged quadrotor (seed 000): the engine's Cartesian
//! map against the seed's own equations of motion (open-loop round trips in 2D and 3D),
//! against its closed forms, 2D against 3D, the vertical leg, and the full vehicle's body
//! rates against finite differences of its attitude.

use quadflat_engine::flat::FlatOutput;
use quadflat_engine::flat::rigid_drag::AxisHint;
use quadflat_engine::flat::spring_leg::{seed_map_2d, seed_map_3d, stance_map, vehicle_map};
use quadflat_engine::math::Vec3;
use quadflat_engine::model::spring_leg::{LegParams, spherical_basis};
use quadflat_engine::scenario::presets;

/// A polynomial per axis with exact derivatives up to snap.
struct Poly3([[f64; 6]; 3]);

impl Poly3 {
    fn eval(&self, t: f64, yaw: f64) -> FlatOutput {
        let d = |c: &[f64; 6], k: usize| -> f64 {
            (k..6)
                .map(|i| {
                    let fall: f64 = (0..k).map(|j| (i - j) as f64).product();
                    fall * c[i] * t.powi((i - k) as i32)
                })
                .sum()
        };
        let v = |k: usize| Vec3::new(d(&self.0[0], k), d(&self.0[1], k), d(&self.0[2], k));
        FlatOutput { pos: v(0), vel: v(1), acc: v(2), jerk: v(3), snap: v(4), yaw, yaw_rate: 0.3, yaw_acc: 0.0 }
    }
}

fn leg() -> LegParams {
    LegParams { mass: 0.61, stiffness: 450.0, rest_length: 0.3, damping: 1.5, gravity: 9.81 }
}

/// A compress-and-extend stance, away from the vertical (the spherical form divides by sin θ).
fn stance_3d() -> Poly3 {
    Poly3([[0.08, 0.9, -1.5, 0.6, 0.0, 0.0], [0.05, -0.4, 0.8, 0.5, -1.0, 0.0], [0.28, -0.9, 3.0, 0.5, -2.0, 1.0]])
}

fn rk4<const N: usize>(x: [f64; N], t: f64, h: f64, f: impl Fn(f64, [f64; N]) -> [f64; N]) -> [f64; N] {
    let add = |a: [f64; N], b: [f64; N], s: f64| -> [f64; N] { std::array::from_fn(|i| a[i] + s * b[i]) };
    let k1 = f(t, x);
    let k2 = f(t + h / 2.0, add(x, k1, h / 2.0));
    let k3 = f(t + h / 2.0, add(x, k2, h / 2.0));
    let k4 = f(t + h, add(x, k3, h));
    std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// Integrates the seed's spherical equations (9a)–(9c) of `plant` over 0.25 s at 10 kHz, with
/// the inputs f, τθ, τφ the map computes for `map` along `traj`, from the map's initial
/// state. Returns (largest distance from the plan, distance at the end), m.
fn spherical_round_trip(map: &LegParams, plant: &LegParams, traj: &Poly3) -> (f64, f64) {
    let s0 = stance_map(map, &traj.eval(0.0, 0.0), 0.0, false);
    let mut x = [s0.l, s0.theta, s0.phi, s0.l_dot, s0.theta_dot, s0.phi_dot];
    let (h, n) = (1e-4, 2500);
    let (mut worst, mut last): (f64, f64) = (0.0, 0.0);
    for k in 0..n {
        let t = k as f64 * h;
        x = rk4(x, t, h, |t, s| {
            let m = stance_map(map, &traj.eval(t, 0.0), 0.0, false);
            let acc = plant.spherical_accel([s[0], s[1], s[2]], [s[3], s[4], s[5]], m.f, m.tau_theta, m.tau_phi);
            [s[3], s[4], s[5], acc[0], acc[1], acc[2]]
        });
        let r = spherical_basis(x[1], x[2])[0] * x[0];
        last = (r - traj.eval(t + h, 0.0).pos).norm();
        worst = worst.max(last);
    }
    (worst, last)
}

#[test]
fn the_seeds_spherical_equations_driven_by_the_map_reproduce_the_3d_stance() {
    let (p, traj) = (leg(), stance_3d());
    let (worst, _) = spherical_round_trip(&p, &p, &traj);
    assert!(worst < 1e-6, "round trip drifts {worst} m");
    // The same inputs with a stiffer spring miss the plan: the check can fail.
    let stiff = LegParams { stiffness: 1.1 * p.stiffness, ..p };
    let (_, miss) = spherical_round_trip(&p, &stiff, &traj);
    assert!(miss > 1e-3, "a 10 % stiffer spring still tracks ({miss} m)");
}

#[test]
fn the_seeds_polar_equations_driven_by_the_map_reproduce_the_2d_stance() {
    let p = leg();
    let traj = Poly3([[-0.1, 1.0, -0.8, 0.4, 0.0, 0.0], [0.0; 6], [0.27, -0.8, 3.2, -1.0, 0.0, 0.0]]);
    let s0 = stance_map(&p, &traj.eval(0.0, 0.0), 0.0, true);
    let mut x = [s0.l, s0.theta, s0.l_dot, s0.theta_dot];
    let (h, n) = (1e-4, 2500);
    let mut worst: f64 = 0.0;
    for k in 0..n {
        let t = k as f64 * h;
        x = rk4(x, t, h, |t, s| {
            let m = stance_map(&p, &traj.eval(t, 0.0), 0.0, true);
            let acc = p.polar_accel([s[0], s[1]], [s[2], s[3]], m.f, m.tau_theta);
            [s[2], s[3], acc[0], acc[1]]
        });
        let r = Vec3::new(x[0] * x[1].sin(), 0.0, x[0] * x[1].cos());
        worst = worst.max((r - traj.eval(t + h, 0.0).pos).norm());
    }
    assert!(worst < 1e-6, "2D round trip drifts {worst} m");
    // θ crosses zero on the way (signed in 2D): the polar form has no trouble there.
    let th: Vec<f64> = (0..=25).map(|k| stance_map(&p, &traj.eval(0.01 * k as f64, 0.0), 0.0, true).theta).collect();
    assert!(th.iter().any(|&a| a < 0.0) && th.iter().any(|&a| a > 0.0), "{th:?}");
}

#[test]
fn spherical_values_agree_with_the_cartesian_force_and_the_seeds_closed_forms() {
    let p = LegParams { damping: 0.0, ..leg() };
    let traj = stance_3d();
    for k in 0..=30 {
        let out = traj.eval(0.01 * k as f64, 0.0);
        let s = stance_map(&p, &out, 0.0, false);
        let [el, et, ep] = spherical_basis(s.theta, s.phi);
        let back = el * s.f + et * (s.tau_theta / s.l) + ep * (s.tau_phi / (s.l * s.theta.sin()));
        assert!((back - s.thrust_force).norm() < 1e-9, "{back:?} vs {:?}", s.thrust_force);
        let seed = seed_map_3d(&p, out.pos, out.vel, out.acc);
        let ours = [s.l, s.theta, s.phi, s.l_dot, s.theta_dot, s.phi_dot, s.f, s.tau_theta, s.tau_phi];
        for (i, (a, b)) in ours.iter().zip(&seed).enumerate() {
            assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "quantity {i}: {a} vs seed {b}");
        }
    }
}

#[test]
fn the_2d_map_is_the_3d_map_with_y_zero() {
    let p = LegParams { damping: 0.0, ..leg() };
    for &(x, z, xd, zd, xdd, zdd) in &[(0.1, 0.27, 0.5, -0.8, -2.0, 6.0), (-0.12, 0.25, 0.9, 0.3, 1.0, -3.0)] {
        let out = FlatOutput {
            pos: Vec3::new(x, 0.0, z),
            vel: Vec3::new(xd, 0.0, zd),
            acc: Vec3::new(xdd, 0.0, zdd),
            ..FlatOutput::default()
        };
        let (s2, s3) = (stance_map(&p, &out, 0.0, true), stance_map(&p, &out, 0.0, false));
        assert!((s2.thrust_force - s3.thrust_force).norm() < 1e-12 && s2.thrust_force.y == 0.0);
        assert!((s2.f - s3.f).abs() < 1e-12 && (s2.l - s3.l).abs() < 1e-15 && (s2.l_dot - s3.l_dot).abs() < 1e-12);
        // 3D has θ ≥ 0 with φ = 0 or π; 2D signs θ by the side of the foot.
        let sign = if x >= 0.0 { 1.0 } else { -1.0 };
        assert!((s2.theta - sign * s3.theta).abs() < 1e-12 && (s2.theta_dot - sign * s3.theta_dot).abs() < 1e-12);
        assert!((s2.tau_theta - sign * s3.tau_theta).abs() < 1e-12 && s3.tau_phi.abs() < 1e-12);
        assert_eq!((s2.phi, s2.phi_dot, s2.tau_phi), (0.0, 0.0, 0.0));
        // The seed's 2D closed forms (7)–(8).
        let seed = seed_map_2d(&p, x, z, xd, zd, xdd, zdd);
        let ours = [s2.theta, s2.theta_dot, s2.l, s2.l_dot, s2.f, s2.tau_theta];
        for (a, b) in ours.iter().zip(&seed) {
            assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{ours:?} vs seed {seed:?}");
        }
    }
}

#[test]
fn a_vertical_leg_gives_finite_outputs_continuous_with_its_neighbourhood() {
    let p = leg();
    let at = |x: f64| FlatOutput {
        pos: Vec3::new(x, 0.0, 0.26),
        vel: Vec3::new(0.4, 0.0, -0.5),
        acc: Vec3::new(0.0, 0.0, 8.0),
        yaw_acc: 1.0,
        ..FlatOutput::default()
    };
    let s0 = stance_map(&p, &at(0.0), 2e-3, false);
    let vals = [s0.l, s0.l_dot, s0.theta, s0.theta_dot, s0.phi, s0.phi_dot, s0.f, s0.tau_theta, s0.tau_phi];
    assert!(vals.iter().all(|v| v.is_finite()) && s0.thrust_force.iter().all(|v| v.is_finite()), "{s0:?}");
    assert_eq!(s0.theta, 0.0);
    assert!((s0.tau_psi - 2e-3).abs() < 1e-15);
    // Just off the vertical, on the side the body is moving to: the same values.
    let s1 = stance_map(&p, &at(1e-7), 2e-3, false);
    assert!((s1.f - s0.f).abs() < 1e-5 && (s1.theta_dot - s0.theta_dot).abs() < 1e-4 && (s1.phi - s0.phi).abs() < 1e-9);
    assert!((s1.thrust_force - s0.thrust_force).norm() < 1e-5);
    // At l = 0 nothing is NaN either.
    let z = stance_map(&p, &FlatOutput::default(), 0.0, false);
    assert!(z.f.is_finite() && z.tau_theta.is_finite() && z.thrust_force.iter().all(|v| v.is_finite()));
}

#[test]
fn the_full_vehicles_body_rates_match_finite_differences_of_its_attitude() {
    let setup = presets::faessler_circle().validate().unwrap();
    let rigid = setup.rigid().unwrap().plant.params.clone();
    // A soft leg, so the rotors carry part of the weight and the thrust stays upright.
    let p = LegParams { mass: rigid.mass, stiffness: 60.0, ..leg() };
    let traj = stance_3d();
    let foot = Vec3::new(1.0, -2.0, 0.0);
    let map = |t: f64| vehicle_map(&rigid, &p, foot, &traj.eval(t, 0.2 + 0.3 * t), &AxisHint::default());
    let h = 1e-5;
    let mut checked = 0;
    for k in 1..25 {
        let t = 0.01 * k as f64;
        let (a, b, c) = (map(t - h), map(t), map(t + h));
        assert!(!b.singular.any(), "t {t}: {:?}, thrust {}", b.singular, b.thrust);
        // Thrust along z_B balances m(a + g) minus the leg force.
        let s = stance_map(&p, &traj.eval(t, 0.0), 0.0, false);
        assert!((b.rot.column(2) * (b.thrust * p.mass) - s.thrust_force).norm() < 1e-9);
        let rdot = (c.rot - a.rot) / (2.0 * h);
        let w = b.rot.transpose() * rdot;
        let fd = Vec3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        assert!((fd - b.rates).norm() < 1e-5 * (1.0 + b.rates.norm()), "t {t}: ω {:?} vs fd {fd:?}", b.rates);
        let fd_dot = (c.rates - a.rates) / (2.0 * h);
        assert!(
            (fd_dot - b.rates_dot).norm() < 1e-4 * (1.0 + b.rates_dot.norm()),
            "t {t}: ω̇ {:?} vs fd {fd_dot:?}",
            b.rates_dot
        );
        checked += 1;
    }
    assert_eq!(checked, 24);
}
