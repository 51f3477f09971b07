//! A structure-exploiting solver for the planner's MPC QP (4.5) with (5.68)–(5.71): the
//! states are eliminated ("condensing", [`condense`]) and the dense strictly convex QP in
//! the inputs is solved by the dual active-set method of Goldfarb & Idnani (1983)
//! ([`active_set`]), warm-started from the previous solve's active set.
//!
//! | file | job |
//! |---|---|
//! | `mod.rs` | the problem view [`MpcQp`], constraint numbering, [`QpWorkspace::solve`] |
//! | [`condense`] | dx eliminated: H, g, the constant, the dense state rows |
//! | [`active_set`] | Goldfarb–Idnani on min ½u'Hu + g'u s.t. C u ≤ d, lo ≤ u ≤ hi |
//! | [`linalg`] | in-place Cholesky, L⁻ᵀ, Givens rotations (no allocation) |
//! | [`random`] | seeded random instances (tests, benches, integration tests) |
//! | [`agreement`] | one instance solved both ways and judged (tests) |
//! | [`reference`] | the same QP uncondensed, solved by Clarabel (the test oracle) |
//!
//! Conventions. Delta state dx_j ∈ R^NX, j = 0..N, its first two components the position
//! p_j = (dx_j[0], dx_j[1]) (the unicycle's (x, y, θ): NX = 3); input du_j ∈ R^NU, j < N
//! (the unicycle's (v, ω): NU = 2, the defaults of every type here, so that a motion
//! model's QP is one instance of the same code). The objective is exactly
//! Σ_{j≤N} (w_j[0] px_j² + w_j[1] py_j² + q_j·p_j) + Σ_{j<N} Σ_i r[i] du_j[i]²
//! — the value of ½z'Pz + q'z of the repo's Clarabel form (P = 2·diag). Rows a·p_j ≤ β are normalised to |a| = 1 inside, so feasibility
//! tolerances are in metres.
//!
//! Allocation: [`QpWorkspace::new`] sizes every buffer for (N, rows per step); a solve with
//! the same sizes allocates nothing (the tests check that no buffer's capacity changes).

pub mod active_set;
pub mod agreement;
pub mod banded;
pub mod condense;
pub mod interior_point;
pub mod linalg;
pub mod polish;
pub mod random;
pub mod reference;
pub mod riccati;

#[cfg(test)]
mod ipm_tests;
#[cfg(test)]
mod tests;

use nalgebra::{SMatrix, SVector};

use active_set::{ActiveSetSolver, DualOutcome};
use condense::Condensed;

/// A row over one step's whole delta state and input, state·dx_j + input·du_j ≤ bound:
/// the passive-safety rows (docs/error-bounds.md, "Passive safety"), whose sets are images
/// of X_{k+j} under a failure's continuation and so depend on θ_j and u_j, not only on
/// the position. `input` is ignored at j = N (there is no du_N). Not normalised inside:
/// the planner builds them from unit position normals, so their slack is in metres.
/// `previous` weighs du_{j−1} (ignored at j = 0): the acceleration limits' rows on
/// consecutive inputs (docs/acceleration-limits.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtraRow<const NX: usize = 3, const NU: usize = 2> {
    pub step: usize,
    pub state: [f64; NX],
    pub input: [f64; NU],
    pub previous: [f64; NU],
    pub bound: f64,
}

impl<const NX: usize, const NU: usize> ExtraRow<NX, NU> {
    /// β − (e·dx_j + f·du_j + g·du_{j−1}): what the row leaves at a plan whose step j has
    /// `dx` and `du` and step j − 1 `previous` (ignored at j = 0, as the condensing does).
    pub fn room(&self, dx: [f64; NX], du: [f64; NU], previous: [f64; NU]) -> f64 {
        let e = dot_in_order(&self.state, &dx);
        let f = dot_in_order(&self.input, &du);
        let g = if self.step > 0 {
            dot_in_order(&self.previous, &previous)
        } else {
            0.0
        };
        self.bound - (e + f + g)
    }

