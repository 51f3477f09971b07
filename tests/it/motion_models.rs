//! Every motion model through the one interface (`core::model::Model`): the unicycle, the
//! omnidirectional base and the dynamic unicycle, each checked by the same code — the
//! Jacobians are the flow's central differences, and the remainder
//! bound holds over random boxes by Monte-Carlo (corners first) and, halved, fails somewhere.
//! What each model's own tests check beyond (Dormand–Prince, enclosures) is in
//! tests/it/unicycle.rs, omni.rs and unicycle_dynamic.rs.

use nalgebra::SVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use zonoplan::core::interval::Interval;
use zonoplan::core::model::omni::Omni;
use zonoplan::core::model::unicycle::Unicycle;
use zonoplan::core::model::unicycle_dynamic::UnicycleDynamic;
use zonoplan::core::model::{Boxes, Model};

use crate::support::sample::end_or_biased;

/// Where a model is sampled: per component, the range of the expansion point and the
/// largest half-width of a box about it.
struct Space<const NX: usize, const NU: usize> {
    state: [(f64, f64); NX],
    input: [(f64, f64); NU],
}

fn draw<const K: usize>(
    rng: &mut ChaCha8Rng,
    space: &[(f64, f64); K],
) -> (SVector<f64, K>, [Interval; K]) {
    let centre = SVector::<f64, K>::from_fn(|i, _| rng.random_range(-space[i].0..=space[i].0));
    let boxes = std::array::from_fn(|i| {
        let r = space[i].1;
        Interval::new(
            centre[i] - r * rng.random::<f64>(),
            centre[i] + r * rng.random::<f64>(),
        )
    });
    (centre, boxes)
}

/// (largest |J − FD|, largest |e|/ℓ, boxes where |e| > ℓ/2) over `cases` random boxes.
fn check<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    space: &Space<NX, NU>,
    cases: usize,
    seed: u64,
) -> (f64, f64, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut jac, mut worst, mut over_half) = (0.0f64, 0.0f64, 0);
    for _ in 0..cases {
        let (x_bar, state) = draw(&mut rng, &space.state);
        let (u_bar, input) = draw(&mut rng, &space.input);
        let h = rng.random_range(0.05..0.4);
        let (f_bar, a, b) = model.flow_and_jacobians(&x_bar, &u_bar, h);
        assert_eq!(
            f_bar,
            model.flow(&x_bar, &u_bar, h),
            "{}: the Jacobians' point",
            M::KIND
        );
        let e = 1e-6;
        for i in 0..NX {
            let mut d = SVector::<f64, NX>::zeros();
            d[i] = e;
            let fd = (model.flow(&(x_bar + d), &u_bar, h) - model.flow(&(x_bar - d), &u_bar, h))
                / (2.0 * e);
            jac = jac.max((fd - a.column(i)).amax());
        }
        for i in 0..NU {
            let mut d = SVector::<f64, NU>::zeros();
            d[i] = e;
            let fd = (model.flow(&x_bar, &(u_bar + d), h) - model.flow(&x_bar, &(u_bar - d), h))
                / (2.0 * e);
            jac = jac.max((fd - b.column(i)).amax());
        }
        let boxes = Boxes { state, input };
        let bound = model.remainder_bound(&boxes, (&x_bar, &u_bar), h);
        let mut case_worst = 0.0f64;
        for s in 0..60 {
            let corner = s < 20;
            let x = SVector::<f64, NX>::from_fn(|i, _| {
                end_or_biased(state[i].lo, state[i].hi, corner, &mut rng)
            });
            let u = SVector::<f64, NU>::from_fn(|i, _| {
                end_or_biased(input[i].lo, input[i].hi, corner, &mut rng)
            });
            let err = model.flow(&x, &u, h) - (f_bar + a * (x - x_bar) + b * (u - u_bar));
            let widths = model.flow_widths(&x, &u, h);
            for i in 0..NX {
                // Components the flow is affine in have a zero bound: rounding only.
                let slack = widths[i] + 1e-14;
                assert!(
                    err[i].abs() <= bound[i] + slack,
                    "{}: component {i}, |e| {:e} > ℓ {:e}",
                    M::KIND,
                    err[i].abs(),
                    bound[i]
                );
                if bound[i] > 1e-12 {
                    case_worst = case_worst.max(err[i].abs() / bound[i]);
                }
            }
        }
        worst = worst.max(case_worst);
        over_half += usize::from(case_worst > 0.5);
    }
    println!(
        "{}: Jacobians vs differences {jac:.1e}, largest |e| / ℓ {worst:.3}, half the bound fails in {over_half} of {cases} boxes",
        M::KIND
    );
    (jac, worst, over_half)
}

#[test]
fn every_model_meets_the_interface_s_contract() {
    let results = [
        check(
            &Unicycle,
            &Space {
                state: [(2.0, 0.0), (2.0, 0.0), (3.2, 0.3)],
                input: [(1.0, 0.5), (2.0, 1.0)],
            },
            200,
            0x28_01,
        ),
        check(
            &Omni,
            &Space {
                state: [(2.0, 0.0), (2.0, 0.0), (3.2, 0.3)],
                input: [(1.0, 0.5), (1.0, 0.5), (2.0, 1.0)],
            },
            200,
            0x28_02,
        ),
        check(
            &UnicycleDynamic,
            &Space {
                state: [(2.0, 0.0), (2.0, 0.0), (3.2, 0.3), (1.0, 0.3), (1.0, 0.5)],
                input: [(1.0, 0.5), (2.0, 1.0)],
            },
            100,
            0x28_03,
        ),
    ];
    for (jac, worst, over_half) in results {
        assert!(jac <= 1e-7, "Jacobians {jac:e}");
        assert!(worst <= 1.0);
        assert!(
            over_half > 0,
            "halved, a bound held in every box: it is loose"
        );
    }
}
