//! What an edit changed, for a run resumed from a checkpoint ([`crate::sim::checkpoint`]).

use super::leg::LegTaskSpec;
use super::{Scenario, Setup};
use crate::sim::Change;

/// What the edit from `before` (validated as `before_setup`) to `after` (as `after_setup`)
/// changed: where the two differ in nothing but their reference and their footholds, the
/// reference's first changed instant ([`crate::traj::first_difference`]) and the first
/// foothold that moved; [`Change::EVERYTHING`] where anything else differs (a gain, the
/// vehicle, the timing, the noise, an obstacle, a stance's ends).
pub fn change(before: &Scenario, before_setup: &Setup, after: &Scenario, after_setup: &Setup) -> Change {
    if without_path(before) != without_path(after) {
        return Change::EVERYTHING;
    }
    let reference_from =
        crate::traj::first_difference(&**before_setup.vehicle().trajectory(), &**after_setup.vehicle().trajectory());
    Change { reference_from, foothold: first_moved(footholds(before), footholds(after)) }
}

/// `s` without what [`change`] compares on its own: the trajectory and the footholds.
fn without_path(s: &Scenario) -> Scenario {
    let mut s = s.clone();
    s.trajectory = None;
    if let Some(LegTaskSpec::Hopping { footholds, .. }) = s.leg.as_mut().map(|l| &mut l.task) {
        footholds.clear();
    }
    s
}

fn footholds(s: &Scenario) -> &[[crate::math::Real; 2]] {
    match s.leg.as_ref().map(|l| &l.task) {
        Some(LegTaskSpec::Hopping { footholds, .. }) => footholds,
        _ => &[],
    }
}

/// The first index at which the hopper's footholds differ, the last one standing for every
/// later index (as the controller reads them); `None` where they read alike.
fn first_moved(a: &[[crate::math::Real; 2]], b: &[[crate::math::Real; 2]]) -> Option<usize> {
    let at = |f: &[[crate::math::Real; 2]], i: usize| f.get(i).or(f.last()).map(|p| p.map(crate::math::Real::to_bits));
    (0..a.len().max(b.len())).find(|&i| at(a, i) != at(b, i))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footholds_differ_where_the_controller_would_read_them_differently() {
        let f = [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]];
        assert_eq!(first_moved(&f, &f), None);
        assert_eq!(first_moved(&f, &[[0.0, 0.0], [0.5, 0.0], [1.0, 0.1]]), Some(2));
        assert_eq!(first_moved(&f, &[[0.0, 0.0], [0.6, 0.0], [1.0, 0.0]]), Some(1));
        // A repeated last foothold reads as the same sequence; a new one beyond it does not.
        assert_eq!(first_moved(&f, &[[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.0, 0.0]]), None);
        assert_eq!(first_moved(&f, &[[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.5, 0.0]]), Some(3));
        assert_eq!(first_moved(&f, &[[0.0, -0.0], [0.5, 0.0], [1.0, 0.0]]), Some(0));
    }
}
