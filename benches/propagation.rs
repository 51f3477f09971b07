//! Time of one §5.2 set propagation step (BENCHMARKS.md, "§5.2 propagation"):
//! building T = S ⊕ Z ⊕ L (5.29) for the Figure 5.4 case, and the whole `propagate` call
//! with the outer polygon (K = 256 conic support values) and the bounding box, for one ω
//! and for the Figure 5.5 ω interval (three sampled sets and the envelope), and the
//! 20-step Figure 5.5 funnel.

use std::f64::consts::{FRAC_PI_4, FRAC_PI_8, PI};
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::DVector;
use zonoplan::core::ccg::Ccg;
use zonoplan::core::propagation::{
    compose, funnel, propagate, AngularVelocity, Model, Motion, PropagationRequest,
};

fn request(model: Model, angular_velocity: AngularVelocity, step: f64) -> PropagationRequest {
    PropagationRequest {
        position_set: Ccg::ball(DVector::zeros(2), 0.05),
        heading_nominal: PI / 5.0,
        heading_deviation: PI / 10.0,
        speed: 1.0,
        angular_velocity,
        step,
        model,
        directions: 256,
    }
}

fn build(c: &mut Criterion) {
    let mut group = c.benchmark_group("propagation_build");
    let z = Ccg::ball(DVector::zeros(2), 0.05);
    for model in [Model::Exact, Model::Thesis] {
        group.bench_function(BenchmarkId::new("fig5.4", format!("{model:?}")), |b| {
            b.iter(|| {
                let (tn, d, v, w, h) = black_box((PI / 5.0, PI / 10.0, 1.0, FRAC_PI_4, 0.5));
                let segment = Motion::new(model, tn, d, v, w, h).circle_segment();
                let error = Motion::new(model, tn, d, v, w, h).model_error();
                compose(&segment, &z, &error).expect("T")
            })
        });
    }
    group.finish();
}

fn with_polygon(c: &mut Criterion) {
    let mut group = c.benchmark_group("propagation_polygon256");
    group.sample_size(30);
    for model in [Model::Exact, Model::Thesis] {
        let one = request(model, AngularVelocity::Value(FRAC_PI_4), 0.5);
        group.bench_with_input(
            BenchmarkId::new("fig5.4", format!("{model:?}")),
            &one,
            |b, r| b.iter(|| propagate(black_box(r)).expect("propagate")),
        );
    }
    let interval = request(
        Model::Exact,
        AngularVelocity::Interval {
            min: -FRAC_PI_8,
            max: FRAC_PI_8,
            samples: 3,
        },
        0.05,
    );
    group.bench_with_input(BenchmarkId::new("fig5.5", "Exact"), &interval, |b, r| {
        b.iter(|| propagate(black_box(r)).expect("propagate"))
    });
    // The whole of Figure 5.5: 20 envelope steps, each with its polygon.
    group.bench_with_input(
        BenchmarkId::new("fig5.5_funnel20", "Exact"),
        &interval,
        |b, r| b.iter(|| funnel(black_box(r), 20).expect("funnel")),
    );
    group.finish();
}

criterion_group!(benches, build, with_polygon);
criterion_main!(benches);
