//! Condensing: dx eliminated from the MPC QP, leaving a dense QP in u = (du_0..du_{N−1}).
//!
//! dx_j = x̄_j + Σ_{i<j} G_{j,i} du_i with the free response x̄_0 = dx_0,
//! x̄_{j+1} = A_j x̄_j + c_j and G_{j+1,j} = B_j, G_{j+1,i} = A_j G_{j,i} (i < j).
//! Only the position rows S_{j,i} = [I₂ 0] G_{j,i} enter cost and rows (dx_j ∈ R^NX with
//! the position first, du_j ∈ R^NU, as in [`super`]'s conventions). With
//! W̃_j = [I₂ 0]' diag(w_j) [I₂ 0], the cost Hessian blocks
//! H_{i,k} = 2 Σ_{j>max(i,k)} G_{j,i}' W̃_j G_{j,k} + 2R δ_{ik} factor through the
//! cost-to-go M_m = W̃_m + A_m' M_{m+1} A_m, M_N = W̃_N: for i ≤ k,
//! H_{i,k} = 2 G_{k+1,i}' M_{k+1} B_k (+ 2R if i = k), O(N²) blocks instead of O(N³).
//! The gradient likewise: g_i = B_i' λ_{i+1}, λ_m = v_m + A_m' λ_{m+1}, λ_N = v_N,
//! v_j = [I₂ 0]'(2 diag(w_j) p̄_j + q_j). General A_j, B_j throughout.

use nalgebra::{SMatrix, SVector};

use super::active_set::{DenseQp, StepRows};
use super::MpcQp;

/// The condensed QP's buffers, sized once for (N, rows per step).
#[derive(Debug, Clone)]
pub struct Condensed<const NX: usize = 3, const NU: usize = 2> {
    horizon: usize,
    rows_per_step: usize,
    /// Rows over (dx_j, du_j) after the state rows (`super::ExtraRow`).
    extra_rows: usize,
    /// x̄_j, j = 0..N.
    free: Vec<SVector<f64, NX>>,
    /// G_{j,i}, j = 1..N, i < j, at `tri(j, i)`.
    sens: Vec<SMatrix<f64, NX, NU>>,
    /// M_m, m = 0..N (m = 0 unused).
    cost_to_go: Vec<SMatrix<f64, NX, NX>>,
    /// M_{k+1} B_k, k < N.
    mb: Vec<SMatrix<f64, NX, NU>>,
    /// λ_m, m = 0..N.
    costate: Vec<SVector<f64, NX>>,
    /// H, column-major NU·N × NU·N.
    h: Vec<f64>,
    g: Vec<f64>,
    /// State rows of j = 1..N over u, row-major (NU·N wide); row of step j uses NU·j
    /// entries; then the extra rows (one of step j uses NU(j + 1) entries, NU·N at j = N).
    c: Vec<f64>,
    row_len: Vec<usize>,
    /// The first entry of each row that may be nonzero (0 for the state rows).
    row_start: Vec<usize>,
    d: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// A_j, B_j and the unit row normals of j = 1..N, for O(N) evaluations of C u.
    a: Vec<SMatrix<f64, NX, NX>>,
    b: Vec<SMatrix<f64, NX, NU>>,
    normals: Vec<[f64; 2]>,
    constant: f64,
}

#[inline]
fn tri(j: usize, i: usize) -> usize {
    j * (j - 1) / 2 + i
}

impl<const NX: usize, const NU: usize> Condensed<NX, NU> {
    pub fn new(horizon: usize, rows_per_step: usize) -> Self {
        Self::with_extra(horizon, rows_per_step, 0)
    }

