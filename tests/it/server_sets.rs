//! POST /v1/propagate, POST /v1/verify and the session options `measurement.update:
//! intersect` and `failure`, over a real socket: REST (reqwest) and gRPC (tonic) give the same
//! bits for the same request; each class of bad input is a problem+json 422 (400 when the body
//! is not JSON for the endpoint) naming the field by JSON pointer, and INVALID_ARGUMENT with
//! BadRequest field violations over gRPC; the verify report says what each error bound claims.
//!
//! The protobuf requests and replies are mapped to and from the JSON shapes here, by hand, so
//! that the comparison does not go through the server's own conversions.

use serde_json::{json, Value};
use zonoplan::core::propagation::polygon_contains;
use zonoplan::core::unicycle::{flow, Input, State};
use zonoplan::grpc::pb;

use crate::support::grpc::{collect_session, planner, violations, Client};
use crate::support::http::{f64s, ok, post, post_text};
use crate::support::requests::{FIG5_4, FIG5_5, VERIFY_DEFAULT};
use crate::support::TestServer;

// ---------------------------------------------------------------------------------------
// Bit-for-bit comparison of two JSON values.

/// `a` and `b` have the same shape, the same strings, and numbers with the same bits (so
/// 0.0 and -0.0 differ). Keys listed in `skip` (wall-clock times) are left out at any depth.
#[track_caller]
fn assert_same_bits(a: &Value, b: &Value, at: &str, skip: &[&str]) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            if let (Some(x), Some(y)) = (x.as_u64(), y.as_u64()) {
                assert_eq!(x, y, "{at}");
            } else {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                assert_eq!(x.to_bits(), y.to_bits(), "{at}: {x:e} against {y:e}");
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: lengths");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                assert_same_bits(x, y, &format!("{at}/{i}"), skip);
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            let keys = |o: &serde_json::Map<String, Value>| {
                o.keys()
                    .filter(|k| !skip.contains(&k.as_str()))
                    .cloned()
                    .collect::<Vec<_>>()
            };
            let (mut kx, mut ky) = (keys(x), keys(y));
            kx.sort();
            ky.sort();
            assert_eq!(kx, ky, "{at}: fields");
            for k in kx {
                assert_same_bits(&x[&k], &y[&k], &format!("{at}/{k}"), skip);
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

/// Wall-clock fields, which differ from run to run.
const CLOCKS: &[&str] = &["timing_us", "solve_time_us", "elapsed_ms"];

// ---------------------------------------------------------------------------------------
// JSON → protobuf requests.

fn vector(v: &Value) -> pb::Vector {
    pb::Vector { values: f64s(v) }
}

fn vectors(v: &Value) -> Vec<pb::Vector> {
    v.as_array()
        .map(|a| a.iter().map(vector).collect())
        .unwrap_or_default()
}

fn ccg_pb(c: &Value) -> pb::Ccg {
    pb::Ccg {
        center: f64s(&c["center"]),
        generators: vectors(&c["generators"]),
        constraints: c.get("constraints").map(|k| pb::Constraints {
            matrix: vectors(&k["matrix"]),
            vector: f64s(&k["vector"]),
        }),
        blocks: c["blocks"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|b| pb::Block {
                norm: b["norm"].as_str().unwrap().into(),
                size: b["size"].as_u64().unwrap(),
            })
            .collect(),
    }
}

fn propagate_pb(r: &Value) -> pb::PropagateRequest {
    let input = match &r["input"] {
        Value::Array(_) => pb::propagate_request::Input::Known(vector(&r["input"])),
        u => pb::propagate_request::Input::Uncertain(pb::UncertainInput {
            speed: u["speed"].as_f64().unwrap(),
            angular_velocity: f64s(&u["angular_velocity"]),
            samples: u["samples"].as_u64(),
        }),
    };
    pb::PropagateRequest {
        position_set: Some(ccg_pb(&r["position_set"])),
        heading: Some(pb::Heading {
            nominal: r["heading"]["nominal"].as_f64().unwrap(),
            deviation: r["heading"]["deviation"].as_f64().unwrap(),
        }),
        input: Some(input),
        step: r["step"].as_f64().unwrap(),
        model: r["model"].as_str().map(Into::into),
        directions: r["directions"].as_u64(),
    }
}

fn zonotope_pb(z: &Value) -> pb::Zonotope {
    pb::Zonotope {
        center: f64s(&z["center"]),
        generators: vectors(&z["generators"]),
    }
}

fn walls_pb(w: &Value) -> Option<pb::Walls> {
    w.as_object().map(|_| pb::Walls {
        x_min: w["x_min"].as_f64(),
        x_max: w["x_max"].as_f64(),
        y_min: w["y_min"].as_f64(),
        y_max: w["y_max"].as_f64(),
    })
}

/// The config fields these tests use.
fn config_pb(c: &Value) -> Option<pb::Config> {
    c.as_object().map(|o| {
        for k in o.keys() {
            assert!(
                ["horizon", "error_bound"].contains(&k.as_str()),
                "config_pb does not map {k}"
            );
        }
        pb::Config {
            horizon: c["horizon"].as_u64(),
            error_bound: c["error_bound"].as_str().map(Into::into),
            ..Default::default()
        }
    })
}

fn verify_pb(r: &Value) -> pb::VerifyRequest {
    pb::VerifyRequest {
        state: Some(zonotope_pb(&r["state"])),
        reference: f64s(&r["reference"]),
        walls: walls_pb(&r["walls"]),
        config: config_pb(&r["config"]),
        warm_start: vec![],
        samples: r["samples"].as_u64(),
        seed: r["seed"].as_u64(),
        ..Default::default()
    }
}

fn session_pb(r: &Value) -> pb::SessionRequest {
    let m = &r["measurement"];
    pb::SessionRequest {
        scenario: r["scenario"].as_str().map(Into::into),
        walls: walls_pb(&r["walls"]),
        duration: r["duration"].as_f64(),
        measurement: m.as_object().map(|_| pb::Measurement {
            generators: None,
            update: m["update"].as_str().map(Into::into),
            seed: m["seed"].as_u64(),
        }),
        failure: r["failure"].as_object().map(|f| pb::Failure {
            at_step: f["at_step"].as_u64().unwrap(),
            mode: f["mode"].as_str().unwrap().into(),
        }),
        ..Default::default()
    }
}

// ---------------------------------------------------------------------------------------
// Protobuf replies → the JSON shapes of the REST replies.

fn nums(v: &[f64]) -> Value {
    json!(v)
}

fn vec_json(v: &pb::Vector) -> Value {
    nums(&v.values)
}

fn vecs_json(v: &[pb::Vector]) -> Value {
    Value::Array(v.iter().map(vec_json).collect())
}

fn ccg_json(c: &pb::Ccg) -> Value {
    let blocks: Vec<Value> = c
        .blocks
        .iter()
        .map(|b| json!({"norm": b.norm, "size": b.size}))
        .collect();
    let mut o = json!({
        "center": nums(&c.center),
        "generators": vecs_json(&c.generators),
        "blocks": blocks,
    });
    if let Some(k) = &c.constraints {
        o["constraints"] = json!({"matrix": vecs_json(&k.matrix), "vector": nums(&k.vector)});
    }
    o
}

fn set_parts(
    set: &Option<pb::Ccg>,
    bbox: &Option<pb::Box2>,
    polygon: &[pb::Vector],
    heading: &Option<pb::Heading>,
) -> Value {
    let (b, h) = (bbox.as_ref().unwrap(), heading.as_ref().unwrap());
    json!({
        "set": ccg_json(set.as_ref().unwrap()),
        "bounding_box": {"min": nums(&b.min), "max": nums(&b.max)},
        "polygon": vecs_json(polygon),
        "heading": {"nominal": h.nominal, "deviation": h.deviation},
    })
}

fn propagate_json(r: &pb::PropagateResponse) -> Value {
    let sets: Vec<Value> = r
        .sets
        .iter()
        .map(|s| {
            let mut v = set_parts(&s.set, &s.bounding_box, &s.polygon, &s.heading);
            v["angular_velocity"] = json!(s.angular_velocity);
            v
        })
        .collect();
    let envelope = r.envelope.as_ref().map_or(Value::Null, |e| {
        let mut v = set_parts(&e.set, &e.bounding_box, &e.polygon, &e.heading);
        v["angular_velocity"] = nums(&e.angular_velocity);
        v
    });
    json!({"sets": sets, "envelope": envelope, "model": r.model})
}

fn zonotope_json(z: &pb::Zonotope) -> Value {
    json!({"center": nums(&z.center), "generators": vecs_json(&z.generators)})
}

fn plan_json(p: &pb::PlanResponse) -> Value {
    let optimal = p.status == "optimal";
    let solver = p.solver.as_ref().unwrap();
    json!({
        "status": p.status,
        "controls": if optimal { vecs_json(&p.controls) } else { Value::Null },
        "predicted": if optimal {
            Value::Array(p.predicted.iter().map(zonotope_json).collect())
        } else {
            Value::Null
        },
        "model_error": p.model_error.iter().map(zonotope_json).collect::<Vec<_>>(),
        "tightening": vecs_json(&p.tightening),
        "cost": p.cost,
        "solver": {"name": solver.name, "iterations": solver.iterations},
        "operating_point": nums(&p.operating_point),
        "error_bound": p.error_bound,
        "rule": p.rule,
        "qp_solves": p.qp_solves,
        "trust_region": p.trust_region,
        "passive_safety": p.passive_safety.as_ref().map(|e| json!({
            "failures": e.failures,
            "horizon": e.horizon,
        })),
    })
}

fn verify_json(v: &pb::VerifyResponse) -> Value {
    json!({
        "plan": plan_json(v.plan.as_ref().unwrap()),
        "samples": v.samples,
        "seed": v.seed,
        "instants": v.instants,
        "tube_error_bound": v.tube_error_bound,
        "per_step": v.per_step.iter().map(|c| json!({
            "j": c.j,
            "inside_planned": c.inside_planned,
            "inside_tube": c.inside_tube,
            "worst_excursion": c.worst_excursion,
            "excursion_planned": c.excursion_planned,
            "excursion_tube": c.excursion_tube,
        })).collect::<Vec<_>>(),
        "wall_crossings": v.wall_crossings,
        "wall_crossings_planned": v.wall_crossings_planned,
        "wall_crossings_tube": v.wall_crossings_tube,
        // gRPC has no null list: a check always runs at least one failure.
        "passive": (!v.passive.is_empty()).then(|| v.passive.iter().map(|c| json!({
            "failure": c.failure,
            "horizon": c.horizon,
            "trajectories": c.trajectories,
            "crossings": c.crossings,
            "least_clearance": c.least_clearance,
            "first_crossing_step": c.first_crossing_step,
            "first_crossing_after": c.first_crossing_after,
        })).collect::<Vec<_>>()),
    })
}

fn step_json(s: &pb::SessionStep) -> Value {
    let mut v = json!({
        "k": s.k,
        "time": s.time,
        "state": zonotope_json(s.state.as_ref().unwrap()),
        "control": vec_json(s.control.as_ref().unwrap()),
        "status": s.status,
        "applied": s.applied,
        "certified": s.certified,
        "certificate": s.certificate,
    });
    if let Some(x) = &s.true_state {
        v["true_state"] = vec_json(x);
    }
    if let Some(y) = &s.measurement {
        v["measurement"] = vec_json(y);
    }
    if let Some(t) = &s.target {
        v["target"] = vec_json(t);
    }
    if let Some(c) = s.clearance {
        v["clearance"] = c.into();
    }
    v
}

fn metrics_json(m: &pb::Metrics) -> Value {
    let mut v = json!({
        "min_position_error": m.min_position_error,
        "min_error_step": m.min_error_step,
        "steps": m.steps,
        "violations": m.violations,
        "min_clearance": m.min_clearance,
        "infeasible_steps": m.infeasible_steps,
        "uncertified_steps": m.uncertified_steps,
        "mean_width": nums(&m.mean_width),
        "estimate_misses": m.estimate_misses,
        "estimate_resets": m.estimate_resets,
        "qp_solves": m.qp_solves,
        "qp_solves_by_solver": m.qp_solves_by_solver.as_ref().map(|q| json!({
            "clarabel": q.clarabel,
            "active_set": q.active_set,
            "riccati": q.riccati,
        })),
        "qp_fallbacks": m.qp_fallbacks,
    });
    if let Some(f) = &m.failure {
        v["failure_first_crossing_step"] = json!(f.first_crossing_step);
        v["failure_set_first_crossing_step"] = json!(f.set_first_crossing_step);
        v["failure_min_clearance_horizon"] = json!(f.min_clearance_horizon);
        v["failure_min_true_clearance_horizon"] = json!(f.min_true_clearance_horizon);
        v["failure_struck_by_moving_obstacle"] = json!(f.struck_by_moving_obstacle);
    }
    v
}

// ---------------------------------------------------------------------------------------
// gRPC errors.

fn constrained_thesis() -> Value {
    json!({
        "position_set": {"center": [0.1, -0.2],
                         "generators": [[0.05, 0], [0, 0.05], [0.05, 0.05]],
                         "constraints": {"matrix": [[1, 1, -1]], "vector": [0]}},
        "heading": {"nominal": 0, "deviation": 0.1},
        "input": {"speed": 0.5, "angular_velocity": [-0.3, 0.2], "samples": 4},
        "step": 0.2,
        "model": "thesis",
        "directions": 32
    })
}

// ---------------------------------------------------------------------------------------
// POST /v1/propagate and Propagate.

#[tokio::test]
async fn propagate_gives_the_same_bits_over_rest_and_grpc() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    for (name, request) in [
        ("fig5_4", serde_json::from_str::<Value>(FIG5_4).unwrap()),
        ("fig5_5", serde_json::from_str(FIG5_5).unwrap()),
        ("constrained_thesis", constrained_thesis()),
    ] {
        let rest = ok(&server, "/v1/propagate", &request).await;
        let grpc = client
            .propagate(propagate_pb(&request))
            .await
            .unwrap_or_else(|s| panic!("{name}: {s:?}"))
            .into_inner();
        assert_same_bits(&rest, &propagate_json(&grpc), name, CLOCKS);
        let t = grpc.timing_us.unwrap();
        // Building and the polygons are disjoint parts of the request: each took time, and
        // the total covers both (1e-6 µs for the rounding of the sum).
        assert!(t.build > 0.0 && t.polygon > 0.0, "{name}: {t:?}");
        assert!(t.total + 1e-6 >= t.build + t.polygon, "{name}: {t:?}");
        // The interval forms have one set per sample and the envelope.
        let sets = rest["sets"].as_array().unwrap().len();
        match request["input"].get("samples") {
            Some(n) => {
                assert_eq!(sets as u64, n.as_u64().unwrap(), "{name}");
                assert!(rest["envelope"].is_object(), "{name}");
            }
            None => {
                assert_eq!(sets, 1, "{name}");
                assert!(rest["envelope"].is_null(), "{name}");
            }
        }
    }
    server.stop().await;
}

/// Thesis Figure 5.4: Z a disc of radius 0.05 m, θ ∈ [π/5 − π/10, π/5 + π/10], v = 1 m/s,
/// ω = π/4 rad/s, h = 0.5 s. The exact end positions are Z ⊕ {r (cos φ, sin φ)} with
/// r = 2 (v/ω) sin(ωh/2) and φ = θ + ωh/2 in [0.1625π, 0.3625π] (inside the first quadrant,
/// where cos and sin are monotone), so the bounding box of their convex hull is known in closed
/// form; and every exact end position lies in the outer polygon.
#[tokio::test]
async fn the_fig5_4_reply_bounds_the_exact_unicycle() {
    use std::f64::consts::PI;
    let server = TestServer::default().await;
    let request: Value = serde_json::from_str(FIG5_4).unwrap();
    let rest = ok(&server, "/v1/propagate", &request).await;
    let set = &rest["sets"][0];
    let (v, w, h, radius) = (1.0, PI / 4.0, 0.5, 0.05);
    let r = 2.0 * (v / w) * (w * h / 2.0).sin();
    let (phi_lo, phi_hi) = (
        PI / 5.0 - PI / 10.0 + w * h / 2.0,
        PI / 5.0 + PI / 10.0 + w * h / 2.0,
    );
    let exact_min = [r * phi_hi.cos() - radius, r * phi_lo.sin() - radius];
    let exact_max = [r * phi_lo.cos() + radius, r * phi_hi.sin() + radius];
    let (lo, hi) = (
        f64s(&set["bounding_box"]["min"]),
        f64s(&set["bounding_box"]["max"]),
    );
    for i in 0..2 {
        // An outer bound (rounding of the closed form aside), and a tight one.
        assert!(
            lo[i] <= exact_min[i] + 1e-12,
            "min[{i}]: {} > {}",
            lo[i],
            exact_min[i]
        );
        assert!(
            hi[i] >= exact_max[i] - 1e-12,
            "max[{i}]: {} < {}",
            hi[i],
            exact_max[i]
        );
        assert!(
            exact_min[i] - lo[i] < 1e-7,
            "min[{i}]: {} against {}",
            lo[i],
            exact_min[i]
        );
        assert!(
            hi[i] - exact_max[i] < 1e-7,
            "max[{i}]: {} against {}",
            hi[i],
            exact_max[i]
        );
    }
    // The heading after the step: θ_n + ω h, the same deviation.
    assert!((set["heading"]["nominal"].as_f64().unwrap() - (PI / 5.0 + w * h)).abs() < 1e-15);
    assert_eq!(set["heading"]["deviation"].as_f64().unwrap(), PI / 10.0);
    // Exact end positions from a grid of starts on the disc's boundary and headings.
    let polygon: Vec<[f64; 2]> = set["polygon"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect();
    assert_eq!(polygon.len(), 256);
    let u = Input::new(v, w);
    for a in 0..24 {
        let alpha = 2.0 * PI * a as f64 / 24.0;
        for t in 0..=10 {
            let theta = PI / 5.0 + PI / 10.0 * (2.0 * t as f64 / 10.0 - 1.0);
            let x0 = State::new(radius * alpha.cos(), radius * alpha.sin(), theta);
            let x1 = flow(&x0, &u, h);
            assert!(
                polygon_contains(&polygon, [x1[0], x1[1]], 1e-9),
                "start {x0:?} ends at {x1:?}, outside the outer polygon"
            );
        }
    }
    server.stop().await;
}

#[tokio::test]
async fn propagate_bad_input_names_the_field_over_rest() {
    let server = TestServer::default().await;
    let base: Value = json!({
        "position_set": {"center": [0, 0], "generators": [[0.05, 0], [0, 0.05]]},
        "heading": {"nominal": 0.6, "deviation": 0.3},
        "input": [1.0, 0.5],
        "step": 0.1,
        "directions": 8
    });
    let edit = |f: &dyn Fn(&mut Value)| {
        let mut v = base.clone();
        f(&mut v);
        v
    };
    // Sanity: the base request is fine.
    ok(&server, "/v1/propagate", &base).await;
    let cases: Vec<(&str, Value, &str)> = vec![
        (
            "a generator with one entry",
            edit(&|v| v["position_set"]["generators"][0] = json!([0.05])),
            "/position_set/generators/0",
        ),
        (
            "a 3-D centre",
            edit(&|v| v["position_set"]["center"] = json!([0, 0, 0])),
            "/position_set/center",
        ),
        (
            "an input with one entry",
            edit(&|v| v["input"] = json!([1.0])),
            "/input",
        ),
        (
            "blocks that do not add up to the generators",
            edit(&|v| v["position_set"]["blocks"] = json!([{"norm": "2", "size": 3}])),
            "/position_set/blocks",
        ),
        (
            "a norm that is neither inf nor 2",
            edit(&|v| v["position_set"]["blocks"] = json!([{"norm": "1", "size": 2}])),
            "/position_set/blocks/0/norm",
        ),
        (
            "a constraint row of the wrong length",
            edit(&|v| {
                v["position_set"]["constraints"] = json!({"matrix": [[1, 0, 0]], "vector": [0]})
            }),
            "/position_set/constraints/matrix/0",
        ),
        (
            "an empty set",
            edit(&|v| {
                v["position_set"]["constraints"] = json!({"matrix": [[1, 0]], "vector": [2]})
            }),
            "/position_set",
        ),
        (
            "directions above the limit",
            edit(&|v| v["directions"] = json!(1025)),
            "/directions",
        ),
        (
            "directions below the limit",
            edit(&|v| v["directions"] = json!(2)),
            "/directions",
        ),
        (
            "directions × sets above 8192",
            edit(&|v| {
                v["directions"] = json!(1024);
                v["input"] = json!({"speed": 1, "angular_velocity": [0, 1], "samples": 16});
            }),
            "/directions",
        ),
        (
            "too many ω samples",
            edit(&|v| v["input"] = json!({"speed": 1, "angular_velocity": [0, 1], "samples": 17})),
            "/input/samples",
        ),
        (
            "ω_min above ω_max",
            edit(&|v| v["input"] = json!({"speed": 1, "angular_velocity": [1, 0]})),
            "/input/angular_velocity",
        ),
        (
            "a negative speed",
            edit(&|v| v["input"] = json!([-1.0, 0.5])),
            "/input/0",
        ),
        (
            "a negative heading deviation",
            edit(&|v| v["heading"]["deviation"] = json!(-0.1)),
            "/heading/deviation",
        ),
        ("a step above 1 s", edit(&|v| v["step"] = json!(2)), "/step"),
        (
            "an unknown model",
            edit(&|v| v["model"] = json!("second-order")),
            "/model",
        ),
    ];
    for (what, body, pointer) in cases {
        let errors = post(&server, "/v1/propagate", &body).await.problem(422);
        assert!(
            errors.iter().any(|(p, _)| p == pointer),
            "{what}: {errors:?} does not name {pointer}"
        );
    }
    // Several bad fields are all named at once.
    let body = edit(&|v| {
        v["step"] = json!(0);
        v["model"] = json!("bogus");
        v["heading"]["nominal"] = json!(1e4);
    });
    let errors = post(&server, "/v1/propagate", &body).await.problem(422);
    let named: Vec<&str> = errors.iter().map(|(p, _)| p.as_str()).collect();
    for p in ["/step", "/model", "/heading/nominal"] {
        assert!(named.contains(&p), "{p} in {named:?}");
    }

    // 400: not JSON for the endpoint. A number beyond f64 (JSON has no NaN or ∞) is one.
    let text = base
        .to_string()
        .replacen("\"center\":[0,0]", "\"center\":[1e400,0]", 1);
    assert!(text.contains("1e400"), "{text}");
    let cases: Vec<(&str, String, &str, &str)> = vec![
        (
            "a non-finite number",
            text,
            "/position_set/center/0",
            "number out of range",
        ),
        (
            "a missing field",
            edit(&|v| {
                v.as_object_mut().unwrap().remove("heading");
            })
            .to_string(),
            "/heading",
            "missing field `heading`",
        ),
        (
            "a missing block size",
            edit(&|v| v["position_set"]["blocks"] = json!([{"norm": "2"}])).to_string(),
            "/position_set/blocks/0/size",
            "missing field `size`",
        ),
        (
            "an unknown field",
            edit(&|v| v["bogus"] = json!(1)).to_string(),
            "/bogus",
            "unknown field `bogus`",
        ),
        (
            "an unknown field of the position set",
            edit(&|v| v["position_set"]["radius"] = json!(1)).to_string(),
            "/position_set/radius",
            "unknown field `radius`",
        ),
        (
            "an unknown field of the input object",
            edit(&|v| v["input"] = json!({"speed": 1, "angular_velocity": [0, 1], "x": 1}))
                .to_string(),
            "/input",
            "",
        ),
        (
            "a string for a number",
            edit(&|v| v["step"] = json!("0.1")).to_string(),
            "/step",
            "invalid type",
        ),
        (
            "a fractional direction count",
            edit(&|v| v["directions"] = json!(8.5)).to_string(),
            "/directions",
            "",
        ),
        (
            "malformed JSON",
            "{not json".into(),
            "",
            "key must be a string",
        ),
    ];
    for (what, body, pointer, detail) in cases {
        let errors = post_text(&server, "/v1/propagate", body, None)
            .await
            .problem(400);
        assert!(
            errors
                .iter()
                .any(|(p, d)| p == pointer && d.contains(detail)),
            "{what}: {errors:?} does not name {pointer:?} with {detail:?}"
        );
    }
    // A figure request with a bad body still gets problem+json.
    let reply = post_text(
        &server,
        "/v1/propagate",
        edit(&|v| v["directions"] = json!(1025)).to_string(),
        Some("image/svg+xml"),
    )
    .await;
    assert_eq!(reply.problem(422)[0].0, "/directions");
    server.stop().await;
}

#[tokio::test]
async fn propagate_bad_input_is_invalid_argument_over_grpc() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    let base = || {
        propagate_pb(&json!({
            "position_set": {"center": [0, 0], "generators": [[0.05, 0], [0, 0.05]]},
            "heading": {"nominal": 0.6, "deviation": 0.3},
            "input": [1.0, 0.5],
            "step": 0.1,
            "directions": 8
        }))
    };
    client
        .propagate(base())
        .await
        .expect("the base request is fine");
    fn set(r: &mut Req) -> &mut pb::Ccg {
        r.position_set.as_mut().unwrap()
    }
    type Req = pb::PropagateRequest;
    type Edit = Box<dyn Fn(&mut Req)>;
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "a NaN centre",
            Box::new(|r: &mut Req| set(r).center[0] = f64::NAN),
            "position_set.center[0]",
        ),
        (
            "an infinite generator entry",
            Box::new(|r: &mut Req| set(r).generators[1].values[0] = f64::INFINITY),
            "position_set.generators[1].values[0]",
        ),
        (
            "a generator with three entries",
            Box::new(|r: &mut Req| set(r).generators[0].values.push(0.0)),
            "position_set.generators[0]",
        ),
        (
            "blocks that do not add up to the generators",
            Box::new(|r: &mut Req| {
                set(r).blocks = vec![pb::Block {
                    norm: "inf".into(),
                    size: 3,
                }]
            }),
            "position_set.blocks",
        ),
        (
            "a bad norm",
            Box::new(|r: &mut Req| {
                set(r).blocks = vec![pb::Block {
                    norm: "1".into(),
                    size: 2,
                }]
            }),
            "position_set.blocks[0].norm",
        ),
        (
            "a NaN heading",
            Box::new(|r: &mut Req| r.heading.as_mut().unwrap().nominal = f64::NAN),
            "heading.nominal",
        ),
        (
            "an infinite step",
            Box::new(|r: &mut Req| r.step = f64::INFINITY),
            "step",
        ),
        (
            "directions above the limit",
            Box::new(|r: &mut Req| r.directions = Some(1025)),
            "directions",
        ),
        (
            "an unknown model",
            Box::new(|r: &mut Req| r.model = Some("bogus".into())),
            "model",
        ),
        (
            "no position set",
            Box::new(|r: &mut Req| r.position_set = None),
            "position_set",
        ),
        (
            "no heading",
            Box::new(|r: &mut Req| r.heading = None),
            "heading",
        ),
        ("no input", Box::new(|r: &mut Req| r.input = None), "input"),
        (
            "an input with one entry",
            Box::new(|r: &mut Req| {
                r.input = Some(pb::propagate_request::Input::Known(pb::Vector {
                    values: vec![1.0],
                }))
            }),
            "input",
        ),
    ];
    for (what, edit, field) in cases {
        let mut req = base();
        edit(&mut req);
        let status = client.propagate(req).await.unwrap_err();
        let fields = violations(&status);
        assert!(
            fields.iter().any(|f| f == field),
            "{what}: {fields:?} does not name {field}"
        );
    }
    // The input's own fields: the violation names the leaf (`samples`, entry [1]).
    let mut req = base();
    req.input = Some(pb::propagate_request::Input::Uncertain(
        pb::UncertainInput {
            speed: 1.0,
            angular_velocity: vec![0.0, 1.0],
            samples: Some(0),
        },
    ));
    let fields = violations(&client.propagate(req).await.unwrap_err());
    assert!(fields.iter().any(|f| f.ends_with("samples")), "{fields:?}");
    let mut req = base();
    req.input = Some(pb::propagate_request::Input::Known(pb::Vector {
        values: vec![1.0, f64::NAN],
    }));
    let fields = violations(&client.propagate(req).await.unwrap_err());
    assert!(fields.iter().any(|f| f.ends_with("[1]")), "{fields:?}");
    server.stop().await;
}

