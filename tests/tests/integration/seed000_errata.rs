//! The errata of seed 000 that the book lists (docs/src/papers/spring-leg.md), each checked against an independent
//! computation: the corrected expressions of (10), (11), (19), the Sec. 2.2 products and
//! T1, T2 of Sec. 1.2.2, the x ẍ and z z̈ lines of Sec. 1.2.5 and the θ̇ line of Sec. 1.2.4
//! agree with the Cartesian form (central differences of x = l sin θ cos φ …, the
//! Cartesian stance dynamics), and the printed ones do not; (13b)–(13c) need atan2.

use quadflat_engine::math::Vec3;
use quadflat_engine::model::spring_leg::{LegParams, spherical_basis};

/// A smooth spherical motion (l, θ, φ) with its first two derivatives at `t`.
fn q(t: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let l = (0.27 + 0.02 * (3.0 * t).sin(), 0.06 * (3.0 * t).cos(), -0.18 * (3.0 * t).sin());
    let th = (0.4 + 0.2 * (2.0 * t).sin(), 0.4 * (2.0 * t).cos(), -0.8 * (2.0 * t).sin());
    let ph = (0.7 + 0.5 * t + 0.1 * t * t, 0.5 + 0.2 * t, 0.2);
    ([l.0, th.0, ph.0], [l.1, th.1, ph.1], [l.2, th.2, ph.2])
}

fn cart(t: f64) -> Vec3 {
    let ([l, th, ph], _, _) = q(t);
    Vec3::new(l * th.sin() * ph.cos(), l * th.sin() * ph.sin(), l * th.cos())
}

/// Second derivative of the Cartesian position by central differences.
fn accel_fd(t: f64) -> Vec3 {
    let h = 1e-4;
    (cart(t + h) - cart(t) * 2.0 + cart(t - h)) / (h * h)
}

fn vel_fd(t: f64) -> Vec3 {
    let h = 1e-5;
    (cart(t + h) - cart(t - h)) / (2.0 * h)
}

#[test]
fn the_second_derivatives_10_and_11_need_their_sin_cos_swaps() {
    for t in [0.1, 0.7, 1.3] {
        let ([l, th, ph], [ld, thd, phd], [ldd, thdd, phdd]) = q(t);
        let (s, c, sp, cp) = (th.sin(), th.cos(), ph.sin(), ph.cos());
        let a = accel_fd(t);
        // (10) corrected: the 6th term has cos θ (printed sin θ), the 7th sin θ (printed cos θ).
        let x_dd = ldd * s * cp + 2.0 * ld * thd * c * cp - 2.0 * ld * s * sp * phd + l * thdd * c * cp
            - l * thd * thd * s * cp
            - 2.0 * l * thd * c * sp * phd
            - l * s * sp * phdd
            - l * s * cp * phd * phd;
        let x_dd_printed =
            x_dd + 2.0 * l * thd * c * sp * phd - 2.0 * l * thd * s * sp * phd + l * s * sp * phdd - l * c * sp * phdd;
        assert!((x_dd - a.x).abs() < 1e-5, "(10) corrected: {x_dd} vs {}", a.x);
        assert!((x_dd_printed - a.x).abs() > 1e-3, "(10) as printed agrees: the erratum is wrong");
        // (11) corrected: the 6th term has cos θ (printed sin θ).
        let y_dd = ldd * s * sp + 2.0 * ld * thd * c * sp + 2.0 * ld * s * cp * phd + l * thdd * c * sp
            - l * thd * thd * s * sp
            + 2.0 * l * thd * c * cp * phd
            + l * s * cp * phdd
            - l * s * sp * phd * phd;
        let y_dd_printed = y_dd - 2.0 * l * thd * c * cp * phd + 2.0 * l * thd * s * cp * phd;
        assert!((y_dd - a.y).abs() < 1e-5, "(11) corrected: {y_dd} vs {}", a.y);
        assert!((y_dd_printed - a.y).abs() > 1e-3, "(11) as printed agrees");
    }
}

