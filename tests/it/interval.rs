//! Integration tests for `zonoplan::core::interval`: the exact maxima of |cos θ|, |sin θ|,
//! |v cos θ| and |v sin θ| over intervals, which give the element-wise maxima of the
//! Hessians J_1 (5.55) and J_2 (5.56) used in the Lagrange remainder (5.51).
//!
//! Each exact value is compared with dense sampling (100,001 points): it must be at least
//! every sample (up to 1e-15, the rounding of cos/sin) and within 1e-9 of the best sample.
//! Interval widths are kept ≤ 8 so that a 100,001-point grid (spacing ≤ 8e-5) misses an
//! interior peak of |cos| by at most 1 − cos(4e-5) ≈ 8e-10.

use std::f64::consts::{FRAC_PI_2, PI};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::core::interval::{
    max_abs_cos, max_abs_cos_sin, max_abs_sin, max_abs_v_cos, max_abs_v_sin, Interval,
};

const SAMPLES: usize = 100_001;
const ABOVE_TOL: f64 = 1e-15;
const NEAR_TOL: f64 = 1e-9;

/// SAMPLES points from lo to hi inclusive (clamped so rounding never leaves the interval).
fn grid(iv: &Interval, n: usize) -> impl Iterator<Item = f64> + '_ {
    let step = iv.width() / (n - 1) as f64;
    (0..n).map(move |i| {
        if i == n - 1 {
            iv.hi
        } else {
            (iv.lo + i as f64 * step).clamp(iv.lo, iv.hi)
        }
    })
}

/// The θ intervals under test: random ones of all kinds plus hand-picked edge cases.
fn theta_intervals() -> Vec<Interval> {
    let mut out = Vec::new();
    // Around multiples of π/2 (the critical points of |sin| and |cos|), positive and
    // negative: containing one, ending exactly at one, stopping just short of one.
    for k in -6i32..=6 {
        let p = k as f64 * FRAC_PI_2;
        for (a, b) in [
            (-0.1, 0.1),
            (0.0, 0.3),
            (-0.3, 0.0),
            (-0.3, -1e-7),
            (1e-7, 0.3),
            (-1e-12, 1e-12),
            (-2.0, 1.5),
        ] {
            out.push(Interval::new(p + a, p + b));
        }
        // Degenerate (point) intervals at and next to the critical point.
        out.push(Interval::point(p));
        out.push(Interval::point(p + 1e-9));
    }
    // Wider than π and than 2π.
    out.push(Interval::new(-0.2, PI + 0.05));
    out.push(Interval::new(-7.5, -0.3));
    out.push(Interval::new(1.0, 1.0 + 2.0 * PI + 0.1));
    out.push(Interval::new(-4.0, 4.0));
    // Just under π wide (the `width ≥ π` shortcut must not be needed).
    out.push(Interval::new(0.1, 0.1 + PI - 1e-6));
    out.push(Interval::new(-FRAC_PI_2 + 1e-3, FRAC_PI_2 - 1e-3));
    // Random intervals: centres in [−10, 10], widths log-uniform in [1e-8, 8] and exactly 0.
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for i in 0..200 {
        let c = rng.random_range(-10.0..10.0);
        let w = if i % 20 == 0 {
            0.0
        } else {
            10f64.powf(rng.random_range(-8.0..0.9))
        };
        out.push(Interval::new(c - 0.5 * w, c + 0.5 * w));
    }
    out
}

/// max and min-check of an exact value against the samples of |g(θ)|.
fn check_against_samples(name: &str, iv: &Interval, exact: f64, g: impl Fn(f64) -> f64) {
    let mut best = f64::NEG_INFINITY;
    for t in grid(iv, SAMPLES) {
        let s = g(t).abs();
        assert!(
            exact >= s - ABOVE_TOL,
            "{name} on [{}, {}]: exact {exact} < sample {s} at {t}",
            iv.lo,
            iv.hi
        );
        best = best.max(s);
    }
    assert!(
        exact - best <= NEAR_TOL,
        "{name} on [{}, {}]: exact {exact} exceeds the best sample {best} by {:e}",
        iv.lo,
        iv.hi,
        exact - best
    );
}

