//! One control step of a model's MPC (docs/motion-models.md, "One control step"): the
//! linearisation along a nominal plan with the remainder bounded over boxes of inputs
//! (`core::tight::linearise_model`), then the QP ([`super::mpc`]), which keeps every input in
//! its box, so that every plan it returns is sound by construction (docs/error-bounds.md,
//! `tight`, the induction over j).
//!
//! - `sound`: one QP, the boxes the whole of U, linearised along the nominal.
//! - `tight`: trust regions about the nominal, U_j = [ū_j − s, ū_j + s] ∩ U with s a fraction
//!   of U's half-widths, growing ([`COLD_SCHEDULE`], [`WARM_SCHEDULE`]): the first, small,
//!   region keeps the tube tight about a nominal that was feasible; each plan that lowers the
//!   cost re-centres the next region on itself, and the plan of least cost is kept. A plan
//!   that presses no face of its region (other than U's) ends the schedule: the trust region
//!   did not hold it back, and a larger one would only widen the tube. (A large
//!   region first would widen the tube's heading range, and with it the footprint's cover,
//!   until a plan must back out of a doorway; re-centred on it, the smaller regions after it
//!   could not come back.)
//!
//! The nominal is the caller's warm start (the last plan shifted by one), else the last
//! applied input held under acceleration limits (u* may be out of one step's reach), else u*
//! held.
//! With a warm start the step's first QP starts its active set from the kept plan's of the
//! step before, shifted likewise (`ModelMpc::reset`): the same optimum, fewer dual steps.

use std::time::Instant;

use nalgebra::SVector;

use super::mpc::{ModelMpc, ModelPlan, Tube};
use super::{ModelConfig, StateBound, Vehicle};
use crate::core::config::{ErrorBoundMode, PassiveSafety, QpSolverKind, Reference};
use crate::core::conic::SolveOutcome;
use crate::core::interval::Interval;
use crate::core::model::Model;
use crate::core::planner::{PlanRule, QpCounts, StepTiming};
use crate::core::steering;
use crate::core::tight::{linearise_model, ModelLinearisation};
use crate::core::unicycle::Input;
use crate::core::world::World;
use crate::core::zonotope::Zonotope;

/// Trust-region fractions of U's half-widths: without a warm start, and with one.
pub const COLD_SCHEDULE: [f64; 4] = [0.05, 0.2, 0.5, 1.0];
pub const WARM_SCHEDULE: [f64; 2] = [0.05, 0.5];
/// The absolute allowance per component added to every L_j for the rounding of the computed
/// Jacobians and expansion points (docs/unicycle-dynamic.md, "Remainder"): relative to the
/// state's magnitude, far above 1e-15 times the tube's deviations, far below any margin.
pub const ROUNDING_ALLOWANCE: f64 = 1e-12;

/// One planned step.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelStep<const NX: usize, const NU: usize> {
    /// The plan kept (the last QP's answer when none was optimal).
    pub plan: ModelPlan<NX, NU>,
    /// x* = the centre of X_k.
    pub x_op: SVector<f64, NX>,
    pub rule: PlanRule,
    pub qp_solves: u32,
    pub qp_counts: QpCounts,
    /// The trust-region fraction of the kept `tight` plan.
    pub trust_region: Option<f64>,
    pub timing: StepTiming,
    /// The passive-safety constraint the plan was made under.
    pub passive_safety: Option<PassiveSafety>,
}

impl<const NX: usize, const NU: usize> ModelStep<NX, NU> {
    pub fn outcome(&self) -> SolveOutcome {
        self.plan.outcome
    }
}

/// A planner for one model, horizon, world and configuration: owns the QP buffers.
pub struct ModelPlanner<M, const NX: usize, const NU: usize> {
    model: M,
    cfg: ModelConfig<NX, NU>,
    mpc: ModelMpc<NX, NU>,
    reference: Reference,
    time: f64,
    warm: Option<Vec<SVector<f64, NU>>>,
}

