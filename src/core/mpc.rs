//! The MPC quadratic program (4.5) with the set propagation (5.68)–(5.70) and the wall
//! tightening (5.71), solved with Clarabel. Obstacles ([`super::world`]) add rows per
//! obstacle and predicted step, tightened by the support of the predicted set exactly as a
//! wall is. With the swept rows ([`QpLayout::with_swept`], docs/obstacles.md "Between the
//! samples") each obstacle has two rows per step: the end of the previous step's shared
//! half-plane ([`Obstacle::swept_separator`]) and the start of the next one's (at step 0
//! the sample-time half-plane of X_k, at step N the terminal stop row,
//! [`Obstacle::stop_separator`]), and every wall and obstacle row is tightened further by
//! the arc's bulge ([`super::swept::bulge_over`]). Without them (`thesis`), one row per
//! obstacle and step: the half-plane [`Obstacle::separator`] chooses for that step.
//!
//! Variables z = [dx_0, …, dx_N, du_0, …, du_{N−1}] (delta coordinates, docs/thesis-reading.md R1).
//! Clarabel's form: min ½ z'Pz + q'z s.t. A z + s = b, s ∈ {0}^{3(N+1)} × R_+^{m}.
//! [`QpLayout::assemble`] is the one place that builds this QP (the benches and studies call
//! it too, so that they time and solve exactly the planner's problem). One solver is built
//! per [`Mpc`] (per session) and re-used step to step through `update_A`/`update_q`/
//! `update_b`; the sparsity pattern never changes because every structural entry of A_k,
//! B_k is stored even when its value is zero.

use std::borrow::Borrow;
use std::cell::RefCell;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x2, SMatrix, SVector};

use super::acceleration;
pub use super::config::InputBox;
use super::config::{AccelerationLimits, QpSolverKind, Reference, Walls, Weights};
use super::config::{FailureMode, PassiveSafety};
use super::conic::{classify, SolveOutcome, Triplets};
use super::error_bound::model_error_set;
use super::fail_safe::{row_count, FailSafe, Flows, Rooms};
use super::footprint::Footprint;
use super::geometry::Point;
use super::interval::Interval;
use super::qp::banded::StageRows;
use super::qp::interior_point::{InteriorPoint, IpmSettings};
use super::qp::polish::{PolishOutcome, PolishSettings, Polisher};
use super::qp::{ConstraintNumbering, ExtraRow, MpcQpData, QpStatus, QpWorkspace, WarmStart};
use super::steering;
use super::swept::{bulge_over, can_stop, first_step_margin, stop_horizon};
use super::unicycle::{Input, LinearModel, State};
use super::world::{Obstacle, World};
use super::zonotope::Zonotope;

/// Solver limits and tolerances for the planning QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSettings {
    pub max_iter: u32,
    /// Seconds; also the per-request compute budget's lever.
    pub time_limit: f64,
    pub tol_gap_abs: f64,
    pub tol_gap_rel: f64,
    pub tol_feas: f64,
    /// Extra wall margin (m) so that the solver's feasibility tolerance cannot put a set
    /// on the wrong side of a wall.
    pub wall_margin: f64,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            max_iter: 100,
            time_limit: 1.0,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            wall_margin: 1e-6,
        }
    }
}

impl QpSettings {
    /// The Clarabel settings of the planning QP (`None` if Clarabel rejects a value).
    pub fn clarabel(&self) -> Option<DefaultSettings<f64>> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(self.max_iter)
            .time_limit(self.time_limit)
            .tol_gap_abs(self.tol_gap_abs)
            .tol_gap_rel(self.tol_gap_rel)
            .tol_feas(self.tol_feas)
            // Data updates require the original structure: no presolve, keep zeros.
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            // Measured: refinement costs ~2x here and buys no accuracy on these QPs.
            .iterative_refinement_enable(false)
            .equilibrate_enable(true)
            .build()
            .ok()
    }
}

/// The delta model of horizon step j: dx_{j+1} = a dx_j + b du_j + offset (NX states, NU
/// inputs: the unicycle's 3 and 2 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepModel<const NX: usize = 3, const NU: usize = 2> {
    pub a: SMatrix<f64, NX, NX>,
    pub b: SMatrix<f64, NX, NU>,
    pub offset: SVector<f64, NX>,
}

impl StepModel {
    /// The one LTI model of §5.3 at every j (5.47); the offset is the drift h f(x*, u*)
    /// in sound mode and zero in thesis mode.
    pub fn constant(model: &LinearModel, with_drift: bool) -> Self {
        Self {
            a: model.a,
            b: model.b,
            offset: if with_drift {
                model.drift
            } else {
                State::zeros()
            },
        }
    }
}

/// One step's data: the current set X_k and its linearisation.
#[derive(Debug, Clone, Copy)]
pub struct StepData<'a> {
    /// X_k (absolute coordinates).
    pub state: &'a Zonotope,
    pub x_op: &'a State,
    pub u_op: &'a Input,
    /// The delta model of each horizon step j = 0..N−1.
    pub models: &'a [StepModel],
    /// Half-widths of L_{k+j}, j = 0..N.
    pub model_error: &'a [State],
    /// Bounds on du_j per j; `None` is U at every j.
    pub input_bounds: Option<&'a [InputBox]>,
    /// The boxes of du_j the passive-safety continuations are bounded over (a guess of
    /// `tight`, checked after the solve by [`QpLayout::passive_slack_over`]); `None`:
    /// `input_bounds`.
    pub passive_bounds: Option<&'a [InputBox]>,
    /// The rooms of X_k for the passive-safety rows, computed once per control step
    /// ([`QpLayout::passive_rooms`]); `None`: computed per QP.
    pub passive_rooms: Option<&'a Rooms>,
    /// The exact flows of the passive-safety rows' tube, kept across the QPs of one control
    /// step ([`Flows`]); `None`: computed per QP.
    pub passive_flows: Option<&'a RefCell<Flows>>,
    /// The time of X_k (s); predicted step j is at `time + j·step`.
    pub time: f64,
    /// h (s), the spacing of the predicted steps.
    pub step: f64,
    /// Where the sets X_{k+j}, j = 0..N, are expected to be (their centres' positions under
    /// a nominal plan): what the obstacle half-planes face. `None`: the centre of X_k.
    pub expected: Option<&'a [Point]>,
    /// The nominal plan (absolute inputs) the expected centres follow, along which the
    /// passive-safety rows expand the failures' continuations ([`super::fail_safe`]);
    /// `None`: u*.
    pub nominal: Option<&'a [Input]>,
}

/// The result of one MPC solve.
#[derive(Debug, Clone, PartialEq)]
pub struct QpResult {
    pub outcome: SolveOutcome,
    /// Absolute inputs u_{k+j} = du_j + u*, j = 0..N−1 (only when optimal).
    pub controls: Option<Vec<Input>>,
    /// X_{k+j}, j = 0..N (5.70) (only when optimal).
    pub predicted: Option<Vec<Zonotope>>,
    /// Half-widths [ℓ_x, ℓ_y, 0] of the boxes L_{k+j}, j = 0..N ([`Self::model_error_sets`]
    /// as zonotopes).
    pub model_error: Vec<State>,
    /// [r_x, r_y] per j: the row sums of |G_{X_{k+j}}| (5.71, absolute values).
    pub tightening: Vec<[f64; 2]>,
    /// The obstacle rows (a, β), a·p ≤ β on X_{k+j}, per j = 0..N then per obstacle (two
    /// per obstacle with the swept rows: β then already has the motion and the bulge in it).
    pub separators: Vec<(Point, f64)>,
    /// The bulge added to each wall row, per j = 0..N then per wall (zeros without the swept
    /// rows).
    pub wall_bulge: Vec<f64>,
    /// The least room (m) the passive-safety rows leave at the returned plan (+∞ without
    /// them or without a plan): 0 when one is active.
    pub passive_slack: f64,
    /// The objective of (4.5) at the returned plan, constant terms included.
    pub cost: Option<f64>,
    /// The solver that produced the outcome.
    pub solver: QpSolverKind,
    /// The active-set or Riccati solver that reported a numerical failure, when Clarabel
    /// solved instead.
    pub fell_back: Option<QpSolverKind>,
    /// Clarabel solved, its point could not be polished on its active set (not primal
    /// feasible to 1e-12 or a wrong-signed multiplier), and the dual active-set method
    /// from that guess failed too: Clarabel's own point is returned.
    pub polish_refused: bool,
    pub iterations: u32,
    pub solve_time_us: f64,
}

/// One wall constraint row per horizon step: p_axis ≤ bound (upper) or p_axis ≥ bound.
#[derive(Debug, Clone, Copy, PartialEq)]
struct WallRow {
    axis: usize,
    upper: bool,
    bound: f64,
}

/// The walls that exist, in the order x_max, x_min, y_max, y_min (the order of the rows).
fn wall_rows(walls: &Walls) -> Vec<WallRow> {
    [
        (walls.x_max, 0, true),
        (walls.x_min, 0, false),
        (walls.y_max, 1, true),
        (walls.y_min, 1, false),
    ]
    .into_iter()
    .filter_map(|(bound, axis, upper)| bound.map(|bound| WallRow { axis, upper, bound }))
    .collect()
}

/// Entries of A_k treated as structural (the rest are identically zero for the unicycle).
const A_PATTERN: [(usize, usize); 5] = [(0, 0), (1, 1), (2, 2), (0, 2), (1, 2)];
/// Entries of B_k treated as structural.
const B_PATTERN: [(usize, usize); 5] = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 1)];

