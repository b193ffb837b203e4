//! The spring leg's handles in the playground: a hopping scenario's footholds and a stance
//! scenario's touchdown and liftoff, each dragged, replanned and flown.

use super::Playground;
use quadflat_engine::math::{Real, Vec3};

impl Playground {
    /// The footholds of a hopping scenario, (x, y) on the ground.
    pub fn footholds(&self) -> Option<&[[Real; 2]]> {
        match &self.scenario.leg {
            Some(quadflat_engine::scenario::leg::LegSpec {
                task: quadflat_engine::scenario::leg::LegTaskSpec::Hopping { footholds, .. },
                ..
            }) => Some(footholds),
            _ => None,
        }
    }

    /// The two ends of a stance scenario's plan, world, m: the body at touchdown and at
    /// liftoff (foot + r).
    pub fn stance_ends(&self) -> Option<[[Real; 3]; 2]> {
        match &self.scenario.leg {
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
    pub fn move_stance_end(&mut self, end: usize, p: [Real; 3]) -> Result<(), String> {
        let mut c = self.scenario.clone();
        let Some(quadflat_engine::scenario::leg::LegSpec {
            rest_length,
            task: quadflat_engine::scenario::leg::LegTaskSpec::Stance { planar, foot, touchdown, liftoff, .. },
            ..
        }) = &mut c.leg
        else {
            let e = "this scenario is not a single stance".to_string();
            self.message = Some(e.clone());
            return Err(e);
        };
        let state = match end {
            0 => touchdown,
            1 => liftoff,
            _ => {
                let e = format!("no stance end {end} (0 touchdown, 1 liftoff)");
                self.message = Some(e.clone());
                return Err(e);
            }
        };
        let mut r =
            Vec3::new(p[0] - foot[0], if *planar { 0.0 } else { p[1] - foot[1] }, p[2].max(1e-3 * *rest_length));
        let n = r.norm();
        if !n.is_finite() || n == 0.0 {
            let e = format!("cannot put the stance's end at {p:?}");
            self.message = Some(e.clone());
            return Err(e);
        }
        r *= *rest_length / n;
        state.r = r.into();
        self.try_scenario(c)
    }

    /// Moves foothold `i` to `p` (a drag on the ground); the hops are replanned and rerun.
    pub fn move_foothold(&mut self, i: usize, p: [Real; 2]) -> Result<(), String> {
        let mut c = self.scenario.clone();
        let Some(quadflat_engine::scenario::leg::LegSpec {
            task: quadflat_engine::scenario::leg::LegTaskSpec::Hopping { footholds, .. },
            ..
        }) = &mut c.leg
        else {
            let e = "this scenario has no footholds".to_string();
            self.message = Some(e.clone());
            return Err(e);
        };
        let n = footholds.len();
        let Some(f) = footholds.get_mut(i) else {
            let e = format!("no foothold {i} (there are {n})");
            self.message = Some(e.clone());
            return Err(e);
        };
        *f = p;
        self.try_scenario(c)
    }
}
