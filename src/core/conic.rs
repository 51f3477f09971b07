//! Small helpers around Clarabel: sparse assembly by triplets, settings, and the one
//! place where every `SolverStatus` is mapped to a domain outcome.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSettingsBuilder, SolverStatus};

/// Outcome of a conic solve, decided once for every Clarabel status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveOutcome {
    /// A solution to the requested accuracy (or Clarabel's reduced accuracy).
    Optimal,
    /// The problem has no feasible point (with a certificate).
    Infeasible,
    /// The solver stopped without a usable answer (limits, numerics, callback).
    SolverFailure,
}

/// Maps every Clarabel status deliberately; there is no wildcard arm so a new status
/// added upstream fails to compile here rather than being silently accepted.
pub fn classify(status: SolverStatus) -> SolveOutcome {
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => SolveOutcome::Optimal,
        // Our QPs have a positive semidefinite P and bounded inputs; primal infeasibility
        // means the tightened walls leave no room. Dual infeasibility (an unbounded
        // objective) cannot happen for a bounded feasible set, so if Clarabel reports it
        // the answer is not trustworthy: treat it as a failure, never as success.
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            SolveOutcome::Infeasible
        }
        SolverStatus::DualInfeasible
        | SolverStatus::AlmostDualInfeasible
        | SolverStatus::Unsolved
        | SolverStatus::MaxIterations
        | SolverStatus::MaxTime
        | SolverStatus::NumericalError
        | SolverStatus::InsufficientProgress
        | SolverStatus::CallbackTerminated => SolveOutcome::SolverFailure,
    }
}

/// Accumulates a sparse matrix as (row, column, value) triplets, keeping explicit zeros so
/// that the sparsity pattern stays fixed when values change (needed for `update_A`).
#[derive(Debug, Clone, Default)]
pub struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl Triplets {
    pub fn with_capacity(n: usize) -> Self {
        Self {
            rows: Vec::with_capacity(n),
            cols: Vec::with_capacity(n),
            vals: Vec::with_capacity(n),
        }
    }

    pub fn push(&mut self, row: usize, col: usize, val: f64) {
        self.rows.push(row);
        self.cols.push(col);
        self.vals.push(val);
    }

    /// The same positions with values given by `f(k)` for the k-th triplet.
    pub fn from_values(other: &Self, f: impl Fn(usize) -> f64) -> Self {
        Self {
            rows: other.rows.clone(),
            cols: other.cols.clone(),
            vals: (0..other.vals.len()).map(f).collect(),
        }
    }

    pub fn values(&self) -> &[f64] {
        &self.vals
    }

    pub fn into_csc(self, m: usize, n: usize) -> CscMatrix<f64> {
        CscMatrix::new_from_triplets(m, n, self.rows, self.cols, self.vals)
    }
}

/// Settings shared by the verification LPs and SOCPs (containment, support): accuracy
/// over speed, bounded work.
pub fn verification_settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        // Bounded by the deadline of the request this thread serves (`budget`), if any.
        .time_limit(super::budget::time_limit(5.0).max(1e-6))
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .expect("static verification settings are valid")
}
