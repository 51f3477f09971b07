//! One QP of a model's MPC (docs/motion-models.md, "The QP"): the condensed QP of
//! `core::qp` over du_j = u_j − u*, with
//!
//! - the predicted sets X_{k+j} = (G_j, x* + dx_j) of (5.70): G_0 the generators of X_k,
//!   G_{j+1} = [A_j G_j, diag(L_j)] (the tube's models and remainder bounds);
//! - every wall and obstacle row tightened (5.71) by the support of G_j's position rows and
//!   by the footprint's support over the heading range of the step (docs/footprint.md (F1));
//! - swept rows (docs/obstacles.md, "Between the samples"): one half-plane per obstacle and
//!   step shared by both ends of the step, each end held off it by the step's bulge
//!   h²|p̈|/8 (`Model::position_acceleration` over `Model::step_ranges`), the first step's
//!   end by `core::swept::first_step_margin` of X_k's own room; walls the same way;
//! - the state bounds as rows on dx_j, tightened by the row sums of G_j: every state of every
//!   X_{k+j} satisfies them (v and ω are linear in time within a step, so the samples
//!   suffice).
//!
//! Every row's bound is lowered by [`ROW_MARGIN`], past the solvers' verified feasibility
//! tolerance, so that an accepted plan satisfies the unlowered rows exactly.

use nalgebra::{DMatrix, SVector};

use super::{fail_safe, ModelConfig, Vehicle};
use crate::core::config::QpSolverKind;
use crate::core::conic::SolveOutcome;
use crate::core::footprint::Footprint;
use crate::core::geometry::Point;
use crate::core::interval::Interval;
use crate::core::model::step_bulge;
use crate::core::qp::reference::solve_with_clarabel;
use crate::core::qp::{
    ExtraRow, MpcQpData, QpSettings as ActiveSetSettings, QpStatus, QpWorkspace, WarmStart,
};
use crate::core::swept::first_step_margin;
use crate::core::tight::ModelLinearisation;
use crate::core::world::World;
use crate::core::zonotope::Zonotope;

/// Lowers every row (m, or the state's units): above the active-set method's verified
/// feasibility (1e-9) and Clarabel's, so that the rows hold exactly at the returned plan.
pub const ROW_MARGIN: f64 = 1e-8;
/// The bound of an unused row slot (a row that can never be active).
const FREE_ROW: f64 = 1e12;

/// One linearisation of the tube: what a QP is built from.
#[derive(Debug, Clone, Copy)]
pub struct Tube<'a, const NX: usize, const NU: usize> {
    /// X_k.
    pub state: &'a Zonotope,
    /// x* = the centre of X_k.
    pub x_op: SVector<f64, NX>,
    pub lin: &'a ModelLinearisation<NX, NU>,
    /// U_j, absolute: the QP keeps u_j in them, so L_j holds for the plan.
    pub boxes: &'a [(SVector<f64, NU>, SVector<f64, NU>)],
    /// The time of X_k (s): where moving obstacles are.
    pub time: f64,
}

/// The answer of one QP.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelPlan<const NX: usize, const NU: usize> {
    pub outcome: SolveOutcome,
    /// u_j = u* + du_j, j < N.
    pub controls: Option<Vec<SVector<f64, NU>>>,
    /// X_{k+j}, j = 0..N.
    pub predicted: Option<Vec<Zonotope>>,
    /// Half-widths of L_{k+j}, j = 0..N.
    pub model_error: Vec<SVector<f64, NX>>,
    /// The row sums of G_j's position rows (5.71), j = 0..N.
    pub tightening: Vec<[f64; 2]>,
    /// Σ_j w_j |p_j − p_ref,j|² + Σ_j R du_j² at the plan's predicted centres.
    pub cost: Option<f64>,
    /// The solver that produced the answer (`clarabel` after an active-set failure).
    pub solver: QpSolverKind,
    pub iterations: u32,
}

