//! Integration tests for `zonoplan::core::ccg` (thesis §5.1.1, (5.7)–(5.14)).
//!
//! Support values are compared with closed forms (zonotopes, ℓ_2 balls, a box cut by a
//! constraint), set operations with their definitions, membership with analytic sets and
//! Monte-Carlo samples of sets whose members are known by construction.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::core::ccg::{convex_hull, polygon_area, Block, Ccg, CcgError};
use zonoplan::core::unicycle::{flow_jacobians, Input, State};
use zonoplan::core::zonotope::Zonotope;

use crate::support::sample::{dv, random_direction, random_zonotope, sample_ball, sample_zonotope};

fn unit_box(n: usize) -> Ccg {
    Ccg::from_zonotope(&Zonotope::axis_box(
        DVector::zeros(n),
        &DVector::from_element(n, 1.0),
    ))
}

/// The unit box or disc of R² (`block`) cut by one constraint a·ξ = b, centred at 0.
fn unit_cut(a: [f64; 2], b: f64, block: Block) -> Ccg {
    cut_rows(&a, &[b], block)
}

/// The unit box of R² cut by the constraints A ξ = b (A row-major, one row per entry of b).
fn unit_box_with(a: &[f64], b: &[f64]) -> Ccg {
    cut_rows(a, b, Block::inf(2))
}

fn cut_rows(a: &[f64], b: &[f64], block: Block) -> Ccg {
    Ccg::new(
        DVector::zeros(2),
        DMatrix::identity(2, 2),
        DMatrix::from_row_slice(b.len(), 2, a),
        dv(b),
        vec![block],
    )
    .unwrap()
}

#[test]
fn support_of_a_zonotope_matches_the_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..50 {
        let z = random_zonotope(&mut rng, 3, 5);
        let ccg = Ccg::from_zonotope(&z);
        let d = random_direction(&mut rng, 3);
        let h = ccg.support(&d).unwrap();
        let exact = z.support(&d);
        assert!(h >= exact, "{h} < {exact}");
        assert!(h - exact < 1e-8 * (1.0 + exact.abs()), "{h} vs {exact}");
    }
}

#[test]
fn support_of_a_zonotope_with_a_redundant_constraint_is_certified() {
    // A fifth coefficient with a zero generator, constrained to ξ_5 = 0.3, in the same ℓ_∞
    // block as the zonotope's four: the conic program runs over all five, and must give the
    // closed form of the zonotope. 0·ξ = 0 (a zero constraint row) is also accepted.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..30 {
        let z = random_zonotope(&mut rng, 2, 4);
        let mut g = DMatrix::zeros(2, 5);
        g.columns_mut(0, 4).copy_from(z.generators());
        let ccg = Ccg::new(
            z.center().clone(),
            g,
            DMatrix::from_row_slice(2, 5, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            dv(&[0.3, 0.0]),
            vec![Block::inf(5)],
        )
        .unwrap();
        let d = random_direction(&mut rng, 2);
        let (h, exact) = (ccg.support(&d).unwrap(), z.support(&d));
        assert!(h >= exact && h - exact < 1e-7, "{h} vs {exact}");
    }
}

#[test]
fn support_of_a_ball_is_norm_times_radius_plus_centre_term() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for n in 1..=4 {
        let c = DVector::from_fn(n, |_, _| rng.random_range(-3.0..3.0));
        let r = rng.random_range(0.1..2.0);
        let ball = Ccg::ball(c.clone(), r);
        let d = random_direction(&mut rng, n);
        let exact = d.norm() * r + d.dot(&c);
        let h = ball.support(&d).unwrap();
        assert!(h >= exact && h - exact < 1e-8, "n = {n}: {h} vs {exact}");
    }
}

