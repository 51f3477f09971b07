//! Passive safety as a constraint (issue 27, docs/error-bounds.md "Passive safety"): every
//! predicted set's continuation under a stuck, zero or nominal actuator stays clear for T.
//!
//! Monte-Carlo over the continuations, independent of the planner's bounds: states drawn in
//! each predicted set X_{k+j} of every applied plan (extremal vertices along x, y and θ,
//! random vertices, uniform points), driven through the exact unicycle by the failure's
//! input, checked by the independent point test of `support::collide` (and the walls) at
//! `INSTANTS` + 1 instants of every step of h of the failure's window. With the constraint
//! on: no point inside. With it off (the negative controls): the crossings of
//! horizon6-wall-0.15 (a stuck actuator at k = 8) and of crossing (the moving box) are found.
//! The session report (`verify passive`): every covered run safe. proptest: random worlds and
//! failure steps. And the wire: validation (422 naming the field), echo, `/v1/verify` `passive`.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use zonoplan::core::config::{FailureMode, PassiveSafety, Reference, Walls};
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::mpc::{InputBox, Mpc, QpSettings, StepData};
use zonoplan::core::passive::passive_safety;
use zonoplan::core::session::{Certificate, Failure, SessionSpec, SessionStep};
use zonoplan::core::unicycle::{flow, Input};
use zonoplan::core::world::Obstacle;
use zonoplan::core::zonotope::Zonotope;

use crate::support::collide::point_violates;
use crate::support::http::client;
use crate::support::requests::{core_session, scenario_request, serve_session};
use crate::support::sample::{dv, starts};
use crate::support::TestServer;

/// Sub-intervals per step of h: 21 instants, both ends included.
const INSTANTS: usize = 20;

/// What the continuations of one session's plans came to.
#[derive(Debug, Default, Clone)]
struct Continuations {
    trajectories: usize,
    points: usize,
    /// Trajectories that touched something: (session step k, predicted step j, failure).
    crossings: Vec<(usize, usize, FailureMode)>,
}

/// For every step whose plan was applied, every predicted set X_{k+j} and every failure of
/// `passive`, the continuation of `starts` through the exact unicycle, every instant.
fn continuations(
    spec: &SessionSpec,
    steps: &[SessionStep],
    passive: &PassiveSafety,
) -> Continuations {
    let h = spec.config.step;
    let m = passive.steps(h);
    let mut rng = ChaCha8Rng::seed_from_u64(0x27);
    let mut out = Continuations::default();
    for s in steps.iter().filter(|s| s.certificate == Certificate::Plan) {
        let (Some(predicted), Some(controls)) = (&s.plan.qp.predicted, &s.plan.qp.controls) else {
            continue;
        };
        for (j, set) in predicted.iter().enumerate() {
            let t0 = s.time + j as f64 * h;
            for &mode in &passive.failures {
                let (u, window) = match mode {
                    FailureMode::Stuck => match controls.get(j) {
                        Some(u) => (*u, m + 1),
                        None => continue,
                    },
                    FailureMode::Nominal => (spec.config.operating_input, m),
                    FailureMode::Zero => (Input::zeros(), m),
                    // Time-varying: tests/it/acceleration.rs checks it.
                    FailureMode::Brake => continue,
                };
                for x0 in starts(set, &mut rng, 16, 8) {
                    out.trajectories += 1;
                    let hit = (0..=window * INSTANTS).any(|i| {
                        let tau = h * i as f64 / INSTANTS as f64;
                        let x = flow(&x0, &u, tau);
                        out.points += 1;
                        point_violates([x[0], x[1]], &spec.walls, &spec.obstacles, t0 + tau)
                    });
                    if hit {
                        out.crossings.push((s.k, j, mode));
                    }
                }
            }
        }
    }
    out
}

/// The preset with its own passive-safety constraint, or `tight` with all three failures
/// over N·h (`on`), or without it.
fn run(name: &str, on: bool) -> (SessionSpec, Vec<SessionStep>, PassiveSafety) {
    let mut req = scenario_request(name, Some("tight"), None);
    let cfg = &mut req.spec.config;
    let all = PassiveSafety::new(&FailureMode::ALL, cfg.horizon as f64 * cfg.step);
    if on {
        cfg.passive_safety.get_or_insert(all.clone());
    } else {
        cfg.passive_safety = None;
    }
    let passive = cfg.passive_safety.clone().unwrap_or(all);
    let (steps, _) = serve_session(&req);
    (req.spec, steps, passive)
}

