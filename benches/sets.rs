//! Set operations of `core::ccg` (thesis §5.1.1): one support value of a realistic 2-D CCG,
//! the session's measurement update in 3-D (X̂ ∩ M, then `enclosing_zonotope`), and an outer
//! polygon with K = 256 directions.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};
use std::hint::black_box;
use zonoplan::core::ccg::{Block, Ccg};
use zonoplan::core::unicycle::{flow_jacobians, Input, State};
use zonoplan::core::zonotope::Zonotope;

fn dv(v: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(v)
}

/// A disc ⊕ a zonotope (4 generators) ⊕ a circle segment (the disc ‖ξ‖ ≤ 1 with the chord
/// constraint n·ξ − 0.4 ξ_c = 0.5, ξ_c ∈ [−1, 1]): 9 generators, 1 constraint, three blocks.
fn planar_set() -> Ccg {
    let disc = Ccg::ball(dv(&[0.1, -0.05]), 0.02);
    let zonotope = Ccg::from_zonotope(
        &Zonotope::new(
            dv(&[1.0, 0.5]),
            DMatrix::from_row_slice(2, 4, &[0.03, 0.01, -0.02, 0.005, 0.01, 0.04, 0.01, -0.01]),
        )
        .expect("2 x 4 generators"),
    );
    let segment = Ccg::new(
        DVector::zeros(2),
        DMatrix::from_row_slice(2, 3, &[0.05, 0.0, 0.0, 0.0, 0.05, 0.0]),
        DMatrix::from_row_slice(1, 3, &[0.8, 0.6, -0.4]),
        dv(&[0.5]),
        vec![Block::two(2), Block::inf(1)],
    )
    .expect("a valid segment");
    disc.minkowski_sum(&zonotope)
        .and_then(|s| s.minkowski_sum(&segment))
        .expect("same dimensions")
}

/// X̂: a box around (0.3, −0.2, 2) pushed three steps through the exact one-step Jacobian
/// (v = 2 m/s, ω = 0.3 rad/s, h = 0.1 s) with a model-error box each step: 9 generators,
/// x–θ and y–θ strongly correlated.
fn prediction() -> Zonotope {
    let theta = 2.0;
    let (a, _) = flow_jacobians(&State::new(0.3, -0.2, theta), &Input::new(2.0, 0.3), 0.1);
    let a = DMatrix::from_column_slice(3, 3, a.as_slice());
    let error = Zonotope::new(
        DVector::zeros(3),
        DMatrix::from_row_slice(3, 2, &[0.001, 0.0, 0.0, 0.001, 0.0, 0.0]),
    )
    .expect("3 x 2 generators");
    let mut set = Zonotope::axis_box(dv(&[0.3, -0.2, theta]), &dv(&[0.005, 0.005, 0.1]));
    for _ in 0..3 {
        set = set.linear_map(&a).minkowski_sum(&error);
    }
    set
}

fn sets(c: &mut Criterion) {
    let planar = planar_set();
    let d = dv(&[0.6, 0.8]);
    c.bench_function("ccg_support_2d_9gen_1con", |b| {
        b.iter(|| {
            black_box(&planar)
                .support(black_box(&d))
                .expect("non-empty")
        })
    });
    c.bench_function("ccg_outer_polygon_k256", |b| {
        b.iter(|| black_box(&planar).outer_polygon(256).expect("non-empty"))
    });

    let x_hat = Ccg::from_zonotope(&prediction());
    let c_hat = x_hat.center().clone();
    let y = &c_hat + dv(&[0.004, -0.003, 0.006]);
    let m = Ccg::from_zonotope(&Zonotope::axis_box(y, &DVector::from_element(3, 0.01)));
    let identity = DMatrix::identity(3, 3);
    c.bench_function("ccg_intersect_enclose_3d_9gen_box0.01", |b| {
        b.iter(|| {
            black_box(&x_hat)
                .intersect(black_box(&m), &identity)
                .and_then(|s| s.enclosing_zonotope())
                .expect("the measurement is consistent")
        })
    });
    let both = x_hat.intersect(&m, &identity).expect("same dimensions");
    c.bench_function("ccg_bounding_box_3d_12gen_3con", |b| {
        b.iter(|| black_box(&both).bounding_box().expect("non-empty"))
    });
}

criterion_group!(benches, sets);
criterion_main!(benches);
