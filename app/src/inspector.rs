//! The flatness-map inspector, window-free: the chain of the current model's map at one
//! instant, stage by stage from the flat outputs to the rotor speeds, with the papers'
//! equation numbers, the reference's values (those `quadflat reference` writes at that
//! time, [`quadflat_engine::reference::sample_at`]) and, beside each, the value the closed
//! loop had at the nearest logged sample.

use crate::playground::Playground;
use quadflat_engine::flat::rigid_drag::AxisHint;
use quadflat_engine::math::{Mat3, Quat, Real, Vec3};
use quadflat_engine::reference::{ReferenceSample, sample_at};
use quadflat_engine::scenario::Setup;

/// One quantity of the chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// Its symbol, e.g. `c_cmd` or `ω` (drawn in the monospace font, which has the glyphs).
    pub symbol: &'static str,
    /// Where it comes from: the paper's equation, e.g. `(15)`.
    pub eq: &'static str,
    /// Unit of every component.
    pub unit: &'static str,
    /// What it is, in words (the hover text).
    pub what: &'static str,
    /// The reference's value (one entry per component).
    pub reference: Vec<Real>,
    /// The reference CSV's column of each component; `None` for a quantity the CSV does
    /// not write (computed here from the map's values).
    pub columns: Option<Vec<&'static str>>,
    /// The closed loop's value at the same instant, where the run logs it.
    pub flown: Option<Vec<Real>>,
    /// The run's columns that hold `flown` (for highlighting their curves in the plots).
    pub trace_columns: Vec<&'static str>,
    /// Limits of each component (rotor speeds), for a bar: (min, max).
    pub limits: Option<(Real, Real)>,
}

/// A stage of the chain: a title and its quantities.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    /// Title, with the equations it covers.
    pub title: &'static str,
    /// Quantities in order.
    pub quantities: Vec<Quantity>,
}

/// The chain at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Inspection {
    /// The instant, s.
    pub t: Real,
    /// Which map: a title naming the paper.
    pub title: &'static str,
    /// The stages, from the flat outputs to the inputs.
    pub stages: Vec<Stage>,
}

/// Builds one quantity from the reference's `values` and their CSV `columns`, with the
/// flown value read from the run's `trace` columns at sample `k`.
struct Builder<'a> {
    pg: &'a Playground,
    k: usize,
}

