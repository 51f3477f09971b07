//! The one domain API both transports call: validation (in [`request`]), limits (in
//! [`validate`]), scenarios, and the planner itself.

pub mod acceleration;
pub mod any_plan;
pub mod any_session;
pub mod any_verify;
pub mod app;
pub mod error;
pub mod figures;
pub mod footprint;
pub mod gate;
pub mod input_bounds;
pub mod model_passive;
pub mod models;
pub mod motion;
pub mod propagate;
pub mod request;
pub mod runner;
pub mod scenarios;
pub mod stream;
pub mod validate;
pub mod verify;
pub mod world;

use std::ops::ControlFlow;
use std::time::Instant;

use crate::api::json::VerifyResponseJson;
use crate::core::conic::SolveOutcome;
use crate::core::continuation::check_continuations;

use crate::core::ccg::CcgError;
use crate::core::mpc::QpSettings;
use crate::core::planner::PlanStep;
use crate::core::propagation::{propagate, Propagation, PropagationError};
use crate::core::session::{run_session, SessionOutcome, SessionStep};
use crate::core::verify::{verify_plan, VerifyError, VerifyReport};

pub use any_session::{AnySessionRequest, StepItem};
pub use app::AppState;
pub use error::ServiceError;
pub use models::ModelPlanRequest;
pub use propagate::PropagateRequest;
pub use request::{PlanRequest, SessionRequest};
pub use verify::{AnyVerifyRequest, VerifyRequest};

/// Stateless planning service: every call builds what it needs from the request.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlannerService {
    settings: QpSettings,
}

impl PlannerService {
    pub fn new(settings: QpSettings) -> Self {
        Self { settings }
    }

    pub fn settings(&self) -> QpSettings {
        self.settings
    }

    /// One MPC step (Algorithm 1 + (4.5)) for the request's state set.
    ///
    /// # Errors
    /// `Internal` if the numbers produced are not finite (never sent to a client).
    pub fn plan(&self, req: &PlanRequest) -> Result<PlanStep, ServiceError> {
        let step = req.plan(self.settings);
        ensure_finite_plan(&step)?;
        Ok(step)
    }

    /// One §5.2 set propagation step (5.20)–(5.32).
    ///
    /// # Errors
    /// `InvalidArgument` for a request the core rejects (e.g. an empty position set);
    /// `Internal` if a conic solve fails or a number is not finite.
    pub fn propagate(&self, req: &PropagateRequest) -> Result<Propagation, ServiceError> {
        let out = propagate(&req.core).map_err(|e| match e {
            PropagationError::Invalid { .. } | PropagationError::Ccg(CcgError::Empty) => {
                ServiceError::InvalidArgument(vec![propagate::core_violation(&e)])
            }
            PropagationError::Ccg(other) => ServiceError::Internal(other.to_string()),
        })?;
        let finite = out.sets.iter().chain(out.envelope.iter()).all(|s| {
            s.polygon.iter().flatten().all(|x| x.is_finite())
                && all_finite(s.set.generators().iter())
                && all_finite(s.set.center().iter())
        });
        if !finite {
            return Err(ServiceError::Internal(
                "the propagation produced a non-finite number".into(),
            ));
        }
        Ok(out)
    }

    /// Plans as [`Self::plan`] does, then checks the plan by Monte-Carlo sampling of the
    /// exact unicycle (the plan's tube, and the all-input tube).
    ///
    /// # Errors
    /// `InvalidArgument` when the check would exceed its work limit; `Internal` otherwise.
    pub fn verify(&self, req: &VerifyRequest) -> Result<(PlanStep, VerifyReport), ServiceError> {
        let step = self.plan(&req.plan)?;
        let p = &req.plan;
        let mut report = verify_plan(&p.state, &p.world(), p.time, &p.config, &step, req.sampling)
            .map_err(verify_error)?;
        if let (Some(passive), Some(_)) = (&req.passive, &step.qp.predicted) {
            let s = req.sampling;
            let checks = check_continuations(
                &step,
                &p.world(),
                &p.config,
                p.time,
                passive,
                (s.samples, s.instants, s.seed),
            )
            .map_err(verify_error)?;
            report.continuations = Some((passive.horizon, checks));
        }
        Ok((step, report))
    }

