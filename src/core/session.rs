//! Algorithm 2: the closed loop. At step k: Algorithm 1, the MPC, apply u_k = du_0 + u*,
//! step the exact plant (4.1) under zero-order hold, then the measurement update.
//!
//! `replace` is the thesis's Chapter 6 convention: X_{k+1} = M_{k+1} = (G_M, x_{k+1}) with
//! x_{k+1} the exact plant state from the centre x_k.

use std::ops::ControlFlow;
use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::config::{ErrorBoundMode, PlannerConfig, Walls};
use super::conic::SolveOutcome;
use super::mpc::QpSettings;
use super::planner::{PlanStep, Planner};
use super::tight::shift_plan;
use super::unicycle::{flow, Input, State};
use super::zonotope::Zonotope;

/// How X_{k+1} is obtained from the prediction and the measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeasurementUpdate {
    /// X_{k+1} = M_{k+1} (thesis Chapter 6).
    Replace,
}

/// A closed-loop simulation to run.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionSpec {
    pub initial_state: Zonotope,
    pub reference: [f64; 2],
    pub walls: Walls,
    pub config: PlannerConfig,
    /// N_T (s).
    pub duration: f64,
    /// G_M (3 × m).
    pub measurement_generators: DMatrix<f64>,
    pub update: MeasurementUpdate,
}

impl SessionSpec {
    /// K = round(N_T / h).
    pub fn steps(&self) -> usize {
        (self.duration / self.config.step).round().max(0.0) as usize
    }
}

/// Which rule produced the applied input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AppliedRule {
    /// The first input of this step's optimal plan.
    Plan,
    /// The QP had no answer; the next input of the last feasible plan.
    PreviousPlan,
    /// No plan input left: u = u* (du = 0, "no actuation").
    OperatingInput,
}

impl AppliedRule {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Plan => "plan",
            Self::PreviousPlan => "previous_plan",
            Self::OperatingInput => "operating_input",
        }
    }
}

/// One step of the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionStep {
    pub k: usize,
    /// k·h (s).
    pub time: f64,
    /// X_k.
    pub state: Zonotope,
    /// u_k applied.
    pub control: Input,
    pub status: SolveOutcome,
    pub applied: AppliedRule,
    pub plan: PlanStep,
}

/// The metrics of API.md.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionMetrics {
    /// e_p = min_k ‖C x_k − p_ref‖ over k = 0..K.
    pub min_position_error: f64,
    /// t(e_p), 0-based.
    pub min_error_step: usize,
    /// K.
    pub steps: usize,
    /// States k whose set X_k crosses a wall.
    pub violations: usize,
    /// Least signed distance from any X_k to any wall (None without walls).
    pub min_clearance: Option<f64>,
    pub infeasible_steps: usize,
    pub elapsed_ms: f64,
    /// Total QPs solved over the run.
    pub qp_solves: usize,
}

/// The whole result.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionOutcome {
    pub final_state: Zonotope,
    pub metrics: SessionMetrics,
    /// false if the step callback stopped the run early.
    pub completed: bool,
}