#[test]
fn support_of_a_box_cut_by_a_constraint() {
    // [−1, 1]² with ξ_1 + ξ_2 = 1: the segment from (0, 1) to (1, 0).
    let cut = unit_cut([1.0, 1.0], 1.0, Block::inf(2));
    for (d, exact) in [
        ([1.0, 0.0], 1.0),
        ([-1.0, 0.0], 0.0),
        ([0.0, -1.0], 0.0),
        ([1.0, 1.0], 1.0),
        ([-1.0, -1.0], -1.0),
        ([1.0, -1.0], 1.0),
        ([2.0, 1.0], 2.0),
    ] {
        let h = cut.support(&dv(&d)).unwrap();
        assert!(h >= exact && h - exact < 1e-7, "{d:?}: {h} vs {exact}");
    }
    // A ball cut by a chord: the unit disc with ξ_2 = 0.5 is the chord y = 0.5, |x| ≤ √0.75.
    let chord = unit_cut([0.0, 1.0], 0.5, Block::two(2));
    let h = chord.support(&dv(&[1.0, 0.0])).unwrap();
    assert!(h >= 0.75f64.sqrt() && h - 0.75f64.sqrt() < 1e-7, "{h}");
    let h = chord.support(&dv(&[0.0, 1.0])).unwrap();
    assert!(h >= 0.5 && h - 0.5 < 1e-7, "{h}");
}

#[test]
fn intersection_of_two_boxes_is_the_exact_box() {
    let a = Ccg::from_zonotope(&Zonotope::axis_box(dv(&[0.0, 0.0]), &dv(&[1.0, 1.0])));
    let b = Ccg::from_zonotope(&Zonotope::axis_box(dv(&[1.5, -0.5]), &dv(&[1.0, 2.0])));
    let i = a.intersect(&b, &DMatrix::identity(2, 2)).unwrap();
    assert_eq!(i.num_constraints(), 2);
    assert_eq!(i.num_generators(), 4);
    let (lo, hi) = i.bounding_box().unwrap();
    for (x, e) in lo.iter().zip([0.5, -1.0]) {
        assert!(*x <= e && e - x < 1e-7, "lower {x} vs {e}");
    }
    for (x, e) in hi.iter().zip([1.0, 1.0]) {
        assert!(*x >= e && x - e < 1e-7, "upper {x} vs {e}");
    }
    assert!(!i.is_empty().unwrap());
}

#[test]
fn disjoint_intersection_is_empty() {
    let a = unit_box(2);
    let b = Ccg::ball(dv(&[3.0, 0.0]), 1.5);
    let i = a.intersect(&b, &DMatrix::identity(2, 2)).unwrap();
    assert!(i.is_empty().unwrap());
    assert_eq!(i.support(&dv(&[1.0, 0.0])), Err(CcgError::Empty));
    assert_eq!(i.bounding_box(), Err(CcgError::Empty));
    assert!(!i.contains(&dv(&[1.0, 0.0]), 1e-6).unwrap());
    // Overlapping by 0.1: not empty.
    let c = Ccg::ball(dv(&[2.4, 0.0]), 1.5);
    assert!(!a
        .intersect(&c, &DMatrix::identity(2, 2))
        .unwrap()
        .is_empty()
        .unwrap());
}

#[test]
fn membership_of_analytic_sets() {
    let disc = Ccg::ball(dv(&[1.0, -1.0]), 2.0);
    assert!(disc.contains(&dv(&[2.9, -1.0]), 1e-9).unwrap());
    assert!(!disc.contains(&dv(&[3.1, -1.0]), 1e-9).unwrap());
    assert!(disc
        .contains(&dv(&[1.0 + 1.41, -1.0 + 1.41]), 1e-9)
        .unwrap());
    assert!(!disc
        .contains(&dv(&[1.0 + 1.42, -1.0 + 1.42]), 1e-9)
        .unwrap());
    let s = disc.containment_scale(&dv(&[2.0, -1.0])).unwrap();
    assert!((s - 0.5).abs() < 1e-7, "{s}");
    // The cut box (segment from (0, 1) to (1, 0)).
    let cut = unit_cut([1.0, 1.0], 1.0, Block::inf(2));
    assert!(cut.contains(&dv(&[0.3, 0.7]), 1e-7).unwrap());
    assert!(!cut.contains(&dv(&[0.3, 0.6]), 1e-7).unwrap());
    assert!(!cut.contains(&dv(&[-0.2, 1.2]), 1e-7).unwrap());
}

