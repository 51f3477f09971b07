//! The vehicle's footprint (issue 28 part 4, docs/footprint.md): every wall and obstacle row
//! covers the body rotated over the set's heading range, so no body of a state in any set
//! touches anything at any instant.
//!
//! Monte-Carlo, apart from the planner's bounds: states drawn in every predicted set
//! X_{k+j} of every applied plan (extremal and random vertices, uniform points), driven
//! through the exact unicycle by the plan's input u_{k+j} for one step of h, the body placed
//! at `INSTANTS` + 1 instants by its own rotation here, checked against every wall (its
//! vertices) and obstacle (the separating-axis test of `support::collide`). With the
//! footprint planned for: no body touches. Planned as a point (the negative control): the
//! same bodies touch.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use zonoplan::core::config::Walls;
use zonoplan::core::footprint::Footprint;
use zonoplan::core::session::{Certificate, SessionSpec, SessionStep};
use zonoplan::core::unicycle::{flow, State};
use zonoplan::core::world::Obstacle;

use crate::support::collide::touches;
use crate::support::grpc::{default_plan, violations};
use crate::support::http::{ok, post};
use crate::support::requests::{plan_request, scenario_request, serve_session};
use crate::support::sample::starts;
use crate::support::TestServer;

/// Sub-intervals per step of h: 21 instants, both ends included.
const INSTANTS: usize = 20;

/// A 5 cm by 2 cm body, 3 cm ahead of the reference point and 2 cm behind it (the thesis's
/// world is centimetres wide).
fn rectangle() -> Footprint {
    Footprint::Polygon {
        vertices: vec![[-0.02, -0.01], [0.03, -0.01], [0.03, 0.01], [-0.02, 0.01]],
    }
}

/// The body at pose x, by its own rotation (a disc as its inscribed 64-gon).
fn body(f: &Footprint, x: &State) -> Vec<[f64; 2]> {
    let (s, c) = x[2].sin_cos();
    let place = |q: &[f64; 2]| [x[0] + c * q[0] - s * q[1], x[1] + s * q[0] + c * q[1]];
    match f {
        Footprint::Point => vec![[x[0], x[1]]],
        Footprint::Disc { radius } => (0..64)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 64.0;
                [x[0] + radius * a.cos(), x[1] + radius * a.sin()]
            })
            .collect(),
        Footprint::Polygon { vertices } => vertices.iter().map(place).collect(),
    }
}

fn body_touches(b: &[[f64; 2]], walls: &Walls, obstacles: &[Obstacle], t: f64) -> bool {
    b.iter().any(|p| {
        walls.x_max.is_some_and(|q| p[0] >= q)
            || walls.x_min.is_some_and(|o| p[0] <= o)
            || walls.y_max.is_some_and(|q| p[1] >= q)
            || walls.y_min.is_some_and(|o| p[1] <= o)
    }) || obstacles.iter().any(|o| touches(b, o, t))
}

/// Bodies drawn and bodies that touched, over every predicted step of every applied plan.
fn touching_bodies(spec: &SessionSpec, steps: &[SessionStep], f: &Footprint) -> (usize, usize) {
    let h = spec.config.step;
    let mut rng = ChaCha8Rng::seed_from_u64(0x28);
    let (mut drawn, mut touching) = (0, 0);
    for s in steps.iter().filter(|s| s.certificate == Certificate::Plan) {
        let (Some(predicted), Some(controls)) = (&s.plan.qp.predicted, &s.plan.qp.controls) else {
            continue;
        };
        for (j, (set, u)) in predicted.iter().zip(controls).enumerate() {
            let t0 = s.time + j as f64 * h;
            for x0 in starts(set, &mut rng, 8, 4) {
                for i in 0..=INSTANTS {
                    let tau = h * i as f64 / INSTANTS as f64;
                    drawn += 1;
                    let b = body(f, &flow(&x0, u, tau));
                    if body_touches(&b, &spec.walls, &spec.obstacles, t0 + tau) {
                        touching += 1;
                    }
                }
            }
        }
    }
    (drawn, touching)
}

