//! The MPC quadratic program (4.5) with the set propagation (5.68)–(5.70) and the wall
//! tightening (5.71), solved with Clarabel.
//!
//! Variables z = [dx_0, …, dx_N, du_0, …, du_{N−1}] (delta coordinates, docs/thesis-reading.md R1).
//! Clarabel's form: min ½ z'Pz + q'z s.t. A z + s = b, s ∈ {0}^{3(N+1)} × R_+^{m}.
//! One solver is built per [`Mpc`] (per session) and re-used step to step through
//! `update_A`/`update_q`/`update_b`; the sparsity pattern never changes because every
//! structural entry of A_k, B_k is stored even when its value is zero.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x2};

use super::config::{InputLimits, Walls, Weights};
use super::conic::{classify, SolveOutcome, Triplets};
use super::error_bound::model_error_set;
use super::unicycle::{Input, LinearModel, State};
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
    fn clarabel(&self) -> Option<DefaultSettings<f64>> {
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

/// The delta model of horizon step j: dx_{j+1} = a dx_j + b du_j + offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepModel {
    pub a: Matrix3<f64>,
    pub b: Matrix3x2<f64>,
    pub offset: State,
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

/// Bounds on du_j = u_j − u* (m/s, rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputBox {
    pub lo: Input,
    pub hi: Input,
}

impl InputBox {
    /// U of (5.64): dv ∈ [0, dv_max], dω ∈ [−dω_max, dω_max].
    pub fn full(limits: &InputLimits) -> Self {
        Self {
            lo: Input::new(0.0, -limits.dw_max),
            hi: Input::new(limits.dv_max, limits.dw_max),
        }
    }

    pub fn clamp(&self, du: &Input) -> Input {
        Input::new(
            du[0].clamp(self.lo[0], self.hi[0]),
            du[1].clamp(self.lo[1], self.hi[1]),
        )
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
}

/// The result of one MPC solve.
#[derive(Debug, Clone, PartialEq)]
pub struct QpResult {
    pub outcome: SolveOutcome,
    /// Absolute inputs u_{k+j} = du_j + u*, j = 0..N−1 (only when optimal).
    pub controls: Option<Vec<Input>>,
    /// X_{k+j}, j = 0..N (5.70) (only when optimal).
    pub predicted: Option<Vec<Zonotope>>,
    /// L_{k+j}, j = 0..N.
    pub model_error: Vec<Zonotope>,
    /// [r_x, r_y] per j: the row sums of |G_{X_{k+j}}| (5.71, absolute values).
    pub tightening: Vec<[f64; 2]>,
    /// The objective of (4.5) at the returned plan, constant terms included.
    pub cost: Option<f64>,
    pub iterations: u32,
    pub solve_time_us: f64,
    /// Wall time of QP data assembly and update (µs).
    pub assembly_us: f64,
}

/// Which walls exist fixes the constraint rows; their order is x_max, x_min, y_max, y_min.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct WallRow {
    axis: usize,
    upper: bool,
}

fn wall_rows(walls: &Walls) -> Vec<WallRow> {
    let mut rows = Vec::new();
    if walls.x_max.is_some() {
        rows.push(WallRow {
            axis: 0,
            upper: true,
        });
    }
    if walls.x_min.is_some() {
        rows.push(WallRow {
            axis: 0,
            upper: false,
        });
    }
    if walls.y_max.is_some() {
        rows.push(WallRow {
            axis: 1,
            upper: true,
        });
    }
    if walls.y_min.is_some() {
        rows.push(WallRow {
            axis: 1,
            upper: false,
        });
    }
    rows
}

/// Entries of A_k treated as structural (the rest are identically zero for the unicycle).
const A_PATTERN: [(usize, usize); 5] = [(0, 0), (1, 1), (2, 2), (0, 2), (1, 2)];
/// Entries of B_k treated as structural.
const B_PATTERN: [(usize, usize); 5] = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 1)];

