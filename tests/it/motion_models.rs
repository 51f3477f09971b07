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
use zonoplan::core::model::{step_bulge, Boxes, Model};
use zonoplan::core::tight::linearise_model;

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

/// `tight`'s linearisation over any model (`tight::linearise_model`): along a random nominal
/// plan of N = 8 steps inside random boxes, trajectories of the exact flow from X_k's box
/// under inputs drawn in the boxes (corners first) stay inside every step's ranges, and each
/// step's linearisation error stays inside its bound L_j: the induction `tight` rests on,
/// for each model through the interface.
fn tube_holds<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    space: &Space<NX, NU>,
    seed: u64,
) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (n, h) = (8, 0.1);
    let mut worst = 0.0f64;
    for _ in 0..40 {
        let (x_k, start) = draw(&mut rng, &space.state);
        let nominal: Vec<SVector<f64, NU>> =
            (0..n).map(|_| draw(&mut rng, &space.input).0).collect();
        let boxes: Vec<_> = nominal
            .iter()
            .map(|u| {
                let r = SVector::<f64, NU>::from_fn(|i, _| space.input[i].1 * rng.random::<f64>());
                (u - r, u + r)
            })
            .collect();
        let (x_op, u_op) = (x_k, nominal[0]);
        let lin = linearise_model(model, &x_k, start, (&x_op, &u_op), &nominal, &boxes, h);
        for s in 0..60 {
            let corner = s < 20;
            let mut x = SVector::<f64, NX>::from_fn(|i, _| {
                end_or_biased(start[i].lo, start[i].hi, corner, &mut rng)
            });
            for (j, (lo, hi)) in boxes.iter().enumerate() {
                for (i, r) in lin.ranges[j].iter().enumerate() {
                    assert!(
                        r.lo <= x[i] && x[i] <= r.hi,
                        "{}: step {j}, x[{i}] = {} outside {r:?}",
                        M::KIND,
                        x[i]
                    );
                }
                let u = SVector::<f64, NU>::from_fn(|i, _| {
                    end_or_biased(lo[i], hi[i], corner, &mut rng)
                });
                let m = &lin.models[j];
                let next = model.flow(&x, &u, h);
                let predicted = m.a * (x - x_op) + m.b * (u - u_op) + m.offset + x_op;
                let widths = model.flow_widths(&x, &u, h);
                for i in 0..NX {
                    let (e, l) = ((next[i] - predicted[i]).abs(), lin.model_error[j][i]);
                    assert!(
                        e <= l + widths[i] + 1e-12,
                        "{}: step {j}, |e_{i}| {e:e} > L {l:e}",
                        M::KIND
                    );
                    if l > 1e-12 {
                        worst = worst.max(e / l);
                    }
                }
                x = next;
            }
        }
    }
    println!(
        "{}: the tube of tight's linearisation holds, largest |e| / L {worst:.3}",
        M::KIND
    );
    worst
}

#[test]
fn tight_s_linearisation_holds_its_trajectories_for_every_model() {
    let planar = [(2.0, 0.01), (2.0, 0.01), (3.2, 0.05)];
    let dynamic = [
        (2.0, 0.01),
        (2.0, 0.01),
        (3.2, 0.05),
        (1.0, 0.05),
        (1.0, 0.05),
    ];
    for worst in [
        tube_holds(
            &Unicycle,
            &Space {
                state: planar,
                input: [(1.0, 0.3), (2.0, 0.5)],
            },
            0x28_11,
        ),
        tube_holds(
            &Omni,
            &Space {
                state: planar,
                input: [(1.0, 0.3), (1.0, 0.3), (2.0, 0.5)],
            },
            0x28_12,
        ),
        tube_holds(
            &UnicycleDynamic,
            &Space {
                state: dynamic,
                input: [(1.0, 0.3), (2.0, 0.5)],
            },
            0x28_13,
        ),
    ] {
        assert!(worst > 0.05, "no bound came near its errors: {worst}");
    }
}