/// Runs Algorithm 2, handing every step to `on_step` (which may stop the run by returning
/// `ControlFlow::Break`, e.g. when a streaming client has gone).
pub fn run_session(
    spec: &SessionSpec,
    settings: QpSettings,
    mut on_step: impl FnMut(SessionStep) -> ControlFlow<()>,
) -> SessionOutcome {
    let started = Instant::now();
    let cfg = &spec.config;
    let k_total = spec.steps();
    let mut planner = Planner::new(cfg.clone(), spec.reference, spec.walls, settings);
    let c0 = spec.initial_state.center();
    let x0 = State::new(c0[0], c0[1], c0[2]);
    let fixed_op = cfg.operating_state.unwrap_or(x0);
    let mut set = spec.initial_state.clone();
    let mut tracker = MetricsTracker::new(spec.reference, spec.walls);
    tracker.observe(0, &set);
    let mut fallback: Option<(Vec<Input>, usize)> = None;
    let mut infeasible = 0;
    let mut qp_solves = 0;
    let mut completed = true;
    for k in 0..k_total {
        let c = set.center();
        let x_k = State::new(c[0], c[1], c[2]);
        let x_op = planner.operating_state(&set, Some(&fixed_op));
        let plan = planner.plan(&set, &x_op);
        let status = plan.outcome();
        qp_solves += plan.qp_solves as usize;
        let tight = cfg.error_bound == ErrorBoundMode::Tight;
        let (control, applied) = match (&plan.qp.controls, status) {
            (Some(controls), SolveOutcome::Optimal) => {
                fallback = Some((controls.clone(), 1));
                (controls[0], AppliedRule::Plan)
            }
            _ => {
                infeasible += 1;
                match fallback.as_mut() {
                    // TIGHT.md: with no certified plan, apply u* (the previous plan's
                    // boxes were certified for another state set).
                    Some((controls, next)) if !tight && *next < controls.len() => {
                        *next += 1;
                        (controls[*next - 1], AppliedRule::PreviousPlan)
                    }
                    _ => (cfg.operating_input, AppliedRule::OperatingInput),
                }
            }
        };
        // The next `tight` step starts from this plan, shifted by one.
        planner.set_warm_start(match (applied, &plan.qp.controls) {
            (AppliedRule::Plan, Some(controls)) => Some(shift_plan(controls)),
            _ => None,
        });
        let x_next = flow(&x_k, &control, cfg.step);
        let next_set = measurement_set(&x_next, &spec.measurement_generators);
        let step = SessionStep {
            k,
            time: k as f64 * cfg.step,
            state: set,
            control,
            status,
            applied,
            plan,
        };
        set = next_set;
        tracker.observe(k + 1, &set);
        if on_step(step).is_break() {
            completed = false;
            break;
        }
    }
    let metrics = tracker.finish(
        k_total,
        infeasible,
        qp_solves,
        started.elapsed().as_secs_f64() * 1e3,
    );
    SessionOutcome {
        final_state: set,
        metrics,
        completed,
    }
}

/// M_{k+1} = (G_M, x_{k+1}).
fn measurement_set(x: &State, generators: &DMatrix<f64>) -> Zonotope {
    Zonotope::new(DVector::from_column_slice(x.as_slice()), generators.clone())
        .unwrap_or_else(|_| Zonotope::point(DVector::from_column_slice(x.as_slice())))
}

/// Accumulates e_p, t(e_p), violations and clearance over the states X_0..X_K.
struct MetricsTracker {
    reference: [f64; 2],
    walls: Walls,
    best: (f64, usize),
    violations: usize,
    min_clearance: Option<f64>,
}

impl MetricsTracker {
    fn new(reference: [f64; 2], walls: Walls) -> Self {
        Self {
            reference,
            walls,
            best: (f64::INFINITY, 0),
            violations: 0,
            min_clearance: None,
        }
    }

    fn observe(&mut self, k: usize, set: &Zonotope) {
        let c = set.center();
        let err = ((c[0] - self.reference[0]).powi(2) + (c[1] - self.reference[1]).powi(2)).sqrt();
        if err < self.best.0 {
            self.best = (err, k);
        }
        let r = set.radius();
        if let Some(d) = self.walls.clearance([c[0], c[1]], [r[0], r[1]]) {
            if d < 0.0 {
                self.violations += 1;
            }
            self.min_clearance = Some(self.min_clearance.map_or(d, |m| m.min(d)));
        }
    }

    fn finish(
        self,
        steps: usize,
        infeasible_steps: usize,
        qp_solves: usize,
        elapsed_ms: f64,
    ) -> SessionMetrics {
        SessionMetrics {
            min_position_error: self.best.0,
            min_error_step: self.best.1,
            steps,
            violations: self.violations,
            min_clearance: self.min_clearance,
            infeasible_steps,
            elapsed_ms,
            qp_solves,
        }
    }
}