/// The MPC of one session: fixed horizon, walls, weights and input set; a reusable solver.
pub struct Mpc {
    horizon: usize,
    walls: Walls,
    weights: Weights,
    limits: InputLimits,
    settings: QpSettings,
    rows: Vec<WallRow>,
    solver: Option<DefaultSolver<f64>>,
    /// For each triplet of A (in generation order), its index in the CSC value array.
    a_permutation: Vec<usize>,
    a_values: Vec<f64>,
    p: CscMatrix<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Mpc {
    pub fn new(
        horizon: usize,
        walls: Walls,
        weights: Weights,
        limits: InputLimits,
        settings: QpSettings,
    ) -> Self {
        let rows = wall_rows(&walls);
        let n_zero = 3 * (horizon + 1);
        let n_ineq = rows.len() * (horizon + 1) + 4 * horizon;
        let cones = vec![
            SupportedConeT::ZeroConeT(n_zero),
            SupportedConeT::NonnegativeConeT(n_ineq),
        ];
        let p = Self::cost_matrix(horizon, &weights);
        Self {
            horizon,
            walls,
            weights,
            limits,
            settings,
            rows,
            solver: None,
            a_permutation: Vec::new(),
            a_values: Vec::new(),
            p,
            cones,
        }
    }

    pub fn horizon(&self) -> usize {
        self.horizon
    }

    fn n_vars(&self) -> usize {
        3 * (self.horizon + 1) + 2 * self.horizon
    }

    fn n_rows(&self) -> usize {
        3 * (self.horizon + 1) + self.rows.len() * (self.horizon + 1) + 4 * self.horizon
    }

    fn ix(j: usize) -> usize {
        3 * j
    }

    fn iu(&self, j: usize) -> usize {
        3 * (self.horizon + 1) + 2 * j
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

    /// The constraint matrix as triplets, always in the same order and pattern.
    fn constraint_triplets(&self, models: &[StepModel]) -> Triplets {
        let n = self.horizon;
        let mut t = Triplets::with_capacity(3 + 13 * n + self.rows.len() * (n + 1) + 4 * n);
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
                t.push(r0 + i, self.iu(j) + l, -models[j].b[(i, l)]);
            }
        }
        let mut r = 3 * (n + 1);
        for j in 0..=n {
            for w in &self.rows {
                t.push(r, Self::ix(j) + w.axis, if w.upper { 1.0 } else { -1.0 });
                r += 1;
            }
        }
        for j in 0..n {
            for k in 0..2 {
                t.push(r, self.iu(j) + k, 1.0);
                t.push(r + 1, self.iu(j) + k, -1.0);
                r += 2;
            }
        }
        t
    }

    /// Solves (4.5) for one step.
    pub fn solve(&mut self, step: &StepData<'_>, reference: [f64; 2]) -> QpResult {
        let started = Instant::now();
        let n = self.horizon;
        let x_k = DVector::from_column_slice(step.state.center().as_slice());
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
            for i in 0..2 {
                q[Self::ix(j) + i] = 2.0 * w[i] * (x_op[i] - reference[i]);
            }
        }

        // b: dx_0, drift per step, walls, input bounds.
        let mut b = vec![0.0; self.n_rows()];
        b[..3].copy_from_slice(dx0.as_slice());
        for j in 0..n {
            b[3 + 3 * j..6 + 3 * j].copy_from_slice(step.models[j].offset.as_slice());
        }
        let mut r = 3 * (n + 1);
        let margin = self.settings.wall_margin;
        for tj in &tightening {
            for w in &self.rows {
                let (bound, rad) = match (w.axis, w.upper) {
                    (0, true) => (self.walls.x_max, tj[0]),
                    (0, false) => (self.walls.x_min, tj[0]),
                    (_, true) => (self.walls.y_max, tj[1]),
                    (_, false) => (self.walls.y_min, tj[1]),
                };
                let bound = bound.unwrap_or(0.0);
                b[r] = if w.upper {
                    bound - rad - margin - x_op[w.axis]
                } else {
                    -(bound + rad + margin - x_op[w.axis])
                };
                r += 1;
            }
        }
        let full = InputBox::full(&self.limits);
        let bounds = |j: usize| step.input_bounds.map_or(full, |b| b[j]);
        for j in 0..n {
            let bj = bounds(j);
            b[r] = bj.hi[0];
            b[r + 1] = -bj.lo[0];
            b[r + 2] = bj.hi[1];
            b[r + 3] = -bj.lo[1];
            r += 4;
        }

