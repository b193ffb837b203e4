use super::*;
use crate::traj::planner::{PlanCost, PlanRequest, plan};

fn tree(x: Real, y: Real, r: Real) -> ObstacleSpec {
    ObstacleSpec::Cylinder { name: format!("tree at {x}, {y}"), center: [x, y], radius: r, z_min: 0.0, z_max: 10.0 }
}

fn paper(cost: PlanCost, obstacles: Vec<ObstacleSpec>) -> PlanRequest {
    let w = [
        (0.0, [0.0, 0.0, 5.0]),
        (3.0, [0.4, 0.9, 6.0]),
        (5.5, [1.4, 1.2, 6.5]),
        (7.0, [2.0, 0.8, 5.7]),
        (10.0, [1.5, -0.5, 5.0]),
    ];
    PlanRequest {
        waypoints: w.iter().map(|&(t, p)| Waypoint { t, p }).collect(),
        control_points: 12,
        degree: 5,
        cost,
        rest_start: true,
        rest_end: true,
        bounds: PlanBounds::default(),
        yaw: Vec::new(),
        corridor: Some(CorridorSpec::new(obstacles, 0.3375)),
    }
}

/// The least clearance of the curve from the obstacles at `samples` points, with each
/// obstacle's own signed distance.
fn least_clearance(p: &crate::traj::planner::Plan, obstacles: &[ObstacleSpec], samples: usize) -> Real {
    let c = &p.trajectory.position;
    let (t0, t1) = (c.knots[0], c.knots[c.knots.len() - 1]);
    (0..=samples)
        .map(|i| {
            let x = c.eval_derivs::<1>(t0 + (t1 - t0) * i as Real / samples as Real)[0];
            obstacles.iter().map(|o| o.distance(Vec3::from(x))).fold(Real::INFINITY, Real::min)
        })
        .fold(Real::INFINITY, Real::min)
}

#[test]
fn a_plan_through_trees_keeps_its_clearance_and_its_control_points_in_their_polytopes() {
    let trees = vec![tree(0.25, 0.4, 0.1), tree(0.9, 1.1, 0.1), tree(1.8, 0.2, 0.1), tree(0.8, 0.3, 0.15)];
    for cost in [PlanCost::Snap, PlanCost::Jerk, PlanCost::Acceleration, PlanCost::Length] {
        let free = plan(&PlanRequest { corridor: None, ..paper(cost, trees.clone()) }).unwrap();
        let start = std::time::Instant::now();
        let planned = plan(&paper(cost, trees.clone())).unwrap();
        let elapsed = start.elapsed();
        let corridor = planned.corridor.as_ref().unwrap();
        let (before, after) = (least_clearance(&free, &trees, 10_000), least_clearance(&planned, &trees, 10_000));
        eprintln!(
            "{cost:?}: free {before:.3} m, corridor {after:.3} m, {} polytopes, {} control points, cell {:.3} m, {:?}, error {:.2e}",
            corridor.polytopes.len(),
            planned.trajectory.position.control_points.len(),
            corridor.cell_m,
            elapsed,
            planned.max_waypoint_error
        );
        assert!(before < 0.3375, "{cost:?}: the free plan clears the trees ({before} m): the test shows nothing");
        assert!(after >= 0.3375, "{cost:?}: {after} m");
        assert!(planned.max_waypoint_error < 1e-6);
        let cps = &planned.trajectory.position.control_points;
        for (i, c) in cps.iter().enumerate() {
            for j in qp::polytopes_of(corridor, 5, cps.len(), i) {
                assert!(corridor.polytopes[j].violation(*c) <= 0.0, "control point {i} outside polytope {j}");
            }
        }
    }
}

