//! Guards the special cases of the Faessler report's Sec. 4: free fall, α parallel to
//! y_C, β parallel to x_B, inverted flight and zero denominators give finite outputs with
//! the prescribed fallbacks, never NaN.

use proptest::prelude::*;
use quadflat_engine::flat::FlatOutput;
use quadflat_engine::flat::rigid_drag::{AxisHint, RigidFlatState, flat_map};
use quadflat_engine::math::{Mat3, Real, Vec3, cos, sin};
use quadflat_engine::model::RigidDragParams;

fn params(dx: Real, dy: Real) -> RigidDragParams {
    RigidDragParams {
        mass: 0.61,
        inertia: Mat3::from_diagonal(&Vec3::new(2.5e-3, 2.1e-3, 4.3e-3)),
        drag: Vec3::new(dx, dy, 0.0),
        k_h: 0.009,
        a_matrix: Mat3::zeros(),
        b_matrix: Mat3::zeros(),
        gravity: 9.81,
    }
}

fn finite(m: &RigidFlatState) -> bool {
    m.rot.iter().all(|x| x.is_finite())
        && m.att.coords.iter().all(|x| x.is_finite())
        && [m.thrust, m.thrust_cmd, m.thrust_dot].iter().all(|x| x.is_finite())
        && m.rates.iter().chain(m.rates_dot.iter()).chain(m.torque.iter()).all(|x| x.is_finite())
}

fn orthonormal(r: &Mat3) -> bool {
    (r.transpose() * r - Mat3::identity()).norm() < 1e-12 && (r.determinant() - 1.0).abs() < 1e-12
}

#[test]
fn free_fall_keeps_the_hinted_attitude_and_zero_rates() {
    let f = FlatOutput {
        pos: Vec3::new(0.0, 0.0, 5.0),
        acc: Vec3::new(0.0, 0.0, -9.81),
        jerk: Vec3::new(0.1, 0.0, 0.0),
        yaw: 0.4,
        yaw_rate: 0.3,
        ..FlatOutput::default()
    };
    // Estimated attitude tilted 0.2 rad about x: its x-axis is kept (projected off y_C).
    let tilt = Mat3::new(1.0, 0.0, 0.0, 0.0, cos(0.2), -(sin(0.2)), 0.0, sin(0.2), cos(0.2));
    let m = flat_map(&params(0.0, 0.0), &f, &AxisHint::from_matrix(&tilt));
    assert!(finite(&m) && orthonormal(&m.rot));
    assert!(m.singular.x_axis_fallback && m.singular.rates_zeroed);
    assert_eq!(m.rates, Vec3::zeros());
    assert_eq!(m.rates_dot, Vec3::zeros());
    assert!(m.thrust.abs() < 1e-12);
    let y_c = Vec3::new(-(sin(0.4)), cos(0.4), 0.0);
    assert!(m.rot.column(0).dot(&y_c).abs() < 1e-12, "x_B ⟂ y_C");
    // A hint whose x-axis is y_C itself leaves nothing to project: x_B = x_C.
    let m = flat_map(&params(0.0, 0.0), &f, &AxisHint { x_b: y_c, z_b: Vec3::z() });
    assert!(finite(&m));
    assert!((m.rot.column(0) - Vec3::new(cos(0.4), sin(0.4), 0.0)).norm() < 1e-12);
}

#[test]
fn alpha_parallel_to_y_c_uses_the_projected_estimate() {
    // α = a + g z_W = (0, 5, 0) ∥ y_C for ψ = 0.
    let f = FlatOutput { acc: Vec3::new(0.0, 5.0, -9.81), ..FlatOutput::default() };
    let m = flat_map(&params(0.0, 0.0), &f, &AxisHint::default());
    assert!(finite(&m) && orthonormal(&m.rot));
    assert!(m.singular.x_axis_fallback);
    assert!(!m.singular.y_axis_fallback);
    // Thrust still points along α: z_B ∥ (0, 1, 0), c = 5.
    assert!((m.thrust - 5.0).abs() < 1e-12);
}