#[test]
fn every_continuation_of_every_plan_stays_clear_with_the_constraint_on() {
    for name in [
        "passive-wall",
        "passive-crossing",
        "horizon6-wall-0.15",
        "disc-field",
        "slalom",
    ] {
        let (spec, steps, passive) = run(name, true);
        let planned = steps
            .iter()
            .filter(|s| s.certificate == Certificate::Plan)
            .count();
        let c = continuations(&spec, &steps, &passive);
        println!(
            "{name}: {planned} of {} steps planned, {} continuations, {} points, {} crossings",
            steps.len(),
            c.trajectories,
            c.points,
            c.crossings.len()
        );
        assert!(planned * 2 > steps.len(), "{name}: {planned} planned");
        assert!(c.trajectories > 1000, "{name}");
        assert!(
            c.crossings.is_empty(),
            "{name}: {:?}",
            &c.crossings[..5.min(c.crossings.len())]
        );
    }
}

#[test]
fn without_the_constraint_the_same_check_finds_the_crossings() {
    let (spec, steps, passive) = run("horizon6-wall-0.15", false);
    let c = continuations(&spec, &steps, &passive);
    println!("horizon6-wall-0.15 off: {} crossings", c.crossings.len());
    // A stuck actuator at k_f = 8 holds u_7: the continuation of plan 7 from its X_{k+0}.
    assert!(
        c.crossings
            .iter()
            .any(|&(k, j, m)| k == 8 - 1 && j == 0 && m == FailureMode::Stuck),
        "{:?}",
        &c.crossings[..20.min(c.crossings.len())]
    );
    let (spec, steps, passive) = run("crossing", false);
    let c = continuations(&spec, &steps, &passive);
    println!("crossing off: {} crossings", c.crossings.len());
    assert!(!c.crossings.is_empty());
}

#[test]
fn the_report_finds_every_covered_failure_safe_with_the_constraint_on() {
    for name in ["passive-wall", "horizon6-wall-0.15"] {
        for on in [false, true] {
            let mut req = scenario_request(name, Some("tight"), None);
            let cfg = &mut req.spec.config;
            cfg.passive_safety =
                on.then(|| PassiveSafety::new(&FailureMode::ALL, cfg.horizon as f64 * cfg.step));
            let report = passive_safety(&req.spec, Default::default(), &FailureMode::ALL);
            for s in report.summary() {
                println!(
                    "{name} passive {on} {}: safe {} of {}, covered {}, covered unsafe {}",
                    s.mode.as_str(),
                    s.safe_horizon,
                    s.runs,
                    s.covered,
                    s.covered_unsafe
                );
                if on {
                    assert_eq!(s.covered_unsafe, 0, "{name} {:?}", s.mode);
                    // Only the stuck run at k_f = 0 (u* held) is left uncovered.
                    let expected = s.runs - usize::from(s.mode == FailureMode::Stuck);
                    assert_eq!(s.covered, expected, "{name} {:?}", s.mode);
                } else {
                    assert_eq!(s.covered, 0);
                }
            }
            let stuck = report.summary()[2].clone();
            assert_eq!(stuck.mode, FailureMode::Stuck);
            if name == "horizon6-wall-0.15" && !on {
                // The measured failure of the issue: a stuck actuator leaves the wall behind.
                assert!(stuck.safe_horizon < stuck.runs, "{stuck:?}");
            }
            if on {
                assert_eq!(stuck.safe_horizon, stuck.runs, "{name}: {stuck:?}");
            }
        }
    }
}

