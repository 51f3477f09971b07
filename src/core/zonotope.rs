//! Zonotopes, thesis §5.1.1: Z = {G ξ + c : ‖ξ‖_∞ ≤ 1} (5.1), written Z = (G, c).
//!
//! Affine map (5.5), Minkowski sum (5.6), interval hull, support function, point
//! containment (an LP solved with Clarabel) and Girard's sound order reduction.

use clarabel::solver::{DefaultSolver, IPSolver, SupportedConeT};
use nalgebra::{DMatrix, DVector};

use super::conic::{classify, verification_settings, SolveOutcome, Triplets};

/// A zonotope in R^n with `m` generators: the columns of `generators` (n × m).
#[derive(Debug, Clone, PartialEq)]
pub struct Zonotope {
    center: DVector<f64>,
    generators: DMatrix<f64>,
}

/// Errors from building a zonotope or deciding containment.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZonotopeError {
    #[error("generator matrix has {rows} rows but the centre has {dim} entries")]
    DimensionMismatch { rows: usize, dim: usize },
    #[error("the containment LP did not solve ({0:?})")]
    SolverFailure(SolveOutcome),
}

impl Zonotope {
    /// Builds Z = (G, c).
    ///
    /// # Errors
    /// `DimensionMismatch` if G does not have as many rows as c.
    pub fn new(center: DVector<f64>, generators: DMatrix<f64>) -> Result<Self, ZonotopeError> {
        if generators.nrows() != center.len() {
            return Err(ZonotopeError::DimensionMismatch {
                rows: generators.nrows(),
                dim: center.len(),
            });
        }
        Ok(Self { center, generators })
    }

    /// A single point: a zonotope with no generators.
    pub fn point(center: DVector<f64>) -> Self {
        let n = center.len();
        Self {
            center,
            generators: DMatrix::zeros(n, 0),
        }
    }

    /// The axis-aligned box with the given centre and half-widths: (diag(r), c).
    pub fn axis_box(center: DVector<f64>, half_widths: &DVector<f64>) -> Self {
        let generators = DMatrix::from_diagonal(half_widths);
        Self { center, generators }
    }

    pub fn dim(&self) -> usize {
        self.center.len()
    }

    pub fn num_generators(&self) -> usize {
        self.generators.ncols()
    }

    pub fn center(&self) -> &DVector<f64> {
        &self.center
    }

    pub fn generators(&self) -> &DMatrix<f64> {
        &self.generators
    }

    /// Eq. (5.5): R Z + t = (R G, R c + t).
    pub fn affine_map(&self, r: &DMatrix<f64>, t: &DVector<f64>) -> Self {
        Self {
            center: r * &self.center + t,
            generators: r * &self.generators,
        }
    }

    /// Eq. (5.5) with t = 0.
    pub fn linear_map(&self, r: &DMatrix<f64>) -> Self {
        Self {
            center: r * &self.center,
            generators: r * &self.generators,
        }
    }

    /// Z + t = (G, c + t).
    pub fn translate(&self, t: &DVector<f64>) -> Self {
        Self {
            center: &self.center + t,
            generators: self.generators.clone(),
        }
    }

    /// Eq. (5.6): Z ⊕ W = ([G_Z G_W], c_Z + c_W).
    ///
    /// # Panics
    /// If the dimensions differ (a programming error inside the core).
    pub fn minkowski_sum(&self, other: &Self) -> Self {
        assert_eq!(
            self.dim(),
            other.dim(),
            "Minkowski sum of different dimensions"
        );
        let n = self.dim();
        let (m1, m2) = (self.num_generators(), other.num_generators());
        let mut generators = DMatrix::zeros(n, m1 + m2);
        generators.columns_mut(0, m1).copy_from(&self.generators);
        generators.columns_mut(m1, m2).copy_from(&other.generators);
        Self {
            center: &self.center + &other.center,
            generators,
        }
    }