    /// Whether the row has no variable in it (0 ≤ β: a row out of reach).
    pub fn is_constant(&self) -> bool {
        self.state
            .iter()
            .chain(&self.input)
            .chain(&self.previous)
            .all(|&c| c == 0.0)
    }
}

/// Σ a_i b_i summed left to right from the first product (the order the hand-written
/// sums of the unicycle's sizes had, so that their results stay bit for bit).
#[inline]
pub(crate) fn dot_in_order<const K: usize>(a: &[f64; K], b: &[f64; K]) -> f64 {
    let mut s = a[0] * b[0];
    for i in 1..K {
        s += a[i] * b[i];
    }
    s
}

/// One step's MPC QP as borrowed plain data (the planner fills its own buffers).
///
/// Lengths: `a`, `b`, `c`, `input_lo`, `input_hi`: N; `w`, `q`: N + 1;
/// `rows`, `bounds`: (N + 1)·`rows_per_step`, j-major (the rows of step j are
/// `rows[j*rows_per_step..(j+1)*rows_per_step]`).
#[derive(Debug, Clone, Copy)]
pub struct MpcQp<'a, const NX: usize = 3, const NU: usize = 2> {
    pub horizon: usize,
    /// dx_{j+1} = a[j] dx_j + b[j] du_j + c[j].
    pub a: &'a [SMatrix<f64, NX, NX>],
    pub b: &'a [SMatrix<f64, NX, NU>],
    pub c: &'a [SVector<f64, NX>],
    pub dx0: SVector<f64, NX>,
    /// Position weights w_j ≥ 0 (j = N: terminal).
    pub w: &'a [[f64; 2]],
    /// Linear position terms q_j.
    pub q: &'a [[f64; 2]],
    /// Input weights, strictly positive (they make the condensed H positive definite).
    pub r: [f64; NU],
    pub rows_per_step: usize,
    /// Row normals a (any nonzero length; normalised inside).
    pub rows: &'a [[f64; 2]],
    /// Row bounds β: a·p_j ≤ β.
    pub bounds: &'a [f64],
    pub input_lo: &'a [[f64; NU]],
    pub input_hi: &'a [[f64; NU]],
    /// Rows over (dx_j, du_j), after the state rows (see [`ExtraRow`]).
    pub extra: &'a [ExtraRow<NX, NU>],
}

/// An owned [`MpcQp`]: what the planner fills once per solve, and what tests and benches
/// generate.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcQpData<const NX: usize = 3, const NU: usize = 2> {
    pub horizon: usize,
    pub a: Vec<SMatrix<f64, NX, NX>>,
    pub b: Vec<SMatrix<f64, NX, NU>>,
    pub c: Vec<SVector<f64, NX>>,
    pub dx0: SVector<f64, NX>,
    pub w: Vec<[f64; 2]>,
    pub q: Vec<[f64; 2]>,
    pub r: [f64; NU],
    pub rows_per_step: usize,
    pub rows: Vec<[f64; 2]>,
    pub bounds: Vec<f64>,
    pub input_lo: Vec<[f64; NU]>,
    pub input_hi: Vec<[f64; NU]>,
    pub extra: Vec<ExtraRow<NX, NU>>,
}

impl<const NX: usize, const NU: usize> MpcQpData<NX, NU> {
    /// Empty, with room for a QP of horizon N and `rows_per_step` rows per step.
    pub fn with_capacity(horizon: usize, rows_per_step: usize) -> Self {
        let (n, rows) = (horizon, (horizon + 1) * rows_per_step);
        Self {
            horizon,
            a: Vec::with_capacity(n),
            b: Vec::with_capacity(n),
            c: Vec::with_capacity(n),
            dx0: SVector::zeros(),
            w: Vec::with_capacity(n + 1),
            q: Vec::with_capacity(n + 1),
            r: [0.0; NU],
            rows_per_step,
            rows: Vec::with_capacity(rows),
            bounds: Vec::with_capacity(rows),
            input_lo: Vec::with_capacity(n),
            input_hi: Vec::with_capacity(n),
            extra: Vec::new(),
        }
    }