/// A random world: a wall on one side, a few discs and boxes (one of them moving) around
/// the way to the goal.
fn random_world(seed: u64) -> (Walls, Vec<Obstacle>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let walls = Walls::new(None, Some(rng.random_range(0.15..0.35)), None, None);
    let mut obstacles = Vec::new();
    for i in 0..3 {
        let (x, y) = (rng.random_range(-0.6..-0.15), rng.random_range(0.4..1.6));
        let v = if i == 0 {
            [rng.random_range(-0.15..0.15), 0.0]
        } else {
            [0.0, 0.0]
        };
        let o = if rng.random_bool(0.5) {
            Obstacle::disc([x, y], rng.random_range(0.03..0.08), v)
        } else {
            let r = rng.random_range(0.03..0.08);
            Obstacle::polygon(
                &[
                    [x - r, y - r],
                    [x + r, y - r],
                    [x + r, y + r],
                    [x - r, y + r],
                ],
                v,
            )
        };
        obstacles.push(o.expect("a valid obstacle"));
    }
    (walls, obstacles)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Random worlds and failure steps: a failure a plan covers is survived for T.
    #[test]
    fn a_covered_failure_is_survived_in_random_worlds(
        seed in 0u64..1_000_000,
        at_step in 1usize..20,
        mode in 0usize..3,
    ) {
        let mut req = scenario_request("horizon6-wall-0.15", Some("tight"), None);
        let (walls, obstacles) = random_world(seed);
        let spec = &mut req.spec;
        spec.walls = walls;
        spec.obstacles = obstacles;
        spec.reference = [0.0, 2.0];
        spec.initial_state = Zonotope::new(
            dv(&[0.0, 0.0, std::f64::consts::FRAC_PI_2]),
            nalgebra::DMatrix::from_diagonal(&dv(&[0.01, 0.01, 0.01])),
        )
        .expect("a box");
        spec.duration = 2.0;
        let cfg = &mut spec.config;
        cfg.passive_safety = Some(PassiveSafety::new(&FailureMode::ALL, 0.6));
        let mode = FailureMode::ALL[mode];
        spec.failure = Some(Failure { at_step, mode });
        // Skip starts already against an obstacle (the request would be refused).
        let world = zonoplan::core::world::World::new(spec.walls, spec.obstacles.clone());
        prop_assume!(world.clearance(0.0, &spec.initial_state).is_some_and(|d| d > 0.02));
        let (steps, outcome) = core_session(spec);
        let before = steps.get(at_step - 1).map(|s| s.certificate);
        let covered = match mode {
            FailureMode::Stuck => matches!(before, Some(Certificate::Plan | Certificate::PreviousPlan)),
            _ => steps.get(at_step).is_some_and(|s| s.status == SolveOutcome::Optimal)
                || matches!(before, Some(Certificate::Plan | Certificate::PreviousPlan)),
        };
        let f = outcome.metrics.failure.expect("failure metrics");
        if covered {
            prop_assert!(
                f.min_true_clearance_horizon.is_none_or(|d| d >= 0.0),
                "seed {seed} k_f {at_step} {mode:?}: {:?}", f.min_true_clearance_horizon
            );
        }
    }
}

