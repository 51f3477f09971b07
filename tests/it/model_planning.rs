//! Planning the omnidirectional base and the dynamic unicycle (`core::generic`,
//! docs/motion-models.md): their presets as the service resolves them, closed loops whose
//! bodies are checked against every obstacle at instants between the samples, plans whose
//! predicted sets are checked against exact trajectories from an independent integrator
//! (Dormand–Prince), and the REST contract (replies and 422s naming the field).

use std::ops::ControlFlow;

use nalgebra::{DVector, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use zonoplan::api::json::{ConfigJson, MeasurementJson, ModelJson, SessionRequestJson};
use zonoplan::core::config::Reference;
use zonoplan::core::generic::planner::ModelPlanner;
use zonoplan::core::generic::session::{run_model_session, ModelSessionSpec, ModelSessionStep};
use zonoplan::core::generic::Vehicle;
use zonoplan::core::interval::Interval;
use zonoplan::core::model::omni::{self, Omni};
use zonoplan::core::model::unicycle_dynamic::{self, UnicycleDynamic};
use zonoplan::core::model::Model;
use zonoplan::core::session::AppliedRule;
use zonoplan::core::unicycle::State;
use zonoplan::core::world::World;
use zonoplan::core::zonotope::Zonotope;
use zonoplan::service::models::ModelSession;
use zonoplan::service::{AnySessionRequest, PlannerService};

use crate::support::http::{ok, pointers, post, post_text};
use crate::support::TestServer;
use crate::unicycle::integrate;

/// Instants checked inside each step (the ends included).
const INSTANTS: usize = 20;

fn request(name: &str, update: Option<&str>) -> SessionRequestJson {
    SessionRequestJson {
        scenario: Some(name.into()),
        measurement: update.map(|u| MeasurementJson {
            update: Some(u.into()),
            seed: Some(3),
            ..MeasurementJson::default()
        }),
        ..SessionRequestJson::default()
    }
}

fn model_session(r: SessionRequestJson) -> ModelSession {
    match AnySessionRequest::from_json(r).expect("a valid request") {
        AnySessionRequest::Model { session, .. } => session,
        AnySessionRequest::Unicycle(_) => panic!("a motion-model preset"),
    }
}

fn run<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: &M,
    spec: &ModelSessionSpec<NX, NU>,
) -> (
    Vec<ModelSessionStep<NX, NU>>,
    zonoplan::core::session::SessionMetrics,
) {
    let mut steps = Vec::new();
    let out = run_model_session(model, spec, |s| {
        steps.push(s);
        ControlFlow::Continue(())
    });
    assert!(out.completed);
    (steps, out.metrics)
}

/// ξ of a set's vertices (random signs) and of uniform interior points.
fn coefficients(
    m: usize,
    rng: &mut ChaCha8Rng,
    vertices: usize,
    uniform: usize,
) -> Vec<DVector<f64>> {
    let mut out: Vec<DVector<f64>> = (0..vertices)
        .map(|_| DVector::from_fn(m, |_, _| if rng.random_bool(0.5) { 1.0 } else { -1.0 }))
        .collect();
    out.extend((0..uniform).map(|_| DVector::from_fn(m, |_, _| rng.random_range(-1.0..=1.0))));
    out
}

fn point<const NX: usize>(z: &Zonotope, xi: &DVector<f64>) -> SVector<f64, NX> {
    SVector::from_column_slice((z.center() + z.generators() * xi).as_slice())
}

fn pose<const NX: usize>(x: &SVector<f64, NX>) -> State {
    State::new(x[0], x[1], x[2])
}

/// The least body clearance over states of each X_k driven by the applied input, at
/// [`INSTANTS`] + 1 instants of each step (the model's own flow from the sample), over the
/// steps whose input the plan chose; and the number of points checked.
fn swept_least_clearance<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    world: &World,
    steps: &[ModelSessionStep<NX, NU>],
    h: f64,
    per_step: usize,
) -> (f64, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(0x28_0001);
    let (mut least, mut points) = (f64::INFINITY, 0);
    for s in steps.iter().filter(|s| s.applied == AppliedRule::Plan) {
        let m = s.state.num_generators();
        for xi in coefficients(m, &mut rng, per_step, per_step) {
            let x0 = point::<NX>(&s.state, &xi);
            for i in 0..=INSTANTS {
                let tau = h * i as f64 / INSTANTS as f64;
                let x = if i == 0 {
                    x0
                } else {
                    model.flow(&x0, &s.control, tau)
                };
                if let Some(d) = world.pose_clearance(s.time + tau, &pose(&x)) {
                    least = least.min(d);
                }
                points += 1;
            }
        }
    }
    (least, points)
}

