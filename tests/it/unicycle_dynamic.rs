//! Integration tests for `zonoplan::core::model::unicycle_dynamic` (docs/unicycle-dynamic.md):
//! the flow and its enclosure against Dormand–Prince on (D1), the enclosure's remainder at a
//! low order against the accurate flow (rigorous, and not vacuous), the Jacobians (D9)
//! against central differences, and the linearisation's remainder bound (D12) by
//! Monte-Carlo over random boxes, with the negative control that half of it is exceeded.

use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::core::interval::Interval;
use zonoplan::core::model::unicycle_dynamic::{
    dynamics, flow, flow_and_jacobians, flow_enclosure, flow_enclosure_with, remainder_bound,
    DynInput, DynState, Ranges, TaylorSettings,
};

use crate::support::sample::end_or_biased;
use crate::unicycle::dopri5;

/// The range the enclosure's half-widths are stated for (docs/unicycle-dynamic.md).
const V_MAX: f64 = 3.0;
const W_MAX: f64 = 3.0;
const A_MAX: f64 = 3.0;
const ALPHA_MAX: f64 = 5.0;
const H_MAX: f64 = 0.5;

/// (D1) integrated by Dormand–Prince 5(4) at atol = rtol = 1e-12.
fn dormand_prince(z0: &DynState, u: &DynInput, h: f64) -> DynState {
    dopri5(|_, z: &DynState| dynamics(z, u), 0.0, *z0, h, 1e-12, 1e-12)
}

/// A random state, input and step in the stated range (h ∈ (0, 0.5]), scaled by `scale`.
fn random_case(rng: &mut ChaCha8Rng, scale: f64) -> (DynState, DynInput, f64) {
    let z0 = DynState::new(
        rng.random_range(-5.0..5.0),
        rng.random_range(-5.0..5.0),
        rng.random_range(-7.0..7.0),
        scale * rng.random_range(-V_MAX..=V_MAX),
        scale * rng.random_range(-W_MAX..=W_MAX),
    );
    let u = DynInput::new(
        scale * rng.random_range(-A_MAX..=A_MAX),
        scale * rng.random_range(-ALPHA_MAX..=ALPHA_MAX),
    );
    let h = scale * H_MAX * (1.0 - rng.random_range(0.0..1.0));
    (z0, u, h)
}

#[test]
fn flow_matches_dormand_prince_and_the_enclosure_holds_it_tightly() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xd1_0001);
    let (mut err, mut width, mut excess) = (0.0f64, 0.0f64, f64::NEG_INFINITY);
    let mut overlap = 0.0f64;
    // An independent run (order 24, 64 substeps): both enclosures hold the exact flow, so they
    // must meet, at the 1e-14 level that Dormand–Prince cannot resolve.
    let fine = TaylorSettings {
        order: 24,
        substeps: Some(64),
    };
    for case in 0..400 {
        let (z0, u, h) = random_case(&mut rng, 1.0);
        let dp = dormand_prince(&z0, &u, h);
        let z = flow(&z0, &u, h);
        let (value, w) = flow_enclosure(&z0, &u, h);
        assert_eq!(z, value);
        let (other, wo) = flow_enclosure_with(&z0, &u, h, fine);
        for c in 0..5 {
            let gap = (value[c] - other[c]).abs();
            assert!(
                gap <= w[c] + wo[c],
                "case {case} component {c}: the enclosures are apart"
            );
            if w[c] + wo[c] > 0.0 {
                overlap = overlap.max(gap / (w[c] + wo[c]));
            }
        }
        for c in 0..5 {
            let d = (value[c] - dp[c]).abs();
            err = err.max(d);
            width = width.max(w[c]);
            excess = excess.max(d - w[c]);
            assert!(
                d <= w[c] + 1e-9,
                "case {case} z0={z0:?} u={u:?} h={h} component {c}: |value − DP| = {d:e}, w = {:e}",
                w[c]
            );
        }
    }
    println!(
        "flow vs Dormand–Prince (1e-12): largest difference {err:.2e}; largest half-width \
         {width:.2e}; largest |value − DP| − w {excess:.2e}; against order 24 on 64 \
         substeps, largest |difference| / (sum of half-widths) {overlap:.3}"
    );
    assert!(err <= 1e-9, "largest difference {err:e}");
    assert!(width <= 1e-12, "largest half-width {width:e}");
}