/// Among trunks with the ground far below, the search is planar: its path rises evenly
/// from one end's height to the other's, clears every obstacle (the ground too) by the
/// radius at every one of 200 points a segment, checked with each obstacle's own signed
/// distance, and is no longer than the slab search's (the ground raised near the lower end)
/// by more than 5 %.
#[test]
fn a_planar_search_rises_evenly_clears_every_obstacle_and_is_as_short_as_the_slab_search() {
    let (a, b) = (Vec3::new(0.0, 0.0, 2.0), Vec3::new(4.0, 0.3, 3.0));
    // A row of trunks across the straight way, with one gap off to the side.
    let mut trees: Vec<ObstacleSpec> = (0..7).map(|k| tree(2.0, -1.2 + 0.3 * k as Real, 0.12)).collect();
    trees.push(tree(1.2, 0.9, 0.1));
    let radius = 0.2;
    let found = |ground: Real| {
        let mut obstacles = trees.clone();
        obstacles.push(ObstacleSpec::Ground { name: "ground".into(), z: ground });
        let pieces = Pieces::new(&obstacles);
        let search = search::Search {
            pieces: &pieces,
            radius,
            margin: 0.05,
            lo: Vec3::repeat(Real::NEG_INFINITY),
            hi: Vec3::repeat(Real::INFINITY),
        };
        (search.path(a, b).expect("a way round the row"), obstacles)
    };
    let (planar, obstacles) = found(0.0);
    let v = &planar.vertices;
    assert!(v.len() > 2, "the row is in the way: {v:?}");
    assert_eq!((v[0], v[v.len() - 1]), (a, b));
    // Even rise: each vertex's height is the ends' blend by horizontal length so far.
    let run: Vec<Real> = std::iter::once(0.0)
        .chain(v.windows(2).scan(0.0, |s, w| {
            *s += (w[1].xy() - w[0].xy()).norm();
            Some(*s)
        }))
        .collect();
    for (p, s) in v.iter().zip(&run) {
        let z = a.z + (b.z - a.z) * s / run[run.len() - 1];
        assert!((p.z - z).abs() < 1e-12, "{p} rises unevenly (expected z = {z})");
    }
    let least = v
        .windows(2)
        .flat_map(|w| (0..=200).map(move |i| w[0] + (w[1] - w[0]) * (i as Real / 200.0)))
        .map(|x| obstacles.iter().map(|o| o.distance(x)).fold(Real::INFINITY, Real::min))
        .fold(Real::INFINITY, Real::min);
    assert!(least >= radius, "the planar path comes within {least} m (radius {radius})");
    // The ground 0.3 m under the lower end (clear of it, but nearer than the planar search
    // allows): the slab search (3D) finds the way round too.
    let (slab, _) = found(a.z - 0.3);
    let length = |v: &[Vec3]| v.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<Real>();
    let (lp, ls) = (length(&planar.vertices), length(&slab.vertices));
    assert!(lp <= 1.05 * ls, "planar {lp} m, slab {ls} m");
}

/// The free plan's check skips samples that an earlier one vouches for; its answer is the
/// check of every sample's (the same samples and margin, each one's clearance computed),
/// for a tree beside the paper's path, sized so that the curve passes it by a hair more or
/// less than the margin (a miss at only the nearest samples).
#[test]
fn the_clearance_check_that_skips_samples_answers_as_the_one_of_every_sample() {
    let curve = plan(&PlanRequest { corridor: None, ..paper(PlanCost::Snap, Vec::new()) }).unwrap().trajectory.position;
    // Every sample's least clearance less what it needs.
    let every_sample = |spec: &CorridorSpec| {
        let pieces = Pieces::new(&spec.obstacles);
        let Sampling { t0, dt, samples, need, .. } = sampling(&curve, spec);
        (0..=samples)
            .map(|i| pieces.clearance(Vec3::from(curve.eval_derivs::<1>(t0 + dt * i as Real)[0])) - need)
            .fold(Real::INFINITY, Real::min)
    };
    let mut answers = [0, 0];
    for k in 0..30 {
        let (x, y) = (-0.8 + 0.11 * k as Real, if k % 2 == 0 { 1.9 } else { -1.1 });
        // The radius at which the tree just touches the margin, then a hair either side.
        let least = every_sample(&CorridorSpec::new(vec![tree(x, y, 0.1)], 0.3375));
        for hair in [-1e-6, 1e-6] {
            let spec = CorridorSpec::new(vec![tree(x, y, 0.1 + least + hair)], 0.3375);
            let slow = every_sample(&spec) >= 0.0;
            assert_eq!(clear(&curve, &spec), slow, "tree at {x:.2}, {y:.2}, radius {:.4}", 0.1 + least + hair);
            answers[usize::from(slow)] += 1;
        }
    }
    assert!(answers[0] >= 20 && answers[1] >= 20, "clear / not clear: {answers:?}: the cases test little");
}

