//! Small dense kernels on column-major `n × n` slices, written out so that a solve does
//! not allocate (nalgebra's decompositions return new matrices).

/// Entry (i, j) of a column-major matrix with n rows.
#[inline]
pub fn at(n: usize, i: usize, j: usize) -> usize {
    i + j * n
}

/// In-place Cholesky H = L L' of the lower triangle of `h` (column-major, n × n); the
/// strict upper triangle is zeroed. `false` if H is not (numerically) positive definite.
pub fn cholesky_in_place(h: &mut [f64], n: usize) -> bool {
    // Column-oriented (left-looking) so the inner loops run down contiguous columns.
    for j in 0..n {
        let (done, rest) = h.split_at_mut(j * n);
        let col = &mut rest[..n];
        for k in 0..j {
            let ljk = done[at(n, j, k)];
            if ljk != 0.0 {
                let from = &done[k * n + j..(k + 1) * n];
                for (x, l) in col[j..].iter_mut().zip(from) {
                    *x -= l * ljk;
                }
            }
        }
        let d = col[j];
        // H ⪰ 2R with R > 0 in exact arithmetic; a tiny or negative pivot means bad data.
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let s = d.sqrt();
        for x in &mut col[j..] {
            *x /= s;
        }
        col[..j].fill(0.0);
    }
    true
}

/// J = L⁻ᵀ (upper triangular) from the Cholesky factor L; Goldfarb–Idnani start with
/// J = L⁻ᵀ (the QR of L⁻¹N with no active constraints).
pub fn inverse_transpose_lower(l: &[f64], j: &mut [f64], n: usize) {
    j.fill(0.0);
    // Column k of J solves L' x = e_k; x is zero below k. Entry i is
    // (δ_ik − Σ_{m=i+1..=k} L_mi x_m) / L_ii: column i of L against x, both contiguous.
    for k in 0..n {
        let x = &mut j[k * n..(k + 1) * n];
        for i in (0..=k).rev() {
            let mut s = if i == k { 1.0 } else { 0.0 };
            let l_col = &l[i * n..(i + 1) * n];
            for (a, b) in l_col[i + 1..=k].iter().zip(&x[i + 1..=k]) {
                s -= a * b;
            }
            x[i] = s / l_col[i];
        }
    }
}

/// A Givens rotation (c, s) with c·a + s·b = h = hypot(a, b) and −s·a + c·b = 0.
#[inline]
pub fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    let h = a.hypot(b);
    if h == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        (a / h, b / h, h)
    }
}

/// Columns k, k + 1 of the column-major `m` (n rows) ← (c·m_k + s·m_{k+1}, −s·m_k + c·m_{k+1}).
#[inline]
pub fn rotate_columns(m: &mut [f64], n: usize, k: usize, c: f64, s: f64) {
    let (left, right) = m.split_at_mut((k + 1) * n);
    let a = &mut left[k * n..];
    let b = &mut right[..n];
    for (x, y) in a.iter_mut().zip(b.iter_mut()) {
        let (xa, yb) = (*x, *y);
        *x = c * xa + s * yb;
        *y = -s * xa + c * yb;
    }
}

#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn cholesky_and_inverse_match_nalgebra() {
        let n = 5;
        let m = DMatrix::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let h = &m * m.transpose() + DMatrix::identity(n, n);
        let mut buf: Vec<f64> = h.as_slice().to_vec();
        assert!(cholesky_in_place(&mut buf, n));
        let l = DMatrix::from_column_slice(n, n, &buf);
        assert!((&l * l.transpose() - &h).amax() < 1e-12);
        let mut j = vec![0.0; n * n];
        inverse_transpose_lower(&buf, &mut j, n);
        let j = DMatrix::from_column_slice(n, n, &j);
        assert!((l.transpose() * &j - DMatrix::identity(n, n)).amax() < 1e-12);
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut bad, 2));
    }
}
