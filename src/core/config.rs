//! Planner parameters (thesis Table 6.1 defaults) as validated domain values.

use super::footprint::Footprint;
use super::motion::MotionModel;
use super::unicycle::{Input, State};

/// Which over-approximation of the linearisation error Algorithm 1 computes
/// (see docs/error-bounds.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorBoundMode {
    /// A valid bound: drift term kept, θ range hulled with θ* and widened by the
    /// rotation during the step, |c| in γ.
    Sound,
    /// The thesis's reading, which reproduces its tables but is not a valid bound.
    Thesis,
    /// Bounds for a box of inputs around a nominal plan, trust-region
    /// iterations, and acceptance only inside the boxes. Sound; the default.
    Tight,
}

impl ErrorBoundMode {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Sound => "sound",
            Self::Thesis => "thesis",
            Self::Tight => "tight",
        }
    }

    /// The sound modes keep the constant term h f(x*, u*) that (5.37) drops.
    pub fn keeps_drift(self) -> bool {
        matches!(self, Self::Sound | Self::Tight)
    }
}

/// Where the operating point x* comes from at each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Linearization {
    /// x* = the current state centre at every step (how the thesis's tables were made).
    Current,
    /// x* fixed for the whole run: the literal LTI reading of §5.3.
    Fixed,
}

impl Linearization {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Current => "current",
            Self::Fixed => "fixed",
        }
    }
}

/// The input set U (5.64): dv ∈ [0, dv_max] (m/s), dω ∈ [−dω_max, dω_max] (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputLimits {
    pub dv_max: f64,
    pub dw_max: f64,
}

impl InputLimits {
    /// U (5.64) as a box of du = u − u*: dv ∈ [0, dv_max], dω ∈ [−dω_max, dω_max].
    pub fn input_box(&self) -> InputBox {
        InputBox {
            lo: Input::new(0.0, -self.dw_max),
            hi: Input::new(self.dv_max, self.dw_max),
        }
    }
}

/// Bounds on du = u − u* (m/s, rad/s): U (5.64), or a step's trust region within it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputBox {
    pub lo: Input,
    pub hi: Input,
}

impl InputBox {
    pub fn clamp(&self, du: &Input) -> Input {
        Input::new(
            du[0].clamp(self.lo[0], self.hi[0]),
            du[1].clamp(self.lo[1], self.hi[1]),
        )
    }

    /// Whether `other` lies inside this box.
    pub fn contains(&self, other: &InputBox) -> bool {
        (0..2).all(|i| self.lo[i] <= other.lo[i] && other.hi[i] <= self.hi[i])
    }

    /// The trust region of `fraction` about an input: f·(the width of the v range) in v
    /// and f·(the half-width of the ω range) in ω, the steps the thesis's U gives
    /// (f·dv_max, f·dω_max) and the refinement schedule was measured with.
    pub fn trust_step(&self, fraction: f64) -> Input {
        Input::new(
            fraction * (self.hi[0] - self.lo[0]),
            fraction * (0.5 * (self.hi[1] - self.lo[1])),
        )
    }

    /// The centre of the box.
    pub fn center(&self) -> Input {
        Input::new(
            0.5 * (self.lo[0] + self.hi[0]),
            0.5 * (self.lo[1] + self.hi[1]),
        )
    }

    /// The half-widths of the box.
    pub fn half_widths(&self) -> Input {
        Input::new(
            0.5 * (self.hi[0] - self.lo[0]),
            0.5 * (self.hi[1] - self.lo[1]),
        )
    }
}

/// Absolute input bounds, `config.input_bounds` (docs/api.md, "Input bounds"):
/// u ∈ [lower, upper] componentwise, (v, ω) in m/s and rad/s. When given they are U
/// (about u*, whatever `input_limits` says).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputBounds {
    pub lower: Input,
    pub upper: Input,
}

/// Limits on how fast the inputs change (docs/acceleration-limits.md): between consecutive
/// inputs of a plan, and between the first one and the last applied one,
/// a_min h ≤ v_j − v_{j−1} ≤ a_max h and |ω_j − ω_{j−1}| ≤ α_max h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelerationLimits {
    /// [a_min, a_max] (m/s²), a_min ≤ 0 ≤ a_max.
    pub linear: [f64; 2],
    /// α_max (rad/s²), ≥ 0.
    pub angular: f64,
}

