//! `quadflat export --format setpoints`: the ENU table is the reference CSV's flat outputs
//! and feed-forward; the NED/FRD table, turned back to ENU/FLU by an inverse written here
//! from rotation matrices, equals the reference CSV; bad input writes no file.

use quadflat_tests::{cli, column, read_csv, scratch_dir};

/// Rotation matrix of a unit quaternion (w, x, y, z).
fn rot(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

fn mul(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// ZYX Euler angles to a rotation matrix, R = Rz(ψ) Ry(θ) Rx(φ).
fn zyx(phi: f64, theta: f64, psi: f64) -> [[f64; 3]; 3] {
    let (sf, cf, st, ct, sp, cp) = (phi.sin(), phi.cos(), theta.sin(), theta.cos(), psi.sin(), psi.cos());
    let rz = [[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]];
    let ry = [[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]];
    let rx = [[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]];
    mul(rz, mul(ry, rx))
}

#[test]
fn setpoints_in_enu_and_ned_round_trip_to_the_reference() {
    let dir = scratch_dir("setpoints");
    // ENU → NED swaps x and y and negates z (a proper rotation); FLU → FRD negates y, z.
    let t_ned_enu = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
    let f = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
    for preset in ["faessler-circle", "nguyen-waypoints"] {
        let (rf, ef, nf) = (dir.join("ref.csv"), dir.join("enu.csv"), dir.join("ned.csv"));
        let (code, _, err) = cli(&["reference", preset, "--dt", "0.01", "--out", rf.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        for (frame, file) in [("enu", &ef), ("ned", &nf)] {
            let (code, _, err) = cli(&[
                "export",
                preset,
                "--format",
                "setpoints",
                "--frame",
                frame,
                "--rate",
                "100",
                "--out",
                file.to_str().unwrap(),
            ]);
            assert_eq!(code, 0, "{preset} {frame}: {err}");
        }
        let (rh, r) = read_csv(&rf);
        let (eh, e) = read_csv(&ef);
        let (nh, n) = read_csv(&nf);
        assert_eq!((r.len(), e.len(), n.len()), (r.len(), r.len(), r.len()), "{preset}: one row per 10 ms");
        let rc = |row: &Vec<f64>, name: &str| row[column(&rh, name)];
        let ec = |row: &Vec<f64>, name: &str| row[column(&eh, name)];
        let nc = |row: &Vec<f64>, name: &str| row[column(&nh, name)];
        let rigid = preset.starts_with("faessler");
        let speed_max = quadflat_engine::scenario::presets::get(preset).unwrap().vehicle.rotors.speed_max;
        for ((r, e), n) in r.iter().zip(&e).zip(&n) {
            // ENU: the reference's own numbers.
            for (a, b) in
                [("x", "px"), ("y", "py"), ("z", "pz"), ("vx", "vx"), ("ax", "ax"), ("jz", "jz"), ("yaw", "yaw")]
            {
                assert_eq!(ec(e, a), rc(r, b), "{preset} {a}");
            }
            let r_enu = if rigid {
                assert_eq!([ec(e, "qw"), ec(e, "wx")], [rc(r, "qw"), rc(r, "wx")]);
                rot([rc(r, "qw"), rc(r, "qx"), rc(r, "qy"), rc(r, "qz")])
            } else {
                assert!((ec(e, "thrust_n") - rc(r, "thrust_n")).abs() < 1e-12);
                zyx(rc(r, "roll"), rc(r, "pitch"), rc(r, "yaw"))
            };
            let q_enu = [ec(e, "qw"), ec(e, "qx"), ec(e, "qy"), ec(e, "qz")];
            let d = rot(q_enu);
            for i in 0..3 {
                for j in 0..3 {
                    assert!((d[i][j] - r_enu[i][j]).abs() < 1e-12, "{preset}: ENU attitude");
                }
            }
            // NED back to ENU, independently: positions, heading, attitude, rates, thrust.
            let t = nc(n, "timestamp_us") * 1e-6;
            assert!((t - rc(r, "t")).abs() < 1e-6);
            let p = [nc(n, "position[1]"), nc(n, "position[0]"), -nc(n, "position[2]")];
            assert_eq!(p, [rc(r, "px"), rc(r, "py"), rc(r, "pz")]);
            let j = [nc(n, "jerk[1]"), nc(n, "jerk[0]"), -nc(n, "jerk[2]")];
            assert_eq!(j, [rc(r, "jx"), rc(r, "jy"), rc(r, "jz")]);
            let psi = std::f64::consts::FRAC_PI_2 - nc(n, "yaw");
            let dpsi = (psi - rc(r, "yaw")).rem_euclid(2.0 * std::f64::consts::PI);
            assert!(dpsi < 1e-12 || 2.0 * std::f64::consts::PI - dpsi < 1e-12, "{preset}: heading");
            assert_eq!(-nc(n, "yawspeed"), ec(e, "yaw_rate"));
            let r_ned = rot([nc(n, "q_d[0]"), nc(n, "q_d[1]"), nc(n, "q_d[2]"), nc(n, "q_d[3]")]);
            // R_ENU←FLU = Tᵀ R_NED←FRD Fᵀ (T and F are their own transposes).
            let back = mul(t_ned_enu, mul(r_ned, f));
            for i in 0..3 {
                for k in 0..3 {
                    assert!((back[i][k] - r_enu[i][k]).abs() < 1e-12, "{preset}: NED attitude");
                }
            }
            assert!(nc(n, "q_d[0]") >= 0.0);
            assert_eq!(
                [nc(n, "rates_sp.roll"), -nc(n, "rates_sp.pitch"), -nc(n, "rates_sp.yaw")],
                [ec(e, "wx"), ec(e, "wy"), ec(e, "wz")]
            );
            // thrust_body[2] as PX4 defines it: −T / T_max, T_max = 4 k_T ω_max², so that
            // −thrust_body = Σ ω² / (4 ω_max²) of the reference's rotor speeds; newtons apart.
            assert_eq!(nc(n, "thrust_n"), ec(e, "thrust_n"));
            let w2: f64 = (0..4).map(|i| rc(r, &format!("rotor_speed_{i}")).powi(2)).sum();
            let want = w2 / (4.0 * speed_max * speed_max);
            let got = -nc(n, "thrust_body[2]");
            assert!((got - want).abs() < 1e-9 * want && got > 0.0 && got < 1.0, "{preset}: {got} against {want}");
        }
    }
}

#[test]
fn bad_exports_are_refused_and_write_no_file() {
    let dir = scratch_dir("setpoints-bad");
    let out = dir.join("never.csv");
    for (args, says) in [
        (vec!["leg-stance-2d", "--format", "setpoints"], "rigid_drag and euler_quad"),
        (vec!["faessler-circle", "--format", "setpoints", "--rate", "-1"], "--rate"),
        (vec!["faessler-circle", "--format", "setpoints", "--rate", "1e12"], "--rate"),
        (vec!["faessler-circle", "--format", "mcap"], "invalid value 'mcap'"),
        (vec!["faessler-circle", "--format", "setpoints", "--frame", "nwu"], "invalid value 'nwu'"),
    ] {
        let mut a = vec!["export"];
        a.extend(args.iter().copied());
        a.extend(["--out", out.to_str().unwrap()]);
        let (code, _, err) = cli(&a);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} left a file");
    }
}
