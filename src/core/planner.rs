//! One control step: Algorithm 1 (lines 3–4 of Algorithm 2) then the MPC (lines 4–5).

use std::time::Instant;

use nalgebra::DVector;

use super::config::{Linearization, PlannerConfig, Walls};
use super::conic::SolveOutcome;
use super::error_bound::{estimate, ErrorBoundInput};
use super::mpc::{Mpc, QpResult, QpSettings, StepData, StepModel};
use super::unicycle::{discretize, State};
use super::zonotope::Zonotope;

/// Wall-clock split of one step (µs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTiming {
    pub error_estimation_us: f64,
    pub solve_us: f64,
    pub total_us: f64,
}

/// One planned step: the QP result plus the operating point used and timings.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanStep {
    pub qp: QpResult,
    /// x* used for this step.
    pub x_op: State,
    pub timing: StepTiming,
}

impl PlanStep {
    pub fn outcome(&self) -> SolveOutcome {
        self.qp.outcome
    }
}

/// A planner for one horizon, wall set and configuration: owns the reusable MPC solver.
pub struct Planner {
    config: PlannerConfig,
    reference: [f64; 2],
    mpc: Mpc,
}

impl Planner {
    pub fn new(
        config: PlannerConfig,
        reference: [f64; 2],
        walls: Walls,
        settings: QpSettings,
    ) -> Self {
        let mpc = Mpc::new(
            config.horizon,
            walls,
            config.weights,
            config.input_limits,
            settings,
        );
        Self {
            config,
            reference,
            mpc,
        }
    }

    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// The operating point x* for a step from `state`: the centre (`current`), or the
    /// configured/initial point (`fixed`).
    pub fn operating_state(&self, state: &Zonotope, fixed: Option<&State>) -> State {
        let c = state.center();
        let centre = State::new(c[0], c[1], c[2]);
        match self.config.linearization {
            Linearization::Current => centre,
            Linearization::Fixed => fixed
                .copied()
                .or(self.config.operating_state)
                .unwrap_or(centre),
        }
    }

    /// Algorithm 1 and the MPC for the set X_k = `state` linearised about `x_op`.
    pub fn plan(&mut self, state: &Zonotope, x_op: &State) -> PlanStep {
        let started = Instant::now();
        let cfg = &self.config;
        let u_op = cfg.operating_input;
        let model = discretize(x_op, &u_op, cfg.step);
        // T_k = X_k − x* (5.63)/(5.68).
        let delta_set = state.translate(&-DVector::from_column_slice(x_op.as_slice()));
        let input = ErrorBoundInput {
            delta_set: &delta_set,
            x_op,
            u_op: &u_op,
            limits: cfg.input_limits,
            model: &model,
            step: cfg.step,
            horizon: cfg.horizon,
            mode: cfg.error_bound,
        };
        let model_error = estimate(&input);
        let error_estimation_us = started.elapsed().as_secs_f64() * 1e6;
        let models = vec![StepModel::constant(&model, cfg.error_bound.keeps_drift()); cfg.horizon];
        let step = StepData {
            state,
            x_op,
            u_op: &u_op,
            models: &models,
            model_error: &model_error,
            input_bounds: None,
        };
        let solve_started = Instant::now();
        let qp = self.mpc.solve(&step, self.reference);
        let solve_us = solve_started.elapsed().as_secs_f64() * 1e6;
        PlanStep {
            qp,
            x_op: *x_op,
            timing: StepTiming {
                error_estimation_us,
                solve_us,
                total_us: started.elapsed().as_secs_f64() * 1e6,
            },
        }
    }
}