/// u clamped into [lo, hi] componentwise.
fn clamp<const NU: usize>(
    u: &SVector<f64, NU>,
    lo: &SVector<f64, NU>,
    hi: &SVector<f64, NU>,
) -> SVector<f64, NU> {
    SVector::from_fn(|i, _| u[i].max(lo[i]).min(hi[i]))
}

/// Whether a planned input lies on a face of its trust-region box that is not a face of U
/// (within 1e-6 of U's units): a larger box could let the plan move further.
fn presses<const NU: usize>(
    controls: &[SVector<f64, NU>],
    boxes: &[(SVector<f64, NU>, SVector<f64, NU>)],
    lo: &SVector<f64, NU>,
    hi: &SVector<f64, NU>,
) -> bool {
    const TOL: f64 = 1e-6;
    controls.iter().zip(boxes).any(|(u, (bl, bh))| {
        (0..NU).any(|i| {
            (u[i] - bl[i] <= TOL && bl[i] > lo[i] + TOL)
                || (bh[i] - u[i] <= TOL && bh[i] < hi[i] - TOL)
        })
    })
}

impl<M: Vehicle<NX, NU>, const NX: usize, const NU: usize> ModelPlanner<M, NX, NU> {
    pub fn new(model: M, cfg: ModelConfig<NX, NU>, reference: Reference, world: World) -> Self {
        let mpc = ModelMpc::new(&cfg, world, model.curvature());
        Self {
            model,
            cfg,
            mpc,
            reference,
            time: 0.0,
            warm: None,
        }
    }

    pub fn model(&self) -> &M {
        &self.model
    }

    pub fn config(&self) -> &ModelConfig<NX, NU> {
        &self.cfg
    }

    pub fn world(&self) -> &World {
        self.mpc.world()
    }

    pub fn set_reference(&mut self, reference: Reference) {
        self.reference = reference;
    }

    /// The last applied input, which the first planned input's rate rows are against
    /// (`None`: free).
    pub fn set_previous_input(&mut self, previous: Option<SVector<f64, NU>>) {
        self.mpc.set_previous_input(previous);
    }

    /// The time of the next X_k (s).
    pub fn set_time(&mut self, time: f64) {
        self.time = time;
    }

    /// The nominal of the next step (fitted to the horizon: truncated, or its last input
    /// repeated); `None`: u* held.
    pub fn set_warm_start(&mut self, warm: Option<Vec<SVector<f64, NU>>>) {
        let n = self.cfg.horizon;
        self.warm = warm.filter(|w| !w.is_empty()).map(|w| {
            let last = *w.last().expect("not empty");
            (0..n).map(|j| w.get(j).copied().unwrap_or(last)).collect()
        });
    }

