//! Obstacles, moving obstacles and paths (docs/api.md, "Obstacles, time and paths"),
//! measured: the obstacle presets reach their goals and no set touches an obstacle at its
//! time (by the independent check of `support::collide`), Monte-Carlo samples of the exact
//! unicycle never enter one, the check bites when the obstacle rows are dropped, random
//! worlds give only safe plans or `infeasible`, REST and gRPC agree bit for bit, and every
//! validation rule names its field over both transports.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use zonoplan::api::json::{PlanRequestJson, SessionRequestJson};
use zonoplan::core::config::{ErrorBoundMode, PlannerConfig, Walls};
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::geometry::convex_hull;
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::planner::Planner;
use zonoplan::core::session::{SessionOutcome, SessionStep};
use zonoplan::core::unicycle::{flow, State};
use zonoplan::core::world::{Obstacle, World};
use zonoplan::core::zonotope::Zonotope;
use zonoplan::grpc::{convert, pb};
use zonoplan::service::request::SessionRequest;

use crate::support::collide::{point_in, position_polygon, touches};
use crate::support::grpc::{collect_session, planner};
use crate::support::http::{ok, post};
use crate::support::requests::{scenario_request, serve_session, session_request};
use crate::support::sample::{dv, state_of};
use crate::support::TestServer;

const PRESETS: [&str; 5] = [
    "diagonal-wall",
    "slalom",
    "doorway",
    "disc-field",
    "crossing",
];

/// Every (k, obstacle index) where X_k touches an obstacle at time k·h, the final set
/// included, by the independent check.
fn contacts(
    steps: &[SessionStep],
    outcome: &SessionOutcome,
    obstacles: &[Obstacle],
    h: f64,
) -> Vec<(usize, usize)> {
    let sets = steps
        .iter()
        .map(|s| (s.k, &s.state))
        .chain(std::iter::once((steps.len(), &outcome.final_state)));
    let mut out = Vec::new();
    for (k, set) in sets {
        let polygon = position_polygon(set);
        for (i, o) in obstacles.iter().enumerate() {
            if touches(&polygon, o, k as f64 * h) {
                out.push((k, i));
            }
        }
    }
    out
}

#[test]
fn every_obstacle_preset_is_collision_free_in_sound_and_tight_and_reaches_its_goal_in_tight() {
    println!(
        "{:<14} {:<6} {:>9} {:>6} {:>11} {:>10} {:>10} {:>5}",
        "preset", "mode", "e_p (m)", "t(e_p)", "infeasible", "clearance", "QPs/step", "hits"
    );
    for name in PRESETS {
        // `thesis` is reported for comparison only: its bound is not valid.
        for mode in ["tight", "sound", "thesis"] {
            let req = scenario_request(name, Some(mode), None);
            let spec = &req.spec;
            let (steps, outcome) = serve_session(&req);
            let m = &outcome.metrics;
            let found = contacts(&steps, &outcome, &spec.obstacles, spec.config.step);
            let clearance = m.min_clearance.expect("obstacles give a clearance");
            println!(
                "{name:<14} {mode:<6} {:>9.5} {:>6} {:>11} {:>10.5} {:>10.2} {:>5}",
                m.min_position_error,
                m.min_error_step,
                m.infeasible_steps,
                clearance,
                m.qp_solves as f64 / m.steps as f64,
                found.len()
            );
            // The metrics measure each step's swept set (X_k to X_{k+1} in continuous time),
            // which contains both samples: they count at least every state the independent
            // sample-time check finds touching, and the sample-time clearance bounds theirs.
            let touching = {
                let mut ks: Vec<usize> = found.iter().map(|f| f.0).collect();
                ks.dedup();
                ks.len()
            };
            assert!(m.violations >= touching, "{name} {mode}");
            let at_samples = steps
                .iter()
                .filter_map(|s| spec.world().clearance(s.time, &s.state))
                .fold(f64::INFINITY, f64::min);
            assert!(clearance <= at_samples, "{name} {mode}");
            println!("  swept violations {}", m.violations);
            if mode == "thesis" {
                continue;
            }
            // Every set is clear at its sample, and every swept set between two samples
            // (the swept rows of `sound` and `tight`): no violation in continuous time.
            assert!(
                found.is_empty(),
                "{name} {mode}: sets touch obstacles at {found:?}"
            );
            assert!(at_samples >= 0.0, "{name} {mode}: clearance {at_samples}");
            assert_eq!(m.violations, 0, "{name} {mode}");
            assert!(
                clearance >= 0.0,
                "{name} {mode}: swept clearance {clearance}"
            );
            if mode == "tight" {
                assert!(
                    m.min_position_error <= 0.05,
                    "{name}: e_p = {}",
                    m.min_position_error
                );
                assert_eq!(m.infeasible_steps, 0, "{name}");
            }
        }
    }
}

