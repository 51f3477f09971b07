//! Mehrotra's predictor–corrector primal–dual interior-point method (Mehrotra 1992, "On
//! the implementation of a primal-dual interior point method", SIAM J. Optim. 2(4); the
//! form of Nocedal & Wright, "Numerical Optimization", 2nd ed., Algorithm 16.4) on the
//! banded MPC QP ([`super::banded`]), every Newton system solved by the Riccati recursion
//! ([`super::riccati`], Rao, Wright & Rawlings 1998): O(N) per iteration.
//!
//! The QP: min ½z'Hz + g'z s.t. dynamics (exact at every iterate: z is always a Riccati
//! solution, and steps between two such points keep them), C z + s = d, s ≥ 0, with
//! multipliers y ≥ 0. Eliminating ds and dy from the Newton equations (N&W 16.58) leaves
//! (H + C'ΣC) dz + E'dν = …, Σ = Y S⁻¹, which is the LQ problem whose solution is the new
//! point z⁺ = z + dz directly: min ½z⁺'(H + C'ΣC)z⁺ + g̃'z⁺ s.t. dynamics, with
//! g̃ = g + C'γ, γ_i = y_i − Σ_i (Cz)_i − (r_c,i − y_i r_p,i)/s_i, r_p = Cz + s − d and
//! r_c = s∘y (predictor) or s∘y + ds_aff∘dy_aff − σμ (corrector, σ = (μ_aff/μ)³).
//!
//! The interior point is not the answer: once μ is small, the rows with y_i > s_i are
//! taken as the active set and [`super::polish`] solves the QP with them as equalities
//! exactly, accepted only as a verified KKT point (so no row is crossed by the method's
//! tolerance). Guesses are repaired a few times; when none polishes to a KKT point (at a
//! degenerate vertex, e.g. a set that is feasible by 1e-7), the condensed active-set
//! method finishes from the last guess, exactly. Infeasibility is certified, not guessed: y on the position rows, scaled,
//! tends to a Farkas certificate ([`farkas_certificate`]), checked at every iteration.

use nalgebra::{SMatrix, SVector};

use super::banded::{cost_scale, Row, StageRows};
use super::polish::{PolishOutcome, PolishSettings, Polisher};
use super::riccati::Riccati;
use super::{ConstraintNumbering, MpcQp, QpSettings, QpStatus, QpWorkspace, WarmStart};

/// Repairs of a refused active-set guess before the iterations go on.
const MAX_REPAIRS: usize = 8;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IpmSettings {
    /// Interior-point iterations before giving up (numerical failure).
    pub max_iter: usize,
    /// Polishing is tried once μ (= s'y / m) is below this.
    pub polish_mu: f64,
    /// Below this μ without an accepted polish, the method gives up.
    pub min_mu: f64,
    /// Fraction of the step to the boundary of s, y ≥ 0.
    pub step_fraction: f64,
    /// A violated step-0 row, or a certificate with a weighted violation above this
    /// (metres), is infeasibility.
    pub feas_tol: f64,
    pub polish: PolishSettings,
}

