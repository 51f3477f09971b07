//! Exact polish on an identified active set, in the style of OSQP's (Stellato et al. 2020,
//! "OSQP: an operator splitting solver for quadratic programs", Math. Prog. Comp. 12, §5.2):
//! the inequalities guessed active become equalities, the equality-constrained QP
//!
//! [ P   E'  C_A' ] [z]   [−g]
//! [ E   0   0    ] [ν] = [ e]      (E z = e: x_0 = dx_0 and the dynamics)
//! [ C_A 0   0    ] [λ]   [d_A]
//!
//! is solved by a sparse LDL' factorisation (QDLDL, the one Clarabel ships) of the
//! quasi-definite regularisation (P + σI, −δI) followed by iterative refinement against
//! the unregularised matrix, so the result is exact to rounding. It is accepted only as a
//! KKT point of the inequality QP: primal feasible to `feas_tol` on every row and box
//! bound, and λ ≥ 0 on the active ones (then, the QP being convex, it is the optimum).
//!
//! The pattern has a slot for every inequality, so that the symbolic factorisation is
//! done once per (N, rows per step): an inactive row's column holds zeros and −1 on the
//! diagonal (λ = 0). No allocation per polish.

use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettingsBuilder};
use nalgebra::SVector;

use super::banded::{cost_scale, objective, simulate_into, Row, StageRows};
use super::{ConstraintNumbering, MpcQp};

/// Why a polished point was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PolishOutcome {
    /// A verified KKT point: u, x and the multipliers are in the polisher.
    Accepted { objective: f64, max_violation: f64 },
    /// Some row or bound is violated by more than the tolerance at the polished point
    /// (an active constraint was missed).
    Infeasible { max_violation: f64 },
    /// An active constraint's multiplier is negative (a constraint is active only by
    /// chance, or the guess included a dependent row).
    WrongSign { min_multiplier: f64 },
    /// The factorisation failed or the refinement did not converge.
    Singular,
}

/// Tolerances of [`Polisher::polish`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolishSettings {
    /// Every row and bound must hold to this (metres for rows, input units for the box).
    pub feas_tol: f64,
    /// Active multipliers must be ≥ −`sign_tol`·max(1, max |λ|).
    pub sign_tol: f64,
}

impl Default for PolishSettings {
    fn default() -> Self {
        Self {
            feas_tol: 1e-12,
            sign_tol: 1e-10,
        }
    }
}

/// Static regularisation of the primal (σ) and dual (δ) blocks; refinement removes it.
const SIGMA: f64 = 1e-9;
const DELTA: f64 = 1e-9;
const MAX_REFINE: usize = 12;

/// One entry of the upper triangle: (row, column).
type Entry = (usize, usize);

#[derive(Debug)]
pub struct Polisher<const NX: usize = 3, const NU: usize = 2> {
    numbering: ConstraintNumbering<NU>,
    n_z: usize,
    dim: usize,
    /// Upper-triangle entries in generation order; the first `dim` are the diagonal.
    entries: Vec<Entry>,
    /// The unregularised values, generation order.
    values: Vec<f64>,
    /// The regularised values handed to the factorisation, generation order.
    reg_values: Vec<f64>,
    /// For entry t, its place in the CSC value array.
    csc_index: Vec<usize>,
    ldl: QDLDLFactorisation<f64>,
    rhs: Vec<f64>,
    sol: Vec<f64>,
    res: Vec<f64>,
    step: Vec<f64>,
    active: Vec<bool>,
    /// Active ids standing for a pinned pair (no sign condition).
    equality: Vec<bool>,
    x: Vec<SVector<f64, NX>>,
    u: Vec<SVector<f64, NU>>,
}

/// z = [dx_0, du_0, dx_1, du_1, …, dx_N]: where dx_j and du_j start.
const fn stage(j: usize, nx: usize, nu: usize) -> (usize, usize) {
    ((nx + nu) * j, (nx + nu) * j + nx)
}