/// Samples of X_k driven by each step's plan through the exact unicycle; the positions at
/// k + j, j = 1..N, checked against the obstacles at time (k + j)·h. Returns (trajectories,
/// positions inside an obstacle).
fn sample_plans(
    steps: &[SessionStep],
    obstacles: &[Obstacle],
    h: f64,
    per_step: usize,
) -> (usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(0x0b57);
    let (mut trajectories, mut hits) = (0, 0);
    for s in steps {
        let Some(controls) = s.plan.qp.controls.as_ref() else {
            continue;
        };
        if s.plan.qp.outcome != SolveOutcome::Optimal {
            continue;
        }
        let g = s.state.generators();
        let m = g.ncols();
        for i in 0..per_step {
            // Vertices first (where the sets are widest), then uniform coefficients.
            let xi: Vec<f64> = (0..m)
                .map(|c| {
                    if i < 1 << m {
                        if (i >> c) & 1 == 1 {
                            1.0
                        } else {
                            -1.0
                        }
                    } else {
                        rng.random_range(-1.0..=1.0)
                    }
                })
                .collect();
            let mut x: State = state_of(&s.state.point_at(&dv(&xi)));
            for (j, u) in controls.iter().enumerate() {
                x = flow(&x, u, h);
                let t = (s.k + j + 1) as f64 * h;
                if obstacles.iter().any(|o| point_in([x[0], x[1]], o, t)) {
                    hits += 1;
                }
            }
            trajectories += 1;
        }
    }
    (trajectories, hits)
}

#[test]
fn sampled_states_driven_by_the_plans_never_enter_an_obstacle() {
    for name in PRESETS {
        for mode in ["tight", "sound"] {
            let req = scenario_request(name, Some(mode), None);
            let (steps, _) = serve_session(&req);
            let planned = steps
                .iter()
                .filter(|s| s.plan.qp.outcome == SolveOutcome::Optimal)
                .count();
            // At least 100 000 trajectories per preset and mode.
            let per_step = 100_000usize.div_ceil(planned.max(1));
            let (n, hits) =
                sample_plans(&steps, &req.spec.obstacles, req.spec.config.step, per_step);
            println!("{name} {mode}: {n} sampled trajectories, {hits} positions in an obstacle");
            assert!(n >= 100_000 || planned == 0, "{name} {mode}: {n}");
            assert_eq!(hits, 0, "{name} {mode}");
        }
    }
}

/// The contacts of a run with the obstacles of `preset` (which the run may not have seen).
fn contacts_with(
    preset: &SessionRequest,
    steps: &[SessionStep],
    outcome: &SessionOutcome,
) -> Vec<(usize, usize)> {
    contacts(
        steps,
        outcome,
        &preset.spec.obstacles,
        preset.spec.config.step,
    )
}

fn preset_without(name: &str, obstacles: Value) -> SessionRequest {
    session_request(json!({"scenario": name, "obstacles": obstacles}))
}