/// What a session fixes of the planning QP: horizon N, walls, weights, U and the wall
/// margin, hence the variables, the rows, P and the cones. [`QpLayout::assemble`] fills in
/// one step's q and b, [`QpLayout::a_matrix`] its A; A's sparsity pattern is the same at
/// every step, so a solver built from one step's data can be updated with another's.
///
/// Variables z = [dx_0, …, dx_N, du_0, …, du_{N−1}]; rows: dx_0 = x_k − x* and the N model
/// equations (zero cone, 3(N + 1) rows), then per j = 0..N the wall rows and one row per
/// obstacle (two with the swept rows, [`QpLayout::with_swept`]), then the four input bounds
/// per j = 0..N−1 (nonnegative cone).
#[derive(Debug, Clone)]
pub struct QpLayout {
    horizon: usize,
    weights: Weights,
    limits: InputBox,
    wall_margin: f64,
    rows: Vec<WallRow>,
    /// The walls as unit half-planes a·p ≤ b (the passive rows' form of `rows`).
    wall_planes: Vec<(Point, f64)>,
    obstacles: Vec<Obstacle>,
    /// The swept rows (two rows per obstacle and step, the bulge on every row).
    swept: bool,
    /// Passive safety as a constraint ([`super::fail_safe`]) with h and u*, and how many
    /// rows it adds (after the state rows, before the input bounds).
    passive: Option<(PassiveSafety, f64, Input)>,
    passive_rows: usize,
    /// The vehicle's body: every row covers it (docs/footprint.md).
    footprint: Footprint,
    /// Acceleration limits with h ([`super::acceleration`]): 4N rows after the passive
    /// ones, and the last applied input the first is limited against.
    acceleration: Option<(AccelerationLimits, f64, Input)>,
    previous_input: Option<Input>,
    /// An Ackermann vehicle's steering limit ([`super::steering`]): κ and the direction of
    /// each step, 2N rows after the acceleration ones.
    steering: Option<(f64, Vec<f64>)>,
    cones: Vec<SupportedConeT<f64>>,
}

/// One step's data of the QP (4.5) with (5.68)–(5.71) in Clarabel's form
/// min ½ z'Pz + q'z s.t. A z + s = b, s ∈ {0}^{3(N+1)} × R_+^m; P and the cones are the
/// [`QpLayout`]'s, A is [`QpLayout::a_matrix`] (built only when Clarabel solves).
#[derive(Debug, Clone)]
pub struct QpProblem {
    /// q: 2 W_j (x* − p_ref) on the position of dx_j (the cost's constant aside).
    pub q: Vec<f64>,
    /// b: dx_0, the drift of each step (5.68), the walls tightened by r_j (5.71) and the
    /// margin, the obstacle half-planes tightened the same way, the input bounds.
    pub b: Vec<f64>,
    /// G_{X_{k+j}}, j = 0..N (5.70).
    pub generators: Vec<DMatrix<f64>>,
    /// [r_x, r_y] per j: the row sums of |G_{X_{k+j}}| (5.71).
    pub tightening: Vec<[f64; 2]>,
    /// The obstacle rows (a, β) chosen per j = 0..N, then per obstacle (see
    /// [`QpResult::separators`]).
    pub separators: Vec<(Point, f64)>,
    /// The bulge added to each wall row, per j = 0..N then per wall.
    pub wall_bulge: Vec<f64>,
    /// The passive-safety rows over (dx_j, du_j) ([`super::fail_safe`]); their bounds are
    /// also in `b`, after the state rows.
    pub passive: Vec<ExtraRow>,
    /// The acceleration limits' rows ([`super::acceleration`]), after the passive ones.
    pub acceleration: Vec<ExtraRow>,
    /// dx_0 = c(X_k) − x*.
    pub dx0: State,
}

impl QpResult {
    /// L_{k+j}, j = 0..N, as zonotopes (centred boxes).
    pub fn model_error_sets(&self) -> Vec<Zonotope> {
        self.model_error.iter().map(model_error_set).collect()
    }
}

impl StepData<'_> {
    /// The bounds on du_j: the step's own, or U (5.64).
    pub fn input_box(&self, j: usize, limits: &InputBox) -> InputBox {
        self.input_bounds.map_or(*limits, |b| b[j])
    }
}

impl QpLayout {
    pub fn new(
        horizon: usize,
        world: &World,
        weights: Weights,
        limits: InputBox,
        wall_margin: f64,
    ) -> Self {
        let rows = wall_rows(&world.walls);
        let wall_planes = rows
            .iter()
            .map(|w| {
                let s = if w.upper { 1.0 } else { -1.0 };
                let a = if w.axis == 0 { [s, 0.0] } else { [0.0, s] };
                (a, s * w.bound)
            })
            .collect();
        let mut layout = Self {
            horizon,
            weights,
            limits,
            wall_margin,
            rows,
            wall_planes,
            obstacles: world.obstacles.clone(),
            swept: false,
            passive: None,
            passive_rows: 0,
            footprint: world.footprint.clone(),
            acceleration: None,
            previous_input: None,
            steering: None,
            cones: Vec::new(),
        };
        layout.set_cones();
        layout
    }

    /// With `swept`, the swept rows of docs/obstacles.md ("Between the samples"): every
    /// instant of every predicted step is clear, not only the samples, and X_{k+N} admits
    /// the certified stop. Off by default here; the planner switches it on from
    /// [`crate::core::config::PlannerConfig::swept_rows`].
    pub fn with_swept(mut self, swept: bool) -> Self {
        self.swept = swept;
        self.set_cones();
        self
    }

    /// With passive safety as a constraint for steps of `h` s about u* = `u_op`
    /// ([`super::fail_safe`]): its rows follow the state rows. `None` removes them.
    pub fn with_passive(mut self, passive: Option<PassiveSafety>, h: f64, u_op: Input) -> Self {
        self.passive_rows = passive.as_ref().map_or(0, |p| {
            row_count(p, self.horizon, h, &u_op, self.rows.len(), &self.obstacles)
        });
        self.passive = passive.map(|p| (p, h, u_op));
        self.set_cones();
        self
    }

    /// Rows of passive safety (0 without it).
    pub fn passive_rows(&self) -> usize {
        self.passive_rows + self.brake_rows()
    }

    /// With acceleration limits for steps of `h` s ([`super::acceleration`]); `None`
    /// removes them.
    pub fn with_acceleration(
        mut self,
        limits: Option<AccelerationLimits>,
        h: f64,
        u_op: Input,
    ) -> Self {
        self.acceleration = limits.map(|l| (l, h, u_op));
        self.set_cones();
        self
    }

    /// The last applied input, which the first input's acceleration rows are against
    /// (`None`: the first input is free).
    pub fn set_previous_input(&mut self, previous: Option<Input>) {
        self.previous_input = previous;
    }

    /// With the steering limit |ω| ≤ κ|v| of an Ackermann vehicle
    /// ([`super::steering`]), every step forward until [`Self::set_directions`]; `None`
    /// removes it.
    pub fn with_steering(mut self, kappa: Option<f64>) -> Self {
        self.steering = kappa.map(|k| (k, vec![1.0; self.horizon]));
        self.set_cones();
        self
    }

    /// The direction (+1 forward, −1 reverse) of each step's steering rows from the next
    /// solve on (the pattern stays); ignored without a steering limit.
    pub fn set_directions(&mut self, directions: &[f64]) {
        if let Some((_, s)) = &mut self.steering {
            for (slot, &d) in s.iter_mut().zip(directions) {
                *slot = d;
            }
        }
    }

    fn steering_rows(&self) -> usize {
        self.steering
            .as_ref()
            .map_or(0, |_| steering::row_count(self.horizon))
    }

    fn acceleration_rows(&self) -> usize {
        let braking = if self.brakes() {
            self.rows.len() + self.obstacles.len()
        } else {
            0
        };
        self.acceleration
            .map_or(0, |_| acceleration::row_count(self.horizon) + braking)
    }

    /// Whether the plan ends in a braking stop ([`acceleration::Braking`]): swept rows,
    /// limits that brake (a_min < 0), and a stop in U.
    fn brakes(&self) -> bool {
        self.swept
            && self
                .acceleration
                .is_some_and(|(l, _, u_op)| l.linear[0] < 0.0 && can_stop(&u_op, &self.limits))
    }

    /// The braking rows of the terminal set (docs/acceleration-limits.md, "The stop"): per
    /// wall and obstacle, a·dx_N + slope·dv_{N−1} ≤ β − (the set's support, the body's
    /// reach, the margin, a·x*, slope·v*, offset), β the obstacle's half-plane over the stop
    /// horizon and the braking time.
    fn braking_rows(
        &self,
        step: &StepData<'_>,
        generators: &[DMatrix<f64>],
        limits: &AccelerationLimits,
        h: f64,
        out: &mut Vec<ExtraRow>,
    ) {
        let n = self.horizon;
        let stop = stop_horizon(n, h);
        self.brake_rows_at(
            step,
            generators,
            limits,
            h,
            n,
            |braking| stop + braking.time,
            out,
        );
    }

    /// The rows of the `brake` failure (docs/acceleration-limits.md, "The brake failure"):
    /// from every X_{k+j}, j = 0..N, braking from u_{k+j−1} keeps the vehicle within
    /// d(v_{k+j−1}) of the set, clear for the failure horizon T.
    fn brake_failure_rows(
        &self,
        step: &StepData<'_>,
        generators: &[DMatrix<f64>],
        limits: &AccelerationLimits,
        h: f64,
        horizon: f64,
        out: &mut Vec<ExtraRow>,
    ) {
        for j in 0..=self.horizon {
            self.brake_rows_at(step, generators, limits, h, j, |_| horizon, out);
        }
    }

    /// What this layout's passive-safety rows of every QP from X_k = `state` at `time`
    /// share ([`Rooms`]; `None` without passive safety).
    pub fn passive_rooms(&self, state: &Zonotope, time: f64) -> Option<Rooms> {
        let (config, h, _) = self.passive.as_ref()?;
        let walls = self.wall_half_planes();
        let fs = self.fail_safe(config, walls);
        Some(Rooms::new(&fs, state, time, (self.horizon, *h)))
    }