impl<const NX: usize, const NU: usize> Polisher<NX, NU> {
    pub fn new(numbering: ConstraintNumbering<NU>) -> Self {
        let n = numbering.horizon;
        let n_z = (NX + NU) * n + NX;
        let n_eq = NX * (n + 1);
        let m = numbering.n_constraints();
        let dim = n_z + n_eq + m;
        let ix = |j: usize| stage(j, NX, NU).0;
        let iu = |j: usize| stage(j, NX, NU).1;
        let mut entries: Vec<Entry> = (0..dim).map(|i| (i, i)).collect();
        for i in 0..NX {
            entries.push((ix(0) + i, n_z + i));
        }
        for j in 0..n {
            for i in 0..NX {
                let col = n_z + NX * (j + 1) + i;
                entries.push((ix(j + 1) + i, col));
                entries.extend((0..NX).map(|l| (ix(j) + l, col)));
                entries.extend((0..NU).map(|l| (iu(j) + l, col)));
            }
        }
        for id in 0..m {
            let col = n_z + n_eq + id;
            match numbering.decode(id).expect("id below n_constraints") {
                super::Constraint::State { step, .. } => {
                    entries.push((ix(step), col));
                    entries.push((ix(step) + 1, col));
                }
                super::Constraint::InputUpper { step, component }
                | super::Constraint::InputLower { step, component } => {
                    entries.push((iu(step) + component, col))
                }
            }
        }
        // CSC of the upper triangle, entries sorted by (column, row).
        let mut order: Vec<usize> = (0..entries.len()).collect();
        order.sort_by_key(|&t| (entries[t].1, entries[t].0));
        let mut csc_index = vec![0; entries.len()];
        let mut colptr = vec![0; dim + 1];
        let mut rowval = Vec::with_capacity(entries.len());
        for (pos, &t) in order.iter().enumerate() {
            csc_index[t] = pos;
            colptr[entries[t].1 + 1] += 1;
            rowval.push(entries[t].0);
        }
        for c in 0..dim {
            colptr[c + 1] += colptr[c];
        }
        let signs: Vec<i8> = (0..dim).map(|i| if i < n_z { 1 } else { -1 }).collect();
        let mut nzval = vec![0.0; entries.len()];
        for i in 0..dim {
            nzval[csc_index[i]] = f64::from(signs[i]);
        }
        let k = CscMatrix::new(dim, dim, colptr, rowval, nzval);
        let settings = QDLDLSettingsBuilder::default()
            .Dsigns(signs)
            .build()
            .expect("static QDLDL settings are valid");
        let ldl = QDLDLFactorisation::new(&k, Some(settings))
            .expect("the KKT pattern is square, upper triangular, with a full diagonal");
        let n_entries = entries.len();
        Self {
            numbering,
            n_z,
            dim,
            entries,
            values: vec![0.0; n_entries],
            reg_values: vec![0.0; n_entries],
            csc_index,
            ldl,
            rhs: vec![0.0; dim],
            sol: vec![0.0; dim],
            res: vec![0.0; dim],
            step: vec![0.0; dim],
            active: vec![false; m],
            equality: vec![false; m],
            x: Vec::with_capacity(n + 1),
            u: vec![SVector::zeros(); n],
        }
    }

    pub fn capacities(&self) -> Vec<usize> {
        vec![
            self.entries.capacity(),
            self.values.capacity(),
            self.reg_values.capacity(),
            self.rhs.capacity(),
            self.sol.capacity(),
            self.res.capacity(),
            self.step.capacity(),
            self.active.capacity(),
            self.equality.capacity(),
            self.x.capacity(),
            self.u.capacity(),
        ]
    }

    /// The polished inputs du_0..du_{N−1} (valid after an accepted polish).
    pub fn u(&self) -> &[SVector<f64, NU>] {
        &self.u
    }

    /// C_id z − d_id at the last polished point.
    pub fn violation(&self, rows: &StageRows<NU>, id: usize) -> f64 {
        rows.eval(id, &self.x, &self.u) - rows.d(id)
    }

    /// Whether `id` entered the last polish as an equality without a sign condition.
    pub fn is_pinned(&self, id: usize) -> bool {
        self.equality[id]
    }

    /// The multiplier of inequality `id` (0 unless it was in the active guess).
    pub fn multiplier(&self, id: usize) -> f64 {
        self.sol[self.n_z + NX * (self.numbering.horizon + 1) + id]
    }