#[test]
fn without_the_obstacle_rows_slalom_and_crossing_collide_so_the_check_bites() {
    for name in ["slalom", "crossing"] {
        let preset = scenario_request(name, None, None);
        let blind = preset_without(name, json!([]));
        let (steps, outcome) = serve_session(&blind);
        let found = contacts_with(&preset, &steps, &outcome);
        println!("{name} without obstacle rows: contacts {found:?}");
        assert!(!found.is_empty(), "{name}: the blind run should collide");
        // The sampled check bites too.
        let (_, hits) = sample_plans(&steps, &preset.spec.obstacles, preset.spec.config.step, 64);
        assert!(hits > 0, "{name}: no sample entered an obstacle");
    }
    // A plan that sees the crossing box but not its motion meets it.
    let preset = scenario_request("crossing", None, None);
    let frozen = preset_without(
        "crossing",
        json!([{"kind": "polygon", "vertices": [[-0.6, 0.9], [-0.4, 0.9], [-0.4, 1.1], [-0.6, 1.1]]}]),
    );
    let (steps, outcome) = serve_session(&frozen);
    let found = contacts_with(&preset, &steps, &outcome);
    assert!(!found.is_empty(), "ignoring the motion should collide");
}

#[test]
fn a_path_passes_the_obstacle_on_the_side_its_waypoints_say() {
    // A box straight across the way: with waypoints to its left the run ends at the goal
    // having passed left of the box; to its right, right of it.
    let box_ = json!([{"kind": "polygon", "vertices": [[-0.1, 0.9], [0.3, 0.9], [0.3, 1.1], [-0.1, 1.1]]}]);
    for (side, x) in [("left", -0.2), ("right", 0.4)] {
        let req = session_request(json!({
            "scenario": "doorway", "obstacles": box_, "duration": 10.0,
            "path": {"waypoints": [[x, 0.8], [x, 1.2], [0.1, 2.0]], "switch_radius": 0.1}
        }));
        let (steps, outcome) = serve_session(&req);
        let m = &outcome.metrics;
        assert_eq!(m.violations, 0, "{side}");
        assert!(
            m.min_position_error <= 0.05,
            "{side}: e_p {}",
            m.min_position_error
        );
        let beside = steps
            .iter()
            .find(|s| (s.state.center()[1] - 1.0).abs() < 0.05)
            .expect("passes y = 1");
        let cx = beside.state.center()[0];
        if side == "left" {
            assert!(cx < -0.1, "passed at x = {cx}");
        } else {
            assert!(cx > 0.3, "passed at x = {cx}");
        }
        // The targets follow the waypoints in order.
        let targets: Vec<[f64; 2]> = steps.iter().map(|s| s.target).collect();
        assert_eq!(targets[0], [x, 0.8]);
        assert_eq!(*targets.last().unwrap(), [0.1, 2.0]);
    }
}

/// A random obstacle: a convex polygon (hull of random points), a disc or a half-plane,
/// within about a metre of the start, sometimes moving.
fn random_obstacle(rng: &mut ChaCha8Rng) -> Option<Obstacle> {
    let centre = [rng.random_range(-0.6..0.6), rng.random_range(0.1..1.2)];
    let velocity = if rng.random_bool(0.3) {
        [rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3)]
    } else {
        [0.0, 0.0]
    };
    match rng.random_range(0..3) {
        0 => {
            let points: Vec<[f64; 2]> = (0..rng.random_range(3..9))
                .map(|_| {
                    [
                        centre[0] + rng.random_range(-0.15..0.15),
                        centre[1] + rng.random_range(-0.15..0.15),
                    ]
                })
                .collect();
            Obstacle::polygon(&convex_hull(&points), velocity).ok()
        }
        1 => Obstacle::disc(centre, rng.random_range(0.01..0.15), velocity).ok(),
        _ => {
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let n = [a.cos(), a.sin()];
            // The start's side, 3 to 50 cm away.
            Obstacle::half_plane(n, rng.random_range(0.03..0.5)).ok()
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, .. ProptestConfig::default() })]

    /// Random worlds that leave the start clear: an `optimal` plan's predicted sets are
    /// clear of every obstacle at their times; the only other answer is `infeasible`.
    #[test]
    fn plans_in_random_worlds_are_clear_or_infeasible(seed in any::<u64>(), tight in any::<bool>(), count in 1usize..8) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start = Zonotope::new(
            dv(&[0.0, 0.0, rng.random_range(0.0..std::f64::consts::TAU)]),
            nalgebra::DMatrix::from_diagonal_element(3, 3, 0.01),
        ).unwrap();
        let time = rng.random_range(0.0..3.0);
        let obstacles: Vec<Obstacle> = (0..count).filter_map(|_| random_obstacle(&mut rng)).collect();
        let world = World::new(Walls::default(), obstacles.clone());
        prop_assume!(world.obstacle_clearances(time, &start).iter().all(|&d| d > 0.0));
        let config = PlannerConfig {
            horizon: rng.random_range(2..9),
            error_bound: if tight { ErrorBoundMode::Tight } else { ErrorBoundMode::Sound },
            ..PlannerConfig::default()
        };
        let h = config.step;
        let goal = [rng.random_range(-1.0..1.0), rng.random_range(0.0..2.0)];
        let mut planner = Planner::new(config, goal, world, QpSettings::default());
        planner.set_time(time);
        let x_op = planner.operating_state(&start, None);
        let step = planner.plan(&start, &x_op);
        match step.outcome() {
            SolveOutcome::Optimal => {
                let sets = step.qp.predicted.as_ref().expect("an optimal plan has sets");
                for (j, set) in sets.iter().enumerate() {
                    let polygon = position_polygon(set);
                    for (i, o) in obstacles.iter().enumerate() {
                        prop_assert!(
                            !touches(&polygon, o, time + j as f64 * h),
                            "X_{{k+{}}} touches obstacle {} ({:?})", j, i, o
                        );
                    }
                }
            }
            SolveOutcome::Infeasible => {}
            other => prop_assert!(false, "unexpected outcome {:?}", other),
        }
    }
}

