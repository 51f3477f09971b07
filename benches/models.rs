//! The motion models' cores through `core::model::Model` (docs/omni.md, "Behind the models'
//! one interface"): one step's flow with its Jacobians, and one remainder bound over a box,
//! for the unicycle, the omnidirectional base and the dynamic unicycle (whose flow is a
//! Taylor model on substeps, docs/unicycle-dynamic.md). What a planner linearising a model
//! along a nominal plan pays per predicted step for its model, before any QP.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use std::hint::black_box;
use zonoplan::core::interval::Interval;
use zonoplan::core::model::omni::Omni;
use zonoplan::core::model::unicycle::Unicycle;
use zonoplan::core::model::unicycle_dynamic::UnicycleDynamic;
use zonoplan::core::model::{Boxes, Model};

/// A box of half-width `r` about every component of (x, u).
fn about<const K: usize>(v: &SVector<f64, K>, r: &[f64; K]) -> [Interval; K] {
    std::array::from_fn(|i| Interval::new(v[i] - r[i], v[i] + r[i]))
}

fn bench_model<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    c: &mut Criterion,
    model: &M,
    (x, u): (SVector<f64, NX>, SVector<f64, NU>),
    (rx, ru): ([f64; NX], [f64; NU]),
) {
    let h = 0.1;
    c.bench_function(&format!("{}_flow_and_jacobians", M::KIND), |b| {
        b.iter(|| model.flow_and_jacobians(black_box(&x), black_box(&u), black_box(h)))
    });
    let boxes = Boxes {
        state: about(&x, &rx),
        input: about(&u, &ru),
    };
    c.bench_function(&format!("{}_remainder_bound", M::KIND), |b| {
        b.iter(|| model.remainder_bound(black_box(&boxes), (black_box(&x), black_box(&u)), h))
    });
}

fn models(c: &mut Criterion) {
    // diff-drive-discs' kind of step: 1 m/s, turning, h = 0.1 s.
    bench_model(
        c,
        &Unicycle,
        (SVector::from([1.0, 2.0, 0.7]), SVector::from([0.8, 0.5])),
        ([0.0, 0.0, 0.05], [0.05, 0.1]),
    );
    bench_model(
        c,
        &Omni,
        (
            SVector::from([1.0, 2.0, 0.7]),
            SVector::from([0.8, 0.3, 0.5]),
        ),
        ([0.0, 0.0, 0.05], [0.05, 0.05, 0.1]),
    );
    bench_model(
        c,
        &UnicycleDynamic,
        (
            SVector::from([1.0, 2.0, 0.7, 1.0, 0.5]),
            SVector::from([0.3, -1.0]),
        ),
        ([0.0, 0.0, 0.05, 0.05, 0.1], [0.1, 0.3]),
    );
}

criterion_group!(benches, models);
criterion_main!(benches);