    /// [`Self::with_capacity`] with room for `extra` rows over (dx_j, du_j).
    pub fn with_extra_capacity(horizon: usize, rows_per_step: usize, extra: usize) -> Self {
        Self {
            extra: Vec::with_capacity(extra),
            ..Self::with_capacity(horizon, rows_per_step)
        }
    }

    pub fn view(&self) -> MpcQp<'_, NX, NU> {
        MpcQp {
            horizon: self.horizon,
            a: &self.a,
            b: &self.b,
            c: &self.c,
            dx0: self.dx0,
            w: &self.w,
            q: &self.q,
            r: self.r,
            rows_per_step: self.rows_per_step,
            rows: &self.rows,
            bounds: &self.bounds,
            input_lo: &self.input_lo,
            input_hi: &self.input_hi,
            extra: &self.extra,
        }
    }
}

impl<const NX: usize, const NU: usize> MpcQp<'_, NX, NU> {
    /// Panics on inconsistent lengths: a caller bug, not a property of the data.
    pub(crate) fn check_lengths(&self) {
        let n = self.horizon;
        assert!(n >= 1, "horizon must be at least 1");
        assert_eq!(self.a.len(), n, "a: N models");
        assert_eq!(self.b.len(), n, "b: N models");
        assert_eq!(self.c.len(), n, "c: N offsets");
        assert_eq!(self.w.len(), n + 1, "w: N + 1 weights");
        assert_eq!(self.q.len(), n + 1, "q: N + 1 linear terms");
        assert_eq!(self.rows.len(), (n + 1) * self.rows_per_step, "rows");
        assert_eq!(self.bounds.len(), (n + 1) * self.rows_per_step, "bounds");
        assert_eq!(self.input_lo.len(), n, "input_lo: N boxes");
        assert_eq!(self.input_hi.len(), n, "input_hi: N boxes");
        assert!(
            self.extra.iter().all(|r| r.step <= n),
            "extra rows: steps 0..=N"
        );
    }
}

/// Which constraint an active-set entry is. Ids are stable for fixed (N, rows per step),
/// so an active set can be fed back to the next solve.
///
/// Numbering: state rows of steps j = 1..N first, `(j − 1)·rows_per_step + row`
/// (the rows of j = 0 do not depend on u and are only checked), then per input
/// component i = NU·j + k of u: `2i` is u_i ≤ hi, `2i + 1` is u_i ≥ lo.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    State { step: usize, row: usize },
    InputUpper { step: usize, component: usize },
    InputLower { step: usize, component: usize },
}

/// Maps constraint ids to [`Constraint`]s for one (N, rows per step) and NU inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConstraintNumbering<const NU: usize = 2> {
    pub horizon: usize,
    pub rows_per_step: usize,
}

impl<const NU: usize> ConstraintNumbering<NU> {
    pub fn n_state_rows(&self) -> usize {
        self.horizon * self.rows_per_step
    }

    pub fn n_constraints(&self) -> usize {
        self.n_state_rows() + 2 * NU * self.horizon
    }

    pub fn decode(&self, id: usize) -> Option<Constraint> {
        let m = self.n_state_rows();
        if id < m {
            let step = 1 + id / self.rows_per_step;
            return Some(Constraint::State {
                step,
                row: id % self.rows_per_step,
            });
        }
        let k = id - m;
        if k >= 2 * NU * self.horizon {
            return None;
        }
        let (step, component) = ((k / 2) / NU, (k / 2) % NU);
        Some(if k.is_multiple_of(2) {
            Constraint::InputUpper { step, component }
        } else {
            Constraint::InputLower { step, component }
        })
    }