#[tokio::test]
async fn an_obstacle_session_gives_the_same_bits_over_rest_and_grpc() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    for name in ["crossing", "slalom"] {
        let body = json!({"scenario": name});
        let rest: Value = ok(&server, "/v1/sessions", &body).await;
        let wire: SessionRequestJson = serde_json::from_value(body).unwrap();
        let (steps, summary) = collect_session(&mut client, convert::session_request_out(&wire))
            .await
            .unwrap();
        let rest_steps: Vec<pb::SessionStep> = rest["steps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| convert::session_step(&serde_json::from_value(s.clone()).unwrap()))
            .collect();
        assert_eq!(rest_steps.len(), steps.len(), "{name}");
        for (a, b) in rest_steps.iter().zip(&steps) {
            assert_eq!(a, b, "{name} step {}", a.k);
        }
        let mut m = summary.unwrap().metrics.unwrap();
        let mut r = convert::metrics(&serde_json::from_value(rest["metrics"].clone()).unwrap());
        // Wall-clock time differs between two runs; everything else is the same bits.
        (m.elapsed_ms, r.elapsed_ms) = (0.0, 0.0);
        assert_eq!(m, r, "{name}");
        assert!(steps.iter().all(|s| s.clearance.is_some_and(|c| c >= 0.0)));
    }
    // A plan among obstacles, per-step reference and time included.
    let plan = json!({
        "state": {"center": [0.0, 0.0, 1.2566], "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        "reference": [[0.0, 0.1], [0.0, 0.2], [0.05, 0.3], [0.1, 0.4]],
        "time": 1.5,
        "obstacles": [
            {"kind": "disc", "center": [0.1, 0.3], "radius": 0.05, "velocity": [0.0, -0.1]},
            {"kind": "half_plane", "normal": [1, 0], "offset": 0.3}
        ]
    });
    let rest: Value = ok(&server, "/v1/plan", &plan).await;
    let wire: PlanRequestJson = serde_json::from_value(plan).unwrap();
    let grpc = client
        .plan(convert::plan_request_out(&wire))
        .await
        .unwrap()
        .into_inner();
    let mut expected = convert::plan_response(&serde_json::from_value(rest).unwrap());
    let mut got = grpc;
    for t in [&mut expected, &mut got] {
        t.timing_us = None;
        if let Some(s) = t.solver.as_mut() {
            s.solve_time_us = 0.0;
        }
    }
    assert_eq!(expected, got);
    server.stop().await;
}

/// (a plan request with one change, the field it must name, a word of the message).
fn bad_plans() -> Vec<(Value, &'static str, &'static str)> {
    let base = crate::support::plan_request();
    let with = |key: &str, value: Value| {
        let mut b = base.clone();
        b[key] = value;
        b
    };
    let obstacles = |list: Value| with("obstacles", list);
    let many: Vec<Value> = (0..65)
        .map(|i| json!({"kind": "disc", "center": [5.0 + i as f64, 5.0], "radius": 0.1}))
        .collect();
    let many_vertices: Vec<Value> = (0..65)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 65.0;
            json!([3.0 + a.cos(), 3.0 + a.sin()])
        })
        .collect();
    vec![
        (
            obstacles(json!([{"kind": "disc", "center": [3, 3], "radius": 0.1},
                {"kind": "polygon", "vertices": [[1, 1], [2, 2], [2, 1], [1, 2]]}])),
            "/obstacles/1/vertices",
            "convex",
        ),
        (
            obstacles(json!([{"kind": "polygon", "vertices": [[1, 1], [2, 1]]}])),
            "/obstacles/0/vertices",
            "3 to 64",
        ),
        (
            obstacles(json!([{"kind": "polygon", "vertices": many_vertices}])),
            "/obstacles/0/vertices",
            "3 to 64",
        ),
        (
            obstacles(json!([{"kind": "polygon", "vertices": [[1, 1], [2, 1], [3, 1], [2, 2]]}])),
            "/obstacles/0/vertices",
            "collinear",
        ),
        (
            obstacles(json!([{"kind": "half_plane", "normal": [0, 0], "offset": 1}])),
            "/obstacles/0/normal",
            "zero",
        ),
        (
            obstacles(json!([{"kind": "disc", "center": [3, 3], "radius": 0}])),
            "/obstacles/0/radius",
            "> 0",
        ),
        (
            obstacles(
                json!([{"kind": "disc", "center": [3, 3], "radius": 0.1, "velocity": [1e9, 0]}]),
            ),
            "/obstacles/0/velocity/0",
            "100",
        ),
        (obstacles(Value::Array(many)), "/obstacles", "at most 64"),
        (
            obstacles(json!([{"kind": "disc", "center": [0.0, 0.0], "radius": 0.05}])),
            "/obstacles/0",
            "start set touches",
        ),
        (
            with("reference", json!([[0.1, 0.2], [0.1, 0.3]])),
            "/reference",
            "N = 4",
        ),
        (
            with(
                "reference",
                json!([[0.1, 0.2], [0.1, 0.3], [0.1], [0.2, 0.2]]),
            ),
            "/reference/2",
            "exactly 2",
        ),
        (with("time", json!(-1.0)), "/time", "between 0"),
    ]
}

