//! The one domain API both transports call: validation (in [`request`]), limits (in
//! [`validate`]), scenarios, and the planner itself.

pub mod error;
pub mod request;
pub mod scenarios;
pub mod validate;

use std::ops::ControlFlow;

use crate::core::mpc::QpSettings;
use crate::core::planner::{PlanStep, Planner};
use crate::core::session::{run_session, SessionOutcome, SessionStep};

pub use error::ServiceError;
pub use request::{PlanRequest, SessionRequest};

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
        let mut planner = Planner::new(req.config.clone(), req.reference, req.walls, self.settings);
        let x_op = planner.operating_state(&req.state, None);
        let step = planner.plan(&req.state, &x_op);
        ensure_finite_plan(&step)?;
        Ok(step)
    }

    /// A closed-loop session (Algorithm 2); each step goes to `on_step` as it is made.
    ///
    /// # Errors
    /// `Internal` if a step's numbers are not finite; the run stops there.
    pub fn run_session(
        &self,
        req: &SessionRequest,
        mut on_step: impl FnMut(SessionStep) -> ControlFlow<()>,
    ) -> Result<SessionOutcome, ServiceError> {
        let mut failure = None;
        let outcome = run_session(&req.spec, self.settings, |step| {
            if let Err(e) = ensure_finite_step(&step) {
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
            .chain(qp.model_error.iter())
            .all(|z| all_finite(z.center().iter()) && all_finite(z.generators().iter()))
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
