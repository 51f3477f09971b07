//! The gRPC API over a real socket with tonic clients: Plan, the RunSession stream,
//! ListScenarios, health (SERVING, then NOT_SERVING at shutdown), reflection v1 and v1alpha,
//! BadRequest details for NaN, deadlines, shedding — and the same numbers as REST.

use std::time::Duration;

use crate::support::grpc::{collect_scenario, collect_session, default_plan, planner};
use crate::support::http::ok;
use crate::support::{plan_request, TestServer};
use serde_json::Value;
use tonic::Code;
use tonic_types::StatusExt;
use zonoplan::core::tight::FIRST_SCHEDULE;
use zonoplan::grpc::pb;
use zonoplan::service::runner::RunnerLimits;

#[tokio::test]
async fn plan_session_and_scenarios() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    let plan = client.plan(default_plan()).await.unwrap().into_inner();
    assert_eq!(plan.status, "optimal");
    assert_eq!(plan.controls.len(), 4);
    assert_eq!(plan.predicted.len(), 5);
    assert_eq!(plan.model_error.len(), 5);
    assert_eq!(plan.error_bound, "tight");
    assert_eq!(plan.rule, "tight");
    // No warm start: the first-step schedule, then one guess that no refinement can change.
    assert_eq!(plan.qp_solves as usize, FIRST_SCHEDULE.len() + 1);

    let (steps, summary) = collect_session(
        &mut client,
        pb::SessionRequest {
            scenario: Some("wall-0.15".into()),
            config: Some(pb::Config {
                error_bound: Some("thesis".into()),
                ..Default::default()
            }),
            include_plans: Some(true),
            ..Default::default()
        },
    )
    .await
    .unwrap();
    assert_eq!(steps.len(), 30);
    assert_eq!(steps[3].k, 3);
    assert_eq!(steps[0].plan.as_ref().unwrap().predicted.len(), 5);
    let m = summary.unwrap().metrics.unwrap();
    assert_eq!((m.steps, m.violations, m.min_error_step), (30, 0, 25));

    let list = client
        .list_scenarios(pb::ListScenariosRequest {})
        .await
        .unwrap()
        .into_inner();
    assert_eq!(list.scenarios.len(), 32);
    assert_eq!(list.scenarios[0].name, "default");
    assert_eq!(list.scenarios[0].walls.as_ref().unwrap().x_max, Some(0.22));
    server.stop().await;
}

#[tokio::test]
async fn the_same_request_gives_the_same_numbers_over_rest_and_grpc() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    for mode in ["sound", "thesis"] {
        let mut rest_req = plan_request();
        rest_req["config"]["error_bound"] = mode.into();
        let rest: Value = ok(&server, "/v1/plan", &rest_req).await;
        let mut grpc_req = default_plan();
        grpc_req.config.as_mut().unwrap().error_bound = Some(mode.into());
        let grpc = client.plan(grpc_req).await.unwrap().into_inner();
        assert_eq!(rest["status"], grpc.status.as_str());
        assert_eq!(rest["cost"].as_f64().unwrap(), grpc.cost.unwrap(), "{mode}");
        for (j, u) in grpc.controls.iter().enumerate() {
            for i in 0..2 {
                assert_eq!(
                    rest["controls"][j][i].as_f64().unwrap(),
                    u.values[i],
                    "{mode} u[{j}][{i}]"
                );
            }
        }
        for (j, z) in grpc.predicted.iter().enumerate() {
            for i in 0..3 {
                assert_eq!(
                    rest["predicted"][j]["center"][i].as_f64().unwrap(),
                    z.center[i]
                );
            }
            for (c, g) in z.generators.iter().enumerate() {
                for i in 0..3 {
                    assert_eq!(
                        rest["predicted"][j]["generators"][c][i].as_f64().unwrap(),
                        g.values[i]
                    );
                }
            }
        }
        for (j, r) in grpc.tightening.iter().enumerate() {
            assert_eq!(rest["tightening"][j][0].as_f64().unwrap(), r.values[0]);
            assert_eq!(rest["tightening"][j][1].as_f64().unwrap(), r.values[1]);
        }
    }
    // Sessions: the REST metrics equal the gRPC summary.
    let rest: Value = ok(
        &server,
        "/v1/sessions",
        &serde_json::json!({"scenario": "wall-0.19"}),
    )
    .await;
    let (steps, summary) = collect_scenario(&mut client, "wall-0.19").await.unwrap();
    let m = summary.unwrap().metrics.unwrap();
    assert_eq!(
        rest["metrics"]["min_position_error"].as_f64().unwrap(),
        m.min_position_error
    );
    assert_eq!(
        rest["metrics"]["min_clearance"].as_f64().unwrap(),
        m.min_clearance.unwrap()
    );
    for (j, s) in steps.iter().enumerate() {
        let c = s.control.as_ref().unwrap();
        assert_eq!(
            rest["steps"][j]["control"][0].as_f64().unwrap(),
            c.values[0]
        );
        assert_eq!(
            rest["steps"][j]["control"][1].as_f64().unwrap(),
            c.values[1]
        );
    }
    server.stop().await;
}

