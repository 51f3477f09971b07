//! The Monte-Carlo verification of one plan (`core::verify`) and the exact half-space test
//! it relies on (`core::halfspace`).
//!
//! - The half-space gauge equals the containment LP (`Zonotope::containment_norm`) on random
//!   2-D and 3-D zonotopes, degenerate ones included (zero, parallel, coplanar, collinear
//!   generators, points); the facets support the set; the polygon and its distances are right.
//! - Along the default scenario's closed loop, at every step: `sound` plans keep every sample
//!   in the predicted sets and in the all-input tube; `tight` plans keep every sample in
//!   their predicted sets; `thesis` plans are caught leaving them.
//! - Seeds repeat; errors are errors; an infeasible plan still gets its tube checked.

use nalgebra::{DMatrix, DVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::core::config::{ErrorBoundMode, PlannerConfig, Walls};
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::halfspace::{Halfspaces, Polygon};
use zonoplan::core::mpc::{QpResult, QpSettings};
use zonoplan::core::planner::{PlanInput, PlanRule, PlanStep, QpCounts, StepTiming};
use zonoplan::core::session::SessionStep;
use zonoplan::core::unicycle::{Input, State};
use zonoplan::core::verify::{
    plan_and_verify, verify_plan, Sampling, VerifyError, VerifyReport, VerifyRequest, MAX_INSTANTS,
    MAX_SAMPLES,
};
use zonoplan::core::zonotope::Zonotope;
use zonoplan::service::request::SessionRequest;

use crate::support::requests::{scenario_request, serve_session};
use crate::support::sample::segment_distance;

// ---------------------------------------------------------------------------------------
// Half-space representation against the LP
// ---------------------------------------------------------------------------------------

/// Shapes of random generator sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shape {
    Generic,
    WithZeros,
    WithParallel,
    /// All generators in one plane (3-D only).
    Coplanar,
    /// Coplanar and with parallel pairs (3-D only).
    CoplanarParallel,
    Collinear,
    Point,
}

fn random_vec(n: usize, rng: &mut ChaCha8Rng) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.random_range(-1.0..=1.0))
}

fn random_zonotope(n: usize, shape: Shape, rng: &mut ChaCha8Rng) -> Zonotope {
    let m = rng.random_range(1..=7usize);
    let scale = 10f64.powf(rng.random_range(-2.0..=1.0));
    let center = random_vec(n, rng) * 3.0;
    let (u, v) = (random_vec(n, rng), random_vec(n, rng));
    let mut cols: Vec<DVector<f64>> = Vec::new();
    for i in 0..m {
        let g = match shape {
            Shape::Generic => random_vec(n, rng),
            Shape::WithZeros if i % 2 == 1 => DVector::zeros(n),
            Shape::WithZeros => random_vec(n, rng),
            Shape::WithParallel if i > 0 && rng.random_bool(0.6) => {
                let k = rng.random_range(0..cols.len());
                &cols[k] / scale * rng.random_range(-2.5..=2.5)
            }
            Shape::WithParallel => random_vec(n, rng),
            Shape::Coplanar => {
                &u * rng.random_range(-1.0..=1.0) + &v * rng.random_range(-1.0..=1.0)
            }
            Shape::CoplanarParallel if i > 0 && rng.random_bool(0.5) => {
                let k = rng.random_range(0..cols.len());
                &cols[k] / scale * rng.random_range(-2.5..=2.5)
            }
            Shape::CoplanarParallel => {
                &u * rng.random_range(-1.0..=1.0) + &v * rng.random_range(-1.0..=1.0)
            }
            Shape::Collinear => &u * rng.random_range(-1.5..=1.5),
            Shape::Point => DVector::zeros(n),
        };
        cols.push(g * scale);
    }
    let g = if shape == Shape::Point && rng.random_bool(0.5) {
        DMatrix::zeros(n, 0)
    } else {
        DMatrix::from_columns(&cols)
    };
    Zonotope::new(center, g).expect("consistent dimensions")
}