#[test]
fn max_abs_cos_matches_dense_sampling() {
    for iv in theta_intervals() {
        check_against_samples("max|cos|", &iv, max_abs_cos(&iv), f64::cos);
    }
}

#[test]
fn max_abs_sin_matches_dense_sampling() {
    for iv in theta_intervals() {
        check_against_samples("max|sin|", &iv, max_abs_sin(&iv), f64::sin);
    }
}

/// The pair from shared sine-cosine calls is the two maxima apart, bit for bit: the `tight`
/// remainder takes the pair, and its bounds must not move by a rounding.
#[test]
fn cos_sin_pair_is_the_two_maxima_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut intervals = theta_intervals();
    for _ in 0..20_000 {
        let lo: f64 = rng.random_range(-20.0..20.0);
        let width = [0.0, 1e-9, 1e-3, 0.3, 2.0, 4.0][rng.random_range(0..6)];
        intervals.push(Interval::new(lo, lo + width * rng.random::<f64>()));
    }
    for iv in intervals {
        let (c, s) = max_abs_cos_sin(&iv);
        assert_eq!(c.to_bits(), max_abs_cos(&iv).to_bits(), "{iv:?}");
        assert_eq!(s.to_bits(), max_abs_sin(&iv).to_bits(), "{iv:?}");
    }
}

#[test]
fn point_intervals_give_the_function_value() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..1000 {
        let t = rng.random_range(-20.0..20.0);
        let iv = Interval::point(t);
        assert!((max_abs_cos(&iv) - t.cos().abs()).abs() <= ABOVE_TOL);
        assert!((max_abs_sin(&iv) - t.sin().abs()).abs() <= ABOVE_TOL);
    }
    // Exactly at the (floating-point) critical points the maximum is 1.
    for k in -5i32..=5 {
        assert_eq!(max_abs_cos(&Interval::point(k as f64 * PI)), 1.0);
        assert_eq!(
            max_abs_sin(&Interval::point(FRAC_PI_2 + k as f64 * PI)),
            1.0
        );
    }
}

#[test]
fn intervals_containing_a_critical_point_give_one() {
    for k in -8i32..=8 {
        let c = k as f64 * PI;
        assert_eq!(
            max_abs_cos(&Interval::new(c - 1e-10, c + 1e-10)),
            1.0,
            "k={k}"
        );
        let s = FRAC_PI_2 + k as f64 * PI;
        assert_eq!(
            max_abs_sin(&Interval::new(s - 1e-10, s + 1e-10)),
            1.0,
            "k={k}"
        );
    }
    // Anything at least π wide contains a critical point of both.
    let iv = Interval::new(0.3, 0.3 + PI);
    assert_eq!(max_abs_cos(&iv), 1.0);
    assert_eq!(max_abs_sin(&iv), 1.0);
    // And an interval between critical points does not reach 1.
    let iv = Interval::new(0.2, 1.3);
    assert!(max_abs_cos(&iv) < 1.0 && max_abs_sin(&iv) < 1.0);
    assert!((max_abs_cos(&iv) - 0.2f64.cos()).abs() < 1e-16);
    assert!((max_abs_sin(&iv) - 1.3f64.sin()).abs() < 1e-16);
}

