//! The spring leg's handles in the playground: a hopping scenario's footholds and a stance
//! scenario's touchdown and liftoff, each dragged, replanned and flown.

use quadflat_engine::math::{Real, Vec3};
use quadflat_engine::scenario::Scenario;

/// The footholds of a hopping scenario, (x, y) on the ground.
pub fn footholds(scenario: &Scenario) -> Option<&[[Real; 2]]> {
    match &scenario.leg {
        Some(quadflat_engine::scenario::leg::LegSpec {
            task: quadflat_engine::scenario::leg::LegTaskSpec::Hopping { footholds, .. },
            ..
        }) => Some(footholds),
        _ => None,
    }
}

/// The two ends of a stance scenario's plan, world, m: the body at touchdown and at
/// liftoff (foot + r).
pub fn stance_ends(scenario: &Scenario) -> Option<[[Real; 3]; 2]> {
    match &scenario.leg {
        Some(quadflat_engine::scenario::leg::LegSpec {
            task: quadflat_engine::scenario::leg::LegTaskSpec::Stance { foot, touchdown, liftoff, .. },
            ..
        }) => {
            let at = |r: &[Real; 3]| [foot[0] + r[0], foot[1] + r[1], r[2]];
            Some([at(&touchdown.r), at(&liftoff.r)])
        }
        _ => None,
    }
}

/// Moves the body at the touchdown (`end` 0) or liftoff (`end` 1) of a stance scenario
/// towards the world point `p`: the leg keeps its rest length there (|r| = l0, the body
/// above the foot; a planar stance stays in the x–z plane), the velocity is kept. The
/// stance is replanned and flown; one the planner refuses is not taken, and the message
/// says what it violates.
pub fn move_stance_end(scenario: &Scenario, end: usize, p: [Real; 3]) -> Result<Scenario, String> {
    let mut c = scenario.clone();
    let Some(quadflat_engine::scenario::leg::LegSpec {
        rest_length,
        task: quadflat_engine::scenario::leg::LegTaskSpec::Stance { planar, foot, touchdown, liftoff, .. },
        ..
    }) = &mut c.leg
    else {
        return Err("this scenario is not a single stance".to_string());
    };
    let state = match end {
        0 => touchdown,
        1 => liftoff,
        _ => {
            return Err(format!("no stance end {end} (0 touchdown, 1 liftoff)"));
        }
    };
    let mut r = Vec3::new(p[0] - foot[0], if *planar { 0.0 } else { p[1] - foot[1] }, p[2].max(1e-3 * *rest_length));
    let n = r.norm();
    if !n.is_finite() || n == 0.0 {
        return Err(format!("cannot put the stance's end at {p:?}"));
    }
    r *= *rest_length / n;
    state.r = r.into();
    Ok(c)
}

/// Moves foothold `i` to `p` (a drag on the ground); the hops are replanned and rerun.
pub fn move_foothold(scenario: &Scenario, i: usize, p: [Real; 2]) -> Result<Scenario, String> {
    let mut c = scenario.clone();
    let Some(quadflat_engine::scenario::leg::LegSpec {
        task: quadflat_engine::scenario::leg::LegTaskSpec::Hopping { footholds, .. },
        ..
    }) = &mut c.leg
    else {
        return Err("this scenario has no footholds".to_string());
    };
    let n = footholds.len();
    let Some(f) = footholds.get_mut(i) else {
        return Err(format!("no foothold {i} (there are {n})"));
    };
    *f = p;
    Ok(c)
}