/// The test points of one zonotope: vertices, random ξ in [−1.4, 1.4]^m (inside and
/// outside), random points of a box around it, and points pushed off its affine hull.
/// `count` random zonotopes in R^n of each shape, each with its shape and the scale of its
/// coordinates (what the tolerances are relative to).
fn zonotopes_of(
    shapes: &[Shape],
    n: usize,
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<(Shape, Zonotope, f64)> {
    let mut out = Vec::with_capacity(shapes.len() * count);
    for &shape in shapes {
        for _ in 0..count {
            let z = random_zonotope(n, shape, rng);
            let scale = 1.0 + z.center().amax() + z.radius().amax();
            out.push((shape, z, scale));
        }
    }
    out
}

fn test_points(z: &Zonotope, hs: &Halfspaces, rng: &mut ChaCha8Rng) -> Vec<DVector<f64>> {
    let m = z.num_generators();
    let mut pts: Vec<DVector<f64>> = z.vertex_candidates().into_iter().take(4).collect();
    for _ in 0..6 {
        let xi = DVector::from_fn(m, |_, _| rng.random_range(-1.4..=1.4));
        pts.push(z.point_at(&xi));
    }
    let (lo, hi) = z.interval_hull();
    for _ in 0..3 {
        pts.push(DVector::from_fn(z.dim(), |i, _| {
            rng.random_range((lo[i] - 0.1)..=(hi[i] + 0.1))
        }));
    }
    if hs.rank() < z.dim() {
        let size: f64 = z.generators().column_iter().map(|g| g.norm()).sum();
        for e in hs.equations().iter().take(2) {
            let xi = DVector::from_fn(m, |_, _| rng.random_range(-0.9..=0.9));
            let a = DVector::from_column_slice(&e.normal);
            pts.push(z.point_at(&xi) + a * (1e-3 * size.max(1e-3)));
        }
    }
    pts
}

#[test]
fn halfspace_gauge_equals_the_containment_lp() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x4a1f_0001);
    let shapes3 = [
        Shape::Generic,
        Shape::WithZeros,
        Shape::WithParallel,
        Shape::Coplanar,
        Shape::CoplanarParallel,
        Shape::Collinear,
        Shape::Point,
    ];
    let shapes2 = [
        Shape::Generic,
        Shape::WithZeros,
        Shape::WithParallel,
        Shape::Collinear,
        Shape::Point,
    ];
    let (mut compared, mut worst) = (0, 0.0f64);
    let (mut off_hull, mut lp_agrees, mut lp_huge, mut lp_accepts) = (0, 0, 0, 0);
    let mut ranks = [0usize; 4];
    let mut membership_checked = 0;
    let mut lp_failures = 0;
    for (n, shapes) in [(3, &shapes3[..]), (2, &shapes2[..])] {
        for &shape in shapes {
            for _ in 0..80 {
                let z = random_zonotope(n, shape, &mut rng);
                let hs = Halfspaces::new(&z).expect("finite 2-D/3-D zonotope");
                ranks[hs.rank()] += 1;
                let expected_max_rank = match shape {
                    Shape::Point => 0,
                    Shape::Collinear => 1,
                    Shape::Coplanar | Shape::CoplanarParallel => 2,
                    _ => n,
                };
                assert!(
                    hs.rank() <= expected_max_rank,
                    "{shape:?} in R^{n}: rank {} > {expected_max_rank}",
                    hs.rank()
                );
                for p in test_points(&z, &hs, &mut rng) {
                    let ours = hs.norm(p.as_slice()).expect("finite point");
                    let at = || format!("{shape:?} R^{n} rank {} Z={z:?} p={p:?}", hs.rank());
                    let residual = least_squares_residual(&z, &p);
                    let size = 1.0 + z.center().amax() + z.radius().amax();
                    if ours.is_infinite() {
                        // ∞ only off the affine hull, which an independent least-squares
                        // solve of G ξ = p − c confirms.
                        assert!(
                            residual > 1e-7 * size,
                            "∞ on the hull ({residual:e}) at {}",
                            at()
                        );
                        off_hull += 1;
                        // Clarabel reports this infeasible LP as infeasible (∞), fails, or
                        // — within its feasibility tolerance — as a huge or even a small ‖ξ‖.
                        match z.containment_norm(&p) {
                            Ok(lp) if lp.is_infinite() => lp_agrees += 1,
                            Ok(lp) if lp >= 1e6 => lp_huge += 1,
                            Ok(_) => lp_accepts += 1,
                            Err(_) => lp_failures += 1,
                        }
                        continue;
                    }
                    assert!(
                        residual <= 1e-9 * size,
                        "finite {ours} off the hull at {}",
                        at()
                    );
                    let lp = z
                        .containment_norm(&p)
                        .expect("containment LP solves on the hull");
                    assert!(lp.is_finite(), "LP ∞ but half-spaces {ours} at {}", at());
                    let err = (ours - lp).abs() / lp.max(1.0);
                    worst = worst.max(err);
                    assert!(err <= 1e-6, "LP {lp}, half-spaces {ours} at {}", at());
                    compared += 1;
                    // Away from the boundary the two membership answers agree.
                    if (lp - 1.0).abs() > 1e-6 {
                        assert_eq!(
                            hs.contains(p.as_slice(), 1e-9).unwrap(),
                            lp <= 1.0,
                            "{}",
                            at()
                        );
                        membership_checked += 1;
                    }
                }
            }
        }
    }
    println!(
        "[halfspace vs LP] {compared} finite gauges compared (max relative difference \
         {worst:.2e}), {membership_checked} membership answers agree; {off_hull} points off \
         the hull of a lower-dimensional set are ∞ (LP: ∞ {lp_agrees}, ≥ 1e6 {lp_huge}, \
         failed {lp_failures}, accepted within its tolerance {lp_accepts}); sets by rank \
         0/1/2/3: {ranks:?}"
    );
    assert!(
        ranks.iter().all(|&r| r > 20),
        "every rank is exercised: {ranks:?}"
    );
    assert!(off_hull > 50 && compared > 3000);
}