impl AccelerationLimits {
    /// The input nearest to `u`, coordinate by coordinate, that one step of `h` s can reach
    /// from `previous`: what a fallback applies so that no applied input breaks the limits.
    pub fn reachable(&self, u: &Input, previous: &Input, h: f64) -> Input {
        let near = |x: f64, lo: f64, hi: f64| x.max(lo).min(hi);
        Input::new(
            near(
                u[0],
                previous[0] + self.linear[0] * h,
                previous[0] + self.linear[1] * h,
            ),
            near(
                u[1],
                previous[1] - self.angular * h,
                previous[1] + self.angular * h,
            ),
        )
    }

    /// Whether `u` follows `previous` within the limits over `h` s (with `tol` of slack).
    pub fn allows(&self, u: &Input, previous: &Input, h: f64, tol: f64) -> bool {
        let (dv, dw) = (u[0] - previous[0], u[1] - previous[1]);
        dv >= self.linear[0] * h - tol
            && dv <= self.linear[1] * h + tol
            && dw.abs() <= self.angular * h + tol
    }
}

/// Diagonals of Q, Q_f and R of (4.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    pub position: [f64; 2],
    pub terminal: [f64; 2],
    pub input: [f64; 2],
}

/// Walls (4.4): o ≤ p ≤ q; `None` is no wall.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Walls {
    pub x_min: Option<f64>,
    pub x_max: Option<f64>,
    pub y_min: Option<f64>,
    pub y_max: Option<f64>,
}

/// Coordinates of this magnitude or more are "no wall" (the thesis writes 1e99).
pub const NO_WALL_MAGNITUDE: f64 = 1e20;

impl Walls {
    /// Builds walls, treating |value| ≥ 1e20 as absent.
    pub fn new(
        x_min: Option<f64>,
        x_max: Option<f64>,
        y_min: Option<f64>,
        y_max: Option<f64>,
    ) -> Self {
        let keep = |v: Option<f64>| v.filter(|v| v.abs() < NO_WALL_MAGNITUDE);
        Self {
            x_min: keep(x_min),
            x_max: keep(x_max),
            y_min: keep(y_min),
            y_max: keep(y_max),
        }
    }

    /// The least signed distance from the box c ± r (position part) to any wall:
    /// negative when the box crosses it; `None` without walls.
    pub fn clearance(&self, center: [f64; 2], radius: [f64; 2]) -> Option<f64> {
        self.rooms(center, radius)
            .into_iter()
            .flatten()
            .reduce(f64::min)
    }

    /// The signed distance from the box c ± r to each wall (x_max, x_min, y_max, y_min; `None`
    /// where there is none).
    pub fn rooms(&self, center: [f64; 2], radius: [f64; 2]) -> [Option<f64>; 4] {
        [
            self.x_max.map(|q| q - (center[0] + radius[0])),
            self.x_min.map(|o| (center[0] - radius[0]) - o),
            self.y_max.map(|q| q - (center[1] + radius[1])),
            self.y_min.map(|o| (center[1] - radius[1]) - o),
        ]
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// How many walls exist (each is one row per predicted step of the MPC).
    pub fn len(&self) -> usize {
        [self.x_min, self.x_max, self.y_min, self.y_max]
            .iter()
            .filter(|w| w.is_some())
            .count()
    }
}

/// The target of the cost (4.5): one point, or one point per predicted step.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    Point([f64; 2]),
    /// p_ref of steps j = 1..N (the last is the terminal target; step 0 uses the first).
    PerStep(Vec<[f64; 2]>),
}

impl Reference {
    /// p_ref of predicted step j (a list shorter than the horizon repeats its last point).
    pub fn at(&self, j: usize) -> [f64; 2] {
        match self {
            Self::Point(p) => *p,
            Self::PerStep(list) => match list.get(j.saturating_sub(1)).or(list.last()) {
                Some(p) => *p,
                None => [0.0, 0.0],
            },
        }
    }