    /// Half-widths of the interval hull: the row sums of |G|, which is also the exact
    /// support of Z − c along each coordinate axis.
    pub fn radius(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.dim(),
            self.generators
                .row_iter()
                .map(|row| row.iter().map(|g| g.abs()).sum::<f64>()),
        )
    }

    /// The interval hull [c − r, c + r] as (lower, upper).
    pub fn interval_hull(&self) -> (DVector<f64>, DVector<f64>) {
        let r = self.radius();
        (&self.center - &r, &self.center + &r)
    }

    /// Support function h_Z(d) = max_{z ∈ Z} d·z = d·c + Σ_m |d·g_m|.
    pub fn support(&self, direction: &DVector<f64>) -> f64 {
        direction.dot(&self.center) + (direction.transpose() * &self.generators).abs().sum()
    }

    /// The smallest ‖ξ‖_∞ with G ξ = p − c, solved as an LP with Clarabel; +∞ when p − c
    /// is outside the range of G. `p ∈ Z` iff the value is at most 1.
    ///
    /// # Errors
    /// `SolverFailure` if Clarabel gives no usable answer; `DimensionMismatch` if p has
    /// the wrong length.
    pub fn containment_norm(&self, p: &DVector<f64>) -> Result<f64, ZonotopeError> {
        let (n, m) = (self.dim(), self.num_generators());
        if p.len() != n {
            return Err(ZonotopeError::DimensionMismatch {
                rows: p.len(),
                dim: n,
            });
        }
        let offset = p - &self.center;
        if m == 0 {
            return Ok(if offset.amax() == 0.0 {
                0.0
            } else {
                f64::INFINITY
            });
        }
        // Variables [ξ_1..ξ_m, t]; minimise t s.t. G ξ = p − c, ±ξ_i − t ≤ 0.
        let mut a = Triplets::with_capacity(n * m + 4 * m);
        for j in 0..m {
            for i in 0..n {
                let g = self.generators[(i, j)];
                if g != 0.0 {
                    a.push(i, j, g);
                }
            }
        }
        for j in 0..m {
            a.push(n + 2 * j, j, 1.0);
            a.push(n + 2 * j, m, -1.0);
            a.push(n + 2 * j + 1, j, -1.0);
            a.push(n + 2 * j + 1, m, -1.0);
        }
        let a = a.into_csc(n + 2 * m, m + 1);
        let mut b = vec![0.0; n + 2 * m];
        b[..n].copy_from_slice(offset.as_slice());
        let mut q = vec![0.0; m + 1];
        q[m] = 1.0;
        let p_mat = Triplets::default().into_csc(m + 1, m + 1);
        let cones = [
            SupportedConeT::ZeroConeT(n),
            SupportedConeT::NonnegativeConeT(2 * m),
        ];
        let mut solver = DefaultSolver::new(&p_mat, &q, &a, &b, &cones, verification_settings())
            .map_err(|_| ZonotopeError::SolverFailure(SolveOutcome::SolverFailure))?;
        solver.solve();
        match classify(solver.solution.status) {
            SolveOutcome::Optimal => Ok(solver.solution.x[m].max(0.0)),
            SolveOutcome::Infeasible => Ok(f64::INFINITY),
            other => Err(ZonotopeError::SolverFailure(other)),
        }
    }

    /// Point containment with a relative tolerance on the LP's answer.
    ///
    /// # Errors
    /// As [`Zonotope::containment_norm`].
    pub fn contains(&self, p: &DVector<f64>, tol: f64) -> Result<bool, ZonotopeError> {
        Ok(self.containment_norm(p)? <= 1.0 + tol)
    }

    /// Girard's order reduction (box method): keep the `keep` generators with the largest
    /// ‖g‖_1 − ‖g‖_∞ and replace the rest by their interval hull (a diagonal box). The
    /// result contains the original set, with at most `keep + n` generators.
    pub fn reduce_girard(&self, max_generators: usize) -> Self {
        let (n, m) = (self.dim(), self.num_generators());
        if m <= max_generators || max_generators < n {
            return self.clone();
        }
        let keep = max_generators - n;
        let mut order: Vec<(f64, usize)> = self
            .generators
            .column_iter()
            .enumerate()
            .map(|(j, g)| (g.lp_norm(1) - g.amax(), j))
            .collect();
        order.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut generators = DMatrix::zeros(n, keep + n);
        let mut boxed = DVector::<f64>::zeros(n);
        for (rank, &(_, j)) in order.iter().enumerate() {
            let g = self.generators.column(j);
            if rank < keep {
                generators.column_mut(rank).copy_from(&g);
            } else {
                boxed += g.abs();
            }
        }
        for i in 0..n {
            generators[(i, keep + i)] = boxed[i];
        }
        Self {
            center: self.center.clone(),
            generators,
        }
    }

    /// The 2^m corner points G ξ + c, ξ ∈ {−1, 1}^m (for tests; m must be small).
    pub fn vertex_candidates(&self) -> Vec<DVector<f64>> {
        let m = self.num_generators();
        assert!(m <= 16, "too many generators to enumerate vertices");
        (0..(1usize << m))
            .map(|mask| {
                let mut p = self.center.clone();
                for j in 0..m {
                    let s = if mask >> j & 1 == 1 { 1.0 } else { -1.0 };
                    p += self.generators.column(j) * s;
                }
                p
            })
            .collect()
    }

    /// The point G ξ + c for a given coefficient vector ξ.
    pub fn point_at(&self, xi: &DVector<f64>) -> DVector<f64> {
        &self.generators * xi + &self.center
    }
}