#[test]
fn the_omni_base_passes_the_doorway_sideways_and_its_body_touches_nothing_between_the_samples() {
    for update in ["replace", "intersect"] {
        let ModelSession::Omni(spec) = model_session(request("omni-doorway", Some(update))) else {
            panic!("omni")
        };
        let (steps, m) = run(&Omni, &spec);
        println!(
            "omni-doorway {update}: e_p {:.2e} m at {}, {} violations, least clearance {:?}, {} infeasible, {} misses, {} QPs",
            m.min_position_error,
            m.min_error_step,
            m.violations,
            m.min_clearance,
            m.infeasible_steps,
            m.estimate_misses,
            m.qp_solves
        );
        assert!(m.min_position_error < 0.05, "{m:?}");
        assert_eq!((m.violations, m.estimate_misses), (0, 0));
        // Under `intersect` the measured sets jump about in the doorway: a few steps have no
        // plan, and each follows its certified tail (none is uncertified).
        let infeasible = if update == "replace" { 0 } else { 3 };
        assert!(m.infeasible_steps <= infeasible, "{m:?}");
        assert_eq!(m.uncertified_steps, 0, "{m:?}");
        assert!(m.min_clearance.is_some_and(|d| d >= 0.0));
        // Through the wall (y in [1.5, 1.7]) on v_y, its heading held: every predicted set's
        // θ row within the preset's ±0.1 rad.
        assert!(steps.iter().any(|s| s.state.center()[1] > 1.7));
        for s in &steps {
            for z in s.plan.plan.predicted.iter().flatten().skip(1) {
                let r: f64 = z.generators().row(2).iter().map(|g| g.abs()).sum();
                assert!(z.center()[2].abs() + r <= 0.1 + 1e-7, "k = {}", s.k);
            }
        }
        let sideways: f64 = steps.iter().map(|s| s.control[1].abs()).sum();
        let forward: f64 = steps.iter().map(|s| s.control[0].abs()).sum();
        println!("  sideways {sideways:.1}, forward {forward:.1}");
        assert!(sideways > 2.5 * forward, "v_y {sideways}, v_x {forward}");
        let (least, points) =
            swept_least_clearance(&Omni, &spec.world, &steps, spec.config.step, 24);
        println!("  bodies between the samples: {points} poses, least clearance {least:.4} m");
        assert!(least >= 0.0, "{least}");
        assert!(least < 0.2, "the doorway is tight: {least}");
    }
}

#[test]
fn a_unicycle_of_the_same_body_cannot_pass_the_doorway() {
    let mut r = request("omni-doorway", None);
    r.config = Some(ConfigJson {
        model: Some(ModelJson {
            kind: "unicycle".into(),
            ..ModelJson::default()
        }),
        input_bounds: Some(zonoplan::api::json::InputBoundsJson {
            lower: vec![-0.5, -1.0],
            upper: vec![0.5, 1.0],
        }),
        weights: Some(zonoplan::api::json::WeightsJson {
            input: Some(vec![1e3, 1e3]),
            ..Default::default()
        }),
        operating_point: Some(zonoplan::api::json::OperatingPointJson {
            state: None,
            input: Some(vec![0.0, 0.0]),
        }),
        horizon: Some(20),
        ..ConfigJson::default()
    });
    let AnySessionRequest::Unicycle(req) = AnySessionRequest::from_json(r).unwrap() else {
        panic!("the unicycle's path")
    };
    let out = PlannerService::default()
        .run_session(&req, |_| ControlFlow::Continue(()))
        .unwrap();
    let m = out.metrics;
    println!(
        "unicycle through omni-doorway: e_p {:.3} m, {} violations, final centre {:?}",
        m.min_position_error,
        m.violations,
        out.final_state.center().as_slice()
    );
    // Turned to face the door it is 0.8 m across: it stays short of the wall.
    assert!(m.min_position_error > 1.0, "{m:?}");
    assert!(out.final_state.center()[1] < 1.5);
    assert_eq!(m.violations, 0);
}