    pub fn encode(&self, c: Constraint) -> usize {
        let m = self.n_state_rows();
        match c {
            Constraint::State { step, row } => (step - 1) * self.rows_per_step + row,
            Constraint::InputUpper { step, component } => m + 2 * (NU * step + component),
            Constraint::InputLower { step, component } => m + 2 * (NU * step + component) + 1,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// KKT point found and verified (feasibility, multipliers, stationarity).
    Optimal,
    /// Certified by the dual method (a violated row no step can reduce) or a violated
    /// row of step 0 (it does not depend on u).
    Infeasible,
    /// Iteration cap, a non-positive-definite H, or a final check that failed: the
    /// caller should fall back to Clarabel.
    NumericalFailure,
}

/// Tolerances and limits of [`QpWorkspace::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSettings {
    /// A constraint is violated (and enters the active set) below −`feas_tol`
    /// (metres for state rows, input units for the box).
    pub feas_tol: f64,
    /// A new normal is linearly dependent on the active ones if its component outside
    /// their span, |J₂'n|, is below `dependence_tol`·|J'n| (Goldfarb–Idnani step 2(a)).
    pub dependence_tol: f64,
    /// Cap on dual steps (add or drop); `None`: 10·(variables + constraints) + 50.
    pub max_iter: Option<usize>,
    /// Recompute u from the final active set's equality KKT system.
    pub polish: bool,
    /// The returned u must satisfy every constraint to this and stationarity to this
    /// relative to the data, else [`QpStatus::NumericalFailure`].
    pub verify_tol: f64,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            feas_tol: 1e-10,
            dependence_tol: 1e-11,
            max_iter: None,
            polish: true,
            verify_tol: 1e-9,
        }
    }
}

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum WarmStart<'a> {
    Cold,
    /// The active set the previous solve of this workspace ended with.
    Previous,
    /// Given constraint ids (invalid, duplicate or dependent ids are skipped).
    Given(&'a [usize]),
}

/// Summary of a solve; u, the active set and the multipliers are read from the workspace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSummary {
    pub status: QpStatus,
    /// The objective above at u, constant included (NaN unless optimal).
    pub objective: f64,
    /// Dual steps taken (the warm-set factorisation is not counted; see `warm_rows`).
    pub iterations: usize,
    /// Warm-start constraints kept (independent and with multipliers ≥ 0).
    pub warm_rows: usize,
    /// Largest constraint violation at u (≤ 0 when strictly feasible).
    pub max_violation: f64,
    /// |H u + g + Σ λ_k c_k|∞ at the returned point.
    pub stationarity: f64,
}

/// Every buffer of a solve, sized once for (N, rows per step).
#[derive(Debug, Clone)]
pub struct QpWorkspace<const NX: usize = 3, const NU: usize = 2> {
    numbering: ConstraintNumbering<NU>,
    /// Rows over (dx_j, du_j) after the state rows ([`ExtraRow`]): their ids follow the
    /// state rows', and the box's follow theirs.
    extra_rows: usize,
    settings: QpSettings,
    condensed: Condensed<NX, NU>,
    solver: ActiveSetSolver,
    warm: Vec<usize>,
}

impl<const NX: usize, const NU: usize> QpWorkspace<NX, NU> {
    pub fn new(horizon: usize, rows_per_step: usize, settings: QpSettings) -> Self {
        Self::with_extra(horizon, rows_per_step, 0, settings)
    }

    /// A workspace for QPs with `extra_rows` rows over (dx_j, du_j) besides the state rows.
    /// Constraint ids: the state rows of [`ConstraintNumbering`], then the extra rows, then
    /// the box (hi before lo per input component).
    pub fn with_extra(
        horizon: usize,
        rows_per_step: usize,
        extra_rows: usize,
        settings: QpSettings,
    ) -> Self {
        let numbering = ConstraintNumbering {
            horizon,
            rows_per_step,
        };
        let n = NU * horizon;
        Self {
            numbering,
            extra_rows,
            settings,
            condensed: Condensed::with_extra(horizon, rows_per_step, extra_rows),
            solver: ActiveSetSolver::new(n, numbering.n_state_rows() + extra_rows),
            warm: Vec::with_capacity(n),
        }
    }

