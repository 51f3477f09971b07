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
    // The columns are independent, so four are solved together: four sums in flight instead
    // of one chain of dependent additions, each still summed over m in ascending order, so
    // that J is bit for bit the column-by-column result.
    let mut k0 = 0;
    while k0 + 4 <= n {
        let (_, rest) = j.split_at_mut(k0 * n);
        let (x0, rest) = rest.split_at_mut(n);
        let (x1, rest) = rest.split_at_mut(n);
        let (x2, rest) = rest.split_at_mut(n);
        let x3 = &mut rest[..n];
        // Entries i ≥ k0: the block's own triangle, column by column.
        for (c, x) in [&mut *x0, &mut *x1, &mut *x2, &mut *x3]
            .into_iter()
            .enumerate()
        {
            let k = k0 + c;
            for i in (k0..=k).rev() {
                x[i] = back_substitute(l, n, x, i, k);
            }
        }
        // Entries i < k0: the sums over m = i+1..=k0 together, then each column's tail
        // m = k0+1..=k in order.
        for i in (0..k0).rev() {
            let l_col = &l[i * n..(i + 1) * n];
            let (mut s0, mut s1, mut s2, mut s3) = (0.0, 0.0, 0.0, 0.0);
            for m in i + 1..=k0 {
                let a = l_col[m];
                s0 -= a * x0[m];
                s1 -= a * x1[m];
                s2 -= a * x2[m];
                s3 -= a * x3[m];
            }
            let (a1, a2, a3) = (l_col[k0 + 1], l_col[k0 + 2], l_col[k0 + 3]);
            s1 -= a1 * x1[k0 + 1];
            s2 -= a1 * x2[k0 + 1];
            s2 -= a2 * x2[k0 + 2];
            s3 -= a1 * x3[k0 + 1];
            s3 -= a2 * x3[k0 + 2];
            s3 -= a3 * x3[k0 + 3];
            let d = l_col[i];
            (x0[i], x1[i], x2[i], x3[i]) = (s0 / d, s1 / d, s2 / d, s3 / d);
        }
        k0 += 4;
    }
    for k in k0..n {
        let x = &mut j[k * n..(k + 1) * n];
        for i in (0..=k).rev() {
            x[i] = back_substitute(l, n, x, i, k);
        }
    }
}

/// (δ_ik − Σ_{m=i+1..=k} L_mi x_m) / L_ii with the sum taken in ascending m: one entry of
/// column k of L⁻ᵀ once entries i+1..=k are known.
#[inline]
fn back_substitute(l: &[f64], n: usize, x: &[f64], i: usize, k: usize) -> f64 {
    let mut s = if i == k { 1.0 } else { 0.0 };
    let l_col = &l[i * n..(i + 1) * n];
    for (a, b) in l_col[i + 1..=k].iter().zip(&x[i + 1..=k]) {
        s -= a * b;
    }
    s / l_col[i]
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

    /// The column-by-column back substitution the blocked one must equal bit for bit (the
    /// unicycle's goldens run through it).
    fn inverse_one_column_at_a_time(l: &[f64], n: usize) -> Vec<f64> {
        let mut j = vec![0.0; n * n];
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
        j
    }

    #[test]
    fn the_blocked_inverse_is_bit_for_bit_the_column_one() {
        for n in [1, 2, 3, 4, 5, 7, 8, 13, 40, 61] {
            let m =
                DMatrix::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 * 0.37 - 1.9);
            let h = &m * m.transpose() + DMatrix::identity(n, n) * 0.3;
            let mut l: Vec<f64> = h.as_slice().to_vec();
            assert!(cholesky_in_place(&mut l, n));
            let mut j = vec![f64::NAN; n * n];
            inverse_transpose_lower(&l, &mut j, n);
            let want = inverse_one_column_at_a_time(&l, n);
            assert!(
                j.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()),
                "n = {n}"
            );
        }
    }
}
