//! The flatness-map inspector, window-free: the chain of the current model's map at one
//! instant as the engine's vehicle gives it ([`quadflat_engine::vehicle::Reference::inspect`]:
//! stages, equation numbers, the reference's values, those `quadflat reference` writes at
//! that time) and, beside each, the value the closed loop had at the nearest logged sample.

use crate::playground::Playground;
use quadflat_engine::math::Real;
pub use quadflat_engine::vehicle::{Inspection, Quantity, Stage};

/// The chain of `pg`'s model at time `t` (clamped to the run), or why there is none.
pub fn inspect(pg: &Playground, t: Real) -> Result<Inspection, String> {
    let trace = &pg.run().trace;
    let times = trace.t();
    let end = times.last().copied().unwrap_or(0.0);
    let t = t.clamp(0.0, end);
    let k = times.partition_point(|&x| x < t - 1e-12).min(times.len().saturating_sub(1));
    let run = pg.run();
    let mut ins = pg.setup().reference_flown(&run.planned).and_then(|mut r| r.inspect(t)).map_err(|e| e.to_string())?;
    if let Some(stage) = obstacles_stage(pg, t) {
        ins.stages.push(stage);
    }
    ins.fill_flown(|name| trace.column(name).and_then(|c| c.get(k).copied()));
    Ok(ins)
}

/// With obstacles: the reference's clearance at `t` (the run's beside it) and the corridor
/// polytope the plan is in then.
fn obstacles_stage(pg: &Playground, t: Real) -> Option<quadflat_engine::vehicle::inspect::Stage> {
    use quadflat_engine::vehicle::inspect::{Quantity, Stage};
    let obstacles = &pg.scenario().obstacles;
    if obstacles.is_empty() {
        return None;
    }
    let p = pg.setup().trajectory().eval(t).pos;
    let clearance = obstacles.iter().map(|o| o.distance(p)).fold(Real::INFINITY, Real::min);
    let radius = quadflat_engine::scenario::obstacles::vehicle_radius(pg.scenario());
    let mut d = Quantity::new(
        "d",
        "min over obstacles",
        "m",
        "distance from the body's centre to the nearest obstacle",
        vec![clearance],
    );
    d.trace_columns = vec![quadflat_engine::sim::collision::CLEARANCE_COLUMN];
    let mut quantities = vec![
        d,
        Quantity::new("r", "vehicle.radius", "m", "the vehicle radius: d below it is a collision", vec![radius]),
    ];
    if let Some(plan) = pg.plan()
        && plan.corridor_times.len() >= 2
    {
        let j = plan.corridor_times.partition_point(|&x| x <= t).clamp(1, plan.corridor_times.len() - 1) - 1;
        quantities.push(Quantity::new(
            "P",
            "corridor",
            "1",
            "the corridor polytope the plan is in at t",
            vec![j as Real],
        ));
    }
    Some(Stage { title: "Obstacles and the corridor", quantities })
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
            quadflat_engine::reference::sample(pg.setup().vehicle(), dt, &mut |r| {
                rows.push(r.to_vec());
                Ok(())
            })
            .unwrap();
            let names: Vec<String> = quadflat_engine::reference::columns(pg.setup().vehicle())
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
        for (preset, t) in [
            ("faessler-circle", 0.05),
            ("nguyen-waypoints", 0.05),
            ("leg-stance-3d", 0.05),
            ("leg-hopping", 0.05),
            ("leg-hopping", 1.5),
        ] {
            let ins = inspect(&Playground::from_preset(preset).unwrap(), t).unwrap();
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

    /// A hopping run has no single reference, but at the playhead the inspector shows the
    /// stance or the flight the run planned there: in stance the seed's spherical leg and
    /// the vehicle on it, which the flown leg follows within 2 cm; in flight the ballistic
    /// flat outputs and the vehicle's map, at the flown position within 5 cm.
    #[test]
    fn hopping_shows_the_stance_or_flight_at_the_playhead() {
        for preset in ["leg-hopping", "leg-hopping-path"] {
            let pg = Playground::from_preset(preset).unwrap();
            let tr = &pg.run().trace;
            assert!(pg.run().planned.len() >= 4, "{preset}: {} planned", pg.run().planned.len());
            let n = tr.len();
            let inside = |k: usize, stance: bool| (k - 3..=k + 3).all(|j| tr.in_stance(j) == stance);
            let ks = (n / 4..n - 3).find(|&k| inside(k, true)).expect("a stance sample");
            let kf = (n / 4..n - 3).find(|&k| inside(k, false)).expect("a flight sample");
            let ins = inspect(&pg, tr.t()[ks]).unwrap();
            assert!(ins.title.contains("stance"), "{preset}: {}", ins.title);
            let all: Vec<_> = ins.stages.iter().flat_map(|s| &s.quantities).collect();
            let leg = all.iter().find(|q| q.symbol == "l, θ, φ").unwrap();
            let flown = leg.flown.as_ref().expect("the flown leg");
            assert!((leg.reference[0] - flown[0]).abs() < 0.02, "{preset}: l {} vs {}", leg.reference[0], flown[0]);
            assert!(all.iter().all(|q| q.columns.is_none()), "{preset}: no reference rows to name");
            let ins = inspect(&pg, tr.t()[kf]).unwrap();
            assert!(ins.title.contains("flight"), "{preset}: {}", ins.title);
            let p = &ins.stages[0].quantities[0];
            let d: f64 = p.reference.iter().zip(p.flown.as_ref().unwrap()).map(|(a, b)| (a - b).powi(2)).sum();
            assert!(d.sqrt() < 0.05, "{preset}: flown {:.3} m from the flight", d.sqrt());
            let all: Vec<_> = ins.stages.iter().flat_map(|s| &s.quantities).collect();
            assert!(all.iter().all(|q| q.reference.iter().all(|x| x.is_finite())), "{preset}");
        }
    }

    /// With obstacles the chain ends with the clearance (the reference's, computed here
    /// from the obstacles, and the run's logged one) and the corridor polytope the plan is in.
    #[test]
    fn the_inspector_shows_the_clearance_and_the_corridor() {
        let pg = Playground::from_preset("nguyen-forest").unwrap();
        let radius = quadflat_engine::scenario::obstacles::vehicle_radius(pg.scenario());
        for t in [1.0, 4.0, 8.5] {
            let ins = inspect(&pg, t).unwrap();
            let stage = ins.stages.last().unwrap();
            assert_eq!(stage.title, "Obstacles and the corridor");
            let p = pg.setup().trajectory().eval(t).pos;
            let own = pg.scenario().obstacles.iter().map(|o| o.distance(p)).fold(f64::INFINITY, f64::min);
            assert_eq!(stage.quantities[0].reference, vec![own]);
            assert!(own >= radius, "at {t} s: {own}");
            let flown = stage.quantities[0].flown.as_ref().unwrap()[0];
            assert!(flown >= radius && (flown - own).abs() < 0.05, "at {t} s: {flown} vs {own}");
            let j = stage.quantities[2].reference[0] as usize;
            assert!(j < pg.plan().unwrap().corridor.len());
        }
        // Without obstacles, no such stage.
        let plain = Playground::from_preset("nguyen-waypoints").unwrap();
        assert!(inspect(&plain, 1.0).unwrap().stages.iter().all(|s| s.title != "Obstacles and the corridor"));
    }
}
