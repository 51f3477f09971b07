//! Integration tests for `zonoplan::core::zonotope::Zonotope` (thesis §5.1.1).
//!
//! Z = (G, c) = {G ξ + c : ‖ξ‖_∞ ≤ 1} (5.1); affine map (5.5); Minkowski sum (5.6).
//! The support function, interval hull and point containment are checked against the
//! vertex candidates G ξ + c, ξ ∈ {−1, 1}^m (a zonotope is the convex hull of them).

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::core::zonotope::{Zonotope, ZonotopeError};

use crate::support::sample::{dv, random_direction, random_zonotope};

/// max over the vertex candidates of d·p: the support function by enumeration.
fn support_by_enumeration(z: &Zonotope, d: &DVector<f64>) -> f64 {
    z.vertex_candidates()
        .iter()
        .map(|p| d.dot(p))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The vertex candidate attaining the support in direction d (a boundary point).
fn support_point(z: &Zonotope, d: &DVector<f64>) -> DVector<f64> {
    z.vertex_candidates()
        .into_iter()
        .max_by(|a, b| d.dot(a).total_cmp(&d.dot(b)))
        .unwrap()
}

// ---------------------------------------------------------------------------------------
// Construction
// ---------------------------------------------------------------------------------------

#[test]
fn new_rejects_mismatched_dimensions() {
    let err = Zonotope::new(dv(&[0.0, 0.0]), DMatrix::zeros(3, 2)).unwrap_err();
    assert_eq!(err, ZonotopeError::DimensionMismatch { rows: 3, dim: 2 });
}

#[test]
fn accessors_point_and_axis_box() {
    let p = Zonotope::point(dv(&[1.0, 2.0, 3.0]));
    assert_eq!(p.dim(), 3);
    assert_eq!(p.num_generators(), 0);
    assert_eq!(p.center(), &dv(&[1.0, 2.0, 3.0]));

    let b = Zonotope::axis_box(dv(&[1.0, -1.0]), &dv(&[0.5, 2.0]));
    assert_eq!(b.num_generators(), 2);
    assert_eq!(
        b.generators(),
        &DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 2.0])
    );
    let (lo, hi) = b.interval_hull();
    assert_eq!(lo, dv(&[0.5, -3.0]));
    assert_eq!(hi, dv(&[1.5, 1.0]));
}

// ---------------------------------------------------------------------------------------
// (5.5) affine map and (5.6) Minkowski sum against hand-computed values
// ---------------------------------------------------------------------------------------

#[test]
fn affine_map_matches_hand_computation_eq_5_5() {
    // Z ⊂ R², G = [[1, 2], [0, −1]], c = [1, 1].
    let z = Zonotope::new(
        dv(&[1.0, 1.0]),
        DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 0.0, -1.0]),
    )
    .unwrap();
    // R ∈ R^{3×2} (k ≠ n), t ∈ R³.
    let r = DMatrix::from_row_slice(3, 2, &[0.0, 1.0, 1.0, 1.0, 2.0, 0.0]);
    let t = dv(&[1.0, 2.0, 3.0]);
    let w = z.affine_map(&r, &t);
    // R G = [[0, −1], [1, 1], [2, 4]]; R c + t = [1, 2, 2] + [1, 2, 3] = [2, 4, 5].
    assert_eq!(w.dim(), 3);
    assert_eq!(
        w.generators(),
        &DMatrix::from_row_slice(3, 2, &[0.0, -1.0, 1.0, 1.0, 2.0, 4.0])
    );
    assert_eq!(w.center(), &dv(&[2.0, 4.0, 5.0]));

    // (5.5) with t = 0 and the pure translation Z + t.
    let l = z.linear_map(&r);
    assert_eq!(l.generators(), w.generators());
    assert_eq!(l.center(), &dv(&[1.0, 2.0, 2.0]));
    let s = z.translate(&dv(&[-1.0, 0.5]));
    assert_eq!(s.generators(), z.generators());
    assert_eq!(s.center(), &dv(&[0.0, 1.5]));
}

