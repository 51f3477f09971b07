//! The figures of the `core::generic` models (`omni`, `unicycle_dynamic`): the plan figure
//! (thesis Figs. 6.7–6.8) and the session figure (Figs. 6.1–6.3) served with
//! `Accept: image/svg+xml` and written by the CLI's `--svg`, read back as XML: the sets
//! drawn, the body at each centre (turned to its heading) and over the sets, the true
//! states, the failure, and each model's own inputs in (c).

use serde_json::{json, Value};

use crate::support::cli::zonoplan;
use crate::support::http::{post, post_text};
use crate::support::requests::example;
use crate::support::svg::{centroid, hex};
use crate::support::TestServer;
use zonoplan::plot::style::{self, Rgb};
use zonoplan::service::scenarios;

const DYNAMIC: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/requests/diff_drive/unicycle_dynamic.json"
));

/// A preset (or an example session request) as a plan request from its start.
fn plan_from(session: &Value, reference: Value) -> Value {
    json!({
        "state": session["initial_state"],
        "reference": reference,
        "walls": session["walls"],
        "obstacles": session["obstacles"],
        "config": session["config"],
    })
}

fn preset(name: &str) -> Value {
    serde_json::to_value(&scenarios::get(name).expect("a preset").spec).expect("JSON")
}

/// The omnidirectional base of `omni-doorway` (0.5 m × 0.8 m) planning from its start.
fn omni_plan() -> Value {
    let p = preset("omni-doorway");
    plan_from(&p, p["reference"].clone())
}

/// The dynamic unicycle of the diff_drive example with a disc body of 0.15 m, towards the
/// first waypoint.
fn dynamic_plan() -> Value {
    let mut session = example(DYNAMIC);
    session["config"]["footprint"] = json!({"kind": "disc", "radius": 0.15});
    plan_from(&session, session["path"]["waypoints"][0].clone())
}

/// One drawn element: its tag, attributes and text.
struct Element {
    tag: String,
    attrs: Vec<(String, String)>,
}

impl Element {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    fn has_colour(&self, name: &str, c: Rgb) -> bool {
        self.attr(name)
            .is_some_and(|v| v.eq_ignore_ascii_case(&hex(c)))
    }

    fn opacity(&self) -> f64 {
        self.attr("opacity")
            .map_or(1.0, |o| o.parse().expect("an opacity"))
    }

    fn points(&self) -> Vec<(f64, f64)> {
        self.attr("points")
            .unwrap_or_default()
            .split_whitespace()
            .map(|p| {
                let (x, y) = p.split_once(',').expect("x,y");
                (x.parse().expect("x"), y.parse().expect("y"))
            })
            .collect()
    }
}

/// The document parsed as XML (it must be well-formed): its elements and all its text.
fn parse(svg: &str) -> (Vec<Element>, String) {
    let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not XML: {e}"));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let elements = doc
        .descendants()
        .filter(roxmltree::Node::is_element)
        .map(|n| Element {
            tag: n.tag_name().name().to_string(),
            attrs: n
                .attributes()
                .map(|a| (a.name().to_string(), a.value().to_string()))
                .collect(),
        })
        .collect();
    let text: Vec<&str> = doc
        .descendants()
        .filter(roxmltree::Node::is_text)
        .filter_map(|n| n.text())
        .collect();
    (elements, text.join("\n"))
}

/// The closed outlines (`<polyline>`, first point repeated) stroked in `colour`, their
/// vertices without the repeat.
fn outlines(elements: &[Element], colour: Rgb) -> Vec<Vec<(f64, f64)>> {
    elements
        .iter()
        .filter(|e| e.tag == "polyline" && e.has_colour("stroke", colour))
        .map(Element::points)
        .filter(|p| p.len() >= 4 && p.first() == p.last())
        .map(|mut p| {
            p.pop();
            p
        })
        .collect()
}

/// The number after `after` in `text`.
fn number_after(text: &str, after: &str) -> f64 {
    let at = text
        .find(after)
        .unwrap_or_else(|| panic!("no {after:?} in the figure"))
        + after.len();
    let s: String = text[at..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | 'e'))
        .collect();
    s.parse()
        .unwrap_or_else(|_| panic!("{after:?} is followed by {s:?}"))
}

