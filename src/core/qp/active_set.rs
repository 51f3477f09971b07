//! The dual active-set method of Goldfarb & Idnani (1983), "A numerically stable dual
//! method for solving strictly convex quadratic programs", Math. Prog. 27:1–33, for
//! min ½u'Hu + g'u s.t. C u ≤ d, lo ≤ u ≤ hi, H positive definite.
//!
//! Internally in the paper's form n_k'u ≥ b_k (n_k = −c_k, b_k = −d_k; the slack
//! s_k = n_k'u − b_k is the same). With H = LL' and the QR factorisation
//! L⁻¹N_A = Q[R; 0] of the active normals, the paper keeps J = L⁻ᵀQ = [J₁ J₂] and R
//! (§3, eq. 3.1–3.5): for a violated constraint p the primal step is z = J₂J₂'n_p and
//! the dual step r = R⁻¹J₁'n_p (eq. 4.2–4.3). Adding a constraint rotates J'n_p to
//! (d₁, ±|d₂|, 0…) by Givens rotations on J's columns q..n (§4.1); dropping one removes
//! a column of R and restores its triangle by Givens rotations on rows, applied to J
//! likewise (§4.2). Every iterate is dual feasible (λ ≥ 0); the method stops when no
//! constraint is violated (optimal) or when a violated one admits no step: z = 0 and
//! no r_j > 0, i.e. n_p is a nonpositive combination of active normals (infeasible,
//! step 2(c)(i) of the paper).

use nalgebra::{SMatrix, SVector};

use super::linalg::{at, cholesky_in_place, dot, givens, inverse_transpose_lower, rotate_columns};
use super::QpSettings;

/// A dense QP min ½u'Hu + g'u s.t. C u ≤ d, lo ≤ u ≤ hi (borrowed).
///
/// Constraint k < m is row k of C (row-major, n wide, only the entries
/// `row_start[k]..row_len[k]` are read, the others zero); k = m + 2i is u_i ≤ hi_i and
/// k = m + 2i + 1 is u_i ≥ lo_i.
#[derive(Debug, Clone, Copy)]
pub struct DenseQp<'a, const NX: usize = 3, const NU: usize = 2> {
    pub n: usize,
    /// Column-major n × n, symmetric positive definite.
    pub h: &'a [f64],
    pub g: &'a [f64],
    pub c: &'a [f64],
    pub row_len: &'a [usize],
    /// The first entry of each row that may be nonzero (the rows on consecutive inputs have
    /// four nonzeros out of up to n).
    pub row_start: &'a [usize],
    pub d: &'a [f64],
    pub lo: &'a [f64],
    pub hi: &'a [f64],
    /// The rows' origin, if they are MPC state rows: then all of C u costs one O(N)
    /// simulation instead of O(m·n) dot products.
    pub steps: Option<StepRows<'a, NX, NU>>,
}

/// Row k of C is a_k' S_j with S_j u the position of step j = 1 + k / rows_per_step under
/// dx_{i+1} = A_i dx_i + B_i du_i, dx_0 = 0 (see `condense`).
#[derive(Debug, Clone, Copy)]
pub struct StepRows<'a, const NX: usize = 3, const NU: usize = 2> {
    pub a: &'a [SMatrix<f64, NX, NX>],
    pub b: &'a [SMatrix<f64, NX, NU>],
    /// a_k, unit length.
    pub normals: &'a [[f64; 2]],
    pub rows_per_step: usize,
}