    /// [`Self::verify`] for any model, rendered: a `core::generic` model's plan is checked
    /// by `core::generic::verify`.
    ///
    /// # Errors
    /// As [`Self::verify`].
    pub fn verify_any(&self, req: &AnyVerifyRequest) -> Result<VerifyResponseJson, ServiceError> {
        match req {
            AnyVerifyRequest::Unicycle(r) => {
                let (step, report) = self.verify(r)?;
                Ok(crate::api::render::verify(&step, &report))
            }
            AnyVerifyRequest::Model(r) => any_verify::verify(r).map_err(verify_error),
        }
    }

    /// [`Self::plan`] within a deadline: Clarabel's `time_limit` is cut to the time left.
    ///
    /// # Errors
    /// `DeadlineExceeded` if the time is gone before or during the solve.
    pub fn plan_until(
        &self,
        req: &PlanRequest,
        deadline: Instant,
        budget_ms: u64,
    ) -> Result<PlanStep, ServiceError> {
        let step = Self::new(self.settings_until(deadline, budget_ms)?).plan(req)?;
        if step.qp.outcome == SolveOutcome::SolverFailure && Instant::now() >= deadline {
            return Err(ServiceError::DeadlineExceeded { budget_ms });
        }
        Ok(step)
    }

    /// The QP settings for work that must end by `deadline`: Clarabel's time limit cut to
    /// the time left.
    fn settings_until(
        &self,
        deadline: Instant,
        budget_ms: u64,
    ) -> Result<QpSettings, ServiceError> {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(ServiceError::DeadlineExceeded { budget_ms });
        }
        let mut settings = self.settings;
        settings.time_limit = settings.time_limit.min(left.as_secs_f64());
        Ok(settings)
    }

    /// [`Self::run_session`] within a deadline and until `cancelled` says the client is
    /// gone (checked after every step, so a run stops within one step).
    ///
    /// # Errors
    /// `DeadlineExceeded` when the deadline passes mid-run.
    pub fn run_session_until(
        &self,
        req: &AnySessionRequest,
        deadline: Instant,
        budget_ms: u64,
        cancelled: impl Fn() -> bool,
        mut on_step: impl FnMut(StepItem) -> ControlFlow<()>,
    ) -> Result<SessionOutcome, ServiceError> {
        let settings = self.settings_until(deadline, budget_ms)?;
        let mut expired = false;
        let outcome = Self::new(settings).run_any_session(req, |step| {
            if cancelled() {
                return ControlFlow::Break(());
            }
            if Instant::now() >= deadline {
                expired = true;
                return ControlFlow::Break(());
            }
            on_step(step)
        })?;
        if expired {
            return Err(ServiceError::DeadlineExceeded { budget_ms });
        }
        Ok(outcome)
    }

    /// A session of any model: [`Self::run_session`] for the unicycle and the Ackermann
    /// vehicle, `core::generic`'s closed loop for the others (whose numbers it checks the
    /// same way).
    ///
    /// # Errors
    /// `Internal` if a step's numbers are not finite; the run stops there.
    pub fn run_any_session(
        &self,
        req: &AnySessionRequest,
        mut on_step: impl FnMut(StepItem) -> ControlFlow<()>,
    ) -> Result<SessionOutcome, ServiceError> {
        let (session, include_plans) = match req {
            AnySessionRequest::Unicycle(r) => {
                return self.run_session(r, |step| on_step(StepItem::Unicycle(step)));
            }
            AnySessionRequest::Model {
                session,
                include_plans,
            } => (session, *include_plans),
        };
        let mode = req.error_bound();
        guarded(
            |on| any_session::run_model(session, include_plans, on),
            |step: &StepItem| ensure_finite_json(&step.json(mode, include_plans)),
            on_step,
        )
    }

    /// A `core::generic` model's plan step, with its figure when `figure` asks for it.
    ///
    /// # Errors
    /// `DeadlineExceeded` when the time is gone; `Internal` for non-finite numbers or a
    /// figure that cannot be drawn.
    pub fn plan_model(
        &self,
        req: &ModelPlanRequest,
        figure: bool,
    ) -> Result<any_plan::ModelPlanReply, ServiceError> {
        let reply = any_plan::plan(req, figure)?;
        ensure_finite_json(&reply.json)?;
        Ok(reply)
    }

    /// A closed-loop session (Algorithm 2); each step goes to `on_step` as it is made.
    ///
    /// # Errors
    /// `Internal` if a step's numbers are not finite; the run stops there.
    pub fn run_session(
        &self,
        req: &SessionRequest,
        on_step: impl FnMut(SessionStep) -> ControlFlow<()>,
    ) -> Result<SessionOutcome, ServiceError> {
        guarded(
            |on| run_session(&req.spec, self.settings, on),
            ensure_finite_step,
            on_step,
        )
    }
}

