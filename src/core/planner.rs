//! One control step: Algorithm 1 (lines 3–4 of Algorithm 2) then the MPC (lines 4–5).

use std::cell::RefCell;
use std::time::Instant;

use nalgebra::DVector;

use super::config::{
    ErrorBoundMode, Linearization, PassiveSafety, PlannerConfig, QpSolverKind, Reference, Walls,
};
use super::conic::SolveOutcome;
use super::error_bound::{estimate, ErrorBoundInput};
use super::fail_safe::{Flows, Rooms};
use super::geometry::Point;
use super::mpc::{InputBox, Mpc, QpResult, QpSettings, StepData, StepModel};
use super::steering;
use super::tight::{
    boxes, covers, delta_boxes, enlarge, fit_warm_start, hull_boxes, linearise,
    presses_trust_region, Linearisation, ACTIVE_TOL, FIRST_SCHEDULE, GUESS_BOX_FRACTION, GUESS_QPS,
    GUESS_SEED_FRACTION, REFINE_GUESS_RATIO, REFINE_SCHEDULE, WARM_SCHEDULE,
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
    /// The fallbacks among them whose failed solver was the Riccati method (the rest were
    /// the active-set method's).
    pub riccati_fallbacks: u64,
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
        self.fallbacks += u64::from(qp.fell_back.is_some());
        self.riccati_fallbacks += u64::from(qp.fell_back == Some(QpSolverKind::Riccati));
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
        self.riccati_fallbacks += other.riccati_fallbacks;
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
    /// The trust-region fraction f of the accepted `tight` plan (`None` when guess and
    /// check accepted it).
    pub trust_region: Option<f64>,
    /// The `tight` mode's trust-region iterates, in the order they were solved (`None` in
    /// the `sound` and `thesis` modes). Not part of any reply: it is what a caller needs to
    /// check a `tight` plan against the bounds it was accepted under.
    pub tight: Option<TightTrace>,
    /// The passive-safety constraint the plan was made under (echoed in replies).
    pub passive_safety: Option<PassiveSafety>,
    /// An Ackermann vehicle's steering angle δ_j of each planned input (`None` for a
    /// unicycle or without a plan): the second input of its model (docs/ackermann.md).
    pub steering: Option<Vec<f64>>,
}

/// How a `tight` iterate's boxes and bounds were chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum IterateKind {
    /// The trust region of fraction f: U_j = [ū_j − f·du_max, ū_j + f·du_max] ∩ (u* + U)
    /// (`tight::boxes`), L_j the sound bound over them.
    TrustRegion(f64),
    /// Guess and check: L_j guessed, the QP held to the trust region of
    /// `tight::GUESS_BOX_FRACTION`; U_j = hull(ū_j, u_j) of the plan it returned
    /// (`tight::hull_boxes`, the QP's boxes when it returned none) and `needed` the sound
    /// bound over them (`tight::linearise`), which the guess must cover.
    Guess {
        box_fraction: f64,
        needed: Vec<State>,
    },
}

/// One iterate of a `tight` step, certified or not.
#[derive(Debug, Clone, PartialEq)]
pub struct TightIterate {
    pub kind: IterateKind,
    /// ū_j: the nominal plan the iterate was linearised about (absolute inputs).
    pub nominal: Vec<Input>,
    /// U_j: the absolute input boxes its bounds hold over.
    pub abs_boxes: Vec<(Input, Input)>,
    /// The models A_j, B_j, c_j, the bounds L_j the iterate's QP was given (the guess, for
    /// a guess), and the θ ranges Θ_j over the boxes U_j.
    pub linearisation: Linearisation,
    /// Whether its plan is certified: its QP was solved to optimality and, for a guess,
    /// the guess covers `needed` (then its plan became the next nominal).
    pub certified: bool,
    /// Certified, and no smaller bound or trust region can change its plan (no wall or
    /// obstacle row active, no input on a face of its trust region): refinement stops here.
    pub settled: bool,
}

impl TightIterate {
    /// The trust-region fraction, `None` for a guess.
    pub fn fraction(&self) -> Option<f64> {
        match self.kind {
            IterateKind::TrustRegion(f) => Some(f),
            IterateKind::Guess { .. } => None,
        }
    }
}

/// Every iterate of one `tight` step and which of them was accepted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TightTrace {
    pub iterates: Vec<TightIterate>,
    /// Index into `iterates` of the accepted iterate, whose QP is `PlanStep::qp` (the last
    /// certified one); `None` when none was and the `sound` fallback was used.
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
    /// The last applied input, for the acceleration limits of the first input.
    pub previous_input: Option<Input>,
}

