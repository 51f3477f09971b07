//! gRPC clients for the server started by [`super::TestServer`].

use tonic::Code;
use tonic_types::StatusExt;
use zonoplan::grpc::pb::{self, planner_client::PlannerClient};

use super::TestServer;

pub type Client = PlannerClient<tonic::transport::Channel>;

pub async fn planner(server: &TestServer) -> Client {
    PlannerClient::connect(server.grpc_url()).await.unwrap()
}

/// The default scenario's state as a gRPC plan request (the same as
/// [`super::requests::plan_request`]).
pub fn default_plan() -> pb::PlanRequest {
    let g = |i: usize| pb::Vector {
        values: (0..3).map(|r| if r == i { 0.01 } else { 0.0 }).collect(),
    };
    pb::PlanRequest {
        state: Some(pb::Zonotope {
            center: vec![0.0, 0.0, 1.2566370614359172],
            generators: vec![g(0), g(1), g(2)],
        }),
        reference: vec![0.15, 2.0],
        walls: Some(pb::Walls {
            x_max: Some(0.22),
            ..Default::default()
        }),
        config: Some(pb::Config {
            horizon: Some(4),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// Reads a RunSession stream to its end: the steps, and the summary if one came. No step
/// may follow the summary.
pub async fn collect_session(
    client: &mut Client,
    req: pb::SessionRequest,
) -> Result<(Vec<pb::SessionStep>, Option<pb::SessionSummary>), tonic::Status> {
    let mut stream = client.run_session(req).await?.into_inner();
    let (mut steps, mut summary) = (Vec::new(), None);
    while let Some(event) = stream.message().await? {
        match event.event {
            Some(pb::session_event::Event::Step(s)) => {
                assert!(summary.is_none(), "a step after the summary");
                steps.push(s);
            }
            Some(pb::session_event::Event::Summary(s)) => summary = Some(s),
            None => panic!("an empty event"),
        }
    }
    Ok((steps, summary))
}

/// [`collect_session`] of a preset as it is.
pub async fn collect_scenario(
    client: &mut Client,
    scenario: &str,
) -> Result<(Vec<pb::SessionStep>, Option<pb::SessionSummary>), tonic::Status> {
    let req = pb::SessionRequest {
        scenario: Some(scenario.into()),
        ..Default::default()
    };
    collect_session(client, req).await
}

/// The field paths of an INVALID_ARGUMENT status's BadRequest, each with a description.
#[track_caller]
pub fn violations(status: &tonic::Status) -> Vec<String> {
    assert_eq!(status.code(), Code::InvalidArgument, "{status:?}");
    let bad = status
        .get_details_bad_request()
        .unwrap_or_else(|| panic!("no BadRequest details: {status:?}"));
    assert!(!bad.field_violations.is_empty(), "{status:?}");
    for v in &bad.field_violations {
        assert!(!v.description.is_empty(), "{v:?}");
    }
    bad.field_violations.into_iter().map(|v| v.field).collect()
}