#[test]
fn the_products_of_sec_2_2_need_one_sign_and_one_swap() {
    for t in [0.2, 0.9] {
        let ([l, th, ph], [ld, thd, _], _) = q(t);
        let (s, c, sp, cp) = (th.sin(), th.cos(), ph.sin(), ph.cos());
        let (p, v) = (cart(t), vel_fd(t));
        // x ż: the printed + l² θ̇ sin²θ cos φ is − l² θ̇ sin²θ cos φ.
        let x_zd = l * ld * s * c * cp - l * l * thd * s * s * cp;
        let x_zd_printed = l * ld * s * c * cp + l * l * thd * s * s * cp;
        assert!((x_zd - p.x * v.z).abs() < 1e-8 && (x_zd_printed - p.x * v.z).abs() > 1e-4);
        // y ż: the printed cos φ in the second term is sin φ.
        let y_zd = l * ld * s * c * sp - l * l * thd * s * s * sp;
        let y_zd_printed = l * ld * s * c * sp - l * l * thd * s * s * cp;
        assert!((y_zd - p.y * v.z).abs() < 1e-8 && (y_zd_printed - p.y * v.z).abs() > 1e-4);
    }
}

#[test]
fn the_vertical_acceleration_19_has_a_minus_on_its_tau_theta_term() {
    let leg = LegParams { damping: 0.0, ..LegParams::reference_hopper() };
    let (m, k, l0, g) = (leg.mass, leg.stiffness, leg.rest_length, leg.gravity);
    for (l, th, ph, f, tt, tp) in [(0.27, 0.35, 0.8, 9.0, 0.4, -0.2), (0.29, 0.2, -1.1, 6.0, -0.3, 0.1)] {
        let [el, et, ep] = spherical_basis(th, ph);
        // The thrust force of the seed's inputs (`docs/errata.md`): F = f e_l + τθ/l e_θ + τφ/(l sin θ) e_φ.
        let thrust = el * f + et * (tt / l) + ep * (tp / (l * f64::sin(th)));
        let a = leg.stance_accel(&(el * l), &Vec3::zeros(), &thrust);
        let corrected = (f - k * (l - l0)) / m * th.cos() - tt / (m * l) * th.sin() - g;
        let printed = (f - k * (l - l0)) / m * th.cos() + tt / (m * l) * th.sin() - g;
        assert!((a.z - corrected).abs() < 1e-9, "{} vs {corrected}", a.z);
        assert!((a.z - printed).abs() > 1e-3);
    }
}

#[test]
fn t1_and_t2_of_sec_1_2_2_are_1a_and_1b_times_sin_and_cos() {
    // (1a) m l̈ = m l θ̇² − k (l − l0) − m g cos θ + f, (1b corrected)
    // m l² θ̈ = m g l sin θ − 2 m l l̇ θ̇ + τ, from the 2D stance equations of the engine.
    let leg = LegParams { damping: 0.0, ..LegParams::reference_hopper() };
    let (m, k, l0, g) = (leg.mass, leg.stiffness, leg.rest_length, leg.gravity);
    let (l, th, ld, thd, f, tau) = (0.27, 0.3, -0.4, 1.2, 8.0, 0.3);
    let [ldd, thdd] = leg.polar_accel([l, th], [ld, thd], f, tau);
    let (s, c) = (th.sin(), th.cos());
    // T1 = (1a)·sin θ: its gravity term is m g sin θ cos θ (printed with an extra l).
    let t1 = m * l * thd * thd * s - k * (l - l0) * s - m * g * s * c + f * s;
    assert!((m * ldd * s - t1).abs() < 1e-9);
    assert!((m * ldd * s - (t1 + m * g * s * c - m * g * l * s * c)).abs() > 1e-3);
    // T2 = (1b)·cos θ: m g l sin θ cos θ (printed without the l) and −2 m l l̇ θ̇ cos θ.
    let t2 = m * g * l * s * c - 2.0 * m * l * ld * thd * c + tau * c;
    assert!((m * l * l * thdd * c - t2).abs() < 1e-9);
    assert!((m * l * l * thdd * c - (t2 - m * g * l * s * c + m * g * s * c)).abs() > 1e-3);
}