    /// The passive-safety rows' data for this layout's walls `walls` and obstacles.
    fn fail_safe<'a>(
        &'a self,
        config: &'a PassiveSafety,
        walls: &'a [(Point, f64)],
    ) -> FailSafe<'a> {
        FailSafe {
            passive: config,
            walls,
            obstacles: &self.obstacles,
            // The continuations' headings are not tracked: the body at any heading (F4).
            margin: self.wall_margin + self.footprint.reach(),
        }
    }

    /// The rows of [`FailSafe::rows`] for this layout's walls and obstacles, the
    /// continuations bounded over the input boxes `boxes`.
    fn fail_safe_rows(
        &self,
        config: &PassiveSafety,
        step: &StepData<'_>,
        boxes: &[InputBox],
        generators: &[impl Borrow<DMatrix<f64>>],
        out: &mut Vec<ExtraRow>,
    ) {
        let walls = self.wall_half_planes();
        self.fail_safe(config, walls)
            .rows(step, boxes, generators, out);
        debug_assert_eq!(out.len(), self.passive_rows);
    }

    /// The least room (m) the passive-safety rows bounded over `boxes` leave at the plan of
    /// `qp` (its sets' generators, its inputs): the check of a plan whose continuations the
    /// QP bounded over smaller boxes than those its inputs span (+∞ without passive safety
    /// or a plan). The acceleration failure's rows hold over the QP's own boxes and are
    /// not rebuilt.
    pub fn passive_slack_over(
        &self,
        step: &StepData<'_>,
        boxes: &[InputBox],
        qp: &QpResult,
    ) -> f64 {
        let (Some((config, _, _)), Some(sets), Some(controls)) =
            (&self.passive, &qp.predicted, &qp.controls)
        else {
            return f64::INFINITY;
        };
        let generators: Vec<&DMatrix<f64>> = sets.iter().map(Zonotope::generators).collect();
        let mut rows = Vec::with_capacity(self.passive_rows);
        self.fail_safe_rows(config, step, boxes, &generators, &mut rows);
        let (x_op, u_op) = (step.x_op, step.u_op);
        let at = |j: usize| {
            controls
                .get(j)
                .map_or([0.0, 0.0], |u| [u[0] - u_op[0], u[1] - u_op[1]])
        };
        rows.iter()
            .map(|row| {
                let c = sets[row.step].center();
                let dx = [c[0] - x_op[0], c[1] - x_op[1], c[2] - x_op[2]];
                row.room(dx, at(row.step), at(row.step.wrapping_sub(1)))
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn brake_rows(&self) -> usize {
        let brakes = self.acceleration.is_some_and(|(l, _, _)| l.linear[0] < 0.0);
        let listed = self
            .passive
            .as_ref()
            .is_some_and(|(p, _, _)| p.has(FailureMode::Brake));
        if brakes && listed {
            (self.horizon + 1) * (self.rows.len() + self.obstacles.len())
        } else {
            0
        }
    }

    /// One row per wall and obstacle: every state of X_{k+j} that brakes at a_min from the
    /// speed of u_{k+j−1} (a variable for j ≥ 1; at j = 0 the last applied input, or the
    /// fastest of U when none is known) stays clear over `horizon(braking)` seconds:
    /// a·dx_j + slope·dv_{j−1} ≤ β − (support, reach, margin, a·x*, slope·v*, offset).
    #[allow(clippy::too_many_arguments)]
    fn brake_rows_at(
        &self,
        step: &StepData<'_>,
        generators: &[DMatrix<f64>],
        limits: &AccelerationLimits,
        h: f64,
        j: usize,
        horizon: impl Fn(&acceleration::Braking) -> f64,
        out: &mut Vec<ExtraRow>,
    ) {
        let (u_op, x_op) = (step.u_op, step.x_op);
        // The speed before step j: a variable of the box of u_{j−1}, or data at j = 0.
        let (lo, hi, variable) = if j > 0 {
            let b = step.input_box(j - 1, &self.limits);
            (u_op[0] + b.lo[0], u_op[0] + b.hi[0], true)
        } else if let Some(p) = self.previous_input {
            (p[0], p[0], false)
        } else {
            let b = step.input_box(0, &self.limits);
            let v = (u_op[0] + b.lo[0]).abs().max((u_op[0] + b.hi[0]).abs());
            (-v, v, false)
        };
        let Some(braking) = acceleration::Braking::new(limits, h, lo, hi) else {
            return;
        };
        // At j = 0 the speed is data: the bound's largest value over [lo, hi].
        let (slope, offset) = if variable {
            (braking.slope, braking.offset + braking.slope * u_op[0])
        } else {
            (0.0, braking.distance(lo).max(braking.distance(hi)))
        };
        let farthest = braking.distance(lo).max(braking.distance(hi));
        let g = &generators[j];
        let reach = self.footprint.reach();
        let c = step.state.center();
        let at = step
            .expected
            .and_then(|e| e.get(j).copied())
            .unwrap_or([c[0], c[1]]);
        let t_j = step.time + j as f64 * h;
        let span = horizon(&braking);
        let walls = self.wall_half_planes();
        let obstacles = self.obstacles.iter().map(|o| {
            o.stop_separator(t_j, span, at, |d| position_support(g, d) + reach + farthest)
        });
        for (a, beta) in walls.iter().copied().chain(obstacles) {
            let bound = beta
                - self.wall_margin
                - reach
                - position_support(g, a)
                - (a[0] * x_op[0] + a[1] * x_op[1])
                - offset;
            out.push(ExtraRow {
                step: j,
                state: [a[0], a[1], 0.0],
                input: [0.0; 2],
                previous: [slope, 0.0],
                bound,
            });
        }
    }

    /// Rows over (dx_j, du_j) beyond the stage rows: passive safety's, then the
    /// acceleration limits' and the steering limit's.
    pub fn extra_rows(&self) -> usize {
        self.passive_rows() + self.acceleration_rows() + self.steering_rows()
    }

    /// The walls as unit half-planes a·p ≤ b, in row order.
    fn wall_half_planes(&self) -> &[(Point, f64)] {
        &self.wall_planes
    }

    fn set_cones(&mut self) {
        let n_zero = 3 * (self.horizon + 1);
        let n_ineq =
            self.rows_per_step() * (self.horizon + 1) + self.extra_rows() + 4 * self.horizon;
        self.cones = vec![
            SupportedConeT::ZeroConeT(n_zero),
            SupportedConeT::NonnegativeConeT(n_ineq),
        ];
    }

    pub fn swept(&self) -> bool {
        self.swept
    }

    /// Obstacle rows per predicted step: one per obstacle, two with the swept rows.
    fn obstacle_rows(&self) -> usize {
        self.obstacles.len() * if self.swept { 2 } else { 1 }
    }

    /// Rows per predicted step: the walls, then the obstacles.
    pub fn rows_per_step(&self) -> usize {
        self.rows.len() + self.obstacle_rows()
    }

    /// The normals of the state rows of step j in row order (walls, then the obstacle
    /// half-planes of `separators`): row i of step j is normal · p_j ≤ b of that row.
    fn state_row_normals<'a>(
        &'a self,
        separators: &'a [(Point, f64)],
        j: usize,
    ) -> impl Iterator<Item = Point> + 'a {
        let m = self.obstacle_rows();
        let walls = self.rows.iter().map(|w| {
            let s = if w.upper { 1.0 } else { -1.0 };
            if w.axis == 0 {
                [s, 0.0]
            } else {
                [0.0, s]
            }
        });
        walls.chain(separators[j * m..(j + 1) * m].iter().map(|(a, _)| *a))
    }

    /// The least room (m) a wall or obstacle row of steps 1..N leaves at the plan of `qp`:
    /// the bound less the predicted set's support and the margin (0 when the row is active,
    /// +∞ without rows or without a plan). Row j = 0 is X_k itself, which no plan moves.
    pub fn least_row_slack(&self, qp: &QpResult) -> f64 {
        let Some(predicted) = &qp.predicted else {
            return f64::INFINITY;
        };
        let m = self.obstacle_rows();
        let mut least = f64::INFINITY;
        for (j, set) in predicted.iter().enumerate().skip(1) {
            let c = set.center();
            let nw = self.rows.len();
            let bounds = self.rows.iter().enumerate().map(|(i, w)| {
                let sign = if w.upper { 1.0 } else { -1.0 };
                sign * w.bound - qp.wall_bulge.get(j * nw + i).copied().unwrap_or(0.0)
            });
            let offsets = qp.separators[j * m..(j + 1) * m]
                .iter()
                .map(|(_, beta)| *beta);
            for (a, b) in self
                .state_row_normals(&qp.separators, j)
                .zip(bounds.chain(offsets))
            {
                let support = a[0] * c[0] + a[1] * c[1] + position_support(set.generators(), a);
                least = least.min(b - support - self.wall_margin);
            }
        }
        least
    }

    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Length of z.
    pub fn n_vars(&self) -> usize {
        3 * (self.horizon + 1) + 2 * self.horizon
    }

    /// Rows of A (length of b).
    pub fn n_rows(&self) -> usize {
        3 * (self.horizon + 1)
            + self.rows_per_step() * (self.horizon + 1)
            + self.extra_rows()
            + 4 * self.horizon
    }

    fn ix(j: usize) -> usize {
        3 * j
    }

    /// Index of du_j in z.
    pub fn input_index(&self, j: usize) -> usize {
        3 * (self.horizon + 1) + 2 * j
    }

    /// P of ½ z'Pz (built on each call: only Clarabel reads it, once per solver).
    pub fn p(&self) -> CscMatrix<f64> {
        cost_matrix(self.horizon, &self.weights)
    }

    pub fn cones(&self) -> &[SupportedConeT<f64>] {
        &self.cones
    }

    pub fn weights(&self) -> &Weights {
        &self.weights
    }

    pub fn limits(&self) -> &InputBox {
        &self.limits
    }

    /// A of `problem` (assembled from `step`) as a Clarabel matrix. Only Clarabel reads A:
    /// the active-set and Riccati paths take the models and row normals directly.
    pub fn a_matrix(&self, step: &StepData<'_>, problem: &QpProblem) -> CscMatrix<f64> {
        self.constraint_triplets(
            step.models,
            &problem.separators,
            (&problem.passive, &problem.acceleration),
        )
        .into_csc(self.n_rows(), self.n_vars())
    }

    /// The constraint matrix as triplets, always in the same order and pattern: the model
    /// equations dx_{j+1} − A_j dx_j − B_j du_j = offset_j of (5.68), the wall rows, the
    /// passive-safety rows, the input bounds. Each obstacle row stores both entries of its
    /// normal, zeros included, and each passive row all five of (dx_j, du_j) (three at N).
    fn constraint_triplets(
        &self,
        models: &[StepModel],
        separators: &[(Point, f64)],
        (passive, acceleration): (&[ExtraRow], &[ExtraRow]),
    ) -> Triplets {
        let n = self.horizon;
        let m = self.obstacle_rows();
        let mut t =
            Triplets::with_capacity(3 + 13 * n + (self.rows.len() + 2 * m) * (n + 1) + 4 * n);
        for i in 0..3 {
            t.push(i, Self::ix(0) + i, 1.0);
        }
        for j in 0..n {
            let r0 = 3 + 3 * j;
            for i in 0..3 {
                t.push(r0 + i, Self::ix(j + 1) + i, 1.0);
            }
            for &(i, l) in &A_PATTERN {
                t.push(r0 + i, Self::ix(j) + l, -models[j].a[(i, l)]);
            }
            for &(i, l) in &B_PATTERN {
                t.push(r0 + i, self.input_index(j) + l, -models[j].b[(i, l)]);
            }
        }
        let mut r = 3 * (n + 1);
        for j in 0..=n {
            for w in &self.rows {
                t.push(r, Self::ix(j) + w.axis, if w.upper { 1.0 } else { -1.0 });
                r += 1;
            }
            for (a, _) in &separators[j * m..(j + 1) * m] {
                t.push(r, Self::ix(j), a[0]);
                t.push(r, Self::ix(j) + 1, a[1]);
                r += 1;
            }
        }
        for row in passive.iter().chain(acceleration) {
            for (i, &v) in row.state.iter().enumerate() {
                t.push(r, Self::ix(row.step) + i, v);
            }
            if row.step < n {
                for (i, &v) in row.input.iter().enumerate() {
                    t.push(r, self.input_index(row.step) + i, v);
                }
            }
            if row.step > 0 && row.previous != [0.0; 2] {
                for (i, &v) in row.previous.iter().enumerate() {
                    t.push(r, self.input_index(row.step - 1) + i, v);
                }
            }
            r += 1;
        }
        for j in 0..n {
            for k in 0..2 {
                t.push(r, self.input_index(j) + k, 1.0);
                t.push(r + 1, self.input_index(j) + k, -1.0);
                r += 2;
            }
        }
        t
    }

    /// The QP (4.5) of one step: the sets X_{k+j} (5.70) from X_k and L_{k+j}, the
    /// tightened walls (5.71), the delta model (5.68) as equality rows, the obstacle
    /// half-planes tightened by the support of X_{k+j}, the input bounds.
    pub fn assemble(&self, step: &StepData<'_>, reference: &Reference) -> QpProblem {
        let n = self.horizon;
        let x_k = step.state.center();
        let x_op = step.x_op;
        let dx0 = State::new(x_k[0], x_k[1], x_k[2]) - x_op;

        // G_{X_{k+j}} (5.70) and the tightening r_j (5.71, absolute row sums).
        let generators =
            predicted_generators_varying(step.state.generators(), step.models, step.model_error);
        let tightening: Vec<[f64; 2]> = generators
            .iter()
            .map(|g| {
                let r = |i: usize| g.row(i).iter().map(|x| x.abs()).sum::<f64>();
                [r(0), r(1)]
            })
            .collect();

        // q: 2 W_j (C x* − p_ref) on the position of dx_j; constant of the cost aside.
        let mut q = vec![0.0; self.n_vars()];
        for j in 0..=n {
            let w = if j < n {
                self.weights.position
            } else {
                self.weights.terminal
            };
            let target = reference.at(j);
            for i in 0..2 {
                q[Self::ix(j) + i] = 2.0 * w[i] * (x_op[i] - target[i]);
            }
        }

        // b: dx_0, drift per step, walls, input bounds.
        let mut b = vec![0.0; self.n_rows()];
        b[..3].copy_from_slice(dx0.as_slice());
        for j in 0..n {
            b[3 + 3 * j..6 + 3 * j].copy_from_slice(step.models[j].offset.as_slice());
        }
        let mut r = 3 * (n + 1);
        let margin = self.wall_margin;
        let (mut separators, mut wall_bulge) = if self.swept {
            self.swept_separators(step, &generators)
        } else {
            (
                self.separators(step, &generators),
                vec![0.0; (n + 1) * self.rows.len()],
            )
        };
        if !self.footprint.is_point() {
            self.cover_footprint(step, &generators, &mut separators, &mut wall_bulge);
        }
        let m = self.obstacle_rows();
        for (j, tj) in tightening.iter().enumerate() {
            for (i, w) in self.rows.iter().enumerate() {
                let rad = tj[w.axis] + wall_bulge[j * self.rows.len() + i];
                b[r] = if w.upper {
                    w.bound - rad - margin - x_op[w.axis]
                } else {
                    -(w.bound + rad + margin - x_op[w.axis])
                };
                r += 1;
            }
            // a·(x* + dx_j) + h_{X}(a) ≤ β − margin, h the support of the generators.
            for &(a, beta) in &separators[j * m..(j + 1) * m] {
                let support = position_support(&generators[j], a);
                b[r] = beta - support - margin - (a[0] * x_op[0] + a[1] * x_op[1]);
                r += 1;
            }
        }
        let mut passive = Vec::with_capacity(self.passive_rows());
        if let Some((config, _, _)) = &self.passive {
            let own: Vec<InputBox>;
            let boxes = match step.passive_bounds {
                Some(b) => b,
                None => {
                    own = (0..n).map(|j| step.input_box(j, &self.limits)).collect();
                    &own
                }
            };
            self.fail_safe_rows(config, step, boxes, &generators, &mut passive);
            if let (true, Some((limits, h, _))) = (self.brake_rows() > 0, &self.acceleration) {
                self.brake_failure_rows(
                    step,
                    &generators,
                    limits,
                    *h,
                    config.horizon,
                    &mut passive,
                );
            }
            debug_assert_eq!(passive.len(), self.passive_rows());
            for row in &passive {
                b[r] = row.bound;
                r += 1;
            }
        }
        let mut accel = Vec::with_capacity(self.acceleration_rows() + self.steering_rows());
        if let Some((limits, h, _)) = &self.acceleration {
            acceleration::rows(
                limits,
                *h,
                n,
                step.u_op,
                self.previous_input.as_ref(),
                &mut accel,
            );
            if self.brakes() {
                self.braking_rows(step, &generators, limits, *h, &mut accel);
            }
            debug_assert_eq!(accel.len(), self.acceleration_rows());
        }
        if let Some((kappa, directions)) = &self.steering {
            steering::rows(*kappa, directions, step.u_op, &mut accel);
        }
        for row in &accel {
            b[r] = row.bound;
            r += 1;
        }
        for j in 0..n {
            let bj = step.input_box(j, &self.limits);
            b[r] = bj.hi[0];
            b[r + 1] = -bj.lo[0];
            b[r + 2] = bj.hi[1];
            b[r + 3] = -bj.lo[1];
            r += 4;
        }

        QpProblem {
            q,
            b,
            generators,
            tightening,
            separators,
            wall_bulge,
            passive,
            acceleration: accel,
            dx0,
        }
    }

    /// The swept rows (docs/obstacles.md, "Between the samples") of every step j = 0..N,
    /// j-major, two per obstacle: [the end of step j − 1's shared half-plane, the start of
    /// step j's], each β less the bulge B_j of its step; at j = 0 the first is the
    /// sample-time half-plane of X_k (data: the QP only checks it), at j = N the second is
    /// the terminal stop row (X_{k+N} clear of the obstacle over the stop horizon with the
    /// vehicle still; the sample-time row at t_{k+N} where U has no stop). Also the bulge of
    /// each wall row per step: max(B_{j−1}, B_j). The start of step 0 is X_k, data: its rows
    /// carry no bulge and the end of step 0 carries `first_step_margin` of X_k's own room
    /// instead of B_0 (docs/obstacles.md, "The first step").
    fn swept_separators(
        &self,
        step: &StepData<'_>,
        generators: &[DMatrix<f64>],
    ) -> (Vec<(Point, f64)>, Vec<f64>) {
        let n = self.horizon;
        let m = self.obstacles.len();
        let h = step.step;
        let c = step.state.center();
        let here = [c[0], c[1]];
        let at = |j: usize| {
            step.expected
                .and_then(|e| e.get(j).copied())
                .unwrap_or(here)
        };
        let time = |j: usize| step.time + j as f64 * h;
        let bulge: Vec<f64> = (0..n)
            .map(|j| bulge_over(h, step.u_op, &step.input_box(j, &self.limits)))
            .collect();
        let nw = self.rows.len();
        let mut wall_bulge = vec![0.0_f64; (n + 1) * nw];
        for (i, w) in self.rows.iter().enumerate() {
            let extent: f64 = generators[0].row(w.axis).iter().map(|g| g.abs()).sum();
            let room = if w.upper {
                w.bound - c[w.axis] - extent
            } else {
                c[w.axis] - extent - w.bound
            };
            for (j, &bj) in bulge.iter().enumerate() {
                let end = if j == 0 {
                    first_step_margin(room, bj)
                } else {
                    wall_bulge[j * nw + i] = wall_bulge[j * nw + i].max(bj);
                    bj
                };
                wall_bulge[(j + 1) * nw + i] = wall_bulge[(j + 1) * nw + i].max(end);
            }
        }
        let stop = if can_stop(step.u_op, &self.limits) {
            stop_horizon(n, h)
        } else {
            0.0
        };
        let mut out = vec![([0.0, 0.0], 0.0); 2 * m * (n + 1)];
        for (i, o) in self.obstacles.iter().enumerate() {
            let first = o.separator(time(0), here, |d| position_support(&generators[0], d));
            out[2 * i] = first;
            for j in 0..n {
                let (a, start, end) = o.swept_separator(
                    time(j),
                    h,
                    at(j),
                    at(j + 1),
                    |d| position_support(&generators[j], d),
                    |d| position_support(&generators[j + 1], d),
                );
                let margin = if j == 0 {
                    let room =
                        start - (a[0] * c[0] + a[1] * c[1]) - position_support(&generators[0], a);
                    out[2 * i + 1] = (a, start);
                    first_step_margin(room, bulge[0])
                } else {
                    out[2 * m * j + 2 * i + 1] = (a, start - bulge[j]);
                    bulge[j]
                };
                out[2 * m * (j + 1) + 2 * i] = (a, end - margin);
            }
            out[2 * m * n + 2 * i + 1] = o.stop_separator(time(n), stop, at(n), |d| {
                position_support(&generators[n], d)
            });
        }
        (out, wall_bulge)
    }

    /// Takes the body's room from every state row (docs/footprint.md (F1), (F2)): each wall
    /// row's and obstacle row's bound of step j loses the support of the footprint rotated
    /// over the headings Θ_j that step j's set can have under any plan of the input boxes
    /// ([`Self::heading_ranges`]); a swept row of step j holds over [t_{j−1}, t_{j+1}], so
    /// over the hull Θ_{j−1} ∪ Θ_j ∪ Θ_{j+1}; the terminal stop row over every heading (the
    /// braking input may turn).
    fn cover_footprint(
        &self,
        step: &StepData<'_>,
        generators: &[DMatrix<f64>],
        separators: &mut [(Point, f64)],
        wall_bulge: &mut [f64],
    ) {
        let n = self.horizon;
        let theta = self.heading_ranges(step, generators);
        let over = |j: usize| {
            if self.swept {
                theta[j.saturating_sub(1)]
                    .hull(&theta[j])
                    .hull(&theta[(j + 1).min(n)])
            } else {
                theta[j]
            }
        };
        let nw = self.rows.len();
        let m = self.obstacle_rows();
        let walls = self.wall_half_planes();
        for j in 0..=n {
            let headings = over(j);
            for (i, (a, _)) in walls.iter().enumerate() {
                wall_bulge[j * nw + i] += self.footprint.support(*a, headings);
            }
            for (r, (a, beta)) in separators[j * m..(j + 1) * m].iter_mut().enumerate() {
                let stop_row = self.swept && j == n && r % 2 == 1;
                let room = if stop_row {
                    self.footprint.reach()
                } else {
                    self.footprint.support(*a, headings)
                };
                *beta -= room;
            }
        }
    }

    /// Θ_j, j = 0..N: the headings of X_{k+j} under every plan of the input boxes: θ* plus
    /// the interval of dθ_j (dθ_0 = θ_k − θ*, dθ_{j+1} = A_j[2]·dx_j + B_j[2]·du_j + offset,
    /// A_j's θ row [0, 0, a] as for the unicycle, else every heading) plus the θ row sum of
    /// |G_{X_{k+j}}|.
    fn heading_ranges(&self, step: &StepData<'_>, generators: &[DMatrix<f64>]) -> Vec<Interval> {
        let every = Interval::new(0.0, std::f64::consts::TAU);
        let x_op = step.x_op;
        let mut d = Interval::point(step.state.center()[2] - x_op[2]);
        let mut out = Vec::with_capacity(self.horizon + 1);
        let mut bounded = true;
        for (j, g) in generators.iter().enumerate() {
            let spread: f64 = g.row(2).iter().map(|x| x.abs()).sum();
            let range = Interval::centered(x_op[2], spread).add(&d);
            out.push(if bounded && range.width().is_finite() {
                range
            } else {
                every
            });
            if j < self.horizon {
                let (model, du) = (&step.models[j], step.input_box(j, &self.limits));
                bounded &= model.a[(2, 0)] == 0.0 && model.a[(2, 1)] == 0.0;
                let scaled = |iv: Interval, s: f64| {
                    let (a, b) = (iv.lo * s, iv.hi * s);
                    Interval::new(a.min(b), a.max(b))
                };
                d = scaled(d, model.a[(2, 2)])
                    .add(&scaled(Interval::new(du.lo[0], du.hi[0]), model.b[(2, 0)]))
                    .add(&scaled(Interval::new(du.lo[1], du.hi[1]), model.b[(2, 1)]))
                    .shift(model.offset[2]);
            }
        }
        out
    }

    /// The obstacle half-planes of every predicted step, j-major: each obstacle at the
    /// step's time, facing the expected centre, with the predicted set's own extent.
    fn separators(&self, step: &StepData<'_>, generators: &[DMatrix<f64>]) -> Vec<(Point, f64)> {
        let c = step.state.center();
        let here = [c[0], c[1]];
        let mut out = Vec::with_capacity(self.obstacles.len() * generators.len());
        for (j, g) in generators.iter().enumerate() {
            let toward = step
                .expected
                .and_then(|e| e.get(j).copied())
                .unwrap_or(here);
            let t = step.time + j as f64 * step.step;
            for o in &self.obstacles {
                out.push(o.separator(t, toward, |d| position_support(g, d)));
            }
        }
        out
    }

    /// A fresh Clarabel solver for `problem` (assembled from `step`); `None` if Clarabel
    /// rejects the data.
    pub fn solver(
        &self,
        step: &StepData<'_>,
        problem: &QpProblem,
        settings: DefaultSettings<f64>,
    ) -> Option<DefaultSolver<f64>> {
        DefaultSolver::new(
            &self.p(),
            &problem.q,
            &self.a_matrix(step, problem),
            &problem.b,
            &self.cones,
            settings,
        )
        .ok()
    }

    /// `problem` (assembled by [`QpLayout::assemble`] from `step`) in the condensable form
    /// of [`crate::core::qp`]: the same models, weights, rows and bounds, written into `out`
    /// (its buffers are cleared and refilled, so a reused `out` does not allocate).
    pub fn fill_mpc_qp(&self, step: &StepData<'_>, problem: &QpProblem, out: &mut MpcQpData) {
        let (n, rps) = (self.horizon, self.rows_per_step());
        out.horizon = n;
        out.rows_per_step = rps;
        out.dx0 = problem.dx0;
        out.r = self.weights.input;
        out.a.clear();
        out.b.clear();
        out.c.clear();
        for m in step.models {
            out.a.push(m.a);
            out.b.push(m.b);
            out.c.push(m.offset);
        }
        out.w.clear();
        out.q.clear();
        out.rows.clear();
        out.bounds.clear();
        for j in 0..=n {
            let w = if j < n {
                self.weights.position
            } else {
                self.weights.terminal
            };
            out.w.push(w);
            out.q
                .push([problem.q[Self::ix(j)], problem.q[Self::ix(j) + 1]]);
            out.rows
                .extend(self.state_row_normals(&problem.separators, j));
            let first = 3 * (n + 1) + j * rps;
            out.bounds.extend_from_slice(&problem.b[first..first + rps]);
        }
        out.input_lo.clear();
        out.input_hi.clear();
        for j in 0..n {
            let bx = step.input_box(j, &self.limits);
            out.input_lo.push([bx.lo[0], bx.lo[1]]);
            out.input_hi.push([bx.hi[0], bx.hi[1]]);
        }
        out.extra.clear();
        out.extra.extend_from_slice(&problem.passive);
        out.extra.extend_from_slice(&problem.acceleration);
    }
}

