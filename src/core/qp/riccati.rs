//! The Riccati recursion for the equality-constrained LQ problem that every Newton step of
//! the interior-point method is (Rao, Wright & Rawlings 1998, "Application of
//! interior-point methods to model predictive control", JOTA 99(3), §3; the same
//! factorisation as HPIPM's, Frison & Diehl 2020):
//!
//! min Σ_{j≤N} (½ x_j'Q_j x_j + q_j'x_j) + Σ_{j<N} (½ u_j'R_j u_j + r_j'u_j)
//! s.t. x_0 given, x_{j+1} = A_j x_j + B_j u_j + c_j,
//!
//! R_j diagonal positive, Q_j symmetric positive semidefinite. Backward (eq. 3.6–3.9 of
//! the paper): P_N = Q_N, and for j = N−1..0, G = R + B'P_{j+1}B, H = B'P_{j+1}A,
//! K_j = −G⁻¹H, P_j = Q_j + A'P_{j+1}A + H'K_j; the affine part p_N = q_N,
//! h = r_j + B'(P_{j+1}c_j + p_{j+1}), k_j = −G⁻¹h, p_j = q_j + A'(P_{j+1}c_j + p_{j+1}) + H'k_j.
//! Forward: u_j = K_j x_j + k_j. O(N) with 3 × 3 blocks; [`Riccati::factor`] (the matrix
//! part) is done once per Newton matrix, [`Riccati::solve`] once per right-hand side.

use nalgebra::{SMatrix, SVector};

/// The recursion's blocks for NX states and NU inputs (O(N) with NX × NX blocks).
#[derive(Debug, Clone)]
pub struct Riccati<const NX: usize = 3, const NU: usize = 2> {
    p: Vec<SMatrix<f64, NX, NX>>,
    h: Vec<SMatrix<f64, NU, NX>>,
    gain: Vec<SMatrix<f64, NU, NX>>,
    /// Cholesky factor of G_j (lower).
    g_chol: Vec<SMatrix<f64, NU, NU>>,
    p_lin: Vec<SVector<f64, NX>>,
}