        let (weights, u_offset) = (self.weights, self.iu(0));
        let triplets = self.constraint_triplets(step.models);
        let built = self.load(triplets, q, b);
        let assembly_us = started.elapsed().as_secs_f64() * 1e6;
        let model_error: Vec<Zonotope> = step.model_error.iter().map(model_error_set).collect();
        let Some(solver) = built else {
            return QpResult {
                outcome: SolveOutcome::SolverFailure,
                controls: None,
                predicted: None,
                model_error,
                tightening,
                cost: None,
                iterations: 0,
                solve_time_us: 0.0,
                assembly_us,
            };
        };
        // Clarabel adds up its timers over the life of a reused solver, which would inflate
        // `solve_time` and make `time_limit` fire after many steps: start each solve afresh.
        solver.timers = Some(clarabel::timers::Timers::default());
        solver.solve();
        let sol = &solver.solution;
        let outcome = classify(sol.status);
        let (iterations, solve_time_us) = (sol.iterations, sol.solve_time * 1e6);
        if outcome != SolveOutcome::Optimal {
            return QpResult {
                outcome,
                controls: None,
                predicted: None,
                model_error,
                tightening,
                cost: None,
                iterations,
                solve_time_us,
                assembly_us,
            };
        }
        // Clamp to U (the solver is feasible only to its tolerance), then rebuild the
        // centres from the model so that the returned sets are exactly (5.70).
        let du: Vec<Input> = (0..n)
            .map(|j| {
                let i = u_offset + 2 * j;
                bounds(j).clamp(&Input::new(sol.x[i], sol.x[i + 1]))
            })
            .collect();
        let mut centres = Vec::with_capacity(n + 1);
        let mut dx = dx0;
        centres.push(dx + x_op);
        for (d, m) in du.iter().zip(step.models) {
            dx = m.a * dx + m.b * d + m.offset;
            centres.push(dx + x_op);
        }
        let cost = plan_cost(&centres, &du, reference, &weights);
        let controls = du.iter().map(|d| d + step.u_op).collect();
        let predicted = centres
            .iter()
            .zip(generators)
            .map(|(c, g)| Zonotope::new(DVector::from_column_slice(c.as_slice()), g))
            .collect::<Result<Vec<_>, _>>()
            .ok();
        QpResult {
            outcome,
            controls: Some(controls),
            predicted,
            model_error,
            tightening,
            cost: Some(cost),
            iterations,
            solve_time_us,
            assembly_us,
        }
    }

    /// Creates the solver on first use, or updates its data in place.
    fn load(
        &mut self,
        triplets: Triplets,
        q: Vec<f64>,
        b: Vec<f64>,
    ) -> Option<&mut DefaultSolver<f64>> {
        let (m, nv) = (self.n_rows(), self.n_vars());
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
            let solver = DefaultSolver::new(&self.p, &q, &a, &b, &self.cones, settings).ok()?;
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
    let mut out = Vec::with_capacity(n);
    let mut head = g_x.clone();
    out.push(head.clone());
    for (j, m) in models.iter().enumerate().take(n.saturating_sub(1)) {
        head = DMatrix::from_column_slice(3, 3, m.a.as_slice()) * &head;
        let mut g = DMatrix::zeros(3, m0 + 2 * (j + 1));
        g.columns_mut(0, m0).copy_from(&head);
        for (i, l) in half_widths.iter().take(j + 1).enumerate() {
            g[(0, m0 + 2 * i)] = l[0];
            g[(1, m0 + 2 * i + 1)] = l[1];
        }
        out.push(g);
    }
    out
}

/// The objective of (4.5) (docs/thesis-reading.md R15) for given centres x_{k+j} and du_j.
pub fn plan_cost(centres: &[State], du: &[Input], reference: [f64; 2], w: &Weights) -> f64 {
    let n = du.len();
    let mut cost = 0.0;
    for (j, x) in centres.iter().enumerate() {
        let q = if j < n { w.position } else { w.terminal };
        let (ex, ey) = (x[0] - reference[0], x[1] - reference[1]);
        cost += q[0] * ex * ex + q[1] * ey * ey;
    }
    for d in du {
        cost += w.input[0] * d[0] * d[0] + w.input[1] * d[1] * d[1];
    }
    cost
}