/// max over ξ ∈ [−1, 1]^m of a·(G ξ) restricted to the position rows: Σ_i |a·g_i|.
pub fn position_support(g: &DMatrix<f64>, a: Point) -> f64 {
    g.column_iter()
        .map(|col| (a[0] * col[0] + a[1] * col[1]).abs())
        .sum()
}

/// P of ½ z'Pz: 2Q on p_j (j < N), 2Q_f on p_N, 2R on du_j (diagonal, upper triangle).
fn cost_matrix(horizon: usize, w: &Weights) -> CscMatrix<f64> {
    let mut t = Triplets::with_capacity(4 * horizon + 2);
    for j in 0..=horizon {
        let q = if j < horizon { w.position } else { w.terminal };
        t.push(3 * j, 3 * j, 2.0 * q[0]);
        t.push(3 * j + 1, 3 * j + 1, 2.0 * q[1]);
    }
    for j in 0..horizon {
        let iu = 3 * (horizon + 1) + 2 * j;
        t.push(iu, iu, 2.0 * w.input[0]);
        t.push(iu + 1, iu + 1, 2.0 * w.input[1]);
    }
    let n = 3 * (horizon + 1) + 2 * horizon;
    t.into_csc(n, n)
}

/// The MPC of one session: a [`QpLayout`] and a reusable solver.
pub struct Mpc {
    layout: QpLayout,
    settings: QpSettings,
    kind: QpSolverKind,
    fast: Option<FastPath>,
    polish: Option<ClarabelPolish>,
    solver: Option<DefaultSolver<f64>>,
    /// For each triplet of A (in generation order), its index in the CSC value array.
    a_permutation: Vec<usize>,
    a_values: Vec<f64>,
}

