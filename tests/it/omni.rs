//! The omnidirectional base's model core (`core::model::omni`, docs/omni.md): its flow
//! against Dormand–Prince on the body-frame ODE (O1), its Jacobians against central
//! differences, and its remainder bound (O5) by Monte-Carlo over boxes of (θ, v_x, v_y, ω),
//! corners first; halved, the bound is broken.

use nalgebra::Vector3;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use zonoplan::core::interval::Interval;
use zonoplan::core::model::omni::{dynamics, flow, flow_and_jacobians, remainder_bound};
use zonoplan::core::model::omni::{OmniInput, OmniRanges};
use zonoplan::core::unicycle::State;

use crate::support::sample::end_or_biased;
use crate::unicycle::integrate;

fn ode(x: &State, u: &OmniInput, h: f64) -> State {
    integrate(|s| dynamics(s, u), x, h)
}

#[test]
fn the_flow_is_the_body_frame_odes_and_the_jacobians_its_derivatives() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x0393);
    let (mut flow_err, mut jac_err): (f64, f64) = (0.0, 0.0);
    for case in 0..300 {
        let x = State::new(
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-3.2..3.2),
        );
        let w = if case % 10 == 0 {
            0.0
        } else {
            rng.random_range(-3.0..3.0)
        };
        let u = OmniInput::new(rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5), w);
        let h = rng.random_range(0.01..0.5);
        let (next, a, b) = flow_and_jacobians(&x, &u, h);
        flow_err = flow_err.max((next - ode(&x, &u, h)).amax());
        let e = 1e-6;
        for i in 0..3 {
            let mut d = Vector3::zeros();
            d[i] = e;
            let fx = (flow(&(x + d), &u, h) - flow(&(x - d), &u, h)) / (2.0 * e);
            let fu = (flow(&x, &(u + d), h) - flow(&x, &(u - d), h)) / (2.0 * e);
            jac_err = jac_err.max((fx - a.column(i)).amax());
            jac_err = jac_err.max((fu - b.column(i)).amax());
        }
    }
    println!("omni: flow vs Dormand-Prince {flow_err:.1e}, Jacobians vs differences {jac_err:.1e}");
    assert!(flow_err <= 1e-10, "{flow_err:e}");
    assert!(jac_err <= 1e-8, "{jac_err:e}");
}

/// A random box about a random expansion point.
fn random_box(rng: &mut ChaCha8Rng) -> (OmniRanges, (f64, f64, f64, f64)) {
    let (th, vx, vy, w) = (
        rng.random_range(-3.2..3.2),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-2.0..2.0),
    );
    let mut range =
        |c: f64, r: f64| Interval::new(c - r * rng.random::<f64>(), c + r * rng.random::<f64>());
    let ranges = OmniRanges {
        theta: range(th, 0.3),
        vx: range(vx, 0.5),
        vy: range(vy, 0.5),
        w: range(w, 1.0),
    };
    (ranges, (th, vx, vy, w))
}

/// |φ(z) − φ(z̄) − A Δx − B Δu| per position component, over the ranges of `ranges`.
fn worst_ratio(
    rng: &mut ChaCha8Rng,
    ranges: &OmniRanges,
    at: (f64, f64, f64, f64),
    h: f64,
    samples: usize,
) -> f64 {
    let bound = remainder_bound(ranges, at, h);
    let x_bar = State::new(0.0, 0.0, at.0);
    let u_bar = OmniInput::new(at.1, at.2, at.3);
    let (f_bar, a, b) = flow_and_jacobians(&x_bar, &u_bar, h);
    let mut worst: f64 = 0.0;
    for s in 0..samples {
        let corner = s < samples / 3;
        let mut pick = |iv: Interval| end_or_biased(iv.lo, iv.hi, corner, rng);
        let x = State::new(0.0, 0.0, pick(ranges.theta));
        let u = OmniInput::new(pick(ranges.vx), pick(ranges.vy), pick(ranges.w));
        let linear = f_bar + a * (x - x_bar) + b * (u - u_bar);
        let e = flow(&x, &u, h) - linear;
        // θ is linear: its error is rounding only, a few ulps of θ + ωh.
        assert!(e[2].abs() <= 1e-14 * (1.0 + x[2].abs()), "θ is linear: {e}");
        for i in 0..2 {
            worst = worst.max(e[i].abs() / bound[i]);
        }
    }
    worst
}

#[test]
fn the_remainder_bound_holds_over_its_boxes_and_halved_it_does_not() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x0395);
    let (mut worst, mut over_half) = (0.0f64, 0);
    let cases = 400;
    for _ in 0..cases {
        let (ranges, at) = random_box(&mut rng);
        let h = rng.random_range(0.05..0.5);
        let r = worst_ratio(&mut rng, &ranges, at, h, 90);
        assert!(r <= 1.0, "{ranges:?} at {at:?} h {h}: |e| / ℓ = {r}");
        worst = worst.max(r);
        over_half += usize::from(r > 0.5);
    }
    println!("omni: largest |e| / ℓ {worst:.3}; boxes where half the bound fails: {over_half} of {cases}");
    assert!(
        over_half > 0,
        "halved, the bound still held everywhere: it is loose"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn the_remainder_bound_holds_for_any_box(seed in any::<u64>(), h in 0.01f64..1.0) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (ranges, at) = random_box(&mut rng);
        prop_assert!(worst_ratio(&mut rng, &ranges, at, h, 40) <= 1.0);
    }
}
