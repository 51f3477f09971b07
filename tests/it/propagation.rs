//! Integration tests for `zonoplan::core::propagation`, the §5.2 CCG set propagation
//! algorithm (5.19)–(5.32), against the exact unicycle `core::unicycle::flow`.
//!
//! - Figure 5.4 (disc of radius 0.05 at the origin, θ ∈ [π/5 − π/10, π/5 + π/10],
//!   u = (1 m/s, π/4 rad/s), h = 0.5 s): 120,000 exact end positions (a quarter of the
//!   initial positions on the disc's boundary, a quarter of the headings at each end of
//!   the interval) lie in T's outer polygon (K = 256), 300 of them also by the CCG's own
//!   membership program, for both models.
//! - Figure 5.5 (ω ∈ [−π/8, π/8], h = 0.05, 20 steps): 100,000 trajectories, half with one
//!   ω each, half with ω drawn per step, lie in the envelope funnel at every step.
//! - The model-error set L of the thesis model against the observed error (bound and
//!   tightness), and negative controls: S alone, and S with the thesis's nominal-heading L,
//!   miss exact end positions. p_1, p_2, p_n, r against (5.20)/(5.21), (5.19)'s B u, the
//!   exact flow and finite differences; the (5.28) CCG and T's polygon against the closed-
//!   form support functions and the CCG's conic support.
//! - The per-ω sets contain their own ω's samples, and (negative control) the sampled sets
//!   together miss ω between the samples, which the envelope covers.
//! - Degenerate and bad inputs; the exact model's conservatism (area ratio ≤ 1.02).
//!
//! Points are checked against outer polygons with an absolute tolerance of 1e-10 m: the
//! polygons' support values are exact sums inflated by 1e-9 (relative), and samples taken on
//! the boundary of the true set lie on the boundary of T for the exact model (the closest
//! come within about 2e-9 m of the polygon's edges, so the check is not vacuous). Every seed
//! is fixed.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_8, PI};

