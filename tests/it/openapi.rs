//! openapi.yaml and the REST router agree: every documented path and method is routed and
//! every routed path is documented; the examples in the spec are accepted and their replies
//! match the documented schemas; the request schemas name exactly the wire types' fields and
//! state the validator's limits; every error the router gives is a documented problem+json.
//!
//! The schemas are checked with the `jsonschema` crate as JSON Schema 2020-12 (OpenAPI 3.1's
//! dialect) defines them.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::{Arc, Mutex, OnceLock};

use axum::body::Body;
use axum::Router;
use http::{header, HeaderMap, Method, Request, StatusCode};
use http_body_util::BodyExt;
use serde_json::{json, Value};
use tower::ServiceExt;

use zonoplan::api::json::{
    BlockJson, CcgJson, ConfigJson, ConstraintsJson, FailureJson, HeadingJson, InputLimitsJson,
    MeasurementJson, ObstacleJson, OperatingPointJson, PathJson, PlanRequestJson,
    PropagateRequestJson, PropagationInputJson, ReferenceJson, SessionRequestJson,
    UncertainInputJson, VerifyRequestJson, WallsJson, WeightsJson, ZonotopeJson,
};
use zonoplan::service::propagate::propagate_limits as pl;
use zonoplan::service::runner::RunnerLimits;
use zonoplan::service::validate::limits;
use zonoplan::service::AppState;
use zonoplan::service::PlannerService;

use crate::support::http::f64s;

const SPEC_TEXT: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"));

const METHODS: [&str; 5] = ["get", "post", "put", "patch", "delete"];

fn spec() -> Value {
    serde_yaml_ng::from_str(SPEC_TEXT).expect("openapi.yaml is valid YAML")
}

fn app() -> Router {
    zonoplan::http::router(AppState::new(
        PlannerService::default(),
        RunnerLimits::default(),
    ))
}

struct Reply {
    status: StatusCode,
    headers: HeaderMap,
    body: Vec<u8>,
}

impl Reply {
    fn content_type(&self) -> &str {
        self.headers
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
    }

    fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "reply is not JSON ({e}): {}",
                String::from_utf8_lossy(&self.body)
            )
        })
    }
}

async fn send(method: &str, uri: &str, body: Vec<u8>, accept: Option<&str>) -> Reply {
    let mut req = Request::builder()
        .method(Method::from_bytes(method.to_ascii_uppercase().as_bytes()).unwrap())
        .uri(uri);
    if !body.is_empty() {
        req = req.header(header::CONTENT_TYPE, "application/json");
    }
    if let Some(a) = accept {
        req = req.header(header::ACCEPT, a);
    }
    let res = app()
        .oneshot(req.body(Body::from(body)).unwrap())
        .await
        .expect("the router is infallible");
    let (parts, body) = res.into_parts();
    let body = body.collect().await.expect("body").to_bytes().to_vec();
    Reply {
        status: parts.status,
        headers: parts.headers,
        body,
    }
}

// ---------------------------------------------------------------------------------------
// The spec, navigated.

/// Follows `$ref`s (local, `#/...`) until a non-reference node.
fn deref<'a>(spec: &'a Value, mut node: &'a Value) -> &'a Value {
    for _ in 0..32 {
        match node.get("$ref").and_then(Value::as_str) {
            Some(r) => {
                let ptr = r
                    .strip_prefix('#')
                    .unwrap_or_else(|| panic!("only local $refs are used: {r}"));
                node = spec
                    .pointer(ptr)
                    .unwrap_or_else(|| panic!("dangling $ref {r}"));
            }
            None => return node,
        }
    }
    panic!("$ref loop")
}

fn schema<'a>(spec: &'a Value, name: &str) -> &'a Value {
    spec.pointer(&format!("/components/schemas/{name}"))
        .unwrap_or_else(|| panic!("no schema {name}"))
}

/// (path, method) of every documented operation.
fn operations(spec: &Value) -> Vec<(String, String)> {
    let mut ops = Vec::new();
    for (path, item) in spec["paths"].as_object().expect("paths") {
        for method in item.as_object().expect("path item").keys() {
            if METHODS.contains(&method.as_str()) || method == "head" || method == "options" {
                ops.push((path.clone(), method.clone()));
            }
        }
    }
    ops
}

fn operation<'a>(spec: &'a Value, path: &str, method: &str) -> &'a Value {
    spec["paths"][path]
        .get(method)
        .unwrap_or_else(|| panic!("{method} {path} is not in the spec"))
}

/// A concrete URI for a templated path: each `{param}` becomes its example (or first enum
/// value).
fn concrete(spec: &Value, path: &str, op: &Value) -> String {
    let mut uri = path.to_string();
    for p in op["parameters"].as_array().into_iter().flatten() {
        let p = deref(spec, p);
        if p["in"] != "path" {
            continue;
        }
        let name = p["name"].as_str().unwrap();
        let s = deref(spec, &p["schema"]);
        let value = p
            .get("example")
            .or_else(|| s.get("example"))
            .or_else(|| s["enum"].get(0))
            .and_then(Value::as_str)
            .unwrap_or_else(|| panic!("path parameter {name} of {path} needs an example"));
        uri = uri.replace(&format!("{{{name}}}"), value);
    }
    assert!(!uri.contains('{'), "unfilled template in {uri}");
    uri
}

/// The named examples of a request body's JSON media type.
fn request_examples(spec: &Value, path: &str, method: &str) -> Vec<(String, Value)> {
    media_examples(
        spec,
        &operation(spec, path, method)["requestBody"]["content"]["application/json"],
    )
}

/// The JSON request body schema of `POST path`.
fn request_schema<'a>(spec: &'a Value, path: &str) -> &'a Value {
    &operation(spec, path, "post")["requestBody"]["content"]["application/json"]["schema"]
}

/// The named examples (and the single `example`) of one media type object.
fn media_examples(spec: &Value, media: &Value) -> Vec<(String, Value)> {
    let mut out: Vec<(String, Value)> = media["examples"]
        .as_object()
        .into_iter()
        .flatten()
        .map(|(k, v)| (k.clone(), deref(spec, v)["value"].clone()))
        .collect();
    if let Some(v) = media.get("example") {
        out.push(("example".into(), v.clone()));
    }
    out
}

fn response<'a>(spec: &'a Value, path: &str, method: &str, status: u16) -> Option<&'a Value> {
    operation(spec, path, method)["responses"]
        .get(status.to_string())
        .map(|r| deref(spec, r))
}

fn response_schema<'a>(
    spec: &'a Value,
    path: &str,
    method: &str,
    status: u16,
    media: &str,
) -> &'a Value {
    let r = response(spec, path, method, status)
        .unwrap_or_else(|| panic!("{method} {path}: {status} is not documented"));
    &r["content"][media]["schema"]
}

// ---------------------------------------------------------------------------------------
// Replies and requests checked against the spec with the `jsonschema` crate: OpenAPI 3.1's
// schema dialect is JSON Schema 2020-12, and every keyword the document uses is checked as
// that draft defines it.

/// A validator for `schema`, a node of the spec: the node, with the spec's `components`
/// beside it so that its local `$ref`s (`#/components/schemas/...`) resolve. Compiled once
/// per distinct node.
fn validator(spec: &Value, schema: &Value) -> Arc<jsonschema::Validator> {
    static CACHE: OnceLock<Mutex<HashMap<String, Arc<jsonschema::Validator>>>> = OnceLock::new();
    let key = schema.to_string();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(v) = cache.lock().unwrap().get(&key) {
        return v.clone();
    }
    let mut root = match schema {
        Value::Bool(b) => json!({ "allOf": [b] }),
        other => other.clone(),
    };
    root["components"] = spec["components"].clone();
    let compiled = Arc::new(
        jsonschema::draft202012::new(&root)
            .unwrap_or_else(|e| panic!("openapi.yaml has a schema that does not compile: {e}")),
    );
    cache.lock().unwrap().insert(key, compiled.clone());
    compiled
}

#[track_caller]
fn assert_valid(spec: &Value, schema: &Value, v: &Value, what: &str) {
    let errors: Vec<String> = validator(spec, schema)
        .iter_errors(v)
        .map(|e| format!("{}: {e}", e.instance_path()))
        .collect();
    assert!(
        errors.is_empty(),
        "{what} does not match its schema:\n  {}\nvalue: {v}",
        errors.join("\n  ")
    );
}

fn is_valid(spec: &Value, schema: &Value, v: &Value) -> bool {
    validator(spec, schema).is_valid(v)
}

/// Every field of a reply is documented: response schemas stay open (clients must ignore
/// fields they do not know), so this, not `additionalProperties: false`, is what keeps a
/// field the server adds from going undocumented.
#[track_caller]
fn assert_documented(spec: &Value, schema: &Value, v: &Value, at: &str) {
    let s = deref(spec, schema);
    let mut alternatives = false;
    for key in ["oneOf", "anyOf"] {
        for alt in s.get(key).and_then(Value::as_array).into_iter().flatten() {
            alternatives = true;
            if is_valid(spec, alt, v) {
                assert_documented(spec, alt, v, at);
            }
        }
    }
    match v {
        Value::Object(o) => {
            let props = s.get("properties").and_then(Value::as_object);
            if props.is_none() && alternatives {
                return;
            }
            for (k, item) in o {
                let sub = props
                    .and_then(|p| p.get(k))
                    .unwrap_or_else(|| panic!("{at}/{k} is in the reply but not in the spec"));
                assert_documented(spec, sub, item, &format!("{at}/{k}"));
            }
        }
        Value::Array(a) => {
            let prefix = s
                .get("prefixItems")
                .and_then(Value::as_array)
                .map_or(&[][..], Vec::as_slice);
            for (i, item) in a.iter().enumerate() {
                if let Some(sub) = prefix.get(i).or_else(|| s.get("items")) {
                    assert_documented(spec, sub, item, &format!("{at}/{i}"));
                }
            }
        }
        _ => {}
    }
}