#[test]
fn beyond_the_range_the_enclosure_only_widens() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xd1_0002);
    let mut width = 0.0f64;
    for case in 0..60 {
        // Up to 4× the stated range: h ≤ 2 s, |ω| ≤ 12, |α| ≤ 20.
        let (z0, u, h) = random_case(&mut rng, 4.0);
        let dp = dormand_prince(&z0, &u, h);
        let (value, w) = flow_enclosure(&z0, &u, h);
        for c in 0..5 {
            let d = (value[c] - dp[c]).abs();
            width = width.max(w[c]);
            assert!(
                d <= w[c] + 1e-8,
                "case {case} z0={z0:?} u={u:?} h={h} component {c}: {d:e} vs w = {:e}",
                w[c]
            );
        }
    }
    println!("4× the range: largest half-width {width:.2e}");
}

#[test]
fn a_low_order_enclosure_holds_the_flow_and_is_not_vacuous() {
    // With K = 2..6 and one or two substeps the truncation remainder (D7) dominates the
    // half-width; the accurate flow must lie inside, and its distance from the low-order
    // value must reach a fair share of the half-width somewhere (a bound 100× too wide
    // would pass containment but fail this).
    let mut rng = ChaCha8Rng::seed_from_u64(0xd1_0003);
    let mut worst_ratio = 0.0f64;
    let mut largest_per_order = [0.0f64; 7];
    for case in 0..2000 {
        let (z0, u, h) = random_case(&mut rng, 1.0);
        let order = 2 + case % 5;
        let settings = TaylorSettings {
            order,
            substeps: Some(1 + case % 2),
        };
        let (value, w) = flow_enclosure_with(&z0, &u, h, settings);
        let exact = flow(&z0, &u, h);
        for c in 0..2 {
            let d = (value[c] - exact[c]).abs();
            assert!(
                d <= w[c],
                "case {case} K={order} z0={z0:?} u={u:?} h={h}: {d:e} outside w = {:e}",
                w[c]
            );
            if w[c] > 1e-10 {
                worst_ratio = worst_ratio.max(d / w[c]);
                largest_per_order[order] = largest_per_order[order].max(d / w[c]);
            }
        }
    }
    println!(
        "low-order enclosures: largest |exact − value| / w {worst_ratio:.3} (K = 2..6: {:.3?})",
        &largest_per_order[2..]
    );
    assert!(worst_ratio >= 0.5, "largest ratio {worst_ratio}");
}

#[test]
fn jacobians_match_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xd1_0004);
    let step = 1e-6;
    let (mut worst, mut identity) = (0.0f64, 0.0f64);
    for _ in 0..300 {
        let (z0, u, h) = random_case(&mut rng, 1.0);
        let (z, a, b) = flow_and_jacobians(&z0, &u, h);
        // Exact identities of (D9): ∂y/∂θ0 = ∫ v cos θ = x(h) − x0, ∂x/∂θ0 = −(y(h) − y0).
        identity = identity
            .max((a[(1, 2)] - (z[0] - z0[0])).abs())
            .max((a[(0, 2)] + (z[1] - z0[1])).abs());
        let mut fd_a = SMatrix::<f64, 5, 5>::zeros();
        for j in 0..5 {
            let e = SVector::<f64, 5>::ith(j, step);
            fd_a.set_column(
                j,
                &((flow(&(z0 + e), &u, h) - flow(&(z0 - e), &u, h)) / (2.0 * step)),
            );
        }
        let mut fd_b = SMatrix::<f64, 5, 2>::zeros();
        for j in 0..2 {
            let e = DynInput::ith(j, step);
            fd_b.set_column(
                j,
                &((flow(&z0, &(u + e), h) - flow(&z0, &(u - e), h)) / (2.0 * step)),
            );
        }
        let rel = |exact: f64, fd: f64| (exact - fd).abs() / exact.abs().max(1.0);
        for (x, y) in a.iter().zip(fd_a.iter()).chain(b.iter().zip(fd_b.iter())) {
            worst = worst.max(rel(*x, *y));
        }
    }
    println!(
        "Jacobians vs central differences (step 1e-6): largest |J − FD| / max(1, |J|) \
         {worst:.2e}; ∂y/∂θ0 = Δx, ∂x/∂θ0 = −Δy to {identity:.1e}"
    );
    assert!(worst <= 1e-7, "worst {worst:e}");
    assert!(identity <= 1e-13, "identity {identity:e}");
}