/// The MPC of one horizon, world and model configuration: its QP buffers and the
/// active-set workspace, re-used by every QP (data updates only).
pub struct ModelMpc<const NX: usize, const NU: usize> {
    horizon: usize,
    world: World,
    /// The walls as half-planes a·p ≤ β.
    walls: Vec<(Point, f64)>,
    rows_per_step: usize,
    workspace: QpWorkspace<NX, NU>,
    data: MpcQpData<NX, NU>,
    /// Where the next solve starts.
    start: Start,
    /// The active set of the plan the planner kept last ([`Self::keep_active_set`]).
    kept: Vec<usize>,
    /// `kept` one step later ([`Self::shift_kept`]): the warm start of a step's first QP.
    shifted: Vec<usize>,
    /// The rows over (dx_j, du_j) in their order: 2 per state bound and step j = 1..N, the
    /// passive rows, then 2·NU rate rows per step j = 0..N−1.
    bound_rows: usize,
    passive_rows: usize,
    rate_rows: usize,
    /// The last applied input, which the first input's rate rows are against.
    previous: Option<SVector<f64, NU>>,
    /// κ of a steering limit ([`Vehicle::curvature`]): 2 steering rows per step j = 0..N−1
    /// after the rate rows, in the cone of `directions[j]`.
    curvature: Option<f64>,
    directions: Vec<f64>,
}

/// Where a solve starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Start {
    Cold,
    /// The last solve's active set (the step's QPs after its first).
    Previous,
    /// The kept plan's active set of the step before, shifted by one step.
    Shifted,
}

