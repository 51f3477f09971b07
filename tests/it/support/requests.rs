//! Requests the tests send: JSON bodies for the server, the shipped example requests, and
//! closed-loop sessions of the scenario presets run through the service or the core.

use std::ops::ControlFlow;

use serde_json::Value;
use zonoplan::api::json::{ConfigJson, SessionRequestJson, ZonotopeJson};
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::session::{run_session, SessionOutcome, SessionSpec, SessionStep};
use zonoplan::service::request::SessionRequest;
use zonoplan::service::PlannerService;

/// The default scenario's state as a plan request.
pub fn plan_request() -> Value {
    serde_json::json!({
        "state": {"center": [0.0, 0.0, 1.2566370614359172],
                  "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        "reference": [0.15, 2.0],
        "walls": {"x_min": null, "x_max": 0.22, "y_min": null, "y_max": null},
        "config": {"horizon": 4}
    })
}

/// examples/requests/propagate_fig5_4.json, the request of Figure 5.4.
pub const FIG5_4: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/requests/propagate_fig5_4.json"
));
/// examples/requests/propagate_fig5_5.json, the request of Figure 5.5.
pub const FIG5_5: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/requests/propagate_fig5_5.json"
));
/// examples/requests/verify_default.json.
pub const VERIFY_DEFAULT: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/requests/verify_default.json"
));

/// An example request file's JSON.
pub fn example(text: &str) -> Value {
    serde_json::from_str(text).expect("the example is JSON")
}

/// A session request from its wire JSON.
pub fn session_request(body: Value) -> SessionRequest {
    let wire: SessionRequestJson = serde_json::from_value(body).expect("a wire request");
    SessionRequest::from_json(wire).expect("a valid request")
}

/// A scenario preset with the given error-bound mode (`None`: the preset's own) and,
/// optionally, another initial state.
pub fn scenario_request(
    scenario: &str,
    mode: Option<&str>,
    initial_state: Option<ZonotopeJson>,
) -> SessionRequest {
    SessionRequest::from_json(SessionRequestJson {
        scenario: Some(scenario.into()),
        initial_state,
        config: mode.map(|m| ConfigJson {
            error_bound: Some(m.into()),
            ..ConfigJson::default()
        }),
        ..SessionRequestJson::default()
    })
    .expect("valid scenario request")
}

/// A session through the service, as a client runs it: every step and the outcome.
pub fn serve_session(req: &SessionRequest) -> (Vec<SessionStep>, SessionOutcome) {
    let mut steps = Vec::new();
    let outcome = PlannerService::default()
        .run_session(req, |s| {
            steps.push(s);
            ControlFlow::Continue(())
        })
        .expect("session runs");
    (steps, outcome)
}

/// A session straight through the core (`core::session::run_session`, default QP settings).
pub fn core_session(spec: &SessionSpec) -> (Vec<SessionStep>, SessionOutcome) {
    let mut steps = Vec::new();
    let outcome = run_session(spec, QpSettings::default(), |s| {
        steps.push(s);
        ControlFlow::Continue(())
    });
    (steps, outcome)
}

/// (scenario, table, e_p (m), t(e_p)) as printed in the thesis's Chapter 6. Left out, as
/// docs/thesis-reading.md explains: Table 6.2 (repeats Table 6.4's q_x = 0.15 row) and
/// Table 6.13 row 1 (repeats 0.00184 by mistake; with that wall the centre cannot come
/// closer than about 0.01 m).
pub const THESIS_TABLES: &[(&str, &str, f64, usize)] = &[
    ("default", "6.4 default", 0.00184, 24),
    ("wall-0.15", "6.4 #1", 0.0749, 25),
    ("wall-0.19", "6.4 #2", 0.0240, 24),
    ("no-wall", "6.4 #3", 0.00991, 24),
    ("horizon6-wall-0.15", "6.7 x<0.15", 0.141, 29),
    ("horizon6-wall-0.19", "6.7 x<0.19", 0.101, 27),
    ("horizon6-wall-0.22", "6.7 x<0.22", 0.0706, 25),
    ("horizon6-no-wall", "6.7 no wall", 0.00102, 25),
    ("uncertainty-0.05", "6.9 0.05 I3", 0.0543, 24),
    ("uncertainty-0.005", "6.9 0.005 I3", 0.00991, 24),
    ("actuation-wall-0.19", "6.13 #2", 0.000755, 40),
    ("actuation-wall-0.22", "6.13 #3", 0.000755, 40),
    ("actuation-no-wall", "6.13 #4", 0.000755, 40),
];

/// The relative tolerance on e_p against the thesis's tables (the README's "within 1 %").
pub const THESIS_E_P_TOLERANCE: f64 = 0.01;
