//! The thesis's unicycle through the motion models' core (`core::generic`, whose planner, MPC,
//! trust regions, sessions, verify and passive rows read a model only through `Model` and
//! `Vehicle`), against `core::planner`, which plans it in the service (the thesis's (5.47),
//! its `thesis` mode and the goldens). Two implementations of the same claims: both close the
//! loop of the presets without touching a wall or an obstacle at any instant, the generic
//! one's sets hold the true states, its plans pass the Monte-Carlo check of the exact
//! unicycle, and they end within centimetres of each other.

use std::ops::ControlFlow;

use nalgebra::SVector;
use serde_json::json;

use zonoplan::api::json::SessionRequestJson;
use zonoplan::core::config::{FailureMode, PassiveSafety, Reference};
use zonoplan::core::generic::fail_safe::{FailureInput, ModelPassive};
use zonoplan::core::generic::planner::{ModelPlanner, ModelStep};
use zonoplan::core::generic::session::{run_model_session, ModelSessionSpec};
use zonoplan::core::generic::verify::{check_model_continuations, verify_model_plan};
use zonoplan::core::generic::{InputRates, ModelConfig, Vehicle};
use zonoplan::core::model::unicycle::Unicycle;
use zonoplan::core::session::{MeasurementUpdate, SessionMetrics, SessionSpec};
use zonoplan::core::unicycle::flow;
use zonoplan::core::verify::Sampling;
use zonoplan::core::zonotope::Zonotope;
use zonoplan::service::{AnySessionRequest, PlannerService};

/// The preset `name` (`update` as given), for the unicycle's planner.
pub(crate) fn preset(name: &str, update: &str) -> SessionSpec {
    let body = json!({"scenario": name, "measurement": {"update": update}});
    let r: SessionRequestJson = serde_json::from_value(body).unwrap();
    let AnySessionRequest::Unicycle(req) = AnySessionRequest::from_json(r).unwrap() else {
        panic!("a unicycle preset")
    };
    req.spec
}

/// The same session for the motion models' core: U as absolute bounds about u*, the same
/// weights, world, measurement and failure.
pub(crate) fn generic(s: &SessionSpec) -> ModelSessionSpec<3, 2> {
    let c = &s.config;
    let u = c.input_set();
    ModelSessionSpec {
        initial_state: s.initial_state.clone(),
        reference: s.reference,
        world: s.world(),
        path: s.path.clone(),
        config: ModelConfig {
            step: c.step,
            horizon: c.horizon,
            operating_input: c.operating_input,
            lower: c.operating_input + u.lo,
            upper: c.operating_input + u.hi,
            state_bounds: Vec::new(),
            position_weight: c.weights.position,
            terminal_weight: c.weights.terminal,
            input_weight: c.weights.input,
            footprint: c.footprint.clone(),
            error_bound: c.error_bound,
            rates: None,
            passive: None,
        },
        duration: s.duration,
        measurement_generators: s.measurement_generators.clone(),
        update: s.update,
        measurement_seed: s.measurement_seed,
        failure: s.failure,
    }
}

#[test]
fn the_generic_core_closes_the_thesis_unicycle_s_loop_as_its_own_planner_does() {
    for name in [
        "default",
        "wall-0.15",
        "slalom",
        "disc-field",
        "thin-wall",
        "crossing",
    ] {
        let spec = preset(name, "intersect");
        let world = spec.world();
        // The own loop's true states, ten instants a step by the exact flow (4.1).
        let mut truth = f64::INFINITY;
        let own = PlannerService::default()
            .run_session(
                &zonoplan::service::SessionRequest {
                    spec: spec.clone(),
                    include_plans: false,
                },
                |step| {
                    let x = step.true_state.expect("intersect keeps the true state");
                    for i in 0..10 {
                        let tau = spec.config.step * i as f64 / 10.0;
                        let at = flow(&x, &step.control, tau);
                        let d = world.pose_clearance(step.time + tau, &at);
                        truth = truth.min(d.unwrap_or(f64::INFINITY));
                    }
                    ControlFlow::Continue(())
                },
            )
            .unwrap();
        let g = run_model_session(&Unicycle, &generic(&spec), |_| ControlFlow::Continue(()));
        let (a, b) = (&own.metrics, &g.metrics);
        let apart = ends_apart(&own.final_state, &g.final_state);
        println!(
            "  {name} (own / generic): {}, ends {apart:.4} m apart; the own loop's true state \
             at least {truth:.4} m clear",
            side_by_side(a, b)
        );
        // Neither loop's swept sets touch anything. Measured by the hull alone (without the
        // first step's argument the rows certify, `certificate::chord_room`), the own loop's
        // `disc-field` and `crossing` had one step each at −2e-6 and −5e-6 m.
        assert_eq!(b.violations, 0, "{name}");
        assert_eq!(a.violations, 0, "{name}");
        assert!(
            truth > 0.0,
            "{name}: the own loop's true state touched at {truth}"
        );
        assert_eq!(b.estimate_misses, 0, "{name}: a set missed the true state");
        assert_eq!(b.uncertified_steps, 0, "{name}");
        assert!(b.min_clearance.is_none_or(|d| d >= 0.0), "{name}");
        assert!(apart < 0.05, "{name}: the two loops end {apart} m apart");
    }
}