fn run(name: &str, planned_for: &Footprint) -> (SessionSpec, Vec<SessionStep>) {
    let mut req = scenario_request(name, Some("tight"), None);
    req.spec.config.footprint = planned_for.clone();
    let (steps, _) = serve_session(&req);
    (req.spec, steps)
}

#[test]
fn no_body_of_any_predicted_set_touches_anything_at_any_instant() {
    for (name, f) in [
        ("horizon6-wall-0.15", rectangle()),
        ("slalom", rectangle()),
        ("disc-field", rectangle()),
        ("crossing", rectangle()),
        ("thin-wall-waypoints", Footprint::Disc { radius: 0.015 }),
        ("doorway", Footprint::Disc { radius: 0.01 }),
    ] {
        let (spec, steps) = run(name, &f);
        let planned = steps
            .iter()
            .filter(|s| s.certificate == Certificate::Plan)
            .count();
        let (drawn, touching) = touching_bodies(&spec, &steps, &f);
        println!(
            "{name} ({}): {planned} of {} steps planned, {drawn} bodies, {touching} touching",
            f.kind(),
            steps.len()
        );
        assert!(planned * 2 > steps.len(), "{name}: {planned} planned");
        assert!(drawn > 10_000, "{name}: {drawn}");
        assert_eq!(touching, 0, "{name}");
    }
}

#[test]
fn planned_as_a_point_the_same_bodies_touch() {
    let f = rectangle();
    let mut found = 0;
    for name in ["horizon6-wall-0.15", "slalom"] {
        let (spec, steps) = run(name, &Footprint::Point);
        let (drawn, touching) = touching_bodies(&spec, &steps, &f);
        println!("{name} planned as a point: {drawn} bodies, {touching} touching");
        found += touching;
    }
    assert!(found > 0);
}

#[test]
fn the_metrics_measure_the_body() {
    // Every step's clearance is the body's: below the reference point's by at least the
    // body's least reach (1 cm sideways), and by at most its greatest (hypot(3, 1) cm, its
    // cover 0.5 % more), for the very sets the session produced.
    let f = rectangle();
    let (spec, steps) = run("horizon6-wall-0.15", &f);
    let body = spec.world();
    let point = body.clone().with_footprint(Footprint::Point);
    let reach = f.reach() / (std::f64::consts::PI / 32.0).cos();
    for s in &steps {
        let (b, p) = (
            body.clearance(s.time, &s.state).unwrap(),
            point.clearance(s.time, &s.state).unwrap(),
        );
        assert!(
            b <= p - 0.01 + 1e-12 && b >= p - reach - 1e-12,
            "k = {}: {b} vs {p}",
            s.k
        );
    }
    let least = steps
        .iter()
        .filter_map(|s| s.clearance)
        .fold(f64::INFINITY, f64::min);
    println!("the body's least clearance {least}");
    assert!((0.0..0.01).contains(&least), "{least}");
}

/// A plan request's JSON with `footprint` in its config.
fn plan_with(footprint: Value) -> Value {
    let mut body = plan_request();
    body["config"]["footprint"] = footprint;
    body
}

#[tokio::test]
async fn a_disc_footprint_keeps_every_predicted_set_its_radius_from_the_wall() {
    let server = TestServer::default().await;
    let r = 0.02;
    let body = plan_with(json!({"kind": "disc", "radius": r}));
    let wall = body["walls"]["x_max"]
        .as_f64()
        .expect("the example has a wall");
    let reply = ok(&server, "/v1/plan", &body).await;
    for (j, set) in reply["predicted"]
        .as_array()
        .expect("sets")
        .iter()
        .enumerate()
    {
        let cx = set["center"][0].as_f64().unwrap();
        let rx: f64 = set["generators"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g[0].as_f64().unwrap().abs())
            .sum();
        assert!(
            cx + rx + r <= wall + 1e-9,
            "j = {j}: {} > {wall}",
            cx + rx + r
        );
    }
}

