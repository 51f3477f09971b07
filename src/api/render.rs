//! Domain results to the JSON wire model.

use super::json::{
    BlockJson, BoxJson, CcgJson, ConstraintsJson, ContinuationCheckJson, EnvelopeJson, HeadingJson,
    HorizonCheckJson, MetricsJson, PassiveSafetyEchoJson, PlanResponseJson, PropagateResponseJson,
    PropagateTimingJson, PropagatedSetJson, QpSolvesJson, SessionResponseJson, SessionStepJson,
    SolverJson, TimingJson, VerifyResponseJson, ZonotopeJson,
};
use crate::core::ccg::{Ccg, Norm};
use crate::core::config::{ErrorBoundMode, PassiveSafety};
use crate::core::conic::SolveOutcome;
use crate::core::planner::PlanStep;
use crate::core::propagation::{Model, PropagatedSet, Propagation};
use crate::core::session::{SessionMetrics, SessionStep};
use crate::core::verify::VerifyReport;
use crate::core::zonotope::Zonotope;

pub fn zonotope(z: &Zonotope) -> ZonotopeJson {
    ZonotopeJson {
        center: z.center().iter().copied().collect(),
        generators: z
            .generators()
            .column_iter()
            .map(|g| g.iter().copied().collect())
            .collect(),
    }
}

pub fn status(outcome: SolveOutcome) -> &'static str {
    match outcome {
        SolveOutcome::Optimal => "optimal",
        SolveOutcome::Infeasible => "infeasible",
        SolveOutcome::SolverFailure => "solver_failure",
    }
}

pub fn plan(step: &PlanStep, mode: ErrorBoundMode) -> PlanResponseJson {
    let qp = &step.qp;
    PlanResponseJson {
        status: status(qp.outcome).into(),
        controls: qp
            .controls
            .as_ref()
            .map(|c| c.iter().map(|u| vec![u[0], u[1]]).collect()),
        steering: step.steering.clone(),
        predicted: qp
            .predicted
            .as_ref()
            .map(|p| p.iter().map(zonotope).collect()),
        model_error: qp.model_error_sets().iter().map(zonotope).collect(),
        tightening: qp.tightening.clone(),
        cost: qp.cost,
        solver: SolverJson {
            name: qp.solver.as_str().into(),
            iterations: step.total_iterations,
            solve_time_us: qp.solve_time_us,
        },
        timing_us: TimingJson {
            error_estimation: step.timing.error_estimation_us,
            solve: step.timing.solve_us,
            total: step.timing.total_us,
        },
        operating_point: vec![step.x_op[0], step.x_op[1], step.x_op[2]],
        error_bound: mode.as_str().into(),
        rule: step.rule.as_str().into(),
        qp_solves: step.qp_solves,
        trust_region: step.trust_region,
        passive_safety: step.passive_safety.as_ref().map(passive_safety),
    }
}

/// The passive-safety constraint as replies echo it.
pub fn passive_safety(p: &PassiveSafety) -> PassiveSafetyEchoJson {
    PassiveSafetyEchoJson {
        failures: p.failures.iter().map(|m| m.as_str().to_owned()).collect(),
        horizon: p.horizon,
    }
}

pub fn session_step(
    step: &SessionStep,
    mode: ErrorBoundMode,
    include_plan: bool,
) -> SessionStepJson {
    SessionStepJson {
        k: step.k,
        time: step.time,
        state: zonotope(&step.state),
        control: vec![step.control[0], step.control[1]],
        steering: step.steering,
        status: status(step.status).into(),
        applied: step.applied.as_str().into(),
        certified: step.certificate.certified(),
        certificate: step.certificate.as_str().into(),
        plan: include_plan.then(|| plan(&step.plan, mode)),
        true_state: step.true_state.map(|x| vec![x[0], x[1], x[2]]),
        measurement: step.measurement.map(|y| vec![y[0], y[1], y[2]]),
        target: step.target,
        clearance: step.clearance,
    }
}