// ---------------------------------------------------------------------------------------
// POST /v1/verify and Verify.

fn verify_request(error_bound: &str, samples: u64, seed: u64) -> Value {
    json!({
        "state": {"center": [0, 0, 1.2566370614359172],
                  "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        "reference": [0.15, 2],
        "walls": {"x_max": 0.22},
        "config": {"horizon": 4, "error_bound": error_bound},
        "samples": samples,
        "seed": seed
    })
}

#[tokio::test]
async fn verify_gives_the_same_bits_over_rest_and_grpc() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    for (name, request) in [
        (
            "verify_default",
            serde_json::from_str::<Value>(VERIFY_DEFAULT).unwrap(),
        ),
        ("sound", verify_request("sound", 3000, 5)),
        ("tight", verify_request("tight", 1000, 2)),
    ] {
        let rest = ok(&server, "/v1/verify", &request).await;
        let grpc = client
            .verify(verify_pb(&request))
            .await
            .unwrap_or_else(|s| panic!("{name}: {s:?}"))
            .into_inner();
        assert_same_bits(&rest, &verify_json(&grpc), name, CLOCKS);
        // The plan is the one POST /v1/plan gives for the same plan fields.
        let mut plan_req = request.clone();
        for k in ["samples", "seed"] {
            plan_req.as_object_mut().unwrap().remove(k);
        }
        let plan = ok(&server, "/v1/plan", &plan_req).await;
        assert_same_bits(&rest["plan"], &plan, &format!("{name} plan"), CLOCKS);
    }
    server.stop().await;
}