#[tokio::test]
async fn every_world_rule_is_a_422_and_an_invalid_argument_naming_the_field() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    for (body, pointer, word) in bad_plans() {
        let reply = post(&server, "/v1/plan", &body).await;
        let problems = reply.problem(422);
        assert!(
            problems
                .iter()
                .any(|(p, d)| p == pointer && d.contains(word)),
            "{pointer}: {problems:?}"
        );
        let wire: PlanRequestJson = serde_json::from_value(body).unwrap();
        let status = client
            .plan(convert::plan_request_out(&wire))
            .await
            .unwrap_err();
        assert_eq!(status.code(), tonic::Code::InvalidArgument, "{pointer}");
        let fields = crate::support::grpc::violations(&status);
        let path = convert::field_path(pointer);
        assert!(fields.contains(&path), "{path}: {fields:?}");
    }
    // Sessions: a path with no waypoint, a bad waypoint, reference and path together.
    for (body, pointer) in [
        (json!({"path": {"waypoints": []}}), "/path/waypoints"),
        (
            json!({"path": {"waypoints": [[0, 1], [0, 1, 2]]}}),
            "/path/waypoints/1",
        ),
        (
            json!({"reference": [0, 1], "path": {"waypoints": [[0, 1]]}}),
            "/path",
        ),
        (
            json!({"path": {"waypoints": [[0, 1]], "switch_radius": -1}}),
            "/path/switch_radius",
        ),
    ] {
        let reply = post(&server, "/v1/sessions", &body).await;
        let problems = reply.problem(422);
        assert!(
            problems.iter().any(|(p, _)| p == pointer),
            "{pointer}: {problems:?}"
        );
        let wire: SessionRequestJson = serde_json::from_value(body).unwrap();
        let status = collect_session(&mut client, convert::session_request_out(&wire))
            .await
            .unwrap_err();
        assert_eq!(status.code(), tonic::Code::InvalidArgument, "{pointer}");
        let path = convert::field_path(pointer);
        assert!(
            crate::support::grpc::violations(&status).contains(&path),
            "{path}"
        );
    }
    // Non-finite numbers only travel over gRPC.
    let mut nan = crate::support::grpc::default_plan();
    nan.obstacles = vec![pb::Obstacle {
        kind: Some(pb::obstacle::Kind::Disc(pb::Disc {
            center: vec![3.0, 3.0],
            radius: f64::NAN,
            velocity: vec![],
        })),
    }];
    let status = client.plan(nan).await.unwrap_err();
    assert!(crate::support::grpc::violations(&status).contains(&"obstacles[0].radius".to_string()));
    server.stop().await;
}