#[test]
fn bad_inputs_are_errors() {
    let disc = Ccg::ball(dv(&[0.0, 0.0]), 1.0);
    assert_eq!(disc.support(&dv(&[0.0, 0.0])), Err(CcgError::ZeroDirection));
    assert!(matches!(
        disc.support(&dv(&[1.0])),
        Err(CcgError::DimensionMismatch { .. })
    ));
    assert_eq!(
        disc.support(&dv(&[f64::NAN, 1.0])),
        Err(CcgError::NonFinite("direction"))
    );
    assert!(Ccg::ball(dv(&[0.0, 0.0]), f64::NAN)
        .support(&dv(&[1.0, 0.0]))
        .is_err());
    assert!(matches!(
        Ccg::new(
            DVector::zeros(2),
            DMatrix::identity(2, 2),
            DMatrix::zeros(0, 0),
            DVector::zeros(0),
            vec![Block::inf(3)],
        ),
        Err(CcgError::DimensionMismatch { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// Sampling: members known by construction.

/// A random 2-D or 3-D set W = R (Z ⊕ B) + t with Z a zonotope and B an ℓ_2 ball, and a
/// sampler of its members (samples of Z and B pushed through the same operations).
struct Built {
    set: Ccg,
    zonotope: Zonotope,
    ball: (DVector<f64>, f64),
    r: DMatrix<f64>,
    t: DVector<f64>,
}

impl Built {
    fn random(rng: &mut ChaCha8Rng, n: usize) -> Self {
        let zonotope = random_zonotope(rng, n, 4);
        let c = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        let radius = rng.random_range(0.1..1.0);
        let r = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.5..1.5));
        let t = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        let set = Ccg::from_zonotope(&zonotope)
            .minkowski_sum(&Ccg::ball(c.clone(), radius))
            .unwrap()
            .affine_map(&r, &t)
            .unwrap();
        Self {
            set,
            zonotope,
            ball: (c, radius),
            r,
            t,
        }
    }

    fn sample(&self, rng: &mut ChaCha8Rng) -> DVector<f64> {
        let n = self.t.len();
        let p =
            sample_zonotope(rng, &self.zonotope) + &self.ball.0 + sample_ball(rng, n) * self.ball.1;
        &self.r * p + &self.t
    }
}

#[test]
fn monte_carlo_members_of_sums_and_maps_are_contained() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    for n in [2, 3] {
        for _ in 0..4 {
            let built = Built::random(&mut rng, n);
            assert_eq!(built.set.blocks().len(), 2);
            let r2 = DMatrix::from_fn(2, n, |_, _| rng.random_range(-1.0..1.0));
            let t2 = DVector::from_fn(2, |_, _| rng.random_range(-1.0..1.0));
            let image = built.set.affine_map(&r2, &t2).unwrap();
            for _ in 0..15 {
                let p = built.sample(&mut rng);
                assert!(built.set.contains(&p, 1e-6).unwrap(), "member {p} rejected");
                let q = &r2 * &p + &t2;
                assert!(image.contains(&q, 1e-6).unwrap(), "image {q} rejected");
                let d = random_direction(&mut rng, n);
                assert!(d.dot(&p) <= built.set.support(&d).unwrap());
            }
        }
    }
}

#[test]
fn points_outside_the_support_half_space_are_rejected() {
    // A point beyond h(d) along d is outside; one just inside the supporting point is inside.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..10 {
        let built = Built::random(&mut rng, 2);
        let d = random_direction(&mut rng, 2);
        let h = built.set.support(&d).unwrap();
        let beyond =
            built.set.center() + &d * ((h - d.dot(built.set.center())) / d.norm_squared() + 1e-3);
        assert!(!built.set.contains(&beyond, 1e-9).unwrap());
    }
}

#[test]
fn support_of_a_minkowski_sum_is_the_sum_of_supports() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for _ in 0..10 {
        let a = Built::random(&mut rng, 2).set;
        // A constrained summand: a zonotope cut by a box.
        let z = Ccg::from_zonotope(&random_zonotope(&mut rng, 2, 3));
        let b = z
            .intersect(
                &Ccg::ball(z.center().clone(), 0.8),
                &DMatrix::identity(2, 2),
            )
            .unwrap();
        let sum = a.minkowski_sum(&b).unwrap();
        assert_eq!(sum.num_constraints(), b.num_constraints());
        for _ in 0..5 {
            let d = random_direction(&mut rng, 2);
            let (hs, ha, hb) = (
                sum.support(&d).unwrap(),
                a.support(&d).unwrap(),
                b.support(&d).unwrap(),
            );
            assert!((hs - ha - hb).abs() < 1e-7, "{hs} vs {ha} + {hb}");
        }
    }
}