    /// Repair of an [`PolishOutcome::Infeasible`] guess: every row violated by more than
    /// `feas_tol` at the polished point joins. False if none was outside the guess.
    pub fn join_violated(&self, rows: &StageRows<NU>, guess: &mut [bool], feas_tol: f64) -> bool {
        let mut added = false;
        for (id, g) in guess.iter_mut().enumerate() {
            if !*g && self.violation(rows, id) > feas_tol {
                *g = true;
                added = true;
            }
        }
        added
    }

    /// Repair of a [`PolishOutcome::WrongSign`] guess: the sign-constrained rows whose
    /// multiplier is at most half the most negative one leave.
    pub fn drop_wrong_signed(&self, guess: &mut [bool], min_multiplier: f64) {
        let cut = min_multiplier.min(0.0) * 0.5;
        for (id, g) in guess.iter_mut().enumerate() {
            if *g && !self.is_pinned(id) && self.multiplier(id) <= cut {
                *g = false;
            }
        }
    }

    /// Polishes on the inequalities `is_active(id)` says are active. Active rows that
    /// repeat another active row of their step (the same normal and bound) are dropped, and
    /// a pair that pins a row from both sides (opposite normals and bounds: a slab of width
    /// zero, or an input box with lo = hi) becomes one equality whose multiplier may take
    /// either sign: the dependent rows would make the system singular.
    pub fn polish(
        &mut self,
        qp: &MpcQp<'_, NX, NU>,
        rows: &StageRows<NU>,
        settings: &PolishSettings,
        is_active: impl Fn(usize) -> bool,
    ) -> PolishOutcome {
        let m = self.numbering.n_constraints();
        for id in 0..m {
            self.active[id] = is_active(id);
        }
        self.equality.fill(false);
        self.merge_dependent(rows);
        self.load(qp, rows);
        if !self.factor_and_refine() {
            return PolishOutcome::Singular;
        }
        for j in 0..qp.horizon {
            let k = stage(j, NX, NU).1;
            self.u[j] = SVector::from_column_slice(&self.sol[k..k + NU]);
        }
        simulate_into(qp, &self.u, &mut self.x);
        let max_violation = rows.max_violation(&self.x, &self.u);
        // A NaN violation is refused too.
        if max_violation.is_nan() || max_violation > settings.feas_tol {
            return PolishOutcome::Infeasible { max_violation };
        }
        let (mut min_l, mut max_l) = (f64::INFINITY, 0.0f64);
        for id in (0..m).filter(|&id| self.active[id] && !self.equality[id]) {
            let l = self.multiplier(id);
            min_l = min_l.min(l);
            max_l = max_l.max(l.abs());
        }
        if min_l < -settings.sign_tol * max_l.max(1.0) {
            return PolishOutcome::WrongSign {
                min_multiplier: min_l,
            };
        }
        PolishOutcome::Accepted {
            objective: objective(qp, &self.x, &self.u),
            max_violation,
        }
    }

    /// Drops active rows that depend on another active row of their step (see
    /// [`Self::polish`]), marking pinned pairs in `equality`.
    fn merge_dependent(&mut self, rows: &StageRows<NU>) {
        const SAME: f64 = 1e-12;
        let rps = self.numbering.rows_per_step;
        let n_state = self.numbering.n_state_rows();
        for first in (0..n_state).step_by(rps.max(1)) {
            for a in first..first + rps {
                for b in a + 1..first + rps {
                    if !(self.active[a] && self.active[b]) {
                        continue;
                    }
                    let (Row::Position { normal: na, .. }, Row::Position { normal: nb, .. }) =
                        (rows.row(a), rows.row(b))
                    else {
                        continue;
                    };
                    let (da, db) = (rows.d(a), rows.d(b));
                    let close = |s: f64| {
                        (na[0] - s * nb[0]).abs() <= SAME
                            && (na[1] - s * nb[1]).abs() <= SAME
                            && (da - s * db).abs() <= SAME
                    };
                    if close(1.0) {
                        self.active[b] = false;
                    } else if close(-1.0) {
                        self.active[b] = false;
                        self.equality[a] = true;
                    }
                }
            }
        }
        let m = self.numbering.n_constraints();
        for id in (n_state..m).step_by(2) {
            if self.active[id] && self.active[id + 1] {
                // Both bounds of one component: an equality if lo = hi, else a wrong guess
                // that the checks will refuse.
                self.active[id + 1] = false;
                self.equality[id] = (rows.d(id) + rows.d(id + 1)).abs() <= SAME;
            }
        }
    }