    /// The last target: where the plan should end.
    pub fn goal(&self) -> [f64; 2] {
        match self {
            Self::Point(p) => *p,
            Self::PerStep(list) => list.last().copied().unwrap_or([0.0, 0.0]),
        }
    }
}

/// Waypoints a session follows instead of one reference (docs/api.md, "paths"): the target
/// of a step is the first waypoint the state centre has not yet come within `switch_radius`
/// of; the last one is the goal. With a `speed`, predicted step j aims at the point of the
/// path reached at t_{k+j} at that speed instead ([`super::path`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    pub waypoints: Vec<[f64; 2]>,
    pub switch_radius: f64,
    /// v (m/s), > 0; `None`: the waypoints one after the other.
    pub speed: Option<f64>,
}

impl Path {
    /// The goal: the last waypoint.
    pub fn goal(&self) -> [f64; 2] {
        self.waypoints.last().copied().unwrap_or([0.0, 0.0])
    }
}

impl From<[f64; 2]> for Reference {
    fn from(p: [f64; 2]) -> Self {
        Self::Point(p)
    }
}

/// Which solver plans a step's QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QpSolverKind {
    /// Chosen per planner from the problem's size ([`QpSolverKind::resolve`]); a result
    /// always names the solver that ran, never `Auto`.
    Auto,
    /// Clarabel, the conic interior-point solver.
    Clarabel,
    /// The condensed dual active-set method (`core::qp`), Clarabel when it reports a
    /// numerical failure.
    ActiveSet,
    /// The Riccati-recursion interior-point method on the banded QP with an exact polish
    /// (`core::qp::interior_point`), Clarabel when it reports a numerical failure.
    Riccati,
}

/// `Auto` picks the active-set method up to this horizon. Measured side by side with the
/// other two (`benches/qp_solvers.rs`, BENCHMARKS.md "QP solvers side by side"): at N <= 16
/// it is the fastest on every feasible step measured, with 0-32 obstacles too (1.4-5.4x
/// ahead of `riccati`, 2.9-13x ahead of Clarabel); at N = 24 without obstacles `riccati` is
/// 1.2x ahead (7x on the infeasible wall step), but more obstacle rows per step favour the
/// active-set method, so it keeps N = 24. Its condensed Hessian (2N x 2N) costs it
/// cubically in N beyond.
pub const AUTO_ACTIVE_SET_MAX_HORIZON: usize = 24;

/// `Auto` picks the Riccati interior-point method from this horizon on (Clarabel between the
/// two thresholds: an empty band, as Clarabel was the fastest in no case measured). At
/// N = 32 `riccati` is ahead of the active set without obstacles (1.7x; 11x on the
/// infeasible wall step, which its Farkas test certifies at once) and in the `tight` step
/// among 0 obstacles (1.6x), level among 8 and 1.8x behind among 32; at N = 48-64 it is
/// ahead without obstacles (3.0-8.7x the next solver), at N = 48 among 0 or 8 obstacles
/// (1.7x, 2.2x), and 1.3x behind the active set among 32 (each obstacle adds a row per
/// stage to its Newton matrices). The rule reads N alone: the losses with many obstacles
/// are smaller than the gains elsewhere.
pub const AUTO_RICCATI_MIN_HORIZON: usize = AUTO_ACTIVE_SET_MAX_HORIZON + 1;

impl QpSolverKind {
    /// The wire names (`config.qp_solver`, `solver.name`), in the order the docs list them.
    pub const ALL: [Self; 4] = [Self::Auto, Self::Clarabel, Self::ActiveSet, Self::Riccati];
    /// The solvers that can run (and so appear in results and metrics).
    pub const CONCRETE: [Self; 3] = [Self::Clarabel, Self::ActiveSet, Self::Riccati];