impl Mpc {
    pub fn new(
        horizon: usize,
        world: &World,
        weights: Weights,
        limits: InputBox,
        settings: QpSettings,
    ) -> Self {
        Self {
            layout: QpLayout::new(horizon, world, weights, limits, settings.wall_margin),
            settings,
            kind: QpSolverKind::Clarabel,
            fast: None,
            polish: None,
            solver: None,
            a_permutation: Vec::new(),
            a_values: Vec::new(),
        }
    }

    /// With the swept rows ([`QpLayout::with_swept`]); before the first solve (the
    /// solvers are sized for the layout's rows on first use).
    pub fn with_swept(mut self, swept: bool) -> Self {
        self.layout = self.layout.with_swept(swept);
        self.fast = None;
        self.polish = None;
        self.solver = None;
        self
    }

    /// With passive safety as a constraint ([`QpLayout::with_passive`]); before the first
    /// solve, and before [`Self::with_solver`].
    pub fn with_passive(mut self, passive: Option<PassiveSafety>, h: f64, u_op: Input) -> Self {
        self.layout = self.layout.with_passive(passive, h, u_op);
        self.fast = None;
        self.polish = None;
        self.solver = None;
        self
    }

    /// With acceleration limits ([`QpLayout::with_acceleration`]).
    pub fn with_acceleration(
        mut self,
        limits: Option<AccelerationLimits>,
        h: f64,
        u_op: Input,
    ) -> Self {
        self.layout = self.layout.with_acceleration(limits, h, u_op);
        self.fast = None;
        self.polish = None;
        self.solver = None;
        self
    }

    /// The last applied input for the next solve's acceleration rows (the pattern stays).
    pub fn set_previous_input(&mut self, previous: Option<Input>) {
        self.layout.set_previous_input(previous);
    }

    /// With an Ackermann vehicle's steering limit ([`QpLayout::with_steering`]).
    pub fn with_steering(mut self, kappa: Option<f64>) -> Self {
        self.layout = self.layout.with_steering(kappa);
        self.fast = None;
        self.polish = None;
        self.solver = None;
        self
    }

    /// The steering rows' direction per step for the next solve (the pattern stays).
    pub fn set_directions(&mut self, directions: &[f64]) {
        self.layout.set_directions(directions);
    }

