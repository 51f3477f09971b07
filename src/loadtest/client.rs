//! Sending one plan request and classifying what came back: an HTTP keep-alive pool (or one
//! multiplexed HTTP/2 connection) for REST, a few round-robin tonic channels for gRPC.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use bytes::Bytes;
use http_body_util::{BodyExt, Full};
use hyper::header::CONTENT_TYPE;
use hyper::{Request, Uri};
use hyper_util::client::legacy::connect::HttpConnector;
use hyper_util::client::legacy::Client;
use hyper_util::rt::TokioExecutor;
use tonic::transport::{Channel, Endpoint};

use super::target::{Target, Transport};
use crate::api::json::{ConfigJson, PlanRequestJson, ReferenceJson, WallsJson, ZonotopeJson};
use crate::grpc::pb;
use crate::grpc::pb::planner_client::PlannerClient;

/// How one request ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// A response: the HTTP status code or the gRPC code's name; `ok` for 200 / OK;
    /// `detail`, unless ok: the start of the body or the gRPC message.
    Status {
        name: String,
        ok: bool,
        detail: Option<String>,
    },
    /// No response: `connect`, `timeout`, `request`, `body`; `detail` is the error's text.
    Error { kind: &'static str, detail: String },
}

/// A cloneable handle that sends the configured request.
#[derive(Clone)]
pub enum Sender {
    Http {
        client: Box<Client<HttpConnector, Full<Bytes>>>,
        uri: Uri,
        body: Bytes,
    },
    Grpc {
        clients: Arc<[PlannerClient<Channel>]>,
        next: Arc<AtomicUsize>,
        request: Arc<pb::PlanRequest>,
    },
}

impl Sender {
    /// `http2`: one HTTP/2 (prior knowledge) connection instead of an HTTP/1.1 pool;
    /// `channels`: gRPC connections to round-robin over.
    ///
    /// # Errors
    /// A gRPC channel that cannot connect, or a body that is not a plan request (gRPC only;
    /// REST sends the body as given).
    pub async fn new(
        target: &Target,
        request: &RequestBody,
        pool: usize,
        http2: bool,
        channels: usize,
        connect_timeout: Duration,
    ) -> Result<Self, String> {
        match target.transport {
            Transport::Http => {
                let mut connector = HttpConnector::new();
                connector.set_nodelay(true);
                connector.set_connect_timeout(Some(connect_timeout));
                let client = Client::builder(TokioExecutor::new())
                    .pool_max_idle_per_host(pool)
                    .pool_idle_timeout(Duration::from_secs(30))
                    .http2_only(http2)
                    .build(connector);
                let uri: Uri = format!("http://{}/v1/plan", target.addr)
                    .parse()
                    .map_err(|e| format!("building the request URI: {e}"))?;
                Ok(Self::Http {
                    client: Box::new(client),
                    uri,
                    body: request.json.clone(),
                })
            }
            Transport::Grpc => {
                let wire = request.parsed()?;
                let endpoint = Endpoint::from_shared(format!("http://{}", target.addr))
                    .map_err(|e| format!("gRPC endpoint {}: {e}", target.addr))?
                    .connect_timeout(connect_timeout)
                    .tcp_nodelay(true);
                let mut clients = Vec::with_capacity(channels);
                for _ in 0..channels.max(1) {
                    let channel = endpoint
                        .connect()
                        .await
                        .map_err(|e| format!("connecting to {}: {}", target.url, chain(&e)))?;
                    clients.push(PlannerClient::new(channel).max_decoding_message_size(64 << 20));
                }
                Ok(Self::Grpc {
                    clients: clients.into(),
                    next: Arc::new(AtomicUsize::new(0)),
                    request: Arc::new(plan_request_pb(&wire)),
                })
            }
        }
    }