    /// One control step from X_k = `state`.
    pub fn plan(&mut self, state: &Zonotope) -> ModelStep<NX, NU> {
        let started = Instant::now();
        let cfg = &self.cfg;
        let (lo, hi) = (cfg.lower, cfg.upper);
        let warm = self.warm.take();
        let warm_started = warm.is_some();
        let mut nominal: Vec<SVector<f64, NU>> = warm
            .unwrap_or_else(|| {
                vec![self.mpc.previous_input().unwrap_or(cfg.operating_input); cfg.horizon]
            })
            .iter()
            .map(|u| clamp(u, &lo, &hi))
            .collect();
        // A cold start from a set past a state bound (a vehicle at rest whose v spread
        // reaches below v ≥ 0) has no plan in its smallest regions around a nominal that
        // leaves it there.
        if !warm_started {
            lift_into_bounds(&self.model, cfg, state, &mut nominal);
        }
        let schedule: &[f64] = match (cfg.error_bound, warm_started) {
            (ErrorBoundMode::Tight, false) => &COLD_SCHEDULE,
            (ErrorBoundMode::Tight, true) => &WARM_SCHEDULE,
            _ => &[f64::INFINITY],
        };
        let x_k = SVector::<f64, NX>::from_column_slice(state.center().as_slice());
        let radius = state.radius();
        let start: [Interval; NX] = std::array::from_fn(|i| Interval::centered(x_k[i], radius[i]));
        let half = trust_basis(&self.model, cfg);

        if self.model.curvature().is_some() {
            let directions = self.directions(&x_k, warm_started.then_some(nominal.as_slice()));
            self.mpc.set_directions(&directions);
        }
        self.mpc.reset(warm_started);
        let mut counts = QpCounts::default();
        let mut linearise_us = 0.0;
        let mut kept: Option<(ModelPlan<NX, NU>, f64)> = None;
        let mut last = None;
        for &fraction in schedule {
            let boxes: Vec<(SVector<f64, NU>, SVector<f64, NU>)> = nominal
                .iter()
                .map(|u| {
                    let s = half * fraction.min(1e300);
                    (clamp(&(u - s), &lo, &hi), clamp(&(u + s), &lo, &hi))
                })
                .collect();
            let t = Instant::now();
            let lin = self.linearise(&x_k, start, &nominal, &boxes);
            linearise_us += t.elapsed().as_secs_f64() * 1e6;
            let tube = Tube {
                state,
                x_op: x_k,
                lin: &lin,
                boxes: &boxes,
                time: self.time,
            };
            let reference = &self.reference;
            let plan = self
                .mpc
                .solve(&self.model, &self.cfg, &tube, |j| reference.at(j));
            match plan.solver {
                QpSolverKind::Clarabel => {
                    counts.clarabel += 1;
                    counts.fallbacks += 1;
                }
                _ => counts.active_set += 1,
            }
            if let (Some(controls), Some(cost)) = (&plan.controls, plan.cost) {
                let cheaper = kept
                    .as_ref()
                    .is_none_or(|(best, _)| best.cost.is_none_or(|c| cost < c));
                if cheaper {
                    // A plan inside its boxes (no input on a face of its box that is not one
                    // of U) was not held back by the trust region: a larger one would only
                    // widen the tube.
                    let pressed = presses(controls, &boxes, &lo, &hi);
                    // Where the next step's first QP starts (`ModelMpc::reset`).
                    self.mpc
                        .keep_active_set(plan.solver == QpSolverKind::ActiveSet);
                    nominal.clone_from(controls);
                    kept = Some((plan, fraction));
                    if !pressed {
                        break;
                    }
                    continue;
                }
            }
            last = Some(plan);
        }
        let total_us = started.elapsed().as_secs_f64() * 1e6;
        let tight = cfg.error_bound == ErrorBoundMode::Tight;
        let (plan, rule, trust_region) = match kept {
            Some((plan, f)) => (
                plan,
                if tight {
                    PlanRule::Tight
                } else {
                    PlanRule::Direct
                },
                tight.then_some(f),
            ),
            None => (
                last.expect("the schedule has a stage"),
                PlanRule::None,
                None,
            ),
        };
        ModelStep {
            plan,
            x_op: x_k,
            rule,
            qp_solves: u32::try_from(counts.total()).unwrap_or(u32::MAX),
            qp_counts: counts,
            trust_region,
            passive_safety: cfg.passive.as_ref().map(|p| p.resolved()),
            timing: StepTiming {
                error_estimation_us: linearise_us,
                solve_us: total_us - linearise_us,
                total_us,
            },
        }
    }

    /// The direction of each step's steering cone from X_k's centre `x_k`
    /// (`steering::directions`, as the car's own planner): U's, else the sign of the warm
    /// nominal's speed, else the side of the heading the step's reference lies on.
    fn directions(&self, x_k: &SVector<f64, NX>, warm: Option<&[SVector<f64, NU>]>) -> Vec<f64> {
        let cfg = &self.cfg;
        let speeds: Option<Vec<Input>> =
            warm.map(|w| w.iter().map(|u| Input::new(u[0], 0.0)).collect());
        let (sin, cos) = x_k[2].sin_cos();
        let reference = &self.reference;
        let ahead = |j: usize| {
            let r = reference.at(j);
            (r[0] - x_k[0]) * cos + (r[1] - x_k[1]) * sin
        };
        let v = (cfg.lower[0], cfg.upper[0]);
        steering::directions(v, speeds.as_deref(), ahead, cfg.horizon)
    }