#[test]
fn beta_parallel_to_x_b_uses_the_estimated_z_axis() {
    // d_x = 0.5, d_y = 0.3, v = (1, 0, 5): α = (0, 0, 1) so x_B = x_W, β = (−0.2, 0, 0) ∥ x_B.
    let p = params(0.5, 0.3);
    let v = Vec3::new(1.0, 0.0, 5.0);
    let a = Vec3::new(0.0, 0.0, 1.0) - Vec3::new(0.0, 0.0, 9.81) - 0.5 * v;
    let f = FlatOutput { vel: v, acc: a, ..FlatOutput::default() };
    let m = flat_map(&p, &f, &AxisHint::default());
    assert!(finite(&m) && orthonormal(&m.rot));
    assert!(m.singular.y_axis_fallback && !m.singular.x_axis_fallback);
    assert!((m.rot.column(1) - Vec3::y()).norm() < 1e-12, "y_B = z_B,est × x_B");
}

#[test]
fn inverted_flight_is_flagged_and_finite() {
    let f = FlatOutput { acc: Vec3::new(0.3, 0.0, -20.0), yaw: 0.0, yaw_rate: 0.5, ..FlatOutput::default() };
    let m = flat_map(&params(0.5, 0.3), &f, &AxisHint::default());
    assert!(finite(&m) && orthonormal(&m.rot));
    assert!(m.singular.inverted);
    assert!(m.rot[(2, 2)] < 0.0, "upside down");
    assert!(m.thrust > 0.0);
    // The heading is off by 180°, as the report states.
    assert!(m.rot[(0, 0)] < 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Never NaN, for any finite flat output, including exactly singular ones.
    #[test]
    fn map_is_finite_everywhere(
        vel in prop::array::uniform3(-20.0..20.0f64),
        acc in prop::array::uniform3(-30.0..30.0f64),
        jerk in prop::array::uniform3(-100.0..100.0f64),
        snap in prop::array::uniform3(-500.0..500.0f64),
        yaw in -7.0..7.0f64, yaw_rate in -5.0..5.0f64, yaw_acc in -20.0..20.0f64,
        dx in 0.0..1.0f64, dy in 0.0..1.0f64, free_fall in any::<bool>(),
    ) {
        let mut acc = Vec3::from(acc);
        let mut vel = Vec3::from(vel);
        if free_fall { acc = Vec3::new(0.0, 0.0, -9.81); vel = Vec3::zeros(); }
        let f = FlatOutput { pos: Vec3::zeros(), vel, acc, jerk: Vec3::from(jerk), snap: Vec3::from(snap), yaw, yaw_rate, yaw_acc };
        let m = flat_map(&params(dx, dy), &f, &AxisHint::default());
        prop_assert!(finite(&m));
        prop_assert!(orthonormal(&m.rot));
    }
}

/// A reference through free fall: below 0.1 % of g of thrust the report's rule gives
/// ω = ω̇ = 0 (flagged); just above it the rates are those of the map, bounded by
/// ‖⃛p‖ / (10⁻³ g); finite everywhere, with no huge rates a sample from the zero.
#[test]
fn a_reference_through_free_fall_has_zero_rates_where_the_report_says_and_finite_ones_elsewhere() {
    let p = params(0.0, 0.0);
    let g = p.gravity;
    let jerk = Vec3::new(1.0, 0.3, 0.0);
    for k in -200..=200 {
        // The vertical acceleration sweeps through −g: c = s·g, s from −2 % to +2 %.
        let s = k as Real * 1e-4;
        let f = FlatOutput { acc: Vec3::new(0.0, 0.0, -g + s * g), jerk, ..FlatOutput::default() };
        let m = flat_map(&p, &f, &AxisHint::default());
        assert!(finite(&m), "s = {s}: {m:?}");
        if s.abs() < 1e-3 {
            assert!(m.singular.rates_zeroed, "s = {s}");
            assert_eq!((m.rates, m.rates_dot), (Vec3::zeros(), Vec3::zeros()), "s = {s}");
        } else if s.abs() > 1.1e-3 {
            assert!(!m.singular.rates_zeroed, "s = {s}");
            // ω_x, ω_y ≈ ⃛p / c: about 1 / (s g) here, never beyond 1 / (10⁻³ g).
            let w = m.rates.norm();
            assert!(w > 0.5 * jerk.norm() / (s.abs() * g) && w < 2.0 * jerk.norm() / (1e-3 * g), "s = {s}: ω = {w}");
        }
    }
}