#[test]
fn support_of_an_affine_map_is_the_support_along_the_transposed_direction() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..10 {
        let z = Ccg::from_zonotope(&random_zonotope(&mut rng, 3, 4));
        let cut = z
            .intersect(
                &Ccg::ball(DVector::zeros(2), 1.0),
                &DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]),
            )
            .unwrap();
        if cut.is_empty().unwrap() {
            continue;
        }
        let r = DMatrix::from_fn(2, 3, |_, _| rng.random_range(-1.0..1.0));
        let t = DVector::from_fn(2, |_, _| rng.random_range(-1.0..1.0));
        let image = cut.affine_map(&r, &t).unwrap();
        let d = random_direction(&mut rng, 2);
        let h = image.support(&d).unwrap();
        let expected = cut.support(&(r.transpose() * &d)).unwrap() + d.dot(&t);
        assert!((h - expected).abs() < 1e-7, "{h} vs {expected}");
    }
}

#[test]
fn intersection_contains_exactly_the_common_points() {
    // Z (a random zonotope) ∩ a disc: sampled points of Z are in the intersection iff they
    // are in the disc (with a margin for the tolerance).
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    for _ in 0..4 {
        let z = random_zonotope(&mut rng, 2, 4);
        let centre = z.center() + DVector::from_fn(2, |_, _| rng.random_range(-0.5..0.5));
        let radius = 1.2;
        let both = Ccg::from_zonotope(&z)
            .intersect(&Ccg::ball(centre.clone(), radius), &DMatrix::identity(2, 2))
            .unwrap();
        let (lo, hi) = both.bounding_box().unwrap();
        for _ in 0..25 {
            let p = sample_zonotope(&mut rng, &z);
            let dist = (&p - &centre).norm();
            if (dist - radius).abs() < 1e-4 {
                continue;
            }
            let inside = dist < radius;
            assert_eq!(
                both.contains(&p, 1e-7).unwrap(),
                inside,
                "{p} at distance {dist}"
            );
            if inside {
                assert!((0..2).all(|i| lo[i] <= p[i] && p[i] <= hi[i]));
            }
        }
    }
}

#[test]
fn intersection_after_a_projection() {
    // {z ∈ [−1, 1]³ : (z_1, z_2) ∈ disc(0, 0.5)}: the cylinder.
    let cylinder = unit_box(3)
        .intersect(
            &Ccg::ball(DVector::zeros(2), 0.5),
            &DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]),
        )
        .unwrap();
    assert_eq!(cylinder.num_constraints(), 2);
    let (lo, hi) = cylinder.bounding_box().unwrap();
    for (x, e) in hi.iter().zip([0.5, 0.5, 1.0]) {
        assert!(*x >= e && x - e < 1e-7, "{x} vs {e}");
    }
    for (x, e) in lo.iter().zip([-0.5, -0.5, -1.0]) {
        assert!(*x <= e && e - x < 1e-7, "{x} vs {e}");
    }
    let h = cylinder.support(&dv(&[1.0, 1.0, 0.0])).unwrap();
    assert!((h - 0.5 * 2f64.sqrt()).abs() < 1e-7, "{h}");
    assert!(cylinder.contains(&dv(&[0.3, 0.3, 0.9]), 1e-7).unwrap());
    assert!(!cylinder.contains(&dv(&[0.4, 0.4, 0.0]), 1e-7).unwrap());
}

