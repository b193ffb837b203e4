//! The body-rate loop's PD form (Faessler et al. Sec. VII-B: body rates "tracked by a PD
//! controller"): `controller.k_rate_d` adds J K_d (ω̇_ref − ω̇), ω̇ from the gyro by a
//! backward difference; zero keeps the P-plus-feed-forward loop to the bit.

use quadflat::digest::run_digest;
use quadflat_engine::scenario::presets;

fn with(preset: &str, sets: &[(&str, &str)]) -> quadflat_engine::scenario::Scenario {
    presets::get(preset).unwrap().with_overrides(sets).unwrap().0
}

#[test]
fn a_zero_derivative_gain_is_the_p_loop_to_the_bit() {
    for preset in ["faessler-circle", "leg-hopping"] {
        let plain = run_digest(&presets::get(preset).unwrap()).unwrap();
        let zero = run_digest(&with(preset, &[("controller.k_rate_d", "[0, 0, 0]")])).unwrap();
        assert_eq!(plain, zero, "{preset}");
    }
}

#[test]
fn the_pd_loop_flies_differently_and_as_well() {
    let run = |sets: &[(&str, &str)]| {
        let sc = with("faessler-circle", sets);
        let setup = sc.validate().unwrap();
        let mut sim = setup.vehicle().simulate();
        let mut rows = 0usize;
        quadflat_engine::sim::run_into(&mut *sim, &mut |_| {
            rows += 1;
            Ok::<(), std::convert::Infallible>(())
        })
        .unwrap();
        (sim.outcome(), rows, run_digest(&sc).unwrap())
    };
    let (p, rows_p, digest_p) = run(&[]);
    let (pd, rows_pd, digest_pd) = run(&[("controller.k_rate_d", "[0.2, 0.2, 0.1]")]);
    assert_eq!(rows_p, rows_pd);
    assert_ne!(digest_p, digest_pd, "the derivative gain changes nothing");
    let (sp, spd) = (p.summary(), pd.summary());
    assert_eq!(spd["status"], "completed", "{spd:?}");
    let (ep, epd) = (sp["rmse_m"].as_f64().unwrap(), spd["rmse_m"].as_f64().unwrap());
    assert!(epd < 1.5 * ep && epd > 0.0, "PD {epd} against P {ep}");
}

#[test]
fn a_negative_derivative_gain_is_refused_naming_it() {
    let e =
        presets::get("faessler-circle").unwrap().with_overrides(&[("controller.k_rate_d", "[0, -1, 0]")]).unwrap_err();
    assert!(e.to_string().contains("controller.k_rate_d[1]"), "{e}");
}