#[tokio::test]
async fn bad_footprints_are_422_naming_the_field_on_rest_and_grpc() {
    let server = TestServer::default().await;
    for (footprint, field) in [
        (json!({"kind": "wheel"}), "/config/footprint/kind"),
        (
            json!({"kind": "disc", "radius": -0.1}),
            "/config/footprint/radius",
        ),
        (json!({"kind": "disc"}), "/config/footprint/radius"),
        (
            json!({"kind": "polygon", "vertices": [[0, 0], [1, 0], [0.2, 0.2], [0, 1]]}),
            "/config/footprint/vertices",
        ),
        (
            json!({"kind": "polygon", "vertices": [[0, 0], [1, 0]]}),
            "/config/footprint/vertices",
        ),
        (
            json!({"kind": "polygon", "vertices": [[0, 0], [1e3, 0], [0, 1]]}),
            "/config/footprint/vertices/1/0",
        ),
    ] {
        let problem = post(&server, "/v1/plan", &plan_with(footprint.clone()))
            .await
            .problem(422);
        assert!(
            problem.iter().any(|(p, _)| p == field),
            "{footprint}: {problem:?}"
        );
    }
    // A body that already touches an obstacle at the start is refused, naming it.
    let mut body = plan_with(json!({"kind": "disc", "radius": 0.05}));
    let x = body["state"]["center"][0].as_f64().unwrap();
    let y = body["state"]["center"][1].as_f64().unwrap();
    body["obstacles"] = json!([{"kind": "disc", "center": [x + 0.065, y], "radius": 0.01}]);
    let problem = post(&server, "/v1/plan", &body).await.problem(422);
    assert!(
        problem.iter().any(|(p, _)| p == "/obstacles/0"),
        "{problem:?}"
    );

    let mut grpc = crate::support::grpc::planner(&server).await;
    let mut req = default_plan();
    req.config.get_or_insert_with(Default::default).footprint =
        Some(zonoplan::grpc::pb::Footprint {
            kind: "polygon".into(),
            radius: None,
            vertices: vec![],
        });
    let status = grpc.plan(req).await.expect_err("no vertices");
    assert_eq!(status.code(), tonic::Code::InvalidArgument);
    assert!(
        violations(&status).iter().any(|v| v.contains("footprint")),
        "{status:?}"
    );
    server.stop().await;
}

/// Passive safety with a body: a wall beyond the reference point's reach over the failure
/// window but within the body's (a 1 m disc, 2.15 m ahead, the vehicle at up to 1 m/s for
/// 1.8 s) still gets its rows, so no stuck continuation of any predicted set brings the body
/// to the wall. (The rows of walls out of reach are pruned; the reach must count the body.)
#[test]
fn passive_rows_count_the_body_in_what_a_failure_can_reach() {
    use zonoplan::core::unicycle::flow;
    use zonoplan::service::PlannerService;

    let body = json!({
        "state": {"center": [0.0, 0.0, 0.0], "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        "reference": [10.0, 0.0],
        "walls": {"x_max": 2.15},
        "config": {"horizon": 6, "operating_point": {"input": [0.0, 0.0]},
                   "input_limits": {"dv_max": 1.0, "dw_max": 0.785},
                   "passive_safety": {"failures": ["stuck"], "horizon": 0.6},
                   "footprint": {"kind": "disc", "radius": 1.0}}
    });
    let wire: zonoplan::api::json::PlanRequestJson = serde_json::from_value(body).unwrap();
    let req = zonoplan::service::PlanRequest::try_from(wire).unwrap();
    let step = PlannerService::default().plan(&req).expect("a plan");
    let (Some(predicted), Some(controls)) = (&step.qp.predicted, &step.qp.controls) else {
        panic!("no plan: {:?}", step.qp.outcome);
    };
    let mut rng = ChaCha8Rng::seed_from_u64(0x28c);
    let (h, window) = (0.1, 7);
    let mut worst = f64::NEG_INFINITY;
    for (set, u) in predicted.iter().zip(controls) {
        for x0 in starts(set, &mut rng, 8, 4) {
            for i in 0..=window * INSTANTS {
                let x = flow(&x0, u, h * i as f64 / INSTANTS as f64);
                worst = worst.max(x[0] + 1.0 - 2.15);
            }
        }
    }
    println!("the body's front stays {:.4} m from the wall", -worst);
    assert!(worst < 0.0, "the body crosses the wall by {worst} m");
}