async fn svg_of(server: &TestServer, path: &str, body: &Value) -> String {
    let r = post_text(server, path, body.to_string(), Some("image/svg+xml")).await;
    assert_eq!(
        (r.status, r.content_type.as_str()),
        (200, "image/svg+xml"),
        "{path}: {}",
        r.text
    );
    r.text
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_plan_figures_draw_each_model_s_tube_and_body() {
    let server = TestServer::default().await;
    for (kind, body) in [("omni", omni_plan()), ("unicycle_dynamic", dynamic_plan())] {
        // The same request as JSON: the tube the figure must draw.
        let plan = post(&server, "/v1/plan", &body).await;
        assert_eq!(plan.status, 200, "{kind}: {}", plan.text);
        let plan = plan.json();
        assert_eq!(plan["status"], "optimal", "{kind}: {plan}");
        let predicted = plan["predicted"].as_array().expect("a tube");
        let n = body["config"]["horizon"].as_u64().unwrap() as usize;
        assert_eq!(predicted.len(), n + 1, "{kind}");

        let svg = svg_of(&server, "/v1/plan", &body).await;
        let (elements, text) = parse(&svg);
        assert!(text.contains(&format!("Plan ({kind})")), "{kind}: {text}");
        // X_{k+j}, j = 0..N: one polygon in each graded colour, in order.
        let tube: Vec<Vec<(f64, f64)>> = (0..=n)
            .map(|j| {
                let sets: Vec<&Element> = elements
                    .iter()
                    .filter(|e| e.tag == "polygon")
                    .filter(|e| e.has_colour("fill", style::tube_colour(j, n)))
                    .collect();
                assert_eq!(sets.len(), 1, "{kind}: X_k+{j}");
                sets[0].points()
            })
            .collect();
        // The body at each centre: one outline per set, centred on it (a zonotope's
        // polygon is centrally symmetric: its vertices average to the centre).
        let bodies = outlines(&elements, style::BODY_COLOUR);
        assert_eq!(bodies.len(), n + 1, "{kind}: a body per set");
        for (j, (body, set)) in bodies.iter().zip(&tube).enumerate() {
            let (b, s) = (centroid(body), centroid(set));
            assert!(
                (b.0 - s.0).hypot(b.1 - s.1) < 1.5,
                "{kind}: the body of X_k+{j} at {b:?}, the set at {s:?}"
            );
        }
        // Its cover over the sets: measured, and clear of everything (the plan is sound).
        let least = number_after(&text, "least clearance ");
        assert!(least >= 0.0, "{kind}: least clearance {least}");
        assert!(text.contains("body over each set's headings"), "{kind}");
        if kind == "omni" {
            // The 0.5 m × 0.8 m rectangle, turned to each centre's heading: its 0.8 m side
            // (the first) along θ + π/2, on equal axes.
            for (j, (body, z)) in bodies.iter().zip(predicted).enumerate() {
                assert_eq!(body.len(), 4, "{kind}: a rectangle");
                let side = |a: usize, b: usize| {
                    (body[b].0 - body[a].0, body[a].1 - body[b].1) // y grows downwards
                };
                let (long, short) = (side(0, 1), side(1, 2));
                let ratio = long.0.hypot(long.1) / short.0.hypot(short.1);
                assert!((ratio - 1.6).abs() < 0.08, "X_k+{j}: sides {ratio}");
                let theta = z["center"][2].as_f64().unwrap();
                let turned = long.1.atan2(long.0) - (theta + std::f64::consts::FRAC_PI_2);
                let off = (turned + std::f64::consts::FRAC_PI_2).rem_euclid(std::f64::consts::PI)
                    - std::f64::consts::FRAC_PI_2;
                assert!(off.abs() < 0.04, "X_k+{j}: heading {theta}, off by {off}");
            }
        }
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_session_figures_draw_each_model_s_sets_truth_failure_and_inputs() {
    let server = TestServer::default().await;
    let mut dynamic = example(DYNAMIC);
    dynamic["duration"] = json!(1.0);
    dynamic["config"]["footprint"] = json!({"kind": "disc", "radius": 0.15});
    let omni = json!({"scenario": "omni-doorway", "duration": 1.0});
    let inputs = [
        (
            "omni",
            vec![
                "forward speed v_x",
                "lateral speed v_y",
                "turn rate ω",
                "v_x (m/s)",
                "v_y (m/s)",
                "ω (rad/s)",
            ],
        ),
        (
            "unicycle_dynamic",
            vec![
                "acceleration a",
                "angular acceleration α",
                "a (m/s²)",
                "α (rad/s²)",
            ],
        ),
    ];
    for (mut body, (kind, names)) in [omni, dynamic].into_iter().zip(inputs) {
        let dim = if kind == "omni" { 3 } else { 5 };
        body["measurement"] = json!({"update": "intersect", "seed": 3,
            "generators": (0..dim).map(|i| (0..dim).map(|r| if r == i { 0.01 } else { 0.0 })
                .collect::<Vec<f64>>()).collect::<Vec<_>>()});
        body["failure"] = json!({"at_step": 4, "mode": "stuck"});
        let svg = svg_of(&server, "/v1/sessions", &body).await;
        let (elements, text) = parse(&svg);
        let k = 10;
        assert!(
            text.contains(&format!("Closed-loop session ({kind}): K = {k} steps")),
            "{kind}: {text}"
        );
        // X_0..X_K, red and blue alternating (the time panels' bands are fainter).
        let sets = elements
            .iter()
            .filter(|e| e.tag == "polygon" && (e.opacity() - style::SET_OPACITY).abs() < 1e-9)
            .filter(|e| e.has_colour("fill", Rgb::RED) || e.has_colour("fill", Rgb::BLUE))
            .count();
        assert_eq!(sets, k + 1, "{kind}: the sets");
        // The true states x_0..x_K: a dot in (a) and one per x, y, θ in (b).
        let truth = elements
            .iter()
            .filter(|e| e.tag == "circle" && e.attr("r") == Some("2"))
            .filter(|e| e.has_colour("fill", style::TRUE_STATE_COLOUR))
            .count();
        assert_eq!(truth, 4 * (k + 1), "{kind}: the true states");
        assert!(text.contains("failure at k = 4"), "{kind}");
        assert!(
            elements
                .iter()
                .any(|e| e.tag == "polyline" && e.has_colour("stroke", style::FAILURE_COLOUR)),
            "{kind}: the failure marked"
        );
        // The body at every centre, and over the set of least clearance.
        assert_eq!(
            outlines(&elements, style::BODY_COLOUR).len(),
            k + 1,
            "{kind}: a body per set"
        );
        assert!(text.contains("the step of least clearance: "), "{kind}");
        // (c): this model's inputs, not the unicycle's.
        for name in names {
            assert!(text.contains(name), "{kind} lacks {name:?}");
        }
        assert!(
            !text.contains("speed v\n") && !text.contains("v (m/s)"),
            "{kind}"
        );
    }
    server.stop().await;
}

#[test]
fn the_cli_writes_both_models_figures() {
    let dir = std::env::temp_dir().join(format!("zonoplan-model-svg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let session = dir.join("omni.svg");
    let (code, out, err) = zonoplan(&[
        "simulate",
        "--scenario",
        "omni-doorway",
        "--svg",
        session.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let (elements, text) = parse(&std::fs::read_to_string(&session).unwrap());
    assert!(
        text.contains("Closed-loop session (omni): K = 100 steps"),
        "{text}"
    );
    assert_eq!(outlines(&elements, style::BODY_COLOUR).len(), 101);
    // The plan command takes a model's request as POST /v1/plan does.
    let request = dir.join("dynamic.json");
    std::fs::write(&request, dynamic_plan().to_string()).unwrap();
    let plan = dir.join("dynamic.svg");
    let (code, out, err) = zonoplan(&[
        "plan",
        "--request",
        request.to_str().unwrap(),
        "--svg",
        plan.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let reply: Value = serde_json::from_str(&out).expect("the plan as JSON");
    assert_eq!(reply["predicted"].as_array().map(Vec::len), Some(21));
    let (elements, text) = parse(&std::fs::read_to_string(&plan).unwrap());
    assert!(text.contains("Plan (unicycle_dynamic)"), "{text}");
    assert_eq!(outlines(&elements, style::BODY_COLOUR).len(), 21);
    std::fs::remove_dir_all(&dir).ok();
}