#[tokio::test]
async fn verify_reports_what_each_error_bound_claims() {
    let server = TestServer::default().await;
    // Sound: Algorithm 1's valid bound; every sample stays in its set at every j.
    let sound = ok(&server, "/v1/verify", &verify_request("sound", 5000, 1)).await;
    assert_eq!(sound["plan"]["status"], "optimal");
    assert_eq!(sound["tube_error_bound"], "sound");
    let per_step = sound["per_step"].as_array().unwrap();
    assert_eq!(per_step.len(), 5, "j = 0..N");
    for c in per_step {
        assert_eq!(c["inside_planned"], 1.0, "{c}");
        assert_eq!(c["inside_tube"], 1.0, "{c}");
        assert_eq!(c["worst_excursion"], 0.0, "{c}");
    }
    assert_eq!(sound["wall_crossings"], 0);

    // Thesis: the reading that reproduces the tables is not a bound, and sampling shows it.
    let thesis = ok(&server, "/v1/verify", &verify_request("thesis", 5000, 1)).await;
    assert_eq!(thesis["tube_error_bound"], "thesis");
    let per_step = thesis["per_step"].as_array().unwrap();
    assert_eq!(
        per_step[0]["inside_planned"], 1.0,
        "X_k holds its own samples"
    );
    let mut escaped = 0;
    for c in per_step {
        for k in ["inside_planned", "inside_tube", "worst_excursion"] {
            let x = c[k].as_f64().unwrap();
            assert!(x.is_finite() && x >= 0.0, "{k} = {x}");
        }
        let inside = c["inside_planned"].as_f64().unwrap();
        let excursion = c["worst_excursion"].as_f64().unwrap();
        assert!(inside <= 1.0 && c["inside_tube"].as_f64().unwrap() <= 1.0);
        if inside < 1.0 {
            escaped += 1;
            assert!(excursion > 0.0, "samples outside at {c} but no excursion");
            assert!(c["excursion_planned"].as_f64().unwrap() > 0.0, "{c}");
        }
    }
    assert!(
        escaped > 0,
        "the thesis bound lets samples out: {per_step:?}"
    );

    // A seed repeats its report; another seed draws other samples.
    let again = ok(&server, "/v1/verify", &verify_request("thesis", 5000, 1)).await;
    assert_same_bits(&thesis, &again, "the same seed", CLOCKS);
    let other = ok(&server, "/v1/verify", &verify_request("thesis", 5000, 2)).await;
    assert_ne!(
        thesis["per_step"], other["per_step"],
        "another seed gives other fractions"
    );
    server.stop().await;
}