/// A session's steps through the test FIFO gate (when set) and `check`, then to `on_step`;
/// the first step `check` refuses stops the run with its error.
fn guarded<S, O>(
    run: impl FnOnce(&mut dyn FnMut(S) -> ControlFlow<()>) -> O,
    check: impl Fn(&S) -> Result<(), ServiceError>,
    mut on_step: impl FnMut(S) -> ControlFlow<()>,
) -> Result<O, ServiceError> {
    let mut failure = None;
    let fifo_gate = gate::FifoGate::from_env();
    let outcome = run(&mut |step| {
        if let Some(gate) = fifo_gate {
            gate.pass();
        }
        if let Err(e) = check(&step) {
            failure = Some(e);
            return ControlFlow::Break(());
        }
        on_step(step)
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(outcome),
    }
}

/// A rendered reply or step with a non-finite number is refused: serde_json writes NaN as
/// null, so a null among an array's numbers is one (a null field is an absent option).
fn ensure_finite_json(value: &impl serde::Serialize) -> Result<(), ServiceError> {
    fn finite(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
            serde_json::Value::Array(a) => a.iter().all(|x| !x.is_null() && finite(x)),
            serde_json::Value::Object(o) => o.values().all(finite),
            _ => true,
        }
    }
    if serde_json::to_value(value).is_ok_and(|v| finite(&v)) {
        Ok(())
    } else {
        Err(ServiceError::Internal(
            "the planner produced a non-finite number".into(),
        ))
    }
}

fn all_finite<'a>(mut xs: impl Iterator<Item = &'a f64>) -> bool {
    xs.all(|x| x.is_finite())
}

/// serde_json would write NaN as null: refuse such a result instead.
fn ensure_finite_plan(step: &PlanStep) -> Result<(), ServiceError> {
    let qp = &step.qp;
    let ok = all_finite(step.x_op.iter())
        && qp.controls.iter().flatten().all(|u| all_finite(u.iter()))
        && qp
            .predicted
            .iter()
            .flatten()
            .all(|z| all_finite(z.center().iter()) && all_finite(z.generators().iter()))
        && qp.model_error.iter().all(|l| all_finite(l.iter()))
        && qp.tightening.iter().all(|r| all_finite(r.iter()))
        && qp.cost.is_none_or(f64::is_finite);
    if ok {
        Ok(())
    } else {
        Err(ServiceError::Internal(
            "the planner produced a non-finite number".into(),
        ))
    }
}

fn ensure_finite_step(step: &SessionStep) -> Result<(), ServiceError> {
    ensure_finite_plan(&step.plan)?;
    if all_finite(step.control.iter())
        && all_finite(step.state.center().iter())
        && all_finite(step.state.generators().iter())
    {
        Ok(())
    } else {
        Err(ServiceError::Internal(
            "the session produced a non-finite state".into(),
        ))
    }
}

/// A check that could not run, as the service reports it: the deadline (the caller,
/// `AppState::run`, names its budget), a work limit at the field that sets it, else internal.
fn verify_error(e: VerifyError) -> ServiceError {
    let field = match e {
        VerifyError::DeadlineExceeded { .. } => {
            return ServiceError::DeadlineExceeded { budget_ms: 0 };
        }
        VerifyError::Samples { .. }
        | VerifyError::TooMuchWork { .. }
        | VerifyError::TooManyLps { .. } => "/samples",
        VerifyError::Instants { .. } => "/instants",
        VerifyError::TooManyFlows { .. } => "/passive",
        other => return ServiceError::Internal(other.to_string()),
    };
    ServiceError::InvalidArgument(vec![crate::api::FieldViolation {
        field: field.into(),
        message: e.to_string(),
    }])
}