    /// Buffers for the state rows and `extra_rows` rows over (dx_j, du_j).
    pub fn with_extra(horizon: usize, rows_per_step: usize, extra_rows: usize) -> Self {
        let n = NU * horizon;
        let steps = horizon * rows_per_step;
        let m = steps + extra_rows;
        Self {
            horizon,
            rows_per_step,
            extra_rows,
            free: vec![SVector::zeros(); horizon + 1],
            sens: vec![SMatrix::zeros(); horizon * (horizon + 1) / 2],
            cost_to_go: vec![SMatrix::zeros(); horizon + 1],
            mb: vec![SMatrix::zeros(); horizon],
            costate: vec![SVector::zeros(); horizon + 1],
            h: vec![0.0; n * n],
            g: vec![0.0; n],
            c: vec![0.0; m * n],
            row_len: vec![0; m],
            row_start: vec![0; m],
            d: vec![0.0; m],
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            a: vec![SMatrix::zeros(); horizon],
            b: vec![SMatrix::zeros(); horizon],
            normals: vec![[0.0; 2]; steps],
            constant: 0.0,
        }
    }

    pub fn capacities(&self) -> Vec<usize> {
        vec![
            self.free.capacity(),
            self.sens.capacity(),
            self.cost_to_go.capacity(),
            self.mb.capacity(),
            self.costate.capacity(),
            self.h.capacity(),
            self.g.capacity(),
            self.c.capacity(),
            self.row_len.capacity(),
            self.row_start.capacity(),
            self.d.capacity(),
            self.lo.capacity(),
            self.hi.capacity(),
            self.a.capacity(),
            self.b.capacity(),
            self.normals.capacity(),
        ]
    }

    /// The objective's part that does not depend on u: Σ_j p̄_j' diag(w_j) p̄_j + q_j·p̄_j.
    pub fn constant(&self) -> f64 {
        self.constant
    }