#[tokio::test]
async fn the_wire_validates_and_echoes_passive_safety() {
    let server = TestServer::default().await;
    let http = client();
    let plan = |config: Value| {
        json!({
            "state": {"center": [0.0, 0.0, 1.2566370614359172],
                      "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
            "reference": [0.15, 2.0],
            "walls": {"x_max": 0.15},
            "config": config,
        })
    };
    let post = |path: &'static str, body: Value| {
        let http = http.clone();
        let url = server.url(path);
        async move {
            let res = http.post(url).json(&body).send().await.unwrap();
            let status = res.status().as_u16();
            (status, res.json::<Value>().await.unwrap())
        }
    };
    // Echoed, resolved (the default T is N·h).
    let (status, body) = post(
        "/v1/plan",
        plan(json!({"horizon": 6, "passive_safety": {"failures": ["zero", "stuck"]}})),
    )
    .await;
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["status"], "optimal");
    assert_eq!(body["passive_safety"]["failures"], json!(["zero", "stuck"]));
    assert!((body["passive_safety"]["horizon"].as_f64().unwrap() - 0.6).abs() < 1e-12);
    // Off: null.
    let (_, body) = post("/v1/plan", plan(json!({}))).await;
    assert_eq!(body["passive_safety"], Value::Null);
    // Bad values name their field.
    for (config, field) in [
        (
            json!({"passive_safety": {"failures": []}}),
            "/config/passive_safety/failures",
        ),
        (
            json!({"passive_safety": {"failures": ["stuck", "jammed"]}}),
            "/config/passive_safety/failures/1",
        ),
        (
            json!({"passive_safety": {"horizon": -1.0}}),
            "/config/passive_safety/horizon",
        ),
        (
            json!({"passive_safety": {"horizon": 100.0}}),
            "/config/passive_safety/horizon",
        ),
        (
            json!({"error_bound": "thesis", "passive_safety": {}}),
            "/config/passive_safety",
        ),
        (
            json!({"qp_solver": "riccati", "passive_safety": {}}),
            "/config/passive_safety",
        ),
        (
            json!({"horizon": 64, "step": 0.01, "passive_safety": {"horizon": 0.64}}),
            "/config/passive_safety",
        ),
    ] {
        let mut body = plan(config.clone());
        if field == "/config/passive_safety" && config.get("horizon") == Some(&json!(64)) {
            // Enough obstacles to pass the row limit.
            body["obstacles"] = json!((0..8)
                .map(|i| json!({"kind": "disc", "center": [-1.0, 0.3 * i as f64], "radius": 0.05}))
                .collect::<Vec<_>>());
        }
        let (status, problem) = post("/v1/plan", body).await;
        assert_eq!(status, 422, "{config}: {problem}");
        let fields: Vec<&str> = problem["errors"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|e| e["pointer"].as_str())
            .collect();
        assert!(fields.contains(&field), "{config}: {problem}");
    }
    // A session echoes it; the preset has it on.
    let (status, body) = post(
        "/v1/sessions",
        json!({"scenario": "passive-wall", "duration": 0.5}),
    )
    .await;
    assert_eq!(status, 200, "{body}");
    assert_eq!(
        body["passive_safety"]["failures"],
        json!(["nominal", "zero", "stuck"])
    );
    // /v1/verify runs the continuations.
    let mut verify = plan(json!({"horizon": 6, "passive_safety": {}}));
    verify["samples"] = json!(200);
    verify["passive"] = json!(true);
    let (status, body) = post("/v1/verify", verify).await;
    assert_eq!(status, 200, "{body}");
    let checks = body["passive"].as_array().unwrap();
    assert_eq!(checks.len(), 3);
    for c in checks {
        assert_eq!(c["crossings"], 0, "{c}");
        assert!(c["trajectories"].as_u64().unwrap() >= 6 * 200, "{c}");
    }
    // gRPC: the same config in, the same echo out, INVALID_ARGUMENT naming the field.
    let mut grpc = crate::support::grpc::planner(&server).await;
    let mut req = crate::support::grpc::default_plan();
    let config = req.config.get_or_insert_with(Default::default);
    config.passive_safety = Some(zonoplan::grpc::pb::PassiveSafety {
        failures: vec!["stuck".into()],
        horizon: Some(0.3),
        enabled: None,
    });
    let reply = grpc.plan(req.clone()).await.expect("a plan").into_inner();
    assert_eq!(reply.status, "optimal");
    let echo = reply.passive_safety.expect("echoed");
    assert_eq!(
        (echo.failures, echo.horizon),
        (vec!["stuck".to_string()], Some(0.3))
    );
    req.config.as_mut().unwrap().error_bound = Some("thesis".into());
    let status = grpc.plan(req).await.expect_err("refused");
    assert_eq!(status.code(), tonic::Code::InvalidArgument);
    assert!(
        status.message().contains("config.passive_safety"),
        "{status:?}"
    );
    server.stop().await;
}

/// The passive rows are rows over the whole state and the input (`qp::ExtraRow`): the
/// condensed active-set method and Clarabel (polished, or finished by the dual method from
/// its active set) plan the same closed loops with them, in `tight` and `sound`.
#[test]
fn the_active_set_method_and_clarabel_agree_on_the_passive_rows() {
    use zonoplan::core::config::QpSolverKind;
    for name in ["passive-wall", "passive-crossing"] {
        for mode in ["tight", "sound"] {
            let spec = scenario_request(name, Some(mode), None).spec;
            let solve = |kind| {
                let mut spec = spec.clone();
                spec.config.qp_solver = kind;
                core_session(&spec)
            };
            let (a_steps, a_out) = solve(QpSolverKind::ActiveSet);
            let (c_steps, c_out) = solve(QpSolverKind::Clarabel);
            let mut worst = 0.0f64;
            let mut active = 0;
            for (a, c) in a_steps.iter().zip(&c_steps) {
                assert_eq!(a.status, c.status, "{name} {mode} k = {}", a.k);
                assert_eq!(a.applied, c.applied, "{name} {mode} k = {}", a.k);
                worst = worst.max((a.state.center() - c.state.center()).amax());
                active += usize::from(a.plan.qp.solver == QpSolverKind::ActiveSet);
                // The rows held at the plan, whichever solver found it.
                assert!(
                    a.plan.qp.passive_slack >= -1e-9,
                    "{name} {mode} k = {}",
                    a.k
                );
                assert!(
                    c.plan.qp.passive_slack >= -1e-9,
                    "{name} {mode} k = {}",
                    c.k
                );
            }
            println!("{name} {mode}: centres at most {worst:.1e} m apart, {active} of {} steps by the active-set method", a_steps.len());
            assert!(worst <= 1e-6, "{name} {mode}: {worst:e}");
            assert_eq!(a_out.metrics.violations, c_out.metrics.violations);
            assert!(active * 10 >= a_steps.len() * 9, "{name} {mode}: fallbacks");
        }
    }
}