#[test]
fn facets_support_the_set_and_equations_hold_at_its_vertices() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x4a1f_0002);
    let shapes = [
        Shape::Generic,
        Shape::WithParallel,
        Shape::Coplanar,
        Shape::Collinear,
    ];
    for (shape, z, scale) in zonotopes_of(&shapes, 3, 40, &mut rng) {
        let hs = Halfspaces::new(&z).unwrap();
        let vertices = z.vertex_candidates();
        for f in hs.facets() {
            let a = DVector::from_column_slice(&f.normal);
            assert!((a.norm() - 1.0).abs() < 1e-12);
            let best = vertices
                .iter()
                .map(|v| a.dot(v))
                .fold(f64::NEG_INFINITY, f64::max);
            // h(n) is the support function: attained at a vertex, never exceeded.
            assert!(
                (best - f.offset).abs() <= 1e-12 * scale,
                "{shape:?}: facet offset {} but max over vertices {best}",
                f.offset
            );
        }
        for e in hs.equations() {
            let a = DVector::from_column_slice(&e.normal);
            for v in &vertices {
                assert!((a.dot(v) - e.offset).abs() <= 1e-9 * scale);
            }
        }
        // A full-dimensional zonotope with m pairwise non-parallel generators has
        // m(m − 1) facets in R³.
        if hs.rank() == 3 {
            let m = hs.reduced_generators();
            assert_eq!(hs.num_facets(), m * (m - 1));
        }
    }
}

#[test]
fn parallel_and_zero_generators_are_reduced() {
    // A box with a duplicated, a reversed and a zero generator: still the same box.
    let z = Zonotope::new(
        DVector::from_vec(vec![1.0, 2.0, 3.0]),
        DMatrix::from_column_slice(
            3,
            6,
            &[
                0.1, 0.0, 0.0, //
                0.0, 0.2, 0.0, //
                0.0, 0.0, 0.3, //
                -0.05, 0.0, 0.0, //
                0.0, 0.0, 0.0, //
                0.0, 0.1, 0.0,
            ],
        ),
    )
    .unwrap();
    let hs = Halfspaces::new(&z).unwrap();
    assert_eq!(
        (hs.rank(), hs.reduced_generators(), hs.num_facets()),
        (3, 3, 6)
    );
    // Half-widths 0.15, 0.3, 0.3.
    assert!((hs.norm(&[1.15, 2.0, 3.0]).unwrap() - 1.0).abs() < 1e-12);
    assert!((hs.norm(&[1.0, 2.3, 3.0]).unwrap() - 1.0).abs() < 1e-12);
    assert!((hs.norm(&[1.0, 2.0, 3.6]).unwrap() - 2.0).abs() < 1e-12);
    // A segment in R³: off the line is ∞, on it the ratio of lengths.
    let seg = Zonotope::new(
        DVector::zeros(3),
        DMatrix::from_column_slice(3, 2, &[1.0, 1.0, 0.0, 2.0, 2.0, 0.0]),
    )
    .unwrap();
    let hs = Halfspaces::new(&seg).unwrap();
    assert_eq!(hs.rank(), 1);
    assert!((hs.norm(&[1.5, 1.5, 0.0]).unwrap() - 0.5).abs() < 1e-12);
    assert!(hs.norm(&[1.5, 1.5, 1e-6]).unwrap().is_infinite());
    assert!((hs.off_hull_distance(&Vector3::new(0.0, 0.0, 0.25)) - 0.25).abs() < 1e-15);
    // Errors, not panics.
    assert!(hs.norm(&[0.0, 0.0]).is_err());
    assert!(hs.norm(&[f64::NAN, 0.0, 0.0]).is_err());
    assert!(hs.gauge(&Vector3::new(0.0, f64::NAN, 0.0)).is_nan());
    let nan = Zonotope::point(DVector::from_vec(vec![f64::NAN, 0.0, 0.0]));
    assert!(Halfspaces::new(&nan).is_err());
    assert!(Halfspaces::new(&Zonotope::point(DVector::zeros(4))).is_err());
}