/// The walls (4.4) as half-planes a·p ≤ β.
fn wall_planes(world: &World) -> Vec<(Point, f64)> {
    let w = &world.walls;
    [
        w.x_min.map(|x| ([-1.0, 0.0], -x)),
        w.x_max.map(|x| ([1.0, 0.0], x)),
        w.y_min.map(|y| ([0.0, -1.0], -y)),
        w.y_max.map(|y| ([0.0, 1.0], y)),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// max over the set of a·(p − c): Σ_i |a·g_i| over G's position rows.
pub(super) fn support(g: &DMatrix<f64>, a: Point) -> f64 {
    g.column_iter()
        .map(|c| (a[0] * c[0] + a[1] * c[1]).abs())
        .sum()
}

/// The footprint over one step's headings, as the rows take its support: exact for the
/// point and the disc, through the polygon's cover (docs/footprint.md (F3)) for a polygon, a
/// sound superset whose support is a few dot products instead of a cosine per vertex.
pub(super) enum Body {
    Point,
    Disc(f64),
    Cover(Vec<Point>),
}

impl Body {
    pub(super) fn over(footprint: &Footprint, headings: Interval) -> Self {
        match footprint {
            Footprint::Point => Self::Point,
            Footprint::Disc { radius } => Self::Disc(*radius),
            Footprint::Polygon { .. } => Self::Cover(footprint.cover(headings)),
        }
    }

    /// max over the body of a·q, for a unit a.
    pub(super) fn support(&self, a: Point) -> f64 {
        match self {
            Self::Point => 0.0,
            Self::Disc(r) => *r,
            Self::Cover(points) => points
                .iter()
                .map(|q| a[0] * q[0] + a[1] * q[1])
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// G_j of (5.70), j = 0..N: G_{j+1} = [A_j G_j, diag(L_j)] (the zero entries of L_j add no
/// column).
pub fn predicted_generators<const NX: usize, const NU: usize>(
    g0: &DMatrix<f64>,
    lin: &ModelLinearisation<NX, NU>,
) -> Vec<DMatrix<f64>> {
    let mut out = Vec::with_capacity(lin.models.len() + 1);
    out.push(g0.clone());
    for (m, l) in lin.models.iter().zip(&lin.model_error) {
        let g = out.last().expect("G_0 is there");
        let a = DMatrix::from_fn(NX, NX, |r, c| m.a[(r, c)]);
        let moved = a * g;
        let errors: Vec<usize> = (0..NX).filter(|&i| l[i] > 0.0).collect();
        let mut next = DMatrix::zeros(NX, moved.ncols() + errors.len());
        next.columns_mut(0, moved.ncols()).copy_from(&moved);
        for (k, &i) in errors.iter().enumerate() {
            next[(i, moved.ncols() + k)] = l[i];
        }
        out.push(next);
    }
    out
}

impl<const NX: usize, const NU: usize> ModelMpc<NX, NU> {
    /// The MPC of `cfg` in `world`, with the steering rows of `curvature` ([`Vehicle::curvature`])
    /// when there is one.
    pub fn new(cfg: &ModelConfig<NX, NU>, world: World, curvature: Option<f64>) -> Self {
        let walls = wall_planes(&world);
        let rows_per_step = walls.len() + 2 * world.obstacles.len();
        let rates = if cfg.rates.is_some() { 2 * NU } else { 0 };
        let passive = cfg.passive.as_ref().map_or(0, |p| {
            p.row_count(cfg.horizon, cfg.step, walls.len(), world.obstacles.len())
        });
        let steering = if curvature.is_some() && NU >= 2 { 2 } else { 0 };
        let extra = (2 * cfg.state_bounds.len() + rates + steering) * cfg.horizon + passive;
        let n = NU * cfg.horizon;
        Self {
            horizon: cfg.horizon,
            rows_per_step: rows_per_step.max(1),
            workspace: QpWorkspace::with_extra(
                cfg.horizon,
                rows_per_step.max(1),
                extra,
                ActiveSetSettings::default(),
            ),
            data: MpcQpData::with_extra_capacity(cfg.horizon, rows_per_step.max(1), extra),
            world,
            walls,
            start: Start::Cold,
            kept: Vec::with_capacity(n),
            shifted: Vec::with_capacity(n),
            bound_rows: 2 * cfg.state_bounds.len(),
            passive_rows: passive,
            rate_rows: rates,
            previous: None,
            curvature: curvature.filter(|_| NU >= 2),
            directions: vec![1.0; cfg.horizon],
        }
    }

    /// The last applied input the rate rows hold the first input to.
    pub fn previous_input(&self) -> Option<SVector<f64, NU>> {
        self.previous
    }

    /// The last applied input (`None`: the first input is free of the rate rows).
    pub fn set_previous_input(&mut self, previous: Option<SVector<f64, NU>>) {
        self.previous = previous;
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The direction s_j ∈ {+1, −1} of each step's steering cone (`core::steering::directions`);
    /// missing steps go forward.
    pub fn set_directions(&mut self, directions: &[f64]) {
        for (j, s) in self.directions.iter_mut().enumerate() {
            *s = directions.get(j).copied().unwrap_or(1.0);
        }
    }

    /// A new step: its first QP starts from the kept active set of the step before shifted
    /// by one step when `shifted` (the nominal is that step's plan shifted likewise), else
    /// cold. Only where the dual method starts changes: it ends at the QP's unique optimum
    /// whatever active set it starts from (Goldfarb & Idnani 1983, §3; a warm row that is
    /// dependent or has a negative multiplier is left out, `QpWorkspace::solve`).
    pub fn reset(&mut self, shifted: bool) {
        self.start = if shifted {
            self.shift_kept();
            Start::Shifted
        } else {
            Start::Cold
        };
        // A step that keeps no plan leaves nothing for the next.
        self.kept.clear();
    }

    /// Remembers the last solve's active set as the kept plan's (`active_set`: the plan is
    /// the active-set method's, else there is none to keep).
    pub fn keep_active_set(&mut self, active_set: bool) {
        self.kept.clear();
        if active_set {
            self.kept.extend_from_slice(self.workspace.active_set());
        }
    }

    /// `shifted` ← the ids of `kept` one step earlier (constraint j → j − 1, those of the
    /// first step left out; the passive rows, whose layout is theirs, left out): the rows and
    /// bounds active at the last plan's step j + 1 are those likely active at the shifted
    /// plan's step j.
    fn shift_kept(&mut self) {
        let (n, rps) = (self.horizon, self.rows_per_step);
        let state = n * rps;
        let bounds = self.bound_rows * n;
        let rates = state + bounds + self.passive_rows;
        let steering = rates + self.rate_rows * n;
        let ns = if self.curvature.is_some() { 2 } else { 0 };
        let input = steering + ns * n;
        let (nb, nr) = (self.bound_rows, self.rate_rows);
        self.shifted.clear();
        self.shifted.extend(self.kept.iter().filter_map(|&id| {
            if id < state {
                // Step j = 1 + id / rps.
                (id >= rps).then(|| id - rps)
            } else if id < state + bounds {
                // Step j = 1 + (id − state) / nb.
                (id - state >= nb).then(|| id - nb)
            } else if id < rates {
                None
            } else if id < steering {
                // Step j = (id − rates) / nr.
                (id - rates >= nr).then(|| id - nr)
            } else if id < input {
                // Step j = (id − steering) / 2.
                (id - steering >= ns).then(|| id - ns)
            } else {
                // Step j = (id − input) / (2·NU).
                (id - input >= 2 * NU).then(|| id - 2 * NU)
            }
        }));
    }

    /// Builds and solves the QP of `tube` toward `reference(j)`, j = 0..N.
    pub fn solve<M: Vehicle<NX, NU>>(
        &mut self,
        model: &M,
        cfg: &ModelConfig<NX, NU>,
        tube: &Tube<'_, NX, NU>,
        reference: impl Fn(usize) -> [f64; 2],
    ) -> ModelPlan<NX, NU> {
        let generators = predicted_generators(tube.state.generators(), tube.lin);
        self.fill(model, cfg, tube, &generators, &reference);
        let view = self.data.view();
        let warm = match self.start {
            Start::Cold => WarmStart::Cold,
            Start::Previous => WarmStart::Previous,
            Start::Shifted => WarmStart::Given(&self.shifted),
        };
        let summary = self.workspace.solve(&view, warm);
        self.start = Start::Previous;
        let n = self.horizon;
        let (outcome, du, solver, iterations) = match summary.status {
            QpStatus::Optimal => (
                SolveOutcome::Optimal,
                (0..n)
                    .map(|j| SVector::from(self.workspace.du(j)))
                    .collect(),
                QpSolverKind::ActiveSet,
                summary.iterations as u32,
            ),
            QpStatus::Infeasible => (
                SolveOutcome::Infeasible,
                Vec::new(),
                QpSolverKind::ActiveSet,
                summary.iterations as u32,
            ),
            QpStatus::NumericalFailure => {
                self.start = Start::Cold;
                let r = solve_with_clarabel(&view);
                let du = if r.outcome == SolveOutcome::Optimal {
                    r.u.chunks(NU).map(SVector::from_column_slice).collect()
                } else {
                    Vec::new()
                };
                (r.outcome, du, QpSolverKind::Clarabel, 0)
            }
        };
        let tightening = generators
            .iter()
            .map(|g| {
                let r = |i: usize| g.row(i).iter().map(|x| x.abs()).sum::<f64>();
                [r(0), r(1)]
            })
            .collect();
        let mut plan = ModelPlan {
            outcome,
            controls: None,
            predicted: None,
            model_error: tube.lin.model_error.clone(),
            tightening,
            cost: None,
            solver,
            iterations,
        };
        if outcome != SolveOutcome::Optimal {
            return plan;
        }
        let u_op = cfg.operating_input;
        let mut dx = SVector::<f64, NX>::zeros();
        let mut centres = vec![tube.x_op];
        for (j, d) in du.iter().enumerate() {
            let m = &tube.lin.models[j];
            dx = m.a * dx + m.b * d + m.offset;
            centres.push(tube.x_op + dx);
        }
        let mut cost = 0.0;
        for (j, c) in centres.iter().enumerate() {
            let w = if j < n {
                cfg.position_weight
            } else {
                cfg.terminal_weight
            };
            let r = reference(j);
            cost += w[0] * (c[0] - r[0]).powi(2) + w[1] * (c[1] - r[1]).powi(2);
        }
        for d in &du {
            cost += (0..NU)
                .map(|i| cfg.input_weight[i] * d[i] * d[i])
                .sum::<f64>();
        }
        plan.cost = Some(cost);
        plan.predicted = Some(
            centres
                .iter()
                .zip(&generators)
                .map(|(c, g)| {
                    Zonotope::new(
                        nalgebra::DVector::from_column_slice(c.as_slice()),
                        g.clone(),
                    )
                    .expect("G_j has NX rows")
                })
                .collect(),
        );
        plan.controls = Some(du.iter().map(|d| u_op + d).collect());
        plan
    }

    /// The QP's data for `tube` (module docs).
    fn fill<M: Vehicle<NX, NU>>(
        &mut self,
        model: &M,
        cfg: &ModelConfig<NX, NU>,
        tube: &Tube<'_, NX, NU>,
        generators: &[DMatrix<f64>],
        reference: &impl Fn(usize) -> [f64; 2],
    ) {
        let (n, h) = (self.horizon, cfg.step);
        let steering = self.curvature.map(|k| (k, self.directions.as_slice()));
        let lin = tube.lin;
        let u_op = cfg.operating_input;
        let x_op = tube.x_op;
        let d = &mut self.data;
        d.horizon = n;
        d.rows_per_step = self.rows_per_step;
        d.dx0 = SVector::zeros();
        d.r = cfg.input_weight;
        d.a.clear();
        d.b.clear();
        d.c.clear();
        for m in &lin.models {
            d.a.push(m.a);
            d.b.push(m.b);
            d.c.push(m.offset);
        }
        d.w.clear();
        d.q.clear();
        for j in 0..=n {
            let w = if j < n {
                cfg.position_weight
            } else {
                cfg.terminal_weight
            };
            let r = reference(j);
            d.w.push(w);
            d.q.push([2.0 * w[0] * (x_op[0] - r[0]), 2.0 * w[1] * (x_op[1] - r[1])]);
        }
        d.input_lo.clear();
        d.input_hi.clear();
        for (lo, hi) in tube.boxes {
            d.input_lo.push(std::array::from_fn(|i| lo[i] - u_op[i]));
            d.input_hi.push(std::array::from_fn(|i| hi[i] - u_op[i]));
        }

        // The step ranges, headings and bulges of steps j = 0..N−1.
        let boxes: Vec<[Interval; NU]> = tube
            .boxes
            .iter()
            .map(|(lo, hi)| std::array::from_fn(|i| Interval::new(lo[i], hi[i])))
            .collect();
        let headings: Vec<Interval> = (0..n)
            .map(|j| model.step_ranges(&lin.ranges[j], &boxes[j], h)[2])
            .collect();
        let bulges: Vec<f64> = (0..n)
            .map(|j| step_bulge(model, &lin.ranges[j], &boxes[j], h))
            .collect();
        let bodies: Vec<Body> = headings
            .iter()
            .map(|&hd| Body::over(&self.world.footprint, hd))
            .collect();
        let at_op = |a: Point| a[0] * x_op[0] + a[1] * x_op[1];

        let rps = self.rows_per_step;
        d.rows.clear();
        d.bounds.clear();
        d.rows.resize((n + 1) * rps, [1.0, 0.0]);
        d.bounds.resize((n + 1) * rps, FREE_ROW);
        let mut set_row = |j: usize, slot: usize, a: Point, bound: f64| {
            d.rows[j * rps + slot] = a;
            d.bounds[j * rps + slot] = bound - ROW_MARGIN;
        };

        // Walls: the same half-plane at every sample, held off by the larger margin of the
        // two steps the sample ends and starts.
        for (w, &(a, beta)) in self.walls.iter().enumerate() {
            let room0 = beta - at_op(a) - support(&generators[0], a) - bodies[0].support(a);
            set_row(0, w, a, room0);
            for j in 1..=n {
                let end = if j == 1 {
                    first_step_margin(room0, bulges[0])
                } else {
                    bulges[j - 1]
                };
                // The body over both steps' headings: the larger of the two supports.
                let (margin, body) = if j < n {
                    (
                        end.max(bulges[j]),
                        bodies[j - 1].support(a).max(bodies[j].support(a)),
                    )
                } else {
                    (end, bodies[j - 1].support(a))
                };
                let bound = beta - at_op(a) - support(&generators[j], a) - body - margin;
                set_row(j, w, a, bound);
            }
        }

        // Obstacles: one swept half-plane per step, on both of its ends.
        let nw = self.walls.len();
        let no = self.world.obstacles.len();
        for (o, obstacle) in self.world.obstacles.iter().enumerate() {
            for j in 0..n {
                let (from, to) = (lin.centres[j], lin.centres[j + 1]);
                let body = &bodies[j];
                let (g0, g1) = (&generators[j], &generators[j + 1]);
                let (a, beta_start, beta_end) = obstacle.swept_separator(
                    tube.time + j as f64 * h,
                    h,
                    [from[0], from[1]],
                    [to[0], to[1]],
                    |a| support(g0, a) + body.support(a),
                    |a| support(g1, a) + body.support(a),
                );
                let start = beta_start - at_op(a) - support(g0, a) - body.support(a);
                let (start_margin, end_margin) = if j == 0 {
                    (0.0, first_step_margin(start, bulges[0]))
                } else {
                    (bulges[j], bulges[j])
                };
                set_row(j, nw + o, a, start - start_margin);
                let end = beta_end - at_op(a) - support(g1, a) - body.support(a) - end_margin;
                set_row(j + 1, nw + no + o, a, end);
            }
        }

        // State bounds on every X_{k+j}, j = 1..N.
        d.extra.clear();
        for j in 1..=n {
            for b in &cfg.state_bounds {
                let i = b.component;
                let t: f64 = generators[j].row(i).iter().map(|g| g.abs()).sum();
                let mut e = [0.0; NX];
                e[i] = 1.0;
                d.extra.push(ExtraRow {
                    step: j,
                    state: e,
                    input: [0.0; NU],
                    previous: [0.0; NU],
                    bound: b.hi - x_op[i] - t - ROW_MARGIN,
                });
                e[i] = -1.0;
                d.extra.push(ExtraRow {
                    step: j,
                    state: e,
                    input: [0.0; NU],
                    previous: [0.0; NU],
                    bound: x_op[i] - b.lo - t - ROW_MARGIN,
                });
            }
        }

        if let Some(passive) = &cfg.passive {
            let world = (&self.world, self.walls.as_slice());
            fail_safe::push_rows(model, cfg, passive, tube, generators, world, &mut d.extra);
        }

        // Rates on consecutive inputs: lo·h ≤ du_j − du_{j−1} ≤ hi·h (u* cancels), the first
        // against the last applied input p: lo·h ≤ du_0 − (p − u*) ≤ hi·h.
        if let Some(rates) = &cfg.rates {
            for j in 0..n {
                for i in 0..NU {
                    let (lo, hi) = (rates.lo[i] * h, rates.hi[i] * h);
                    let last = self.previous.map(|p| p[i] - u_op[i]);
                    let mut e = [0.0; NU];
                    e[i] = 1.0;
                    let minus = e.map(|x| -x);
                    let (upper, lower) = match (j, last) {
                        (0, Some(p)) => (p + hi, -(p + lo)),
                        (0, None) => (FREE_ROW, FREE_ROW),
                        _ => (hi, -lo),
                    };
                    let previous = if j == 0 { [0.0; NU] } else { minus };
                    d.extra.push(ExtraRow {
                        step: j,
                        state: [0.0; NX],
                        input: e,
                        previous,
                        bound: upper - ROW_MARGIN,
                    });
                    d.extra.push(ExtraRow {
                        step: j,
                        state: [0.0; NX],
                        input: minus,
                        previous: previous.map(|x| -x),
                        bound: lower - ROW_MARGIN,
                    });
                }
            }
        }

        // The steering (docs/ackermann.md (A5)) in the cone of each step's direction s_j:
        // dω_j − s_j κ dv_j ≤ s_j κ v* − ω*, −dω_j − s_j κ dv_j ≤ s_j κ v* + ω*.
        if let Some((kappa, directions)) = steering {
            for (j, &s) in directions.iter().enumerate() {
                let slope = s * kappa;
                for sign in [1.0, -1.0] {
                    let mut input = [0.0; NU];
                    input[0] = -slope;
                    input[1] = sign;
                    d.extra.push(ExtraRow {
                        step: j,
                        state: [0.0; NX],
                        input,
                        previous: [0.0; NU],
                        bound: slope * u_op[0] - sign * u_op[1] - ROW_MARGIN,
                    });
                }
            }
        }
    }
}