    /// The tube along `nominal` over `boxes` ([`linearise_widened`]).
    fn linearise(
        &self,
        x_k: &SVector<f64, NX>,
        start: [Interval; NX],
        nominal: &[SVector<f64, NU>],
        boxes: &[(SVector<f64, NU>, SVector<f64, NU>)],
    ) -> ModelLinearisation<NX, NU> {
        let (h, u_op) = (self.cfg.step, self.cfg.operating_input);
        linearise_widened(&self.model, h, (x_k, &u_op), start, nominal, boxes)
    }
}

/// The bounds on the state input i is the rate of (`Model::rate_of`), if any.
fn rate_bounds<'a, M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    cfg: &'a ModelConfig<NX, NU>,
    i: usize,
) -> impl Iterator<Item = &'a StateBound> {
    let s = model.rate_of(i);
    cfg.state_bounds
        .iter()
        .filter(move |b| Some(b.component) == s)
}

/// A cold nominal's first input, for a rate of a bounded state (`Model::rate_of`) whose
/// set X_k reaches past its bound: the rate that brings the set's centre its own half-width
/// (and 0.1 % of the bound's range) inside the bound in one step, within U. Only the
/// nominal moves: the trust regions around it, and so the tube, stay inside U.
fn lift_into_bounds<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    cfg: &ModelConfig<NX, NU>,
    state: &Zonotope,
    nominal: &mut [SVector<f64, NU>],
) {
    let Some(first) = nominal.first_mut() else {
        return;
    };
    let (c, r) = (state.center(), state.radius());
    let h = cfg.step;
    for i in 0..NU {
        for b in rate_bounds(model, cfg, i) {
            let s = b.component;
            let margin = 1e-3 * (b.hi - b.lo);
            if c[s] - r[s] < b.lo {
                first[i] = first[i].max((b.lo + r[s] + margin - c[s]) / h);
            } else if c[s] + r[s] > b.hi {
                first[i] = first[i].min((b.hi - r[s] - margin - c[s]) / h);
            }
        }
        first[i] = first[i].max(cfg.lower[i]).min(cfg.upper[i]);
    }
}

/// The half-widths the trust regions' fractions scale: U's, but for an input that is the
/// rate of a bounded state (`Model::rate_of`) at most the rate that takes the state across
/// its bound's range and back within N·h, 2 (hi − lo)/(N h): a larger box only widens the
/// tube with inputs no plan within the bound holds for long. The dynamic unicycle's α of U, ±2.84 rad/s², would
/// otherwise grow ω's range by up to 0.28 rad/s a step, and with it the remainder bounds
/// that passive safety's continuations carry over T (docs/motion-models.md, "Passive
/// safety"). The boxes stay inside U, so the tube is sound whatever the basis.
fn trust_basis<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    cfg: &ModelConfig<NX, NU>,
) -> SVector<f64, NU> {
    let span = cfg.horizon as f64 * cfg.step;
    SVector::from_fn(|i, _| {
        let half = (cfg.upper[i] - cfg.lower[i]) * 0.5;
        rate_bounds(model, cfg, i)
            .map(|b| 2.0 * (b.hi - b.lo) / span)
            .filter(|r| r.is_finite() && *r > 0.0)
            .fold(half, f64::min)
    })
}