    pub fn as_str(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Clarabel => "clarabel",
            Self::ActiveSet => "active_set",
            Self::Riccati => "riccati",
        }
    }

    /// The solver that plans a problem of `horizon` steps: a named solver is itself; `Auto`
    /// is the active-set method up to [`AUTO_ACTIVE_SET_MAX_HORIZON`], the Riccati method
    /// from [`AUTO_RICCATI_MIN_HORIZON`] on, Clarabel between.
    pub fn resolve(self, horizon: usize) -> Self {
        match self {
            Self::Auto if horizon <= AUTO_ACTIVE_SET_MAX_HORIZON => Self::ActiveSet,
            Self::Auto if horizon >= AUTO_RICCATI_MIN_HORIZON => Self::Riccati,
            Self::Auto => Self::Clarabel,
            named => named,
        }
    }
}

/// What a failed actuator does from the failure step on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureMode {
    /// u = u*, the operating input.
    Nominal,
    /// v = 0, ω = 0.
    Zero,
    /// The last applied input is held (u* if the failure is at step 0).
    Stuck,
    /// Under acceleration limits: the inputs go to v = 0, ω = 0 as fast as the limits allow
    /// (v at a_min, ω at α_max), from the last applied input (docs/acceleration-limits.md,
    /// "The brake failure").
    Brake,
}

impl FailureMode {
    /// The failures every vehicle has (the default of passive safety and of the report).
    pub const ALL: [Self; 3] = [Self::Nominal, Self::Zero, Self::Stuck];
    /// Every failure, `brake` (which needs acceleration limits) included.
    pub const KNOWN: [Self; 4] = [Self::Nominal, Self::Zero, Self::Stuck, Self::Brake];

    pub fn as_str(self) -> &'static str {
        match self {
            Self::Nominal => "nominal",
            Self::Zero => "zero",
            Self::Stuck => "stuck",
            Self::Brake => "brake",
        }
    }

    /// The input the failed actuator applies after `last` for a step of `h` s.
    pub fn input(
        self,
        last: &Input,
        u_op: &Input,
        limits: Option<&AccelerationLimits>,
        h: f64,
    ) -> Input {
        match self {
            Self::Nominal => *u_op,
            Self::Zero => Input::zeros(),
            Self::Stuck => *last,
            Self::Brake => limits.map_or(Input::zeros(), |l| l.reachable(&Input::zeros(), last, h)),
        }
    }
}

/// Passive safety as a constraint (docs/error-bounds.md, "Passive safety"): every predicted
/// set's continuation under each listed failure stays clear of every wall and obstacle for
/// `horizon` seconds, at every instant.
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveSafety {
    /// Distinct, in [`FailureMode::KNOWN`] order.
    pub failures: Vec<FailureMode>,
    /// T (s), > 0.
    pub horizon: f64,
}

impl PassiveSafety {
    /// The failures in canonical order, each once, over T seconds.
    pub fn new(failures: &[FailureMode], horizon: f64) -> Self {
        let failures = FailureMode::KNOWN
            .into_iter()
            .filter(|m| failures.contains(m))
            .collect();
        Self { failures, horizon }
    }

    pub fn has(&self, mode: FailureMode) -> bool {
        self.failures.contains(&mode)
    }

    /// Steps of h that cover T: M = ⌈T/h⌉ (a T that is not a multiple of h is covered
    /// to the next step, which is sound and a little more).
    pub fn steps(&self, h: f64) -> usize {
        let m = (self.horizon / h - 1e-9).ceil();
        if m.is_finite() && m >= 1.0 {
            m as usize
        } else {
            1
        }
    }
}

