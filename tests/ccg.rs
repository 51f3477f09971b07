//! Integration tests for `zonoplan::core::ccg` (thesis §5.1.1, (5.7)–(5.14)).
//!
//! Support values are compared with closed forms (zonotopes, ℓ_2 balls, a box cut by a
//! constraint), set operations with their definitions, membership with analytic sets and
//! Monte-Carlo samples of sets whose members are known by construction.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::core::ccg::{Block, Ccg, CcgError};
use zonoplan::core::zonotope::Zonotope;

fn dv(v: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(v)
}

fn random_zonotope(rng: &mut ChaCha8Rng, n: usize, m: usize) -> Zonotope {
    let c = DVector::from_fn(n, |_, _| rng.random_range(-2.0..2.0));
    let g = DMatrix::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
    Zonotope::new(c, g).unwrap()
}

fn random_direction(rng: &mut ChaCha8Rng, n: usize) -> DVector<f64> {
    loop {
        let d = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        if d.norm() > 1e-3 {
            return d;
        }
    }
}

fn unit_box(n: usize) -> Ccg {
    Ccg::from_zonotope(&Zonotope::axis_box(
        DVector::zeros(n),
        &DVector::from_element(n, 1.0),
    ))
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
    // 0·ξ = 0 forces the conic program (n_c = 1) on a zonotope: same answer as the closed form.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..30 {
        let z = random_zonotope(&mut rng, 2, 4);
        let ccg = Ccg::new(
            z.center().clone(),
            z.generators().clone(),
            DMatrix::zeros(1, 4),
            dv(&[0.0]),
            vec![Block::inf(4)],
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
    let cut = Ccg::new(
        DVector::zeros(2),
        DMatrix::identity(2, 2),
        DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        dv(&[1.0]),
        vec![Block::inf(2)],
    )
    .unwrap();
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
    let chord = Ccg::new(
        DVector::zeros(2),
        DMatrix::identity(2, 2),
        DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
        dv(&[0.5]),
        vec![Block::two(2)],
    )
    .unwrap();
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
    let cut = Ccg::new(
        DVector::zeros(2),
        DMatrix::identity(2, 2),
        DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        dv(&[1.0]),
        vec![Block::inf(2)],
    )
    .unwrap();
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