use nalgebra::{DVector, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::core::ccg::{convex_hull, polygon_area, Ccg};
use zonoplan::core::propagation::{
    compose, displacement, envelope_geometry, funnel, polygon_contains, propagate,
    thesis_model_error_norm, travelled_distance, AngularVelocity, CircleSegment, ErrorSet, Model,
    Motion, PropagatedSet, PropagationError, PropagationRequest,
};
use zonoplan::core::unicycle::{discretize, flow};

use crate::support::sample::biased;

/// Absolute tolerance of the polygon checks (m).
const POLY_TOL: f64 = 1e-10;
/// Tolerance handed to `Ccg::contains`.
const CONTAINS_TOL: f64 = 1e-7;
const MODELS: [Model; 2] = [Model::Exact, Model::Thesis];

const FIG_RADIUS: f64 = 0.05;
const FIG_HEADING: f64 = PI / 5.0;
const FIG_DEVIATION: f64 = PI / 10.0;

fn disc(radius: f64) -> Ccg {
    Ccg::ball(DVector::zeros(2), radius)
}

fn request(model: Model, omega: AngularVelocity, step: f64) -> PropagationRequest {
    PropagationRequest {
        position_set: disc(FIG_RADIUS),
        heading_nominal: FIG_HEADING,
        heading_deviation: FIG_DEVIATION,
        speed: 1.0,
        angular_velocity: omega,
        step,
        model,
        directions: 256,
    }
}

/// The Figure 5.4 request.
fn fig54(model: Model) -> PropagationRequest {
    request(model, AngularVelocity::Value(FRAC_PI_4), 0.5)
}

/// The Figure 5.5 request (three ω samples as the thesis suggests).
fn fig55(model: Model) -> PropagationRequest {
    request(
        model,
        AngularVelocity::Interval {
            min: -FRAC_PI_8,
            max: FRAC_PI_8,
            samples: 3,
        },
        0.05,
    )
}

/// A point of the disc of radius r at the origin; on its boundary with probability 1/4.
fn sample_disc(rng: &mut ChaCha8Rng, r: f64) -> [f64; 2] {
    let angle = rng.random_range(0.0..2.0 * PI);
    let rho = if rng.random_range(0..4) == 0 {
        r
    } else {
        r * rng.random::<f64>().sqrt()
    };
    [rho * angle.cos(), rho * angle.sin()]
}

/// The exact end position from position p and heading θ under (v, ω) for h.
fn exact_end(p: [f64; 2], theta: f64, v: f64, omega: f64, h: f64) -> Vector3<f64> {
    flow(&Vector3::new(p[0], p[1], theta), &Vector2::new(v, omega), h)
}

/// How far p lies outside the convex polygon (m); ≤ 0 inside.
fn polygon_excess(polygon: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = polygon.len();
    (0..n)
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            -(ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / ex.hypot(ey)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

fn dv(p: [f64; 2]) -> DVector<f64> {
    DVector::from_column_slice(&p)
}

fn unit(angle: f64) -> [f64; 2] {
    [angle.cos(), angle.sin()]
}

/// Samples from the request's initial disc and heading interval, propagated exactly with
/// ω drawn from [lo, hi]; every one must lie in `set` (polygon), and `lp_checks` of them
/// (the first ones, which include boundary samples) in the CCG itself.
fn check_one_step(
    req: &PropagationRequest,
    set: &PropagatedSet,
    (lo, hi): (f64, f64),
    samples: usize,
    lp_checks: usize,
    seed: u64,
) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (tn, d) = (req.heading_nominal, req.heading_deviation);
    let mut worst = f64::NEG_INFINITY;
    for i in 0..samples {
        let p = sample_disc(&mut rng, FIG_RADIUS);
        let theta = biased(tn - d, tn + d, &mut rng);
        let omega = if lo == hi {
            lo
        } else {
            biased(lo, hi, &mut rng)
        };
        let end = exact_end(p, theta, req.speed, omega, req.step);
        let q = [end[0], end[1]];
        worst = worst.max(polygon_excess(&set.polygon, q));
        assert!(
            polygon_contains(&set.polygon, q, POLY_TOL),
            "sample {i} (p {p:?}, θ {theta}, ω {omega}) → {q:?} is outside T's polygon by {}",
            polygon_excess(&set.polygon, q)
        );
        if i < lp_checks {
            assert!(
                set.set.contains(&dv(q), CONTAINS_TOL).unwrap(),
                "sample {i} → {q:?} is outside the CCG T"
            );
        }
        // The heading after the step lies in the reported interval.
        let (hn, hd) = set.heading;
        assert!((end[2] - hn).abs() <= hd + 1e-12, "heading {}", end[2]);
        // The bounding box too.
        let (bl, bh) = set.bounding_box;
        for k in 0..2 {
            assert!(q[k] >= bl[k] - POLY_TOL && q[k] <= bh[k] + POLY_TOL);
        }
    }
    worst
}

// ---------------------------------------------------------------------------------------
// Figure 5.4 and Figure 5.5: Monte-Carlo soundness
// ---------------------------------------------------------------------------------------

#[test]
fn fig54_contains_exact_samples_both_models() {
    for (k, model) in MODELS.into_iter().enumerate() {
        let req = fig54(model);
        let out = propagate(&req).unwrap();
        assert_eq!(out.sets.len(), 1);
        assert!(out.envelope.is_none());
        let worst = check_one_step(
            &req,
            &out.sets[0],
            (FRAC_PI_4, FRAC_PI_4),
            120_000,
            300,
            k as u64,
        );
        println!("Fig 5.4 {model:?}: worst excursion beyond the polygon {worst:.3e} m");
        // Boundary samples reach the polygon's boundary: the check is not vacuous.
        let tight_to = if model == Model::Exact { 1e-3 } else { 5e-3 };
        assert!(worst > -tight_to, "{model:?}: samples stay {worst} inside");
    }
}

/// Negative controls for L (5.30), at the Figure 5.4 set and headings with ω = π/2: the
/// thesis model's S alone misses most exact end positions, and S ⊕ L with the thesis's own
/// L — the box of |exact − model| at the nominal heading only — misses the one at θ_n + d
/// by 0.33 mm (at ω = π/4 it happens to cover). The sound L of `Motion::model_error` covers all.
#[test]
fn thesis_model_without_sound_error_set_misses_samples() {
    let (v, w, h) = (1.0, FRAC_PI_2, 0.5);
    let (tn, d) = (FIG_HEADING, FIG_DEVIATION);
    let seg = Motion::new(Model::Thesis, tn, d, v, w, h).circle_segment();
    let delta = thesis_model_error_norm(v, w, h);
    assert!(delta > 1e-3, "δ = {delta}");
    let model = displacement(Model::Thesis, tn, v, w, h);
    let exact = exact_end([0.0, 0.0], tn, v, w, h);
    let nominal_l = ErrorSet::Box {
        half_widths: [(exact[0] - model[0]).abs(), (exact[1] - model[1]).abs()],
    };
    let origin = Ccg::point(DVector::zeros(2));
    let thesis_t = compose(&seg, &origin, &nominal_l).unwrap();
    let sound_l = Motion::new(Model::Thesis, tn, d, v, w, h).model_error();
    let sound_t = compose(&seg, &origin, &sound_l).unwrap();
    let n = 200;
    let mut outside_s = 0;
    for i in 0..=n {
        let theta = tn - d + 2.0 * d * i as f64 / n as f64;
        let end = exact_end([0.0, 0.0], theta, v, w, h);
        let q = [end[0], end[1]];
        outside_s += usize::from(!seg.contains(q, 1e-12));
        if i % 10 == 0 {
            assert!(
                sound_t.contains(&dv(q), 1e-9).unwrap(),
                "sound L misses θ = {theta}"
            );
        }
    }
    assert!(
        outside_s > n / 2,
        "only {outside_s} exact displacements outside S"
    );
    // The end position at θ_n + d against S ⊕ nominal L, by the closed-form supports.
    let end = exact_end([0.0, 0.0], tn + d, v, w, h);
    let q = [end[0], end[1]];
    let excess = (0..3600)
        .map(|k| {
            let u = unit(k as f64 * PI / 1800.0);
            u[0] * q[0] + u[1] * q[1] - seg.support(u) - nominal_l.support(u)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    println!(
        "outside S: {outside_s} of {}; θ_n + d beyond S ⊕ nominal L by {excess:.3e} m",
        n + 1
    );
    assert!(excess > 1e-4, "{excess}");
    assert!(!thesis_t.contains(&dv(q), 1e-9).unwrap());
}

#[test]
fn fig55_funnel_contains_exact_trajectories() {
    const STEPS: usize = 20;
    const TRAJECTORIES: usize = 100_000;
    let req = fig55(Model::Exact);
    let sets = funnel(&req, STEPS).unwrap();
    assert_eq!(sets.len(), STEPS);
    let mut rng = ChaCha8Rng::seed_from_u64(55);
    let (lo, hi) = (-FRAC_PI_8, FRAC_PI_8);
    let mut worst = [f64::NEG_INFINITY; STEPS];
    for t in 0..TRAJECTORIES {
        let p = sample_disc(&mut rng, FIG_RADIUS);
        let theta = biased(
            FIG_HEADING - FIG_DEVIATION,
            FIG_HEADING + FIG_DEVIATION,
            &mut rng,
        );
        let mut x = Vector3::new(p[0], p[1], theta);
        let constant = t % 2 == 0;
        let omega0 = biased(lo, hi, &mut rng);
        for (k, set) in sets.iter().enumerate() {
            let omega = if constant {
                omega0
            } else {
                biased(lo, hi, &mut rng)
            };
            x = flow(&x, &Vector2::new(1.0, omega), 0.05);
            let q = [x[0], x[1]];
            worst[k] = worst[k].max(polygon_excess(&set.polygon, q));
            assert!(
                polygon_contains(&set.polygon, q, POLY_TOL),
                "trajectory {t} leaves the funnel at step {k} by {}",
                polygon_excess(&set.polygon, q)
            );
            let (hn, hd) = set.heading;
            assert!((x[2] - hn).abs() <= hd + 1e-12);
        }
    }
    // The CCG itself at the last step, for a few extreme trajectories.
    let last = &sets[STEPS - 1];
    for (theta, omega) in [
        (FIG_HEADING - FIG_DEVIATION, lo),
        (FIG_HEADING + FIG_DEVIATION, hi),
    ] {
        for j in 0..8 {
            let p = [
                FIG_RADIUS * (j as f64 * PI / 4.0).cos(),
                FIG_RADIUS * (j as f64 * PI / 4.0).sin(),
            ];
            let mut x = Vector3::new(p[0], p[1], theta);
            for _ in 0..STEPS {
                x = flow(&x, &Vector2::new(1.0, omega), 0.05);
            }
            assert!(last.set.contains(&dv([x[0], x[1]]), CONTAINS_TOL).unwrap());
        }
    }
    let worst: Vec<String> = worst.iter().map(|w| format!("{w:.2e}")).collect();
    println!("Fig 5.5 funnel: worst excursion per step {worst:?}");
    // The heading interval grows by h(ω_max − ω_min)/2 per step.
    let expected = FIG_DEVIATION + STEPS as f64 * 0.05 * FRAC_PI_8;
    assert!((last.heading.1 - expected).abs() < 1e-12);
}

#[test]
fn fig55_one_step_envelope_contains_samples_both_models() {
    for (k, model) in MODELS.into_iter().enumerate() {
        let req = fig55(model);
        let out = propagate(&req).unwrap();
        assert_eq!(out.sets.len(), 3);
        let env = out.envelope.as_ref().unwrap();
        assert_eq!(env.angular_velocity, [-FRAC_PI_8, FRAC_PI_8]);
        check_one_step(
            &req,
            env,
            (-FRAC_PI_8, FRAC_PI_8),
            50_000,
            100,
            100 + k as u64,
        );
    }
}

// ---------------------------------------------------------------------------------------
// The ω samples and the envelope
// ---------------------------------------------------------------------------------------

#[test]
fn sampled_sets_contain_their_own_omega() {
    for (k, model) in MODELS.into_iter().enumerate() {
        let req = request(
            model,
            AngularVelocity::Interval {
                min: 0.0,
                max: FRAC_PI_2,
                samples: 4,
            },
            0.5,
        );
        let out = propagate(&req).unwrap();
        let omegas: Vec<f64> = out.sets.iter().map(|s| s.angular_velocity[0]).collect();
        assert_eq!(omegas.len(), 4);
        assert_eq!(omegas[0], 0.0);
        assert_eq!(omegas[3], FRAC_PI_2);
        assert!((omegas[1] - PI / 6.0).abs() < 1e-15);
        for (j, set) in out.sets.iter().enumerate() {
            let w = set.angular_velocity[0];
            assert_eq!(set.angular_velocity, [w, w]);
            check_one_step(&req, set, (w, w), 10_000, 20, 10 * k as u64 + j as u64);
        }
        check_one_step(
            &req,
            out.envelope.as_ref().unwrap(),
            (0.0, FRAC_PI_2),
            20_000,
            20,
            99,
        );
    }
}

/// The thesis's sampled sets are not an enclosure for ω between the samples (a tiny
/// position set, a known heading, h ω large): the envelope is.
#[test]
fn sampled_sets_miss_intermediate_omega_but_envelope_does_not() {
    let req = PropagationRequest {
        position_set: disc(1e-3),
        heading_nominal: 0.0,
        heading_deviation: 0.0,
        speed: 1.0,
        angular_velocity: AngularVelocity::Interval {
            min: -2.0,
            max: 2.0,
            samples: 3,
        },
        step: 1.0,
        model: Model::Exact,
        directions: 256,
    };
    let out = propagate(&req).unwrap();
    let all: Vec<[f64; 2]> = out.sets.iter().flat_map(|s| s.polygon.clone()).collect();
    let hull = convex_hull(&all);
    let end = exact_end([0.0, 0.0], 0.0, 1.0, 1.0, 1.0);
    let q = [end[0], end[1]];
    assert!(
        polygon_excess(&hull, q) > 0.05,
        "ω = 1 should be outside the hull of the ω ∈ {{−2, 0, 2}} sets"
    );
    let env = out.envelope.unwrap();
    assert!(polygon_contains(&env.polygon, q, POLY_TOL));
    for i in 0..=400 {
        let w = -2.0 + 4.0 * i as f64 / 400.0;
        let end = exact_end([0.0, 0.0], 0.0, 1.0, w, 1.0);
        assert!(
            polygon_contains(&env.polygon, [end[0], end[1]], POLY_TOL),
            "ω = {w}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Closed forms: (5.20), (5.21), (5.23)–(5.28), the error set (5.30)
// ---------------------------------------------------------------------------------------

/// (5.21) as printed.
fn thesis_point(theta: f64, v: f64, w: f64, h: f64) -> [f64; 2] {
    [
        h * v * (theta.cos() - 0.5 * h * w * theta.sin()),
        h * v * (theta.sin() + 0.5 * h * w * theta.cos()),
    ]
}

fn close(a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) <= tol
}

#[test]
fn points_and_radius_match_the_closed_forms() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..500 {
        let theta = rng.random_range(-4.0..4.0);
        let d = rng.random_range(0.0..1.5);
        let v = rng.random_range(0.0..3.0);
        let w = rng.random_range(-3.0..3.0);
        let h = rng.random_range(0.01..1.0);
        // Thesis model: (5.21), (5.19)'s B u and (5.20).
        let seg = Motion::new(Model::Thesis, theta, d, v, w, h).circle_segment();
        assert!(close(seg.p1(), thesis_point(theta + d, v, w, h), 1e-12));
        assert!(close(seg.p2(), thesis_point(theta - d, v, w, h), 1e-12));
        assert!(close(seg.pn(), thesis_point(theta, v, w, h), 1e-12));
        let b = discretize(&Vector3::new(0.0, 0.0, theta), &Vector2::new(v, w), h).b
            * Vector2::new(v, w);
        assert!(close(seg.pn(), [b[0], b[1]], 1e-12));
        let r = h * v * (1.0 + w * w * h * h / 4.0).sqrt();
        assert!((seg.radius - r).abs() <= 1e-13);
        let pn = thesis_point(theta, v, w, h);
        assert!((pn[0].hypot(pn[1]) - r).abs() <= 1e-13);
        assert!((travelled_distance(Model::Thesis, v, w, h) - r).abs() <= 1e-13);
        // The chord is perpendicular to n and cuts at n·p_1 = n·p_2.
        let chord = [seg.p1()[0] - seg.p2()[0], seg.p1()[1] - seg.p2()[1]];
        assert!((chord[0] * seg.normal[0] + chord[1] * seg.normal[1]).abs() <= 1e-12);
        let np1 = seg.p1()[0] * seg.normal[0] + seg.p1()[1] * seg.normal[1];
        assert!((np1 - seg.chord_offset).abs() <= 1e-12);
        assert!((seg.chord_offset + seg.slack_width - seg.radius).abs() <= 1e-12);
        // Exact model: p's are the exact flow's displacements.
        let seg = Motion::new(Model::Exact, theta, d, v, w, h).circle_segment();
        for (p, th) in [
            (seg.p1(), theta + d),
            (seg.p2(), theta - d),
            (seg.pn(), theta),
        ] {
            let end = exact_end([0.0, 0.0], th, v, w, h);
            assert!(close(p, [end[0], end[1]], 1e-12), "{p:?} vs {end:?}");
            assert!(close(
                displacement(Model::Exact, th, v, w, h),
                [end[0], end[1]],
                1e-12
            ));
        }
        let chord_len = 2.0 * v / w.abs().max(1e-300) * (0.5 * w * h).sin().abs();
        if w.abs() > 1e-6 {
            assert!((seg.radius - chord_len).abs() <= 1e-12);
        }
    }
}

/// The derivative of D(θ) by central differences is R(θ + π/2) e: D really is one vector
/// rotated by θ, and its length does not depend on θ.
#[test]
fn displacement_is_a_rotation_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..200 {
        let theta = rng.random_range(-4.0..4.0);
        let w = rng.random_range(-3.0..3.0);
        let h = rng.random_range(0.01..1.0);
        for model in MODELS {
            let eps = 1e-6;
            let plus = displacement(model, theta + eps, 1.3, w, h);
            let minus = displacement(model, theta - eps, 1.3, w, h);
            let fd = [
                (plus[0] - minus[0]) / (2.0 * eps),
                (plus[1] - minus[1]) / (2.0 * eps),
            ];
            let d = displacement(model, theta, 1.3, w, h);
            assert!(close(fd, [-d[1], d[0]], 1e-8), "{model:?}: {fd:?} vs {d:?}");
            let r = travelled_distance(model, 1.3, w, h);
            assert!((d[0].hypot(d[1]) - r).abs() <= 1e-13);
        }
    }
}

/// The thesis's (5.23)–(5.25) line, where y_n > 0, is the normal form scaled by |p_n|/y_n;
/// where y_n < 0 its slack range s is negative (the reason for the normal form).
#[test]
fn thesis_line_agrees_with_the_normal_form() {
    for theta in [0.3, FRAC_PI_2, 2.5] {
        let seg = Motion::new(Model::Thesis, theta, 0.2, 1.0, FRAC_PI_4, 0.5).circle_segment();
        let (a, b, s) = seg.thesis_line().unwrap();
        let [xn, yn] = seg.pn();
        assert!(yn > 0.0);
        // The line y = a x + b through p_1 and p_2, and p_n on y = a x + b + s.
        for p in [seg.p1(), seg.p2()] {
            assert!((p[1] - a * p[0] - b).abs() < 1e-12);
        }
        assert!((yn - a * xn - b - s).abs() < 1e-12);
        let scale = yn / seg.radius;
        assert!((b * scale - seg.chord_offset).abs() < 1e-12);
        assert!((s * scale - seg.slack_width).abs() < 1e-12);
    }
    let below = Motion::new(Model::Thesis, -1.0, 0.2, 1.0, 0.0, 0.5).circle_segment();
    assert!(below.thesis_line().unwrap().2 < 0.0);
    let along_x = Motion::new(Model::Exact, 0.0, 0.2, 1.0, 0.0, 0.5).circle_segment();
    assert!(along_x.thesis_line().is_none());
}

/// The CCG of (5.28) has the circle segment's support function, and T = S ⊕ Z ⊕ L has
/// h_S + h_Z + h_L (5.29)/(5.31).
#[test]
fn ccg_support_matches_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let cases = [
        (Model::Exact, 0.3, 0.4, 1.0),
        (Model::Thesis, 2.0, 0.05, 2.0),
        (Model::Exact, -1.0, 2.5, 0.7), // chord beyond the centre
        (Model::Exact, 0.0, FRAC_PI_2, 1.0),
    ];
    for (model, theta, d, w) in cases {
        let seg = Motion::new(model, theta, d, 1.2, w, 0.5).circle_segment();
        let s = seg.to_ccg().unwrap();
        let err = Motion::new(model, theta, d, 1.2, w, 0.5).model_error();
        let req = PropagationRequest {
            heading_nominal: theta,
            heading_deviation: d,
            speed: 1.2,
            angular_velocity: AngularVelocity::Value(w),
            model,
            ..fig54(model)
        };
        let t = &propagate(&req).unwrap().sets[0];
        for _ in 0..40 {
            let u = unit(rng.random_range(0.0..2.0 * PI));
            let hs = s.support(&dv(u)).unwrap();
            assert!(
                (hs - seg.support(u)).abs() < 1e-7,
                "{hs} vs {}",
                seg.support(u)
            );
            let ht = t.set.support(&dv(u)).unwrap();
            let expect = seg.support(u) + 0.05 + err.support(u);
            assert!((ht - expect).abs() < 1e-7, "{ht} vs {expect}");
        }
    }
}

/// The outer polygon (built from the summands' support functions, (5.31)) agrees with the
/// CCG T's own conic support: h_poly ≥ h_T (it encloses T) and exceeds it by no more than
/// the K-direction discretisation, r (1/cos(π/K) − 1) ≈ 4e-5 m here. Also for the envelope
/// and a funnel step, where T is a sum of many segments.
#[test]
fn polygon_agrees_with_the_ccg_support() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let funnel_sets = funnel(&fig55(Model::Exact), 5).unwrap();
    let fig54_exact = propagate(&fig54(Model::Exact)).unwrap().sets[0].clone();
    let fig54_thesis = propagate(&fig54(Model::Thesis)).unwrap().sets[0].clone();
    let fig55_env = propagate(&fig55(Model::Thesis)).unwrap().envelope.unwrap();
    for set in [&fig54_exact, &fig54_thesis, &fig55_env, &funnel_sets[4]] {
        for _ in 0..40 {
            let u = unit(rng.random_range(0.0..2.0 * PI));
            let h_poly = set
                .polygon
                .iter()
                .map(|v| u[0] * v[0] + u[1] * v[1])
                .fold(f64::NEG_INFINITY, f64::max);
            let h_t = set.set.support(&dv(u)).unwrap();
            assert!(h_poly >= h_t - 1e-7, "{h_poly} < {h_t}");
            assert!(h_poly <= h_t + 1e-4, "{h_poly} ≫ {h_t}");
        }
        let (lo, hi) = set.set.bounding_box().unwrap();
        for k in 0..2 {
            assert!((set.bounding_box.0[k] - lo[k]).abs() < 1e-7);
            assert!((set.bounding_box.1[k] - hi[k]).abs() < 1e-7);
        }
    }
}

#[test]
fn thesis_error_set_bounds_and_is_tight() {
    let (v, w, h) = (1.0, FRAC_PI_4, 0.5);
    let (lo, hi) = (FIG_HEADING - FIG_DEVIATION, FIG_HEADING + FIG_DEVIATION);
    let err = Motion::new(Model::Thesis, FIG_HEADING, FIG_DEVIATION, v, w, h).model_error();
    let mut max_norm: f64 = 0.0;
    let mut max_abs = [0.0f64; 2];
    for i in 0..=10_000 {
        let theta = lo + (hi - lo) * i as f64 / 10_000.0;
        let model = displacement(Model::Thesis, theta, v, w, h);
        let exact = exact_end([0.0, 0.0], theta, v, w, h);
        let e = [model[0] - exact[0], model[1] - exact[1]];
        max_norm = max_norm.max(e[0].hypot(e[1]));
        max_abs = [max_abs[0].max(e[0].abs()), max_abs[1].max(e[1].abs())];
    }
    let delta = thesis_model_error_norm(v, w, h);
    assert!(max_norm <= delta + 1e-12 && max_norm >= 0.9 * delta);
    assert!(
        (max_norm / delta - 1.0).abs() < 1e-9,
        "δ is exact: {max_norm} vs {delta}"
    );
    match err {
        ErrorSet::Ball { radius } => {
            assert!(max_norm <= radius && max_norm >= 0.9 * radius);
        }
        ErrorSet::Box { half_widths } => {
            for k in 0..2 {
                assert!(max_abs[k] <= half_widths[k] && max_abs[k] >= 0.9 * half_widths[k]);
            }
        }
    }
    // The envelope's L covers the error at every ω of the interval, tightly.
    let (_, env_err) = envelope_geometry(
        Model::Thesis,
        FIG_HEADING,
        FIG_DEVIATION,
        v,
        -FRAC_PI_8,
        FRAC_PI_8,
        0.05,
    );
    let ErrorSet::Ball { radius } = env_err else {
        panic!("the envelope's L is a ball");
    };
    let mut worst: f64 = 0.0;
    for i in 0..=2000 {
        let w = -FRAC_PI_8 + FRAC_PI_4 * i as f64 / 2000.0;
        let theta = lo + (hi - lo) * (i % 7) as f64 / 6.0;
        let model = displacement(Model::Thesis, theta, v, w, 0.05);
        let exact = exact_end([0.0, 0.0], theta, v, w, 0.05);
        worst = worst.max((model[0] - exact[0]).hypot(model[1] - exact[1]));
    }
    assert!(
        worst <= radius && worst >= 0.9 * radius,
        "{worst} vs {radius}"
    );
    // δ grows with |ω| (the monotonicity the envelope relies on), checked on a grid.
    let mut last = 0.0;
    for i in 0..=1000 {
        let a = FRAC_PI_2 * i as f64 / 1000.0;
        let d = thesis_model_error_norm(1.0, 2.0 * a, 1.0);
        assert!(d >= last);
        last = d;
    }
}

#[test]
fn exact_model_error_set_is_rounding_only() {
    let err = Motion::new(Model::Exact, 0.3, 0.2, 1.0, FRAC_PI_4, 0.5).model_error();
    let ErrorSet::Ball { radius } = err else {
        panic!("a ball");
    };
    assert!(radius > 0.0 && radius < 1e-11);
}

// ---------------------------------------------------------------------------------------
// Degenerate and bad inputs
// ---------------------------------------------------------------------------------------

fn with(model: Model, theta: f64, d: f64, v: f64, w: f64) -> PropagationRequest {
    PropagationRequest {
        heading_nominal: theta,
        heading_deviation: d,
        speed: v,
        angular_velocity: AngularVelocity::Value(w),
        ..fig54(model)
    }
}

#[test]
fn degenerate_inputs_stay_sound() {
    let cases = [
        ("d = 0", 0.6, 0.0, 1.0, FRAC_PI_4),
        ("v = 0", 0.6, 0.3, 0.0, FRAC_PI_4),
        ("ω = 0", 0.6, 0.3, 1.0, 0.0),
        ("along x", 0.0, 0.3, 1.0, 0.0),
        ("along −x", PI, 0.3, 1.0, 0.0),
        ("d = π/2 − 1e-9", 0.6, FRAC_PI_2 - 1e-9, 1.0, FRAC_PI_4),
        ("d = π/2", 0.6, FRAC_PI_2, 1.0, FRAC_PI_4),
        ("d = π/2 + 0.1", 0.6, FRAC_PI_2 + 0.1, 1.0, FRAC_PI_4),
        ("d = 3", 0.6, 3.0, 1.0, FRAC_PI_4),
        ("d = 4 (> π)", 0.6, 4.0, 1.0, FRAC_PI_4),
        ("d = 1e-7", 0.6, 1e-7, 1.0, FRAC_PI_4),
        ("full turns", 0.6, 0.3, 1.0, 4.0 * PI),
    ];
    for model in MODELS {
        for (k, (name, theta, d, v, w)) in cases.into_iter().enumerate() {
            let req = with(model, theta, d, v, w);
            let out = propagate(&req).unwrap_or_else(|e| panic!("{name}: {e}"));
            let set = &out.sets[0];
            check_one_step(&req, set, (w, w), 3000, 10, 1000 + k as u64);
            let seg = set.segment;
            match name {
                "d = 0" => assert!(seg.is_point()),
                "v = 0" => {
                    assert!(seg.is_point() && seg.radius == 0.0);
                    // T = Z ⊕ L: the disc, within rounding.
                    let h = set.set.support(&dv([1.0, 0.0])).unwrap();
                    assert!((h - FIG_RADIUS).abs() < 1e-8);
                }
                "d = 4 (> π)" => assert!(seg.is_disc()),
                "full turns" if model == Model::Exact => assert!(seg.radius < 1e-12),
                _ => {}
            }
        }
    }
}

/// With a known heading the exact model's T is the disc Z moved by the one displacement
/// (d = 0): its support is h_Z + n·p_n exactly.
#[test]
fn known_heading_is_a_translation() {
    let req = with(Model::Exact, 0.6, 0.0, 1.0, FRAC_PI_4);
    let set = &propagate(&req).unwrap().sets[0];
    let end = exact_end([0.0, 0.0], 0.6, 1.0, FRAC_PI_4, 0.5);
    for k in 0..16 {
        let u = unit(k as f64 * PI / 8.0);
        let h = set.set.support(&dv(u)).unwrap();
        assert!((h - (u[0] * end[0] + u[1] * end[1] + FIG_RADIUS)).abs() < 1e-8);
    }
}

#[test]
fn bad_inputs_are_errors() {
    let base = fig54(Model::Exact);
    fn field(r: Result<(), PropagationError>) -> String {
        match r {
            Err(PropagationError::Invalid { field, .. }) => field.to_string(),
            Err(e) => panic!("wrong error {e}"),
            Ok(_) => panic!("accepted"),
        }
    }
    // The base request with one edit is refused, naming `want`.
    let rejects = |edit: &dyn Fn(&mut PropagationRequest), want: &str| {
        let mut r = base.clone();
        edit(&mut r);
        assert_eq!(field(propagate(&r).map(|_| ())), want);
    };
    rejects(
        &|r: &mut PropagationRequest| r.heading_nominal = f64::NAN,
        "heading_nominal",
    );
    rejects(
        &|r: &mut PropagationRequest| r.heading_deviation = -0.1,
        "heading_deviation",
    );
    rejects(
        &|r: &mut PropagationRequest| r.heading_deviation = f64::INFINITY,
        "heading_deviation",
    );
    rejects(&|r: &mut PropagationRequest| r.speed = -1.0, "speed");
    rejects(&|r: &mut PropagationRequest| r.step = 0.0, "step");
    rejects(&|r: &mut PropagationRequest| r.step = f64::NAN, "step");
    rejects(
        &|r: &mut PropagationRequest| {
            r.speed = 1e300;
            r.step = 1e300;
        },
        "speed",
    );
    rejects(
        &|r: &mut PropagationRequest| r.angular_velocity = AngularVelocity::Value(f64::NAN),
        "angular_velocity",
    );
    for directions in [0, 2, 4097] {
        rejects(
            &|r: &mut PropagationRequest| r.directions = directions,
            "directions",
        );
    }
    rejects(
        &|r: &mut PropagationRequest| {
            r.angular_velocity = AngularVelocity::Interval {
                min: 1.0,
                max: 0.0,
                samples: 3,
            };
        },
        "angular_velocity",
    );
    for samples in [0, 1, 65] {
        rejects(
            &|r: &mut PropagationRequest| {
                r.angular_velocity = AngularVelocity::Interval {
                    min: 0.0,
                    max: 1.0,
                    samples,
                };
            },
            "angular_velocity.samples",
        );
    }
    rejects(
        &|r: &mut PropagationRequest| {
            r.angular_velocity = AngularVelocity::Interval {
                min: f64::NEG_INFINITY,
                max: 1.0,
                samples: 3,
            };
        },
        "angular_velocity.min",
    );
    rejects(
        &|r: &mut PropagationRequest| r.position_set = Ccg::ball(DVector::zeros(3), 0.1),
        "position_set",
    );
    assert_eq!(field(funnel(&base, 0).map(|_| ())), "steps");
    // An interval of zero width is one value.
    let mut r = base.clone();
    r.angular_velocity = AngularVelocity::Interval {
        min: 0.5,
        max: 0.5,
        samples: 3,
    };
    let out = propagate(&r).unwrap();
    assert_eq!(out.sets.len(), 1);
    assert!(out.envelope.is_none());
}

// ---------------------------------------------------------------------------------------
// Conservatism of the exact model
// ---------------------------------------------------------------------------------------

/// Boundary samples of the Figure 5.4 reachable set: the disc's boundary (720 points)
/// moved by the exact displacement at 361 headings including both ends. The convex hull
/// of the reachable set is Z ⊕ hull(arc), and these points reach its boundary in every
/// direction to within r(1 − cos(π/720)) ≈ 5e-7 m.
fn fig54_boundary_hull() -> Vec<[f64; 2]> {
    let (lo, hi) = (FIG_HEADING - FIG_DEVIATION, FIG_HEADING + FIG_DEVIATION);
    let mut points = Vec::with_capacity(720 * 361);
    for j in 0..=360 {
        let theta = lo + (hi - lo) * j as f64 / 360.0;
        for i in 0..720 {
            let a = 2.0 * PI * i as f64 / 720.0;
            let end = exact_end(
                [FIG_RADIUS * a.cos(), FIG_RADIUS * a.sin()],
                theta,
                1.0,
                FRAC_PI_4,
                0.5,
            );
            points.push([end[0], end[1]]);
        }
    }
    convex_hull(&points)
}

#[test]
fn exact_model_is_within_two_percent_of_the_reachable_hull() {
    let hull = fig54_boundary_hull();
    let hull_area = polygon_area(&hull);
    let exact = propagate(&fig54(Model::Exact)).unwrap();
    let ratio = polygon_area(&exact.sets[0].polygon) / hull_area;
    let thesis = propagate(&fig54(Model::Thesis)).unwrap();
    let thesis_ratio = polygon_area(&thesis.sets[0].polygon) / hull_area;
    println!("Fig 5.4 area ratio: exact {ratio:.6}, thesis {thesis_ratio:.6}");
    // Outer polygon over an inner sample hull: never below 1.
    assert!(ratio >= 1.0 - 1e-9, "{ratio}");
    assert!(ratio <= 1.02, "{ratio}");
    assert!(thesis_ratio > ratio);
    // Every hull vertex is in the polygon (the hull is of true end positions).
    for &p in &hull {
        assert!(polygon_contains(&exact.sets[0].polygon, p, POLY_TOL));
    }
}

/// The segment's own closed-form pieces agree with `of_arc` for the whole range of d.
#[test]
fn segment_of_arc_contains_its_arc() {
    for (k, d) in [0.0, 1e-6, 0.3, 1.5, FRAC_PI_2, 2.0, 3.1, PI, 5.0]
        .into_iter()
        .enumerate()
    {
        let seg = CircleSegment::of_arc(2.0, 0.7 * k as f64, d);
        for i in 0..=200 {
            let a = 0.7 * k as f64 - d + 2.0 * d * i as f64 / 200.0;
            assert!(
                seg.contains([2.0 * a.cos(), 2.0 * a.sin()], 1e-12),
                "d = {d}"
            );
        }
        // And is no larger than the hull of its arc: the chord ends are on the circle.
        let [x, y] = seg.p1();
        assert!((x.hypot(y) - 2.0).abs() < 1e-12);
        if d < PI {
            assert!((seg.half_angle() - d).abs() < 1e-12);
        }
    }
}

/// A constrained position set whose entries span 1e-280 to 1e3 (found by schemathesis):
/// Clarabel stops with InsufficientProgress on its support programs. The bound holds for any
/// multipliers (weak duality), so the propagation still answers, with the support of the set
/// without its constraints: finite, and holding the exact end positions of the set's points.
#[test]
fn an_ill_conditioned_set_still_propagates_soundly() {
    use zonoplan::api::json::PropagateRequestJson;
    use zonoplan::core::geometry::polygon_contains;
    use zonoplan::plot::exact_end_positions;
    use zonoplan::service::PropagateRequest;

    let body = serde_json::json!({"step": 0.009120442339330738, "position_set": {
        "constraints": {"matrix": [[0, 0, 0, 0, 0, 0],
            [401.0615787337815, -5.922342009354032e-199, -422.94385122966935, 860.4810328725953, 8.0, 0],
            [584.9168962031008, 1.4008811936905345e-280, 684.4457834549162, 809.8421758744951, -407.6293714157372, -385.2847646458714],
            [719.7644311977372, -1.1534761820697555e-158, 1.7816654333747285e-222, -792.9054604780367, 506.13215663189544, 429.30301812495827]],
            "vector": [0, 0, 0, 0]},
        "generators": [[-523.161727118714, 4.193197244347308e-89], [982.6201592278996, -483.7020172970447],
            [1.1754943508222875e-38, 191.64205507848374], [-5.926052638607766e-282, 603.847093920471],
            [906.0661542617811, -501.2693234731661], [-1.7291738921815957e-06, 321.7483003312054]],
        "center": [1.7595826944032643e-96, 909732.7743781842],
        "blocks": [{"size": 1, "norm": "inf"}, {"size": 5, "norm": "2"}]},
        "heading": {"deviation": 0.7540447104080369, "nominal": 0.7540447104080369},
        "input": [0.0, 0.45922757699440614], "directions": 32});
    let wire: PropagateRequestJson = serde_json::from_value(body).unwrap();
    let req = PropagateRequest::try_from(wire).unwrap();
    let out = propagate(&req.core).expect("an answer, not a solver failure");
    let initial = req.core.position_set.outer_polygon(64).unwrap();
    let samples = exact_end_positions(&req.core, &initial, 200, 1);
    for s in &out.sets {
        assert!(s.polygon.iter().flatten().all(|x| x.is_finite()));
    }
    let last = out.sets.last().expect("a set");
    let inside = samples
        .iter()
        .filter(|p| {
            out.sets
                .iter()
                .any(|s| polygon_contains(&s.polygon, **p, 1e-6))
        })
        .count();
    println!(
        "{} sets, {inside} of {} end positions inside",
        out.sets.len(),
        samples.len()
    );
    assert_eq!(inside, samples.len(), "{:?}", last.polygon);
}