/// Everything one MPC step needs besides the state set and the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    /// h (s).
    pub step: f64,
    /// N.
    pub horizon: usize,
    /// x* for `Linearization::Fixed` (default: the state centre).
    pub operating_state: Option<State>,
    /// u* (default [0.05, 0]).
    pub operating_input: Input,
    /// U of (5.64) about u* unless `input_bounds` is given.
    pub input_limits: InputLimits,
    /// Absolute bounds on u; when given, U is [lower − u*, upper − u*].
    pub input_bounds: Option<InputBounds>,
    pub weights: Weights,
    pub error_bound: ErrorBoundMode,
    pub linearization: Linearization,
    /// Default `Auto`.
    pub qp_solver: QpSolverKind,
    /// For comparison only, never on the wire: plan as if the linearisation were exact,
    /// L = 0 in every mode. Not sound; it is the floor against which the price of the
    /// sound bounds is measured (RESULTS.md, "The price of soundness").
    pub zero_model_error: bool,
    /// Swept rows (docs/obstacles.md, "Between the samples"): one half-plane per obstacle
    /// shared by both ends of each predicted step and the arc's bulge on every wall and
    /// obstacle row, so that every instant of a step is clear, and the terminal stop rows.
    /// Default on; `thesis` never uses them (its sample-time reading, [`Self::swept_rows`]).
    /// Not on the wire: switching it off is for the negative controls of the tests.
    pub swept: bool,
    /// Passive safety as a constraint; `None` (the default) plans without it.
    pub passive_safety: Option<PassiveSafety>,
    /// The vehicle's body (docs/footprint.md); the default is the thesis's point.
    pub footprint: Footprint,
    /// Limits on consecutive inputs (docs/acceleration-limits.md); `None`: none.
    pub acceleration_limits: Option<AccelerationLimits>,
    /// The motion model (docs/ackermann.md); the default is the thesis's unicycle.
    pub model: MotionModel,
}

impl PlannerConfig {
    /// Whether the planner adds the swept rows: `swept`, in `sound` and `tight`.
    pub fn swept_rows(&self) -> bool {
        self.swept && self.error_bound != ErrorBoundMode::Thesis
    }

    /// U as bounds on du = u − u*: `input_bounds` less u* when given, else
    /// `input_limits`' box (5.64).
    pub fn input_set(&self) -> InputBox {
        match self.input_bounds {
            Some(b) => InputBox {
                lo: b.lower - self.operating_input,
                hi: b.upper - self.operating_input,
            },
            None => self.input_limits.input_box(),
        }
    }
}

impl Default for PlannerConfig {
    /// Thesis Table 6.1.
    fn default() -> Self {
        Self {
            step: 0.1,
            horizon: 4,
            operating_state: None,
            operating_input: Input::new(0.05, 0.0),
            input_limits: InputLimits {
                dv_max: 1.0,
                dw_max: std::f64::consts::FRAC_PI_4,
            },
            input_bounds: None,
            weights: Weights {
                position: [1e4, 1e4],
                terminal: [1e6, 1e6],
                input: [1e3, 1e3],
            },
            error_bound: ErrorBoundMode::Tight,
            linearization: Linearization::Current,
            qp_solver: QpSolverKind::Auto,
            zero_model_error: false,
            swept: true,
            passive_safety: None,
            footprint: Footprint::Point,
            acceleration_limits: None,
            model: MotionModel::Unicycle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_picks_by_horizon_as_measured() {
        const { assert!(AUTO_ACTIVE_SET_MAX_HORIZON < AUTO_RICCATI_MIN_HORIZON) };
        for n in 1..=AUTO_ACTIVE_SET_MAX_HORIZON {
            assert_eq!(
                QpSolverKind::Auto.resolve(n),
                QpSolverKind::ActiveSet,
                "N = {n}"
            );
        }
        // Clarabel's band, between the two thresholds, is empty as measured.
        const { assert!(AUTO_RICCATI_MIN_HORIZON == AUTO_ACTIVE_SET_MAX_HORIZON + 1) };
        for n in AUTO_RICCATI_MIN_HORIZON..=256 {
            assert_eq!(
                QpSolverKind::Auto.resolve(n),
                QpSolverKind::Riccati,
                "N = {n}"
            );
        }
        // The measured points: the thesis's N = 4 and the long horizons of the issue.
        assert_eq!(QpSolverKind::Auto.resolve(4), QpSolverKind::ActiveSet);
        assert_eq!(QpSolverKind::Auto.resolve(24), QpSolverKind::ActiveSet);
        assert_eq!(QpSolverKind::Auto.resolve(25), QpSolverKind::Riccati);
        assert_eq!(QpSolverKind::Auto.resolve(32), QpSolverKind::Riccati);
        assert_eq!(QpSolverKind::Auto.resolve(64), QpSolverKind::Riccati);
        for named in QpSolverKind::CONCRETE {
            for n in [1, 4, 24, 25, 32, 64] {
                assert_eq!(named.resolve(n), named);
            }
        }
    }
}