/// (row, column, value) triplets, right-hand sides, equalities, inequalities.
type CorridorRows = (Vec<(usize, usize, Real)>, Vec<Real>, usize, usize);

/// The plan's corridor rows as Clarabel takes them: (row, column, value) triplets over the
/// columns 3·i + axis of the control points, their right-hand sides, and the numbers of
/// equalities (the waypoint and rest rows) and of inequalities (the polytopes, shrunk by
/// `SHRINK_M` as the plan's own QP shrinks them) that come first.
fn corridor_rows(
    r: &PlanRequest,
    planned: &crate::traj::planner::Plan,
    basis: &crate::traj::planner::solve::Basis,
) -> CorridorRows {
    let corridor = planned.corridor.as_ref().unwrap();
    let (n, p) = (basis.n, basis.degree);
    let mut triplets: Vec<(usize, usize, Real)> = Vec::new();
    let mut rhs = Vec::new();
    let mut conds: Vec<(Real, usize, [Real; 3])> = r.waypoints.iter().map(|w| (w.t, 0, w.p)).collect();
    for t in [r.waypoints[0].t, r.waypoints[r.waypoints.len() - 1].t] {
        conds.extend([(t, 1, [0.0; 3]), (t, 2, [0.0; 3])]);
    }
    for (t, d, value) in conds {
        let sparse = basis.sparse_row(t, d);
        for (a, v) in value.iter().enumerate() {
            for (j, c) in sparse.values.iter().enumerate() {
                triplets.push((rhs.len(), 3 * (sparse.first + j) + a, *c));
            }
            rhs.push(*v);
        }
    }
    let equalities = rhs.len();
    for i in 0..n {
        for j in qp::polytopes_of(corridor, p, n, i) {
            let poly = &corridor.polytopes[j];
            for (normal, b) in poly.a.iter().zip(&poly.b) {
                for (a, v) in normal.iter().enumerate() {
                    triplets.push((rhs.len(), 3 * i + a, *v));
                }
                rhs.push(b - qp::SHRINK_M);
            }
        }
    }
    let inequalities = rhs.len() - equalities;
    (triplets, rhs, equalities, inequalities)
}

/// Triplets (row, column, value) as a CSC matrix of `rows` × `columns`.
fn csc(mut triplets: Vec<(usize, usize, Real)>, rows: usize, columns: usize) -> clarabel::algebra::CscMatrix<Real> {
    triplets.sort_by_key(|&(r, c, _)| (c, r));
    let mut colptr = vec![0];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    let mut at = 0;
    for col in 0..columns {
        while at < triplets.len() && triplets[at].1 == col {
            rowval.push(triplets[at].0);
            nzval.push(triplets[at].2);
            at += 1;
        }
        colptr.push(rowval.len());
    }
    clarabel::algebra::CscMatrix::new(rows, columns, colptr, rowval, nzval)
}

/// Clarabel at tight tolerances: the solution's objective and x.
fn clarabel_solve(
    p: &clarabel::algebra::CscMatrix<Real>,
    q: &[Real],
    a: &clarabel::algebra::CscMatrix<Real>,
    b: &[Real],
    cones: &[clarabel::solver::SupportedConeT<Real>],
) -> Real {
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus};
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-10)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(p, q, a, b, cones, settings).unwrap();
    solver.solve();
    assert!(matches!(solver.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved));
    solver.solution.obj_val
}

/// The paper's waypoints among four trees planned for `cost`, with the basis of the plan's
/// knots.
fn among_trees(cost: PlanCost) -> (PlanRequest, crate::traj::planner::Plan, crate::traj::planner::solve::Basis) {
    let trees = vec![tree(0.25, 0.4, 0.1), tree(0.9, 1.1, 0.1), tree(1.8, 0.2, 0.1), tree(0.8, 0.3, 0.15)];
    let r = paper(cost, trees);
    let planned = plan(&r).unwrap();
    let c = &planned.trajectory.position;
    let basis = crate::traj::planner::solve::Basis::with_knots(c.degree, c.knots.clone());
    (r, planned, basis)
}