/// The check of a guess whose continuations were bounded over smaller boxes than its plan
/// spans (`QpLayout::passive_slack_over`, docs/error-bounds.md "Guess and check"): rebuilt
/// over the QP's own boxes, its rows leave the plan exactly the room the QP's rows left;
/// rebuilt over boxes that hold those, no more room (a remainder over more inputs is no
/// smaller), and a plan bounded over a fifth of the boxes gets at least as much room in its
/// QP as the check then finds for it over the whole of them.
#[test]
fn the_passive_check_rebuilds_the_qps_rows_and_larger_boxes_leave_no_more_room() {
    let (spec, steps, _) = run("passive-wall", true);
    let cfg = &spec.config;
    let mut mpc = Mpc::new(
        cfg.horizon,
        &spec.world(),
        cfg.weights,
        cfg.input_set(),
        QpSettings::default(),
    )
    .with_swept(cfg.swept_rows())
    .with_passive(cfg.passive_safety.clone(), cfg.step, cfg.operating_input);
    let (mut checked, mut tighter) = (0, 0);
    for s in &steps {
        let trace = s.plan.tight.as_ref().expect("tight");
        for it in &trace.iterates {
            let lin = &it.linearisation;
            let nominal = it.nominal.clone();
            let base = StepData {
                state: &s.state,
                x_op: &s.plan.x_op,
                u_op: &cfg.operating_input,
                models: &lin.models,
                model_error: &lin.model_error,
                input_bounds: Some(&lin.boxes),
                passive_bounds: None,
                passive_rooms: None,
                passive_flows: None,
                time: s.time,
                step: cfg.step,
                expected: None,
                nominal: Some(&nominal),
            };
            let qp = mpc.solve(&base, &Reference::Point(s.target));
            if qp.controls.is_none() {
                continue;
            }
            let own = mpc.layout().passive_slack_over(&base, &lin.boxes, &qp);
            assert!(
                (own - qp.passive_slack).abs() <= 1e-12,
                "k = {}: {own} vs {}",
                s.k,
                qp.passive_slack
            );
            let small: Vec<InputBox> = lin
                .boxes
                .iter()
                .zip(&nominal)
                .map(|(b, u)| {
                    let c = b.clamp(&(u - cfg.operating_input));
                    InputBox {
                        lo: c + (b.lo - c) * 0.2,
                        hi: c + (b.hi - c) * 0.2,
                    }
                })
                .collect();
            let bounded_small = StepData {
                passive_bounds: Some(&small),
                passive_rooms: None,
                passive_flows: None,
                ..base
            };
            let guessed = mpc.solve(&bounded_small, &Reference::Point(s.target));
            if guessed.controls.is_none() {
                continue;
            }
            let over_all = mpc.layout().passive_slack_over(&base, &lin.boxes, &guessed);
            let over_small = mpc.layout().passive_slack_over(&base, &small, &guessed);
            assert!(
                (over_small - guessed.passive_slack).abs() <= 1e-12,
                "k = {}: {over_small} vs {}",
                s.k,
                guessed.passive_slack
            );
            assert!(
                over_all <= over_small + 1e-12,
                "k = {}: {over_all} > {over_small}",
                s.k
            );
            checked += 1;
            tighter += usize::from(over_all < over_small - 1e-9);
        }
    }
    println!(
        "passive-wall: {checked} iterates checked, over the whole boxes less room in {tighter}"
    );
    assert!(checked > 100 && tighter > 0, "{checked} / {tighter}");
}