/// The tube along `nominal` over `boxes` from X_k's centre `x_k` and ranges `start`
/// ([`linearise_model`]), with every L_j widened by the flow's enclosure half-widths at the
/// expansion point and by [`ROUNDING_ALLOWANCE`]: the planner's tube, and the all-input tube
/// `POST /v1/verify` checks (`super::verify`).
pub fn linearise_widened<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    h: f64,
    (x_k, u_op): (&SVector<f64, NX>, &SVector<f64, NU>),
    start: [Interval; NX],
    nominal: &[SVector<f64, NU>],
    boxes: &[(SVector<f64, NU>, SVector<f64, NU>)],
) -> ModelLinearisation<NX, NU> {
    let mut lin = linearise_model(model, x_k, start, (x_k, u_op), nominal, boxes, h);
    for j in 0..nominal.len() {
        let ubar = clamp(&nominal[j], &boxes[j].0, &boxes[j].1);
        let widths = model.flow_widths(&lin.centres[j], &ubar, h);
        let next = lin.centres[j + 1];
        for i in 0..NX {
            lin.model_error[j][i] += widths[i] + ROUNDING_ALLOWANCE * (1.0 + next[i].abs());
        }
    }
    lin
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::generic::test_config;
    use crate::core::model::omni::Omni;
    use crate::core::model::unicycle_dynamic::UnicycleDynamic;

    fn bound(component: usize, lo: f64, hi: f64) -> StateBound {
        StateBound { component, lo, hi }
    }

    /// acados' diff_drive: a ∈ [−1, 0.3], |α| ≤ 2.84; v ∈ [0, 1], |ω| ≤ 1; N h = 2 s.
    fn diff_drive() -> ModelConfig<5, 2> {
        test_config(
            [-1.0, -2.84],
            [0.3, 2.84],
            vec![bound(3, 0.0, 1.0), bound(4, -1.0, 1.0)],
        )
    }

    #[test]
    fn a_rate_s_trust_basis_is_what_crosses_its_state_bound_and_back() {
        let cfg = diff_drive();
        let b = trust_basis(&UnicycleDynamic, &cfg);
        // a: U's 0.65 (2·1/2 = 1 is more); α: 2·2/2 = 2 (U's 2.84 is more).
        assert!((b[0] - 0.65).abs() < 1e-12, "{b}");
        assert!((b[1] - 2.0).abs() < 1e-12, "{b}");
        // Without state bounds, U's half-widths.
        let free = test_config::<5, 2>([-1.0, -2.84], [0.3, 2.84], Vec::new());
        let b = trust_basis(&UnicycleDynamic, &free);
        assert!((b[1] - 2.84).abs() < 1e-12, "{b}");
        // The omni base's inputs are rates of no state.
        let omni = test_config::<3, 3>([-0.5; 3], [1.0; 3], vec![bound(2, -0.1, 0.1)]);
        assert_eq!(trust_basis(&Omni, &omni), SVector::<f64, 3>::repeat(0.75));
    }

    #[test]
    fn a_cold_nominal_lifts_a_set_past_its_bound_inside_it() {
        use nalgebra::DVector;
        let cfg = diff_drive();
        let at = |v: f64, w: f64| {
            Zonotope::axis_box(
                DVector::from_vec(vec![0.0, 0.0, 0.0, v, w]),
                &DVector::from_element(5, 0.01),
            )
        };
        let zero = vec![SVector::<f64, 2>::zeros(); 20];
        // At rest, v ∈ [−0.01, 0.01]: a = (0 + 0.01 + 0.001 − 0)/0.1 = 0.11 m/s², then held 0.
        let mut nominal = zero.clone();
        lift_into_bounds(&UnicycleDynamic, &cfg, &at(0.0, 0.0), &mut nominal);
        assert!((nominal[0][0] - 0.11).abs() < 1e-12, "{}", nominal[0]);
        assert_eq!((nominal[0][1], nominal[1]), (0.0, SVector::zeros()));
        // ω at 0.995 reaches past 1: α = (1 − 0.01 − 0.002 − 0.995)/0.1 = −0.07 rad/s².
        let mut nominal = zero.clone();
        lift_into_bounds(&UnicycleDynamic, &cfg, &at(0.5, 0.995), &mut nominal);
        assert!((nominal[0][1] + 0.07).abs() < 1e-12, "{}", nominal[0]);
        assert_eq!(nominal[0][0], 0.0);
        // Inside its bounds the set keeps its nominal; a lift beyond U is clamped to it.
        let mut nominal = zero.clone();
        lift_into_bounds(&UnicycleDynamic, &cfg, &at(0.5, 0.0), &mut nominal);
        assert_eq!(nominal, zero);
        let mut nominal = zero.clone();
        lift_into_bounds(&UnicycleDynamic, &cfg, &at(-0.5, 0.0), &mut nominal);
        assert_eq!(nominal[0][0], 0.3);
    }
}