impl Default for IpmSettings {
    fn default() -> Self {
        Self {
            max_iter: 60,
            polish_mu: 1e-7,
            min_mu: 1e-15,
            step_fraction: 0.995,
            feas_tol: 1e-10,
            polish: PolishSettings::default(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IpmSummary {
    pub status: QpStatus,
    /// The objective at the polished point (NaN unless optimal).
    pub objective: f64,
    pub iterations: usize,
    /// Polishes tried (one per new active-set guess and repair).
    pub polish_attempts: usize,
    /// No guess polished to a KKT point and the condensed active-set method, warm-started
    /// from the last guess, solved the QP instead (degenerate vertices).
    pub active_set_finish: bool,
    /// Largest violation at the returned point (NaN unless optimal).
    pub max_violation: f64,
}

/// Every buffer of the method, sized once for (N, rows per step).
#[derive(Debug)]
pub struct InteriorPoint<const NX: usize = 3, const NU: usize = 2> {
    numbering: ConstraintNumbering<NU>,
    settings: IpmSettings,
    rows: StageRows<NU>,
    riccati: Riccati<NX, NU>,
    polisher: Polisher<NX, NU>,
    q_mat: Vec<SMatrix<f64, NX, NX>>,
    r_diag: Vec<SVector<f64, NU>>,
    q_lin: Vec<SVector<f64, NX>>,
    r_lin: Vec<SVector<f64, NU>>,
    x: Vec<SVector<f64, NX>>,
    u: Vec<SVector<f64, NU>>,
    x_new: Vec<SVector<f64, NX>>,
    u_new: Vec<SVector<f64, NU>>,
    s: Vec<f64>,
    y: Vec<f64>,
    cz: Vec<f64>,
    rp: Vec<f64>,
    rc: Vec<f64>,
    gamma: Vec<f64>,
    ds: Vec<f64>,
    dy: Vec<f64>,
    ds_aff: Vec<f64>,
    dy_aff: Vec<f64>,
    guess: Vec<bool>,
    tried: Vec<bool>,
    lambda: Vec<SVector<f64, NX>>,
    finish: QpWorkspace<NX, NU>,
    finish_ids: Vec<usize>,
    /// The last optimal solve's du_j.
    du: Vec<[f64; NU]>,
    /// The objective is divided by this inside the iterations (see [`cost_scale`]).
    cost_scale: f64,
}

impl<const NX: usize, const NU: usize> InteriorPoint<NX, NU> {
    pub fn new(horizon: usize, rows_per_step: usize, settings: IpmSettings) -> Self {
        let numbering = ConstraintNumbering {
            horizon,
            rows_per_step,
        };
        let (n, m) = (horizon, numbering.n_constraints());
        Self {
            numbering,
            settings,
            rows: StageRows::new(numbering),
            riccati: Riccati::new(n),
            polisher: Polisher::new(numbering),
            q_mat: vec![SMatrix::zeros(); n + 1],
            r_diag: vec![SVector::zeros(); n],
            q_lin: vec![SVector::zeros(); n + 1],
            r_lin: vec![SVector::zeros(); n],
            x: vec![SVector::zeros(); n + 1],
            u: vec![SVector::zeros(); n],
            x_new: vec![SVector::zeros(); n + 1],
            u_new: vec![SVector::zeros(); n],
            s: vec![0.0; m],
            y: vec![0.0; m],
            cz: vec![0.0; m],
            rp: vec![0.0; m],
            rc: vec![0.0; m],
            gamma: vec![0.0; m],
            ds: vec![0.0; m],
            dy: vec![0.0; m],
            ds_aff: vec![0.0; m],
            dy_aff: vec![0.0; m],
            guess: vec![false; m],
            tried: vec![false; m],
            lambda: vec![SVector::zeros(); n + 1],
            finish: QpWorkspace::new(n, rows_per_step, QpSettings::default()),
            finish_ids: Vec::with_capacity(m),
            du: vec![[0.0; NU]; n],
            cost_scale: 1.0,
        }
    }

    pub fn numbering(&self) -> ConstraintNumbering<NU> {
        self.numbering
    }

    /// Capacities of every buffer, to check that a solve did not allocate.
    pub fn capacities(&self) -> Vec<usize> {
        let mut v = self.rows.capacities().to_vec();
        v.extend(self.riccati.capacities());
        v.extend(self.polisher.capacities());
        v.extend([
            self.q_mat.capacity(),
            self.r_diag.capacity(),
            self.q_lin.capacity(),
            self.r_lin.capacity(),
            self.x.capacity(),
            self.u.capacity(),
            self.x_new.capacity(),
            self.u_new.capacity(),
            self.lambda.capacity(),
        ]);
        for b in [
            &self.s,
            &self.y,
            &self.cz,
            &self.rp,
            &self.rc,
            &self.gamma,
            &self.ds,
            &self.dy,
            &self.ds_aff,
            &self.dy_aff,
        ] {
            v.push(b.capacity());
        }
        v.extend([self.guess.capacity(), self.tried.capacity()]);
        v.extend(self.finish.capacities());
        v.extend([self.finish_ids.capacity(), self.du.capacity()]);
        v
    }

    /// du_j of the last optimal solve.
    pub fn du(&self, j: usize) -> [f64; NU] {
        self.du[j]
    }

    /// Whether inequality `id` was in the last optimal solve's active set.
    pub fn is_active(&self, id: usize) -> bool {
        self.guess[id]
    }

    /// Solves `qp` (its sizes must be this workspace's). Allocation-free.
    pub fn solve(&mut self, qp: &MpcQp<'_, NX, NU>) -> IpmSummary {
        let mut summary = self.interior_point(qp);
        match summary.status {
            QpStatus::Optimal => {
                for (d, u) in self.du.iter_mut().zip(self.polisher.u()) {
                    *d = (*u).into();
                }
            }
            QpStatus::NumericalFailure => {
                if summary.polish_attempts == 0 {
                    // No guess polished yet (an infeasible QP whose multipliers overflowed
                    // the Newton matrix before the certificate showed, or the cap): the
                    // rows the iterate holds tightest start the dual method, which
                    // certifies infeasibility exactly.
                    for i in 0..self.rows.len() {
                        self.guess[i] = self.y[i] > self.s[i];
                    }
                }
                self.finish_ids.clear();
                self.finish_ids
                    .extend((0..self.rows.len()).filter(|&id| self.guess[id]));
                let s = self.finish.solve(qp, WarmStart::Given(&self.finish_ids));
                summary.active_set_finish = true;
                summary.status = s.status;
                if s.status == QpStatus::Optimal {
                    summary.objective = s.objective;
                    summary.max_violation = s.max_violation;
                    self.guess.fill(false);
                    for &id in self.finish.active_set() {
                        self.guess[id] = true;
                    }
                    for (j, d) in self.du.iter_mut().enumerate() {
                        *d = self.finish.du(j);
                    }
                }
            }
            _ => {}
        }
        summary
    }

    fn interior_point(&mut self, qp: &MpcQp<'_, NX, NU>) -> IpmSummary {
        qp.check_lengths();
        assert_eq!(qp.horizon, self.numbering.horizon, "workspace horizon");
        assert_eq!(
            qp.rows_per_step, self.numbering.rows_per_step,
            "rows per step"
        );
        let mut summary = IpmSummary {
            status: QpStatus::NumericalFailure,
            objective: f64::NAN,
            iterations: 0,
            polish_attempts: 0,
            active_set_finish: false,
            max_violation: f64::NAN,
        };
        let st = self.settings;
        if !self.rows.fill(qp, st.feas_tol) {
            summary.status = QpStatus::Infeasible;
            return summary;
        }
        let m = self.rows.len();
        self.cost_scale = cost_scale(qp);
        self.tried.fill(false);
        let mut tried_any = false;

        // Start: the minimiser of ½z'Hz + g'z + ½|Cz − d|² (Σ = I, γ = −d), s its slack
        // lifted to ≥ 1, y = 1.
        self.s.fill(1.0);
        self.y.fill(1.0);
        for i in 0..m {
            self.gamma[i] = -self.rows.d(i);
        }
        if !self.newton_matrix(qp) {
            return summary;
        }
        self.newton_point(qp);
        self.x.copy_from_slice(&self.x_new);
        self.u.copy_from_slice(&self.u_new);
        for i in 0..m {
            let c = self.rows.eval(i, &self.x, &self.u);
            self.s[i] = (self.rows.d(i) - c).max(1.0);
        }

        for it in 0..st.max_iter {
            summary.iterations = it;
            let mut mu = 0.0;
            let mut rp_max = 0.0f64;
            for i in 0..m {
                self.cz[i] = self.rows.eval(i, &self.x, &self.u);
                self.rp[i] = self.cz[i] + self.s[i] - self.rows.d(i);
                rp_max = rp_max.max(self.rp[i].abs());
                mu += self.s[i] * self.y[i];
            }
            mu /= m as f64;
            if !mu.is_finite() {
                return summary;
            }
            if mu <= st.polish_mu && rp_max <= 1e-6 {
                for i in 0..m {
                    self.guess[i] = self.y[i] > self.s[i];
                }
                if !tried_any || self.guess != self.tried {
                    tried_any = true;
                    self.tried.copy_from_slice(&self.guess);
                    if let Some((objective, max_violation)) =
                        self.polish_and_repair(qp, &mut summary)
                    {
                        summary.status = QpStatus::Optimal;
                        summary.objective = objective;
                        summary.max_violation = max_violation;
                        return summary;
                    }
                }
            }
            if farkas_certificate(
                qp,
                &self.rows,
                &self.y,
                st.feas_tol,
                &mut self.lambda,
                &mut self.x_new,
                &mut self.u_new,
            ) {
                summary.status = QpStatus::Infeasible;
                return summary;
            }
            if mu < st.min_mu {
                return summary;
            }

            // Predictor (affine scaling): r_c = s∘y.
            for i in 0..m {
                self.rc[i] = self.s[i] * self.y[i];
            }
            if !self.newton_matrix(qp) {
                return summary;
            }
            self.direction(qp);
            let a_aff = self.max_step(1.0);
            let mut mu_aff = 0.0;
            for i in 0..m {
                mu_aff += (self.s[i] + a_aff * self.ds[i]) * (self.y[i] + a_aff * self.dy[i]);
            }
            mu_aff /= m as f64;
            let sigma = (mu_aff / mu).clamp(0.0, 1.0).powi(3);
            self.ds_aff.copy_from_slice(&self.ds);
            self.dy_aff.copy_from_slice(&self.dy);

            // Corrector and centring on the same factorisation.
            for i in 0..m {
                self.rc[i] = self.s[i] * self.y[i] + self.ds_aff[i] * self.dy_aff[i] - sigma * mu;
            }
            self.direction(qp);
            let mut alpha = (st.step_fraction * self.max_step(1.0 / st.step_fraction)).min(1.0);
            if self.complementarity_after(alpha) > (1.0 - 0.1 * alpha) * mu {
                // Mehrotra's second-order term assumes the affine step can be taken nearly in
                // full; after a short one (α_aff ≪ 1) it is large and wrong and the
                // combined step can raise μ — on the planner's QPs the iterates then cycle
                // with period 3 at constant μ. The safeguard: without the corrector, the
                // centred Newton step, whose μ decreases for every short enough step.
                for i in 0..m {
                    self.rc[i] = self.s[i] * self.y[i] - sigma.max(0.1) * mu;
                }
                self.direction(qp);
                alpha = (st.step_fraction * self.max_step(1.0 / st.step_fraction)).min(1.0);
            }
            for (x, xn) in self.x.iter_mut().zip(&self.x_new) {
                *x += alpha * (xn - *x);
            }
            for (u, un) in self.u.iter_mut().zip(&self.u_new) {
                *u += alpha * (un - *u);
            }
            for i in 0..m {
                self.s[i] += alpha * self.ds[i];
                self.y[i] += alpha * self.dy[i];
            }
        }
        summary.iterations = st.max_iter;
        summary
    }

    /// Polishes on `guess`; a refused guess is repaired a few times as a primal–dual
    /// active-set step would (Hintermüller, Ito & Kunisch 2002): rows violated at the
    /// polished point join, rows with negative multipliers leave. (objective, violation)
    /// of the accepted point.
    fn polish_and_repair(
        &mut self,
        qp: &MpcQp<'_, NX, NU>,
        summary: &mut IpmSummary,
    ) -> Option<(f64, f64)> {
        let st = self.settings;
        for _ in 0..MAX_REPAIRS {
            summary.polish_attempts += 1;
            let guess = &self.guess;
            let out = self
                .polisher
                .polish(qp, &self.rows, &st.polish, |id| guess[id]);
            match out {
                PolishOutcome::Accepted {
                    objective,
                    max_violation,
                } => return Some((objective, max_violation)),
                PolishOutcome::Infeasible { .. } => {
                    let added = self.polisher.join_violated(
                        &self.rows,
                        &mut self.guess,
                        st.polish.feas_tol,
                    );
                    if !added {
                        // The violated rows were guessed: the guess is inconsistent (more
                        // rows than the point can meet, as at a vertex of a barely
                        // feasible set). The guessed row with the least multiplier leaves.
                        let weakest = (0..self.rows.len())
                            .filter(|&id| self.guess[id])
                            .min_by(|&a, &b| self.y[a].total_cmp(&self.y[b]));
                        match weakest {
                            Some(id) => self.guess[id] = false,
                            None => return None,
                        }
                    }
                }
                PolishOutcome::WrongSign { min_multiplier } => {
                    self.polisher
                        .drop_wrong_signed(&mut self.guess, min_multiplier);
                }
                PolishOutcome::Singular => return None,
            }
        }
        None
    }

    /// H + C'ΣC stage by stage (Σ_i = y_i / s_i), factorised by the Riccati recursion.
    fn newton_matrix(&mut self, qp: &MpcQp<'_, NX, NU>) -> bool {
        let k = 2.0 / self.cost_scale;
        for j in 0..=qp.horizon {
            let mut q = SMatrix::<f64, NX, NX>::zeros();
            (q[(0, 0)], q[(1, 1)]) = (k * qp.w[j][0], k * qp.w[j][1]);
            self.q_mat[j] = q;
        }
        for r in self.r_diag.iter_mut() {
            *r = SVector::from(qp.r.map(|ri| k * ri));
        }
        for i in 0..self.rows.len() {
            let w = self.y[i] / self.s[i];
            match self.rows.row(i) {
                Row::Position { step, normal } => {
                    for a in 0..2 {
                        for b in 0..2 {
                            self.q_mat[step][(a, b)] += w * normal[a] * normal[b];
                        }
                    }
                }
                Row::Input {
                    step, component, ..
                } => self.r_diag[step][component] += w,
            }
        }
        self.riccati.factor(qp.a, qp.b, &self.q_mat, &self.r_diag)
    }

    /// The minimiser of the LQ problem with linear term g̃ = g + C'γ (the factorised
    /// matrix, γ from `gamma`), into x_new, u_new.
    fn newton_point(&mut self, qp: &MpcQp<'_, NX, NU>) {
        for j in 0..=qp.horizon {
            let mut q = SVector::<f64, NX>::zeros();
            (q[0], q[1]) = (qp.q[j][0], qp.q[j][1]);
            self.q_lin[j] = q / self.cost_scale;
        }
        self.r_lin.fill(SVector::zeros());
        for i in 0..self.rows.len() {
            let gamma = self.gamma[i];
            match self.rows.row(i) {
                Row::Position { step, normal } => {
                    self.q_lin[step][0] += gamma * normal[0];
                    self.q_lin[step][1] += gamma * normal[1];
                }
                Row::Input {
                    step,
                    component,
                    sign,
                } => self.r_lin[step][component] += gamma * sign,
            }
        }
        self.riccati.solve(
            qp.a,
            qp.b,
            qp.c,
            qp.dx0,
            &self.q_lin,
            &self.r_lin,
            &mut self.x_new,
            &mut self.u_new,
        );
    }

    /// The Newton point for `rc`, and ds = −r_p − C dz, dy = −(r_c + y∘ds)/s.
    fn direction(&mut self, qp: &MpcQp<'_, NX, NU>) {
        for i in 0..self.rows.len() {
            let (s, y) = (self.s[i], self.y[i]);
            self.gamma[i] = y - y / s * self.cz[i] - (self.rc[i] - y * self.rp[i]) / s;
        }
        self.newton_point(qp);
        for i in 0..self.rows.len() {
            let dcz = self.rows.eval(i, &self.x_new, &self.u_new) - self.cz[i];
            self.ds[i] = -self.rp[i] - dcz;
            self.dy[i] = -(self.rc[i] + self.y[i] * self.ds[i]) / self.s[i];
        }
    }

    /// μ at the point a step of `alpha` along (ds, dy) reaches.
    fn complementarity_after(&self, alpha: f64) -> f64 {
        let m = self.rows.len();
        (0..m)
            .map(|i| (self.s[i] + alpha * self.ds[i]) * (self.y[i] + alpha * self.dy[i]))
            .sum::<f64>()
            / m as f64
    }

    /// The largest α ≤ `cap` with s + α ds ≥ 0 and y + α dy ≥ 0.
    fn max_step(&self, cap: f64) -> f64 {
        let mut a = cap;
        for i in 0..self.rows.len() {
            if self.ds[i] < 0.0 {
                a = a.min(-self.s[i] / self.ds[i]);
            }
            if self.dy[i] < 0.0 {
                a = a.min(-self.y[i] / self.dy[i]);
            }
        }
        a
    }
}

/// Farkas's lemma on {u in the box, a_i·p_j(u) ≤ β_i}: for weights y ≥ 0 on the position
/// rows, if min over the box of Σ y_i (a_i·p_j(u) − β_i) is positive, every u in the box
/// violates some row, so the QP is infeasible. The sum is affine in u with gradient
/// B_j'λ_{j+1} in du_j, λ_j = A_j'λ_{j+1} + Σ_{rows of j} y_i a_i (the adjoint of the
/// dynamics), so the minimising vertex of the box is read off the signs and the sum is
/// evaluated there by one simulation. The test is exact up to rounding whatever y is; the
/// interior-point multipliers of an infeasible QP grow along such a certificate. Returns
/// true when the weighted mean violation exceeds `tol`. `x`, `u` are scratch.
pub fn farkas_certificate<const NX: usize, const NU: usize>(
    qp: &MpcQp<'_, NX, NU>,
    rows: &StageRows<NU>,
    y: &[f64],
    tol: f64,
    lambda: &mut [SVector<f64, NX>],
    x: &mut [SVector<f64, NX>],
    u: &mut [SVector<f64, NU>],
) -> bool {
    let n = qp.horizon;
    let rps = qp.rows_per_step;
    let n_state = n * rps;
    let weight: f64 = y[..n_state].iter().sum();
    // NaN fails both tests.
    if weight.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !weight.is_finite() {
        return false;
    }
    let mut next = SVector::<f64, NX>::zeros();
    for j in (1..=n).rev() {
        let mut l = if j < n {
            qp.a[j].transpose() * next
        } else {
            SVector::zeros()
        };
        for id in (j - 1) * rps..j * rps {
            if let Row::Position { normal, .. } = rows.row(id) {
                l[0] += y[id] * normal[0];
                l[1] += y[id] * normal[1];
            }
        }
        lambda[j] = l;
        next = l;
    }
    x[0] = qp.dx0;
    for j in 0..n {
        let grad = qp.b[j].transpose() * lambda[j + 1];
        for k in 0..NU {
            u[j][k] = if grad[k] > 0.0 {
                qp.input_lo[j][k]
            } else {
                qp.input_hi[j][k]
            };
        }
        x[j + 1] = qp.a[j] * x[j] + qp.b[j] * u[j] + qp.c[j];
    }
    let mut violation = 0.0;
    for (id, &yi) in y[..n_state].iter().enumerate() {
        violation += yi * (rows.eval(id, x, u) - rows.d(id));
    }
    violation > tol * weight
}
