//! One control step: Algorithm 1 (lines 3–4 of Algorithm 2) then the MPC (lines 4–5).

use std::time::Instant;

use nalgebra::DVector;

use super::config::{ErrorBoundMode, Linearization, PlannerConfig, QpSolverKind, Reference, Walls};
use super::conic::SolveOutcome;
use super::error_bound::{estimate, ErrorBoundInput};
use super::geometry::Point;
use super::mpc::{Mpc, QpResult, QpSettings, StepData, StepModel};
use super::tight::{
    boxes, fit_warm_start, linearise, Linearisation, FIRST_SCHEDULE, WARM_SCHEDULE,
};
use super::unicycle::{discretize, flow, Input, State};
use super::world::{Obstacle, World};
use super::zonotope::Zonotope;

/// Wall-clock split of one step (µs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTiming {
    pub error_estimation_us: f64,
    pub solve_us: f64,
    pub total_us: f64,
}

/// Which rule produced a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanRule {
    /// One QP with Algorithm 1's bounds (`sound` or `thesis` mode).
    Direct,
    /// An accepted trust-region iterate of the `tight` mode.
    Tight,
    /// `tight` found no feasible iterate; the `sound` plan was used.
    SoundFallback,
    /// No feasible plan.
    None,
}

impl PlanRule {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Direct => "direct",
            Self::Tight => "tight",
            Self::SoundFallback => "sound_fallback",
            Self::None => "none",
        }
    }
}

/// QPs solved, by the solver that produced each outcome: what the service counts per solver
/// (a step's accepted QP alone would miss the trust-region iterates).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct QpCounts {
    pub clarabel: u64,
    pub active_set: u64,
    pub riccati: u64,
    /// Active-set solves that reported a numerical failure and were solved by Clarabel
    /// instead (so also counted in `clarabel`).
    pub fallbacks: u64,
    /// Clarabel solves whose polish was refused (Clarabel's own point returned).
    pub polish_refused: u64,
}

impl QpCounts {
    /// Counts one QP.
    pub fn record(&mut self, qp: &QpResult) {
        match qp.solver {
            QpSolverKind::ActiveSet => self.active_set += 1,
            QpSolverKind::Riccati => self.riccati += 1,
            // `Auto` never names a result (Mpc resolves it); count it where it would run.
            QpSolverKind::Clarabel | QpSolverKind::Auto => self.clarabel += 1,
        }
        self.fallbacks += u64::from(qp.fell_back);
        self.polish_refused += u64::from(qp.polish_refused);
    }

    /// Every QP counted (a fallback is one QP, counted under `clarabel`).
    pub fn total(&self) -> u64 {
        self.clarabel + self.active_set + self.riccati
    }

    pub fn add(&mut self, other: &QpCounts) {
        self.clarabel += other.clarabel;
        self.active_set += other.active_set;
        self.riccati += other.riccati;
        self.fallbacks += other.fallbacks;
        self.polish_refused += other.polish_refused;
    }

    /// The QPs solved by `kind` (0 for `Auto`).
    pub fn by(&self, kind: QpSolverKind) -> u64 {
        match kind {
            QpSolverKind::Clarabel => self.clarabel,
            QpSolverKind::ActiveSet => self.active_set,
            QpSolverKind::Riccati => self.riccati,
            QpSolverKind::Auto => 0,
        }
    }
}

/// `PlanStep::qp_solves` of the QPs `counts` has counted.
fn solves(counts: &QpCounts) -> u32 {
    u32::try_from(counts.total()).unwrap_or(u32::MAX)
}

/// One planned step: the QP result plus the operating point used and timings.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanStep {
    /// The accepted QP (or the `sound` fallback's when no `tight` iterate was feasible).
    pub qp: QpResult,
    /// x* used for this step.
    pub x_op: State,
    pub timing: StepTiming,
    pub rule: PlanRule,
    /// QPs solved for this step (trust-region iterations and fallback included).
    pub qp_solves: u32,
    /// Interior-point iterations over all of them.
    pub total_iterations: u32,
    /// The same QPs by solver, with the fallbacks among them.
    pub qp_counts: QpCounts,
    /// The trust-region fraction f of the accepted `tight` plan.
    pub trust_region: Option<f64>,
    /// The `tight` mode's trust-region iterates, in the order they were solved (`None` in
    /// the `sound` and `thesis` modes). Not part of any reply: it is what a caller needs to
    /// check a `tight` plan against the bounds it was accepted under.
    pub tight: Option<TightTrace>,
}