    pub fn problem(&self) -> DenseQp<'_, NX, NU> {
        DenseQp {
            n: NU * self.horizon,
            h: &self.h,
            g: &self.g,
            c: &self.c,
            row_len: &self.row_len,
            row_start: &self.row_start,
            d: &self.d,
            lo: &self.lo,
            hi: &self.hi,
            steps: Some(StepRows {
                a: &self.a,
                b: &self.b,
                normals: &self.normals,
                rows_per_step: self.rows_per_step,
            }),
        }
    }

    /// Condenses `qp`. `false` if a row of step 0 (constant given dx_0) is violated by
    /// more than `feas_tol`: the QP is infeasible whatever u.
    pub fn fill(&mut self, qp: &MpcQp<'_, NX, NU>, feas_tol: f64) -> bool {
        let nh = self.horizon;
        let n = NU * nh;
        let rps = self.rows_per_step;

        self.a.copy_from_slice(qp.a);
        self.b.copy_from_slice(qp.b);
        // Free response and sensitivities (forward).
        self.free[0] = qp.dx0;
        for j in 0..nh {
            self.free[j + 1] = qp.a[j] * self.free[j] + qp.c[j];
            for i in 0..j {
                self.sens[tri(j + 1, i)] = qp.a[j] * self.sens[tri(j, i)];
            }
            self.sens[tri(j + 1, j)] = qp.b[j];
        }

        // Constant, cost-to-go and costate (backward).
        let weight = |j: usize| {
            let w = qp.w[j];
            let mut m = SMatrix::<f64, NX, NX>::zeros();
            (m[(0, 0)], m[(1, 1)]) = (w[0], w[1]);
            m
        };
        let linear = |j: usize, p: &SVector<f64, NX>| {
            let (w, q) = (qp.w[j], qp.q[j]);
            let mut v = SVector::<f64, NX>::zeros();
            (v[0], v[1]) = (2.0 * w[0] * p[0] + q[0], 2.0 * w[1] * p[1] + q[1]);
            v
        };
        let mut constant = 0.0;
        for j in 0..=nh {
            let (p, w, q) = (self.free[j], qp.w[j], qp.q[j]);
            constant += w[0] * p[0] * p[0] + w[1] * p[1] * p[1] + q[0] * p[0] + q[1] * p[1];
        }
        self.constant = constant;
        self.cost_to_go[nh] = weight(nh);
        self.costate[nh] = linear(nh, &self.free[nh]);
        for m in (1..nh).rev() {
            let am = &qp.a[m];
            self.cost_to_go[m] = weight(m) + am.transpose() * self.cost_to_go[m + 1] * am;
            self.costate[m] = linear(m, &self.free[m]) + am.transpose() * self.costate[m + 1];
        }

        // H (both triangles) and g.
        for k in 0..nh {
            self.mb[k] = self.cost_to_go[k + 1] * qp.b[k];
            let gk = qp.b[k].transpose() * self.costate[k + 1];
            self.g[NU * k..NU * (k + 1)].copy_from_slice(gk.as_slice());
        }
        for k in 0..nh {
            for i in 0..=k {
                let mut blk = 2.0 * (self.sens[tri(k + 1, i)].transpose() * self.mb[k]);
                if i == k {
                    for c in 0..NU {
                        blk[(c, c)] += 2.0 * qp.r[c];
                    }
                    // Exactly symmetric diagonal blocks, whatever the rounding.
                    for a in 0..NU {
                        for b in a + 1..NU {
                            let off = 0.5 * (blk[(a, b)] + blk[(b, a)]);
                            blk[(a, b)] = off;
                            blk[(b, a)] = off;
                        }
                    }
                }
                for a in 0..NU {
                    for b in 0..NU {
                        let (ri, ck) = (NU * i + a, NU * k + b);
                        self.h[ri + ck * n] = blk[(a, b)];
                        self.h[ck + ri * n] = blk[(a, b)];
                    }
                }
            }
        }

        // Input box.
        for j in 0..nh {
            for k in 0..NU {
                self.lo[NU * j + k] = qp.input_lo[j][k];
                self.hi[NU * j + k] = qp.input_hi[j][k];
            }
        }

        // State rows: j = 0 checked, j ≥ 1 condensed.
        for r in 0..rps {
            let (a, beta) = normalised(qp.rows[r], qp.bounds[r]);
            let p = self.free[0];
            if a[0] * p[0] + a[1] * p[1] - beta > feas_tol {
                return false;
            }
        }
        for j in 1..=nh {
            let p = self.free[j];
            for r in 0..rps {
                let src = j * rps + r;
                let (a, beta) = normalised(qp.rows[src], qp.bounds[src]);
                let dst = (j - 1) * rps + r;
                let row = &mut self.c[dst * n..(dst + 1) * n];
                for i in 0..j {
                    let s = &self.sens[tri(j, i)];
                    for c in 0..NU {
                        row[NU * i + c] = s[(0, c)] * a[0] + s[(1, c)] * a[1];
                    }
                }
                self.row_len[dst] = NU * j;
                self.normals[dst] = a;
                self.d[dst] = beta - (a[0] * p[0] + a[1] * p[1]);
            }
        }

        // Extra rows: e·dx_j + f·du_j ≤ β with dx_j = x̄_j + Σ_{i<j} G_{j,i} du_i. A row
        // with no u in it (j = 0 without an input part) is checked like a row of step 0.
        debug_assert_eq!(qp.extra.len(), self.extra_rows);
        let first = nh * rps;
        for (e, row) in qp.extra.iter().enumerate() {
            let (j, dst) = (row.step.min(nh), first + e);
            if row.is_constant() {
                // A row out of reach (0 ≤ β): nothing to condense.
                self.row_len[dst] = 0;
                self.d[dst] = row.bound;
                if -row.bound > feas_tol {
                    return false;
                }
                continue;
            }
            let coeff = SVector::<f64, NX>::from(row.state);
            let c = &mut self.c[dst * n..(dst + 1) * n];
            if row.state == [0.0; NX] {
                // A row over inputs only (the rates): G_{j,i}'·0 is zero.
                c[..NU * j].fill(0.0);
            } else {
                for i in 0..j {
                    let v = self.sens[tri(j, i)].transpose() * coeff;
                    c[NU * i..NU * (i + 1)].copy_from_slice(v.as_slice());
                }
            }
            let mut len = NU * j;
            if j < nh {
                c[NU * j..NU * (j + 1)].copy_from_slice(&row.input);
                if row.input != [0.0; NU] {
                    len = NU * (j + 1);
                }
            }
            if j > 0 && row.previous != [0.0; NU] {
                for (ci, p) in c[NU * (j - 1)..NU * j].iter_mut().zip(&row.previous) {
                    *ci += p;
                }
                len = len.max(NU * j);
            }
            self.row_len[dst] = len;
            self.d[dst] = row.bound - coeff.dot(&self.free[j]);
            if len == 0 && -self.d[dst] > feas_tol {
                return false;
            }
            if len > 0 && holds_on_box(&c[..len], &self.lo[..len], &self.hi[..len], self.d[dst]) {
                // Every u of the box (the QP's own rows) satisfies it: dropped as 0 ≤ 1, the
                // feasible set and so the optimum are unchanged and the solver skips it.
                self.row_len[dst] = 0;
                self.d[dst] = 1.0;
            } else {
                // The solver reads only the span of nonzeros: a rate row's four entries
                // instead of NU(j + 1).
                let start = c[..len].iter().position(|&x| x != 0.0).unwrap_or(len);
                let end = c[..len]
                    .iter()
                    .rposition(|&x| x != 0.0)
                    .map_or(start, |e| e + 1);
                self.row_start[dst] = start;
                self.row_len[dst] = end;
            }
        }
        true
    }
}