#[test]
fn affine_map_maps_every_point_eq_5_2() {
    // (5.2): R Z + t = {R z + t}; the point with coefficients ξ maps to the point with the
    // same ξ of (5.5).
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..50 {
        let z = random_zonotope(&mut rng, 3, 4);
        let r = DMatrix::from_fn(2, 3, |_, _| rng.random_range(-2.0..2.0));
        let t = DVector::from_fn(2, |_, _| rng.random_range(-2.0..2.0));
        let w = z.affine_map(&r, &t);
        let xi = DVector::from_fn(4, |_, _| rng.random_range(-1.0..1.0));
        let expected = &r * z.point_at(&xi) + &t;
        assert!((w.point_at(&xi) - expected).amax() < 1e-12);
    }
}

#[test]
fn minkowski_sum_matches_hand_computation_eq_5_6() {
    let z = Zonotope::new(
        dv(&[1.0, 2.0]),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.5, -1.0]),
    )
    .unwrap();
    let w = Zonotope::new(
        dv(&[-3.0, 0.25]),
        DMatrix::from_row_slice(2, 3, &[2.0, 0.0, 1.0, 0.0, 3.0, -1.0]),
    )
    .unwrap();
    let s = z.minkowski_sum(&w);
    // ([G_Z G_W], c_Z + c_W).
    assert_eq!(s.num_generators(), 5);
    assert_eq!(
        s.generators(),
        &DMatrix::from_row_slice(2, 5, &[1.0, 0.0, 2.0, 0.0, 1.0, 0.5, -1.0, 0.0, 3.0, -1.0])
    );
    assert_eq!(s.center(), &dv(&[-2.0, 2.25]));
    // With a point (no generators) the sum is a translation.
    let p = Zonotope::point(dv(&[1.0, 1.0]));
    let sp = z.minkowski_sum(&p);
    assert_eq!(sp.generators(), z.generators());
    assert_eq!(sp.center(), &dv(&[2.0, 3.0]));
}

#[test]
fn minkowski_sum_support_is_additive() {
    // h_{Z⊕W}(d) = h_Z(d) + h_W(d), a consequence of (5.3)/(5.6).
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for _ in 0..100 {
        let z = random_zonotope(&mut rng, 3, 3);
        let w = random_zonotope(&mut rng, 3, 2);
        let d = random_direction(&mut rng, 3);
        let s = z.minkowski_sum(&w);
        assert!((s.support(&d) - z.support(&d) - w.support(&d)).abs() < 1e-12);
    }
}

#[test]
#[should_panic(expected = "different dimensions")]
fn minkowski_sum_of_different_dimensions_panics() {
    let z = Zonotope::point(dv(&[0.0, 0.0]));
    let w = Zonotope::point(dv(&[0.0, 0.0, 0.0]));
    let _ = z.minkowski_sum(&w);
}

// ---------------------------------------------------------------------------------------
// Support function and interval hull
// ---------------------------------------------------------------------------------------

#[test]
fn support_equals_maximum_over_vertex_candidates() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for n in [2, 3] {
        for m in [1, 2, 3, 5, 8, 12] {
            for _ in 0..10 {
                let z = random_zonotope(&mut rng, n, m);
                for _ in 0..20 {
                    let d = random_direction(&mut rng, n);
                    let exact = z.support(&d);
                    let enumerated = support_by_enumeration(&z, &d);
                    assert!(
                        (exact - enumerated).abs() <= 1e-12,
                        "n={n} m={m}: support {exact} vs enumeration {enumerated}"
                    );
                }
            }
        }
    }
}

#[test]
fn support_of_a_point_and_positive_homogeneity() {
    let p = Zonotope::point(dv(&[1.0, -2.0]));
    assert_eq!(p.support(&dv(&[3.0, 1.0])), 1.0);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let z = random_zonotope(&mut rng, 3, 4);
    let d = random_direction(&mut rng, 3);
    assert!((z.support(&(2.5 * &d)) - 2.5 * z.support(&d)).abs() < 1e-12);
}