    /// Plans with `kind` from the next solve on (`Auto` resolved here, once, from N). The
    /// Riccati method takes stage rows only: with passive-safety or acceleration rows
    /// `Auto` is the active-set method at every N (the service refuses a named `riccati`
    /// with them).
    pub fn with_solver(mut self, kind: QpSolverKind) -> Self {
        self.kind = kind.resolve(self.layout.horizon);
        if self.layout.extra_rows() > 0 && self.kind == QpSolverKind::Riccati {
            self.kind = QpSolverKind::ActiveSet;
        }
        self
    }

    /// The solver this MPC plans with (never `Auto`).
    pub fn solver_kind(&self) -> QpSolverKind {
        self.kind
    }

    pub fn horizon(&self) -> usize {
        self.layout.horizon
    }

    pub fn layout(&self) -> &QpLayout {
        &self.layout
    }

    /// Solves (4.5) for one step.
    pub fn solve(&mut self, step: &StepData<'_>, reference: &Reference) -> QpResult {
        let n = self.layout.horizon;
        let x_op = step.x_op;
        let problem = self.layout.assemble(step, reference);
        let mut solved = None;
        let layout = &self.layout;
        if matches!(self.kind, QpSolverKind::ActiveSet | QpSolverKind::Riccati) {
            let kind = self.kind;
            let path = self.fast.get_or_insert_with(|| FastPath::new(layout, kind));
            solved = path.solve(layout, step, &problem);
        }
        if solved.is_none() {
            let polish = self
                .polish
                .get_or_insert_with(|| ClarabelPolish::new(layout));
            layout.fill_mpc_qp(step, &problem, &mut polish.data);
        }
        let QpProblem {
            q,
            b,
            generators,
            tightening,
            separators,
            wall_bulge,
            passive,
            acceleration,
            dx0,
        } = problem;
        let (weights, limits, u_offset) = (
            self.layout.weights,
            self.layout.limits,
            self.layout.input_index(0),
        );
        let model_error = step.model_error.to_vec();
        let fell_back =
            (self.kind != QpSolverKind::Clarabel && solved.is_none()).then_some(self.kind);
        let mut polish_refused = false;
        let (solver, outcome, iterations, solve_time_us, solution) = match solved {
            Some((outcome, iterations, solve_time_us, du)) => {
                (self.kind, outcome, iterations, solve_time_us, du)
            }
            None => {
                let a = self.layout.constraint_triplets(
                    step.models,
                    &separators,
                    (&passive, &acceleration),
                );
                let built = self.load(a, q, b);
                let (outcome, iterations, solve_time_us, mut du) =
                    clarabel_solve(built, n, u_offset);
                if let (Some(d), Some(solver), Some(polish)) =
                    (du.as_mut(), self.solver.as_ref(), self.polish.as_mut())
                {
                    polish_refused = !polish.polish(solver, d);
                }
                (
                    QpSolverKind::Clarabel,
                    outcome,
                    iterations,
                    solve_time_us,
                    du,
                )
            }
        };
        // A solver that reports an optimum with a non-finite input (seen from Clarabel on a
        // QP whose input weight is zero and whose reference is 1e6 m away) failed: nothing
        // downstream may see a NaN plan.
        let finite = solution
            .as_ref()
            .is_none_or(|du| du.iter().all(|d| d.iter().all(|x| x.is_finite())));
        let (outcome, solution) = if finite {
            (outcome, solution)
        } else {
            (SolveOutcome::SolverFailure, None)
        };
        let (mut controls, mut predicted, mut cost) = (None, None, None);
        let mut passive_slack = f64::INFINITY;
        if let Some(mut du) = solution {
            // Clamp to U (the solver is feasible only to its tolerance), then rebuild the
            // centres from the model so that the returned sets are exactly (5.70).
            for (j, d) in du.iter_mut().enumerate() {
                *d = step.input_box(j, &limits).clamp(d);
            }
            let mut centres = Vec::with_capacity(n + 1);
            let mut dx = dx0;
            centres.push(dx + x_op);
            for (d, m) in du.iter().zip(step.models) {
                dx = m.a * dx + m.b * d + m.offset;
                centres.push(dx + x_op);
            }
            cost = Some(plan_cost(&centres, &du, reference, &weights));
            let at = |j: usize| du.get(j).map_or([0.0, 0.0], |d| [d[0], d[1]]);
            for row in &passive {
                let dx = centres[row.step] - x_op;
                let before = at(row.step.wrapping_sub(1));
                let room = row.room([dx[0], dx[1], dx[2]], at(row.step), before);
                passive_slack = passive_slack.min(room);
            }
            controls = Some(du.iter().map(|d| d + step.u_op).collect());
            // Sized up front: collecting into a `Result` would grow the vector.
            let mut sets = Vec::with_capacity(centres.len());
            for (c, g) in centres.iter().zip(generators) {
                match Zonotope::new(DVector::from_column_slice(c.as_slice()), g) {
                    Ok(z) => sets.push(z),
                    Err(_) => break,
                }
            }
            predicted = (sets.len() == centres.len()).then_some(sets);
        }
        QpResult {
            outcome,
            controls,
            predicted,
            model_error,
            tightening,
            separators,
            wall_bulge,
            passive_slack,
            cost,
            solver,
            fell_back,
            polish_refused,
            iterations,
            solve_time_us,
        }
    }

    /// Creates the solver on first use, or updates its data in place.
    fn load(
        &mut self,
        triplets: Triplets,
        q: Vec<f64>,
        b: Vec<f64>,
    ) -> Option<&mut DefaultSolver<f64>> {
        let (m, nv) = (self.layout.n_rows(), self.layout.n_vars());
        if self.solver.is_none() {
            // Learn where each triplet lands in the CSC value array by building once with
            // the triplet indices as values.
            let ids = Triplets::from_values(&triplets, |k| k as f64);
            let id_csc = ids.into_csc(m, nv);
            let mut perm = vec![0; id_csc.nzval.len()];
            for (pos, &id) in id_csc.nzval.iter().enumerate() {
                perm[id as usize] = pos;
            }
            self.a_permutation = perm;
            self.a_values = vec![0.0; id_csc.nzval.len()];
            let a = triplets.into_csc(m, nv);
            let settings = self.settings.clarabel()?;
            let solver =
                DefaultSolver::new(&self.layout.p(), &q, &a, &b, &self.layout.cones, settings)
                    .ok()?;
            self.solver = Some(solver);
            return self.solver.as_mut();
        }
        for (k, v) in triplets.values().iter().enumerate() {
            self.a_values[self.a_permutation[k]] = *v;
        }
        let solver = self.solver.as_mut()?;
        solver.update_A(&self.a_values).ok()?;
        solver.update_q(&q).ok()?;
        solver.update_b(&b).ok()?;
        Some(solver)
    }
}

/// Solves the loaded Clarabel problem: (outcome, iterations, solve time µs, du_j if optimal).
fn clarabel_solve(
    built: Option<&mut DefaultSolver<f64>>,
    n: usize,
    u_offset: usize,
) -> (SolveOutcome, u32, f64, Option<Vec<Input>>) {
    let Some(solver) = built else {
        return (SolveOutcome::SolverFailure, 0, 0.0, None);
    };
    // Clarabel adds up its timers over the life of a reused solver, which would inflate
    // `solve_time` and make `time_limit` fire after many steps: start each solve afresh.
    solver.timers = Some(clarabel::timers::Timers::default());
    solver.solve();
    let sol = &solver.solution;
    let outcome = classify(sol.status);
    let du = (outcome == SolveOutcome::Optimal).then(|| {
        (0..n)
            .map(|j| Input::new(sol.x[u_offset + 2 * j], sol.x[u_offset + 2 * j + 1]))
            .collect::<Vec<_>>()
    });
    (outcome, sol.iterations, sol.solve_time * 1e6, du)
}

/// The structure-exploiting path of one session (the active-set or the Riccati method):
/// the solver's workspace and the problem's buffers, sized once for the layout (so a
/// session's solves allocate nothing in the solver). The active-set method warm-starts
/// from the previous solve's active set.
struct FastPath {
    solver: FastSolver,
    data: MpcQpData,
}

enum FastSolver {
    ActiveSet(Box<QpWorkspace>),
    Riccati(Box<InteriorPoint>),
}

impl FastPath {
    fn new(layout: &QpLayout, kind: QpSolverKind) -> Self {
        let (n, rps, extra) = (layout.horizon, layout.rows_per_step(), layout.extra_rows());
        let solver = if kind == QpSolverKind::Riccati && extra == 0 {
            FastSolver::Riccati(Box::new(InteriorPoint::new(n, rps, IpmSettings::default())))
        } else {
            FastSolver::ActiveSet(Box::new(QpWorkspace::with_extra(
                n,
                rps,
                extra,
                Default::default(),
            )))
        };
        Self {
            solver,
            data: MpcQpData::with_extra_capacity(n, rps, extra),
        }
    }

    /// The step's QP, the same rows and bounds as Clarabel's: (outcome, iterations, solve
    /// time µs, du_j if optimal); `None` on a numerical failure, for Clarabel to solve
    /// instead.
    #[allow(clippy::type_complexity)]
    fn solve(
        &mut self,
        layout: &QpLayout,
        step: &StepData<'_>,
        problem: &QpProblem,
    ) -> Option<(SolveOutcome, u32, f64, Option<Vec<Input>>)> {
        layout.fill_mpc_qp(step, problem, &mut self.data);
        let started = Instant::now();
        let qp = self.data.view();
        let (status, iterations) = match &mut self.solver {
            FastSolver::ActiveSet(ws) => {
                let s = ws.solve(&qp, WarmStart::Previous);
                (s.status, s.iterations)
            }
            FastSolver::Riccati(ipm) => {
                let s = ipm.solve(&qp);
                (s.status, s.iterations)
            }
        };
        let solve_us = started.elapsed().as_secs_f64() * 1e6;
        let iterations = u32::try_from(iterations).unwrap_or(u32::MAX);
        match status {
            QpStatus::Optimal => {
                let du = (0..layout.horizon)
                    .map(|j| {
                        let d = match &self.solver {
                            FastSolver::ActiveSet(ws) => ws.du(j),
                            FastSolver::Riccati(ipm) => ipm.du(j),
                        };
                        Input::new(d[0], d[1])
                    })
                    .collect();
                Some((SolveOutcome::Optimal, iterations, solve_us, Some(du)))
            }
            QpStatus::Infeasible => Some((SolveOutcome::Infeasible, iterations, solve_us, None)),
            QpStatus::NumericalFailure => None,
        }
    }
}