/// The lower Cholesky factor of a small G, `None` unless positive definite. Each entry is
/// its defining sum taken left to right, so that a 2 × 2 G is factored exactly as by the
/// closed form (l00 = √g00, l10 = g10 / l00, l11 = √(g11 − l10²)).
fn cholesky<const NU: usize>(g: &SMatrix<f64, NU, NU>) -> Option<SMatrix<f64, NU, NU>> {
    let mut l = SMatrix::<f64, NU, NU>::zeros();
    for j in 0..NU {
        let mut d = g[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        // NaN is not positive definite.
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let ljj = d.sqrt();
        l[(j, j)] = ljj;
        for i in j + 1..NU {
            let mut s = g[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / ljj;
        }
    }
    Some(l)
}

/// G⁻¹v from the lower factor L (L L' = G): L y = v forward, then L' x = y backward.
fn cholesky_solve<const NU: usize>(
    l: &SMatrix<f64, NU, NU>,
    v: &SVector<f64, NU>,
) -> SVector<f64, NU> {
    let mut y = SVector::<f64, NU>::zeros();
    for i in 0..NU {
        let mut s = v[i];
        for k in 0..i {
            s -= l[(i, k)] * y[k];
        }
        y[i] = s / l[(i, i)];
    }
    let mut x = SVector::<f64, NU>::zeros();
    for i in (0..NU).rev() {
        let mut s = y[i];
        for k in i + 1..NU {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    x
}

impl<const NX: usize, const NU: usize> Riccati<NX, NU> {
    pub fn new(horizon: usize) -> Self {
        Self {
            p: vec![SMatrix::zeros(); horizon + 1],
            h: vec![SMatrix::zeros(); horizon],
            gain: vec![SMatrix::zeros(); horizon],
            g_chol: vec![SMatrix::zeros(); horizon],
            p_lin: vec![SVector::zeros(); horizon + 1],
        }
    }

    pub fn capacities(&self) -> [usize; 5] {
        [
            self.p.capacity(),
            self.h.capacity(),
            self.gain.capacity(),
            self.g_chol.capacity(),
            self.p_lin.capacity(),
        ]
    }

    /// The matrix part of the recursion; false if some G_j is not positive definite.
    pub fn factor(
        &mut self,
        a: &[SMatrix<f64, NX, NX>],
        b: &[SMatrix<f64, NX, NU>],
        q: &[SMatrix<f64, NX, NX>],
        r: &[SVector<f64, NU>],
    ) -> bool {
        let n = a.len();
        self.p[n] = q[n];
        for j in (0..n).rev() {
            let pn = self.p[j + 1];
            let pb = pn * b[j];
            let mut g = b[j].transpose() * pb;
            for i in 0..NU {
                g[(i, i)] += r[j][i];
            }
            let Some(l) = cholesky(&g) else {
                return false;
            };
            let h = pb.transpose() * a[j];
            let mut k = SMatrix::<f64, NU, NX>::zeros();
            for c in 0..NX {
                let col = cholesky_solve(&l, &h.column(c).into_owned());
                k.set_column(c, &(-col));
            }
            let pj = q[j] + a[j].transpose() * pn * a[j] + h.transpose() * k;
            self.p[j] = (pj + pj.transpose()) * 0.5;
            self.h[j] = h;
            self.gain[j] = k;
            self.g_chol[j] = l;
        }
        true
    }

    /// The affine part and the forward pass for linear terms `q_lin`, `r_lin` (with the
    /// matrices of the last [`Self::factor`]): the optimal x, u into `x`, `u`.
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        a: &[SMatrix<f64, NX, NX>],
        b: &[SMatrix<f64, NX, NU>],
        c: &[SVector<f64, NX>],
        x0: SVector<f64, NX>,
        q_lin: &[SVector<f64, NX>],
        r_lin: &[SVector<f64, NU>],
        x: &mut [SVector<f64, NX>],
        u: &mut [SVector<f64, NU>],
    ) {
        let n = a.len();
        self.p_lin[n] = q_lin[n];
        // u[j] holds k_j until the forward pass adds K_j x_j.
        for j in (0..n).rev() {
            let e = self.p[j + 1] * c[j] + self.p_lin[j + 1];
            let hv = r_lin[j] + b[j].transpose() * e;
            let k = -cholesky_solve(&self.g_chol[j], &hv);
            u[j] = k;
            self.p_lin[j] = q_lin[j] + a[j].transpose() * e + self.h[j].transpose() * k;
        }
        x[0] = x0;
        for j in 0..n {
            u[j] += self.gain[j] * x[j];
            x[j + 1] = a[j] * x[j] + b[j] * u[j] + c[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x2, Vector2, Vector3};

    /// The recursion against the dense KKT system of the same LQ problem.
    #[test]
    fn matches_the_dense_kkt_solution() {
        let n = 5;
        let a: Vec<Matrix3<f64>> = (0..n)
            .map(|j| Matrix3::new(1.0, 0.0, -0.1 * j as f64, 0.0, 1.0, 0.05, 0.0, 0.0, 1.0))
            .collect();
        let b: Vec<Matrix3x2<f64>> = (0..n)
            .map(|j| Matrix3x2::new(0.1, 0.0, 0.02 * j as f64, 0.0, 0.0, 0.1))
            .collect();
        let c: Vec<Vector3<f64>> = (0..n)
            .map(|j| Vector3::new(0.01, -0.02, 0.003 * j as f64))
            .collect();
        let q: Vec<Matrix3<f64>> = (0..=n)
            .map(|j| Matrix3::from_diagonal(&Vector3::new(2.0, 1.0 + j as f64, 0.0)))
            .collect();
        let r = vec![Vector2::new(0.5, 0.2); n];
        let ql: Vec<Vector3<f64>> = (0..=n).map(|j| Vector3::new(-1.0, 0.5, j as f64)).collect();
        let rl = vec![Vector2::new(0.1, -0.3); n];
        let x0 = Vector3::new(0.1, -0.2, 0.3);
        let mut ric = Riccati::<3, 2>::new(n);
        assert!(ric.factor(&a, &b, &q, &r));
        let mut x = vec![Vector3::zeros(); n + 1];
        let mut u = vec![Vector2::zeros(); n];
        ric.solve(&a, &b, &c, x0, &ql, &rl, &mut x, &mut u);

        // z = [x_0..x_N, u_0..u_{N−1}], equalities x_0 = x0, x_{j+1} − A x − B u = c.
        let nz = 3 * (n + 1) + 2 * n;
        let ne = 3 * (n + 1);
        let mut k = DMatrix::zeros(nz + ne, nz + ne);
        let mut rhs = DVector::zeros(nz + ne);
        for j in 0..=n {
            for i in 0..3 {
                for l in 0..3 {
                    k[(3 * j + i, 3 * j + l)] = q[j][(i, l)];
                }
                rhs[3 * j + i] = -ql[j][i];
            }
        }
        let iu = |j: usize| 3 * (n + 1) + 2 * j;
        for j in 0..n {
            for i in 0..2 {
                k[(iu(j) + i, iu(j) + i)] = r[j][i];
                rhs[iu(j) + i] = -rl[j][i];
            }
        }
        let mut put = |row: usize, col: usize, v: f64| {
            k[(nz + row, col)] = v;
            k[(col, nz + row)] = v;
        };
        for i in 0..3 {
            put(i, i, 1.0);
        }
        for j in 0..n {
            for i in 0..3 {
                put(3 + 3 * j + i, 3 * (j + 1) + i, 1.0);
                for l in 0..3 {
                    put(3 + 3 * j + i, 3 * j + l, -a[j][(i, l)]);
                }
                for l in 0..2 {
                    put(3 + 3 * j + i, iu(j) + l, -b[j][(i, l)]);
                }
            }
        }
        for i in 0..3 {
            rhs[nz + i] = x0[i];
        }
        for j in 0..n {
            for i in 0..3 {
                rhs[nz + 3 + 3 * j + i] = c[j][i];
            }
        }
        let z = k.lu().solve(&rhs).expect("nonsingular KKT");
        for j in 0..n {
            for i in 0..2 {
                assert!((z[iu(j) + i] - u[j][i]).abs() < 1e-10, "u_{j}[{i}]");
            }
        }
        for j in 0..=n {
            for i in 0..3 {
                assert!((z[3 * j + i] - x[j][i]).abs() < 1e-10, "x_{j}[{i}]");
            }
        }
    }
}