#[test]
fn interval_hull_equals_per_axis_support() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for n in [2, 3] {
        for m in [0, 1, 2, 4, 7] {
            for _ in 0..20 {
                let z = random_zonotope(&mut rng, n, m);
                let (lo, hi) = z.interval_hull();
                let r = z.radius();
                for i in 0..n {
                    let mut e = DVector::zeros(n);
                    e[i] = 1.0;
                    // upper_i = h_Z(e_i), lower_i = −h_Z(−e_i).
                    assert!((hi[i] - z.support(&e)).abs() <= 1e-12);
                    assert!((lo[i] + z.support(&-&e)).abs() <= 1e-12);
                    assert!((hi[i] - z.center()[i] - r[i]).abs() <= 1e-12);
                    if m > 0 {
                        let vmax = support_by_enumeration(&z, &e);
                        let vmin = -support_by_enumeration(&z, &-&e);
                        assert!((hi[i] - vmax).abs() <= 1e-12);
                        assert!((lo[i] - vmin).abs() <= 1e-12);
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Point containment (the LP of `containment_norm`)
// ---------------------------------------------------------------------------------------

#[test]
fn centre_is_inside() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for (n, m) in [(2, 1), (2, 3), (3, 3), (3, 6)] {
        let z = random_zonotope(&mut rng, n, m);
        let nu = z.containment_norm(z.center()).unwrap();
        assert!(nu.abs() <= 1e-7, "centre norm {nu}");
        assert!(z.contains(z.center(), 1e-9).unwrap());
    }
}

#[test]
fn every_vertex_candidate_is_inside() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for (n, m) in [(2, 2), (2, 5), (3, 3), (3, 6)] {
        let z = random_zonotope(&mut rng, n, m);
        for p in z.vertex_candidates() {
            let nu = z.containment_norm(&p).unwrap();
            assert!(nu <= 1.0 + 1e-7, "n={n} m={m}: vertex candidate norm {nu}");
            assert!(z.contains(&p, 1e-7).unwrap());
        }
    }
}

#[test]
fn containment_norm_is_the_gauge_along_rays_through_boundary_points() {
    // A support point q of direction d lies on the boundary, so the gauge of
    // c + t (q − c) is exactly t.
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for (n, m) in [(2, 3), (3, 4), (3, 7)] {
        let z = random_zonotope(&mut rng, n, m);
        for _ in 0..10 {
            let d = random_direction(&mut rng, n);
            let q = support_point(&z, &d);
            for t in [0.25, 0.9, 1.0, 1.05, 2.0] {
                let p = z.center() + t * (&q - z.center());
                let nu = z.containment_norm(&p).unwrap();
                assert!((nu - t).abs() <= 1e-7 * t.max(1.0), "t={t}: norm {nu}");
            }
        }
    }
}

#[test]
fn points_pushed_outside_along_a_support_direction_are_outside() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (n, m) in [(2, 2), (2, 5), (3, 3), (3, 6)] {
        let z = random_zonotope(&mut rng, n, m);
        for _ in 0..20 {
            let d = random_direction(&mut rng, n);
            let dhat = &d / d.norm();
            let q = support_point(&z, &dhat);
            let delta = 1e-3;
            let p = &q + delta * &dhat;
            // d̂·(p − c) = Σ|d̂·g| + δ and d̂·G ξ ≤ ‖ξ‖_∞ Σ|d̂·g|, so the norm is at
            // least 1 + δ / Σ|d̂·g|.
            let spread: f64 = (dhat.transpose() * z.generators()).abs().sum();
            let lower = 1.0 + delta / spread;
            let nu = z.containment_norm(&p).unwrap();
            assert!(nu >= lower - 1e-7, "norm {nu} below the bound {lower}");
            assert!(!z.contains(&p, 1e-7).unwrap());
        }
    }
}

#[test]
fn points_outside_the_range_of_a_rank_deficient_g_are_outside() {
    // Generators spanning only the plane z = 0 in R³ (three of them: rank 2).
    let z = Zonotope::new(
        dv(&[1.0, 2.0, 3.0]),
        DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0]),
    )
    .unwrap();
    let off_plane = dv(&[1.0, 2.0, 3.0 + 1e-3]);
    let nu = z.containment_norm(&off_plane).unwrap();
    assert!(nu == f64::INFINITY, "expected +inf, got {nu}");
    assert!(!z.contains(&off_plane, 1e-7).unwrap());
    // A point in the plane and inside is still inside.
    let in_plane = dv(&[1.5, 2.5, 3.0]);
    let nu_in = z.containment_norm(&in_plane).unwrap();
    assert!(nu_in <= 0.5 + 1e-7, "in-plane norm {nu_in}");
    assert!(z.contains(&in_plane, 1e-7).unwrap());

    // A segment in R² (one generator, rank 1).
    let seg = Zonotope::new(
        dv(&[0.0, 0.0]),
        DMatrix::from_column_slice(2, 1, &[1.0, 1.0]),
    )
    .unwrap();
    assert_eq!(
        seg.containment_norm(&dv(&[0.5, -0.5])).unwrap(),
        f64::INFINITY
    );
    assert!((seg.containment_norm(&dv(&[0.5, 0.5])).unwrap() - 0.5).abs() < 1e-7);

    // A point (no generators): only the point itself is inside.
    let p = Zonotope::point(dv(&[1.0, 1.0]));
    assert_eq!(p.containment_norm(&dv(&[1.0, 1.0])).unwrap(), 0.0);
    assert_eq!(p.containment_norm(&dv(&[1.0, 1.1])).unwrap(), f64::INFINITY);
    assert!(!p.contains(&dv(&[1.0, 1.1]), 1e-7).unwrap());
}