/// A random box of (θ0, v0, ω0, a, α) and a point in it (the expansion point).
fn random_box(rng: &mut ChaCha8Rng) -> (Ranges, DynState, DynInput) {
    let mut interval = |centre_max: f64, radius_max: f64| {
        let c = rng.random_range(-centre_max..=centre_max);
        // Radii over three decades: small boxes, where the bound is nearly exact, to large.
        let r = radius_max * 10f64.powf(rng.random_range(-3.0..0.0));
        let lo = c - r * rng.random_range(0.0..=1.0);
        let hi = c + r * rng.random_range(0.0..=1.0);
        let at = rng.random_range(lo..=hi);
        (Interval { lo, hi }, at)
    };
    let (theta, th) = interval(4.0, 0.5);
    let (v, v0) = interval(V_MAX, 1.0);
    let (omega, w0) = interval(W_MAX, 1.0);
    let (a, a0) = interval(A_MAX, 2.0);
    let (alpha, al0) = interval(ALPHA_MAX, 3.0);
    let at_state = DynState::new(0.0, 0.0, th, v0, w0);
    (
        Ranges {
            theta,
            v,
            omega,
            a,
            alpha,
        },
        at_state,
        DynInput::new(a0, al0),
    )
}

#[test]
fn the_remainder_bound_holds_by_monte_carlo_and_halved_it_does_not() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xd1_0005);
    let (mut worst_ratio, mut worst_affine) = (0.0f64, 0.0f64);
    let mut exceed_half = 0usize;
    let mut samples = 0usize;
    for b in 0..300 {
        let (ranges, at_state, at_input) = random_box(&mut rng);
        let h = H_MAX * (1.0 - rng.random_range(0.0..1.0));
        let bound = remainder_bound(&ranges, &at_state, &at_input, h);
        let (base, jz, ju) = flow_and_jacobians(&at_state, &at_input, h);
        let iv = [ranges.theta, ranges.v, ranges.omega, ranges.a, ranges.alpha];
        for p in 0..96 {
            // The 32 corners first, then points biased to the faces.
            let corner = p < 32;
            let mut pick = |j: usize| {
                if corner {
                    if p >> j & 1 == 0 {
                        iv[j].lo
                    } else {
                        iv[j].hi
                    }
                } else {
                    end_or_biased(iv[j].lo, iv[j].hi, false, &mut rng)
                }
            };
            let z = DynState::new(0.0, 0.0, pick(0), pick(1), pick(2));
            let u = DynInput::new(pick(3), pick(4));
            let e = flow(&z, &u, h) - base - jz * (z - at_state) - ju * (u - at_input);
            samples += 1;
            let mut over_half = false;
            for c in 0..2 {
                assert!(
                    e[c].abs() <= bound[c],
                    "box {b} point {p} component {c}: |e| = {:e} > bound {:e} ({ranges:?}, \
                     z̄ = {at_state:?}, ū = {at_input:?}, h = {h})",
                    e[c].abs(),
                    bound[c]
                );
                worst_ratio = worst_ratio.max(e[c].abs() / bound[c]);
                over_half |= e[c].abs() > 0.5 * bound[c];
            }
            exceed_half += usize::from(over_half);
            // θ, v, ω are affine: only rounding is left.
            for c in 2..5 {
                assert_eq!(bound[c], 0.0);
                worst_affine = worst_affine.max(e[c].abs());
                assert!(e[c].abs() <= 1e-12, "component {c}: {:e}", e[c]);
            }
        }
    }
    println!(
        "remainder by Monte-Carlo: {samples} samples over 300 boxes, largest |e| / bound \
         {worst_ratio:.4}, {exceed_half} samples above half the bound; θ, v, ω rows' largest \
         |e| {worst_affine:.1e}"
    );
    assert!(
        worst_ratio > 0.5,
        "half the bound is never exceeded: the bound is loose ({worst_ratio})"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The enclosure holds the Dormand–Prince flow (up to its tolerance) anywhere in the
    /// stated range.
    #[test]
    fn the_enclosure_holds_the_dormand_prince_flow(
        x in -10.0..10.0f64, y in -10.0..10.0f64, th in -20.0..20.0f64,
        v in -V_MAX..=V_MAX, w in -W_MAX..=W_MAX,
        a in -A_MAX..=A_MAX, alpha in -ALPHA_MAX..=ALPHA_MAX, h in 1e-6..=H_MAX,
    ) {
        let z0 = DynState::new(x, y, th, v, w);
        let u = DynInput::new(a, alpha);
        let dp = dormand_prince(&z0, &u, h);
        let (value, width) = flow_enclosure(&z0, &u, h);
        for c in 0..5 {
            prop_assert!((value[c] - dp[c]).abs() <= width[c] + 1e-9,
                "component {}: value {} DP {} w {:e}", c, value[c], dp[c], width[c]);
            prop_assert!(width[c] <= 1e-12, "component {}: w {:e}", c, width[c]);
        }
    }
}