#[test]
fn the_products_x_xdd_and_z_zdd_of_sec_1_2_5_divide_tau_by_m_not_m_l() {
    // The 2D stance with the seed's inputs: F = f e_l + τ/l e_θ in the x–z plane
    // (x = l sin θ, z = l cos θ), flown by the engine's Cartesian stance dynamics.
    let leg = LegParams { damping: 0.0, ..LegParams::reference_hopper() };
    let (m, k, l0, g) = (leg.mass, leg.stiffness, leg.rest_length, leg.gravity);
    for (l, th, f, tau) in [(0.27, 0.35, 9.0, 0.4), (0.24, -0.2, 6.0, -0.3)] {
        let (s, c) = (f64::sin(th), f64::cos(th));
        let (el, et) = (Vec3::new(s, 0.0, c), Vec3::new(c, 0.0, -s));
        let a = leg.stance_accel(&(el * l), &Vec3::zeros(), &(el * f + et * (tau / l)));
        let (x, z) = (l * s, l * c);
        let spring = k * l * (l - l0);
        // Corrected: the τ terms are ±τ sin θ cos θ / m.
        let x_xdd = -spring * s * s / m + l * f * s * s / m + tau * s * c / m;
        let z_zdd = -spring * c * c / m - g * z + l * f * c * c / m - tau * s * c / m;
        assert!((x * a.x - x_xdd).abs() < 1e-9, "x ẍ: {} vs {x_xdd}", x * a.x);
        assert!((z * a.z - z_zdd).abs() < 1e-9, "z z̈: {} vs {z_zdd}", z * a.z);
        // As printed, with m l: each line is wrong (l ≠ 1) ...
        let x_xdd_printed = x_xdd - tau * s * c / m + tau * s * c / (m * l);
        let z_zdd_printed = z_zdd + tau * s * c / m - tau * s * c / (m * l);
        assert!((x * a.x - x_xdd_printed).abs() > 1e-3);
        assert!((z * a.z - z_zdd_printed).abs() > 1e-3);
        // ... but the two errors cancel in the sum, so f of (8a) holds.
        let sum = -spring / m - g * z + l * f / m;
        assert!((x_xdd_printed + z_zdd_printed - sum).abs() < 1e-9);
        assert!((x * a.x + z * a.z - sum).abs() < 1e-9);
    }
}

#[test]
fn the_theta_rate_of_sec_1_2_4_divides_by_x2_plus_z2_and_13b_13c_need_atan2() {
    // θ̇ = (ẋ z − ż x) / l² with l² = x² + z² (printed "r² + z²" in the line before (7b)).
    for t in [0.2, 0.9] {
        let ([l, th, _], [_, thd, _], _) = q(t);
        let (x, z) = (l * th.sin(), l * th.cos());
        let h = 1e-6;
        let xz = |t: f64| {
            let ([l, th, _], _, _) = q(t);
            (l * th.sin(), l * th.cos())
        };
        let ((x1, z1), (x0, z0)) = (xz(t + h), xz(t - h));
        let (xd, zd) = ((x1 - x0) / (2.0 * h), (z1 - z0) / (2.0 * h));
        assert!(((xd * z - zd * x) / (x * x + z * z) - thd).abs() < 1e-6);
    }
    // (13b)–(13c) as arctan of a quotient lose the quadrant: a leg pointing to −x, −y has
    // φ = −135°, where arctan(y / x) gives 45°. The engine's stance map uses atan2.
    let leg = LegParams::reference_hopper();
    let out = quadflat_engine::flat::FlatOutput { pos: Vec3::new(-0.1, -0.1, 0.25), ..Default::default() };
    let st = quadflat_engine::flat::spring_leg::stance_map(&leg, &out, 0.01, false);
    assert!((st.phi.to_degrees() + 135.0).abs() < 1e-9, "φ = {}°", st.phi.to_degrees());
    assert!((f64::atan(-0.1 / -0.1).to_degrees() - 45.0).abs() < 1e-9, "the printed form's answer");
    let el = spherical_basis(st.theta, st.phi)[0];
    assert!((el - out.pos / out.pos.norm()).norm() < 1e-12, "the map's angles give the leg's direction back");
    let printed = spherical_basis(st.theta, f64::atan(-0.1 / -0.1))[0];
    assert!((printed - out.pos / out.pos.norm()).norm() > 0.1);
}