pub fn metrics(m: &SessionMetrics) -> MetricsJson {
    MetricsJson {
        min_position_error: m.min_position_error,
        min_error_step: m.min_error_step,
        steps: m.steps,
        violations: m.violations,
        min_clearance: m.min_clearance,
        infeasible_steps: m.infeasible_steps,
        uncertified_steps: m.uncertified_steps,
        elapsed_ms: m.elapsed_ms,
        mean_width: m.mean_width.clone(),
        estimate_misses: m.estimate_misses,
        estimate_resets: m.estimate_resets,
        qp_solves: m.qp_solves,
        qp_solves_by_solver: QpSolvesJson {
            clarabel: m.qp_counts.clarabel,
            active_set: m.qp_counts.active_set,
            riccati: m.qp_counts.riccati,
        },
        qp_fallbacks: m.qp_counts.fallbacks,
        failure_first_crossing_step: m.failure.as_ref().map(|f| f.first_crossing_step),
        failure_set_first_crossing_step: m.failure.as_ref().map(|f| f.set_first_crossing_step),
        failure_min_clearance_horizon: m.failure.as_ref().map(|f| f.min_clearance_horizon),
        failure_min_true_clearance_horizon: m
            .failure
            .as_ref()
            .map(|f| f.min_true_clearance_horizon),
        failure_struck_by_moving_obstacle: m.failure.as_ref().map(|f| f.struck_by_moving_obstacle),
        time_to_path_end: m.path.as_ref().map(|p| p.time_to_end),
        max_path_distance: m.path.as_ref().map(|p| p.max_distance),
        mean_path_distance: m.path.as_ref().map(|p| p.mean_distance),
    }
}

pub fn session(
    steps: Vec<SessionStepJson>,
    final_state: &Zonotope,
    m: &SessionMetrics,
) -> SessionResponseJson {
    SessionResponseJson {
        steps,
        final_state: zonotope(final_state),
        metrics: metrics(m),
        passive_safety: m.passive_safety.as_ref().map(passive_safety),
    }
}

pub fn ccg_json(c: &Ccg) -> CcgJson {
    let g = c.generators();
    let a = c.constraint_matrix();
    CcgJson {
        center: c.center().iter().copied().collect(),
        generators: (0..g.ncols())
            .map(|j| g.column(j).iter().copied().collect())
            .collect(),
        constraints: (a.nrows() > 0).then(|| ConstraintsJson {
            matrix: (0..a.nrows())
                .map(|i| a.row(i).iter().copied().collect())
                .collect(),
            vector: c.constraint_vector().iter().copied().collect(),
        }),
        blocks: Some(
            c.blocks()
                .iter()
                .map(|b| BlockJson {
                    norm: match b.norm {
                        Norm::Inf => "inf".into(),
                        Norm::Two => "2".into(),
                    },
                    size: b.size as u64,
                })
                .collect(),
        ),
    }
}

fn parts(p: &PropagatedSet) -> (CcgJson, BoxJson, Vec<[f64; 2]>, HeadingJson) {
    (
        ccg_json(&p.set),
        BoxJson {
            min: p.bounding_box.0,
            max: p.bounding_box.1,
        },
        p.polygon.clone(),
        HeadingJson {
            nominal: p.heading.0,
            deviation: p.heading.1,
        },
    )
}

pub fn propagation(p: &Propagation, model: Model) -> PropagateResponseJson {
    PropagateResponseJson {
        sets: p
            .sets
            .iter()
            .map(|s| {
                let (set, bounding_box, polygon, heading) = parts(s);
                PropagatedSetJson {
                    angular_velocity: s.angular_velocity[0],
                    set,
                    bounding_box,
                    polygon,
                    heading,
                }
            })
            .collect(),
        envelope: p.envelope.as_ref().map(|s| {
            let (set, bounding_box, polygon, heading) = parts(s);
            EnvelopeJson {
                angular_velocity: s.angular_velocity,
                set,
                bounding_box,
                polygon,
                heading,
            }
        }),
        model: match model {
            Model::Exact => "exact".into(),
            Model::Thesis => "thesis".into(),
        },
        timing_us: PropagateTimingJson {
            build: p.timing.build_us,
            polygon: p.timing.polygon_us,
            total: p.timing.total_us,
        },
    }
}

fn finite(x: Option<f64>) -> Option<f64> {
    x.filter(|x| x.is_finite())
}

pub fn verify(step: &PlanStep, report: &VerifyReport) -> VerifyResponseJson {
    verify_report(plan(step, report.mode), report)
}