#[test]
fn the_dynamic_unicycle_follows_its_path_around_the_discs_inside_its_sets_and_bounds() {
    let ModelSession::UnicycleDynamic(spec) =
        model_session(request("dynamic-discs", Some("intersect")))
    else {
        panic!("unicycle_dynamic")
    };
    let (steps, m) = run(&UnicycleDynamic, &spec);
    let p = m.path.as_ref().expect("a path");
    println!(
        "dynamic-discs intersect: e_p {:.4} m, path end at {:?} s (acados 17.5 s), max/mean distance {:.3}/{:.3} m, {} violations, least clearance {:?}, {} misses, {} resets, {} QPs, {:.1} ms",
        m.min_position_error,
        p.time_to_end,
        p.max_distance,
        p.mean_distance,
        m.violations,
        m.min_clearance,
        m.estimate_misses,
        m.estimate_resets,
        m.qp_solves,
        m.elapsed_ms
    );
    assert!(p.time_to_end.is_some_and(|t| t < 17.5), "{p:?}");
    assert!(m.min_position_error < 0.05, "{m:?}");
    assert_eq!(
        (m.violations, m.estimate_misses, m.infeasible_steps),
        (0, 0, 0)
    );
    // Every applied input within U; every predicted set within v ∈ [0, 1], |ω| ≤ 1.
    let cfg = &spec.config;
    for s in &steps {
        for i in 0..2 {
            assert!(cfg.lower[i] - 1e-12 <= s.control[i] && s.control[i] <= cfg.upper[i] + 1e-12);
        }
        for z in s.plan.plan.predicted.iter().flatten().skip(1) {
            let half = |i: usize| z.generators().row(i).iter().map(|g| g.abs()).sum::<f64>();
            let (v, w) = (z.center()[3], z.center()[4]);
            assert!(
                v - half(3) >= -1e-7 && v + half(3) <= 1.0 + 1e-7,
                "k = {}",
                s.k
            );
            assert!(w.abs() + half(4) <= 1.0 + 1e-7, "k = {}", s.k);
        }
    }
    // The simulated vehicle between the samples: its disc body clear of every disc.
    let h = cfg.step;
    let mut least = f64::INFINITY;
    for s in &steps {
        let x0 = s.true_state.expect("intersect keeps the truth");
        for i in 0..=INSTANTS {
            let tau = h * i as f64 / INSTANTS as f64;
            let x = unicycle_dynamic::flow(&x0, &s.control, tau);
            least = least.min(spec.world.pose_clearance(s.time + tau, &pose(&x)).unwrap());
        }
    }
    let (sets, points) = swept_least_clearance(&UnicycleDynamic, &spec.world, &steps, h, 8);
    println!("  the vehicle between the samples: least clearance {least:.4} m; {points} poses of the sets: {sets:.4} m");
    assert!(least > 0.0 && sets >= 0.0, "{least} {sets}");
}

/// Exact trajectories from states of X_k under a plan's inputs (Dormand–Prince at 1e-13):
/// the largest containment norm (≤ 1: inside) in each predicted set, and the negative
/// control, how many leave the same tube without its remainder (the first columns of G_j,
/// X_k's generators moved by the A_j: the sets of an exact linearisation).
/// Where `sound` has no plan (the remainder over all of U at acados' α range), the dynamic
/// unicycle at rest certifies its stop by coasting: the hardest braking would back it up
/// (a = −1 m/s² from v ∈ ±0.01 m/s reaches 2.02 m over the 2 s stop horizon, past the
/// discs 1.3 m away), a = 0 reaches 0.02 m. Every step is certified, and the vehicle stays
/// within its own sets' spread of where it started.
#[test]
fn a_dynamic_unicycle_at_rest_without_a_plan_holds_still_and_is_certified() {
    let mut r = request("dynamic-discs", None);
    r.config = Some(ConfigJson {
        error_bound: Some("sound".into()),
        ..ConfigJson::default()
    });
    let ModelSession::UnicycleDynamic(spec) = model_session(r) else {
        panic!("unicycle_dynamic")
    };
    let (steps, m) = run(&UnicycleDynamic, &spec);
    let start = spec.initial_state.center();
    let drift = steps
        .iter()
        .map(|s| {
            let c = s.state.center();
            (c[0] - start[0]).hypot(c[1] - start[1])
        })
        .fold(0.0, f64::max);
    println!(
        "dynamic-discs sound: {} of {} steps infeasible, {} uncertified, largest drift {drift:.4} m",
        m.infeasible_steps, m.steps, m.uncertified_steps
    );
    assert!(
        m.infeasible_steps > 0,
        "sound found a plan: nothing to check"
    );
    assert_eq!(m.uncertified_steps, 0);
    assert_eq!(m.violations, 0);
    for s in &steps {
        assert_eq!(s.applied, AppliedRule::Stop, "step {}", s.k);
        assert_eq!(s.control[0], 0.0, "step {}: braked from rest", s.k);
    }
    assert!(drift < 1e-9, "{drift}");
    // The hardest braking from the same set reaches past the discs: it could not be certified.
    let cfg = &spec.config;
    let brake = UnicycleDynamic.stop_input(&cfg.lower, &cfg.upper);
    let (c, w) = (spec.initial_state.center(), spec.initial_state.radius());
    let ranges: [Interval; 5] = std::array::from_fn(|i| Interval::centered(c[i], w[i]));
    let reach = UnicycleDynamic.reach(&ranges, &brake, cfg.horizon as f64 * cfg.step);
    assert!(reach > 2.0, "{reach}");
}