    /// Every constraint id of this workspace: state rows, extra rows, the box.
    pub fn n_constraints(&self) -> usize {
        self.numbering.n_constraints() + self.extra_rows
    }

    pub fn numbering(&self) -> ConstraintNumbering<NU> {
        self.numbering
    }

    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }

    /// u = (du_0, …, du_{N−1}) of the last solve.
    pub fn u(&self) -> &[f64] {
        self.solver.x()
    }

    /// du_j of the last solve.
    pub fn du(&self, j: usize) -> [f64; NU] {
        let u = self.solver.x();
        std::array::from_fn(|k| u[NU * j + k])
    }

    /// Constraint ids of the last solve's active set (see [`ConstraintNumbering`]).
    pub fn active_set(&self) -> &[usize] {
        self.solver.active()
    }

    /// Multipliers (≥ 0) of [`Self::active_set`], same order.
    pub fn multipliers(&self) -> &[f64] {
        self.solver.multipliers()
    }

    /// Capacities of every buffer, to check that a solve did not allocate.
    pub fn capacities(&self) -> Vec<usize> {
        let mut v = self.condensed.capacities();
        v.extend(self.solver.capacities());
        v.push(self.warm.capacity());
        v
    }

    /// Solves `qp` (its sizes must be this workspace's). Allocation-free.
    pub fn solve(&mut self, qp: &MpcQp<'_, NX, NU>, warm: WarmStart<'_>) -> QpSummary {
        qp.check_lengths();
        assert_eq!(qp.horizon, self.numbering.horizon, "workspace horizon");
        assert_eq!(
            qp.rows_per_step, self.numbering.rows_per_step,
            "workspace rows per step"
        );
        assert_eq!(qp.extra.len(), self.extra_rows, "workspace extra rows");
        let fail = |status| QpSummary {
            status,
            objective: f64::NAN,
            iterations: 0,
            warm_rows: 0,
            max_violation: f64::NAN,
            stationarity: f64::NAN,
        };
        match warm {
            WarmStart::Cold => self.warm.clear(),
            WarmStart::Previous => {
                self.warm.clear();
                self.warm.extend_from_slice(self.solver.active());
            }
            WarmStart::Given(ids) => {
                self.warm.clear();
                let room = self.warm.capacity();
                self.warm.extend(ids.iter().copied().take(room));
            }
        }
        let st = &self.settings;
        if !self.condensed.fill(qp, st.feas_tol) {
            self.solver.reset();
            return fail(QpStatus::Infeasible);
        }
        let problem = self.condensed.problem();
        // The previous step's infeasibility proof, if it still holds, answers at once (as
        // the Riccati method's warm multipliers do); the active set is kept for the next.
        if matches!(warm, WarmStart::Previous)
            && self.solver.certificate_holds(&problem, st.feas_tol)
        {
            return fail(QpStatus::Infeasible);
        }
        let outcome = self.solver.solve(&problem, &self.warm, st);
        let stats = self.solver.stats();
        let status = match outcome {
            DualOutcome::Optimal => QpStatus::Optimal,
            DualOutcome::Infeasible => QpStatus::Infeasible,
            DualOutcome::NumericalFailure => QpStatus::NumericalFailure,
        };
        let objective = if status == QpStatus::Optimal {
            problem.objective(self.solver.x()) + self.condensed.constant()
        } else {
            f64::NAN
        };
        QpSummary {
            status,
            objective,
            iterations: stats.iterations,
            warm_rows: stats.warm_rows,
            max_violation: stats.max_violation,
            stationarity: stats.stationarity,
        }
    }
}