/// One trust-region iterate of a `tight` step, feasible or not.
#[derive(Debug, Clone, PartialEq)]
pub struct TightIterate {
    /// The trust-region fraction f.
    pub fraction: f64,
    /// ū_j: the nominal plan the iterate was linearised about (absolute inputs).
    pub nominal: Vec<Input>,
    /// U_j = [ū_j − f·du_max, ū_j + f·du_max] ∩ (u* + U), absolute inputs (`tight::boxes`).
    pub abs_boxes: Vec<(Input, Input)>,
    /// The models A_j, B_j, c_j, the remainder bounds L_j and the θ ranges Θ_j the
    /// iterate's QP was given (`tight::linearise`).
    pub linearisation: Linearisation,
    /// Whether its QP was solved to optimality (then its plan became the next nominal).
    pub feasible: bool,
}

/// Every trust-region iterate of one `tight` step and which of them was accepted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TightTrace {
    pub iterates: Vec<TightIterate>,
    /// Index into `iterates` of the accepted iterate, whose QP is `PlanStep::qp` (the last
    /// feasible one); `None` when none was feasible and the `sound` fallback was used.
    pub accepted: Option<usize>,
}

impl TightTrace {
    /// The accepted iterate, if any.
    pub fn accepted(&self) -> Option<&TightIterate> {
        self.accepted.map(|i| &self.iterates[i])
    }
}

impl PlanStep {
    pub fn outcome(&self) -> SolveOutcome {
        self.qp.outcome
    }
}

/// One planning problem as a client states it (`POST /v1/plan`): the state set and its
/// time, the target, the world, the configuration and the previous plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanInput {
    pub state: Zonotope,
    pub reference: Reference,
    pub walls: Walls,
    pub obstacles: Vec<Obstacle>,
    /// The time of `state` (s).
    pub time: f64,
    pub config: PlannerConfig,
    /// The previous plan's inputs, for `tight` and for the obstacle half-planes (fitted to
    /// the horizon).
    pub warm_start: Option<Vec<Input>>,
}

impl PlanInput {
    /// The walls and the obstacles.
    pub fn world(&self) -> World {
        World::new(self.walls, self.obstacles.clone())
    }

    /// One control step for this problem, linearised about the centre or the configured
    /// point as the configuration says.
    pub fn plan(&self, settings: QpSettings) -> PlanStep {
        let mut planner = Planner::new(
            self.config.clone(),
            self.reference.clone(),
            self.world(),
            settings,
        );
        planner.set_warm_start(self.warm_start.clone());
        planner.set_time(self.time);
        let x_op = planner.operating_state(&self.state, None);
        planner.plan(&self.state, &x_op)
    }
}

/// A planner for one horizon, world and configuration: owns the reusable MPC solver.
pub struct Planner {
    config: PlannerConfig,
    reference: Reference,
    mpc: Mpc,
    /// The nominal plan for the next step (absolute inputs): where `tight` linearises, and
    /// in every mode where the obstacle half-planes expect the sets to be.
    warm_start: Option<Vec<Input>>,
    /// The time of the next step's X_k (s).
    time: f64,
    has_obstacles: bool,
}

impl Planner {
    pub fn new(
        config: PlannerConfig,
        reference: impl Into<Reference>,
        world: impl Into<World>,
        settings: QpSettings,
    ) -> Self {
        let world = world.into();
        let mpc = Mpc::new(
            config.horizon,
            &world,
            config.weights,
            config.input_limits,
            settings,
        )
        .with_solver(config.qp_solver);
        Self {
            config,
            reference: reference.into(),
            mpc,
            warm_start: None,
            time: 0.0,
            has_obstacles: !world.obstacles.is_empty(),
        }
    }