/// Clarabel's answer made exact (the polish of [`crate::core::qp::polish`]): the rows
/// whose multiplier exceeds their slack in Clarabel's solution are taken as active and the
/// QP is solved with them as equalities by a direct factorisation; the polished inputs
/// replace Clarabel's only if they form a verified KKT point. Clarabel stops at its
/// tolerance (about 1e-9 in the inputs), which a closed loop amplifies; the polished point
/// is the optimum to rounding, so the solvers' sessions agree.
///
/// Where no repaired guess polishes (a degenerate vertex: dependent active rows, or rows
/// active only at Clarabel's tolerance), the dual active-set method finishes from the
/// guess, as the Riccati path does: a few dual steps from a nearly right active set, and
/// again the optimum to rounding. Only when that fails too is Clarabel's point kept.
struct ClarabelPolish {
    data: MpcQpData,
    rows: StageRows,
    polisher: Polisher,
    /// The active guess, repaired between polishes.
    guess: Vec<bool>,
    finish: QpWorkspace,
    /// The guess as constraint ids, the finish's warm start.
    guess_ids: Vec<usize>,
}

/// Repairs of a refused guess before Clarabel's own point is kept.
const CLARABEL_POLISH_REPAIRS: usize = 8;

impl ClarabelPolish {
    fn new(layout: &QpLayout) -> Self {
        let (n, rps, extra) = (layout.horizon, layout.rows_per_step(), layout.extra_rows());
        let numbering = ConstraintNumbering {
            horizon: n,
            rows_per_step: rps,
        };
        let ids = numbering.n_constraints() + extra;
        Self {
            data: MpcQpData::with_extra_capacity(n, rps, extra),
            rows: StageRows::new(numbering),
            polisher: Polisher::new(numbering),
            guess: vec![false; ids],
            finish: QpWorkspace::with_extra(n, rps, extra, Default::default()),
            guess_ids: Vec::with_capacity(ids),
        }
    }

    /// Replaces `du` (Clarabel's) by the polished inputs; false if the polish was refused.
    fn polish(&mut self, solver: &DefaultSolver<f64>, du: &mut [Input]) -> bool {
        let qp = self.data.view();
        // Clarabel's inequality rows are the step-0 rows, then exactly the constraint ids
        // of the finishing workspace (state rows of steps 1..N, the passive rows, then the
        // box, hi before lo).
        let first = 3 * (qp.horizon + 1) + qp.rows_per_step;
        let (z, s) = (&solver.solution.z, &solver.solution.s);
        for (id, g) in self.guess.iter_mut().enumerate() {
            *g = z[first + id] > s[first + id];
        }
        // The direct polish takes stage rows only; with passive rows the dual active-set
        // method finishes from Clarabel's active set.
        if !qp.extra.is_empty() {
            return finish_from_guess(&mut self.finish, &mut self.guess_ids, &self.guess, &qp, du);
        }
        if !self.rows.fill(&qp, f64::INFINITY) {
            return false;
        }
        // A row weakly active at Clarabel's point (z and s both near 0: a degenerate
        // vertex) can be guessed wrong either way; as in the interior-point method's
        // polish, violated rows join and wrong-signed ones leave, a few times.
        let settings = PolishSettings::default();
        let mut accepted = false;
        for _ in 0..CLARABEL_POLISH_REPAIRS {
            let guess = &self.guess;
            match self
                .polisher
                .polish(&qp, &self.rows, &settings, |id| guess[id])
            {
                PolishOutcome::Accepted { .. } => {
                    accepted = true;
                    break;
                }
                PolishOutcome::Infeasible { .. } => {
                    if !self
                        .polisher
                        .join_violated(&self.rows, &mut self.guess, settings.feas_tol)
                    {
                        break;
                    }
                }
                PolishOutcome::WrongSign { min_multiplier } => {
                    self.polisher
                        .drop_wrong_signed(&mut self.guess, min_multiplier);
                }
                PolishOutcome::Singular => break,
            }
        }
        if accepted {
            for (d, u) in du.iter_mut().zip(self.polisher.u()) {
                *d = Input::new(u[0], u[1]);
            }
            return true;
        }
        finish_from_guess(&mut self.finish, &mut self.guess_ids, &self.guess, &qp, du)
    }
}

/// The dual active-set method from the active guess of Clarabel's point into `du`; false if
/// it does not reach the optimum.
fn finish_from_guess(
    finish: &mut QpWorkspace,
    guess_ids: &mut Vec<usize>,
    guess: &[bool],
    qp: &super::qp::MpcQp<'_>,
    du: &mut [Input],
) -> bool {
    guess_ids.clear();
    guess_ids.extend((0..guess.len()).filter(|&id| guess[id]));
    let summary = finish.solve(qp, WarmStart::Given(guess_ids));
    if summary.status != QpStatus::Optimal {
        return false;
    }
    for (j, d) in du.iter_mut().enumerate() {
        let u = finish.du(j);
        *d = Input::new(u[0], u[1]);
    }
    true
}

/// G_{X_{k+j}} = [A^j G_X, A^{j−1} G_{L_k}, …, G_{L_{k+j−1}}], j = 0..N (5.70).
pub fn predicted_generators(
    g_x: &DMatrix<f64>,
    a: &Matrix3<f64>,
    half_widths: &[State],
) -> Vec<DMatrix<f64>> {
    let models = vec![
        StepModel {
            a: *a,
            b: Matrix3x2::zeros(),
            offset: State::zeros(),
        };
        half_widths.len().saturating_sub(1)
    ];
    predicted_generators_varying(g_x, &models, half_widths)
}

/// (5.70) with a model per step: G_{j+1} = [A_j G_j, G_{L_j}].
pub fn predicted_generators_varying(
    g_x: &DMatrix<f64>,
    models: &[StepModel],
    half_widths: &[State],
) -> Vec<DMatrix<f64>> {
    // Every A_j (the LTI (5.47) and the flow Jacobians alike) is the identity plus a θ
    // column, and L's columns have no θ entry, so A_j leaves the L columns exactly as they
    // are: only the block of the initial set is multiplied.
    let (m0, n) = (g_x.ncols(), half_widths.len());
    let mut out: Vec<DMatrix<f64>> = Vec::with_capacity(n);
    out.push(g_x.clone());
    for (j, m) in models.iter().enumerate().take(n.saturating_sub(1)) {
        // The head A_j G_head written straight into G_{j+1} (one allocation per step).
        let mut g = DMatrix::zeros(3, m0 + 2 * (j + 1));
        g.columns_mut(0, m0)
            .gemm(1.0, &m.a, &out[j].columns(0, m0), 0.0);
        for (i, l) in half_widths.iter().take(j + 1).enumerate() {
            g[(0, m0 + 2 * i)] = l[0];
            g[(1, m0 + 2 * i + 1)] = l[1];
        }
        out.push(g);
    }
    out
}