#[test]
fn containment_rejects_a_point_of_the_wrong_dimension() {
    let z = Zonotope::axis_box(dv(&[0.0, 0.0]), &dv(&[1.0, 1.0]));
    assert!(matches!(
        z.containment_norm(&dv(&[0.0, 0.0, 0.0])),
        Err(ZonotopeError::DimensionMismatch { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// Girard's order reduction
// ---------------------------------------------------------------------------------------

#[test]
fn reduce_girard_respects_the_generator_budget() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for n in [2, 3] {
        for m in [1, 3, 6, 10, 20] {
            let z = random_zonotope(&mut rng, n, m);
            for max in n..=(m + 2) {
                let r = z.reduce_girard(max);
                assert!(
                    r.num_generators() <= max,
                    "n={n} m={m}: asked for {max}, got {}",
                    r.num_generators()
                );
                assert_eq!(r.center(), z.center());
                if m <= max {
                    assert_eq!(&r, &z, "no reduction needed: the set is unchanged");
                }
            }
        }
    }
}

#[test]
fn reduce_girard_below_the_dimension_keeps_the_set() {
    // Documented behaviour: fewer than n generators cannot hold a full-dimensional set.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let z = random_zonotope(&mut rng, 3, 6);
    assert_eq!(z.reduce_girard(2), z);
}

#[test]
fn reduce_girard_contains_the_original() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    for (n, m, max) in [(2, 6, 2), (2, 8, 4), (3, 7, 3), (3, 9, 5), (3, 10, 4)] {
        for _ in 0..2 {
            let z = random_zonotope(&mut rng, n, m);
            let r = z.reduce_girard(max);
            assert!(r.num_generators() <= max);
            // LP containment of every vertex candidate of the original: Z is their convex
            // hull and the reduced set is convex, so this proves Z ⊆ reduced.
            for p in z.vertex_candidates() {
                let nu = r.containment_norm(&p).unwrap();
                assert!(
                    nu <= 1.0 + 1e-7,
                    "n={n} m={m} max={max}: vertex of the original has norm {nu}"
                );
            }
            // The support of the reduced set dominates the original's.
            for _ in 0..200 {
                let d = random_direction(&mut rng, n);
                let (hr, hz) = (r.support(&d), z.support(&d));
                assert!(hr >= hz - 1e-12, "support {hr} < original {hz}");
            }
        }
    }
}