#[test]
fn degenerate_sets() {
    // A point.
    let p = Ccg::point(dv(&[1.0, 2.0]));
    assert_eq!(p.num_generators(), 0);
    let h = p.support(&dv(&[1.0, 1.0])).unwrap();
    assert!((h - 3.0).abs() < 1e-8 && h >= 3.0);
    assert!(p.contains(&dv(&[1.0, 2.0]), 0.0).unwrap());
    assert!(!p.contains(&dv(&[1.0, 2.0 + 1e-6]), 1e-3).unwrap());
    assert!(!p.is_empty().unwrap());
    let poly = p.outer_polygon(16).unwrap();
    assert!(polygon_area(&poly) < 1e-15);
    // A point with an unsatisfiable constraint (0 = 1).
    let none = Ccg::new(
        dv(&[0.0, 0.0]),
        DMatrix::zeros(2, 0),
        DMatrix::zeros(1, 0),
        dv(&[1.0]),
        vec![],
    )
    .unwrap();
    assert!(none.is_empty().unwrap());
    assert_eq!(none.support(&dv(&[1.0, 0.0])), Err(CcgError::Empty));
    assert_eq!(none.enclosing_zonotope(), Err(CcgError::Empty));
    // A box whose constraints make it empty: ξ_1 = 2.
    let cut = unit_cut([1.0, 0.0], 2.0, Block::inf(2));
    assert!(cut.is_empty().unwrap());
    assert!(cut.emptiness_scale().unwrap() > 1.9);
    assert_eq!(cut.support(&dv(&[0.0, 1.0])), Err(CcgError::Empty));
    assert_eq!(cut.outer_polygon(8), Err(CcgError::Empty));
    // Inconsistent equalities (ξ_1 = 0 and ξ_1 = 0.5).
    let inconsistent = unit_box_with(&[1.0, 0.0, 1.0, 0.0], &[0.0, 0.5]);
    assert!(inconsistent.is_empty().unwrap());
    assert_eq!(inconsistent.emptiness_scale().unwrap(), f64::INFINITY);
    // The same constraint twice (rank-deficient A) is fine.
    let twice = unit_box_with(&[1.0, 1.0, 1.0, 1.0], &[1.0, 1.0]);
    let h = twice.support(&dv(&[1.0, 0.0])).unwrap();
    assert!((h - 1.0).abs() < 1e-7, "{h}");
    // Touching boxes: the intersection is the segment x = 1, |y| ≤ 1.
    let touching = unit_box(2)
        .intersect(
            &Ccg::from_zonotope(&Zonotope::axis_box(dv(&[2.0, 0.0]), &dv(&[1.0, 1.0]))),
            &DMatrix::identity(2, 2),
        )
        .unwrap();
    assert!(!touching.is_empty().unwrap());
    // Wrong shapes and errors of the 2-D operations.
    assert_eq!(
        unit_box(3).outer_polygon(16),
        Err(CcgError::NotTwoDimensional(3))
    );
    assert_eq!(
        unit_box(2).outer_polygon(2),
        Err(CcgError::TooFewDirections(2))
    );
    assert!(matches!(
        unit_box(2).intersect(&unit_box(2), &DMatrix::identity(3, 2)),
        Err(CcgError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        unit_box(2).minkowski_sum(&unit_box(3)),
        Err(CcgError::DimensionMismatch { .. })
    ));
    assert_eq!(
        unit_box(2).affine_map(
            &DMatrix::from_element(2, 2, f64::INFINITY),
            &dv(&[0.0, 0.0])
        ),
        Err(CcgError::NonFinite("map"))
    );
    assert_eq!(
        unit_box(2).contains(&dv(&[0.0, 0.0]), f64::NAN),
        Err(CcgError::NonFinite("tolerance"))
    );
}

// ---------------------------------------------------------------------------------------
// Polygons.

#[test]
fn polygon_area_and_convex_hull_of_squares_and_triangles() {
    let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
    assert_eq!(polygon_area(&square), 4.0);
    let mut clockwise = square;
    clockwise.reverse();
    assert_eq!(polygon_area(&clockwise), 4.0);
    assert_eq!(polygon_area(&square[..2]), 0.0);
    let triangle = [[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]];
    assert_eq!(polygon_area(&triangle), 6.0);
    // Interior, duplicate, collinear and non-finite points are dropped from the hull.
    let mut points = vec![
        [1.0, 1.0],
        [0.0, 0.0],
        [2.0, 0.0],
        [1.0, 0.0],
        [2.0, 2.0],
        [0.0, 2.0],
        [2.0, 2.0],
        [0.5, 1.5],
        [f64::NAN, 0.0],
    ];
    let hull = convex_hull(&points);
    assert_eq!(hull, vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]);
    points.push([1.0, -1.0]);
    assert_eq!(polygon_area(&convex_hull(&points)), 5.0);
    assert_eq!(
        polygon_area(&convex_hull(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])),
        0.0
    );
    let hull = convex_hull(&[[0.0, 0.0], [4.0, 0.0], [0.0, 3.0], [1.0, 1.0]]);
    assert_eq!(hull.len(), 3);
    assert_eq!(polygon_area(&hull), 6.0);
}