fn containment<const NX: usize, const NU: usize>(
    dynamics: impl Fn(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
    state: &Zonotope,
    controls: &[SVector<f64, NU>],
    predicted: &[Zonotope],
    h: f64,
    rng: &mut ChaCha8Rng,
) -> (f64, usize) {
    let m = state.num_generators();
    let (mut worst, mut outside_without_l): (f64, usize) = (0.0, 0);
    for xi in coefficients(m, rng, 12, 12) {
        let mut x = point::<NX>(state, &xi);
        for (j, u) in controls.iter().enumerate() {
            x = integrate(|s| dynamics(s, u), &x, h);
            let p = DVector::from_column_slice(x.as_slice());
            let z = &predicted[j + 1];
            worst = worst.max(z.containment_norm(&p).expect("an LP answer"));
            let moved = z.generators().columns(0, m).into_owned();
            let no_l = Zonotope::new(z.center().clone(), moved).unwrap();
            outside_without_l += usize::from(no_l.containment_norm(&p).unwrap() > 1.0 + 1e-9);
        }
    }
    (worst, outside_without_l)
}

#[test]
fn every_exact_trajectory_under_a_plan_stays_in_its_predicted_sets() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x28_0002);
    let (mut omni_worst, mut dyn_worst): (f64, f64) = (0.0, 0.0);
    let (mut omni_out, mut dyn_out) = (0, 0);
    for mode in ["tight", "sound"] {
        let mut r = request("omni-doorway", None);
        r.config = Some(ConfigJson {
            error_bound: Some(mode.into()),
            horizon: Some(8),
            ..ConfigJson::default()
        });
        let ModelSession::Omni(spec) = model_session(r) else {
            panic!()
        };
        for trial in 0..6 {
            // Starts along the way, turned a little, with wider sets than the preset's.
            let y = 0.2 * trial as f64;
            let c = DVector::from_vec(vec![0.02 * trial as f64, y, 0.03 * (trial as f64 - 2.5)]);
            let g = nalgebra::DMatrix::from_row_slice(
                3,
                4,
                &[
                    0.02, 0.0, 0.0, 0.01, 0.0, 0.02, 0.0, 0.01, 0.0, 0.0, 0.02, 0.005,
                ],
            );
            let x0 = Zonotope::new(c, g).unwrap();
            let mut planner = ModelPlanner::new(
                Omni,
                spec.config.clone(),
                Reference::Point([0.0, 3.0]),
                spec.world.clone(),
            );
            let step = planner.plan(&x0);
            let (Some(u), Some(z)) = (&step.plan.controls, &step.plan.predicted) else {
                continue;
            };
            let (worst, out) = containment(omni::dynamics, &x0, u, z, spec.config.step, &mut rng);
            (omni_worst, omni_out) = (omni_worst.max(worst), omni_out + out);
        }
        let mut r = request("dynamic-discs", None);
        r.config = Some(ConfigJson {
            error_bound: Some(mode.into()),
            horizon: Some(10),
            ..ConfigJson::default()
        });
        let ModelSession::UnicycleDynamic(spec) = model_session(r) else {
            panic!()
        };
        for trial in 0..6 {
            let t = trial as f64;
            let c = DVector::from_vec(vec![
                -2.0 + 0.5 * t,
                -0.4,
                0.1 * (t - 2.5),
                0.15 * t,
                0.05 * (t - 2.5),
            ]);
            let g = nalgebra::DMatrix::from_diagonal(&DVector::from_vec(vec![
                0.02, 0.02, 0.02, 0.02, 0.02,
            ]));
            let x0 = Zonotope::new(c, g).unwrap();
            let mut planner = ModelPlanner::new(
                UnicycleDynamic,
                spec.config.clone(),
                Reference::Point([7.8, 3.8]),
                spec.world.clone(),
            );
            let step = planner.plan(&x0);
            let (Some(u), Some(z)) = (&step.plan.controls, &step.plan.predicted) else {
                continue;
            };
            let (worst, out) = containment(
                unicycle_dynamic::dynamics,
                &x0,
                u,
                z,
                spec.config.step,
                &mut rng,
            );
            (dyn_worst, dyn_out) = (dyn_worst.max(worst), dyn_out + out);
        }
    }
    println!(
        "largest containment norm of exact trajectories: omni {omni_worst:.6}, unicycle_dynamic {dyn_worst:.6}; outside the tube without L: {omni_out}, {dyn_out}"
    );
    assert!(omni_worst <= 1.0 + 1e-6 && dyn_worst <= 1.0 + 1e-6);
    // The negative control: without the remainder bounds trajectories leave the tube.
    assert!(omni_out > 0 && dyn_out > 0, "{omni_out} {dyn_out}");
}