    /// The values of the KKT matrix and right-hand side for `qp` and the active guess.
    fn load(&mut self, qp: &MpcQp<'_, NX, NU>, rows: &StageRows<NU>) {
        let n = qp.horizon;
        let (n_z, n_eq) = (self.n_z, NX * (n + 1));
        let mut t = 0;
        let mut put = |vals: &mut Vec<f64>, v: f64| {
            vals[t] = v;
            t += 1;
        };
        // The objective divided by `cost_scale` (see there); λ is scaled by 1 / scale.
        let scale = cost_scale(qp);
        let k = 2.0 / scale;
        let vals = &mut self.values;
        for j in 0..=n {
            for i in 0..NX {
                put(vals, if i < 2 { k * qp.w[j][i] } else { 0.0 });
            }
            if j < n {
                for r in qp.r {
                    put(vals, k * r);
                }
            }
        }
        for _ in 0..n_eq {
            put(vals, 0.0);
        }
        for id in 0..self.active.len() {
            put(vals, if self.active[id] { 0.0 } else { -1.0 });
        }
        for _ in 0..NX {
            put(vals, 1.0);
        }
        for j in 0..n {
            for i in 0..NX {
                put(vals, 1.0);
                for l in 0..NX {
                    put(vals, -qp.a[j][(i, l)]);
                }
                for l in 0..NU {
                    put(vals, -qp.b[j][(i, l)]);
                }
            }
        }
        for id in 0..self.active.len() {
            let on = if self.active[id] { 1.0 } else { 0.0 };
            match rows.row(id) {
                Row::Position { normal, .. } => {
                    put(vals, on * normal[0]);
                    put(vals, on * normal[1]);
                }
                Row::Input { sign, .. } => put(vals, on * sign),
            }
        }
        debug_assert_eq!(t, self.entries.len());
        self.reg_values.copy_from_slice(&self.values);
        for i in 0..self.dim {
            if i < n_z {
                self.reg_values[i] += SIGMA;
            } else if i < n_z + n_eq || self.active[i - n_z - n_eq] {
                self.reg_values[i] -= DELTA;
            }
        }
        self.rhs.fill(0.0);
        for j in 0..=n {
            let x = stage(j, NX, NU).0;
            self.rhs[x] = -qp.q[j][0] / scale;
            self.rhs[x + 1] = -qp.q[j][1] / scale;
        }
        for i in 0..NX {
            self.rhs[n_z + i] = qp.dx0[i];
        }
        for j in 0..n {
            for i in 0..NX {
                self.rhs[n_z + NX * (j + 1) + i] = qp.c[j][i];
            }
        }
        for id in 0..self.active.len() {
            if self.active[id] {
                self.rhs[n_z + n_eq + id] = rows.d(id);
            }
        }
    }

    /// K̃ = LDL', then sol ← sol + K̃⁻¹(rhs − K sol) until the residual stops shrinking.
    fn factor_and_refine(&mut self) -> bool {
        self.ldl.update_values(&self.csc_index, &self.reg_values);
        if self.ldl.refactor().is_err() {
            return false;
        }
        self.sol.copy_from_slice(&self.rhs);
        self.ldl.solve(&mut self.sol);
        let scale = self.rhs.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let mut last = f64::INFINITY;
        for _ in 0..MAX_REFINE {
            self.residual();
            let r = self.res.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if !r.is_finite() {
                return false;
            }
            if r <= 1e-15 * scale || r >= last {
                return r <= 1e-9 * scale;
            }
            last = r;
            self.step.copy_from_slice(&self.res);
            self.ldl.solve(&mut self.step);
            for (s, d) in self.sol.iter_mut().zip(&self.step) {
                *s += d;
            }
        }
        true
    }

    /// res = rhs − K sol with the unregularised K (upper triangle mirrored).
    fn residual(&mut self) {
        self.res.copy_from_slice(&self.rhs);
        for (t, &(r, c)) in self.entries.iter().enumerate() {
            let v = self.values[t];
            self.res[r] -= v * self.sol[c];
            if r != c {
                self.res[c] -= v * self.sol[r];
            }
        }
    }
}