/// Within one step from states of a random box under inputs of a random box (corners first):
/// every instant's state stays in `step_ranges`, and the position strays from the chord
/// between the step's own ends by at most `step_bulge` (the swept rows' margin,
/// docs/motion-models.md, "Between the samples"); returns the largest stray over the
/// bulge, and how many boxes a halved bulge fails in.
fn bulge_holds<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    space: &Space<NX, NU>,
    cases: usize,
    seed: u64,
) -> (f64, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut worst, mut halved_fails) = (0.0f64, 0);
    for _ in 0..cases {
        let (_, state) = draw(&mut rng, &space.state);
        let (_, input) = draw(&mut rng, &space.input);
        let h = rng.random_range(0.05..0.4);
        let ranges = model.step_ranges(&state, &input, h);
        let bulge = step_bulge(model, &state, &input, h);
        let mut box_worst = 0.0f64;
        for s in 0..64 {
            let x0 = SVector::<f64, NX>::from_fn(|i, _| {
                let iv = state[i];
                if iv.lo.is_finite() {
                    end_or_biased(iv.lo, iv.hi, s < 32, &mut rng)
                } else {
                    rng.random_range(-1.0..=1.0)
                }
            });
            let u = SVector::<f64, NU>::from_fn(|i, _| {
                end_or_biased(input[i].lo, input[i].hi, s < 32, &mut rng)
            });
            let x1 = model.flow(&x0, &u, h);
            for k in 1..40 {
                let f = k as f64 / 40.0;
                let x = model.flow(&x0, &u, f * h);
                for i in 2..NX {
                    let tol = 1e-12 * (1.0 + x[i].abs());
                    assert!(
                        ranges[i].lo - tol <= x[i] && x[i] <= ranges[i].hi + tol,
                        "{}: state {i} at τ = {f}h: {} outside {:?}",
                        M::KIND,
                        x[i],
                        ranges[i]
                    );
                }
                let chord = [(1.0 - f) * x0[0] + f * x1[0], (1.0 - f) * x0[1] + f * x1[1]];
                let stray = (x[0] - chord[0]).hypot(x[1] - chord[1]);
                box_worst = box_worst.max(stray / bulge);
            }
        }
        worst = worst.max(box_worst);
        halved_fails += usize::from(box_worst > 0.5);
    }
    (worst, halved_fails)
}

#[test]
fn every_model_s_step_stays_in_its_step_ranges_and_within_its_bulge_of_the_chord() {
    let results = [
        (
            Unicycle::KIND,
            bulge_holds(
                &Unicycle,
                &Space {
                    state: [(2.0, 0.0), (2.0, 0.0), (3.2, 0.3)],
                    input: [(1.0, 0.5), (2.0, 1.0)],
                },
                150,
                0x28_11,
            ),
        ),
        (
            Omni::KIND,
            bulge_holds(
                &Omni,
                &Space {
                    state: [(2.0, 0.0), (2.0, 0.0), (3.2, 0.3)],
                    input: [(1.0, 0.5), (1.0, 0.5), (2.0, 1.0)],
                },
                150,
                0x28_12,
            ),
        ),
        (
            UnicycleDynamic::KIND,
            bulge_holds(
                &UnicycleDynamic,
                &Space {
                    state: [(2.0, 0.0), (2.0, 0.0), (3.2, 0.3), (1.0, 0.3), (1.0, 0.5)],
                    input: [(1.0, 0.5), (3.0, 1.0)],
                },
                100,
                0x28_13,
            ),
        ),
    ];
    for (kind, (worst, halved_fails)) in results {
        println!("{kind}: largest stray from the chord / bulge {worst:.3}; a halved bulge fails in {halved_fails} boxes");
        assert!(worst <= 1.0, "{kind}: {worst}");
        assert!(
            halved_fails > 0,
            "{kind}: halved, the bulge held in every box"
        );
    }
}