impl Builder<'_> {
    fn flown(&self, names: &[&'static str]) -> Option<Vec<Real>> {
        let tr = &self.pg.run().trace;
        names.iter().map(|n| tr.column(n).and_then(|c| c.get(self.k).copied())).collect()
    }

    #[allow(clippy::too_many_arguments, reason = "one call site per row of a table")]
    fn q(
        &self,
        symbol: &'static str,
        eq: &'static str,
        unit: &'static str,
        what: &'static str,
        reference: Vec<Real>,
        columns: Option<Vec<&'static str>>,
        trace: &[&'static str],
    ) -> Quantity {
        let flown = if trace.is_empty() { None } else { self.flown(trace) };
        Quantity { symbol, eq, unit, what, reference, columns, flown, trace_columns: trace.to_vec(), limits: None }
    }
}

fn v3(v: &Vec3) -> Vec<Real> {
    vec![v.x, v.y, v.z]
}

fn quat(q: &Quat) -> Vec<Real> {
    vec![q.w, q.i, q.j, q.k]
}

/// The chain of `pg`'s model at time `t` (clamped to the run), or why there is none.
pub fn inspect(pg: &Playground, t: Real) -> Result<Inspection, String> {
    let trace = &pg.run().trace;
    let times = trace.t();
    let end = times.last().copied().unwrap_or(0.0);
    let t = t.clamp(0.0, end);
    let k = times.partition_point(|&x| x < t - 1e-12).min(times.len().saturating_sub(1));
    let b = Builder { pg, k };
    let setup = pg.setup();
    let sample = sample_at(setup, t, &AxisHint::default()).map_err(|e| e.to_string())?;
    Ok(match (&sample, setup) {
        (ReferenceSample::Rigid(s), Setup::Rigid(r)) => rigid(&b, t, s, r),
        (ReferenceSample::Euler(s), Setup::Euler(e)) => euler(&b, t, s, e),
        (ReferenceSample::Leg(s), _) => leg(&b, t, s),
        _ => return Err("the reference and the setup disagree on the model".into()),
    })
}

fn flat_stage(b: &Builder<'_>, f: &quadflat_engine::flat::FlatOutput, world: bool) -> Stage {
    let (p, v) = if world { (["px", "py", "pz"], ["vx", "vy", "vz"]) } else { (["x", "y", "z"], ["vx", "vy", "vz"]) };
    let mut q = vec![
        b.q("p", "flat", "m", "position, the first flat output", v3(&f.pos), Some(p.to_vec()), &["px", "py", "pz"]),
        b.q("v", "dp/dt", "m/s", "velocity", v3(&f.vel), Some(v.to_vec()), &["vx", "vy", "vz"]),
        b.q("a", "d²p/dt²", "m/s²", "acceleration", v3(&f.acc), Some(vec!["ax", "ay", "az"]), &[]),
    ];
    if world {
        q.push(b.q(
            "j",
            "d³p/dt³",
            "m/s³",
            "jerk: it sets the body rates",
            v3(&f.jerk),
            Some(vec!["jx", "jy", "jz"]),
            &[],
        ));
        q.push(b.q(
            "s",
            "d⁴p/dt⁴",
            "m/s⁴",
            "snap: it sets dω/dt and the torques",
            v3(&f.snap),
            Some(vec!["sx", "sy", "sz"]),
            &[],
        ));
    }
    Stage { title: "Flat outputs", quantities: q }
}

fn rigid(
    b: &Builder<'_>,
    t: Real,
    s: &quadflat_engine::reference::RigidReferenceSample,
    r: &quadflat_engine::sim::rigid::RigidSetup,
) -> Inspection {
    let model = &r.controller.model;
    let f = &s.flat;
    let m = &s.map;
    let g = model.gravity * Vec3::z();
    let d = model.drag;
    let alpha = f.acc + g + d.x * f.vel;
    let beta = f.acc + g + d.y * f.vel;
    let rot: &Mat3 = &m.rot;
    let (xb, yb, zb) = (rot.column(0).into_owned(), rot.column(1).into_owned(), rot.column(2).into_owned());
    let drag = model.drag_accel(rot, &f.vel);
    let mut flat = flat_stage(b, f, true);
    flat.quantities.push(b.q(
        "ψ",
        "flat",
        "rad, /s, /s²",
        "heading, the fourth flat output, with dψ/dt and d²ψ/dt²",
        vec![f.yaw, f.yaw_rate, f.yaw_acc],
        Some(vec!["yaw", "yaw_rate", "yaw_acc"]),
        &[],
    ));
    let axes = Stage {
        title: "Drag terms and body axes (7)–(13)",
        quantities: vec![
            b.q("α", "(7)", "m/s²", "a + g z_W + d_x v; x_B is orthogonal to it", v3(&alpha), None, &[]),
            b.q("β", "(8)", "m/s²", "a + g z_W + d_y v; y_B is orthogonal to it", v3(&beta), None, &[]),
            b.q("R D R^T v", "(2)", "m/s²", "the rotor drag the controller's model expects", v3(&drag), None, &[]),
            b.q("x_B", "(11)", "1", "y_C × α, normalised (y_C from ψ, (10))", v3(&xb), None, &[]),
            b.q("y_B", "(12)", "1", "β × x_B, normalised", v3(&yb), None, &[]),
            b.q("z_B", "(13)", "1", "x_B × y_B: the thrust direction", v3(&zb), None, &[]),
            b.q(
                "q",
                "R",
                "1",
                "attitude [x_B y_B z_B] as a quaternion (w, x, y, z)",
                quat(&m.att),
                Some(vec!["qw", "qx", "qy", "qz"]),
                &["qw", "qx", "qy", "qz"],
            ),
        ],
    };
    let thrust = Stage {
        title: "Thrust (14)–(15)",
        quantities: vec![
            b.q(
                "c",
                "(14)",
                "m/s²",
                "z_B · (a + g z_W + d_z v): the mass-normalised thrust",
                vec![m.thrust],
                Some(vec!["thrust"]),
                &[],
            ),
            b.q(
                "c_cmd",
                "(15)",
                "m/s²",
                "c − k_h (v · (x_B + y_B))²: the thrust to command",
                vec![m.thrust_cmd],
                Some(vec!["thrust_cmd"]),
                &["thrust_cmd"],
            ),
            b.q(
                "dc/dt",
                "(16)",
                "m/s³",
                "thrust rate, from the jerk",
                vec![m.thrust_dot],
                Some(vec!["thrust_dot"]),
                &[],
            ),
        ],
    };
    let (lo, hi) = (r.mixer.params().speed_min, r.mixer.params().speed_max);
    let mut speeds = b.q(
        "Ω",
        "mixer",
        "rad/s",
        "rotor speeds the thrust and torques need (unlimited)",
        s.speeds.iter().copied().collect(),
        Some(vec!["rotor_speed_0", "rotor_speed_1", "rotor_speed_2", "rotor_speed_3"]),
        &["rotor_speed_0", "rotor_speed_1", "rotor_speed_2", "rotor_speed_3"],
    );
    speeds.limits = Some((lo, hi));
    let rates = Stage {
        title: "Body rates, accelerations, inputs (16)–(19), (4)",
        quantities: vec![
            b.q(
                "ω",
                "(17)–(19)",
                "rad/s",
                "body rates from the jerk: ω_y (17), ω_x (18), ω_z (19)",
                v3(&m.rates),
                Some(vec!["wx", "wy", "wz"]),
                &["wx", "wy", "wz"],
            ),
            b.q(
                "dω/dt",
                "report",
                "rad/s²",
                "angular accelerations, from the snap",
                v3(&m.rates_dot),
                Some(vec!["wdx", "wdy", "wdz"]),
                &[],
            ),
            b.q(
                "τ",
                "(4)",
                "N·m",
                "J dω/dt + ω × Jω: the torques",
                v3(&m.torque),
                Some(vec!["tau_x", "tau_y", "tau_z"]),
                &["tau_x", "tau_y", "tau_z"],
            ),
            speeds,
        ],
    };
    Inspection {
        t,
        title: "Faessler 2018: from the flat outputs to attitude, thrust, rates, torques and rotor speeds",
        stages: vec![flat, axes, thrust, rates],
    }
}

fn euler(
    b: &Builder<'_>,
    t: Real,
    s: &quadflat_engine::reference::EulerReferenceSample,
    e: &quadflat_engine::sim::euler::EulerSetup,
) -> Inspection {
    let f = &s.flat;
    let m = &s.map;
    let mut flat = flat_stage(b, f, true);
    flat.quantities.push(b.q(
        "z₄",
        "(28)",
        "1",
        "tan(ψ/2): the fourth flat output",
        vec![libm::tan(0.5 * f.yaw)],
        Some(vec!["z4"]),
        &[],
    ));
    let angles = Stage {
        title: "Angles and their rates (29)–(31)",
        quantities: vec![
            b.q(
                "η",
                "(29)–(31)",
                "rad",
                "roll φ (29), pitch θ (30), yaw ψ = 2 atan z₄ (31)",
                v3(&m.eta),
                Some(vec!["roll", "pitch", "yaw"]),
                &["roll", "pitch", "yaw"],
            ),
            b.q(
                "dη/dt",
                "d/dt",
                "rad/s",
                "exact derivative of (29)–(31) (jets)",
                v3(&m.eta_dot),
                Some(vec!["roll_rate", "pitch_rate", "yaw_rate"]),
                &["roll_rate", "pitch_rate", "yaw_rate"],
            ),
            b.q(
                "d²η/dt²",
                "d²/dt²",
                "rad/s²",
                "second derivative (jets)",
                v3(&m.eta_ddot),
                Some(vec!["roll_acc", "pitch_acc", "yaw_acc"]),
                &[],
            ),
            b.q(
                "ω",
                "(2)",
                "rad/s",
                "body rates W(η) dη/dt",
                v3(&m.rates),
                Some(vec!["wx", "wy", "wz"]),
                &["wx", "wy", "wz"],
            ),
        ],
    };
    let mut speeds = b.q(
        "Ω",
        "(5)–(8)",
        "rad/s",
        "rotor speeds from T and τ (within the bounds)",
        s.speeds.iter().copied().collect(),
        Some(vec!["rotor_speed_0", "rotor_speed_1", "rotor_speed_2", "rotor_speed_3"]),
        &["rotor_speed_0", "rotor_speed_1", "rotor_speed_2", "rotor_speed_3"],
    );
    speeds.limits = Some((0.0, e.params.speed_max));
    let inputs = Stage {
        title: "Inputs (32)–(33)",
        quantities: vec![
            b.q(
                "T",
                "(32)",
                "N",
                "m |d²p/dt² + g z_W|: the thrust",
                vec![m.thrust_n],
                Some(vec!["thrust_n"]),
                &["thrust_n"],
            ),
            b.q(
                "τ",
                "(33)",
                "N·m",
                "I dω/dt + ω × Iω: the torques",
                v3(&m.torque),
                Some(vec!["tau_roll", "tau_pitch", "tau_yaw"]),
                &["tau_roll", "tau_pitch", "tau_yaw"],
            ),
            speeds,
        ],
    };
    Inspection {
        t,
        title: "Nguyen et al.: from the flat outputs and z₄ to angles, rates, thrust, torques and rotor speeds",
        stages: vec![flat, angles, inputs],
    }
}

fn leg(b: &Builder<'_>, t: Real, s: &quadflat_engine::reference::LegReferenceSample) -> Inspection {
    let st = &s.stance;
    // The flown leg from the run's body and foot.
    let flown_leg = b.flown(&["px", "py", "pz", "foot_x", "foot_y", "foot_z"]).and_then(|v| {
        let r = Vec3::new(v[0] - v[3], v[1] - v[4], v[2] - v[5]);
        let l = r.norm();
        (l > 0.0).then(|| vec![l, libm::acos((r.z / l).clamp(-1.0, 1.0)), libm::atan2(r.y, r.x)])
    });
    let flat = Stage {
        title: "Flat outputs: the body relative to the foot",
        quantities: vec![
            b.q("r", "flat", "m", "body relative to the foot", v3(&s.flat.pos), Some(vec!["x", "y", "z"]), &[]),
            b.q("dr/dt", "flat", "m/s", "velocity", v3(&s.flat.vel), Some(vec!["vx", "vy", "vz"]), &["vx", "vy", "vz"]),
            b.q("d²r/dt²", "flat", "m/s²", "acceleration", v3(&s.flat.acc), Some(vec!["ax", "ay", "az"]), &[]),
        ],
    };
    let mut spherical = b.q(
        "l, θ, φ",
        "(9)",
        "m, rad, rad",
        "leg length, angle from the vertical, azimuth",
        vec![st.l, st.theta, st.phi],
        Some(vec!["l", "theta", "phi"]),
        &[],
    );
    spherical.flown = flown_leg;
    spherical.trace_columns = vec!["px", "py", "pz", "foot_x", "foot_y", "foot_z"];
    let polar = Stage {
        title: "The leg in spherical coordinates (9a)–(9d)",
        quantities: vec![
            spherical,
            b.q(
                "d(l,θ,φ)/dt",
                "d/dt",
                "m/s, rad/s",
                "their rates",
                vec![st.l_dot, st.theta_dot, st.phi_dot],
                Some(vec!["l_dot", "theta_dot", "phi_dot"]),
                &[],
            ),
            b.q("f", "(9a)", "N", "thrust along the leg", vec![st.f], Some(vec!["f"]), &[]),
            b.q(
                "τθ τφ τψ",
                "(9b)–(9d)",
                "N·m",
                "the torques the thrust's direction gives",
                vec![st.tau_theta, st.tau_phi, st.tau_psi],
                Some(vec!["tau_theta", "tau_phi", "tau_psi"]),
                &[],
            ),
            b.q(
                "F",
                "thrust",
                "N",
                "the thrust force, world",
                v3(&st.thrust_force),
                Some(vec!["fx", "fy", "fz"]),
                &["fx", "fy", "fz"],
            ),
        ],
    };
    let vehicle = Stage {
        title: "The vehicle on its leg (rigid-body map)",
        quantities: vec![
            b.q(
                "q",
                "R",
                "1",
                "the vehicle's attitude (w, x, y, z)",
                quat(&s.vehicle.att),
                Some(vec!["qw", "qx", "qy", "qz"]),
                &["qw", "qx", "qy", "qz"],
            ),
            b.q(
                "ω",
                "(17)–(19)",
                "rad/s",
                "its body rates",
                v3(&s.vehicle.rates),
                Some(vec!["wx", "wy", "wz"]),
                &["wx", "wy", "wz"],
            ),
        ],
    };
    Inspection {
        t,
        title: "Seed 000: from the stance's flat outputs to l, θ, φ, f, τ and the vehicle",
        stages: vec![flat, polar, vehicle],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inspector's reference values equal `quadflat reference`'s rows (the same engine
    /// call writes both) at three instants, for a rigid, an Euler and a leg preset, and every
    /// flown value is the run's logged one.
    #[test]
    fn inspector_values_equal_the_reference_csv() {
        for (preset, times) in [
            ("faessler-circle", [0.5, 3.0, 7.25]),
            ("nguyen-waypoints", [1.0, 4.5, 8.75]),
            ("leg-stance-3d", [0.02, 0.05, 0.08]),
        ] {
            let pg = Playground::from_preset(preset).unwrap();
            let mut rows = Vec::new();
            let dt = 0.01;
            quadflat_engine::reference::sample(pg.setup(), dt, &mut |r| {
                rows.push(r.to_vec());
                Ok(())
            })
            .unwrap();
            let names: Vec<String> = quadflat_engine::reference::columns(pg.setup())
                .unwrap()
                .into_iter()
                .map(|c| c.name.to_string())
                .collect();
            for t in times {
                let row = &rows[(t / dt).round() as usize];
                let ins = inspect(&pg, t).unwrap();
                let mut checked = 0;
                for q in ins.stages.iter().flat_map(|s| &s.quantities) {
                    assert!(q.reference.iter().all(|x| x.is_finite()), "{preset} {}", q.symbol);
                    let Some(cols) = &q.columns else { continue };
                    for (value, col) in q.reference.iter().zip(cols) {
                        let i =
                            names.iter().position(|n| n == col).unwrap_or_else(|| panic!("{preset}: no column {col}"));
                        assert_eq!(*value, row[i], "{preset} t = {t}: {} ({col})", q.symbol);
                        checked += 1;
                    }
                }
                assert!(checked >= 20, "{preset}: only {checked} values checked");
                // Flown values are the run's own at the logged sample of that instant.
                let tr = &pg.run().trace;
                let k = tr.t().iter().position(|&x| (x - t).abs() < 1e-9).expect("a logged sample at t");
                let flown: Vec<_> =
                    ins.stages.iter().flat_map(|s| &s.quantities).filter(|q| q.flown.is_some()).collect();
                assert!(flown.len() >= 3, "{preset}: {} flown quantities", flown.len());
                for q in flown.iter().filter(|q| q.symbol != "l, θ, φ") {
                    for (v, c) in q.flown.as_ref().unwrap().iter().zip(&q.trace_columns) {
                        assert_eq!(*v, tr.column(c).unwrap()[k], "{preset}: {} {c}", q.symbol);
                    }
                }
            }
        }
    }

    /// Every text of every chain has its glyphs in the font it is drawn with: symbols and
    /// equations in monospace, the rest proportional (egui's default fonts lack combining
    /// dots, so derivatives are written d/dt).
    #[test]
    fn every_text_has_its_glyphs() {
        use eframe::egui::{Context, FontId};
        let ctx = Context::default();
        ctx.begin_pass(Default::default());
        let (prop, mono) = (FontId::proportional(14.0), FontId::monospace(14.0));
        for preset in ["faessler-circle", "nguyen-waypoints", "leg-stance-3d"] {
            let ins = inspect(&Playground::from_preset(preset).unwrap(), 0.05).unwrap();
            let mut texts = vec![(ins.title.to_string(), &prop)];
            for s in &ins.stages {
                texts.push((s.title.to_string(), &prop));
                for q in &s.quantities {
                    texts.push((q.symbol.to_string(), &mono));
                    texts.push((q.eq.to_string(), &mono));
                    texts.push((q.unit.to_string(), &mono));
                    texts.push((format!("{} — {} ({})", q.what, q.eq, q.unit), &prop));
                }
            }
            ctx.fonts_mut(|f| {
                for (text, font) in &texts {
                    let missing: String = text.chars().filter(|&c| !f.has_glyph(font, c)).collect();
                    assert!(missing.is_empty(), "{preset}: {text:?} lacks {missing:?}");
                }
            });
        }
    }

    /// A hopping scenario has no single reference: the inspector says so, it does not panic.
    #[test]
    fn hopping_has_no_single_chain() {
        let pg = Playground::from_preset("leg-hopping").unwrap();
        let e = inspect(&pg, 1.0).unwrap_err();
        assert!(e.contains("hopping"), "{e}");
    }
}