#[tokio::test]
async fn verify_bad_input_names_the_field() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    let base = verify_request("sound", 100, 0);
    for samples in [0, 100_001] {
        let mut body = base.clone();
        body["samples"] = json!(samples);
        let errors = post(&server, "/v1/verify", &body).await.problem(422);
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert_eq!(errors[0].0, "/samples");
        assert!(
            errors[0].1.contains("100000"),
            "the limit is stated: {errors:?}"
        );
        let status = client.verify(verify_pb(&body)).await.unwrap_err();
        assert_eq!(violations(&status), vec!["samples".to_string()]);
    }
    // Too much work for one check (the plan itself is fine): 422 at /samples.
    let mut body = base.clone();
    body["samples"] = json!(100_000);
    body["config"]["horizon"] = json!(64);
    let errors = post(&server, "/v1/verify", &body).await.problem(422);
    assert_eq!(errors[0].0, "/samples");
    assert!(errors[0].1.contains("half-spaces"), "{errors:?}");
    // The plan request's checks apply, all at once.
    let mut body = base.clone();
    body["state"]["center"] = json!([0, 0]);
    body["walls"] = json!({"x_min": 0.3, "x_max": 0.22});
    body["config"]["error_bound"] = json!("loose");
    let errors = post(&server, "/v1/verify", &body).await.problem(422);
    let named: Vec<&str> = errors.iter().map(|(p, _)| p.as_str()).collect();
    for p in ["/state/center", "/walls/x_min", "/config/error_bound"] {
        assert!(named.contains(&p), "{p} in {named:?}");
    }
    // 400s.
    let text = base.to_string().replacen("1.2566370614359172", "1e999", 1);
    let errors = post_text(&server, "/v1/verify", text, None)
        .await
        .problem(400);
    assert_eq!(errors[0].0, "/state/center/2", "{errors:?}");
    let mut body = base.clone();
    body["samplez"] = json!(10);
    let errors = post(&server, "/v1/verify", &body).await.problem(400);
    assert_eq!(errors[0].0, "/samplez");
    let mut body = base.clone();
    body.as_object_mut().unwrap().remove("reference");
    let errors = post(&server, "/v1/verify", &body).await.problem(400);
    assert!(
        errors[0].1.contains("missing field `reference`"),
        "{errors:?}"
    );
    assert_eq!(errors[0].0, "/reference", "{errors:?}");
    let mut body = base.clone();
    body["seed"] = json!(-1);
    let errors = post(&server, "/v1/verify", &body).await.problem(400);
    assert_eq!(errors[0].0, "/seed");

    // gRPC: NaN, a missing state, a missing reference.
    let mut req = verify_pb(&base);
    req.state.as_mut().unwrap().center[2] = f64::NAN;
    let fields = violations(&client.verify(req).await.unwrap_err());
    assert_eq!(fields, vec!["state.center[2]".to_string()]);
    let mut req = verify_pb(&base);
    req.state = None;
    assert_eq!(
        violations(&client.verify(req).await.unwrap_err()),
        vec!["state".to_string()]
    );
    let mut req = verify_pb(&base);
    req.reference.clear();
    assert_eq!(
        violations(&client.verify(req).await.unwrap_err()),
        vec!["reference".to_string()]
    );
    server.stop().await;
}