#[test]
fn a_moving_disc_is_where_its_velocity_puts_it() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let disc = Obstacle::disc([0.0, 0.0], 0.1, [0.5, -0.25]).unwrap();
    for _ in 0..100 {
        let t: f64 = rng.random_range(0.0..10.0);
        let c = [0.5 * t, -0.25 * t];
        assert!(point_in(c, &disc, t));
        assert!(!point_in([c[0] + 0.11, c[1]], &disc, t));
        assert!(disc.contains_point(t, c));
    }
}

/// The passive-safety report among a moving obstacle: a disc coming down beside the way at
/// 0.15 m/s, which the plans pass (no violation without a failure). A vehicle whose actuator
/// fails and stops (`zero`) is safe from static obstacles, but the disc runs into it when it
/// stops in the disc's way; the report counts those runs apart. (A disc a few centimetres
/// further right, x = 0.12–0.14, meets the vehicle head-on, which no plan of this horizon
/// escapes: docs/api.md, "Moving obstacles".)
#[test]
fn the_passive_report_counts_runs_a_moving_obstacle_runs_into() {
    use zonoplan::core::mpc::QpSettings as Settings;
    use zonoplan::core::passive::passive_safety;
    use zonoplan::core::session::FailureMode;
    let head_on = session_request(json!({
        "scenario": "crossing",
        "obstacles": [{"kind": "disc", "center": [0.08, 2.2], "radius": 0.06, "velocity": [0, -0.15]}]
    }));
    let (steps, outcome) = serve_session(&head_on);
    assert_eq!(outcome.metrics.violations, 0, "the plans pass the disc");
    let found = contacts(
        &steps,
        &outcome,
        &head_on.spec.obstacles,
        head_on.spec.config.step,
    );
    assert!(found.is_empty(), "the plans pass the disc: {found:?}");
    let report = passive_safety(&head_on.spec, Settings::default(), &[FailureMode::Zero]);
    let summary = &report.summary()[0];
    let struck: Vec<usize> = report
        .rows
        .iter()
        .filter(|r| r.struck_by_moving_obstacle)
        .map(|r| r.at_step)
        .collect();
    println!(
        "head-on disc, zero: {} runs, safe for N steps {}, safe to the end {}, run into {} (k_f = {struck:?})",
        summary.runs, summary.safe_horizon, summary.safe_rest, summary.struck_by_moving_obstacle
    );
    assert_eq!(summary.runs, head_on.spec.steps());
    assert!(summary.struck_by_moving_obstacle > 0, "the check bites");
    // Every run that is not safe to the end was run into: a stopped vehicle never drives
    // into anything itself.
    for row in &report.rows {
        assert_eq!(
            !row.safe_rest, row.struck_by_moving_obstacle,
            "k_f = {}",
            row.at_step
        );
    }
    // Among static obstacles, a stopped vehicle is never run into.
    let slalom = scenario_request("slalom", None, None);
    let report = passive_safety(&slalom.spec, Settings::default(), &[FailureMode::Zero]);
    assert!(report
        .rows
        .iter()
        .all(|r| r.safe_rest && !r.struck_by_moving_obstacle));
}