fn state(n: usize, center: &[f64]) -> Value {
    let generators: Vec<Vec<f64>> = (0..n)
        .map(|j| (0..n).map(|i| if i == j { 0.01 } else { 0.0 }).collect())
        .collect();
    json!({"center": center, "generators": generators})
}

#[tokio::test]
async fn the_models_over_rest_replies_and_faults_naming_their_fields() {
    let server = TestServer::default().await;
    let plan = ok(
        &server,
        "/v1/plan",
        &json!({"state": state(3, &[0.0, 0.0, 0.0]), "reference": [1.0, 1.0],
                "config": {"model": {"kind": "omni"}, "horizon": 6}}),
    )
    .await;
    assert_eq!(plan["status"], "optimal", "{plan}");
    let controls = plan["controls"].as_array().unwrap();
    assert_eq!(controls.len(), 6);
    assert!(controls.iter().all(|u| u.as_array().unwrap().len() == 3));
    assert_eq!(plan["operating_point"].as_array().unwrap().len(), 3);
    let plan = ok(
        &server,
        "/v1/plan",
        &json!({"state": state(5, &[0.0, 0.0, 0.0, 0.5, 0.0]), "reference": [2.0, 0.5],
                "obstacles": [{"kind": "disc", "center": [1.0, 0.1], "radius": 0.2}],
                "config": {"model": {"kind": "unicycle_dynamic"}, "horizon": 10,
                           "error_bound": "sound"}}),
    )
    .await;
    assert_eq!(plan["status"], "optimal", "{plan}");
    assert_eq!(plan["error_bound"], "sound");
    assert_eq!(plan["predicted"][10]["center"].as_array().unwrap().len(), 5);
    assert!(plan["controls"]
        .as_array()
        .unwrap()
        .iter()
        .all(|u| u.as_array().unwrap().len() == 2));

    // A session streamed as NDJSON: 160 steps of two inputs, then the summary.
    let body = json!({"scenario": "dynamic-discs"}).to_string();
    let reply = post_text(&server, "/v1/sessions", body, Some("application/x-ndjson")).await;
    assert_eq!(reply.status, 200);
    let lines: Vec<Value> = reply
        .text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 161);
    assert!(lines[..160]
        .iter()
        .all(|l| l["control"].as_array().unwrap().len() == 2));
    let metrics = &lines[160]["metrics"];
    assert_eq!(metrics["violations"], 0, "{metrics}");
    assert!(
        metrics["time_to_path_end"]
            .as_f64()
            .is_some_and(|t| t < 17.5),
        "{metrics}"
    );

    // Faults, each naming its field.
    let faults = [
        (
            json!({"state": state(3, &[0.0, 0.0, 0.0]), "reference": [1.0, 1.0],
                "config": {"model": {"kind": "unicycle_dynamic"}}}),
            vec!["/state/center", "/state/generators/0"],
        ),
        (
            json!({"state": state(3, &[0.0, 0.0, 0.0]), "reference": [1.0, 1.0],
                "config": {"model": {"kind": "omni", "wheelbase": 1.0, "heading": [0.2, 0.1]},
                           "input_bounds": {"lower": [0, 0], "upper": [1, 1]},
                           "error_bound": "thesis",
                           "input_limits": {"dv_max": 1.0}}}),
            vec![
                "/config/model/wheelbase",
                "/config/model/heading",
                "/config/input_bounds/lower",
                "/config/input_bounds/upper",
                "/config/error_bound",
                "/config/input_limits",
            ],
        ),
        (
            json!({"state": state(5, &[0.0, 0.0, 0.0, 0.0, 0.0]), "reference": [1.0, 1.0],
                "config": {"model": {"kind": "unicycle_dynamic", "speed": [1.0, 0.0]},
                           "acceleration_limits": {"linear": [-1.0, 1.0], "angular": 1.0},
                           "weights": {"input": [1.0, 0.0]},
                           "footprint": {"kind": "polygon",
                                         "vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}}}),
            vec![
                "/config/model/speed",
                "/config/acceleration_limits",
                "/config/weights/input",
                "/config/footprint/vertices",
            ],
        ),
        (
            json!({"state": state(3, &[0.0, 0.0, 0.0]), "reference": [1.0, 1.0],
                "config": {"model": {"kind": "hovercraft"}}}),
            vec!["/config/model/kind"],
        ),
    ];
    for (body, fields) in faults {
        let reply = post(&server, "/v1/plan", &body).await;
        assert_eq!(reply.status, 422, "{body}: {}", reply.text);
        let named = pointers(&reply.json());
        for f in fields {
            assert!(
                named.iter().any(|p| p == f),
                "{f} not in {named:?} for {body}"
            );
        }
    }
    // A model's session is drawn too (tests/it/model_figures.rs looks at the figure); a bad
    // request for a figure is still refused by name.
    let reply = post_text(
        &server,
        "/v1/sessions",
        json!({"scenario": "omni-doorway", "duration": 0.3}).to_string(),
        Some("image/svg+xml"),
    )
    .await;
    assert_eq!(
        (reply.status, reply.content_type.as_str()),
        (200, "image/svg+xml"),
        "{}",
        reply.text
    );
    let reply = post_text(
        &server,
        "/v1/sessions",
        json!({"scenario": "omni-doorway", "config": {"input_limits": {"dv_max": 1.0}}})
            .to_string(),
        Some("image/svg+xml"),
    )
    .await;
    assert_eq!(reply.status, 422, "{}", reply.text);
    assert_eq!(pointers(&reply.json()), ["/config/input_limits"]);
    server.stop().await;
}

/// A preset of one model runs with another named in `config.model`: the preset's world,
/// step, horizon, position weights and footprint, its start fitted to the model's states
/// (the dynamic unicycle's v = ω = 0 added, or dropped).
#[test]
fn a_preset_of_one_model_starts_another() {
    let with_kind = |scenario: &str, kind: &str| {
        let mut r = request(scenario, None);
        r.duration = Some(1.0);
        r.config = Some(ConfigJson {
            model: Some(ModelJson {
                kind: kind.into(),
                ..ModelJson::default()
            }),
            ..ConfigJson::default()
        });
        AnySessionRequest::from_json(r).unwrap_or_else(|e| panic!("{scenario} as {kind}: {e}"))
    };
    for (scenario, kind, dim) in [
        ("omni-doorway", "unicycle", 3),
        ("omni-doorway", "unicycle_dynamic", 5),
        ("dynamic-discs", "unicycle", 3),
        ("dynamic-discs", "omni", 3),
        ("wall-0.15", "omni", 3),
        ("diff-drive-discs", "unicycle_dynamic", 5),
    ] {
        let req = with_kind(scenario, kind);
        assert_eq!(req.kind(), kind);
        let mut first = None;
        let out = PlannerService::default()
            .run_any_session(&req, |s| {
                first.get_or_insert(s.json(req.error_bound(), false));
                ControlFlow::Continue(())
            })
            .unwrap();
        let first = first.expect("a step");
        assert_eq!(first.state.center.len(), dim, "{scenario} as {kind}");
        assert_eq!(out.metrics.violations, 0, "{scenario} as {kind}");
    }
}

/// `omni` under acceleration limits: every applied input, fallbacks included, within them of
/// the last (u* before the first), and a plan's first input within them of `previous_input`.
#[test]
fn the_omni_base_keeps_its_acceleration_limits() {
    // acados' diff_drive world (examples/requests/diff_drive/omni.json), its limits on v_x
    // and ω, and Nav2-like ones on v_y, measured with noise.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/requests/diff_drive/omni.json"
    );
    let mut r: SessionRequestJson =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let c = r.config.as_mut().expect("a config");
    c.acceleration_limits = Some(zonoplan::api::json::AccelerationLimitsJson {
        linear: vec![-1.0, 0.3],
        angular: 2.84,
        lateral: Some(vec![-0.5, 0.5]),
    });
    r.measurement.as_mut().expect("G_M").update = Some("intersect".into());
    let ModelSession::Omni(spec) = model_session(r) else {
        panic!("omni")
    };
    let (steps, m) = run(&Omni, &spec);
    let h = spec.config.step;
    let (lo, hi) = ([-1.0, -0.5, -2.84], [0.3, 0.5, 2.84]);
    let mut last = spec.config.operating_input;
    let mut worst = [0.0f64; 3];
    for s in &steps {
        for i in 0..3 {
            let d = s.control[i] - last[i];
            assert!(
                lo[i] * h - 1e-7 <= d && d <= hi[i] * h + 1e-7,
                "k = {}, input {i}: {d} ({:?})",
                s.k,
                s.applied
            );
            worst[i] = worst[i].max((d / (if d < 0.0 { lo[i] } else { hi[i] } * h)).abs());
        }
        last = s.control;
    }
    println!(
        "omni on diff_drive under limits: e_p {:.2e} m, path end {:?} s, {} violations, {} infeasible, {} misses; largest change / limit {worst:.3?}",
        m.min_position_error,
        m.path.as_ref().and_then(|p| p.time_to_end),
        m.violations,
        m.infeasible_steps,
        m.estimate_misses
    );
    assert_eq!(
        (m.violations, m.estimate_misses, m.infeasible_steps),
        (0, 0, 0)
    );
    assert!(
        m.path.as_ref().is_some_and(|p| p.time_to_end.is_some()),
        "{m:?}"
    );
    // The limits are reached: they shape the plan.
    assert!(worst.iter().any(|&w| w > 0.99), "{worst:?}");

    let mut planner = ModelPlanner::new(
        Omni,
        spec.config.clone(),
        Reference::Point([0.0, 3.0]),
        spec.world.clone(),
    );
    let previous = SVector::<f64, 3>::new(0.6, 0.4, 0.5);
    planner.set_previous_input(Some(previous));
    let step = planner.plan(&spec.initial_state);
    let u = step.plan.controls.expect("a plan")[0];
    for i in 0..3 {
        let d = u[i] - previous[i];
        assert!(lo[i] * h - 1e-7 <= d && d <= hi[i] * h + 1e-7, "{u:?}");
    }
}

#[tokio::test]
async fn the_tight_schedule_keeps_its_cheapest_plan() {
    // An open floor, the target 1.95 m to the side: each larger trust region lowers the cost,
    // so the plan kept is the last (U's own), at full speed sideways. (Until a fix it kept
    // the first region's plan, 0.05 m/s, whatever the later ones found.)
    let server = TestServer::default().await;
    let body = json!({
        "state": {"center": [0.0, 0.0, 0.0], "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        "reference": [0.0, 1.95],
        "config": {"model": {"kind": "omni"}, "horizon": 20,
                   "input_bounds": {"lower": [-1, -1, -0.05], "upper": [1, 1, 0.05]},
                   "operating_point": {"input": [0, 0, 0]}},
    });
    let r = ok(&server, "/v1/plan", &body).await;
    println!(
        "  trust region {}, cost {}, QPs {}",
        r["trust_region"], r["cost"], r["qp_solves"]
    );
    assert_eq!(r["trust_region"], 1.0);
    let controls = r["controls"].as_array().unwrap();
    assert!(controls[..5]
        .iter()
        .all(|u| (u[1].as_f64().unwrap() - 1.0).abs() < 1e-6));
}
