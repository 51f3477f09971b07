//! The motion models' cores through `core::model::Model` (docs/omni.md, "Behind the models'
//! one interface"): one step's flow with its Jacobians, and one remainder bound over a box,
//! for the unicycle, the omnidirectional base and the dynamic unicycle (whose flow is a
//! Taylor model on substeps, docs/unicycle-dynamic.md). What a planner linearising a model
//! along a nominal plan pays per predicted step for its model, before any QP. Then one whole
//! `tight` plan step of each `core::generic` model on acados' diff_drive world
//! (examples/requests/diff_drive/, N = 20, three discs): the session's step 100, 10 s along
//! the path, warm-started as the session did: linearisations, rows and QPs.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use std::hint::black_box;
use std::ops::ControlFlow;
use zonoplan::api::json::SessionRequestJson;
use zonoplan::core::config::Reference;
use zonoplan::core::generic::planner::ModelPlanner;
use zonoplan::core::generic::session::{run_model_session, ModelSessionSpec};
use zonoplan::core::generic::Vehicle;
use zonoplan::core::interval::Interval;
use zonoplan::core::model::omni::Omni;
use zonoplan::core::model::unicycle::Unicycle;
use zonoplan::core::model::unicycle_dynamic::UnicycleDynamic;
use zonoplan::core::model::{Boxes, Model};
use zonoplan::core::zonotope::Zonotope;
use zonoplan::service::models::ModelSession;
use zonoplan::service::AnySessionRequest;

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

/// A diff_drive example session's step k (10 s along its path, among its discs): the set, its
/// time and reference, and the warm start the session gave it (step k − 1's plan shifted).
struct Midway<const NX: usize, const NU: usize> {
    state: Zonotope,
    time: f64,
    reference: Reference,
    warm: Vec<SVector<f64, NU>>,
}

const MIDWAY: usize = 100;

fn midway<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: &M,
    spec: &ModelSessionSpec<NX, NU>,
) -> Midway<NX, NU> {
    let mut previous: Option<Vec<SVector<f64, NU>>> = None;
    let mut found = None;
    run_model_session(model, spec, |step| {
        if step.k == MIDWAY {
            let mut warm = previous.clone().expect("step k − 1 planned");
            warm.remove(0);
            found = Some(Midway {
                state: step.state.clone(),
                time: step.time,
                reference: step.reference.clone(),
                warm,
            });
            return ControlFlow::Break(());
        }
        previous = step.plan.plan.controls.clone();
        ControlFlow::Continue(())
    });
    found.expect("the session reaches step k")
}

fn bench_step<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    c: &mut Criterion,
    name: &str,
    model: &M,
    spec: &ModelSessionSpec<NX, NU>,
) {
    let at = midway(model, spec);
    let mut planner = ModelPlanner::new(
        model.clone(),
        spec.config.clone(),
        at.reference.clone(),
        spec.world.clone(),
    );
    planner.set_time(at.time);
    c.bench_function(&format!("{name}_plan_step"), |b| {
        b.iter(|| {
            planner.set_warm_start(Some(at.warm.clone()));
            black_box(planner.plan(black_box(&at.state)))
        })
    });
}

fn plan_steps(c: &mut Criterion) {
    for example in ["omni", "omni_limits", "unicycle_dynamic"] {
        let path = format!(
            "{}/examples/requests/diff_drive/{example}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let wire: SessionRequestJson =
            serde_json::from_str(&std::fs::read_to_string(path).expect("the example")).unwrap();
        let AnySessionRequest::Model { session, .. } =
            AnySessionRequest::from_json(wire).expect("valid")
        else {
            panic!("a generic model's session");
        };
        match session {
            ModelSession::Omni(spec) => bench_step(c, example, &Omni, &spec),
            ModelSession::UnicycleDynamic(spec) => bench_step(c, example, &UnicycleDynamic, &spec),
        }
    }
}

criterion_group!(benches, models, plan_steps);
criterion_main!(benches);