impl<const NX: usize, const NU: usize> DenseQp<'_, NX, NU> {
    pub fn n_rows(&self) -> usize {
        self.d.len()
    }

    pub fn n_constraints(&self) -> usize {
        self.d.len() + 2 * self.n
    }

    /// ½u'Hu + g'u.
    pub fn objective(&self, u: &[f64]) -> f64 {
        let n = self.n;
        let mut f = 0.0;
        for j in 0..n {
            let hu_j = dot(&self.h[j * n..(j + 1) * n], u);
            f += u[j] * (0.5 * hu_j + self.g[j]);
        }
        f
    }

    /// Row k's entries `start..` as (start, entries): the ones before are zero, and a sum
    /// over them left out is the same sum (only a zero's sign could differ).
    fn row(&self, k: usize) -> (usize, &[f64]) {
        let n = self.n;
        let start = self.row_start[k].min(self.row_len[k]);
        (start, &self.c[k * n + start..k * n + self.row_len[k]])
    }

    /// s_k(u) = d_k − c_k'u (≥ 0 when satisfied).
    #[inline]
    pub fn slack(&self, k: usize, u: &[f64]) -> f64 {
        let m = self.n_rows();
        if k < m {
            let (start, row) = self.row(k);
            self.d[k] - dot(row, &u[start..start + row.len()])
        } else {
            let i = (k - m) / 2;
            if (k - m).is_multiple_of(2) {
                self.hi[i] - u[i]
            } else {
                u[i] - self.lo[i]
            }
        }
    }

    /// b_k − n_k'u0 = −s_k(u0) (the right-hand side of the active-set equations).
    #[inline]
    fn residual(&self, k: usize, u0: &[f64]) -> f64 {
        -self.slack(k, u0)
    }

    /// out += λ c_k.
    fn add_row(&self, k: usize, lambda: f64, out: &mut [f64]) {
        let m = self.n_rows();
        if k < m {
            let (start, row) = self.row(k);
            for (o, c) in out[start..].iter_mut().zip(row) {
                *o += lambda * c;
            }
        } else {
            let i = (k - m) / 2;
            out[i] += if (k - m).is_multiple_of(2) {
                lambda
            } else {
                -lambda
            };
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DualOutcome {
    Optimal,
    Infeasible,
    NumericalFailure,
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveStats {
    pub iterations: usize,
    pub warm_rows: usize,
    pub max_violation: f64,
    pub stationarity: f64,
}

/// The Goldfarb–Idnani state and scratch, sized once for n variables and m rows.
#[derive(Debug, Clone)]
pub struct ActiveSetSolver {
    n: usize,
    m: usize,
    /// Cholesky factor L of H.
    l: Vec<f64>,
    /// J = L⁻ᵀQ (column-major).
    j: Vec<f64>,
    /// R (column-major, upper triangle of the first q columns).
    r: Vec<f64>,
    x: Vec<f64>,
    /// The unconstrained minimiser −H⁻¹g.
    x0: Vec<f64>,
    x_keep: Vec<f64>,
    /// J'n_p.
    dv: Vec<f64>,
    z: Vec<f64>,
    rstep: Vec<f64>,
    y: Vec<f64>,
    lam_scratch: Vec<f64>,
    active: Vec<usize>,
    lambda: Vec<f64>,
    is_active: Vec<bool>,
    /// s_k(x) of every constraint.
    slacks: Vec<f64>,
    /// Weights y_k > 0 on rows k < m proving the last solve infeasible (empty otherwise):
    /// see [`Self::certificate_holds`].
    certificate: Vec<(usize, f64)>,
    stats: SolveStats,
}

impl ActiveSetSolver {
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            m,
            l: vec![0.0; n * n],
            j: vec![0.0; n * n],
            r: vec![0.0; n * n],
            x: vec![0.0; n],
            x0: vec![0.0; n],
            x_keep: vec![0.0; n],
            dv: vec![0.0; n],
            z: vec![0.0; n],
            rstep: vec![0.0; n],
            y: vec![0.0; n],
            lam_scratch: vec![0.0; n],
            active: Vec::with_capacity(n),
            lambda: Vec::with_capacity(n),
            is_active: vec![false; m + 2 * n],
            slacks: vec![0.0; m + 2 * n],
            certificate: Vec::with_capacity(n + 1),
            stats: SolveStats::default(),
        }
    }

    pub fn capacities(&self) -> Vec<usize> {
        [
            &self.l,
            &self.j,
            &self.r,
            &self.x,
            &self.x0,
            &self.x_keep,
            &self.dv,
            &self.z,
            &self.rstep,
            &self.y,
            &self.lam_scratch,
            &self.lambda,
            &self.slacks,
        ]
        .iter()
        .map(|v| v.capacity())
        .chain([
            self.active.capacity(),
            self.is_active.capacity(),
            self.certificate.capacity(),
        ])
        .collect()
    }

    pub fn x(&self) -> &[f64] {
        &self.x
    }

    pub fn active(&self) -> &[usize] {
        &self.active
    }

    pub fn multipliers(&self) -> &[f64] {
        &self.lambda
    }

    pub fn stats(&self) -> SolveStats {
        self.stats
    }

    /// Forgets the active set (so that a later warm start from it is cold).
    pub fn reset(&mut self) {
        for &k in &self.active {
            self.is_active[k] = false;
        }
        self.active.clear();
        self.lambda.clear();
        self.certificate.clear();
        self.stats = SolveStats::default();
    }

    /// Whether the weights the last solve proved its QP infeasible with also prove `qp`
    /// infeasible (Farkas's lemma, as [`super::interior_point::farkas_certificate`] on the
    /// banded form): if min over the box of Σ y_k (c_k'u − d_k) exceeds `tol`·Σ y_k, every
    /// u in the box violates some row by more than `tol`, the tolerance within which the
    /// dual method calls a row satisfied. The minimum is read off the signs of C'y. The
    /// test is exact up to rounding whatever the weights are, so a certificate carried
    /// over to a changed problem (the next control step) is a proof or is refused, never
    /// a guess. O(|y|·n); the box rows of the certificate are left out, the minimum over
    /// the box taking their place.
    pub fn certificate_holds<const NX: usize, const NU: usize>(
        &mut self,
        qp: &DenseQp<'_, NX, NU>,
        tol: f64,
    ) -> bool {
        debug_assert_eq!((qp.n, qp.n_rows()), (self.n, self.m));
        if self.certificate.is_empty() {
            return false;
        }
        self.z.fill(0.0);
        let (mut value, mut weight) = (0.0, 0.0);
        for &(k, y) in &self.certificate {
            qp.add_row(k, y, &mut self.z);
            value -= y * qp.d[k];
            weight += y;
        }
        for ((&grad, &lo), &hi) in self.z.iter().zip(qp.lo).zip(qp.hi) {
            if grad > 0.0 {
                value += grad * lo;
            } else if grad < 0.0 {
                value += grad * hi;
            }
        }
        // NaN and an infinite bound (value −∞) fail.
        weight > 0.0 && value.is_finite() && value > tol * weight
    }

    /// At step 2(c)(i) n_p = Σ r_i n_i with every r_i ≤ 0, and x lies on the active rows, so
    /// with y_p = 1, y_i = −r_i ≥ 0 the sum Σ y_k (n_k'u − b_k) is the constant s_p(x) < 0
    /// for every u. The weights on rows k < m are kept (see `certificate_holds`).
    fn record_certificate(&mut self, p: usize) {
        self.certificate.clear();
        if p < self.m {
            self.certificate.push((p, 1.0));
        }
        for (&k, &r) in self.active.iter().zip(&self.rstep) {
            if k < self.m && r < 0.0 {
                self.certificate.push((k, -r));
            }
        }
    }

    fn q(&self) -> usize {
        self.active.len()
    }

    /// dv = J'n_k with n_k = −c_k.
    fn jt_normal<const NX: usize, const NU: usize>(&mut self, qp: &DenseQp<'_, NX, NU>, k: usize) {
        let n = self.n;
        if k < self.m {
            let (start, row) = qp.row(k);
            for col in 0..n {
                let from = col * n + start;
                self.dv[col] = -dot(&self.j[from..from + row.len()], row);
            }
        } else {
            let i = (k - self.m) / 2;
            let sign = if (k - self.m).is_multiple_of(2) {
                -1.0
            } else {
                1.0
            };
            for col in 0..n {
                self.dv[col] = sign * self.j[at(n, i, col)];
            }
        }
    }

    /// |d₂|² and |d|² of dv = (d₁, d₂) split at q.
    fn dv_norms(&self) -> (f64, f64) {
        let q = self.q();
        let d2: f64 = self.dv[q..].iter().map(|v| v * v).sum();
        let d1: f64 = self.dv[..q].iter().map(|v| v * v).sum();
        (d2, d1 + d2)
    }

    fn is_dependent(&self, d2sq: f64, dsq: f64, st: &QpSettings) -> bool {
        d2sq <= st.dependence_tol * st.dependence_tol * dsq
    }

    /// Adds constraint k with multiplier `lambda` (dv = J'n_k must be current): §4.1.
    fn add(&mut self, k: usize, lambda: f64) {
        let n = self.n;
        let q = self.q();
        for i in (q + 1..n).rev() {
            let (c, s, h) = givens(self.dv[i - 1], self.dv[i]);
            if s == 0.0 {
                continue;
            }
            self.dv[i - 1] = h;
            self.dv[i] = 0.0;
            rotate_columns(&mut self.j, n, i - 1, c, s);
        }
        for i in 0..=q {
            self.r[at(n, i, q)] = self.dv[i];
        }
        self.active.push(k);
        self.lambda.push(lambda);
        self.is_active[k] = true;
    }

    /// Drops the active constraint at position l: §4.2.
    fn drop_at(&mut self, l: usize) {
        let n = self.n;
        let q = self.q();
        let k = self.active.remove(l);
        self.lambda.remove(l);
        self.is_active[k] = false;
        for col in l..q - 1 {
            // Column col + 1 (upper part and its subdiagonal entry) moves left.
            let src = at(n, 0, col + 1);
            self.r.copy_within(src..src + col + 2, at(n, 0, col));
        }
        for kk in l..q - 1 {
            let (c, s, h) = givens(self.r[at(n, kk, kk)], self.r[at(n, kk + 1, kk)]);
            self.r[at(n, kk, kk)] = h;
            self.r[at(n, kk + 1, kk)] = 0.0;
            for col in kk + 1..q - 1 {
                let (a, b) = (self.r[at(n, kk, col)], self.r[at(n, kk + 1, col)]);
                self.r[at(n, kk, col)] = c * a + s * b;
                self.r[at(n, kk + 1, col)] = -s * a + c * b;
            }
            rotate_columns(&mut self.j, n, kk, c, s);
        }
    }

    /// rstep = R⁻¹ v[..q] (back substitution).
    fn r_solve(&mut self, from_y: bool) {
        let n = self.n;
        let q = self.q();
        for i in (0..q).rev() {
            let mut s = if from_y { self.y[i] } else { self.dv[i] };
            for l in i + 1..q {
                s -= self.r[at(n, i, l)] * self.rstep[l];
            }
            self.rstep[i] = s / self.r[at(n, i, i)];
        }
    }

    /// The equality-constrained solution for the current active set (§3, eq. 3.6):
    /// y = R⁻ᵀ(b_A − N_A'u0), λ = R⁻¹y (into `rstep`), u = u0 + J₁y (into `x`).
    fn equality_solution<const NX: usize, const NU: usize>(&mut self, qp: &DenseQp<'_, NX, NU>) {
        let n = self.n;
        let q = self.q();
        for i in 0..q {
            let mut s = qp.residual(self.active[i], &self.x0);
            let r_col = &self.r[i * n..i * n + i + 1];
            for (r, y) in r_col[..i].iter().zip(&self.y[..i]) {
                s -= r * y;
            }
            self.y[i] = s / r_col[i];
        }
        self.r_solve(true);
        self.x.copy_from_slice(&self.x0);
        for i in 0..q {
            let yi = self.y[i];
            for (x, jv) in self.x.iter_mut().zip(&self.j[i * n..(i + 1) * n]) {
                *x += yi * jv;
            }
        }
    }

    /// Every slack at `self.x` into `self.slacks`.
    fn fill_slacks<const NX: usize, const NU: usize>(&mut self, qp: &DenseQp<'_, NX, NU>) {
        let m = self.m;
        match qp.steps {
            Some(steps) if steps.rows_per_step > 0 => {
                let rps = steps.rows_per_step;
                let mut dx = SVector::<f64, NX>::zeros();
                for j in 0..steps.a.len() {
                    let du = SVector::<f64, NU>::from_column_slice(&self.x[NU * j..NU * (j + 1)]);
                    dx = steps.a[j] * dx + steps.b[j] * du;
                    for k in j * rps..(j + 1) * rps {
                        let a = steps.normals[k];
                        self.slacks[k] = qp.d[k] - (a[0] * dx[0] + a[1] * dx[1]);
                    }
                }
                // Rows beyond the state rows (over whole states and inputs) are dense.
                for k in steps.normals.len()..m {
                    self.slacks[k] = qp.slack(k, &self.x);
                }
            }
            _ => {
                for k in 0..m {
                    self.slacks[k] = qp.slack(k, &self.x);
                }
            }
        }
        // The bounds, in the order of `DenseQp::slack`: u_i ≤ hi_i, then u_i ≥ lo_i.
        for (i, pair) in self.slacks[m..].chunks_exact_mut(2).enumerate() {
            pair[0] = qp.hi[i] - self.x[i];
            pair[1] = self.x[i] - qp.lo[i];
        }
    }

    /// Largest violation −s_k(x) over all constraints.
    fn max_violation<const NX: usize, const NU: usize>(&mut self, qp: &DenseQp<'_, NX, NU>) -> f64 {
        self.fill_slacks(qp);
        self.worst_slack_violation()
    }

    /// Largest −s_k in `self.slacks` as they stand.
    fn worst_slack_violation(&self) -> f64 {
        self.slacks.iter().fold(f64::NEG_INFINITY, |v, s| v.max(-s))
    }

    pub fn solve<const NX: usize, const NU: usize>(
        &mut self,
        qp: &DenseQp<'_, NX, NU>,
        warm: &[usize],
        st: &QpSettings,
    ) -> DualOutcome {
        let n = self.n;
        debug_assert_eq!(qp.n, n);
        debug_assert_eq!(qp.n_rows(), self.m);
        self.reset();
        let total = qp.n_constraints();

        self.l.copy_from_slice(qp.h);
        if !cholesky_in_place(&mut self.l, n) {
            return DualOutcome::NumericalFailure;
        }
        inverse_transpose_lower(&self.l, &mut self.j, n);
        // u0 = −H⁻¹g = −J J'g.
        for col in 0..n {
            self.y[col] = dot(&self.j[col * n..(col + 1) * n], qp.g);
        }
        self.x0.fill(0.0);
        for col in 0..n {
            let yc = self.y[col];
            for (x, jv) in self.x0.iter_mut().zip(&self.j[col * n..(col + 1) * n]) {
                *x -= yc * jv;
            }
        }
        self.x.copy_from_slice(&self.x0);

        self.warm_start(qp, warm, st);
        self.stats.warm_rows = self.q();

        let max_iter = st.max_iter.unwrap_or(10 * (n + total) + 50);
        let outcome = self.dual_iterations(qp, st, max_iter);
        if outcome != DualOutcome::Optimal {
            return outcome;
        }
        self.finish(qp, st)
    }

    /// Factorises the independent warm rows, then drops negative multipliers one at a
    /// time until the equality-constrained point is dual feasible (the precondition of
    /// the dual method); an empty set (the unconstrained minimum) always is.
    fn warm_start<const NX: usize, const NU: usize>(
        &mut self,
        qp: &DenseQp<'_, NX, NU>,
        warm: &[usize],
        st: &QpSettings,
    ) {
        let total = qp.n_constraints();
        for &k in warm {
            if k >= total || self.is_active[k] || self.q() == self.n {
                continue;
            }
            self.jt_normal(qp, k);
            let (d2sq, dsq) = self.dv_norms();
            if dsq == 0.0 || self.is_dependent(d2sq, dsq, st) {
                continue;
            }
            self.add(k, 0.0);
        }
        while self.q() > 0 {
            self.equality_solution(qp);
            let q = self.q();
            let (worst, at_min) = (0..q)
                .map(|i| (self.rstep[i], i))
                .fold((0.0, usize::MAX), |a, b| if b.0 < a.0 { b } else { a });
            if worst >= 0.0 {
                self.lambda.copy_from_slice(&self.rstep[..q]);
                break;
            }
            self.drop_at(at_min);
        }
        if self.q() == 0 {
            self.x.copy_from_slice(&self.x0);
        }
    }

    /// Steps 1–2 of the paper from a dual-feasible (x, A, λ).
    fn dual_iterations<const NX: usize, const NU: usize>(
        &mut self,
        qp: &DenseQp<'_, NX, NU>,
        st: &QpSettings,
        max_iter: usize,
    ) -> DualOutcome {
        let n = self.n;
        let total = qp.n_constraints();
        loop {
            // Step 1: the most violated constraint (rows are in metres, see `condense`).
            let mut p = usize::MAX;
            let mut worst = -st.feas_tol;
            self.fill_slacks(qp);
            for k in 0..total {
                if self.is_active[k] {
                    continue;
                }
                let s = self.slacks[k];
                if s < worst {
                    worst = s;
                    p = k;
                }
            }
            if p == usize::MAX {
                return DualOutcome::Optimal;
            }
            let mut lam_p = 0.0;
            // Step 2: until p is added.
            loop {
                self.stats.iterations += 1;
                if self.stats.iterations > max_iter {
                    return DualOutcome::NumericalFailure;
                }
                let q = self.q();
                self.jt_normal(qp, p);
                // z = J₂d₂, r = R⁻¹d₁ (eq. 4.2–4.3).
                self.z.fill(0.0);
                for col in q..n {
                    let dc = self.dv[col];
                    for (z, jv) in self.z.iter_mut().zip(&self.j[col * n..(col + 1) * n]) {
                        *z += dc * jv;
                    }
                }
                self.r_solve(false);
                // Partial (dual) step length t1: the first active multiplier to reach 0.
                let mut t1 = f64::INFINITY;
                let mut blocking = usize::MAX;
                for i in 0..q {
                    let ri = self.rstep[i];
                    if ri > 0.0 {
                        let t = self.lambda[i] / ri;
                        if t < t1 {
                            t1 = t;
                            blocking = i;
                        }
                    }
                }
                // Full (primal) step length t2: s_p reaches 0; n_p'z = |d₂|².
                let (d2sq, dsq) = self.dv_norms();
                let s_p = qp.slack(p, &self.x);
                let t2 = if dsq == 0.0 || self.is_dependent(d2sq, dsq, st) {
                    f64::INFINITY
                } else {
                    (-s_p).max(0.0) / d2sq
                };
                if t1 == f64::INFINITY && t2 == f64::INFINITY {
                    // n_p is a nonpositive combination of active normals: infeasible.
                    self.record_certificate(p);
                    return DualOutcome::Infeasible;
                }
                if t2 == f64::INFINITY {
                    // Dual step only, then drop the blocking constraint (step 2(c)(ii)).
                    for i in 0..q {
                        self.lambda[i] = (self.lambda[i] - t1 * self.rstep[i]).max(0.0);
                    }
                    lam_p += t1;
                    self.drop_at(blocking);
                    continue;
                }
                let t = t1.min(t2);
                for (x, z) in self.x.iter_mut().zip(&self.z) {
                    *x += t * z;
                }
                for i in 0..q {
                    self.lambda[i] = (self.lambda[i] - t * self.rstep[i]).max(0.0);
                }
                lam_p += t;
                if t2 <= t1 {
                    // Full step: p becomes active (dv is still J'n_p).
                    self.add(p, lam_p);
                    break;
                }
                self.drop_at(blocking);
            }
        }
    }

    /// Polish (optional) and verify the KKT conditions at the returned point.
    fn finish<const NX: usize, const NU: usize>(
        &mut self,
        qp: &DenseQp<'_, NX, NU>,
        st: &QpSettings,
    ) -> DualOutcome {
        let n = self.n;
        let q = self.q();
        // `dual_iterations` returns `Optimal` right after filling the slacks of this x.
        let mut violation = self.worst_slack_violation();
        if st.polish && q > 0 {
            self.x_keep.copy_from_slice(&self.x);
            self.lam_scratch[..q].copy_from_slice(&self.lambda);
            self.equality_solution(qp);
            let polished = self.max_violation(qp);
            let dual_ok = self.rstep[..q].iter().all(|&l| l >= -st.verify_tol);
            if dual_ok && polished <= violation.max(st.feas_tol) {
                violation = polished;
                for i in 0..q {
                    self.lambda[i] = self.rstep[i].max(0.0);
                }
            } else {
                self.x.copy_from_slice(&self.x_keep);
                self.lambda.copy_from_slice(&self.lam_scratch[..q]);
            }
        }
        // Stationarity H u + g + Σ λ_k c_k = 0, relative to the size of its terms.
        let mut scale: f64 = 1.0;
        self.z.copy_from_slice(qp.g);
        for col in 0..n {
            let hx = dot(&qp.h[col * n..(col + 1) * n], &self.x);
            self.z[col] += hx;
            scale = scale.max(hx.abs()).max(qp.g[col].abs());
        }
        for i in 0..q {
            qp.add_row(self.active[i], self.lambda[i], &mut self.z);
            scale = scale.max(self.lambda[i]);
        }
        let stationarity = self.z.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        self.stats.max_violation = violation;
        self.stats.stationarity = stationarity;
        if violation > st.verify_tol || stationarity > st.verify_tol * scale {
            return DualOutcome::NumericalFailure;
        }
        DualOutcome::Optimal
    }
}