    /// The target of the next steps (a session following a path moves it).
    pub fn set_reference(&mut self, reference: impl Into<Reference>) {
        self.reference = reference.into();
    }

    /// The time of the next step's X_k (s): where moving obstacles are.
    pub fn set_time(&mut self, time: f64) {
        self.time = time;
    }

    /// The centres' positions along `nominal` from x_k under the exact flow (4.1), j = 0..N:
    /// what the obstacle half-planes face. Empty without obstacles (nothing uses them).
    fn expected_centres(&self, x_k: &State, nominal: Option<&[Input]>) -> Vec<Point> {
        if !self.has_obstacles {
            return Vec::new();
        }
        let cfg = &self.config;
        let mut x = *x_k;
        let mut out = Vec::with_capacity(cfg.horizon + 1);
        out.push([x[0], x[1]]);
        for j in 0..cfg.horizon {
            let u = nominal
                .and_then(|n| n.get(j))
                .copied()
                .unwrap_or(cfg.operating_input);
            x = flow(&x, &u, cfg.step);
            out.push([x[0], x[1]]);
        }
        out
    }

    /// Sets the nominal plan the next `tight` step starts from (a caller stepping its own
    /// loop passes the previous plan; `None` starts from u* with the first-step schedule).
    pub fn set_warm_start(&mut self, warm: Option<Vec<Input>>) {
        self.warm_start =
            warm.map(|w| fit_warm_start(&w, self.config.horizon, &self.config.operating_input));
    }

    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// The solver this planner's QPs go to (`config.qp_solver` with `Auto` resolved).
    pub fn solver_kind(&self) -> QpSolverKind {
        self.mpc.solver_kind()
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

    /// One control step for the set X_k = `state` linearised about `x_op`, in the
    /// configured error-bound mode.
    pub fn plan(&mut self, state: &Zonotope, x_op: &State) -> PlanStep {
        match self.config.error_bound {
            ErrorBoundMode::Tight => self.plan_tight(state, x_op),
            mode @ (ErrorBoundMode::Sound | ErrorBoundMode::Thesis) => {
                let nominal = self.warm_start.take();
                self.plan_direct(state, x_op, mode, nominal.as_deref())
            }
        }
    }

    /// Algorithm 1 and the MPC (one QP); `nominal` is where the obstacle half-planes expect
    /// the plan to go (u* when `None`).
    fn plan_direct(
        &mut self,
        state: &Zonotope,
        x_op: &State,
        mode: ErrorBoundMode,
        nominal: Option<&[Input]>,
    ) -> PlanStep {
        let started = Instant::now();
        let c = state.center();
        let expected = self.expected_centres(&State::new(c[0], c[1], c[2]), nominal);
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
            mode,
        };
        let mut model_error = estimate(&input);
        if cfg.zero_model_error {
            model_error.fill(State::zeros());
        }
        let error_estimation_us = started.elapsed().as_secs_f64() * 1e6;
        let models = vec![StepModel::constant(&model, mode.keeps_drift()); cfg.horizon];
        let step = StepData {
            state,
            x_op,
            u_op: &u_op,
            models: &models,
            model_error: &model_error,
            input_bounds: None,
            time: self.time,
            step: cfg.step,
            expected: self.has_obstacles.then_some(expected.as_slice()),
        };
        let solve_started = Instant::now();
        let qp = self.mpc.solve(&step, &self.reference);
        let solve_us = solve_started.elapsed().as_secs_f64() * 1e6;
        let rule = if qp.outcome == SolveOutcome::Optimal {
            PlanRule::Direct
        } else {
            PlanRule::None
        };
        let mut qp_counts = QpCounts::default();
        qp_counts.record(&qp);
        PlanStep {
            total_iterations: qp.iterations,
            qp_counts,
            qp,
            x_op: *x_op,
            timing: StepTiming {
                error_estimation_us,
                solve_us,
                total_us: started.elapsed().as_secs_f64() * 1e6,
            },
            rule,
            qp_solves: 1,
            trust_region: None,
            tight: None,
        }
    }