/// A `core::generic` model's verification: its plan as [`model_plan`] renders it.
pub fn model_verify<const NX: usize, const NU: usize>(
    step: &crate::core::generic::planner::ModelStep<NX, NU>,
    report: &VerifyReport,
) -> VerifyResponseJson {
    verify_report(model_plan(step, report.mode), report)
}

fn verify_report(plan: PlanResponseJson, report: &VerifyReport) -> VerifyResponseJson {
    VerifyResponseJson {
        plan,
        samples: report.samples,
        seed: report.seed,
        instants: report.instants,
        tube_error_bound: report.tube_mode.as_str().into(),
        per_step: report
            .by_j
            .iter()
            .map(|c| HorizonCheckJson {
                j: c.j,
                inside_planned: c.inside_planned,
                inside_tube: c.inside_tube,
                worst_excursion: c.worst_excursion,
                excursion_planned: finite(c.excursion_planned),
                excursion_tube: c.excursion_tube,
            })
            .collect(),
        wall_crossings: report.wall_crossings,
        wall_crossings_planned: report.wall_crossings_planned,
        wall_crossings_tube: report.wall_crossings_tube,
        passive: report.continuations.as_ref().map(|(t, checks)| {
            checks
                .iter()
                .map(|c| ContinuationCheckJson {
                    failure: c.mode.as_str().into(),
                    horizon: *t,
                    trajectories: c.trajectories,
                    crossings: c.crossings,
                    least_clearance: c.least_clearance,
                    first_crossing_step: c.first_crossing.map(|(j, _)| j),
                    first_crossing_after: c.first_crossing.map(|(_, tau)| tau),
                })
                .collect()
        }),
    }
}

/// A `core::generic` model's plan step: the same shape, one entry per state and input.
pub fn model_plan<const NX: usize, const NU: usize>(
    step: &crate::core::generic::planner::ModelStep<NX, NU>,
    mode: ErrorBoundMode,
) -> PlanResponseJson {
    let p = &step.plan;
    let boxes = p.model_error.iter().map(|l| {
        Zonotope::axis_box(
            nalgebra::DVector::zeros(NX),
            &nalgebra::DVector::from_column_slice(l.as_slice()),
        )
    });
    PlanResponseJson {
        status: status(p.outcome).into(),
        controls: p
            .controls
            .as_ref()
            .map(|c| c.iter().map(|u| u.as_slice().to_vec()).collect()),
        steering: None,
        predicted: p
            .predicted
            .as_ref()
            .map(|z| z.iter().map(zonotope).collect()),
        model_error: boxes.map(|b| zonotope(&b)).collect(),
        tightening: p.tightening.clone(),
        cost: p.cost,
        solver: SolverJson {
            name: p.solver.as_str().into(),
            iterations: p.iterations,
            solve_time_us: step.timing.solve_us,
        },
        timing_us: TimingJson {
            error_estimation: step.timing.error_estimation_us,
            solve: step.timing.solve_us,
            total: step.timing.total_us,
        },
        operating_point: step.x_op.as_slice().to_vec(),
        error_bound: mode.as_str().into(),
        rule: step.rule.as_str().into(),
        qp_solves: step.qp_solves,
        trust_region: step.trust_region,
        passive_safety: step.passive_safety.as_ref().map(passive_safety),
    }
}

/// A `core::generic` model's session step.
pub fn model_session_step<const NX: usize, const NU: usize>(
    step: &crate::core::generic::session::ModelSessionStep<NX, NU>,
    mode: ErrorBoundMode,
    include_plan: bool,
) -> SessionStepJson {
    SessionStepJson {
        k: step.k,
        time: step.time,
        state: zonotope(&step.state),
        control: step.control.as_slice().to_vec(),
        steering: None,
        status: status(step.status).into(),
        applied: step.applied.as_str().into(),
        certified: step.certificate.certified(),
        certificate: step.certificate.as_str().into(),
        plan: include_plan.then(|| model_plan(&step.plan, mode)),
        true_state: step.true_state.map(|x| x.as_slice().to_vec()),
        measurement: step.measurement.map(|y| y.as_slice().to_vec()),
        target: step.target,
        clearance: step.clearance,
    }
}