// ---------------------------------------------------------------------------------------
// Sessions with `measurement.update: intersect` and `failure`.

async fn grpc_session(
    client: &mut Client,
    req: pb::SessionRequest,
) -> (Vec<pb::SessionStep>, pb::SessionSummary) {
    let (steps, summary) = collect_session(client, req).await.unwrap();
    (steps, summary.expect("the stream ends with the summary"))
}

#[tokio::test]
async fn intersect_and_failure_sessions_stream_the_same_over_rest_and_grpc() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    // A failure step whose stuck input drives the vehicle across x_min within the run.
    let (at_step, steps) = (7usize, 20usize);
    let request = json!({
        "scenario": "default",
        "walls": {"x_min": -0.02, "x_max": 0.22},
        "duration": 2.0,
        "measurement": {"update": "intersect", "seed": 11},
        "failure": {"at_step": at_step, "mode": "stuck"}
    });
    // REST, streamed.
    let reply = post_text(
        &server,
        "/v1/sessions",
        request.to_string(),
        Some("application/x-ndjson"),
    )
    .await;
    assert_eq!(reply.status, 200, "{}", reply.text);
    assert_eq!(reply.content_type, "application/x-ndjson");
    let lines: Vec<Value> = reply
        .text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), steps + 1, "a line per step, then the summary");
    // REST, whole: the same run.
    let whole = ok(&server, "/v1/sessions", &request).await;
    for (k, line) in lines[..steps].iter().enumerate() {
        assert_same_bits(line, &whole["steps"][k], &format!("whole step {k}"), CLOCKS);
    }
    assert_same_bits(
        &lines[steps]["metrics"],
        &whole["metrics"],
        "whole metrics",
        CLOCKS,
    );
    // gRPC.
    let (grpc_steps, summary) = grpc_session(&mut client, session_pb(&request)).await;
    assert_eq!(grpc_steps.len(), steps);
    for (k, (line, s)) in lines.iter().zip(&grpc_steps).enumerate() {
        assert_same_bits(line, &step_json(s), &format!("step {k}"), CLOCKS);
    }
    let final_state = zonotope_json(summary.final_state.as_ref().unwrap());
    assert_same_bits(
        &lines[steps]["final_state"],
        &final_state,
        "final_state",
        CLOCKS,
    );
    let metrics = summary.metrics.as_ref().unwrap();
    assert_same_bits(
        &lines[steps]["metrics"],
        &metrics_json(metrics),
        "metrics",
        CLOCKS,
    );

    // What the stream says: the true state and its measurement at every step, the
    // measurement within the box G_M = 0.01 I around the true state; the failure from
    // `at_step` on, holding the last applied input; the failure metrics.
    for (k, line) in lines[..steps].iter().enumerate() {
        let x = f64s(&line["true_state"]);
        let y = f64s(&line["measurement"]);
        assert_eq!((x.len(), y.len()), (3, 3), "step {k}");
        for i in 0..3 {
            assert!(
                (y[i] - x[i]).abs() <= 0.01 + 1e-15,
                "step {k}: y {y:?}, x {x:?}"
            );
        }
        let applied = line["applied"].as_str().unwrap();
        if k < at_step {
            assert_ne!(applied, "failure", "step {k}");
        } else {
            assert_eq!(applied, "failure", "step {k}");
            assert_eq!(
                line["control"],
                lines[at_step - 1]["control"],
                "stuck at step {k}"
            );
        }
    }
    assert_eq!(
        f64s(&lines[0]["true_state"]),
        vec![0.0, 0.0, 1.2566370614359172],
        "the vehicle starts at the scenario's centre"
    );
    let m = &lines[steps]["metrics"];
    assert_eq!(m["steps"], steps);
    assert_eq!(m["estimate_resets"], 0);
    assert_eq!(f64s(&m["mean_width"]).len(), 3);
    let first = m["failure_first_crossing_step"]
        .as_u64()
        .expect("the stuck vehicle reaches x_min");
    assert!(
        first as usize > at_step && (first as usize) <= steps,
        "{first}"
    );
    assert!(m["failure_min_clearance_horizon"].as_f64().is_some());
    assert!(m["failure_min_true_clearance_horizon"].as_f64().is_some());
    let failure = metrics
        .failure
        .as_ref()
        .expect("gRPC carries the failure outcome");
    assert_eq!(failure.first_crossing_step, Some(first));

    // The seed makes the noise repeatable; another seed measures differently.
    let (again, _) = grpc_session(&mut client, session_pb(&request)).await;
    assert_eq!(again, grpc_steps);
    let mut other = request.clone();
    other["measurement"]["seed"] = json!(12);
    let (other_steps, _) = grpc_session(&mut client, session_pb(&other)).await;
    assert_ne!(other_steps[1].measurement, grpc_steps[1].measurement);
    assert_eq!(
        other_steps[0].true_state, grpc_steps[0].true_state,
        "the noise moves the measurement, not the start"
    );

    // Without intersect or failure, neither the step fields nor the failure metrics appear.
    let plain = ok(&server, "/v1/sessions", &json!({"duration": 0.3})).await;
    for s in plain["steps"].as_array().unwrap() {
        assert!(
            s.get("true_state").is_none() && s.get("measurement").is_none(),
            "{s}"
        );
    }
    assert!(plain["metrics"]
        .get("failure_first_crossing_step")
        .is_none());
    let (plain_steps, plain_summary) =
        grpc_session(&mut client, session_pb(&json!({"duration": 0.3}))).await;
    assert!(plain_steps.iter().all(|s| s.true_state.is_none()));
    assert!(plain_summary.metrics.unwrap().failure.is_none());
    server.stop().await;
}