    /// "One control step" of docs/error-bounds.md: trust-region iterations along the nominal
    /// plan, each accepted when feasible; else the `sound` plan; else no plan.
    fn plan_tight(&mut self, state: &Zonotope, x_op: &State) -> PlanStep {
        let started = Instant::now();
        let cfg = self.config.clone();
        let u_op = cfg.operating_input;
        let c = state.center();
        let x_k = State::new(c[0], c[1], c[2]);
        let theta_radius: f64 = state.generators().row(2).iter().map(|g| g.abs()).sum();
        let (mut nominal, schedule): (Vec<Input>, &[f64]) = match self.warm_start.take() {
            Some(w) => (w, &WARM_SCHEDULE),
            None => (vec![u_op; cfg.horizon], &FIRST_SCHEDULE),
        };
        let (mut estimation_us, mut solve_us) = (0.0, 0.0);
        let mut iterations = 0;
        let mut qp_counts = QpCounts::default();
        let mut accepted: Option<(QpResult, f64)> = None;
        let mut trace = TightTrace::default();
        for &fraction in schedule {
            let t0 = Instant::now();
            let abs_boxes = boxes(&nominal, &u_op, &cfg.input_limits, fraction);
            let mut lin = linearise(
                &x_k,
                theta_radius,
                x_op,
                &u_op,
                &nominal,
                &abs_boxes,
                cfg.step,
            );
            if cfg.zero_model_error {
                lin.model_error.fill(State::zeros());
            }
            let expected = self.expected_centres(&x_k, Some(&nominal));
            estimation_us += t0.elapsed().as_secs_f64() * 1e6;
            let step = StepData {
                state,
                x_op,
                u_op: &u_op,
                models: &lin.models,
                model_error: &lin.model_error,
                input_bounds: Some(&lin.boxes),
                time: self.time,
                step: cfg.step,
                expected: self.has_obstacles.then_some(expected.as_slice()),
            };
            let t1 = Instant::now();
            let qp = self.mpc.solve(&step, &self.reference);
            solve_us += t1.elapsed().as_secs_f64() * 1e6;
            iterations += qp.iterations;
            qp_counts.record(&qp);
            let feasible = qp.outcome == SolveOutcome::Optimal && qp.controls.is_some();
            trace.iterates.push(TightIterate {
                fraction,
                nominal: nominal.clone(),
                abs_boxes,
                linearisation: lin,
                feasible,
            });
            // An infeasible iterate keeps the last certified plan and nominal.
            if let (Some(controls), SolveOutcome::Optimal) = (&qp.controls, qp.outcome) {
                nominal.clone_from(controls);
                accepted = Some((qp, fraction));
                trace.accepted = Some(trace.iterates.len() - 1);
            }
        }
        let timing = |estimation_us: f64, solve_us: f64| StepTiming {
            error_estimation_us: estimation_us,
            solve_us,
            total_us: started.elapsed().as_secs_f64() * 1e6,
        };
        if let Some((qp, fraction)) = accepted {
            return PlanStep {
                qp,
                x_op: *x_op,
                timing: timing(estimation_us, solve_us),
                rule: PlanRule::Tight,
                qp_solves: solves(&qp_counts),
                total_iterations: iterations,
                qp_counts,
                trust_region: Some(fraction),
                tight: Some(trace),
            };
        }
        let fallback = self.plan_direct(state, x_op, ErrorBoundMode::Sound, Some(&nominal));
        let rule = if fallback.rule == PlanRule::Direct {
            PlanRule::SoundFallback
        } else {
            PlanRule::None
        };
        PlanStep {
            timing: timing(
                estimation_us + fallback.timing.error_estimation_us,
                solve_us + fallback.timing.solve_us,
            ),
            rule,
            qp_solves: solves(&qp_counts) + fallback.qp_solves,
            total_iterations: iterations + fallback.total_iterations,
            qp_counts: {
                qp_counts.add(&fallback.qp_counts);
                qp_counts
            },
            trust_region: None,
            tight: Some(trace),
            ..fallback
        }
    }
}