#[test]
fn outer_polygon_of_the_unit_disc() {
    let disc = Ccg::ball(dv(&[0.3, -0.2]), 1.0);
    let poly = disc.outer_polygon(256).unwrap();
    let area = polygon_area(&poly);
    let pi = std::f64::consts::PI;
    assert!(area >= pi && area <= pi * (1.0 + 1e-3), "{area}");
    assert_eq!(poly.len(), 256);
    // Counter-clockwise.
    let signed: f64 = (0..poly.len())
        .map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            p[0] * q[1] - q[0] * p[1]
        })
        .sum();
    assert!(signed > 0.0);
    // With three directions: the circumscribed triangle, area 3√3.
    let tri = disc.outer_polygon(3).unwrap();
    assert_eq!(tri.len(), 3);
    assert!((polygon_area(&tri) - 3.0 * 3f64.sqrt()).abs() < 1e-6);
}

/// Whether p satisfies every edge of a counter-clockwise convex polygon.
fn inside_convex_polygon(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    (0..poly.len()).all(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= -1e-12
    })
}

#[test]
fn outer_polygon_contains_samples_and_bounds_their_hull_area() {
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    for _ in 0..3 {
        let built = Built::random(&mut rng, 2);
        let poly = built.set.outer_polygon(64).unwrap();
        let samples: Vec<[f64; 2]> = (0..400)
            .map(|_| {
                let p = built.sample(&mut rng);
                [p[0], p[1]]
            })
            .collect();
        assert!(samples.iter().all(|&p| inside_convex_polygon(&poly, p)));
        assert!(polygon_area(&convex_hull(&samples)) <= polygon_area(&poly));
    }
    // A constrained set: the unit box cut by a disc of radius 1.2: the disc less the four
    // disjoint caps beyond the box's sides.
    let cut = unit_box(2)
        .intersect(&Ccg::ball(DVector::zeros(2), 1.2), &DMatrix::identity(2, 2))
        .unwrap();
    let area = polygon_area(&cut.outer_polygon(256).unwrap());
    // A cap beyond x = 1: r² acos(1/r) − √(r² − 1).
    let r: f64 = 1.2;
    let cap = r * r * (1.0 / r).acos() - (r * r - 1.0).sqrt();
    let exact = std::f64::consts::PI * r * r - 4.0 * cap;
    assert!(
        area >= exact && area <= exact * (1.0 + 1e-3),
        "{area} vs {exact}"
    );
}

// ---------------------------------------------------------------------------------------
// Enclosing zonotopes.

/// 2^n Σ_{|S| = n} |det G_S|.
fn volume(z: &Zonotope) -> f64 {
    let (n, m) = (z.dim(), z.num_generators());
    let g = z.generators();
    let mut total = 0.0;
    let mut subset: Vec<usize> = (0..n).collect();
    if m < n {
        return 0.0;
    }
    loop {
        total += DMatrix::from_fn(n, n, |r, c| g[(r, subset[c])])
            .determinant()
            .abs();
        let Some(i) = (0..n).rev().find(|&i| subset[i] < m - n + i) else {
            break;
        };
        subset[i] += 1;
        for j in i + 1..n {
            subset[j] = subset[j - 1] + 1;
        }
    }
    total * 2f64.powi(n as i32)
}

fn interval_hull_volume(set: &Ccg) -> f64 {
    let (lo, hi) = set.bounding_box().unwrap();
    (&hi - &lo).iter().product()
}