/// Whether c·u ≤ d for every u with lo ≤ u ≤ hi: the largest c·u over the box, each term
/// at the face its sign picks, with room for the rounding of the sum.
fn holds_on_box(c: &[f64], lo: &[f64], hi: &[f64], d: f64) -> bool {
    let (mut most, mut scale) = (0.0, 0.0);
    for ((&ci, &l), &u) in c.iter().zip(lo).zip(hi) {
        let term = if ci >= 0.0 { ci * u } else { ci * l };
        most += term;
        scale += term.abs();
    }
    // n terms add at most n·ε·Σ|term| of rounding (Higham, Thm. 4.4 / (4.4)).
    most + (c.len() as f64 + 1.0) * f64::EPSILON * scale <= d
}

/// a·p ≤ β scaled to |a| = 1 (a zero normal is left as is: 0 ≤ β).
fn normalised(a: [f64; 2], beta: f64) -> ([f64; 2], f64) {
    // hypot(x, 0) = |x| exactly: the walls' axis normals need no libm call.
    let s = if a[1] == 0.0 {
        a[0].abs()
    } else if a[0] == 0.0 {
        a[1].abs()
    } else {
        a[0].hypot(a[1])
    };
    if s > 0.0 {
        ([a[0] / s, a[1] / s], beta / s)
    } else {
        (a, beta)
    }
}

#[cfg(test)]
mod tests {
    use super::holds_on_box;

    #[test]
    fn a_row_the_box_implies_is_recognised_and_one_it_does_not_is_kept() {
        // max of u0 − 2 u1 over [−1, 1]² is 3, at (1, −1).
        let (c, lo, hi) = ([1.0, -2.0], [-1.0, -1.0], [1.0, 1.0]);
        assert!(holds_on_box(&c, &lo, &hi, 3.0 + 1e-12));
        // At the bound itself the rounding room keeps it (a row may be active there).
        assert!(!holds_on_box(&c, &lo, &hi, 3.0));
        assert!(!holds_on_box(&c, &lo, &hi, 2.9));
        // A box away from 0: max of −u0 over [2, 3] is −2, so d = −1.5 is implied.
        assert!(holds_on_box(&[-1.0], &[2.0], &[3.0], -1.5));
        assert!(!holds_on_box(&[-1.0], &[2.0], &[3.0], -2.5));
        // A NaN anywhere keeps the row.
        assert!(!holds_on_box(&[f64::NAN], &[0.0], &[1.0], 1.0));
        assert!(!holds_on_box(&[1.0], &[0.0], &[f64::INFINITY], 1.0));
    }
}