#[test]
fn the_generic_core_s_unicycle_plans_pass_the_exact_unicycle_s_checks() {
    let spec = generic(&preset("disc-field", "replace"));
    let cfg = spec.config.clone();
    let mut planner = ModelPlanner::new(
        Unicycle,
        cfg.clone(),
        Reference::Point(spec.reference),
        spec.world.clone(),
    );
    let step = planner.plan(&spec.initial_state);
    let sampling = Sampling {
        samples: 400,
        seed: 3,
        instants: 10,
    };
    let report = verify_model_plan(
        &Unicycle,
        (&spec.initial_state, &spec.world, 0.0),
        &cfg,
        &step,
        sampling,
    )
    .unwrap();
    for c in &report.by_j {
        assert_eq!(c.inside_planned, Some(1.0), "{c:?}");
        assert_eq!(c.inside_tube, 1.0, "{c:?}");
    }
    assert_eq!(report.wall_crossings_planned, Some(0));
    // Passive safety as a constraint through the same core: the brake (v toward 0 within
    // acceleration limits) and a stuck actuator from every predicted set stay clear.
    let rates = InputRates {
        lo: [-1.0, -2.0],
        hi: [0.5, 2.0],
    };
    let previous = SVector::<f64, 2>::new(0.05, 0.0);
    stuck_and_brake_stay_clear(&Unicycle, ("disc-field", &spec), rates, previous);
    assert_eq!(spec.update, MeasurementUpdate::Replace);
}

/// One step of `model` from `spec`'s start under `rates`, with `stuck` and `brake` (the input
/// before: `previous`) as constraints, and 40 sampled continuations of each failure from every
/// predicted set: none may cross. The step, for the caller's own checks.
pub(crate) fn stuck_and_brake_stay_clear<V: Vehicle<3, 2> + Clone>(
    model: &V,
    (name, spec): (&str, &ModelSessionSpec<3, 2>),
    rates: InputRates<2>,
    previous: SVector<f64, 2>,
) -> ModelStep<3, 2> {
    let mut cfg = spec.config.clone();
    cfg.rates = Some(rates);
    let horizon = cfg.horizon as f64 * cfg.step;
    let pieces = V::BRAKE_PIECES;
    cfg.passive = Some(ModelPassive {
        failures: vec![
            (FailureMode::Stuck, FailureInput::Stuck),
            (FailureMode::Brake, FailureInput::Brake { pieces }),
        ],
        horizon,
    });
    let reference = Reference::Point(spec.reference);
    let mut planner = ModelPlanner::new(model.clone(), cfg.clone(), reference, spec.world.clone());
    planner.set_previous_input(Some(previous));
    let step = planner.plan(&spec.initial_state);
    assert!(step.plan.predicted.is_some(), "{:?}", step.plan.outcome);
    let modes = [FailureMode::Stuck, FailureMode::Brake];
    let checks = check_model_continuations(
        model,
        &step,
        (&spec.world, 0.0),
        &cfg,
        Some(previous),
        &PassiveSafety::new(&modes, horizon),
        (40, 10, 5),
    )
    .unwrap();
    for c in &checks {
        println!(
            "  {name}, {}: {} of {} continuations cross, least clearance {:?}",
            c.mode.as_str(),
            c.crossings,
            c.trajectories,
            c.least_clearance
        );
        assert_eq!(c.crossings, 0, "{c:?}");
        assert!(c.trajectories > 0, "{c:?}");
    }
    step
}

/// How far apart the centres of two loops' last sets are (m).
pub(crate) fn ends_apart(own: &Zonotope, generic: &Zonotope) -> f64 {
    let (p, q) = (own.center(), generic.center());
    (p[0] - q[0]).hypot(p[1] - q[1])
}

/// Two loops' metrics, own / generic: e_p, least clearance, violations, infeasible steps and
/// estimate misses.
pub(crate) fn side_by_side(a: &SessionMetrics, b: &SessionMetrics) -> String {
    format!(
        "e_p {:.4} / {:.4} m, least clearance {:?} / {:?}, violations {} / {}, infeasible {} / \
         {}, misses {} / {}",
        a.min_position_error,
        b.min_position_error,
        a.min_clearance,
        b.min_clearance,
        a.violations,
        b.violations,
        a.infeasible_steps,
        b.infeasible_steps,
        a.estimate_misses,
        b.estimate_misses,
    )
}