/// h_enclosure(d) ≥ h_set(d) − 1e-9 in many random directions.
fn assert_encloses(rng: &mut ChaCha8Rng, enclosure: &Zonotope, set: &Ccg) {
    let directions: Vec<DVector<f64>> = (0..60).map(|_| random_direction(rng, set.dim())).collect();
    let h = set.supports(&directions).unwrap();
    for (d, h) in directions.iter().zip(h) {
        let he = enclosure.support(d);
        assert!(
            he >= h - 1e-9,
            "enclosure support {he} < set support {h} along {d}"
        );
    }
}

/// X̂ of the session: a box around (0, 0, θ) pushed three steps through the exact one-step
/// Jacobian with a model-error box added each step (9 generators, x–θ and y–θ correlated).
fn prediction(theta: f64, v: f64, half_widths: [f64; 3], error: f64) -> Zonotope {
    let x = State::new(0.3, -0.2, theta);
    let u = Input::new(v, 0.3);
    let (a, _) = flow_jacobians(&x, &u, 0.1);
    let a = DMatrix::from_column_slice(3, 3, a.as_slice());
    let mut set = Zonotope::axis_box(dv(&[0.3, -0.2, theta]), &dv(&half_widths));
    for _ in 0..3 {
        let mut next = set.linear_map(&a);
        next = next.minkowski_sum(
            &Zonotope::new(
                DVector::zeros(3),
                DMatrix::from_row_slice(3, 2, &[error, 0.0, 0.0, error, 0.0, 0.0]),
            )
            .unwrap(),
        );
        set = next;
    }
    set
}

#[test]
fn enclosing_zonotope_contains_the_set_and_beats_the_interval_hull() {
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    // Constraint-free zonotope: returned as it is.
    let z = random_zonotope(&mut rng, 3, 5);
    let e = Ccg::from_zonotope(&z).enclosing_zonotope().unwrap();
    assert!((volume(&e) - volume(&z)).abs() < 1e-9 * volume(&z));
    // Random constrained sets in 2-D and 3-D.
    for n in [2, 3] {
        for _ in 0..4 {
            let built = Built::random(&mut rng, n);
            let cut = built
                .set
                .intersect(&unit_box(n), &DMatrix::identity(n, n))
                .unwrap();
            if cut.is_empty().unwrap() {
                continue;
            }
            let enclosure = cut.enclosing_zonotope().unwrap();
            assert_encloses(&mut rng, &enclosure, &cut);
            assert!(volume(&enclosure) <= interval_hull_volume(&cut) * (1.0 + 1e-9));
            for _ in 0..50 {
                let p = built.sample(&mut rng);
                if p.iter().all(|x| x.abs() <= 1.0) {
                    assert!(enclosure.contains(&p, 1e-7).unwrap(), "{p}");
                }
            }
        }
    }
}

#[test]
fn enclosure_of_the_measurement_intersection() {
    // The session's update: X̂ (9 generators) ∩ M (axis box of half-width 0.01 or 0.05) around
    // a measurement of a true state inside X̂. Volumes against the interval hull, reported.
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let cases = [
        (0.0, 1.0, [0.01, 0.01, 0.05], 0.002, 0.01),
        (0.7, 1.0, [0.01, 0.01, 0.05], 0.002, 0.01),
        (2.0, 2.0, [0.005, 0.005, 0.1], 0.001, 0.01),
        (0.7, 1.0, [0.01, 0.01, 0.05], 0.002, 0.05),
        (2.0, 2.0, [0.005, 0.005, 0.1], 0.001, 0.05),
        (1.0, 0.5, [0.02, 0.02, 0.02], 0.005, 0.05),
    ];
    for (theta, v, hw, error, m) in cases {
        let x_hat = prediction(theta, v, hw, error);
        assert_eq!(x_hat.num_generators(), 9);
        let truth = sample_zonotope(&mut rng, &x_hat);
        let y = &truth + DVector::from_fn(3, |_, _| rng.random_range(-m..m));
        let meas = Zonotope::axis_box(y, &DVector::from_element(3, m));
        let set = Ccg::from_zonotope(&x_hat)
            .intersect(&Ccg::from_zonotope(&meas), &DMatrix::identity(3, 3))
            .unwrap();
        let enclosure = set.enclosing_zonotope().unwrap();
        let ratio = volume(&enclosure) / interval_hull_volume(&set);
        eprintln!(
            "θ = {theta}, v = {v}, X0 half-widths {hw:?}, error {error}, M half-width {m}: \
             enclosure / interval hull = {ratio:.3} ({} generators)",
            enclosure.num_generators()
        );
        assert!(ratio <= 1.0 + 1e-9);
        assert!(enclosure.contains(&truth, 1e-9).unwrap());
        assert_encloses(&mut rng, &enclosure, &set);
        // Rejection samples of X̂ ∩ M are inside.
        let mut kept = 0;
        for _ in 0..4000 {
            let p = sample_zonotope(&mut rng, &x_hat);
            if meas.contains(&p, 0.0).unwrap_or(false) || (&p - meas.center()).amax() <= m {
                kept += 1;
                assert!(enclosure.contains(&p, 1e-7).unwrap());
            }
            if kept >= 40 {
                break;
            }
        }
    }
}

