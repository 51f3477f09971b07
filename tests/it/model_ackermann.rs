//! The single-track car through the motion models' core (`core::generic` with the
//! `Ackermann` vehicle: the unicycle's flow and bounds, the steering (A4) as rows in the cone of
//! each step's direction, every applied input held to it), against the car's own planner
//! (`core::planner`, which plans it in the service), on `ackermann-turn`: both make the turn
//! the unicycle makes tighter than R_min without touching a box, neither applies an input the
//! steering cannot give, and the generic core's sets hold the true states.

use std::ops::ControlFlow;

use nalgebra::SVector;

use zonoplan::core::config::{ErrorBoundMode, InputBounds};
use zonoplan::core::generic::session::{run_model_session, ModelSessionOutcome};
use zonoplan::core::generic::{InputRates, Vehicle};
use zonoplan::core::model::ackermann::Ackermann;
use zonoplan::core::model::unicycle::Unicycle;
use zonoplan::core::session::SessionSpec;
use zonoplan::core::unicycle::{flow, Input};
use zonoplan::service::{PlannerService, SessionRequest};

use crate::model_unicycle::{
    ends_apart, generic, preset, side_by_side, stuck_and_brake_stay_clear,
};

/// The preset's car: L = 0.25 m, δ_max = 0.55 rad.
fn car(spec: &SessionSpec) -> Ackermann {
    let kappa = spec
        .config
        .model
        .curvature_limit()
        .expect("an ackermann preset");
    assert!((kappa - 0.55_f64.tan() / 0.25).abs() < 1e-12);
    Ackermann { curvature: kappa }
}

/// The largest |ω| − κ|v| of `controls` (≤ 0: every one within the steering).
fn worst_turn<'a>(controls: impl IntoIterator<Item = &'a SVector<f64, 2>>, kappa: f64) -> f64 {
    controls
        .into_iter()
        .map(|u| u[1].abs() - kappa * u[0].abs())
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The generic core's session of `spec` for `model`, with its applied controls and the
/// least clearance of its true states, ten instants a step by the exact flow.
fn generic_session<M: Vehicle<3, 2> + Clone>(
    model: &M,
    spec: &SessionSpec,
) -> (ModelSessionOutcome<3>, Vec<SVector<f64, 2>>, f64) {
    let (world, h) = (spec.world(), spec.config.step);
    let mut controls = Vec::new();
    let mut truth = f64::INFINITY;
    let outcome = run_model_session(model, &generic(spec), |step| {
        if let Some(x) = step.true_state {
            for i in 0..10 {
                let tau = h * i as f64 / 10.0;
                let d = world.pose_clearance(step.time + tau, &flow(&x, &step.control, tau));
                truth = truth.min(d.unwrap_or(f64::INFINITY));
            }
        }
        controls.push(step.control);
        ControlFlow::Continue(())
    });
    (outcome, controls, truth)
}

#[test]
fn the_generic_core_makes_the_car_s_turn_within_its_steering_as_its_own_planner_does() {
    for mode in [ErrorBoundMode::Tight, ErrorBoundMode::Sound] {
        let mut spec = preset("ackermann-turn", "intersect");
        spec.config.error_bound = mode;
        let tight = mode == ErrorBoundMode::Tight;
        let mode = mode.as_str();
        let car = car(&spec);
        let mut own_controls = Vec::new();
        let own = PlannerService::default()
            .run_session(
                &SessionRequest {
                    spec: spec.clone(),
                    include_plans: false,
                },
                |step| {
                    own_controls.push(step.control);
                    ControlFlow::Continue(())
                },
            )
            .unwrap();
        let (g, controls, truth) = generic_session(&car, &spec);
        let (a, b) = (&own.metrics, &g.metrics);
        let apart = ends_apart(&own.final_state, &g.final_state);
        let worst = worst_turn(&controls, car.curvature);
        println!(
            "  ackermann-turn {mode} (own / generic): {}, ends {apart:.4} m apart; worst \
             |ω| − κ|v| {:.2e} / {worst:.2e}; the generic loop's true state at least \
             {truth:.4} m clear",
            side_by_side(a, b),
            worst_turn(&own_controls, car.curvature),
        );
        assert!(
            worst <= 1e-9,
            "{mode}: an applied input past the steering: {worst}"
        );
        assert_eq!(b.violations, 0, "{mode}");
        assert_eq!(b.estimate_misses, 0, "{mode}: a set missed the true state");
        assert_eq!(b.uncertified_steps, 0, "{mode}");
        assert!(truth > 0.0, "{mode}: the true state touched at {truth}");
        assert!(b.min_clearance.is_none_or(|d| d >= 0.0), "{mode}");
        if tight {
            assert!(b.min_position_error < 0.05, "{}", b.min_position_error);
            assert!(apart < 0.05, "the two loops end {apart} m apart");
        }
        // The rows bite: the unicycle through the same core turns tighter than R_min.
        if tight {
            let (_, free, _) = generic_session(&Unicycle, &spec);
            let past = worst_turn(&free, car.curvature);
            println!("  the unicycle through the same core: worst |ω| − κ|v| {past:.3} rad/s");
            assert!(past > 0.1, "{past}");
        }
    }
}

#[test]
fn with_reverse_in_u_the_generic_core_backs_the_car_up_within_its_steering() {
    let mut spec = preset("ackermann-turn", "intersect");
    spec.reference = [0.1, -0.6];
    spec.obstacles.clear();
    spec.config.input_bounds = Some(InputBounds {
        lower: Input::new(-0.3, -0.6),
        upper: Input::new(0.3, 0.6),
    });
    let car = car(&spec);
    let (g, controls, _) = generic_session(&car, &spec);
    let slowest = controls.iter().map(|u| u[0]).fold(f64::INFINITY, f64::min);
    let worst = worst_turn(&controls, car.curvature);
    let m = &g.metrics;
    println!(
        "  reverse (generic): e_p {:.4} m, least v {slowest:.3} m/s, worst |ω| − κ|v| \
         {worst:.2e}, {} misses",
        m.min_position_error, m.estimate_misses
    );
    assert!(slowest < -0.1, "the car never backed up: {slowest}");
    assert!(worst <= 1e-9, "{worst}");
    assert!(m.min_position_error < 0.05, "{}", m.min_position_error);
    assert_eq!(m.estimate_misses, 0);
}

#[test]
fn the_car_s_brake_and_stuck_steering_stay_clear_as_constraints_of_the_generic_core() {
    let spec = preset("ackermann-turn", "replace");
    let car = car(&spec);
    let spec = generic(&spec);
    let rates = InputRates {
        lo: [-0.5, -2.0],
        hi: [0.5, 2.0],
    };
    let previous = spec.config.operating_input;
    let step = stuck_and_brake_stay_clear(&car, ("ackermann-turn", &spec), rates, previous);
    let controls = step.plan.controls.as_ref().expect("a plan under both rows");
    assert!(worst_turn(controls, car.curvature) <= 0.0);
}
