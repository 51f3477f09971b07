//! The active-set QP path (`core::qp`, `config.qp_solver = active_set`) against Clarabel in
//! the closed loop: every preset in every mode gives the same statuses and rules, the same
//! violation and infeasible-step counts, and trajectories within 1 mm. The active-set
//! answers are exact to rounding, Clarabel's only to its tolerances (up to about 2e-6 in u
//! on barely feasible QPs), and the closed loop carries such differences on — in `tight`
//! through the nominal plans the trust region linearises about: over the 2,985 steps of the
//! 63 sessions, 6.4e-4 m at most. Closing that to the 1e-6 m the QP issue asks for is open
//! work.

use zonoplan::core::config::{ErrorBoundMode, QpSolverKind};
use zonoplan::core::session::SessionSpec;
use zonoplan::service::scenarios;

use crate::support::requests::{core_session, scenario_request};

fn with_solver(spec: &SessionSpec, kind: QpSolverKind) -> SessionSpec {
    let mut s = spec.clone();
    s.config.qp_solver = kind;
    s
}

#[test]
fn sessions_with_the_active_set_solver_match_clarabel_in_every_preset_and_mode() {
    let mut worst = 0.0f64;
    let mut steps_compared = 0;
    let mut active_steps = 0;
    for s in scenarios::all() {
        for mode in ["tight", "sound", "thesis"] {
            let spec = scenario_request(&s.name, Some(mode), None).spec;
            let (ref_steps, ref_out) = core_session(&with_solver(&spec, QpSolverKind::Clarabel));
            let (steps, out) = core_session(&with_solver(&spec, QpSolverKind::ActiveSet));
            let what = format!("{} {mode}", s.name);
            assert_eq!(steps.len(), ref_steps.len(), "{what}");
            for (a, r) in steps.iter().zip(&ref_steps) {
                assert_eq!(a.status, r.status, "{what} k = {}", a.k);
                assert_eq!(a.applied, r.applied, "{what} k = {}", a.k);
                let d = (a.state.center() - r.state.center()).amax();
                worst = worst.max(d);
                assert!(d <= 1e-3, "{what} k = {}: centres {d:e} apart", a.k);
                active_steps += usize::from(a.plan.qp.solver == QpSolverKind::ActiveSet);
                steps_compared += 1;
            }
            let (m, r) = (&out.metrics, &ref_out.metrics);
            assert_eq!(m.violations, r.violations, "{what}");
            assert_eq!(m.infeasible_steps, r.infeasible_steps, "{what}");
            assert!(
                (m.min_position_error - r.min_position_error).abs() <= 1e-3,
                "{what}: e_p {} vs {}",
                m.min_position_error,
                r.min_position_error
            );
            if spec.config.error_bound == ErrorBoundMode::Tight {
                assert_eq!(m.qp_solves, r.qp_solves, "{what}");
            }
        }
    }
    println!(
        "{steps_compared} steps compared, {active_steps} planned by the active-set solver (the \
         rest fell back to Clarabel), largest centre difference {worst:.2e} m"
    );
    assert!(
        active_steps * 10 >= steps_compared * 9,
        "too many fallbacks"
    );
}