#[tokio::test]
async fn bad_session_options_name_the_field() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    for (body, pointer, field) in [
        (
            json!({"measurement": {"update": "merge"}}),
            "/measurement/update",
            "measurement.update",
        ),
        (
            json!({"duration": 1.0, "failure": {"at_step": 10, "mode": "stuck"}}),
            "/failure/at_step",
            "failure.at_step",
        ),
        (
            json!({"failure": {"at_step": 1, "mode": "flat"}}),
            "/failure/mode",
            "failure.mode",
        ),
    ] {
        let errors = post(&server, "/v1/sessions", &body).await.problem(422);
        assert!(
            errors.iter().any(|(p, _)| p == pointer),
            "{body}: {errors:?}"
        );
        let status = client
            .run_session(session_pb(&body))
            .await
            .map(|_| ())
            .err();
        let status = match status {
            Some(s) => s,
            None => {
                // The error may come as the stream's first message instead.
                let mut stream = client
                    .run_session(session_pb(&body))
                    .await
                    .unwrap()
                    .into_inner();
                stream.message().await.unwrap_err()
            }
        };
        let fields = violations(&status);
        assert!(fields.iter().any(|f| f == field), "{body}: {fields:?}");
    }
    for (body, pointer) in [
        (json!({"failure": {"at_step": 1}}), "/failure/mode"),
        (
            json!({"failure": {"at_step": -1, "mode": "zero"}}),
            "/failure/at_step",
        ),
        (json!({"measurement": {"seed": "x"}}), "/measurement/seed"),
        (
            json!({"failure": {"at_step": 1, "mode": "zero", "x": 0}}),
            "/failure/x",
        ),
    ] {
        let errors = post(&server, "/v1/sessions", &body).await.problem(400);
        assert_eq!(errors[0].0, pointer, "{body}: {errors:?}");
    }
    server.stop().await;
}