/// Closed loop of the measurement update against the exact unicycle: X_{k+1} ⊇ X̂_{k+1} ∩
/// M_{k+1}, with X̂ = φ(c_k) + Φ_x (X_k − c_k) ⊕ L_k and the Lagrange remainder
/// L_k = ½ v h r_θ² in x and y (|∂²φ_{x,y}/∂θ²| ≤ v h, φ exact in θ). The true state must stay
/// inside X_k at every step whichever enclosure is used; the mean x + y radius of the two
/// policies (smallest-volume enclosure, interval hull) is reported.
#[test]
fn measurement_update_keeps_the_true_state_over_a_closed_loop() {
    use zonoplan::core::unicycle::flow;
    for (v, w, m, theta_hw) in [(1.0, 0.3, 0.01, 0.05), (2.0, 0.0, 0.05, 0.1)] {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (h, u) = (0.1, Input::new(v, w));
        let mut truth = State::new(0.0, 0.0, 0.7);
        let start = Zonotope::axis_box(
            DVector::from_column_slice(truth.as_slice()),
            &dv(&[m, m, theta_hw]),
        );
        let (mut by_volume, mut by_hull) = (start.clone(), start);
        let (mut radius_volume, mut radius_hull) = (0.0, 0.0);
        let predict = |x: &Zonotope| {
            let c = State::new(x.center()[0], x.center()[1], x.center()[2]);
            let (a, _) = flow_jacobians(&c, &u, h);
            let a = DMatrix::from_column_slice(3, 3, a.as_slice());
            let l = 0.5 * v * h * x.radius()[2].powi(2) + 1e-12;
            Zonotope::new(
                DVector::from_column_slice(flow(&c, &u, h).as_slice()),
                a * x.generators(),
            )
            .unwrap()
            .minkowski_sum(&Zonotope::axis_box(DVector::zeros(3), &dv(&[l, l, 0.0])))
        };
        let steps = 20;
        for _ in 0..steps {
            truth = flow(&truth, &u, h);
            let t = DVector::from_column_slice(truth.as_slice());
            let y = &t + DVector::from_fn(3, |_, _| rng.random_range(-m..m));
            let meas = Ccg::from_zonotope(&Zonotope::axis_box(y, &DVector::from_element(3, m)));
            let update = |x: &Zonotope| {
                Ccg::from_zonotope(&predict(x))
                    .intersect(&meas, &DMatrix::identity(3, 3))
                    .unwrap()
            };
            by_volume = update(&by_volume).enclosing_zonotope().unwrap();
            let (lo, hi) = update(&by_hull).bounding_box().unwrap();
            by_hull = Zonotope::axis_box((&lo + &hi) * 0.5, &((&hi - &lo) * 0.5));
            assert!(
                by_volume.contains(&t, 1e-9).unwrap(),
                "true state left the enclosure"
            );
            assert!(
                (0..3).all(|i| lo[i] <= t[i] && t[i] <= hi[i]),
                "true state left the hull"
            );
            radius_volume += (by_volume.radius()[0] + by_volume.radius()[1]) / steps as f64;
            radius_hull += (by_hull.radius()[0] + by_hull.radius()[1]) / steps as f64;
        }
        eprintln!(
            "v = {v}, ω = {w}, M half-width {m}: mean x + y radius, smallest-volume enclosure \
             {radius_volume:.4}, interval hull {radius_hull:.4}"
        );
    }
}