    /// Sends one request and reads the whole reply, giving up after `timeout`.
    pub async fn send(&self, timeout: Duration) -> Outcome {
        match self {
            Self::Http { client, uri, body } => {
                let req = match Request::post(uri.clone())
                    .header(CONTENT_TYPE, "application/json")
                    .body(Full::new(body.clone()))
                {
                    Ok(r) => r,
                    Err(e) => return error("request", &e),
                };
                let call = async {
                    let res = match client.request(req).await {
                        Ok(r) => r,
                        Err(e) if e.is_connect() => return error("connect", &e),
                        Err(e) => return error("request", &e),
                    };
                    let status = res.status();
                    match res.into_body().collect().await {
                        Ok(body) => {
                            let ok = status == hyper::StatusCode::OK;
                            Outcome::Status {
                                name: status.as_u16().to_string(),
                                ok,
                                detail: (!ok).then(|| snippet(&body.to_bytes())),
                            }
                        }
                        Err(e) => error("body", &e),
                    }
                };
                tokio::time::timeout(timeout, call)
                    .await
                    .unwrap_or_else(|_| timed_out(timeout))
            }
            Self::Grpc {
                clients,
                next,
                request,
            } => {
                let i = next.fetch_add(1, Ordering::Relaxed) % clients.len();
                let mut client = clients[i].clone();
                let mut req = tonic::Request::new(request.as_ref().clone());
                req.set_timeout(timeout);
                match tokio::time::timeout(timeout, client.plan(req)).await {
                    Ok(Ok(_)) => Outcome::Status {
                        name: code_name(tonic::Code::Ok).into(),
                        ok: true,
                        detail: None,
                    },
                    Ok(Err(status)) => grpc_failure(&status),
                    Err(_) => timed_out(timeout),
                }
            }
        }
    }
}

/// The request to send: the JSON text (sent as is over REST) and, parsed on demand, the
/// wire model (converted for gRPC).
#[derive(Debug, Clone)]
pub struct RequestBody {
    pub json: Bytes,
    /// Where it came from, for error messages.
    pub source: String,
}

impl RequestBody {
    /// The default scenario's state: centre (0, 0, 0.4π), generators 0.01·I₃, reference
    /// (0.15, 2), a wall at x = 0.22, horizon 4.
    pub fn default_plan() -> Self {
        let wire = default_plan_request();
        let json = serde_json::to_vec(&wire).unwrap_or_default();
        Self {
            json: json.into(),
            source: "the default request".into(),
        }
    }

    /// # Errors
    /// Not a plan request (naming the field by its JSON pointer).
    pub fn parsed(&self) -> Result<PlanRequestJson, String> {
        crate::api::parse::from_json_slice(&self.json).map_err(|v| {
            let field = if v.field.is_empty() { "/" } else { &v.field };
            format!("{}: at {field}: {}", self.source, v.message)
        })
    }
}

/// The default scenario's state as a plan request.
pub fn default_plan_request() -> PlanRequestJson {
    PlanRequestJson {
        state: ZonotopeJson {
            center: vec![0.0, 0.0, 1.256_637_061_435_917_2],
            generators: vec![
                vec![0.01, 0.0, 0.0],
                vec![0.0, 0.01, 0.0],
                vec![0.0, 0.0, 0.01],
            ],
        },
        reference: ReferenceJson::Point(vec![0.15, 2.0]),
        walls: Some(WallsJson {
            x_max: Some(0.22),
            ..WallsJson::default()
        }),
        obstacles: None,
        time: None,
        config: Some(ConfigJson {
            horizon: Some(4),
            ..ConfigJson::default()
        }),
        warm_start: None,
        previous_input: None,
    }
}

/// The canonical gRPC name of a code (`RESOURCE_EXHAUSTED`).
pub use crate::grpc::code_name;
/// The wire model as the protobuf message (the inverse of `grpc::convert::plan_request`).
pub use crate::grpc::convert::plan_request_out as plan_request_pb;

/// A status the server sent, or one tonic made up for a failure on this side: its own
/// deadline (`CANCELLED: Timeout expired`) or a failed (re)connect (`UNAVAILABLE: tcp connect
/// error`), which count as errors, not statuses.
fn grpc_failure(status: &tonic::Status) -> Outcome {
    let message = status.message();
    match status.code() {
        tonic::Code::Cancelled if message == "Timeout expired" => Outcome::Error {
            kind: "timeout",
            detail: format!("tonic: {message}"),
        },
        tonic::Code::Unavailable if message.to_ascii_lowercase().contains("connect") => {
            Outcome::Error {
                kind: "connect",
                detail: message.to_string(),
            }
        }
        code => Outcome::Status {
            name: code_name(code).into(),
            ok: false,
            detail: Some(message.chars().take(SNIPPET_CHARS).collect()),
        },
    }
}