#[test]
fn polygon_is_the_hull_of_the_vertices_and_distances_are_exact() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x4a1f_0003);
    let shapes = [
        Shape::Generic,
        Shape::WithZeros,
        Shape::WithParallel,
        Shape::Collinear,
        Shape::Point,
    ];
    for (shape, z, scale) in zonotopes_of(&shapes, 2, 40, &mut rng) {
        let poly = Polygon::of_zonotope(&z).unwrap();
        let candidates = z.vertex_candidates();
        // Every corner of the zonotope is in the polygon, every polygon vertex is one.
        for c in &candidates {
            assert!(poly.distance([c[0], c[1]]) <= 1e-12 * scale);
        }
        for v in poly.vertices() {
            assert!(candidates
                .iter()
                .any(|c| (c[0] - v[0]).hypot(c[1] - v[1]) <= 1e-12 * scale));
        }
        // Outside points: the distance to a convex polygon is the least distance to the
        // segments between its corner points (its edges are among them).
        let hs = Halfspaces::new(&z).unwrap();
        for _ in 0..20 {
            let p = [
                z.center()[0] + rng.random_range(-3.0..=3.0) * scale,
                z.center()[1] + rng.random_range(-3.0..=3.0) * scale,
            ];
            let d = poly.distance(p);
            let inside = hs.norm(&p).unwrap() <= 1.0;
            if inside {
                assert_eq!(d, 0.0);
                continue;
            }
            let mut brute = f64::INFINITY;
            for a in &candidates {
                for b in &candidates {
                    brute = brute.min(segment_distance(p, [a[0], a[1]], [b[0], b[1]]));
                }
            }
            assert!(
                (d - brute).abs() <= 1e-12 * scale,
                "{shape:?}: polygon distance {d}, brute force {brute}"
            );
        }
    }
    // By hand: the box [−0.1, 0.1] × [−0.2, 0.2] and a rotated square.
    let square = Zonotope::axis_box(DVector::zeros(2), &DVector::from_vec(vec![0.1, 0.2]));
    let poly = Polygon::of_zonotope(&square).unwrap();
    assert!((poly.distance([0.4, 0.0]) - 0.3).abs() < 1e-15);
    assert!((poly.distance([0.4, 0.6]) - 0.5).abs() < 1e-15);
    assert_eq!(poly.distance([0.05, -0.1]), 0.0);
    let diamond = Zonotope::new(
        DVector::zeros(2),
        DMatrix::from_column_slice(2, 2, &[0.5, 0.5, -0.5, 0.5]),
    )
    .unwrap();
    let poly = Polygon::of_zonotope(&diamond).unwrap();
    // Vertices (±1, 0), (0, ±1); the point (1, 1) is 1/√2 from the edge x + y = 1.
    assert!((poly.distance([1.0, 1.0]) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
    assert!((poly.distance([2.0, 0.0]) - 1.0).abs() < 1e-15);
}

/// The distance of p − c from range(G) (SVD; singular values below 1e-10 σ_max count as 0):
/// 0 on the affine hull.
fn least_squares_residual(z: &Zonotope, p: &DVector<f64>) -> f64 {
    let b = p - z.center();
    if z.num_generators() == 0 {
        return b.norm();
    }
    let svd = z.generators().clone().svd(true, false);
    let u = svd.u.expect("U requested");
    let top = svd.singular_values.max();
    let mut r = b.clone();
    for (i, s) in svd.singular_values.iter().enumerate() {
        if *s > 1e-10 * top {
            let col = u.column(i);
            r -= col * col.dot(&b);
        }
    }
    r.norm()
}

// ---------------------------------------------------------------------------------------
// Verification of hand-made and real plans
// ---------------------------------------------------------------------------------------

fn box3(center: [f64; 3], half: [f64; 3]) -> Zonotope {
    Zonotope::axis_box(
        DVector::from_vec(center.to_vec()),
        &DVector::from_vec(half.to_vec()),
    )
}

/// A plan whose predicted sets are shifted boxes: the exact trajectory from the point
/// (0, 0, 0) under u = (1, 0) is (0.1 j, 0, 0); X_{k+j} (j ≥ 1) is the box
/// [0.1 j + 0.2, 0.1 j + 0.4] × [0.04, 0.06] × [−0.01, 0.01], whose nearest point to (0.1 j, 0)
/// is its corner (0.1 j + 0.2, 0.04): the excursion is √(0.2² + 0.04²) m.
fn hand_made_plan(n: usize) -> PlanStep {
    let controls = vec![Input::new(1.0, 0.0); n];
    let mut predicted = vec![box3([0.0; 3], [0.01; 3])];
    for j in 1..=n {
        let x = 0.1 * j as f64;
        predicted.push(box3([x + 0.3, 0.05, 0.0], [0.1, 0.01, 0.01]));
    }
    PlanStep {
        qp: QpResult {
            outcome: SolveOutcome::Optimal,
            controls: Some(controls),
            predicted: Some(predicted),
            model_error: Vec::new(),
            tightening: Vec::new(),
            separators: Vec::new(),
            wall_bulge: Vec::new(),
            solver: zonoplan::core::config::QpSolverKind::Clarabel,
            fell_back: None,
            polish_refused: false,
            passive_slack: f64::INFINITY,
            cost: Some(0.0),
            iterations: 0,
            solve_time_us: 0.0,
        },
        x_op: State::zeros(),
        timing: StepTiming::default(),
        rule: PlanRule::Direct,
        qp_solves: 1,
        total_iterations: 0,
        qp_counts: QpCounts {
            clarabel: 1,
            ..QpCounts::default()
        },
        trust_region: None,
        tight: None,
        passive_safety: None,
        steering: None,
    }
}

#[test]
fn excursion_is_measured_in_metres() {
    let config = PlannerConfig {
        error_bound: ErrorBoundMode::Sound,
        ..PlannerConfig::default()
    };
    let n = config.horizon;
    let state = Zonotope::point(DVector::zeros(3));
    let walls = Walls::new(None, Some(0.25), None, None);
    let samples = 400;
    let sampling = Sampling {
        samples,
        seed: 3,
        instants: 20,
    };
    let rep = verify_plan(
        &state,
        &walls.into(),
        0.0,
        &config,
        &hand_made_plan(n),
        sampling,
    )
    .unwrap();
    let expected = 0.2f64.hypot(0.04);
    for c in &rep.by_j {
        println!("{c:?}");
        if c.j == 0 {
            assert_eq!(c.inside_planned, Some(1.0));
            assert_eq!(c.excursion_planned, Some(0.0));
        } else {
            assert_eq!(c.inside_planned, Some(0.0));
            let e = c.excursion_planned.unwrap();
            assert!((e - expected).abs() < 1e-12, "j={}: excursion {e}", c.j);
            assert!(c.worst_excursion >= e);
        }
        // The tube (sound, from a point) holds every sample.
        assert_eq!(c.inside_tube, 1.0);
        assert_eq!(c.excursion_tube, 0.0);
    }
    // x_3 = 0.3 > 0.25: every planned sample crosses the wall, once each.
    assert_eq!(rep.wall_crossings_planned, Some(samples));
    assert_eq!(rep.wall_crossings, samples + rep.wall_crossings_tube);
    assert!(rep.wall_crossings_tube > 0 && rep.wall_crossings_tube < samples);
}

/// The default scenario's closed loop in one mode, through the service as a client sees it.
fn session(mode: &str) -> (SessionRequest, Vec<SessionStep>) {
    let req = scenario_request("default", Some(mode), None);
    let (steps, _) = serve_session(&req);
    (req, steps)
}

fn verify_session(mode: &str, samples: usize) -> Vec<(usize, VerifyReport)> {
    let (req, steps) = session(mode);
    assert_eq!(steps.len(), req.spec.steps());
    steps
        .iter()
        .map(|s| {
            let sampling = Sampling {
                samples,
                seed: 1000 + s.k as u64,
                instants: 20,
            };
            let rep = verify_plan(
                &s.state,
                &req.spec.world(),
                s.time,
                &req.spec.config,
                &s.plan,
                sampling,
            )
            .expect("verification runs");
            (s.k, rep)
        })
        .collect()
}

fn min_over_j(rep: &VerifyReport, f: impl Fn(&zonoplan::core::verify::HorizonCheck) -> f64) -> f64 {
    rep.by_j.iter().map(f).fold(f64::INFINITY, f64::min)
}

fn max_over_j(rep: &VerifyReport, f: impl Fn(&zonoplan::core::verify::HorizonCheck) -> f64) -> f64 {
    rep.by_j.iter().map(f).fold(0.0, f64::max)
}

#[test]
fn sound_plans_keep_every_sample_in_the_plan_and_the_tube() {
    let reports = verify_session("sound", 5_000);
    let (mut fill_p, mut fill_t) = (0.0f64, 0.0f64);
    for (k, rep) in &reports {
        assert_eq!(rep.tube_mode, ErrorBoundMode::Sound);
        assert_eq!(rep.by_j.len(), 5);
        for c in &rep.by_j {
            assert_eq!(c.inside_planned, Some(1.0), "k={k} j={}: {c:?}", c.j);
            assert_eq!(c.inside_tube, 1.0, "k={k} j={}: {c:?}", c.j);
            assert_eq!(c.worst_excursion, 0.0);
            // j = 0 samples X_k's vertices (gauge 1): the margin shows from j = 1 on.
            if c.j > 0 {
                fill_p = fill_p.max(c.max_gauge_planned.unwrap());
                fill_t = fill_t.max(c.max_gauge_tube);
            }
        }
        assert_eq!(rep.wall_crossings_planned, Some(0), "k={k}");
    }
    println!(
        "[verify sound] {} steps × 5000 samples of each kind: every fraction 1.0; largest gauge \
         for j ≥ 1: planned {fill_p:.6}, tube {fill_t:.6}; tube samples crossing the wall per step: {:?}",
        reports.len(),
        reports
            .iter()
            .map(|(_, r)| r.wall_crossings_tube)
            .collect::<Vec<_>>()
    );
}

#[test]
fn tight_plans_keep_every_sample_in_the_plan() {
    let reports = verify_session("tight", 5_000);
    let mut fill = 0.0f64;
    for (k, rep) in &reports {
        assert_eq!(rep.tube_mode, ErrorBoundMode::Sound);
        for c in &rep.by_j {
            assert_eq!(c.inside_planned, Some(1.0), "k={k} j={}: {c:?}", c.j);
            // The tube is the sound one over all of U.
            assert_eq!(c.inside_tube, 1.0, "k={k} j={}: {c:?}", c.j);
            if c.j > 0 {
                fill = fill.max(c.max_gauge_planned.unwrap());
            }
        }
        assert_eq!(rep.wall_crossings_planned, Some(0), "k={k}");
    }
    println!(
        "[verify tight] {} steps: every fraction 1.0; largest planned gauge for j ≥ 1: {fill:.6}",
        reports.len()
    );
}

#[test]
fn thesis_plans_are_caught_leaving_their_sets() {
    let reports = verify_session("thesis", 5_000);
    let mut caught = 0;
    let mut worst = 0.0f64;
    for (k, rep) in &reports {
        assert_eq!(rep.tube_mode, ErrorBoundMode::Thesis);
        let p = min_over_j(rep, |c| c.inside_planned.unwrap_or(1.0));
        let t = min_over_j(rep, |c| c.inside_tube);
        let ep = max_over_j(rep, |c| c.excursion_planned.unwrap_or(0.0));
        let et = max_over_j(rep, |c| c.excursion_tube);
        println!(
            "[verify thesis] k={k:>2}: min inside_planned {p:.4}, min inside_tube {t:.4}, worst \
             excursion planned {:.3} mm, tube {:.3} mm; by j planned {:?}",
            ep * 1e3,
            et * 1e3,
            rep.by_j
                .iter()
                .map(|c| c.inside_planned.map(|f| (f * 1e4).round() / 1e4))
                .collect::<Vec<_>>()
        );
        if (p < 1.0 || t < 1.0) && ep.max(et) > 0.0 {
            caught += 1;
        }
        // Measured (5,000 samples, seed 1000 + k): at every step at most 0.62 of the samples
        // stay in the worst predicted set, and the farthest leaves it by 8.2 mm or more.
        assert!(
            p <= 0.75,
            "k={k}: {p} of the samples stay in every predicted set"
        );
        assert!(
            ep >= 5e-3,
            "k={k}: the worst planned excursion is only {ep} m"
        );
        worst = worst.max(ep.max(et));
    }
    println!(
        "[verify thesis] {caught} of {} steps caught; worst excursion {:.3} mm",
        reports.len(),
        worst * 1e3
    );
    // The thesis bound is found wanting at every step of the closed loop, not just at one.
    assert_eq!(reports.len(), 30);
    assert_eq!(
        caught,
        reports.len(),
        "the thesis bound must be found wanting at every step"
    );
}

fn default_request(mode: ErrorBoundMode, sampling: Sampling) -> VerifyRequest {
    VerifyRequest {
        plan: PlanInput {
            state: box3([0.0, 0.0, 0.4 * std::f64::consts::PI], [0.01; 3]),
            reference: [0.15, 2.0].into(),
            walls: Walls::new(None, Some(0.22), None, None),
            obstacles: vec![],
            time: 0.0,
            config: PlannerConfig {
                error_bound: mode,
                ..PlannerConfig::default()
            },
            warm_start: None,
            previous_input: None,
        },
        sampling,
    }
}

#[test]
fn same_seed_same_report_other_seed_other_report() {
    for mode in [ErrorBoundMode::Sound, ErrorBoundMode::Thesis] {
        let run = |seed| {
            plan_and_verify(
                &default_request(
                    mode,
                    Sampling {
                        samples: 3_000,
                        seed,
                        instants: 20,
                    },
                ),
                QpSettings::default(),
            )
            .unwrap()
            .report
        };
        let (a, b, c) = (run(7), run(7), run(8));
        assert_eq!(a, b, "{mode:?}: the same seed must repeat");
        assert_ne!(a, c, "{mode:?}: another seed must sample differently");
        assert_eq!(a.samples, 3_000);
        assert_eq!(a.seed, 7);
    }
}

#[test]
fn bad_requests_are_errors() {
    let ok = Sampling {
        samples: 10,
        seed: 0,
        instants: 20,
    };
    let s = QpSettings::default();
    for samples in [0, MAX_SAMPLES + 1] {
        let err = plan_and_verify(
            &default_request(
                ErrorBoundMode::Sound,
                Sampling {
                    samples,
                    seed: 0,
                    instants: 20,
                },
            ),
            s,
        )
        .unwrap_err();
        assert_eq!(
            err,
            VerifyError::Samples {
                requested: samples,
                max: MAX_SAMPLES
            }
        );
        assert!(err.to_string().contains("100000"), "{err}");
    }
    let mut flat = default_request(ErrorBoundMode::Sound, ok);
    flat.plan.state = Zonotope::point(DVector::zeros(2));
    assert_eq!(
        plan_and_verify(&flat, s).unwrap_err(),
        VerifyError::StateDimension(2)
    );
    let mut nan = default_request(ErrorBoundMode::Sound, ok);
    nan.plan.state = box3([f64::NAN, 0.0, 0.0], [0.01; 3]);
    assert!(matches!(
        plan_and_verify(&nan, s).unwrap_err(),
        VerifyError::NonFinite(_)
    ));
    // A plan of horizon 4 checked under a configuration of horizon 5.
    let req = default_request(ErrorBoundMode::Sound, ok);
    let plan = plan_and_verify(&req, s).unwrap().plan;
    let longer = PlannerConfig {
        horizon: 5,
        ..req.plan.config.clone()
    };
    assert!(matches!(
        verify_plan(
            &req.plan.state,
            &req.plan.walls.into(),
            0.0,
            &longer,
            &plan,
            ok
        )
        .unwrap_err(),
        VerifyError::PlanMismatch(_)
    ));
    let bad_step = PlannerConfig {
        step: f64::NAN,
        ..req.plan.config.clone()
    };
    assert!(matches!(
        verify_plan(
            &req.plan.state,
            &req.plan.walls.into(),
            0.0,
            &bad_step,
            &plan,
            ok
        )
        .unwrap_err(),
        VerifyError::InvalidConfig(_)
    ));
}

#[test]
fn infeasible_plan_still_gets_its_tube_checked() {
    // The state already crosses the wall x ≤ 0.22: no plan.
    let mut req = default_request(
        ErrorBoundMode::Sound,
        Sampling {
            samples: 2_000,
            seed: 5,
            instants: 20,
        },
    );
    req.plan.state = box3([0.25, 0.0, 0.4 * std::f64::consts::PI], [0.01; 3]);
    let v = plan_and_verify(&req, QpSettings::default()).unwrap();
    assert_eq!(v.plan.qp.outcome, SolveOutcome::Infeasible);
    assert_eq!(v.report.wall_crossings_planned, None);
    assert_eq!(v.report.by_j.len(), req.plan.config.horizon + 1);
    for c in &v.report.by_j {
        assert_eq!(c.inside_planned, None);
        assert_eq!(c.excursion_planned, None);
        assert_eq!(c.inside_tube, 1.0);
    }
    // Every sample starts at x ≥ 0.24, beyond the wall.
    assert_eq!(v.report.wall_crossings_tube, 2_000);
    assert_eq!(v.report.wall_crossings, v.report.wall_crossings_tube);
}

/// A 1 cm bar sweeping down across the vehicle at 1 m/s: clear of every sample at the
/// sample times (it is above the vehicle at t = 0 and below it from t = h on). Planned at the
/// sample times only (the swept rows off, as `thesis` plans), the plan is feasible and the
/// sample-time check finds nothing; checked at 20 instants per step, every trajectory meets
/// it inside the first step. With the swept rows (the default) the same plan is infeasible.
#[test]
fn the_check_between_the_samples_finds_a_bar_that_the_sample_times_miss() {
    let bar = zonoplan::core::world::Obstacle::polygon(
        &[[-1.0, 0.05], [1.0, 0.05], [1.0, 0.06], [-1.0, 0.06]],
        [0.0, -1.0],
    )
    .unwrap();
    let check = |instants| {
        let mut req = default_request(
            ErrorBoundMode::Sound,
            Sampling {
                samples: 400,
                seed: 2,
                instants,
            },
        );
        req.plan.walls = Walls::default();
        req.plan.obstacles = vec![bar.clone()];
        req.plan.config.swept = false;
        plan_and_verify(&req, QpSettings::default()).unwrap()
    };
    let mut swept = default_request(
        ErrorBoundMode::Sound,
        Sampling {
            samples: 10,
            seed: 0,
            instants: 1,
        },
    );
    swept.plan.walls = Walls::default();
    swept.plan.obstacles = vec![bar.clone()];
    assert_eq!(
        swept.plan.plan(QpSettings::default()).qp.outcome,
        SolveOutcome::Infeasible,
        "the swept rows see the bar"
    );
    let at_samples = check(1);
    assert_eq!(at_samples.plan.qp.outcome, SolveOutcome::Optimal);
    assert_eq!(at_samples.report.wall_crossings, 0);
    let between = check(20);
    assert_eq!(between.report.instants, 20);
    assert_eq!(between.report.wall_crossings_planned, Some(400));
    assert_eq!(between.report.wall_crossings_tube, 400);
    // Out of range.
    for instants in [0, MAX_INSTANTS + 1] {
        let mut req = default_request(
            ErrorBoundMode::Sound,
            Sampling {
                samples: 10,
                seed: 0,
                instants,
            },
        );
        req.plan.walls = Walls::default();
        assert!(matches!(
            plan_and_verify(&req, QpSettings::default()),
            Err(VerifyError::Instants { .. })
        ));
    }
}