#[tokio::test]
async fn nan_and_other_bad_input_is_invalid_argument_with_field_violations() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    let mut req = default_plan();
    req.state.as_mut().unwrap().center[2] = f64::NAN;
    req.state.as_mut().unwrap().generators[1].values[0] = f64::INFINITY;
    req.config.as_mut().unwrap().horizon = Some(1000);
    let status = client.plan(req).await.unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument);
    let bad = status
        .get_details_bad_request()
        .expect("BadRequest details");
    let fields: Vec<&str> = bad
        .field_violations
        .iter()
        .map(|v| v.field.as_str())
        .collect();
    assert!(fields.contains(&"state.center[2]"), "{fields:?}");
    assert!(
        fields.contains(&"state.generators[1].values[0]"),
        "{fields:?}"
    );
    assert!(fields.contains(&"config.horizon"), "{fields:?}");
    assert!(bad
        .field_violations
        .iter()
        .any(|v| v.description.contains("64")));

    let missing = client
        .plan(pb::PlanRequest {
            state: None,
            ..default_plan()
        })
        .await
        .unwrap_err();
    assert_eq!(missing.code(), Code::InvalidArgument);

    let unknown = collect_scenario(&mut client, "nope").await.unwrap_err();
    assert_eq!(unknown.code(), Code::InvalidArgument);
    let mut nan_walls = default_plan();
    nan_walls.walls.as_mut().unwrap().x_max = Some(f64::NAN);
    let s = client.plan(nan_walls).await.unwrap_err();
    assert_eq!(
        s.get_details_bad_request().unwrap().field_violations[0].field,
        "walls.x_max"
    );
    server.stop().await;
}

#[tokio::test]
async fn an_expiring_deadline_is_deadline_exceeded() {
    let server = TestServer::default().await;
    // Held at its first step: the deadline, not the run's length, ends it.
    server.gate.allow(0);
    let mut client = planner(&server).await;
    let mut req = tonic::Request::new(pb::SessionRequest {
        scenario: Some("step-0.05".into()),
        duration: Some(500.0),
        ..Default::default()
    });
    req.set_timeout(Duration::from_millis(100));
    let started = std::time::Instant::now();
    let result = async {
        let mut stream = client.run_session(req).await?.into_inner();
        while stream.message().await?.is_some() {}
        Ok::<(), tonic::Status>(())
    }
    .await;
    let status = result.unwrap_err();
    assert_eq!(status.code(), Code::DeadlineExceeded, "{status:?}");
    assert!(started.elapsed() < Duration::from_secs(5));
    // The run stopped: its slot is free again.
    assert!(server.in_flight_reaches(0).await);
    server.stop().await;
}