// ---------------------------------------------------------------------------------------
// Paths and methods.

/// (path, method) of every route the router serves, from the router's own table.
fn routed() -> BTreeSet<(String, String)> {
    let out: BTreeSet<(String, String)> = zonoplan::http::route_table()
        .into_iter()
        .map(|(method, path)| (path.to_string(), method.as_str().to_ascii_lowercase()))
        .collect();
    assert!(!out.is_empty(), "the router has no routes");
    for (path, method) in &out {
        assert!(METHODS.contains(&method.as_str()), "{method} {path}");
    }
    out
}

/// The spec's path template in axum's syntax is the same (`{name}`), so they compare as text.
#[test]
fn every_routed_path_is_documented() {
    let spec = spec();
    let documented: BTreeSet<(String, String)> = operations(&spec).into_iter().collect();
    let routed = routed();
    let undocumented: Vec<_> = routed.difference(&documented).collect();
    assert!(
        undocumented.is_empty(),
        "routed but not in openapi.yaml: {undocumented:?}"
    );
    let unrouted: Vec<_> = documented.difference(&routed).collect();
    assert!(
        unrouted.is_empty(),
        "in openapi.yaml but not routed: {unrouted:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_documented_operation_is_routed_and_others_get_405() {
    let spec = spec();
    let mut by_path: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (path, method) in operations(&spec) {
        by_path.entry(path).or_default().insert(method);
    }
    for (path, methods) in &by_path {
        for method in methods {
            let op = operation(&spec, path, method);
            let uri = concrete(&spec, path, op);
            let body = request_examples(&spec, path, method)
                .first()
                .map(|(_, v)| serde_json::to_vec(v).unwrap())
                .unwrap_or_default();
            let reply = send(method, &uri, body, None).await;
            let code = reply.status.as_u16();
            assert!(
                code != 404 && code != 405,
                "{method} {uri} (documented) is not routed: {code} {}",
                String::from_utf8_lossy(&reply.body)
            );
            assert!(
                response(&spec, path, method, code).is_some(),
                "{method} {uri} answered {code}, which its spec entry does not document"
            );
        }
        // Methods the spec does not list are not routed: 405 with an Allow header naming
        // exactly the documented ones (HEAD comes with GET).
        let uri = concrete(
            &spec,
            path,
            operation(&spec, path, methods.first().unwrap()),
        );
        for method in METHODS.iter().filter(|m| !methods.contains(**m)) {
            let reply = send(method, &uri, Vec::new(), None).await;
            assert_eq!(
                reply.status,
                StatusCode::METHOD_NOT_ALLOWED,
                "{method} {uri} is routed but not in the spec"
            );
            assert_problem(&spec, &reply, 405);
            let allow: BTreeSet<String> = reply
                .headers
                .get(header::ALLOW)
                .and_then(|v| v.to_str().ok())
                .unwrap_or("")
                .split(',')
                .map(|m| m.trim().to_ascii_lowercase())
                .filter(|m| !m.is_empty() && m != "head" && m != "options")
                .collect();
            assert_eq!(&allow, methods, "Allow header of {uri}");
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unrouted_paths_get_a_problem_404() {
    let spec = spec();
    for uri in [
        "/v1",
        "/v1/plans",
        "/console/",
        "/console/nope.js",
        "/console/console.js/extra",
        "/v1/scenarios/default/extra",
        "/v2/plan",
    ] {
        let reply = send("get", uri, Vec::new(), None).await;
        assert_eq!(reply.status, StatusCode::NOT_FOUND, "{uri}");
        assert_problem(&spec, &reply, 404);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_spec_is_served_as_written() {
    let spec = spec();
    let version = spec["openapi"].as_str().expect("openapi version");
    assert!(version.starts_with("3."), "{version}");
    assert_eq!(zonoplan::http::OPENAPI_YAML, SPEC_TEXT);
    let reply = send("get", "/openapi.yaml", Vec::new(), None).await;
    assert_eq!(reply.status, StatusCode::OK);
    assert!(
        reply.content_type().starts_with("application/yaml"),
        "{}",
        reply.content_type()
    );
    assert!(
        response(&spec, "/openapi.yaml", "get", 200).unwrap()["content"]
            .get("application/yaml")
            .is_some(),
        "the spec documents its own media type"
    );
    assert_eq!(reply.body, SPEC_TEXT.as_bytes());
}

// ---------------------------------------------------------------------------------------
// Examples and replies.

#[track_caller]
fn assert_problem(spec: &Value, reply: &Reply, status: u16) {
    assert_eq!(reply.status.as_u16(), status);
    assert!(
        reply.content_type().starts_with("application/problem+json"),
        "{} for a {status}",
        reply.content_type()
    );
    let body = reply.json();
    assert_valid(spec, schema(spec, "Problem"), &body, "the problem body");
    assert_eq!(body["status"], status);
}

/// POSTs `body` as JSON, in-process.
async fn post_json(path: &str, body: &Value) -> Reply {
    send("post", path, serde_json::to_vec(body).unwrap(), None).await
}

/// POSTs `body` in-process; it must be answered 200 with JSON, which is returned.
async fn post_ok(path: &str, body: &Value) -> Value {
    let reply = post_json(path, body).await;
    assert_eq!(
        reply.status,
        StatusCode::OK,
        "{path}: {}",
        String::from_utf8_lossy(&reply.body)
    );
    reply.json()
}

/// POSTs a request example in-process: it must be answered 200 with JSON that is valid
/// against, and documented by, the `ok` schema. Returns the body.
async fn example_reply(spec: &Value, ok: &Value, path: &str, name: &str, example: &Value) -> Value {
    let reply = post_json(path, example).await;
    assert_eq!(
        reply.status,
        StatusCode::OK,
        "{path} example {name}: {}",
        String::from_utf8_lossy(&reply.body)
    );
    assert!(reply.content_type().starts_with("application/json"));
    let body = reply.json();
    assert_valid(
        spec,
        ok,
        &body,
        &format!("the reply to {path} example {name}"),
    );
    assert_documented(spec, ok, &body, "");
    body
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_examples_are_accepted_and_replies_match_the_schema() {
    let spec = spec();
    let request = &operation(&spec, "/v1/plan", "post")["requestBody"]["content"]
        ["application/json"]["schema"];
    let ok = response_schema(&spec, "/v1/plan", "post", 200, "application/json");
    let required: Vec<&str> = deref(&spec, ok)["required"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    for field in [
        "status",
        "controls",
        "predicted",
        "model_error",
        "tightening",
        "cost",
        "solver",
        "timing_us",
    ] {
        assert!(
            required.contains(&field),
            "API.md's {field} is not required"
        );
    }
    let examples = request_examples(&spec, "/v1/plan", "post");
    assert!(!examples.is_empty(), "POST /v1/plan has request examples");
    for (name, example) in examples {
        assert_valid(&spec, request, &example, &format!("plan example {name}"));
        let body = example_reply(&spec, ok, "/v1/plan", &name, &example).await;
        for field in &required {
            assert!(body.get(*field).is_some(), "{field} missing: {body}");
        }
        let n = example["config"]["horizon"].as_u64().unwrap_or(4) as usize;
        if body["status"] == "optimal" {
            assert_eq!(body["controls"].as_array().unwrap().len(), n, "N controls");
            assert_eq!(
                body["predicted"].as_array().unwrap().len(),
                n + 1,
                "N+1 sets"
            );
        } else {
            assert!(body["controls"].is_null() && body["predicted"].is_null());
        }
        assert_eq!(body["model_error"].as_array().unwrap().len(), n + 1);
        assert_eq!(body["tightening"].as_array().unwrap().len(), n + 1);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn session_examples_are_accepted_as_json_and_as_ndjson() {
    let spec = spec();
    let request = &operation(&spec, "/v1/sessions", "post")["requestBody"]["content"]
        ["application/json"]["schema"];
    let ok = response_schema(&spec, "/v1/sessions", "post", 200, "application/json");
    let line = response_schema(&spec, "/v1/sessions", "post", 200, "application/x-ndjson");
    let examples = request_examples(&spec, "/v1/sessions", "post");
    assert!(
        !examples.is_empty(),
        "POST /v1/sessions has request examples"
    );
    for (name, example) in examples {
        assert_valid(&spec, request, &example, &format!("session example {name}"));
        let bytes = serde_json::to_vec(&example).unwrap();
        let reply = send("post", "/v1/sessions", bytes.clone(), None).await;
        assert_eq!(
            reply.status,
            StatusCode::OK,
            "session example {name}: {}",
            String::from_utf8_lossy(&reply.body)
        );
        let body = reply.json();
        assert_valid(
            &spec,
            ok,
            &body,
            &format!("the reply to session example {name}"),
        );
        assert_documented(&spec, ok, &body, "");
        let steps = body["steps"].as_array().unwrap().len();
        assert_eq!(body["metrics"]["steps"], steps);

        let reply = send("post", "/v1/sessions", bytes, Some("application/x-ndjson")).await;
        assert_eq!(reply.status, StatusCode::OK);
        assert!(
            reply.content_type().starts_with("application/x-ndjson"),
            "{}",
            reply.content_type()
        );
        let text = String::from_utf8(reply.body).unwrap();
        let lines: Vec<Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).expect("each line is JSON"))
            .collect();
        assert_eq!(lines.len(), steps + 1, "a line per step, then the summary");
        for (i, l) in lines.iter().enumerate() {
            assert_valid(
                &spec,
                line,
                l,
                &format!("NDJSON line {i} of example {name}"),
            );
            assert_documented(&spec, line, l, "");
        }
        for l in &lines[..steps] {
            assert!(is_valid(&spec, schema(&spec, "SessionStep"), l), "{l}");
        }
        assert!(is_valid(
            &spec,
            schema(&spec, "SessionSummary"),
            &lines[steps]
        ));
    }
    // No body at all is the default scenario.
    let reply = send("post", "/v1/sessions", Vec::new(), None).await;
    assert_eq!(reply.status, StatusCode::OK);
    assert_valid(&spec, ok, &reply.json(), "the reply to an empty body");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn propagate_examples_are_accepted_and_replies_match_the_schema() {
    let spec = spec();
    let request = request_schema(&spec, "/v1/propagate");
    let ok = response_schema(&spec, "/v1/propagate", "post", 200, "application/json");
    let examples = request_examples(&spec, "/v1/propagate", "post");
    let mut inputs = BTreeSet::new();
    for (name, example) in examples {
        assert_valid(
            &spec,
            request,
            &example,
            &format!("propagate example {name}"),
        );
        let body = example_reply(&spec, ok, "/v1/propagate", &name, &example).await;
        assert_eq!(
            body["model"],
            example.get("model").unwrap_or(&json!("exact")).clone()
        );
        let sets = body["sets"].as_array().unwrap();
        match &example["input"] {
            Value::Array(u) => {
                inputs.insert("[v, ω]");
                assert_eq!(sets.len(), 1, "{name}: one set for a known input");
                assert_eq!(sets[0]["angular_velocity"].as_f64(), u[1].as_f64());
                assert!(body["envelope"].is_null(), "{name}");
            }
            Value::Object(u) => {
                inputs.insert("interval");
                let n = u
                    .get("samples")
                    .and_then(Value::as_u64)
                    .unwrap_or(pl::DEFAULT_SAMPLES);
                assert_eq!(sets.len() as u64, n, "{name}: one set per ω sample");
                let range = f64s(&u["angular_velocity"]);
                let omegas: Vec<f64> = sets
                    .iter()
                    .map(|s| s["angular_velocity"].as_f64().unwrap())
                    .collect();
                assert_eq!(omegas[0], range[0], "{name}: the first sample is ω_min");
                assert_eq!(
                    omegas[omegas.len() - 1],
                    range[1],
                    "{name}: the last is ω_max"
                );
                assert!(omegas.windows(2).all(|w| w[0] < w[1]), "{omegas:?}");
                assert_eq!(f64s(&body["envelope"]["angular_velocity"]), range);
            }
            other => panic!("{name}: input {other}"),
        }
        let directions = example["directions"]
            .as_u64()
            .unwrap_or(pl::DEFAULT_DIRECTIONS) as usize;
        for set in sets
            .iter()
            .chain(body["envelope"].as_object().map(|_| &body["envelope"]))
        {
            let polygon = set["polygon"].as_array().unwrap();
            assert!(
                (3..=directions).contains(&polygon.len()),
                "{name}: {} vertices from {directions} directions",
                polygon.len()
            );
            let generators = set["set"]["generators"].as_array().unwrap().len() as u64;
            let blocks: u64 = set["set"]["blocks"]
                .as_array()
                .unwrap()
                .iter()
                .map(|b| b["size"].as_u64().unwrap())
                .sum();
            assert_eq!(
                blocks, generators,
                "{name}: the blocks cover the generators"
            );
            let (lo, hi) = (
                f64s(&set["bounding_box"]["min"]),
                f64s(&set["bounding_box"]["max"]),
            );
            assert!(lo[0] <= hi[0] && lo[1] <= hi[1], "{name}: {lo:?} {hi:?}");
        }
    }
    assert_eq!(
        inputs,
        BTreeSet::from(["[v, ω]", "interval"]),
        "POST /v1/propagate has an example of each input form"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn verify_examples_are_accepted_and_replies_match_the_schema() {
    let spec = spec();
    let request = request_schema(&spec, "/v1/verify");
    let ok = response_schema(&spec, "/v1/verify", "post", 200, "application/json");
    let examples = request_examples(&spec, "/v1/verify", "post");
    assert!(!examples.is_empty(), "POST /v1/verify has request examples");
    for (name, example) in examples {
        assert_valid(&spec, request, &example, &format!("verify example {name}"));
        let body = example_reply(&spec, ok, "/v1/verify", &name, &example).await;
        let n = example["config"]["horizon"].as_u64().unwrap_or(4) as usize;
        let per_step = body["per_step"].as_array().unwrap();
        assert_eq!(per_step.len(), n + 1, "{name}: j = 0..N");
        for (j, c) in per_step.iter().enumerate() {
            assert_eq!(c["j"], j);
        }
        assert_eq!(
            body["samples"],
            example.get("samples").cloned().unwrap_or(json!(10_000))
        );
        assert_eq!(
            body["seed"],
            example.get("seed").cloned().unwrap_or(json!(0))
        );
        let mode = example["config"]["error_bound"].as_str().unwrap_or("tight");
        assert_eq!(body["plan"]["error_bound"], mode);
        let tube = if mode == "thesis" { "thesis" } else { "sound" };
        assert_eq!(body["tube_error_bound"], tube, "{name}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn svg_figures_are_documented_and_served() {
    const SVG: &str = "image/svg+xml";
    let spec = spec();
    for path in ["/v1/plan", "/v1/sessions", "/v1/propagate"] {
        let s = response_schema(&spec, path, "post", 200, SVG);
        assert_eq!(
            s["type"], "string",
            "POST {path} documents {SVG} as a string"
        );
        let (name, example) = request_examples(&spec, path, "post")
            .into_iter()
            .next()
            .unwrap();
        let reply = send(
            "post",
            path,
            serde_json::to_vec(&example).unwrap(),
            Some(SVG),
        )
        .await;
        assert_eq!(
            reply.status,
            StatusCode::OK,
            "POST {path} example {name} with Accept: {SVG}: {}",
            String::from_utf8_lossy(&reply.body)
        );
        assert!(
            reply.content_type().starts_with(SVG),
            "POST {path}: {}",
            reply.content_type()
        );
        let text = String::from_utf8(reply.body.clone()).expect("an SVG document is text");
        assert!(
            text.contains("<svg") && text.trim_end().ends_with("</svg>"),
            "{path}: {text:.200}"
        );
        // Errors stay problem+json whatever the client accepts.
        let reply = send("post", path, br#"{"bogus": 1}"#.to_vec(), Some(SVG)).await;
        assert_problem(&spec, &reply, 400);
    }
    assert!(
        response(&spec, "/v1/verify", "post", 200).unwrap()["content"]
            .get(SVG)
            .is_none(),
        "POST /v1/verify draws no figure"
    );
}

/// Every example of a response (named or single, also the NDJSON lines) matches its schema
/// and names only documented fields.
#[test]
fn response_examples_match_their_schemas() {
    let spec = spec();
    let mut checked = BTreeSet::new();
    for (path, method) in operations(&spec) {
        let responses = operation(&spec, &path, &method)["responses"]
            .as_object()
            .unwrap();
        for (status, r) in responses {
            let r = deref(&spec, r);
            for (media, m) in r["content"].as_object().into_iter().flatten() {
                for (name, example) in media_examples(&spec, m) {
                    let what = format!("{method} {path} {status} {media} example {name}");
                    let values: Vec<Value> = if media == "application/x-ndjson" {
                        example
                            .as_str()
                            .expect("an NDJSON example is text")
                            .lines()
                            .map(|l| serde_json::from_str(l).expect("each line is JSON"))
                            .collect()
                    } else {
                        vec![example]
                    };
                    for v in &values {
                        assert_valid(&spec, &m["schema"], v, &what);
                        assert_documented(&spec, &m["schema"], v, "");
                    }
                    checked.insert(format!("{path} {status}"));
                }
            }
        }
    }
    for must in [
        "/v1/plan 200",
        "/v1/propagate 200",
        "/v1/propagate 422",
        "/v1/verify 200",
        "/v1/verify 422",
    ] {
        assert!(
            checked.contains(must),
            "{must} has a response example: {checked:?}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn scenarios_match_the_schema_and_the_name_enum() {
    let spec = spec();
    let list = response_schema(&spec, "/v1/scenarios", "get", 200, "application/json");
    let reply = send("get", "/v1/scenarios", Vec::new(), None).await;
    assert_eq!(reply.status, StatusCode::OK);
    let body = reply.json();
    assert_valid(&spec, list, &body, "GET /v1/scenarios");
    assert_documented(&spec, list, &body, "");
    let served: Vec<Value> = body["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].clone())
        .collect();
    let documented = schema(&spec, "ScenarioName")["enum"].as_array().unwrap();
    assert_eq!(
        &served, documented,
        "ScenarioName's enum lists the presets in file order"
    );
    let one = response_schema(
        &spec,
        "/v1/scenarios/{name}",
        "get",
        200,
        "application/json",
    );
    let request = schema(&spec, "SessionRequest");
    for name in documented {
        let name = name.as_str().unwrap();
        let reply = send("get", &format!("/v1/scenarios/{name}"), Vec::new(), None).await;
        assert_eq!(reply.status, StatusCode::OK, "{name}");
        let s = reply.json();
        assert_valid(&spec, one, &s, &format!("scenario {name}"));
        assert_documented(&spec, one, &s, "");
        // A preset's parameters are themselves a valid session request.
        let mut as_request = s.clone();
        let obj = as_request.as_object_mut().unwrap();
        for k in ["name", "description", "source"] {
            obj.remove(k);
        }
        obj.insert("scenario".into(), json!(name));
        assert_valid(
            &spec,
            request,
            &as_request,
            &format!("scenario {name} as a request"),
        );
    }
    let reply = send("get", "/v1/scenarios/no-such-preset", Vec::new(), None).await;
    assert!(response(&spec, "/v1/scenarios/{name}", "get", 404).is_some());
    assert_problem(&spec, &reply, 404);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn operations_endpoints_match_the_schema() {
    let spec = spec();
    for path in ["/healthz", "/readyz"] {
        let reply = send("get", path, Vec::new(), None).await;
        assert_eq!(reply.status, StatusCode::OK, "{path}");
        let s = response_schema(&spec, path, "get", 200, "application/json");
        assert_valid(&spec, s, &reply.json(), path);
    }
    let reply = send("get", "/metrics", Vec::new(), None).await;
    assert_eq!(reply.status, StatusCode::OK);
    assert!(reply.content_type().starts_with("text/plain"));
    assert!(response(&spec, "/metrics", "get", 200).unwrap()["content"]
        .get("text/plain")
        .is_some());
}

// ---------------------------------------------------------------------------------------
// Errors.

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn errors_are_documented_problems() {
    let spec = spec();
    for path in ["/v1/plan", "/v1/sessions", "/v1/propagate", "/v1/verify"] {
        for status in [400, 413, 422, 500, 503, 504] {
            let r = response(&spec, path, "post", status)
                .unwrap_or_else(|| panic!("POST {path} documents {status}"));
            assert!(
                r["content"].get("application/problem+json").is_some(),
                "POST {path} {status} is problem+json"
            );
        }
        let retry = response(&spec, path, "post", 503).unwrap();
        assert!(
            retry["headers"].get("Retry-After").is_some(),
            "503 carries Retry-After"
        );

        // 400: not JSON, a wrong type, an unknown field.
        for body in [
            &b"{"[..],
            b"[1, 2",
            br#"{"reference": "x"}"#,
            br#"{"bogus": 1}"#,
        ] {
            let reply = send("post", path, body.to_vec(), None).await;
            assert_problem(&spec, &reply, 400);
            assert!(
                !reply.json()["errors"].as_array().unwrap().is_empty(),
                "a 400 names the field"
            );
        }
        // 413: over 1 MiB.
        let big = vec![b' '; limits::MAX_BODY_BYTES + 1];
        let reply = send("post", path, big, None).await;
        assert_problem(&spec, &reply, 413);
    }
    // 422: well-formed but out of the documented limits; each field is named.
    let body = json!({
        "state": {"center": [0, 0, 1e4]},
        "reference": [0, 0],
        "walls": {"x_min": 1, "x_max": 0},
        "config": {"horizon": 0}
    });
    let reply = post_json("/v1/plan", &body).await;
    assert_problem(&spec, &reply, 422);
    let pointers: Vec<Value> = reply.json()["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pointer"].clone())
        .collect();
    for p in ["/state/center/2", "/walls/x_min", "/config/horizon"] {
        assert!(pointers.contains(&json!(p)), "{p} in {pointers:?}");
    }
    let reply = post_json("/v1/sessions", &json!({"scenario": "nope"})).await;
    assert_problem(&spec, &reply, 422);

    // The documented 422 examples are what the server says for such requests.
    let propagate = json!({
        "position_set": {"center": [0, 0], "generators": [[0.05, 0], [0, 0.05]],
                         "blocks": [{"norm": "2", "size": 2}, {"norm": "inf", "size": 1}]},
        "heading": {"nominal": 0, "deviation": 0.1},
        "input": {"speed": 1, "angular_velocity": [0, 0.5], "samples": 40},
        "step": 0.1,
        "directions": 64
    });
    let verify = json!({
        "state": {"center": [0, 0, 1.2566370614359172],
                  "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        "reference": [0.15, 2],
        "walls": {"x_max": 0.22},
        "config": {"horizon": 64},
        "samples": 100000,
        "seed": 1
    });
    for (path, body) in [("/v1/propagate", propagate), ("/v1/verify", verify)] {
        let reply = post_json(path, &body).await;
        assert_problem(&spec, &reply, 422);
        let documented = &response(&spec, path, "post", 422).unwrap()["content"]
            ["application/problem+json"]["example"];
        assert_eq!(reply.json()["errors"], documented["errors"], "POST {path}");
        assert_eq!(reply.json()["detail"], documented["detail"], "POST {path}");
    }
}

// ---------------------------------------------------------------------------------------
// Request schemas against the wire types and the validator's limits.

/// Every object schema reachable from `schema` (through $ref, properties, items, oneOf,
/// anyOf) sets `additionalProperties: false`.
fn assert_closed(spec: &Value, schema: &Value, at: &str) {
    let s = deref(spec, schema);
    let Some(obj) = s.as_object() else { return };
    let is_object = match obj.get("type") {
        Some(Value::String(t)) => t == "object",
        Some(Value::Array(ts)) => ts.contains(&json!("object")),
        _ => obj.contains_key("properties"),
    };
    if is_object {
        assert_eq!(
            obj.get("additionalProperties"),
            Some(&Value::Bool(false)),
            "the request object at {at} must set additionalProperties: false"
        );
    }
    for (k, sub) in obj
        .get("properties")
        .and_then(Value::as_object)
        .into_iter()
        .flatten()
    {
        assert_closed(spec, sub, &format!("{at}/{k}"));
    }
    for key in ["oneOf", "anyOf", "prefixItems"] {
        for sub in obj.get(key).and_then(Value::as_array).into_iter().flatten() {
            assert_closed(spec, sub, at);
        }
    }
    if let Some(items) = obj.get("items") {
        assert_closed(spec, items, &format!("{at}/*"));
    }
}

/// Every property the schema names is present in `v` (recursively through objects the
/// schema describes): with a fully populated wire value, a spec field the server does not
/// know fails here, and one the spec lacks fails validation (additionalProperties: false).
fn assert_all_properties_present(spec: &Value, schema: &Value, v: &Value, at: &str) {
    let s = deref(spec, schema);
    if let Some(alts) = s.get("oneOf").and_then(Value::as_array) {
        for alt in alts {
            if is_valid(spec, alt, v) {
                assert_all_properties_present(spec, alt, v, at);
            }
        }
    }
    let (Some(props), Some(o)) = (
        s.get("properties").and_then(Value::as_object),
        v.as_object(),
    ) else {
        return;
    };
    for (k, sub) in props {
        // A property that may only be null is another variant's field, named so that its
        // null (= absent) stays valid: it has no value to be present with.
        if sub.get("type") == Some(&Value::from("null")) {
            continue;
        }
        let item = o
            .get(k)
            .unwrap_or_else(|| panic!("{at}/{k} is in the spec but not in the wire type"));
        assert_all_properties_present(spec, sub, item, &format!("{at}/{k}"));
    }
}

fn zonotope() -> ZonotopeJson {
    ZonotopeJson {
        center: vec![0.0, 0.0, 1.2566370614359172],
        generators: vec![vec![0.01, 0.0, 0.0], vec![0.0, 0.01, 0.0]],
    }
}

fn full_config() -> ConfigJson {
    ConfigJson {
        step: Some(0.1),
        horizon: Some(4),
        operating_point: Some(OperatingPointJson {
            state: Some(vec![0.0, 0.0, 1.0]),
            input: Some(vec![0.05, 0.0]),
        }),
        input_limits: Some(InputLimitsJson {
            dv_max: Some(1.0),
            dw_max: Some(0.5),
        }),
        input_bounds: Some(zonoplan::api::json::InputBoundsJson {
            lower: vec![-0.2, -0.5],
            upper: vec![1.0, 0.5],
        }),
        model: Some(zonoplan::api::json::ModelJson {
            kind: "ackermann".into(),
            wheelbase: Some(0.25),
            max_steering: Some(0.5),
            ..Default::default()
        }),
        weights: Some(WeightsJson {
            position: Some(vec![1e4, 1e4]),
            terminal: Some(vec![1e6, 1e6]),
            input: Some(vec![1e3, 1e3]),
        }),
        error_bound: Some("sound".into()),
        linearization: Some("current".into()),
        qp_solver: Some("active_set".into()),
        passive_safety: Some(zonoplan::api::json::PassiveSafetyJson {
            failures: Some(vec!["stuck".into(), "zero".into(), "nominal".into()]),
            horizon: Some(0.4),
            enabled: Some(true),
        }),
        footprint: Some(zonoplan::api::json::FootprintJson {
            kind: "polygon".into(),
            radius: None,
            vertices: Some(vec![
                vec![-0.02, -0.01],
                vec![0.03, -0.01],
                vec![0.03, 0.01],
            ]),
        }),
        acceleration_limits: Some(zonoplan::api::json::AccelerationLimitsJson {
            linear: vec![-1.0, 0.3],
            angular: 2.84,
            // The omni model's (a unicycle's request refuses it): named by the wire type.
            lateral: Some(vec![-1.0, 1.0]),
        }),
    }
}

fn full_walls() -> WallsJson {
    WallsJson {
        x_min: Some(-1.0),
        x_max: Some(0.22),
        y_min: Some(-1.0),
        y_max: Some(5.0),
    }
}

/// One obstacle of each kind, every optional field set.
fn full_obstacles() -> Vec<ObstacleJson> {
    vec![
        ObstacleJson::HalfPlane {
            normal: vec![0.94, -0.34],
            offset: 0.1,
        },
        ObstacleJson::Polygon {
            vertices: vec![
                vec![-0.1, 0.8],
                vec![0.05, 0.8],
                vec![0.05, 1.0],
                vec![-0.1, 1.0],
            ],
            velocity: Some(vec![0.0, 0.1]),
        },
        ObstacleJson::Disc {
            center: vec![0.3, 1.2],
            radius: 0.05,
            velocity: Some(vec![-0.2, 0.0]),
        },
    ]
}

/// A CCG with every field set: an ℓ_2 disc and an ℓ_∞ segment, one constraint.
fn full_ccg() -> CcgJson {
    CcgJson {
        center: vec![0.1, -0.2],
        generators: vec![vec![0.05, 0.0], vec![0.0, 0.05], vec![0.02, 0.02]],
        constraints: Some(ConstraintsJson {
            matrix: vec![vec![0.0, 0.0, 1.0]],
            vector: vec![0.5],
        }),
        blocks: Some(vec![
            BlockJson {
                norm: "2".into(),
                size: 2,
            },
            BlockJson {
                norm: "inf".into(),
                size: 1,
            },
        ]),
    }
}

fn full_propagate(input: PropagationInputJson) -> PropagateRequestJson {
    PropagateRequestJson {
        position_set: full_ccg(),
        heading: HeadingJson {
            nominal: 0.6,
            deviation: 0.3,
        },
        input,
        step: 0.1,
        model: Some("thesis".into()),
        directions: Some(16),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn request_schemas_name_the_wire_fields() {
    let spec = spec();
    let plan_schema = request_schema(&spec, "/v1/plan");
    let session_schema = request_schema(&spec, "/v1/sessions");
    let propagate_schema = request_schema(&spec, "/v1/propagate");
    let verify_schema = request_schema(&spec, "/v1/verify");
    assert_closed(&spec, plan_schema, "PlanRequest");
    assert_closed(&spec, session_schema, "SessionRequest");
    assert_closed(&spec, propagate_schema, "PropagateRequest");
    assert_closed(&spec, verify_schema, "VerifyRequest");

    let plan = serde_json::to_value(PlanRequestJson {
        state: zonotope(),
        reference: ReferenceJson::PerStep(vec![
            vec![0.15, 0.5],
            vec![0.15, 1.0],
            vec![0.15, 1.5],
            vec![0.15, 2.0],
        ]),
        walls: Some(full_walls()),
        obstacles: Some(full_obstacles()),
        time: Some(0.5),
        config: Some(full_config()),
        warm_start: Some(vec![vec![0.05, 0.0], vec![0.5, -0.1]]),
        previous_input: Some(vec![0.05, 0.0]),
    })
    .unwrap();
    let session = serde_json::to_value(SessionRequestJson {
        scenario: Some("default".into()),
        initial_state: Some(zonotope()),
        reference: Some(vec![0.15, 2.0]),
        path: Some(PathJson {
            waypoints: vec![vec![0.1, 1.0], vec![0.15, 2.0]],
            switch_radius: Some(0.05),
            speed: Some(0.4),
        }),
        walls: Some(full_walls()),
        obstacles: Some(full_obstacles()),
        config: Some(full_config()),
        duration: Some(0.3),
        measurement: Some(MeasurementJson {
            generators: Some(vec![vec![0.01, 0.0, 0.0]]),
            update: Some("intersect".into()),
            seed: Some(7),
        }),
        include_plans: Some(true),
        failure: Some(FailureJson {
            at_step: 1,
            mode: "stuck".into(),
        }),
    })
    .unwrap();
    let known =
        serde_json::to_value(full_propagate(PropagationInputJson::Known(vec![1.0, 0.5]))).unwrap();
    let interval = serde_json::to_value(full_propagate(PropagationInputJson::Uncertain(
        UncertainInputJson {
            speed: 1.0,
            angular_velocity: vec![-0.2, 0.4],
            samples: Some(4),
        },
    )))
    .unwrap();
    let verify = serde_json::to_value(VerifyRequestJson {
        state: zonotope(),
        reference: ReferenceJson::Point(vec![0.15, 2.0]),
        walls: Some(full_walls()),
        obstacles: Some(full_obstacles()),
        time: Some(0.5),
        config: Some(full_config()),
        warm_start: Some(vec![vec![0.05, 0.0], vec![0.5, -0.1]]),
        samples: Some(200),
        seed: Some(3),
        instants: Some(10),
        passive: Some(true),
        previous_input: Some(vec![0.05, 0.0]),
    })
    .unwrap();
    // `reference` and `path` are both in the schema but a session takes one of them: the
    // full value names every field, the one sent drops `reference`.
    // Likewise `acceleration_limits.lateral` is the omni model's: the unicycle's value sent
    // drops it.
    let without_lateral = |v: &Value| {
        let mut v = v.clone();
        if let Some(a) = v.pointer_mut("/config/acceleration_limits") {
            a.as_object_mut().unwrap().remove("lateral");
        }
        v
    };
    let mut session_sent = without_lateral(&session);
    session_sent.as_object_mut().unwrap().remove("reference");
    let (plan_sent, verify_sent) = (without_lateral(&plan), without_lateral(&verify));
    for (path, schema, value, sent) in [
        ("/v1/plan", plan_schema, plan, plan_sent),
        ("/v1/sessions", session_schema, session, session_sent),
        ("/v1/propagate", propagate_schema, known.clone(), known),
        (
            "/v1/propagate",
            propagate_schema,
            interval.clone(),
            interval,
        ),
        ("/v1/verify", verify_schema, verify, verify_sent),
    ] {
        assert_valid(&spec, schema, &value, &format!("a full {path} wire value"));
        assert_all_properties_present(&spec, schema, &value, path);
        let reply = post_json(path, &sent).await;
        assert_eq!(
            reply.status,
            StatusCode::OK,
            "{path}: {}",
            String::from_utf8_lossy(&reply.body)
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nulls_are_absent_where_the_spec_says_so() {
    let spec = spec();
    let plan_schema = &operation(&spec, "/v1/plan", "post")["requestBody"]["content"]
        ["application/json"]["schema"];
    let body = json!({
        "state": {"center": [0, 0, 1.2566370614359172]},
        "reference": [0.15, 2],
        "walls": {"x_min": null, "x_max": 0.22, "y_min": null, "y_max": 1e99},
        "obstacles": [
            {"kind": "polygon", "vertices": [[1, 1], [2, 1], [2, 2]], "velocity": null},
            {"kind": "disc", "center": [-1, 1], "radius": 0.1, "velocity": null}
        ],
        "time": null,
        "config": {
            "step": null, "horizon": null, "operating_point": {"state": null, "input": null},
            "input_limits": {"dv_max": null, "dw_max": null},
            "weights": {"position": null, "terminal": null, "input": null},
            "error_bound": null, "linearization": null
        }
    });
    assert_valid(&spec, plan_schema, &body, "a plan request of nulls");
    let reply = post_json("/v1/plan", &body).await;
    assert_eq!(
        reply.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&reply.body)
    );
    let session_schema = &operation(&spec, "/v1/sessions", "post")["requestBody"]["content"]
        ["application/json"]["schema"];
    let body = json!({
        "scenario": null, "initial_state": null, "reference": null, "walls": null,
        "path": null, "obstacles": null, "config": null, "duration": 0.2, "measurement": {"generators": null, "update": null},
        "include_plans": null
    });
    assert_valid(&spec, session_schema, &body, "a session request of nulls");
    let reply = post_json("/v1/sessions", &body).await;
    assert_eq!(reply.status, StatusCode::OK);
    // Required fields are not nullable.
    for bad in [
        json!({"state": null, "reference": [0, 0]}),
        json!({"state": {"center": [0, 0, 0]}, "reference": null}),
        json!({"state": {"center": [0, 0, 0], "generators": null}, "reference": [0, 0]}),
    ] {
        assert!(!is_valid(&spec, plan_schema, &bad), "{bad}");
        let reply = post_json("/v1/plan", &bad).await;
        assert_problem(&spec, &reply, 400);
    }

    let propagate_schema = request_schema(&spec, "/v1/propagate");
    let propagate = || {
        json!({
            "position_set": {"center": [0, 0], "generators": [[0.05, 0], [0, 0.05]],
                             "constraints": null, "blocks": null},
            "heading": {"nominal": 0.6, "deviation": 0.3},
            "input": {"speed": 1, "angular_velocity": [0, 0.2], "samples": null},
            "step": 0.1,
            "model": null,
            "directions": null
        })
    };
    let body = propagate();
    assert_valid(
        &spec,
        propagate_schema,
        &body,
        "a propagate request of nulls",
    );
    // The defaults: the exact model, DEFAULT_SAMPLES ω values, DEFAULT_DIRECTIONS directions.
    let reply = post_ok("/v1/propagate", &body).await;
    assert_eq!(reply["model"], "exact");
    assert_eq!(
        reply["sets"].as_array().unwrap().len() as u64,
        pl::DEFAULT_SAMPLES
    );
    assert!(
        reply["envelope"]["polygon"].as_array().unwrap().len() as u64 <= pl::DEFAULT_DIRECTIONS
    );
    for pointer in [
        "/position_set",
        "/position_set/center",
        "/position_set/generators",
        "/heading",
        "/heading/nominal",
        "/heading/deviation",
        "/input",
        "/input/speed",
        "/input/angular_velocity",
        "/step",
    ] {
        let mut bad = propagate();
        *bad.pointer_mut(pointer).unwrap() = Value::Null;
        assert!(!is_valid(&spec, propagate_schema, &bad), "{pointer}: null");
        let reply = post_json("/v1/propagate", &bad).await;
        assert_problem(&spec, &reply, 400);
    }

    let verify_schema = request_schema(&spec, "/v1/verify");
    let body = json!({
        "state": {"center": [0, 0, 1.2566370614359172]},
        "reference": [0.15, 2],
        "walls": null, "config": {"horizon": 1}, "warm_start": null,
        "samples": null, "seed": null
    });
    assert_valid(&spec, verify_schema, &body, "a verify request of nulls");
    let reply = post_ok("/v1/verify", &body).await;
    assert_eq!(
        reply["samples"],
        zonoplan::service::verify::DEFAULT_SAMPLES,
        "the documented default"
    );
    assert_eq!(reply["seed"], 0);
    for bad in [
        json!({"state": null, "reference": [0, 0]}),
        json!({"state": {"center": [0, 0, 0]}, "reference": null}),
    ] {
        assert!(!is_valid(&spec, verify_schema, &bad), "{bad}");
        let reply = post_json("/v1/verify", &bad).await;
        assert_problem(&spec, &reply, 400);
    }
}

fn num(spec: &Value, pointer: &str) -> f64 {
    spec.pointer(pointer)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("no number at {pointer}"))
}

#[test]
fn schema_limits_are_the_validators() {
    let spec = spec();
    let s = "/components/schemas";
    let c = limits::MAX_COORDINATE;
    assert_eq!(num(&spec, &format!("{s}/Coordinate/minimum")), -c);
    assert_eq!(num(&spec, &format!("{s}/Coordinate/maximum")), c);
    let a = limits::MAX_ANGLE;
    assert_eq!(num(&spec, &format!("{s}/Heading/minimum")), -a);
    assert_eq!(num(&spec, &format!("{s}/Heading/maximum")), a);
    let g = limits::MAX_GENERATOR_ENTRY;
    assert_eq!(num(&spec, &format!("{s}/Generator3/items/minimum")), -g);
    assert_eq!(num(&spec, &format!("{s}/Generator3/items/maximum")), g);
    assert_eq!(
        num(&spec, &format!("{s}/Generators3/maxItems")),
        limits::MAX_GENERATORS as f64
    );
    assert_eq!(
        num(&spec, &format!("{s}/Config/properties/step/minimum")),
        limits::MIN_STEP
    );
    assert_eq!(
        num(&spec, &format!("{s}/Config/properties/step/maximum")),
        limits::MAX_STEP
    );
    assert_eq!(
        num(&spec, &format!("{s}/Config/properties/horizon/minimum")),
        1.0
    );
    assert_eq!(
        num(&spec, &format!("{s}/Config/properties/horizon/maximum")),
        limits::MAX_HORIZON as f64
    );
    for k in ["dv_max", "dw_max"] {
        assert_eq!(
            num(&spec, &format!("{s}/InputLimits/properties/{k}/maximum")),
            limits::MAX_INPUT
        );
        assert_eq!(
            num(
                &spec,
                &format!("{s}/InputLimits/properties/{k}/exclusiveMinimum")
            ),
            0.0
        );
    }
    assert_eq!(
        num(
            &spec,
            &format!("{s}/OperatingPoint/properties/input/oneOf/0/items/maximum")
        ),
        limits::MAX_INPUT
    );
    assert_eq!(
        num(&spec, &format!("{s}/Weight2/oneOf/0/items/maximum")),
        limits::MAX_WEIGHT
    );
    assert_eq!(
        num(&spec, &format!("{s}/Wall/anyOf/1/maximum")),
        limits::MAX_COORDINATE
    );
    assert_eq!(
        num(&spec, &format!("{s}/Wall/anyOf/2/minimum")),
        zonoplan::core::config::NO_WALL_MAGNITUDE
    );

    // POST /v1/propagate (service::propagate::propagate_limits).
    let gen2 = format!("{s}/Generator2/items");
    assert_eq!(num(&spec, &format!("{gen2}/minimum")), -g);
    assert_eq!(num(&spec, &format!("{gen2}/maximum")), g);
    let ccg = format!("{s}/Ccg2/properties");
    assert_eq!(
        num(&spec, &format!("{ccg}/generators/maxItems")),
        pl::MAX_GENERATORS as f64
    );
    assert_eq!(
        num(&spec, &format!("{ccg}/blocks/oneOf/0/maxItems")),
        pl::MAX_BLOCKS as f64
    );
    assert_eq!(
        spec.pointer(&format!("{ccg}/center/$ref")),
        Some(&json!("#/components/schemas/Position2")),
        "the centre is bounded as a position"
    );
    let k = format!("{s}/Constraints/properties");
    assert_eq!(
        num(&spec, &format!("{k}/matrix/maxItems")),
        pl::MAX_CONSTRAINTS as f64
    );
    assert_eq!(
        num(&spec, &format!("{k}/matrix/items/maxItems")),
        pl::MAX_GENERATORS as f64
    );
    assert_eq!(num(&spec, &format!("{k}/matrix/items/items/minimum")), -g);
    assert_eq!(num(&spec, &format!("{k}/matrix/items/items/maximum")), g);
    assert_eq!(
        num(&spec, &format!("{k}/vector/maxItems")),
        pl::MAX_CONSTRAINTS as f64
    );
    assert_eq!(
        spec.pointer(&format!("{k}/vector/items/$ref")),
        Some(&json!("#/components/schemas/Coordinate"))
    );
    assert_eq!(
        num(&spec, &format!("{s}/Block/properties/size/minimum")),
        1.0
    );
    assert_eq!(
        num(&spec, &format!("{s}/Block/properties/size/maximum")),
        pl::MAX_GENERATORS as f64,
        "the sizes add up to at most MAX_GENERATORS"
    );
    let h = format!("{s}/HeadingRange/properties");
    assert_eq!(
        spec.pointer(&format!("{h}/nominal/$ref")),
        Some(&json!("#/components/schemas/Heading"))
    );
    assert_eq!(num(&spec, &format!("{h}/deviation/minimum")), 0.0);
    assert_eq!(
        num(&spec, &format!("{h}/deviation/maximum")),
        std::f64::consts::PI
    );
    let known = format!("{s}/KnownInput/prefixItems");
    assert_eq!(num(&spec, &format!("{known}/0/minimum")), 0.0);
    assert_eq!(num(&spec, &format!("{known}/0/maximum")), pl::MAX_SPEED);
    assert_eq!(
        num(&spec, &format!("{known}/1/minimum")),
        -pl::MAX_ANGULAR_VELOCITY
    );
    assert_eq!(
        num(&spec, &format!("{known}/1/maximum")),
        pl::MAX_ANGULAR_VELOCITY
    );
    let u = format!("{s}/UncertainInput/properties");
    assert_eq!(num(&spec, &format!("{u}/speed/minimum")), 0.0);
    assert_eq!(num(&spec, &format!("{u}/speed/maximum")), pl::MAX_SPEED);
    assert_eq!(
        num(&spec, &format!("{u}/angular_velocity/items/minimum")),
        -pl::MAX_ANGULAR_VELOCITY
    );
    assert_eq!(
        num(&spec, &format!("{u}/angular_velocity/items/maximum")),
        pl::MAX_ANGULAR_VELOCITY
    );
    assert_eq!(num(&spec, &format!("{u}/samples/minimum")), 2.0);
    assert_eq!(
        num(&spec, &format!("{u}/samples/maximum")),
        pl::MAX_SAMPLES as f64
    );
    assert_eq!(
        num(&spec, &format!("{u}/samples/default")),
        pl::DEFAULT_SAMPLES as f64
    );
    let p = format!("{s}/PropagateRequest/properties");
    assert_eq!(num(&spec, &format!("{p}/step/minimum")), limits::MIN_STEP);
    assert_eq!(num(&spec, &format!("{p}/step/maximum")), limits::MAX_STEP);
    assert_eq!(
        num(&spec, &format!("{p}/directions/minimum")),
        zonoplan::core::propagation::MIN_DIRECTIONS as f64
    );
    assert_eq!(
        num(&spec, &format!("{p}/directions/maximum")),
        pl::MAX_DIRECTIONS as f64
    );
    assert_eq!(
        num(&spec, &format!("{p}/directions/default")),
        pl::DEFAULT_DIRECTIONS as f64
    );
    assert_eq!(
        num(
            &spec,
            &format!("{s}/PropagateResponse/properties/sets/maxItems")
        ),
        pl::MAX_SAMPLES as f64
    );
    // The rule JSON Schema cannot state is stated in words, with the validator's number.
    let solves = pl::MAX_SOLVES.to_string();
    let description = operation(&spec, "/v1/propagate", "post")["description"]
        .as_str()
        .unwrap();
    assert!(
        description.contains(&format!(
            "directions × sets is at most
{solves}"
        )) || description.contains(&format!("directions × sets is at most {solves}")),
        "POST /v1/propagate states directions × sets <= {solves}"
    );
    assert!(
        spec["info"]["description"]
            .as_str()
            .unwrap()
            .contains(&format!("directions × sets is at most {solves}")),
        "info.description states directions × sets <= {solves}"
    );

    // POST /v1/verify.
    let v = format!("{s}/VerifyRequest/properties");
    assert_eq!(num(&spec, &format!("{v}/samples/minimum")), 1.0);
    assert_eq!(
        num(&spec, &format!("{v}/samples/maximum")),
        zonoplan::core::verify::MAX_SAMPLES as f64
    );
    assert_eq!(
        num(&spec, &format!("{v}/samples/default")),
        zonoplan::service::verify::DEFAULT_SAMPLES as f64
    );
    assert_eq!(num(&spec, &format!("{v}/seed/minimum")), 0.0);
    assert_eq!(num(&spec, &format!("{v}/seed/maximum")), u64::MAX as f64);
    assert_eq!(
        zonoplan::core::verify::MAX_WORK,
        1_000_000_000,
        "the spec says the work limit is 1e9 half-space evaluations"
    );
    assert!(operation(&spec, "/v1/verify", "post")["description"]
        .as_str()
        .unwrap()
        .contains("is at most 1e9"));
    // The plan fields of a verify request are the plan request's schemas.
    let plan = &schema(&spec, "PlanRequest")["properties"];
    for field in [
        "state",
        "reference",
        "walls",
        "obstacles",
        "time",
        "config",
        "warm_start",
    ] {
        let strip = |v: &Value| {
            let mut v = v.clone();
            if let Some(o) = v.as_object_mut() {
                o.remove("description");
            }
            v
        };
        assert_eq!(
            strip(&plan[field]),
            strip(&schema(&spec, "VerifyRequest")["properties"][field]),
            "VerifyRequest/{field} is PlanRequest/{field}"
        );
    }

    // Obstacles, time and paths (core::world, service::world).
    let o = format!("{s}/Obstacles/oneOf/0");
    assert_eq!(
        num(&spec, &format!("{o}/maxItems")),
        zonoplan::core::world::MAX_OBSTACLES as f64
    );
    let vertices = format!("{s}/PolygonObstacle/properties/vertices");
    assert_eq!(
        num(&spec, &format!("{vertices}/minItems")),
        zonoplan::core::world::MIN_VERTICES as f64
    );
    assert_eq!(
        num(&spec, &format!("{vertices}/maxItems")),
        zonoplan::core::world::MAX_VERTICES as f64
    );
    let speed = zonoplan::service::world::MAX_OBSTACLE_SPEED;
    assert_eq!(num(&spec, &format!("{s}/Velocity2/items/minimum")), -speed);
    assert_eq!(num(&spec, &format!("{s}/Velocity2/items/maximum")), speed);
    assert_eq!(
        num(
            &spec,
            &format!("{s}/DiscObstacle/properties/radius/maximum")
        ),
        limits::MAX_COORDINATE
    );
    assert_eq!(num(&spec, &format!("{s}/StartTime/minimum")), 0.0);
    assert_eq!(
        num(&spec, &format!("{s}/StartTime/maximum")),
        limits::MAX_TIME
    );
    let w = format!("{s}/Path/properties");
    assert_eq!(num(&spec, &format!("{w}/waypoints/minItems")), 1.0);
    assert_eq!(
        num(&spec, &format!("{w}/waypoints/maxItems")),
        zonoplan::service::world::MAX_WAYPOINTS as f64
    );
    assert_eq!(
        num(&spec, &format!("{w}/switch_radius/default")),
        zonoplan::service::world::DEFAULT_SWITCH_RADIUS
    );
    assert_eq!(
        num(&spec, &format!("{s}/Reference/oneOf/1/maxItems")),
        limits::MAX_HORIZON as f64,
        "a per-step reference has N <= MAX_HORIZON points"
    );
    for (kind, variant) in [
        ("half_plane", "HalfPlaneObstacle"),
        ("polygon", "PolygonObstacle"),
        ("disc", "DiscObstacle"),
    ] {
        assert_eq!(
            schema(&spec, variant)["properties"]["kind"]["enum"],
            json!([kind])
        );
        assert_eq!(
            schema(&spec, "Obstacle")["discriminator"]["mapping"][kind],
            json!(format!("#/components/schemas/{variant}"))
        );
    }

    // The documented bounds are where the validator draws the line: inside passes, the
    // next representable value outside is rejected (spot checks through the router are in
    // `boundary_values_agree_with_the_server`).
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn boundary_values_agree_with_the_server() {
    let spec = spec();
    let base = || {
        json!({
            "state": {"center": [0, 0, 1.2566370614359172]},
            "reference": [0.15, 2],
            "config": {"horizon": 1}
        })
    };
    let cases: Vec<(&str, Value)> = vec![
        ("/state/center/0", json!(1e6)),
        ("/state/center/0", json!(1.000001e6)),
        ("/state/center/2", json!(1e3)),
        ("/state/center/2", json!(1000.001)),
        ("/state/generators", json!([[1e3, -1e3, 0]])),
        ("/state/generators", json!([[1000.5, 0, 0]])),
        ("/state/generators", json!(vec![json!([0.001, 0, 0]); 64])),
        ("/state/generators", json!(vec![json!([0.001, 0, 0]); 65])),
        ("/state/center", json!([0, 0])),
        ("/reference", json!([0, 0, 0])),
        ("/walls", json!({"x_max": 1e6})),
        ("/walls", json!({"x_max": 2e6})),
        ("/walls", json!({"x_max": 1e20})),
        ("/config/step", json!(1e-4)),
        ("/config/step", json!(9e-5)),
        ("/config/step", json!(1.0)),
        ("/config/step", json!(1.5)),
        ("/config/horizon", json!(64)),
        ("/config/horizon", json!(65)),
        (
            "/config/input_limits",
            json!({"dv_max": 100, "dw_max": 1e-9}),
        ),
        ("/config/input_limits", json!({"dv_max": 0})),
        ("/config/input_limits", json!({"dw_max": 100.5})),
        ("/config/operating_point", json!({"input": [100, -100]})),
        ("/config/operating_point", json!({"input": [101, 0]})),
        ("/config/operating_point", json!({"state": [0, 0, 1001]})),
        ("/config/weights", json!({"position": [0, 1e12]})),
        ("/config/weights", json!({"position": [-1, 0]})),
        ("/config/weights", json!({"input": [2e12, 0]})),
        ("/config/error_bound", json!("thesis")),
        ("/config/error_bound", json!("tight")),
        ("/config/linearization", json!("fixed")),
        ("/config/linearization", json!("sometimes")),
        ("/config/qp_solver", json!("auto")),
        ("/config/qp_solver", json!("clarabel")),
        ("/config/qp_solver", json!("active_set")),
        ("/config/qp_solver", json!("nope")),
        ("/warm_start", json!(vec![json!([1.05, 0.5]); 64])),
        ("/warm_start", json!(vec![json!([1.05, 0.5]); 65])),
        ("/warm_start", json!([])),
        ("/warm_start", json!([[100, -100]])),
        ("/warm_start", json!([[100.5, 0]])),
        // Three entries are an omni base's input (the schema admits every model's sizes).
        ("/warm_start", json!([[1, 0, 0, 0]])),
        ("/obstacles", json!(vec![far_disc(); 64])),
        ("/obstacles", json!(vec![far_disc(); 65])),
        ("/obstacles", json!([far_polygon(64)])),
        ("/obstacles", json!([far_polygon(65)])),
        ("/obstacles", json!([far_polygon(2)])),
        (
            "/obstacles",
            json!([{"kind": "disc", "center": [50, 50], "radius": 1, "velocity": [100, -100]}]),
        ),
        (
            "/obstacles",
            json!([{"kind": "disc", "center": [50, 50], "radius": 1, "velocity": [100.5, 0]}]),
        ),
        (
            "/obstacles",
            json!([{"kind": "disc", "center": [50, 50], "radius": 0}]),
        ),
        (
            "/obstacles",
            json!([{"kind": "half_plane", "normal": [1, 0], "offset": 1e6}]),
        ),
        (
            "/obstacles",
            json!([{"kind": "half_plane", "normal": [1, 0], "offset": 1, "velocity": [1, 0]}]),
        ),
        (
            "/obstacles",
            json!([{"kind": "square", "center": [50, 50], "radius": 1}]),
        ),
        ("/time", json!(1e6)),
        ("/time", json!(1.000001e6)),
        ("/time", json!(-1)),
        ("/reference", json!([[0.15, 2]])),
        ("/reference", json!([[0.15, 2, 0]])),
    ];
    let obstacle = |o: Value| with(&base(), &[("/obstacles", json!([o]))]);
    let rules = vec![
        (
            "/walls/x_min",
            with(&base(), &[("/walls", json!({"x_min": 0.3, "x_max": 0.2}))]),
        ),
        (
            "/obstacles/0/vertices",
            obstacle(json!({"kind": "polygon",
                "vertices": [[50, 50], [52, 50], [51, 50.2], [51, 52]]})),
        ),
        (
            "/obstacles/0/normal",
            obstacle(json!({"kind": "half_plane", "normal": [0, 0], "offset": 1})),
        ),
        (
            "/obstacles/0",
            obstacle(json!({"kind": "disc", "center": [0.05, 0], "radius": 0.1})),
        ),
        (
            "/obstacles/0",
            // Still clear at time 0, on the start set at the request's time 2 s.
            with(
                &obstacle(json!({"kind": "disc", "center": [-2, 0], "radius": 0.1,
                    "velocity": [1, 0]})),
                &[("/time", json!(2.0))],
            ),
        ),
        (
            "/reference",
            with(&base(), &[("/reference", json!([[0.15, 2], [0.15, 2]]))]),
        ),
    ];
    check_boundaries(&spec, "/v1/plan", base(), cases, rules).await;
}

/// A disc well away from the boundary tests' start set.
fn far_disc() -> Value {
    json!({"kind": "disc", "center": [50, 50], "radius": 1})
}

/// A regular polygon of `n` vertices well away from the start set.
fn far_polygon(n: usize) -> Value {
    let vertices: Vec<Value> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            json!([50.0 + a.cos(), 50.0 + a.sin()])
        })
        .collect();
    json!({"kind": "polygon", "vertices": vertices})
}

/// `base` with each `pointer` set to its value (a missing last key is added).
fn with(base: &Value, edits: &[(&str, Value)]) -> Value {
    let mut body = base.clone();
    for (pointer, value) in edits {
        if let Some(slot) = body.pointer_mut(pointer) {
            *slot = value.clone();
        } else {
            let (parent, key) = pointer.rsplit_once('/').unwrap();
            body.pointer_mut(parent)
                .and_then(Value::as_object_mut)
                .unwrap_or_else(|| panic!("{parent} is an object of the base request"))
                .insert(key.to_string(), value.clone());
        }
    }
    body
}

/// The pointers a problem reply names.
fn problem_pointers(reply: &Reply) -> Vec<String> {
    reply.json()["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pointer"].as_str().unwrap().to_string())
        .collect()
}

/// Each case sets `pointer` of `base` to a value: a value the request schema accepts gets
/// 200, one it rejects gets 400 or 422 naming that field (or the field containing it).
/// Each rule is a body the schema accepts but a rule stated in words rejects: 422 naming
/// the pointer.
async fn check_boundaries(
    spec: &Value,
    path: &str,
    base: Value,
    cases: Vec<(&str, Value)>,
    rules: Vec<(&str, Value)>,
) {
    let schema = request_schema(spec, path);
    assert_valid(spec, schema, &base, &format!("the base {path} request"));
    for (pointer, body) in rules {
        assert_valid(spec, schema, &body, &format!("{path} rule case {pointer}"));
        let reply = post_json(path, &body).await;
        assert_problem(spec, &reply, 422);
        let pointers = problem_pointers(&reply);
        assert!(
            pointers.iter().any(|p| p == pointer),
            "{path} {body}: 422 names {pointers:?}, not {pointer}"
        );
    }
    let (mut inside, mut outside) = (0, 0);
    for (pointer, value) in cases {
        let body = with(&base, &[(pointer, value.clone())]);
        let valid = is_valid(spec, schema, &body);
        let reply = post_json(path, &body).await;
        if valid {
            inside += 1;
            assert_eq!(
                reply.status,
                StatusCode::OK,
                "{path} {pointer} = {value} fits the spec but the server says {}",
                String::from_utf8_lossy(&reply.body)
            );
        } else {
            outside += 1;
            let code = reply.status.as_u16();
            assert!(
                code == 400 || code == 422,
                "{path} {pointer} = {value} breaks the spec but the server answers {code}"
            );
            assert_problem(spec, &reply, code);
            let pointers = problem_pointers(&reply);
            let related = |p: &String| {
                let within = |outer: &str, inner: &str| {
                    inner == outer || inner.starts_with(&format!("{outer}/"))
                };
                within(pointer, p) || within(p, pointer)
            };
            assert!(
                pointers.iter().any(related),
                "{path} {pointer} = {value}: the problem names {pointers:?}"
            );
        }
    }
    assert!(
        inside > 0 && outside > 0,
        "{path}: cases on both sides of the limits"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn propagate_boundary_values_agree_with_the_server() {
    let spec = spec();
    let base = json!({
        "position_set": {"center": [0, 0], "generators": [[0.05, 0], [0, 0.05]]},
        "heading": {"nominal": 0.6, "deviation": 0.3},
        "input": [1.0, 0.5],
        "step": 0.1,
        "directions": 8
    });
    let gens = |n: usize| json!(vec![json!([0.001, 0.002]); n]);
    let cases: Vec<(&str, Value)> = vec![
        ("/position_set/center/0", json!(1e6)),
        ("/position_set/center/0", json!(1.000001e6)),
        ("/position_set/center", json!([0, 0, 0])),
        ("/position_set/generators", json!([[1e3, -1e3]])),
        ("/position_set/generators", json!([[1000.5, 0]])),
        ("/position_set/generators", json!([[0.1, 0, 0]])),
        ("/position_set/generators", json!([])),
        ("/position_set/generators", gens(64)),
        ("/position_set/generators", gens(65)),
        ("/position_set/blocks", json!([{"norm": "2", "size": 2}])),
        (
            "/position_set/blocks",
            json!([{"norm": "inf", "size": 1}, {"norm": "2", "size": 1}]),
        ),
        ("/position_set/blocks", json!([{"norm": "1", "size": 2}])),
        ("/position_set/blocks", json!([{"norm": "2", "size": 65}])),
        (
            "/position_set/blocks",
            json!([{"norm": "2", "size": 0}, {"norm": "2", "size": 2}]),
        ),
        ("/position_set/blocks", json!([{"norm": "2"}])),
        (
            "/position_set/constraints",
            json!({"matrix": [[1, 0]], "vector": [0]}),
        ),
        (
            "/position_set/constraints",
            json!({"matrix": [[1e3, -1e3]], "vector": [0]}),
        ),
        (
            "/position_set/constraints",
            json!({"matrix": [[1000.5, 0]], "vector": [0]}),
        ),
        (
            "/position_set/constraints",
            json!({"matrix": [[1, 0]], "vector": [1.000001e6]}),
        ),
        (
            "/position_set/constraints",
            json!({"matrix": vec![json!([1, 0]); 65], "vector": vec![0; 65]}),
        ),
        ("/position_set/constraints", json!({"matrix": [[1, 0]]})),
        ("/position_set/extra", json!(1)),
        ("/heading/nominal", json!(1e3)),
        ("/heading/nominal", json!(1000.001)),
        ("/heading/deviation", json!(std::f64::consts::PI)),
        (
            "/heading/deviation",
            json!(std::f64::consts::PI + 4.0 * f64::EPSILON),
        ),
        ("/heading/deviation", json!(-0.1)),
        ("/input", json!([100, -100])),
        ("/input", json!([0, 100])),
        ("/input", json!([100.5, 0])),
        ("/input", json!([-0.1, 0])),
        ("/input", json!([1, 100.5])),
        ("/input", json!([1, 0, 0])),
        ("/input", json!([1])),
        (
            "/input",
            json!({"speed": 1, "angular_velocity": [-100, 100], "samples": 16}),
        ),
        (
            "/input",
            json!({"speed": 1, "angular_velocity": [0.5, 0.5], "samples": 2}),
        ),
        ("/input", json!({"speed": 100, "angular_velocity": [0, 1]})),
        (
            "/input",
            json!({"speed": 1, "angular_velocity": [0, 1], "samples": 17}),
        ),
        (
            "/input",
            json!({"speed": 1, "angular_velocity": [0, 1], "samples": 1}),
        ),
        (
            "/input",
            json!({"speed": 1, "angular_velocity": [0, 1], "samples": 2.5}),
        ),
        (
            "/input",
            json!({"speed": 100.5, "angular_velocity": [0, 1]}),
        ),
        (
            "/input",
            json!({"speed": 1, "angular_velocity": [-100.5, 0]}),
        ),
        ("/input", json!({"speed": 1, "angular_velocity": [0, 1, 2]})),
        ("/input", json!({"speed": 1})),
        (
            "/input",
            json!({"speed": 1, "angular_velocity": [0, 1], "extra": 1}),
        ),
        ("/step", json!(1e-4)),
        ("/step", json!(9e-5)),
        ("/step", json!(1.0)),
        ("/step", json!(1.5)),
        ("/model", json!("thesis")),
        ("/model", json!("second-order")),
        ("/directions", json!(3)),
        ("/directions", json!(2)),
        ("/directions", json!(1024)),
        ("/directions", json!(1025)),
        ("/directions", json!(-1)),
    ];
    let rules = vec![
        (
            "/position_set/blocks",
            with(
                &base,
                &[("/position_set/blocks", json!([{"norm": "2", "size": 3}]))],
            ),
        ),
        (
            "/position_set/constraints/matrix/0",
            with(
                &base,
                &[(
                    "/position_set/constraints",
                    json!({"matrix": [[1, 0, 0]], "vector": [0]}),
                )],
            ),
        ),
        (
            "/position_set/constraints/vector",
            with(
                &base,
                &[(
                    "/position_set/constraints",
                    json!({"matrix": [[1, 0]], "vector": [0, 1]}),
                )],
            ),
        ),
        (
            // ξ_1 = 2 is outside the unit box: the set is empty.
            "/position_set",
            with(
                &base,
                &[(
                    "/position_set/constraints",
                    json!({"matrix": [[1, 0]], "vector": [2]}),
                )],
            ),
        ),
        (
            "/input/angular_velocity",
            with(
                &base,
                &[(
                    "/input",
                    json!({"speed": 1, "angular_velocity": [0.5, -0.5]}),
                )],
            ),
        ),
        (
            // 1024 directions × (16 samples + the envelope) > 8192.
            "/directions",
            with(
                &base,
                &[
                    (
                        "/input",
                        json!({"speed": 1, "angular_velocity": [0, 1], "samples": 16}),
                    ),
                    ("/directions", json!(1024)),
                ],
            ),
        ),
    ];
    check_boundaries(&spec, "/v1/propagate", base, cases, rules).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn verify_boundary_values_agree_with_the_server() {
    let spec = spec();
    let base = json!({
        "state": {"center": [0, 0, 1.2566370614359172]},
        "reference": [0.15, 2],
        "config": {"horizon": 1, "error_bound": "sound"},
        "samples": 10
    });
    let cases: Vec<(&str, Value)> = vec![
        ("/samples", json!(1)),
        ("/samples", json!(0)),
        ("/samples", json!(100_000)),
        ("/samples", json!(100_001)),
        ("/samples", json!(2.5)),
        ("/seed", json!(u64::MAX)),
        ("/seed", json!(-1)),
        ("/state/center/2", json!(1000.001)),
        ("/config/horizon", json!(65)),
        ("/walls", json!({"x_max": 1e6})),
        ("/walls", json!({"x_max": 2e6})),
        ("/warm_start", json!([[1.05, 0.5]])),
        ("/warm_start", json!([[100.5, 0]])),
        ("/bogus", json!(1)),
    ];
    let rules = vec![(
        "/walls/x_min",
        with(&base, &[("/walls", json!({"x_min": 0.3, "x_max": 0.2}))]),
    )];
    check_boundaries(&spec, "/v1/verify", base, cases, rules).await;
}

/// The case schemathesis found: a valid request (initial heading 488 rad, `intersect`
/// measurements with a heading generator of 999 rad) whose reply carries measured headings
/// beyond the ±1000 rad a request may give. A reply's states are `ReplyState3` (finite,
/// unbounded), so the reply matches its schema.
#[tokio::test]
async fn a_reply_whose_headings_pass_the_request_bound_matches_its_schema() {
    let spec = spec();
    let body = json!({
        "initial_state": {"center": [0, 0, 488],
                          "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 400]]},
        "measurement": {"update": "intersect", "seed": 7,
                        "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 999]]},
        "duration": 3
    });
    assert_valid(
        &spec,
        request_schema(&spec, "/v1/sessions"),
        &body,
        "the request",
    );
    let reply = post_ok("/v1/sessions", &body).await;
    let largest = reply["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["measurement"][2].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    assert!(
        largest > 1000.0,
        "the case needs a heading past 1000 rad: {largest}"
    );
    let ok = response_schema(&spec, "/v1/sessions", "post", 200, "application/json");
    assert_valid(&spec, ok, &reply, "the session reply");
    assert_documented(&spec, ok, &reply, "");
}