/// The minimum-snap plan in a corridor is the QP's optimum: Clarabel, on the same knots,
/// Gram matrix, rows and polytopes, finds a cost within 1e-6 of the plan's. (The interior-
/// point method once scaled the cost to its largest entry, where a min-snap optimum's cost
/// is 1e-7, and stopped with a duality gap half the cost: 0.2 % above the optimum here,
/// 1.6 % on the five-waypoint bench.)
#[test]
fn the_minimum_snap_plan_in_a_corridor_is_the_qps_optimum() {
    use clarabel::solver::SupportedConeT;
    let (r, planned, basis) = among_trees(PlanCost::Snap);
    let (triplets, rhs, equalities, inequalities) = corridor_rows(&r, &planned, &basis);
    let n = basis.n;
    // ½ Σ_axes cᵀHc with H the snap Gram matrix: Clarabel's ½xᵀPx with P's upper triangle.
    let h = basis.gram(4, None);
    let mut upper = Vec::new();
    for i in 0..n {
        for j in i..n {
            if h[(i, j)] != 0.0 {
                for a in 0..3 {
                    upper.push((3 * i + a, 3 * j + a, h[(i, j)]));
                }
            }
        }
    }
    let cones = [SupportedConeT::ZeroConeT(equalities), SupportedConeT::NonnegativeConeT(inequalities)];
    let optimum = 2.0
        * clarabel_solve(&csc(upper, 3 * n, 3 * n), &vec![0.0; 3 * n], &csc(triplets, rhs.len(), 3 * n), &rhs, &cones);
    let gap = (planned.cost - optimum) / optimum;
    eprintln!("plan {:.9}, QP optimum {optimum:.9}, {gap:.2e} above", planned.cost);
    assert!(gap.abs() <= 1e-6, "the plan's cost is {gap:e} off the optimum");
}

/// The reweighted length in a corridor against the length's own optimum: the same knots,
/// quadrature, waypoint and rest rows and polytopes (shrunk alike), solved by Clarabel as a
/// second-order cone program (minimise Σ w_q t_q with ‖ż(t_q)‖ ≤ t_q), an independent
/// solver and formulation. The plan is no shorter than that optimum (less its tolerance)
/// and longer by at most 0.05 % (2.5e-4 when written: the reweighting stops on the
/// length's change per step, 1e-5, while it still closes in).
#[test]
fn the_reweighted_length_in_a_corridor_is_the_cone_programs_optimum() {
    use clarabel::solver::SupportedConeT;
    let (r, planned, basis) = among_trees(PlanCost::Length);
    let (mut triplets, mut rhs, equalities, inequalities) = corridor_rows(&r, &planned, &basis);
    let (n, p, quad) = (basis.n, basis.degree, basis.quad.len());
    // Columns after the control points: one t per quadrature point. Cone q:
    // (t_q, ż(t_q)) = b − A x with b = 0.
    for (q, (_, s, rows)) in basis.quad.iter().enumerate() {
        let row = rhs.len();
        triplets.push((row, 3 * n + q, -1.0));
        for a in 0..3 {
            for j in 0..=p {
                triplets.push((row + 1 + a, 3 * (s - p + j) + a, -rows[p + 1 + j]));
            }
        }
        rhs.extend([0.0; 4]);
    }
    let columns = 3 * n + quad;
    let zero = csc(Vec::new(), columns, columns);
    let cost: Vec<Real> = (0..columns).map(|k| if k < 3 * n { 0.0 } else { basis.quad[k - 3 * n].0 }).collect();
    let mut cones = vec![SupportedConeT::ZeroConeT(equalities), SupportedConeT::NonnegativeConeT(inequalities)];
    cones.extend((0..quad).map(|_| SupportedConeT::SecondOrderConeT(4)));
    let optimum = clarabel_solve(&zero, &cost, &csc(triplets, rhs.len(), columns), &rhs, &cones);
    let gap = (planned.cost - optimum) / optimum;
    eprintln!("reweighted {:.9} m, cone program {optimum:.9} m, {:.2e} longer", planned.cost, gap);
    assert!(gap >= -1e-8, "the plan is shorter than the optimum: {gap:e}");
    assert!(gap <= 5e-4, "the plan is {gap:e} longer than the optimum");
}