impl PlanInput {
    /// The walls and the obstacles.
    pub fn world(&self) -> World {
        World::new(self.walls, self.obstacles.clone()).with_footprint(self.config.footprint.clone())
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
        planner.set_previous_input(self.previous_input);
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
            config.input_set(),
            settings,
        )
        .with_swept(config.swept_rows())
        .with_passive(
            config.passive_safety.clone(),
            config.step,
            config.operating_input,
        )
        .with_acceleration(
            config.acceleration_limits,
            config.step,
            config.operating_input,
        )
        .with_steering(config.model.curvature_limit())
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

    /// The last applied input, which the next plan's first input is limited against
    /// (acceleration limits; `None`: free).
    pub fn set_previous_input(&mut self, previous: Option<Input>) {
        self.mpc.set_previous_input(previous);
    }

    /// The direction of each step of an Ackermann vehicle's plan from X_k = `state`
    /// ([`steering::directions`]): U's, else the nominal's, else the reference's side.
    fn set_directions(&mut self, state: &Zonotope) {
        let cfg = &self.config;
        let u = cfg.input_set();
        let v = (
            cfg.operating_input[0] + u.lo[0],
            cfg.operating_input[0] + u.hi[0],
        );
        let c = state.center();
        let (sin, cos) = c[2].sin_cos();
        let reference = &self.reference;
        let ahead = |j: usize| {
            let r = reference.at(j);
            (r[0] - c[0]) * cos + (r[1] - c[1]) * sin
        };
        let directions = steering::directions(v, self.warm_start.as_deref(), ahead, cfg.horizon);
        self.mpc.set_directions(&directions);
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
        let model = self.config.model;
        if model.curvature_limit().is_some() {
            self.set_directions(state);
        }
        let mut step = match self.config.error_bound {
            ErrorBoundMode::Tight => self.plan_tight(state, x_op),
            mode @ (ErrorBoundMode::Sound | ErrorBoundMode::Thesis) => {
                let nominal = self.warm_start.take();
                self.plan_direct(state, x_op, mode, nominal.as_deref())
            }
        };
        step.steering = step
            .qp
            .controls
            .as_ref()
            .and_then(|c| c.iter().map(|u| model.steering(u)).collect());
        step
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
            limits: cfg.input_set(),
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
            passive_bounds: None,
            passive_rooms: None,
            passive_flows: None,
            time: self.time,
            step: cfg.step,
            expected: self.has_obstacles.then_some(expected.as_slice()),
            nominal,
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
            steering: None,
            passive_safety: self.config.passive_safety.clone(),
        }
    }

    /// "One control step" of docs/error-bounds.md: without a warm start the first-step
    /// trust-region schedule, then guess and check about the last certified plan (about
    /// the warm start, with one), then the small trust region about an accepted guess
    /// (the warm schedule when no guess was accepted); else the `sound` plan; else none.
    fn plan_tight(&mut self, state: &Zonotope, x_op: &State) -> PlanStep {
        let started = Instant::now();
        let c = state.center();
        let step = TightStep {
            state,
            x_op,
            x_k: State::new(c[0], c[1], c[2]),
            theta_radius: state.generators().row(2).iter().map(|g| g.abs()).sum(),
            rooms: self.mpc.layout().passive_rooms(state, self.time),
            flows: self.config.passive_safety.is_some().then(RefCell::default),
        };
        let mut run = TightRun::default();
        let warm = self.warm_start.take();
        let warm_started = warm.is_some();
        let mut nominal =
            warm.unwrap_or_else(|| vec![self.config.operating_input; self.config.horizon]);
        if !warm_started {
            self.trust_region(&step, &mut nominal, &FIRST_SCHEDULE, &mut run);
        }
        if warm_started || run.accepted.is_some() {
            if self.guess_and_check(&step, &mut nominal, &mut run) {
                self.refine(&step, &mut nominal, &mut run);
            } else if warm_started {
                self.trust_region(&step, &mut nominal, &WARM_SCHEDULE, &mut run);
            }
        }
        let timing = |estimation_us: f64, solve_us: f64| StepTiming {
            error_estimation_us: estimation_us,
            solve_us,
            total_us: started.elapsed().as_secs_f64() * 1e6,
        };
        if let Some((qp, trust_region)) = run.accepted {
            return PlanStep {
                qp,
                x_op: *x_op,
                timing: timing(run.estimation_us, run.solve_us),
                rule: PlanRule::Tight,
                qp_solves: solves(&run.qp_counts),
                total_iterations: run.iterations,
                qp_counts: run.qp_counts,
                trust_region,
                tight: Some(run.trace),
                passive_safety: self.config.passive_safety.clone(),
                steering: None,
            };
        }
        let fallback = self.plan_direct(state, x_op, ErrorBoundMode::Sound, Some(&nominal));
        let rule = if fallback.rule == PlanRule::Direct {
            PlanRule::SoundFallback
        } else {
            PlanRule::None
        };
        let mut qp_counts = run.qp_counts;
        qp_counts.add(&fallback.qp_counts);
        PlanStep {
            timing: timing(
                run.estimation_us + fallback.timing.error_estimation_us,
                run.solve_us + fallback.timing.solve_us,
            ),
            rule,
            qp_solves: solves(&qp_counts),
            total_iterations: run.iterations + fallback.total_iterations,
            qp_counts,
            trust_region: None,
            tight: Some(run.trace),
            ..fallback
        }
    }

    /// Trust-region iterates of the fractions in `schedule` about `nominal`; each certified
    /// one (an optimal QP) is accepted and becomes the nominal, an infeasible one keeps the
    /// last certified plan and nominal.
    fn trust_region(
        &mut self,
        step: &TightStep<'_>,
        nominal: &mut Vec<Input>,
        schedule: &[f64],
        run: &mut TightRun,
    ) {
        for &fraction in schedule {
            let t0 = Instant::now();
            let abs_boxes = boxes(
                nominal,
                &self.config.operating_input,
                &self.config.input_set(),
                fraction,
            );
            let mut lin = self.linearise(step, nominal, &abs_boxes);
            if self.config.zero_model_error {
                lin.model_error.fill(State::zeros());
            }
            run.estimation_us += t0.elapsed().as_secs_f64() * 1e6;
            let qp = self.tight_qp(step, nominal, &lin, &lin.model_error, None, run);
            let controls = optimal_controls(&qp);
            run.trace.iterates.push(TightIterate {
                kind: IterateKind::TrustRegion(fraction),
                nominal: nominal.clone(),
                settled: controls
                    .as_ref()
                    .is_some_and(|c| self.settled(&qp, c, &abs_boxes)),
                abs_boxes,
                linearisation: lin,
                certified: controls.is_some(),
            });
            if let Some(controls) = controls {
                *nominal = controls;
                run.accept(qp, Some(fraction));
            }
        }
    }

    /// Guess and check about `nominal` (docs/error-bounds.md, "Guess and check"): solve
    /// with guessed bounds in the trust region of `GUESS_BOX_FRACTION`, accept when the
    /// guess covers the sound bound over the inputs the plan uses, else enlarge the guess;
    /// at most `GUESS_QPS` QPs. True when a plan was accepted (it is then the nominal).
    fn guess_and_check(
        &mut self,
        step: &TightStep<'_>,
        nominal: &mut Vec<Input>,
        run: &mut TightRun,
    ) -> bool {
        let mut guess = self.seed_guess(step, nominal, GUESS_SEED_FRACTION);
        let mut passive = GUESS_SEED_FRACTION;
        for _ in 0..GUESS_QPS {
            let held = (GUESS_BOX_FRACTION, passive);
            match self.guess_iterate(step, nominal, held, &guess, true, run) {
                Guessed::Covered => return true,
                Guessed::Missed(needed, passive_missed) => {
                    if !covers(&guess, &needed) {
                        guess = enlarge(&guess, &needed);
                    }
                    if passive_missed {
                        passive = GUESS_BOX_FRACTION;
                    }
                }
                // Infeasible with these bounds: larger ones will not help.
                Guessed::Infeasible => return false,
            }
        }
        false
    }

    /// Refinement about an accepted plan: per fraction f of `REFINE_SCHEDULE`, a guess held
    /// to the trust region f, its bounds guessed over the boxes f·`REFINE_GUESS_RATIO`; when
    /// that guess misses, the trust-region iterate f (certified by construction).
    fn refine(&mut self, step: &TightStep<'_>, nominal: &mut Vec<Input>, run: &mut TightRun) {
        for &fraction in &REFINE_SCHEDULE {
            if run.trace.accepted().is_some_and(|it| it.settled) {
                return;
            }
            let seed = fraction * REFINE_GUESS_RATIO;
            let guess = self.seed_guess(step, nominal, seed);
            let held = (fraction, seed);
            if self.guess_iterate(step, nominal, held, &guess, false, run) != Guessed::Covered {
                self.trust_region(step, nominal, &[fraction], run);
            }
        }
    }

    /// A first guess along `nominal`: the sound bound over boxes of `fraction`, enlarged
    /// (zero for the L = 0 floor).
    fn seed_guess(&self, step: &TightStep<'_>, nominal: &[Input], fraction: f64) -> Vec<State> {
        let (u_op, limits) = (self.config.operating_input, self.config.input_set());
        let seed = boxes(nominal, &u_op, &limits, fraction);
        let seed = self.linearise(step, nominal, &seed).model_error;
        if self.config.zero_model_error {
            vec![State::zeros(); seed.len()]
        } else {
            enlarge(&seed, &seed)
        }
    }

    /// One guess: the QP along `nominal` with the bounds `guess`, held to the trust region
    /// `box_fraction`, its passive-safety continuations bounded over the boxes of
    /// `passive_fraction` (no larger), and its check; a covered plan is accepted and becomes
    /// the nominal. `why_missed`: whether a miss must say if the passive rows failed too
    /// (a guess that enlarges on a miss needs it; a refinement falls back to its trust
    /// region either way, so its check stops at the first failure).
    fn guess_iterate(
        &mut self,
        step: &TightStep<'_>,
        nominal: &mut Vec<Input>,
        (box_fraction, passive_fraction): (f64, f64),
        guess: &[State],
        why_missed: bool,
        run: &mut TightRun,
    ) -> Guessed {
        let t0 = Instant::now();
        let (u_op, limits) = (self.config.operating_input, self.config.input_set());
        let qp_boxes = boxes(nominal, &u_op, &limits, box_fraction);
        let lin = self.linearise(step, nominal, &qp_boxes);
        // Guessed like the model error (docs/error-bounds.md, "Passive safety", "Guess and
        // check"): over the whole trust region the continuations' remainders would hold the
        // plan back from where the refinement takes it.
        let passive = self
            .config
            .passive_safety
            .is_some()
            .then(|| delta_boxes(&boxes(nominal, &u_op, &limits, passive_fraction), &u_op));
        run.estimation_us += t0.elapsed().as_secs_f64() * 1e6;
        let qp = self.tight_qp(step, nominal, &lin, guess, passive.as_deref(), run);
        let Some(controls) = optimal_controls(&qp) else {
            run.trace.iterates.push(TightIterate {
                kind: IterateKind::Guess {
                    box_fraction,
                    needed: lin.model_error.clone(),
                },
                nominal: nominal.clone(),
                abs_boxes: qp_boxes,
                linearisation: Linearisation {
                    model_error: guess.to_vec(),
                    ..lin
                },
                certified: false,
                settled: false,
            });
            return Guessed::Infeasible;
        };
        let t1 = Instant::now();
        let used = hull_boxes(nominal, &controls);
        let check = self.linearise(step, nominal, &used);
        let needed = check.model_error.clone();
        let bounded = self.config.zero_model_error || covers(guess, &needed);
        let passive_held = !(bounded || why_missed)
            || passive.as_deref().is_none_or(|bounded_over| {
                // The QP's rows hold for every plan inside the boxes they were bounded over (the
                // nominal is inside them too); a plan that left them is checked against the
                // rows bounded over the boxes it spans, sound for it whatever the QP used.
                bounded_over
                    .iter()
                    .zip(&check.boxes)
                    .all(|(b, used)| b.contains(used))
                    || {
                        let data = step_data(&self.config, self.time, step, nominal, &lin, guess);
                        let room = self
                            .mpc
                            .layout()
                            .passive_slack_over(&data, &check.boxes, &qp);
                        room >= qp.passive_slack.min(0.0) - PASSIVE_CHECK_TOL
                    }
            });
        run.estimation_us += t1.elapsed().as_secs_f64() * 1e6;
        let covered = bounded && passive_held;
        let settled = covered && self.settled(&qp, &controls, &qp_boxes);
        run.trace.iterates.push(TightIterate {
            kind: IterateKind::Guess {
                box_fraction,
                needed: needed.clone(),
            },
            nominal: nominal.clone(),
            abs_boxes: used,
            linearisation: Linearisation {
                model_error: guess.to_vec(),
                ..check
            },
            certified: covered,
            settled,
        });
        if covered {
            *nominal = controls;
            run.accept(qp, None);
            Guessed::Covered
        } else {
            Guessed::Missed(needed, !passive_held)
        }
    }

    /// Whether no smaller bound or trust region can change the plan of `qp`: no wall or
    /// obstacle row is active and no input presses its trust region (a QP whose tightened
    /// rows are all slack keeps its optimum when they are tightened less).
    fn settled(&self, qp: &QpResult, controls: &[Input], qp_boxes: &[(Input, Input)]) -> bool {
        let cfg = &self.config;
        self.mpc.layout().least_row_slack(qp).min(qp.passive_slack) > ACTIVE_TOL
            && !presses_trust_region(
                controls,
                qp_boxes,
                &cfg.operating_input,
                &cfg.input_set(),
                ACTIVE_TOL,
            )
    }

    /// `tight::linearise` along `nominal` from this step's X_k over `abs_boxes`.
    fn linearise(
        &self,
        step: &TightStep<'_>,
        nominal: &[Input],
        abs_boxes: &[(Input, Input)],
    ) -> Linearisation {
        linearise(
            &step.x_k,
            step.theta_radius,
            step.x_op,
            &self.config.operating_input,
            nominal,
            abs_boxes,
            self.config.step,
        )
    }

    /// One `tight` QP: the models and input boxes of `lin`, the bounds `model_error`, the
    /// passive-safety continuations over `passive` (`None`: the input boxes).
    fn tight_qp(
        &mut self,
        step: &TightStep<'_>,
        nominal: &[Input],
        lin: &Linearisation,
        model_error: &[State],
        passive: Option<&[InputBox]>,
        run: &mut TightRun,
    ) -> QpResult {
        // The expected centres (empty without obstacles) count as QP set-up.
        let t1 = Instant::now();
        let qp = {
            let expected = self.expected_centres(&step.x_k, Some(nominal));
            let data = StepData {
                passive_bounds: passive,
                expected: self.has_obstacles.then_some(expected.as_slice()),
                ..step_data(&self.config, self.time, step, nominal, lin, model_error)
            };
            self.mpc.solve(&data, &self.reference)
        };
        run.solve_us += t1.elapsed().as_secs_f64() * 1e6;
        run.iterations += qp.iterations;
        run.qp_counts.record(&qp);
        qp
    }
}

