//! The figures as a user gets them: `Accept: image/svg+xml` on the real server, `--svg` on
//! the real binary, and the §5.2 figure's sets drawn where the data says.

use resvg::tiny_skia::Pixmap;
use serde_json::{json, Value};

use crate::support::http::post_text;
use crate::support::requests::{example, FIG5_4};
use crate::support::svg::render_svg;
use crate::support::{plan_request, TestServer};
use zonoplan::api::json::PropagateRequestJson;
use zonoplan::core::propagation::propagate;
use zonoplan::plot::style::{self, Rgb};
use zonoplan::plot::{exact_end_positions, propagation_svg, SETS_FIGURE_PANEL};
use zonoplan::service::PropagateRequest;

/// Pixels that are drawn (not transparent and not white).
fn drawn(pm: &Pixmap) -> usize {
    pm.pixels()
        .iter()
        .filter(|p| {
            let c = p.demultiply();
            c.alpha() > 0 && (c.red(), c.green(), c.blue()) != (255, 255, 255)
        })
        .count()
}

fn fig_5_4() -> Value {
    example(FIG5_4)
}

/// POST with `Accept: image/svg+xml`: (status, content type, body).
async fn svg_post(server: &TestServer, path: &str, body: &Value) -> (u16, String, String) {
    let r = post_text(server, path, body.to_string(), Some("image/svg+xml")).await;
    (r.status, r.content_type, r.text)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_session_and_propagate_answer_with_svg_figures() {
    let server = TestServer::default().await;
    let session = json!({"scenario": "wall-0.15", "measurement": {"update": "intersect", "seed": 2},
        "failure": {"at_step": 20, "mode": "stuck"}});
    for (path, body, legend) in [
        ("/v1/plan", plan_request(), "x (m)"),
        ("/v1/sessions", session, "x (m)"),
        ("/v1/propagate", fig_5_4(), "envelope"),
    ] {
        let (status, ct, svg) = svg_post(&server, path, &body).await;
        assert_eq!(
            (status, ct.as_str()),
            (200, "image/svg+xml"),
            "{path}: {svg}"
        );
        assert!(svg.starts_with("<svg"), "{path}");
        let pm = render_svg(&svg);
        assert!(drawn(&pm) > 5_000, "{path}: {} pixels drawn", drawn(&pm));
        if path != "/v1/propagate" {
            assert!(svg.contains(legend), "{path} lacks {legend:?}");
        } else {
            assert!(svg.contains("T for ω"), "{path}");
        }
    }
    // Bad input stays problem+json, whatever the Accept header says.
    let mut bad = plan_request();
    bad["reference"] = json!([1.0]);
    let (status, ct, _) = svg_post(&server, "/v1/plan", &bad).await;
    assert_eq!((status, ct.as_str()), (422, "application/problem+json"));
    server.stop().await;
}

/// The `<polygon>` and `<circle>` elements filled with `colour`.
fn filled(svg: &str, tag: &str, colour: Rgb) -> usize {
    let fill = format!("fill=\"#{:02X}{:02X}{:02X}\"", colour.0, colour.1, colour.2);
    svg.lines()
        .filter(|l| l.trim_start().starts_with(tag) && l.contains(&fill))
        .count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_served_figures_draw_the_request_s_obstacles_and_path() {
    let server = TestServer::default().await;
    // A still polygon beside the start and a disc moving past it: the plan's figure shows
    // the polygon once and the disc at each of the N + 1 = 5 predicted step times.
    let mut plan = plan_request();
    plan["obstacles"] = json!([
        {"kind": "polygon", "vertices": [[-0.12, 0.05], [-0.05, 0.05], [-0.05, 0.15]]},
        {"kind": "disc", "center": [-0.2, 0.3], "radius": 0.04, "velocity": [0.2, 0]}
    ]);
    plan["time"] = json!(0.5);
    let (status, _, svg) = svg_post(&server, "/v1/plan", &plan).await;
    assert_eq!(status, 200, "{svg}");
    assert_eq!(filled(&svg, "<polygon", style::OBSTACLE_COLOUR), 1 + 5);
    assert!(
        svg.contains("t = 0.5 s") && svg.contains("t = 0.9 s"),
        "time labels"
    );
    // A session along a path among the same obstacles: the disc at six of its step times.
    let session = json!({"scenario": "default", "duration": 1.0, "obstacles": plan["obstacles"],
        "path": {"waypoints": [[0.05, 0.3], [0.1, 0.6]]}});
    let (status, _, svg) = svg_post(&server, "/v1/sessions", &session).await;
    assert_eq!(status, 200, "{svg}");
    assert_eq!(filled(&svg, "<polygon", style::OBSTACLE_COLOUR), 1 + 6);
    assert_eq!(
        filled(&svg, "<circle", style::PATH_COLOUR),
        2,
        "the waypoints"
    );
    assert!(
        svg.contains("t = 0 s") && svg.contains("t = 1 s"),
        "time labels"
    );
    server.stop().await;
}

#[test]
fn the_propagation_figure_draws_the_envelope_where_it_is() {
    let mut body = fig_5_4();
    body["input"] = json!({"speed": 1.0, "angular_velocity": [0.6, 0.9], "samples": 3});
    let wire: PropagateRequestJson = serde_json::from_value(body).unwrap();
    let req = PropagateRequest::try_from(wire).unwrap();
    let out = propagate(&req.core).unwrap();
    let initial = req.core.position_set.outer_polygon(64).unwrap();
    let samples = exact_end_positions(&req.core, &initial, 500, 1);
    assert_eq!(samples.len(), 500);
    let fig = propagation_svg(&req.core, &out, &initial, &samples).unwrap();
    let map = fig.panel(SETS_FIGURE_PANEL).expect("the sets panel");
    let pm = render_svg(&fig.svg);
    let env = out
        .envelope
        .as_ref()
        .expect("an ω interval has an envelope");
    // The mean of the envelope polygon's vertices lies in the convex set: drawn red-tinted
    // (or covered by a grey sample dot; look at a few pixels around it).
    let n = env.polygon.len() as f64;
    let mid = env
        .polygon
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
    let (x, y) = map.to_pixel(mid);
    let tinted = (-3..=3).any(|dx: i32| {
        (-3..=3).any(|dy: i32| {
            let c = pm
                .pixel((x as i32 + dx) as u32, (y as i32 + dy) as u32)
                .unwrap()
                .demultiply();
            c.red() > c.green() + 30 && c.red() > c.blue() + 30
        })
    });
    assert!(
        tinted,
        "the envelope's centre {mid:?} at pixel ({x}, {y}) is not drawn red"
    );
    // The initial disc's centre (the origin) is outside every T: background.
    let (x, y) = map.to_pixel([0.0, 0.0]);
    let c = pm.pixel(x as u32, y as u32).unwrap().demultiply();
    assert_eq!((c.red(), c.green(), c.blue()), (255, 255, 255));
}

#[test]
fn the_cli_writes_each_figure() {
    let dir = std::env::temp_dir().join(format!("zonoplan-svg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bin = env!("CARGO_BIN_EXE_zonoplan");
    let plan = dir.join("plan.json");
    std::fs::write(&plan, plan_request().to_string()).unwrap();
    let runs: [(Vec<String>, &str); 3] = [
        (
            vec!["simulate".into(), "--scenario".into(), "default".into()],
            "session.svg",
        ),
        (
            vec![
                "plan".into(),
                "--request".into(),
                plan.display().to_string(),
            ],
            "plan.svg",
        ),
        (
            vec![
                "propagate".into(),
                "--request".into(),
                concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/examples/requests/propagate_fig5_5.json"
                )
                .into(),
            ],
            "propagate.svg",
        ),
    ];
    for (args, name) in runs {
        let path = dir.join(name);
        let out = std::process::Command::new(bin)
            .args(&args)
            .arg("--svg")
            .arg(&path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(drawn(&render_svg(&svg)) > 5_000, "{name}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