/// A `stuck` segment whose trajectory peaks between its ends (docs/error-bounds.md, "Why it
/// is a bound": both ends of a segment carry its bulge). X_k heads 0.2 rad toward the wall
/// y ≤ y_max and its input is held at (0.3 m/s, −π/4 rad/s): every trajectory rises until its
/// heading turns through 0 (≈ 0.25 s) and falls after, so over the one 0.6-s segment
/// [h, 7h] of its continuation the highest point is inside, not at an end. The plan is fixed
/// (its input box is the one input); the lowest wall the QP accepts it under is found by
/// bisection, and at that wall the exact unicycle from every corner of X_k, every
/// millisecond of [0, 0.7 s], stays below it. Without the wall rows on the segment's first
/// sample (τ = h, whose own plan row has only the bulge of one step of h) it would not: the
/// lowest wall accepted was then 5.83 mm and the trajectories crossed it by 2.86 mm (with
/// them: 16.43 mm, the peak 8.69 mm).
#[test]
fn a_stuck_segment_that_peaks_between_its_ends_is_kept_off_the_wall() {
    use nalgebra::{DMatrix, DVector};
    use zonoplan::core::config::{InputLimits, Weights};
    use zonoplan::core::tight::linearise;
    use zonoplan::core::unicycle::State;
    use zonoplan::core::world::World;

    let (h, u) = (0.1, Input::new(0.3, -std::f64::consts::FRAC_PI_4));
    let u_op = Input::new(0.0, 0.0);
    let limits = InputLimits {
        dv_max: 0.3,
        dw_max: std::f64::consts::FRAC_PI_4,
    };
    let x_k = State::new(0.0, 0.0, 0.2);
    let state = Zonotope::new(
        DVector::from_column_slice(x_k.as_slice()),
        DMatrix::from_diagonal(&DVector::from_vec(vec![1e-3, 1e-3, 1e-3])),
    )
    .expect("a set");
    let passive = PassiveSafety::new(&[FailureMode::Stuck], 0.6);
    let weights = Weights {
        position: [1e4, 1e4],
        terminal: [1e6, 1e6],
        input: [1e3, 1e3],
    };
    let lin = linearise(&x_k, 1e-3, &x_k, &u_op, &[u], &[(u, u)], h);
    let accepted = |y_max: f64| {
        let world = World::from(Walls::new(None, None, None, Some(y_max)));
        let mut mpc = Mpc::new(
            1,
            &world,
            weights,
            limits.input_box(),
            QpSettings::default(),
        )
        .with_swept(true)
        .with_passive(Some(passive.clone()), h, u_op);
        let step = StepData {
            state: &state,
            x_op: &x_k,
            u_op: &u_op,
            models: &lin.models,
            model_error: &lin.model_error,
            input_bounds: Some(&lin.boxes),
            passive_bounds: None,
            passive_rooms: None,
            passive_flows: None,
            time: 0.0,
            step: h,
            expected: None,
            nominal: Some(&[u]),
        };
        mpc.solve(&step, &Reference::Point([1.0, 1.0]))
            .controls
            .is_some()
    };
    let (mut low, mut high) = (0.0, 1.0);
    assert!(!accepted(low) && accepted(high));
    while high - low > 1e-7 {
        let mid = 0.5 * (low + high);
        if accepted(mid) {
            high = mid;
        } else {
            low = mid;
        }
    }
    let mut peak = (f64::NEG_INFINITY, 0.0);
    // X_k is the box x_k ± 1e-3: its eight corners.
    for corner in 0..8 {
        let sign = |bit: usize| if corner >> bit & 1 == 1 { 1e-3 } else { -1e-3 };
        let x = State::new(x_k[0] + sign(0), x_k[1] + sign(1), x_k[2] + sign(2));
        for ms in 0..=700 {
            let tau = ms as f64 * 1e-3;
            let y = flow(&x, &u, tau)[1];
            if y > peak.0 {
                peak = (y, tau);
            }
        }
    }
    let first_sample = flow(&x_k, &u, h)[1];
    println!(
        "lowest wall accepted {high:.6} m; the exact peak {:.6} m at {:.3} s, the centre at h {first_sample:.6} m",
        peak.0, peak.1
    );
    assert!(
        peak.1 > h + 0.05 && peak.1 < 0.65,
        "the peak is inside the segment"
    );
    assert!(peak.0 <= high, "{} above the wall {high}", peak.0 - high);
}