#[tokio::test]
async fn excess_load_is_resource_exhausted() {
    let server = TestServer::one_slot().await;
    // One step reaches the client, then the run is held: it stays in flight.
    server.gate.allow(1);
    let mut client = planner(&server).await;
    let mut stream = client
        .run_session(pb::SessionRequest {
            scenario: Some("step-0.05".into()),
            duration: Some(400.0),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    stream.message().await.unwrap();
    assert!(server.steps_held(1).await);
    let status = planner(&server)
        .await
        .plan(default_plan())
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::ResourceExhausted);
    drop(stream);
    // A client that goes away stops its session within a step.
    assert!(server.in_flight_reaches(0).await);
    assert!(planner(&server).await.plan(default_plan()).await.is_ok());
    server.stop().await;
}

#[tokio::test]
async fn health_turns_not_serving_at_shutdown() {
    use tonic_health::pb::health_client::HealthClient;
    use tonic_health::pb::{health_check_response::ServingStatus, HealthCheckRequest};
    let server = TestServer::start(RunnerLimits::default(), Duration::from_millis(500)).await;
    let channel = tonic::transport::Channel::from_shared(server.grpc_url())
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = HealthClient::new(channel);
    for service in ["", "zonoplan.v1.Planner"] {
        let r = health
            .check(HealthCheckRequest {
                service: service.into(),
            })
            .await
            .unwrap()
            .into_inner();
        assert_eq!(r.status(), ServingStatus::Serving, "{service:?}");
    }
    server.state.begin_shutdown();
    let mut not_serving = false;
    for _ in 0..40 {
        let r = health
            .check(HealthCheckRequest {
                service: "zonoplan.v1.Planner".into(),
            })
            .await;
        if matches!(r, Ok(ref r) if r.get_ref().status() == ServingStatus::NotServing) {
            not_serving = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert!(not_serving, "health reports NOT_SERVING during the drain");
    tokio::time::timeout(Duration::from_secs(20), server.task)
        .await
        .unwrap()
        .unwrap()
        .unwrap();
}

/// The service names a reflection client of protocol version `$v` (v1 or v1alpha) lists.
macro_rules! list_services {
    ($v:ident, $channel:expr) => {{
        use tonic_reflection::pb::$v::server_reflection_client::ServerReflectionClient;
        use tonic_reflection::pb::$v::server_reflection_request::MessageRequest;
        use tonic_reflection::pb::$v::server_reflection_response::MessageResponse;
        use tonic_reflection::pb::$v::ServerReflectionRequest;
        let mut c = ServerReflectionClient::new($channel);
        let req = ServerReflectionRequest {
            host: String::new(),
            message_request: Some(MessageRequest::ListServices(String::new())),
        };
        let mut stream = c
            .server_reflection_info(tokio_stream::iter([req]))
            .await
            .unwrap()
            .into_inner();
        let msg = stream.message().await.unwrap().unwrap();
        let Some(MessageResponse::ListServicesResponse(list)) = msg.message_response else {
            panic!("unexpected reflection answer");
        };
        list.service
            .into_iter()
            .map(|s| s.name)
            .collect::<Vec<String>>()
    }};
}

#[tokio::test]
async fn reflection_lists_the_services_in_v1_and_v1alpha() {
    let server = TestServer::default().await;
    let channel = tonic::transport::Channel::from_shared(server.grpc_url())
        .unwrap()
        .connect()
        .await
        .unwrap();
    let v1 = list_services!(v1, channel.clone());
    for name in ["zonoplan.v1.Planner", "grpc.health.v1.Health"] {
        assert!(v1.iter().any(|s| s == name), "{name} not in {v1:?}");
    }
    let v1alpha = list_services!(v1alpha, channel);
    assert!(
        v1alpha.iter().any(|s| s == "zonoplan.v1.Planner"),
        "{v1alpha:?}"
    );
    server.stop().await;
}