/// v intervals: positive, negative, straddling 0, degenerate.
fn v_intervals() -> Vec<Interval> {
    let mut out = vec![
        Interval::new(0.0, 1.0),
        Interval::new(0.05, 1.05),
        Interval::new(-2.0, -0.5),
        Interval::new(-0.3, 1.2),
        Interval::new(-1.7, 0.4),
        Interval::point(0.0),
        Interval::point(0.7),
        Interval::point(-1.3),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(43);
    for _ in 0..10 {
        let a: f64 = rng.random_range(-3.0..3.0);
        let b: f64 = rng.random_range(-3.0..3.0);
        out.push(Interval::new(a.min(b), a.max(b)));
    }
    out
}

/// Checks max |v g(θ)| over V × Θ against samples. The θ grid is dense (100,001 points);
/// v is sampled on 101 points including the endpoints. The sampled maximum of the product
/// of the non-negative factors |v| and |g(θ)| is the product of the sampled maxima, which
/// is what is computed (without it the 10^7-point products would be too slow); a coarse
/// literal 2-D grid checks the upper-bound property directly.
fn check_product(name: &str, v: &Interval, th: &Interval, exact: f64, g: impl Fn(f64) -> f64) {
    let best_v = grid(v, 101).map(f64::abs).fold(0.0, f64::max);
    let mut best_g = 0.0f64;
    for t in grid(th, SAMPLES) {
        let s = g(t).abs();
        best_g = best_g.max(s);
    }
    let best = best_v * best_g;
    let scale = v.mag().max(1.0);
    assert!(
        exact >= best - ABOVE_TOL * scale,
        "{name}: V=[{}, {}] Θ=[{}, {}]: exact {exact} < sample {best}",
        v.lo,
        v.hi,
        th.lo,
        th.hi
    );
    assert!(
        exact - best <= NEAR_TOL * scale,
        "{name}: V=[{}, {}] Θ=[{}, {}]: exact {exact} vs best sample {best}",
        v.lo,
        v.hi,
        th.lo,
        th.hi
    );
    for vi in grid(v, 21) {
        for t in grid(th, 1001) {
            let s = (vi * g(t)).abs();
            assert!(exact >= s - ABOVE_TOL * scale, "{name}: {exact} < {s}");
        }
    }
}

#[test]
fn max_abs_v_cos_and_v_sin_match_sampling() {
    let thetas = theta_intervals();
    let vs = v_intervals();
    // Every v interval against a spread of θ intervals (every 7th, to bound the time).
    for (i, th) in thetas.iter().enumerate().filter(|(i, _)| i % 7 == 0) {
        let v = &vs[i % vs.len()];
        check_product("max|v cos|", v, th, max_abs_v_cos(v, th), f64::cos);
        check_product("max|v sin|", v, th, max_abs_v_sin(v, th), f64::sin);
    }
    for v in &vs {
        let th = Interval::new(1.0, 1.4);
        check_product("max|v cos|", v, &th, max_abs_v_cos(v, &th), f64::cos);
        check_product("max|v sin|", v, &th, max_abs_v_sin(v, &th), f64::sin);
    }
}

#[test]
fn v_products_are_zero_for_zero_speed() {
    let v = Interval::point(0.0);
    let th = Interval::new(-1.0, 2.0);
    assert_eq!(max_abs_v_cos(&v, &th), 0.0);
    assert_eq!(max_abs_v_sin(&v, &th), 0.0);
}

#[test]
fn interval_helpers() {
    let a = Interval::new(-1.0, 2.0);
    let b = Interval::centered(3.0, 0.5);
    assert_eq!(b, Interval::new(2.5, 3.5));
    assert_eq!(a.hull(&b), Interval::new(-1.0, 3.5));
    assert_eq!(a.add(&b), Interval::new(1.5, 5.5));
    assert_eq!(a.shift(-1.0), Interval::new(-2.0, 1.0));
    assert_eq!(a.mag(), 2.0);
    assert_eq!(Interval::new(-3.0, 1.0).mag(), 3.0);
    assert_eq!(a.max_distance_from(0.5), 1.5);
    assert_eq!(a.max_distance_from(-2.0), 4.0);
    assert!(a.contains(-1.0) && a.contains(2.0) && !a.contains(2.0001));
    assert_eq!(a.width(), 3.0);
}

#[test]
#[should_panic(expected = "empty")]
fn reversed_interval_panics() {
    let _ = Interval::new(1.0, 0.0);
}