/// The QP data of a `tight` iterate at `time`: the models and input boxes of `lin`, the
/// bounds `model_error` (no expected centres).
fn step_data<'a>(
    config: &'a PlannerConfig,
    time: f64,
    step: &'a TightStep<'a>,
    nominal: &'a [Input],
    lin: &'a Linearisation,
    model_error: &'a [State],
) -> StepData<'a> {
    StepData {
        state: step.state,
        x_op: step.x_op,
        u_op: &config.operating_input,
        models: &lin.models,
        model_error,
        input_bounds: Some(&lin.boxes),
        passive_bounds: None,
        passive_rooms: step.rooms.as_ref(),
        passive_flows: step.flows.as_ref(),
        time,
        step: config.step,
        expected: None,
        nominal: Some(nominal),
    }
}

/// How far below the QP's own rows the rows of the check may leave the plan (m): rounding.
const PASSIVE_CHECK_TOL: f64 = 1e-9;

/// The fixed data of one `tight` step.
struct TightStep<'a> {
    state: &'a Zonotope,
    x_op: &'a State,
    /// The centre of X_k.
    x_k: State,
    /// The radius of X_k in θ.
    theta_radius: f64,
    /// What every QP's passive-safety rows of this step share: X_k's rooms, and the flows
    /// of the last nominal tube.
    rooms: Option<Rooms>,
    flows: Option<RefCell<Flows>>,
}

/// What the iterates of one `tight` step have cost and certified so far.
#[derive(Default)]
struct TightRun {
    trace: TightTrace,
    qp_counts: QpCounts,
    iterations: u32,
    estimation_us: f64,
    solve_us: f64,
    /// The last certified QP and its trust-region fraction (`None`: a guess).
    accepted: Option<(QpResult, Option<f64>)>,
}

impl TightRun {
    /// The last iterate pushed is certified: its QP is the step's plan so far.
    fn accept(&mut self, qp: QpResult, fraction: Option<f64>) {
        self.trace.accepted = Some(self.trace.iterates.len() - 1);
        self.accepted = Some((qp, fraction));
    }
}

/// What a guess came to.
#[derive(Debug, PartialEq)]
enum Guessed {
    Covered,
    /// Its plan needs these bounds; and whether its passive-safety rows did not hold over
    /// the boxes it spans.
    Missed(Vec<State>, bool),
    Infeasible,
}

/// The plan of an optimal QP.
fn optimal_controls(qp: &QpResult) -> Option<Vec<Input>> {
    match (&qp.controls, qp.outcome) {
        (Some(c), SolveOutcome::Optimal) => Some(c.clone()),
        _ => None,
    }
}