/// The objective of (4.5) (docs/thesis-reading.md R15) for given centres x_{k+j} and du_j.
pub fn plan_cost(centres: &[State], du: &[Input], reference: &Reference, w: &Weights) -> f64 {
    let n = du.len();
    let mut cost = 0.0;
    for (j, x) in centres.iter().enumerate() {
        let q = if j < n { w.position } else { w.terminal };
        let target = reference.at(j);
        let (ex, ey) = (x[0] - target[0], x[1] - target[1]);
        cost += q[0] * ex * ex + q[1] * ey * ey;
    }
    for d in du {
        cost += w.input[0] * d[0] * d[0] + w.input[1] * d[1] * d[1];
    }
    cost
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::core::config::PlannerConfig;
    use crate::core::unicycle::discretize;

    fn state() -> Zonotope {
        Zonotope::new(
            DVector::from_vec(vec![0.01, -0.02, 2.0 * PI / 5.0]),
            DMatrix::from_diagonal_element(3, 3, 0.01),
        )
        .expect("3 x 3 generators")
    }

    /// A step in the LTI form the planner's direct mode uses, with made-up L half-widths.
    fn models_and_errors(cfg: &PlannerConfig, x_op: &State) -> (Vec<StepModel>, Vec<State>) {
        let model = discretize(x_op, &cfg.operating_input, cfg.step);
        let models = vec![StepModel::constant(&model, true); cfg.horizon];
        let errors = (0..=cfg.horizon)
            .map(|j| State::new(1e-4 * j as f64, 2e-4 * j as f64, 0.0))
            .collect();
        (models, errors)
    }

    /// The step from `x` about `x_op` under U.
    fn step_data<'a>(
        x: &'a Zonotope,
        x_op: &'a State,
        cfg: &'a PlannerConfig,
        models: &'a [StepModel],
        errors: &'a [State],
    ) -> StepData<'a> {
        StepData {
            state: x,
            x_op,
            u_op: &cfg.operating_input,
            models,
            model_error: errors,
            input_bounds: None,
            passive_bounds: None,
            passive_rooms: None,
            passive_flows: None,
            time: 0.0,
            step: cfg.step,
            expected: None,
            nominal: None,
        }
    }

    fn layout(cfg: &PlannerConfig, walls: &Walls, margin: f64) -> QpLayout {
        QpLayout::new(
            cfg.horizon,
            &(*walls).into(),
            cfg.weights,
            cfg.input_set(),
            margin,
        )
    }

    #[test]
    fn sizes_pattern_and_cost_matrix() {
        let cfg = PlannerConfig {
            horizon: 5,
            ..PlannerConfig::default()
        };
        let walls = Walls::new(Some(-1.0), Some(0.22), None, Some(3.0));
        let layout = layout(&cfg, &walls, 1e-6);
        let n = cfg.horizon;
        assert_eq!(layout.n_vars(), 5 * n + 3);
        assert_eq!(layout.n_rows(), 3 * (n + 1) + 3 * (n + 1) + 4 * n);
        assert_eq!(
            layout.cones(),
            &[
                SupportedConeT::ZeroConeT(3 * (n + 1)),
                SupportedConeT::NonnegativeConeT(3 * (n + 1) + 4 * n),
            ]
        );
        assert_eq!(layout.input_index(0), 3 * (n + 1));
        // P is diagonal: 2Q on the positions of dx_0..dx_{N−1}, 2Q_f on dx_N, 2R on du_j;
        // nothing on the headings.
        let p = layout.p();
        assert_eq!(p.nnz(), 2 * (n + 1) + 2 * n);
        let mut diagonal = vec![0.0; layout.n_vars()];
        for col in 0..p.n {
            for k in p.colptr[col]..p.colptr[col + 1] {
                assert_eq!(p.rowval[k], col, "off the diagonal");
                diagonal[col] = p.nzval[k];
            }
        }
        assert_eq!(diagonal[..3], [2e4, 2e4, 0.0]);
        assert_eq!(diagonal[3 * n..3 * n + 3], [2e6, 2e6, 0.0]);
        assert!(diagonal[3 * (n + 1)..].iter().all(|&d| d == 2e3));

        let x = state();
        let x_op = State::new(0.0, 0.0, 2.0 * PI / 5.0);
        let (models, errors) = models_and_errors(&cfg, &x_op);
        let step = step_data(&x, &x_op, &cfg, &models, &errors);
        let qp = layout.assemble(&step, &[0.15, 2.0].into());
        assert_eq!(qp.q.len(), layout.n_vars());
        assert_eq!(qp.b.len(), layout.n_rows());
        let a = layout.a_matrix(&step, &qp);
        assert_eq!((a.m, a.n), (layout.n_rows(), layout.n_vars()));
        // Every structural entry is stored, zeros included: 3 for dx_0, 3 + 5 + 5 per model
        // step, one per wall row, two per input bound pair.
        assert_eq!(a.nnz(), 3 + 13 * n + 3 * (n + 1) + 4 * n);
        let triplets = layout.constraint_triplets(step.models, &qp.separators, (&qp.passive, &[]));
        assert_eq!(triplets.values().len(), a.nnz());
    }

    #[test]
    fn right_hand_side_and_linear_cost_by_hand() {
        let cfg = PlannerConfig {
            horizon: 2,
            ..PlannerConfig::default()
        };
        // x_min = −1 and x_max = 0.5: rows in the order x_max, x_min.
        let walls = Walls::new(Some(-1.0), Some(0.5), None, None);
        let margin = 0.001;
        let layout = layout(&cfg, &walls, margin);
        let x = state();
        let x_op = State::new(0.0, 0.0, 2.0 * PI / 5.0);
        let (models, errors) = models_and_errors(&cfg, &x_op);
        let bounds = [
            InputBox {
                lo: Input::new(0.1, -0.2),
                hi: Input::new(0.3, 0.4),
            },
            cfg.input_set(),
        ];
        let step = StepData {
            input_bounds: Some(&bounds),
            passive_bounds: None,
            passive_rooms: None,
            passive_flows: None,
            ..step_data(&x, &x_op, &cfg, &models, &errors)
        };
        let reference = [0.15, 2.0];
        let qp = layout.assemble(&step, &reference.into());
        // q = 2 W_j (x* − p_ref) on the positions only.
        assert_eq!(qp.q[..3], [2e4 * -0.15, 2e4 * -2.0, 0.0]);
        assert_eq!(qp.q[6..9], [2e6 * -0.15, 2e6 * -2.0, 0.0]);
        assert!(qp.q[9..].iter().all(|&v| v == 0.0));
        // dx_0 and the drift of each step.
        assert_eq!(qp.b[..3], [0.01, -0.02, 0.0]);
        assert_eq!(qp.dx0, State::new(0.01, -0.02, 0.0));
        for j in 0..2 {
            assert_eq!(qp.b[3 + 3 * j..6 + 3 * j], *models[j].offset.as_slice());
        }
        // r_x per j: |0.01| from X_k (A_j leaves the x row's θ entry to the heading
        // column) plus the L half-widths 1e-4 i of the earlier steps.
        let r = &qp.tightening;
        assert_eq!(r.len(), 3);
        assert_eq!(r[0], [0.01, 0.01]);
        for (j, g) in qp.generators.iter().enumerate() {
            assert_eq!(g.ncols(), 3 + 2 * j);
            let row_sum = |i: usize| g.row(i).iter().map(|v| v.abs()).sum::<f64>();
            assert_eq!(r[j], [row_sum(0), row_sum(1)]);
        }
        for j in 0..3 {
            let (upper, lower) = (qp.b[9 + 2 * j], qp.b[10 + 2 * j]);
            assert_eq!(upper, 0.5 - r[j][0] - margin - 0.0);
            assert_eq!(lower, -(-1.0 + r[j][0] + margin - 0.0));
        }
        // Input bounds: dv ≤ hi, −dv ≤ −lo, dω ≤ hi, −dω ≤ −lo; the second step's are U.
        assert_eq!(qp.b[15..19], [0.3, -0.1, 0.4, 0.2]);
        assert_eq!(qp.b[19..23], [1.0, -0.0, PI / 4.0, PI / 4.0]);
    }

    #[test]
    fn swept_rows_share_one_half_plane_per_step_and_carry_the_bulge() {
        let cfg = PlannerConfig {
            horizon: 4,
            operating_input: Input::new(0.0, 0.0),
            ..PlannerConfig::default()
        };
        let n = cfg.horizon;
        let walls = Walls::new(None, Some(0.22), None, None);
        let bar = Obstacle::polygon(
            &[[-0.3, 0.3], [0.3, 0.3], [0.3, 0.31], [-0.3, 0.31]],
            [0.1, 0.0],
        )
        .expect("a polygon");
        let world = World::new(walls, vec![bar]);
        let margin = 1e-6;
        let layout =
            QpLayout::new(n, &world, cfg.weights, cfg.input_set(), margin).with_swept(true);
        assert_eq!(layout.rows_per_step(), 1 + 2);
        assert_eq!(layout.n_rows(), 3 * (n + 1) + 3 * (n + 1) + 4 * n);
        let x = state();
        let x_op = State::new(0.01, -0.02, 2.0 * PI / 5.0);
        let (models, errors) = models_and_errors(&cfg, &x_op);
        let step = step_data(&x, &x_op, &cfg, &models, &errors);
        let qp = layout.assemble(&step, &[0.15, 2.0].into());
        let a = layout.a_matrix(&step, &qp);
        assert_eq!(a.nnz(), 3 + 13 * n + 5 * (n + 1) + 4 * n);
        // Step j's second row and step j + 1's first are one half-plane: the same normal,
        // the bound moved by the obstacle's motion over the step.
        let bulge = bulge_over(cfg.step, &cfg.operating_input, &cfg.input_set());
        // Step 0's start is X_k, data: no bulge there, and the end carries the margin of
        // X_k's own room instead.
        for j in 0..n {
            let (a0, b0) = qp.separators[2 * j + 1];
            let (a1, b1) = qp.separators[2 * (j + 1)];
            assert_eq!(a0, a1, "step {j}");
            let room = b0
                - (a0[0] * x.center()[0] + a0[1] * x.center()[1])
                - position_support(&qp.generators[0], a0);
            let at_end = if j == 0 {
                first_step_margin(room, bulge)
            } else {
                0.0
            };
            assert!(
                (b1 - b0 - a0[0] * 0.1 * cfg.step + at_end).abs() < 1e-15,
                "step {j}"
            );
        }
        // The wall rows carry the bulge of the steps that meet there (all equal under U),
        // step 0 none and step 1 at least the first step's margin.
        let room = 0.22 - x.center()[0] - qp.tightening[0][0];
        for (j, t) in qp.tightening.iter().enumerate() {
            let expected = match j {
                0 => 0.0,
                1 => bulge.max(first_step_margin(room, bulge)),
                _ => bulge,
            };
            assert_eq!(qp.wall_bulge[j], expected, "step {j}");
            let row = 3 * (n + 1) + 3 * j;
            assert_eq!(qp.b[row], 0.22 - (t[0] + expected) - margin - x_op[0]);
        }
        // Off, the layout is the sample-time one: one row per obstacle, no bulge.
        let off = QpLayout::new(n, &world, cfg.weights, cfg.input_set(), margin);
        assert_eq!(off.rows_per_step(), 2);
        assert!(off
            .assemble(&step, &[0.15, 2.0].into())
            .wall_bulge
            .iter()
            .all(|&b| b == 0.0));
    }

    #[test]
    fn a_fresh_solver_on_the_assembly_is_the_session_solver() {
        let cfg = PlannerConfig {
            horizon: 6,
            ..PlannerConfig::default()
        };
        let walls = Walls::new(None, Some(0.22), None, None);
        let settings = QpSettings::default();
        let x_op = State::new(0.0, 0.0, 2.0 * PI / 5.0);
        let (models, errors) = models_and_errors(&cfg, &x_op);
        let mut mpc = Mpc::new(
            cfg.horizon,
            &walls.into(),
            cfg.weights,
            cfg.input_set(),
            settings,
        );
        let layout = mpc.layout().clone();
        // Two steps: the first builds Mpc's solver, the second updates it in place.
        for (k, centre) in [[0.01, -0.02], [0.015, 0.05]].into_iter().enumerate() {
            let x = Zonotope::new(
                DVector::from_vec(vec![centre[0], centre[1], 2.0 * PI / 5.0]),
                DMatrix::from_diagonal_element(3, 3, 0.01),
            )
            .expect("3 x 3 generators");
            let step = step_data(&x, &x_op, &cfg, &models, &errors);
            let planned = mpc.solve(&step, &[0.15, 2.0].into());
            let problem = layout.assemble(&step, &[0.15, 2.0].into());
            assert_eq!(planned.tightening, problem.tightening);
            let mut solver = layout
                .solver(
                    &step,
                    &problem,
                    settings.clarabel().expect("valid settings"),
                )
                .expect("valid QP data");
            solver.solve();
            assert_eq!(planned.outcome, classify(solver.solution.status));
            assert_eq!(planned.outcome, SolveOutcome::Optimal);
            let u0 = planned.controls.expect("optimal")[0];
            let i = layout.input_index(0);
            let du = cfg
                .input_set()
                .clamp(&Input::new(solver.solution.x[i], solver.solution.x[i + 1]));
            // A fresh solver on the same data takes the same interior-point path (the same
            // iterations on the first step); the session's answer is that point polished
            // exactly on its active set, so both steps agree to the solver's tolerance.
            let d = (u0 - du - cfg.operating_input).amax();
            if k == 0 {
                assert_eq!(planned.iterations, solver.solution.iterations);
            }
            assert!(d < 1e-8, "{d}");
        }
    }
}