/// How much of an error reply the report quotes.
const SNIPPET_CHARS: usize = 200;

fn snippet(body: &[u8]) -> String {
    String::from_utf8_lossy(body)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .chars()
        .take(SNIPPET_CHARS)
        .collect()
}

fn timed_out(timeout: Duration) -> Outcome {
    Outcome::Error {
        kind: "timeout",
        detail: format!("no complete reply within {} ms", timeout.as_millis()),
    }
}

fn error(kind: &'static str, e: &(dyn std::error::Error + 'static)) -> Outcome {
    Outcome::Error {
        kind,
        detail: chain(e),
    }
}

/// An error and its sources on one line.
fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let s_text = s.to_string();
        if !text.contains(&s_text) {
            text.push_str(": ");
            text.push_str(&s_text);
        }
        source = s.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_mapping_inverts_the_server_conversion() {
        let mut wire = default_plan_request();
        wire.config = Some(ConfigJson {
            step: Some(0.05),
            horizon: Some(6),
            operating_point: Some(crate::api::json::OperatingPointJson {
                state: Some(vec![0.0, 0.0, 1.0]),
                input: Some(vec![0.05, 0.0]),
            }),
            input_limits: Some(crate::api::json::InputLimitsJson {
                dv_max: Some(1.0),
                dw_max: None,
            }),
            input_bounds: Some(crate::api::json::InputBoundsJson {
                lower: vec![-0.2, -1.0],
                upper: vec![1.0, 1.0],
            }),
            model: Some(crate::api::json::ModelJson {
                kind: "ackermann".into(),
                wheelbase: Some(0.3),
                max_steering: Some(0.6),
                ..Default::default()
            }),
            weights: Some(crate::api::json::WeightsJson {
                position: Some(vec![1.0, 2.0]),
                terminal: None,
                input: Some(vec![3.0, 4.0]),
            }),
            error_bound: Some("thesis".into()),
            linearization: Some("fixed".into()),
            qp_solver: Some("active_set".into()),
            passive_safety: Some(crate::api::json::PassiveSafetyJson {
                failures: Some(vec!["stuck".into(), "zero".into()]),
                horizon: Some(0.4),
                enabled: Some(true),
            }),
            footprint: Some(crate::api::json::FootprintJson {
                kind: "polygon".into(),
                radius: None,
                vertices: Some(vec![vec![-0.02, -0.01], vec![0.03, 0.0], vec![-0.02, 0.01]]),
            }),
            acceleration_limits: Some(crate::api::json::AccelerationLimitsJson {
                linear: vec![-1.0, 0.3],
                angular: 2.84,
                lateral: Some(vec![-0.5, 0.5]),
            }),
        });
        wire.warm_start = Some(vec![vec![0.05, 0.1], vec![0.06, -0.1]]);
        wire.previous_input = Some(vec![0.05, 0.0]);
        let back = crate::grpc::convert::plan_request(&plan_request_pb(&wire)).unwrap();
        assert_eq!(back, wire);
        let default = default_plan_request();
        let back = crate::grpc::convert::plan_request(&plan_request_pb(&default)).unwrap();
        assert_eq!(back, default);
    }

    #[test]
    fn client_side_grpc_failures_are_errors() {
        let timeout = tonic::Status::cancelled("Timeout expired");
        assert!(matches!(
            grpc_failure(&timeout),
            Outcome::Error {
                kind: "timeout",
                ..
            }
        ));
        let connect = tonic::Status::unavailable("tcp connect error");
        assert!(matches!(
            grpc_failure(&connect),
            Outcome::Error {
                kind: "connect",
                ..
            }
        ));
        let shed = tonic::Status::resource_exhausted("overloaded");
        assert_eq!(
            grpc_failure(&shed),
            Outcome::Status {
                name: "RESOURCE_EXHAUSTED".into(),
                ok: false,
                detail: Some("overloaded".into())
            }
        );
    }

    #[test]
    fn default_body_is_a_plan_request() {
        assert_eq!(
            RequestBody::default_plan().parsed().unwrap(),
            default_plan_request()
        );
    }
}
