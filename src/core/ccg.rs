//! Constrained convex generators (CCGs), thesis §5.1.1:
//! Z = {G ξ + c : A ξ = b, ξ ∈ C_1 × … × C_{n_p}} (5.11), written Z = (G, c, A, b, 𝔆),
//! with each block C_k a unit ℓ_∞ ball or a unit ℓ_2 ball. With only ℓ_∞ blocks this is the
//! constrained zonotope (5.7); without constraints and with only ℓ_∞ blocks, a zonotope (5.1).
//!
//! The set operations (5.12)–(5.14) are exact and cheap (block matrices). Everything that asks a
//! question about the set — emptiness, support function, bounding box, membership — is one conic
//! program over ξ solved with Clarabel: A ξ = b as a zero cone, the ℓ_∞ blocks as −1 ≤ ξ_i ≤ 1
//! (nonnegative cone), the ℓ_2 blocks as second-order cones on (1, ξ_block).
//!
//! Support values are *certified upper bounds*: from Clarabel's multipliers y of A ξ = b the
//! bound h(d) ≤ d·c + y·b + σ_C(Gᵀd − Aᵀy) holds for every y (weak duality; σ_C is the support
//! function of the block product, a sum of ℓ_1 and ℓ_2 norms), so the solver's accuracy only
//! affects how tight the value is, never whether it is an upper bound. A documented inflation
//! ([`SUPPORT_REL_INFLATION`], [`SUPPORT_ABS_INFLATION`]) covers floating-point rounding.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

use super::conic::{classify, verification_settings, SolveOutcome, Triplets};
use super::geometry::intersect_half_planes;
use super::zonotope::Zonotope;

// The polygon helpers moved to `geometry`; these two stay reachable here for existing callers.
pub use super::geometry::{convex_hull, polygon_area};

/// Relative inflation of every support value: 1e-9 of the magnitudes summed in the bound.
/// The bound itself is exact in real arithmetic; this covers its floating-point evaluation
/// (about 1e-16 per term) with a wide margin, so downstream soundness checks can rely on it.
pub const SUPPORT_REL_INFLATION: f64 = 1e-9;
/// Absolute inflation of every support value, per unit length of the direction (metres
/// for positions): 1e-9 ‖d‖.
pub const SUPPORT_ABS_INFLATION: f64 = 1e-9;
/// A set is reported empty when the smallest scale t with A ξ = b, ξ ∈ t·C exceeds 1 by more
/// than this (Clarabel's solutions are accurate to about 1e-10 here).
pub const EMPTINESS_TOLERANCE: f64 = 1e-9;

/// The unit ball of one generator block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Norm {
    /// Unit ℓ_∞ ball: every coordinate in [−1, 1] (zonotope generators).
    Inf,
    /// Unit ℓ_2 ball: ‖ξ_block‖_2 ≤ 1 (ellipsoidal generators).
    Two,
}

/// A block of `size` consecutive generator coefficients ξ constrained to one unit ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    pub norm: Norm,
    pub size: usize,
}

impl Block {
    pub fn inf(size: usize) -> Self {
        Self {
            norm: Norm::Inf,
            size,
        }
    }

    pub fn two(size: usize) -> Self {
        Self {
            norm: Norm::Two,
            size,
        }
    }
}

/// A constrained convex generator Z = (G, c, A, b, 𝔆) ⊂ R^n (5.11) with n_g generators and
/// n_c equality constraints.
#[derive(Debug, Clone, PartialEq)]
pub struct Ccg {
    center: DVector<f64>,
    generators: DMatrix<f64>,
    a: DMatrix<f64>,
    b: DVector<f64>,
    blocks: Vec<Block>,
}

/// Errors from building a CCG or asking a question about it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CcgError {
    #[error("{what}: expected {expected}, found {found}")]
    DimensionMismatch {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    #[error("{0} contains a non-finite value")]
    NonFinite(&'static str),
    #[error("the set is empty")]
    Empty,
    #[error("the conic program did not solve (Clarabel status {0:?})")]
    SolverFailure(SolverStatus),
    #[error("Clarabel rejected the conic program: {0}")]
    SolverSetup(String),
    #[error("the set is {0}-dimensional, this operation needs 2 dimensions")]
    NotTwoDimensional(usize),
    #[error("a direction of zero length has no support value")]
    ZeroDirection,
    #[error("{0} directions cannot bound a polygon, at least 3 are needed")]
    TooFewDirections(usize),
}

impl Ccg {
    /// Builds Z = (G, c, A, b, 𝔆) (5.11). Blocks of size zero are dropped. A constraint-free set
    /// may pass A with zero rows and any number of columns (it is stored as 0 × n_g).
    ///
    /// # Errors
    /// `DimensionMismatch` if G does not have n rows, A does not have n_g columns, b does not
    /// have n_c entries or the block sizes do not sum to n_g; `NonFinite` for NaN or ±∞ data.
    pub fn new(
        center: DVector<f64>,
        generators: DMatrix<f64>,
        a: DMatrix<f64>,
        b: DVector<f64>,
        blocks: Vec<Block>,
    ) -> Result<Self, CcgError> {
        let (n, n_g) = (center.len(), generators.ncols());
        check_len(
            "generator rows (the centre's length)",
            n,
            generators.nrows(),
        )?;
        let a = if a.nrows() == 0 {
            DMatrix::zeros(0, n_g)
        } else {
            a
        };
        check_len("constraint matrix columns (n_g)", n_g, a.ncols())?;
        check_len("constraint vector entries (n_c)", a.nrows(), b.len())?;
        let blocks: Vec<Block> = blocks.into_iter().filter(|k| k.size > 0).collect();
        check_len(
            "sum of block sizes (n_g)",
            n_g,
            blocks.iter().map(|k| k.size).sum(),
        )?;
        let set = Self {
            center,
            generators,
            a,
            b,
            blocks,
        };
        set.check_finite()?;
        Ok(set)
    }

    /// A zonotope (5.1) as a CCG: one ℓ_∞ block, no constraints.
    pub fn from_zonotope(z: &Zonotope) -> Self {
        let n_g = z.num_generators();
        Self {
            center: z.center().clone(),
            generators: z.generators().clone(),
            a: DMatrix::zeros(0, n_g),
            b: DVector::zeros(0),
            blocks: vec![Block::inf(n_g)],
        }
        .without_empty_blocks()
    }

    /// The ℓ_2 ball (disc in 2-D) of the given radius: G = r I, one ℓ_2 block. A non-finite
    /// radius gives a set on which every query returns `NonFinite`.
    pub fn ball(center: DVector<f64>, radius: f64) -> Self {
        let n = center.len();
        Self {
            center,
            generators: DMatrix::identity(n, n) * radius,
            a: DMatrix::zeros(0, n),
            b: DVector::zeros(0),
            blocks: vec![Block::two(n)],
        }
        .without_empty_blocks()
    }

    /// A single point: no generators.
    pub fn point(center: DVector<f64>) -> Self {
        let n = center.len();
        Self {
            center,
            generators: DMatrix::zeros(n, 0),
            a: DMatrix::zeros(0, 0),
            b: DVector::zeros(0),
            blocks: Vec::new(),
        }
    }

    pub fn dim(&self) -> usize {
        self.center.len()
    }

    pub fn num_generators(&self) -> usize {
        self.generators.ncols()
    }

    pub fn num_constraints(&self) -> usize {
        self.a.nrows()
    }

    pub fn center(&self) -> &DVector<f64> {
        &self.center
    }

    pub fn generators(&self) -> &DMatrix<f64> {
        &self.generators
    }

    pub fn constraint_matrix(&self) -> &DMatrix<f64> {
        &self.a
    }

    pub fn constraint_vector(&self) -> &DVector<f64> {
        &self.b
    }

    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Eq. (5.12): R Z + t = (R G, R c + t, A, b, 𝔆) ⊂ R^k.
    ///
    /// # Errors
    /// `DimensionMismatch` unless R is k × n and t has k entries; `NonFinite` for NaN or ±∞ in
    /// R or t.
    pub fn affine_map(&self, r: &DMatrix<f64>, t: &DVector<f64>) -> Result<Self, CcgError> {
        check_len("map columns (the set's dimension)", self.dim(), r.ncols())?;
        check_len("translation entries (the map's rows)", r.nrows(), t.len())?;
        check_finite_slice("map", r.as_slice())?;
        check_finite_slice("translation", t.as_slice())?;
        let set = Self {
            center: r * &self.center + t,
            generators: r * &self.generators,
            a: self.a.clone(),
            b: self.b.clone(),
            blocks: self.blocks.clone(),
        };
        set.check_finite()?;
        Ok(set)
    }

    /// Eq. (5.13): Z ⊕ W = ([G_Z G_W], c_Z + c_W, [[A_Z, 0], [0, A_W]], [b_Z; b_W], {𝔆_Z, 𝔆_W}).
    ///
    /// # Errors
    /// `DimensionMismatch` if the dimensions differ.
    pub fn minkowski_sum(&self, other: &Self) -> Result<Self, CcgError> {
        check_len("dimension of the second summand", self.dim(), other.dim())?;
        let generators = hstack(&self.generators, &other.generators);
        let (a, b) = self.stack_constraints(other);
        let mut blocks = self.blocks.clone();
        blocks.extend_from_slice(&other.blocks);
        let set = Self {
            center: &self.center + &other.center,
            generators,
            a,
            b,
            blocks,
        };
        set.check_finite()?;
        Ok(set)
    }

    /// Eq. (5.14), the intersection after a linear map: Z ∩_R Y = {z ∈ Z : R z ∈ Y} with
    /// Z = self ⊂ R^n, Y = other ⊂ R^k, R ∈ R^{k×n}:
    /// ([G_Z 0], c_Z, [[A_Z, 0], [0, A_Y], [R G_Z, −G_Y]], [b_Z; b_Y; c_Y − R c_Z], {𝔆_Z, 𝔆_Y}).
    /// The thesis prints A_W and b_W in the second block row of (5.10) and (5.14); that is a
    /// typo for A_Y and b_Y (there is no W in the operation), which is what is built here.
    ///
    /// # Errors
    /// `DimensionMismatch` unless R is k × n with k = dim Y; `NonFinite` for NaN or ±∞ in R.
    pub fn intersect(&self, other: &Self, r: &DMatrix<f64>) -> Result<Self, CcgError> {
        check_len("map columns (the set's dimension)", self.dim(), r.ncols())?;
        check_len(
            "map rows (the other set's dimension)",
            other.dim(),
            r.nrows(),
        )?;
        check_finite_slice("map", r.as_slice())?;
        let (n, gz, gy) = (self.dim(), self.num_generators(), other.num_generators());
        let (cz, cy) = (self.num_constraints(), other.num_constraints());
        let k = other.dim();
        let mut generators = DMatrix::zeros(n, gz + gy);
        generators.columns_mut(0, gz).copy_from(&self.generators);
        let mut a = DMatrix::zeros(cz + cy + k, gz + gy);
        a.view_mut((0, 0), (cz, gz)).copy_from(&self.a);
        a.view_mut((cz, gz), (cy, gy)).copy_from(&other.a);
        a.view_mut((cz + cy, 0), (k, gz))
            .copy_from(&(r * &self.generators));
        a.view_mut((cz + cy, gz), (k, gy))
            .copy_from(&(-&other.generators));
        let mut b = DVector::zeros(cz + cy + k);
        b.rows_mut(0, cz).copy_from(&self.b);
        b.rows_mut(cz, cy).copy_from(&other.b);
        b.rows_mut(cz + cy, k)
            .copy_from(&(&other.center - r * &self.center));
        let mut blocks = self.blocks.clone();
        blocks.extend_from_slice(&other.blocks);
        let set = Self {
            center: self.center.clone(),
            generators,
            a,
            b,
            blocks,
        };
        set.check_finite()?;
        Ok(set)
    }

    /// Whether the set is empty: the smallest t with A ξ = b, ξ ∈ t·C exceeds
    /// 1 + [`EMPTINESS_TOLERANCE`] (or A ξ = b has no solution at all). The scaled program is
    /// strictly feasible whenever A ξ = b is consistent, so it stays well conditioned for sets
    /// that are barely non-empty. A set within the tolerance of touching may be reported
    /// non-empty here while [`Ccg::support`] reports `Empty`.
    ///
    /// # Errors
    /// `SolverFailure`/`SolverSetup` if Clarabel gives no usable answer; `NonFinite` for NaN data.
    pub fn is_empty(&self) -> Result<bool, CcgError> {
        Ok(self.emptiness_scale()? > 1.0 + EMPTINESS_TOLERANCE)
    }

    /// min { t ≥ 0 : A ξ = b, ξ ∈ t·C } (+∞ if A ξ = b has no solution): the set is non-empty
    /// iff this is at most 1.
    ///
    /// # Errors
    /// As [`Ccg::is_empty`].
    pub fn emptiness_scale(&self) -> Result<f64, CcgError> {
        self.check_finite()?;
        self.scale_program(None)
    }

    /// Support function h_Z(d) = max_{z ∈ Z} d·z, a certified upper bound (see the module
    /// documentation), inflated by 1e-9 relative and 1e-9 ‖d‖ absolute. Closed form when there
    /// are no constraints (h = d·c + σ_C(Gᵀd)); otherwise one conic program.
    ///
    /// # Errors
    /// `Empty` if the set is empty; `ZeroDirection`, `NonFinite`, `DimensionMismatch` for a
    /// bad direction; `SolverFailure`/`SolverSetup` if Clarabel gives no usable answer.
    pub fn support(&self, direction: &DVector<f64>) -> Result<f64, CcgError> {
        SupportProgram::new(self)?.support(direction)
    }

    /// Support values along several directions, with one Clarabel solver built once and only
    /// its cost vector updated between directions.
    ///
    /// # Errors
    /// As [`Ccg::support`], for the first direction that fails.
    pub fn supports(&self, directions: &[DVector<f64>]) -> Result<Vec<f64>, CcgError> {
        let mut program = SupportProgram::new(self)?;
        directions.iter().map(|d| program.support(d)).collect()
    }

    /// The interval hull as (min, max): 2n support values (safe bounds, see [`Ccg::support`]).
    ///
    /// # Errors
    /// As [`Ccg::support`].
    pub fn bounding_box(&self) -> Result<(DVector<f64>, DVector<f64>), CcgError> {
        let n = self.dim();
        let mut program = SupportProgram::new(self)?;
        let mut lower = DVector::zeros(n);
        let mut upper = DVector::zeros(n);
        for i in 0..n {
            let mut e = DVector::zeros(n);
            e[i] = 1.0;
            upper[i] = program.support(&e)?;
            e[i] = -1.0;
            lower[i] = -program.support(&e)?;
        }
        Ok((lower, upper))
    }

    /// The smallest scale t ≥ 0 with p = G ξ + c, A ξ = b, ξ ∈ t·C (+∞ if there is no such ξ).
    /// p ∈ Z iff t ≤ 1; for a zonotope this is [`Zonotope::containment_norm`]. For a point
    /// (no generators) it is 0 if p = c exactly and the set is non-empty, else +∞.
    ///
    /// # Errors
    /// `DimensionMismatch`/`NonFinite` for a bad point; `SolverFailure`/`SolverSetup` if
    /// Clarabel gives no usable answer.
    pub fn containment_scale(&self, p: &DVector<f64>) -> Result<f64, CcgError> {
        check_len("point entries (the set's dimension)", self.dim(), p.len())?;
        check_finite_slice("point", p.as_slice())?;
        self.check_finite()?;
        self.scale_program(Some(p))
    }

    /// Point membership: [`Ccg::containment_scale`] ≤ 1 + tol. Points of a set that is not
    /// full-dimensional must lie on its affine hull to Clarabel's feasibility tolerance.
    ///
    /// # Errors
    /// As [`Ccg::containment_scale`]; `NonFinite` for a non-finite tolerance.
    pub fn contains(&self, p: &DVector<f64>, tol: f64) -> Result<bool, CcgError> {
        if !tol.is_finite() {
            return Err(CcgError::NonFinite("tolerance"));
        }
        Ok(self.containment_scale(p)? <= 1.0 + tol)
    }

    /// The outer polygon of a 2-D set from K support values: with d_i = (cos 2πi/K,
    /// sin 2πi/K) and h_i = h_Z(d_i), the polygon ∩_i {z : d_i·z ≤ h_i}, counter-clockwise.
    /// It contains the set (the h_i are safe upper bounds), so its area bounds the set's area
    /// from above. The half-planes are intersected by clipping a square that contains them all
    /// (|z| ≤ max_i h_i / cos(π/K)), which stays exact when consecutive lines are nearly
    /// parallel and when some half-plane is redundant after the inflation of the h_i.
    /// One Clarabel solver is built and only its cost vector updated across the K directions.
    ///
    /// # Errors
    /// `NotTwoDimensional`, `TooFewDirections` (K < 3), `Empty`, and as [`Ccg::support`].
    pub fn outer_polygon(&self, directions: usize) -> Result<Vec<[f64; 2]>, CcgError> {
        if self.dim() != 2 {
            return Err(CcgError::NotTwoDimensional(self.dim()));
        }
        if directions < 3 {
            return Err(CcgError::TooFewDirections(directions));
        }
        let mut program = SupportProgram::new(self)?;
        let mut half_planes = Vec::with_capacity(directions);
        for i in 0..directions {
            let angle = 2.0 * std::f64::consts::PI * i as f64 / directions as f64;
            let d = [angle.cos(), angle.sin()];
            let h = program.support(&DVector::from_column_slice(&d))?;
            half_planes.push((d, h));
        }
        Ok(intersect_half_planes(&half_planes, directions))
    }

    /// A zonotope that contains the set, for the measurement update X_{k+1} ⊇ X̂ ∩ M (5.17).
    ///
    /// Which: the smallest-volume candidate among
    /// - parallelotopes {z : lo_i ≤ n_i·z ≤ hi_i, i = 1..n} whose n face normals are chosen
    ///   from a pool — the axes (so the interval hull is always a candidate and the result is
    ///   never larger than it), the eigenvectors of G Gᵀ (principal axes of the generator
    ///   part), the face normals of the parallelotope spanned by the n most independent
    ///   generator columns (pivoted Gram–Schmidt), and in 2-D/3-D the facet normals of the
    ///   zonotope G·[−1, 1]^{n_g} + c with the smallest widths (the thin directions of a
    ///   correlated prediction X̂, which stay thin after the intersection). Each normal costs
    ///   two support values (certified upper bounds, one reused Clarabel solver); the best
    ///   n-subset minimises Π (hi_i − lo_i) / |det N| (exhaustively when there are at most
    ///   20,000 subsets, else by single swaps starting from the axes);
    /// - the zonotope (G, c) with the constraints dropped (ℓ_2 blocks replaced by their
    ///   enclosing ℓ_∞ boxes), which is exact for a constraint-free zonotope and wins when the
    ///   constraints cut little (a measurement box larger than the prediction).
    ///
    /// Why: the intersection of a thin, slanted X̂ with an axis box M is a slanted slab
    /// inside M, which the interval hull encloses loosely and a parallelotope with the slab's
    /// normal and the box's normals encloses tightly; parallelotopes also keep the next
    /// prediction small (n generators). Volumes of flat sets are compared after adding a
    /// 1e-6-relative box, so a flat candidate does not win on volume alone.
    ///
    /// Measured (tests/it/ccg.rs, BENCHMARKS.md): for one step X̂ ∩ M it is 0.10–1.0 of the
    /// interval hull's volume. Used *recursively* with a full-state axis-box measurement,
    /// though, the per-step smallest volume is not the best policy: slanted parallelotopes
    /// stick out of the next measurement box, and over 20 steps the mean x + y radius with
    /// this enclosure was 1.1–1.9 times that with the interval hull of every step
    /// ([`Ccg::bounding_box`]). Choose per use.
    ///
    /// # Errors
    /// `Empty` if the set is empty; as [`Ccg::support`].
    pub fn enclosing_zonotope(&self) -> Result<Zonotope, CcgError> {
        self.check_finite()?;
        let n = self.dim();
        if n == 0 {
            return if self.is_empty()? {
                Err(CcgError::Empty)
            } else {
                Ok(Zonotope::point(DVector::zeros(0)))
            };
        }
        if self.num_constraints() == 0 && self.blocks.iter().all(|k| k.norm == Norm::Inf) {
            // A zonotope (5.1): itself.
            return Zonotope::new(self.center.clone(), self.generators.clone())
                .map_err(|_| CcgError::NonFinite("enclosure"));
        }
        let mut program = SupportProgram::new(self)?;
        let pool = self.normal_pool();
        let mut slabs = Vec::with_capacity(pool.len());
        for normal in &pool {
            let hi = program.support(normal)?;
            let lo = -program.support(&-normal)?;
            slabs.push((lo, hi));
        }
        let chosen = best_normals(&pool, &slabs, n);
        let (parallelotope, volume) = parallelotope(&pool, &slabs, &chosen)
            .or_else(|| parallelotope(&pool, &slabs, &(0..n).collect::<Vec<_>>()))
            .ok_or(CcgError::NonFinite("enclosure"))?;
        // A small box for comparing flat candidates by extent: 1e-6 of the widest slab.
        let delta = 1e-6
            * slabs[..n]
                .iter()
                .map(|(lo, hi)| hi - lo)
                .fold(0.0, f64::max)
            + 1e-300;
        if let Some(dropped) = self.zonotope_without_constraints() {
            if let Some(v) = zonotope_volume(dropped.generators(), 0.0) {
                let vp = zonotope_volume(parallelotope.generators(), delta);
                let vz = zonotope_volume(dropped.generators(), delta);
                if let (Some(vp), Some(vz)) = (vp, vz) {
                    if v <= volume && vz <= vp {
                        return Ok(dropped);
                    }
                }
            }
        }
        Ok(parallelotope)
    }

    /// (G, c) with the constraints dropped and every ℓ_2 block replaced by its enclosing box
    /// (the unit ℓ_2 ball lies in the unit ℓ_∞ ball), so it contains the set.
    fn zonotope_without_constraints(&self) -> Option<Zonotope> {
        Zonotope::new(self.center.clone(), self.generators.clone()).ok()
    }

    /// Unit face normals for the enclosure (see [`Ccg::enclosing_zonotope`]), axes first,
    /// without (anti)parallel duplicates.
    fn normal_pool(&self) -> Vec<DVector<f64>> {
        let n = self.dim();
        let mut pool: Vec<DVector<f64>> = Vec::with_capacity(5 * n);
        let push = |pool: &mut Vec<DVector<f64>>, v: DVector<f64>| {
            let norm = v.norm();
            if !(norm.is_finite() && norm > 0.0) {
                return;
            }
            let u = v / norm;
            if pool.iter().all(|p| p.dot(&u).abs() < 1.0 - 1e-10) {
                pool.push(u);
            }
        };
        for i in 0..n {
            let mut e = DVector::zeros(n);
            e[i] = 1.0;
            push(&mut pool, e);
        }
        let columns: Vec<DVector<f64>> = self
            .generators
            .column_iter()
            .filter(|g| g.amax() > 0.0)
            .map(|g| g.into_owned())
            .collect();
        if columns.is_empty() {
            return pool;
        }
        let gram = &self.generators * self.generators.transpose();
        let eigen = gram.symmetric_eigen();
        for v in eigen.eigenvectors.column_iter() {
            push(&mut pool, v.into_owned());
        }
        if let Some(basis) = independent_columns(&columns, n) {
            if let Some(inv) = basis.try_inverse() {
                for row in inv.row_iter() {
                    push(&mut pool, row.transpose());
                }
            }
        }
        let mut facets: Vec<(f64, DVector<f64>)> = Vec::new();
        let mut consider = |v: DVector<f64>| {
            let norm = v.norm();
            if norm > 0.0 {
                let u = v / norm;
                let width = self.block_dual_norm(self.generators.tr_mul(&u).as_slice());
                facets.push((width, u));
            }
        };
        // Columns by decreasing length; at most 12 of them (66 pairs in 3-D).
        let mut by_length = columns.clone();
        by_length.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        by_length.truncate(12);
        match n {
            2 => by_length
                .iter()
                .for_each(|g| consider(DVector::from_vec(vec![-g[1], g[0]]))),
            3 => {
                for i in 0..by_length.len() {
                    for j in i + 1..by_length.len() {
                        consider(by_length[i].cross(&by_length[j]));
                    }
                }
            }
            _ => {}
        }
        facets.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, u) in facets.into_iter().take(2 * n) {
            push(&mut pool, u);
        }
        pool
    }

    /// σ_C(v) = max_{ξ ∈ C} v·ξ: the sum over blocks of ‖v_k‖_1 (ℓ_∞ blocks) or ‖v_k‖_2.
    fn block_dual_norm(&self, v: &[f64]) -> f64 {
        let mut start = 0;
        let mut total = 0.0;
        for block in &self.blocks {
            let part = &v[start..start + block.size];
            total += match block.norm {
                Norm::Inf => part.iter().map(|x| x.abs()).sum::<f64>(),
                Norm::Two => part.iter().map(|x| x * x).sum::<f64>().sqrt(),
            };
            start += block.size;
        }
        total
    }

    fn without_empty_blocks(mut self) -> Self {
        self.blocks.retain(|k| k.size > 0);
        self
    }

    fn check_finite(&self) -> Result<(), CcgError> {
        check_finite_slice("centre", self.center.as_slice())?;
        check_finite_slice("generators", self.generators.as_slice())?;
        check_finite_slice("constraint matrix", self.a.as_slice())?;
        check_finite_slice("constraint vector", self.b.as_slice())
    }

    /// [[A_Z, 0], [0, A_W]] and [b_Z; b_W], as in (5.13).
    fn stack_constraints(&self, other: &Self) -> (DMatrix<f64>, DVector<f64>) {
        let (cz, cw) = (self.num_constraints(), other.num_constraints());
        let (gz, gw) = (self.num_generators(), other.num_generators());
        let mut a = DMatrix::zeros(cz + cw, gz + gw);
        a.view_mut((0, 0), (cz, gz)).copy_from(&self.a);
        a.view_mut((cz, gz), (cw, gw)).copy_from(&other.a);
        let mut b = DVector::zeros(cz + cw);
        b.rows_mut(0, cz).copy_from(&self.b);
        b.rows_mut(cz, cw).copy_from(&other.b);
        (a, b)
    }

    /// min t over (ξ, t) subject to [G ξ = p − c,] A ξ = b, ξ ∈ t·C: every ℓ_∞ coordinate
    /// −t ≤ ξ_i ≤ t, every ℓ_2 block (t, ξ_k) in a second-order cone.
    fn scale_program(&self, point: Option<&DVector<f64>>) -> Result<f64, CcgError> {
        let (n, n_g, n_c) = (self.dim(), self.num_generators(), self.num_constraints());
        let offset = point.map(|p| p - &self.center);
        if n_g == 0 {
            let consistent = self.b.iter().all(|&x| x == 0.0)
                && offset.as_ref().is_none_or(|o| o.iter().all(|&x| x == 0.0));
            return Ok(if consistent { 0.0 } else { f64::INFINITY });
        }
        if offset.is_none() && n_c == 0 {
            return Ok(0.0);
        }
        let n_eq = n_c + if offset.is_some() { n } else { 0 };
        let t_col = n_g;
        let mut rows = Triplets::with_capacity((n + n_c) * n_g + 3 * n_g);
        let mut rhs = Vec::with_capacity(n_eq + 2 * n_g + self.blocks.len());
        let mut row = 0;
        if let Some(o) = &offset {
            push_dense(&mut rows, row, &self.generators);
            rhs.extend_from_slice(o.as_slice());
            row += n;
        }
        push_dense(&mut rows, row, &self.a);
        rhs.extend_from_slice(self.b.as_slice());
        row += n_c;
        let mut cones = vec![SupportedConeT::ZeroConeT(n_eq)];
        let row = push_block_rows(
            &mut rows,
            &mut rhs,
            &mut cones,
            row,
            &self.blocks,
            Some(t_col),
        );
        let a = rows.into_csc(row, n_g + 1);
        let mut q = vec![0.0; n_g + 1];
        q[t_col] = 1.0;
        let p = CscMatrix::zeros((n_g + 1, n_g + 1));
        let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, ccg_settings())
            .map_err(|e| CcgError::SolverSetup(e.to_string()))?;
        solver.solve();
        match classify(solver.solution.status) {
            SolveOutcome::Optimal => Ok(solver.solution.x[t_col].max(0.0)),
            SolveOutcome::Infeasible => Ok(f64::INFINITY),
            SolveOutcome::SolverFailure => Err(CcgError::SolverFailure(solver.solution.status)),
        }
    }
}

/// The support program max (Gᵀd)·ξ s.t. A ξ = b, ξ ∈ C, built once per set: between
/// directions only the cost vector changes (`update_q`), so Clarabel's setup and symbolic
/// factorisation are reused. Blocks that no constraint touches (their columns of A are zero)
/// are left out of the conic program: they separate, and their part of the support is the
/// closed form σ_C in the bound (a disc or zonotope summand of a Minkowski sum costs nothing).
struct SupportProgram<'a> {
    set: &'a Ccg,
    solver: Option<DefaultSolver<f64>>,
    /// Columns of ξ in the conic program (the blocks touched by a constraint), and its rows.
    columns: Vec<usize>,
    rows: Option<ConicRows>,
}

/// A conic program's constraint matrix, right-hand side and cones (A x + s = b, s ∈ K).
type ConicRows = (CscMatrix<f64>, Vec<f64>, Vec<SupportedConeT<f64>>);

impl<'a> SupportProgram<'a> {
    fn new(set: &'a Ccg) -> Result<Self, CcgError> {
        set.check_finite()?;
        let mut columns = Vec::new();
        let mut blocks = Vec::new();
        let mut start = 0;
        for block in &set.blocks {
            let range = start..start + block.size;
            if range.clone().any(|j| set.a.column(j).amax() > 0.0) {
                columns.extend(range);
                blocks.push(*block);
            }
            start += block.size;
        }
        if set.num_constraints() > 0 && columns.is_empty() {
            // 0·ξ = b: non-empty iff b = 0, and then the constraints say nothing.
            if set.b.iter().any(|&x| x != 0.0) {
                return Err(CcgError::Empty);
            }
        }
        let rows = (!columns.is_empty())
            .then(|| support_rows(&set.a.select_columns(&columns), &set.b, &blocks));
        Ok(Self {
            set,
            solver: None,
            columns,
            rows,
        })
    }

    fn support(&mut self, d: &DVector<f64>) -> Result<f64, CcgError> {
        let set = self.set;
        check_len(
            "direction entries (the set's dimension)",
            set.dim(),
            d.len(),
        )?;
        check_finite_slice("direction", d.as_slice())?;
        let d_norm = d.norm();
        if d_norm == 0.0 {
            return Err(CcgError::ZeroDirection);
        }
        let w = set.generators.tr_mul(d);
        let y = match &self.rows {
            None => DVector::zeros(set.num_constraints()),
            Some(_) => self.solve_multipliers(&w)?,
        };
        // Weak duality, exact for every y: for A ξ = b, ξ ∈ C,
        // w·ξ = (w − Aᵀy)·ξ + y·b ≤ σ_C(w − Aᵀy) + y·b.
        let reduced = &w - set.a.tr_mul(&y);
        let centre_term = d.dot(&set.center);
        let bound = centre_term + y.dot(&set.b) + set.block_dual_norm(reduced.as_slice());
        let magnitude_w = w.abs() + set.a.abs().tr_mul(&y.abs());
        let magnitude = centre_term.abs()
            + y.abs().dot(&set.b.abs())
            + set.block_dual_norm(magnitude_w.as_slice());
        Ok(bound + SUPPORT_REL_INFLATION * magnitude + SUPPORT_ABS_INFLATION * d_norm)
    }

    /// Solves min −w·ξ s.t. A ξ = b, ξ ∈ C and returns the multipliers of A ξ = b.
    fn solve_multipliers(&mut self, w: &DVector<f64>) -> Result<DVector<f64>, CcgError> {
        let n_c = self.set.num_constraints();
        let q: Vec<f64> = self.columns.iter().map(|&j| -w[j]).collect();
        let solver = match &mut self.solver {
            Some(solver) => {
                solver
                    .update_q(&q)
                    .map_err(|e| CcgError::SolverSetup(e.to_string()))?;
                solver
            }
            None => {
                let (a, rhs, cones) = self.rows.as_ref().expect("constrained program has rows");
                let n_v = self.columns.len();
                let p = CscMatrix::zeros((n_v, n_v));
                let mut solver = DefaultSolver::new(&p, &q, a, rhs, cones, ccg_settings())
                    .map_err(|e| CcgError::SolverSetup(e.to_string()))?;
                // Its time limit was fixed at build time; a long series of directions must
                // still stop at the request's deadline (`budget`), checked every iteration.
                solver.set_termination_callback(|_| super::budget::expired());
                self.solver.insert(solver)
            }
        };
        // Clarabel adds up its timers over a reused solver's life, which would make
        // `time_limit` fire after many directions: start each solve afresh.
        solver.timers = Some(clarabel::timers::Timers::default());
        solver.solve();
        match (classify(solver.solution.status), solver.solution.status) {
            (SolveOutcome::Optimal, _) => Ok(DVector::from_column_slice(&solver.solution.z[..n_c])),
            (SolveOutcome::Infeasible, _) => Err(CcgError::Empty),
            // The request's deadline (or time limit) ended the solve: stop.
            (_, status @ (SolverStatus::CallbackTerminated | SolverStatus::MaxTime)) => {
                Err(CcgError::SolverFailure(status))
            }
            // Clarabel made no progress on an ill-conditioned set (entries hundreds of orders
            // of magnitude apart): the bound holds for every y (weak duality, the caller), so
            // y = 0 gives the support of the set without its constraints: looser, still sound.
            (SolveOutcome::SolverFailure, _) => Ok(DVector::zeros(n_c)),
        }
    }
}

/// Rows of the support program over ξ: A ξ = b (zero cone), ±ξ_i ≤ 1 for the ℓ_∞
/// coordinates (nonnegative cone), (1, ξ_k) ∈ SOC for every ℓ_2 block.
fn support_rows(a: &DMatrix<f64>, b: &DVector<f64>, blocks: &[Block]) -> ConicRows {
    let (n_c, n_g) = a.shape();
    let mut rows = Triplets::with_capacity(n_c * n_g + 2 * n_g);
    let mut rhs = Vec::with_capacity(n_c + 2 * n_g + blocks.len());
    push_dense(&mut rows, 0, a);
    rhs.extend_from_slice(b.as_slice());
    let mut cones = vec![SupportedConeT::ZeroConeT(n_c)];
    let row = push_block_rows(&mut rows, &mut rhs, &mut cones, n_c, blocks, None);
    (rows.into_csc(row, n_g), rhs, cones)
}

/// Appends, from row `row`, the conic rows of ξ ∈ C = C_1 × … × C_{n_p} (5.11) or, with
/// `scale = Some(t)` (the column of a variable t), of ξ ∈ t·C: ±ξ_i ≤ 1 (or ≤ t) for every
/// ℓ_∞ coordinate in one nonnegative cone, then (1, ξ_k) (or (t, ξ_k)) ∈ SOC for every ℓ_2
/// block. Returns the next free row.
fn push_block_rows(
    rows: &mut Triplets,
    rhs: &mut Vec<f64>,
    cones: &mut Vec<SupportedConeT<f64>>,
    mut row: usize,
    blocks: &[Block],
    scale: Option<usize>,
) -> usize {
    // The unit right-hand side, or 0 with the bound moved into −t on the left.
    let bound = if scale.is_some() { 0.0 } else { 1.0 };
    let mut inf_rows = 0;
    let mut col = 0;
    for block in blocks {
        if block.norm == Norm::Inf {
            for j in col..col + block.size {
                // ξ_j (− t) ≤ bound and −ξ_j (− t) ≤ bound.
                rows.push(row, j, 1.0);
                if let Some(t) = scale {
                    rows.push(row, t, -1.0);
                }
                rows.push(row + 1, j, -1.0);
                if let Some(t) = scale {
                    rows.push(row + 1, t, -1.0);
                }
                rhs.extend_from_slice(&[bound, bound]);
                row += 2;
                inf_rows += 2;
            }
        }
        col += block.size;
    }
    if inf_rows > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(inf_rows));
    }
    col = 0;
    for block in blocks {
        if block.norm == Norm::Two {
            // s = (1, ξ_k): an empty first row with right-hand side 1; s = (t, ξ_k): a row −t
            // with right-hand side 0. Then rows −ξ_j.
            if let Some(t) = scale {
                rows.push(row, t, -1.0);
            }
            rhs.push(bound);
            for (i, j) in (col..col + block.size).enumerate() {
                rows.push(row + 1 + i, j, -1.0);
                rhs.push(0.0);
            }
            row += block.size + 1;
            cones.push(SupportedConeT::SecondOrderConeT(block.size + 1));
        }
        col += block.size;
    }
    row
}

/// Verification accuracy (1e-10) with the problem structure kept, so that `update_q` is
/// allowed, and without iterative refinement: measured 44 → 29 µs per support value of a
/// 12-generator, 3-constraint set with identical values to 1e-15 (the support bound is
/// certified by weak duality for any multipliers, and Clarabel's stopping test on the
/// residuals still decides `Solved`).
fn ccg_settings() -> DefaultSettings<f64> {
    let mut settings = verification_settings();
    settings.presolve_enable = false;
    settings.input_sparse_dropzeros = false;
    settings.iterative_refinement_enable = false;
    settings
}

/// Appends the non-zero entries of `m` as triplets starting at row `row0`.
fn push_dense(triplets: &mut Triplets, row0: usize, m: &DMatrix<f64>) {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if v != 0.0 {
                triplets.push(row0 + i, j, v);
            }
        }
    }
}

fn hstack(left: &DMatrix<f64>, right: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, l, r) = (left.nrows(), left.ncols(), right.ncols());
    let mut m = DMatrix::zeros(n, l + r);
    m.columns_mut(0, l).copy_from(left);
    m.columns_mut(l, r).copy_from(right);
    m
}

fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), CcgError> {
    if expected == found {
        Ok(())
    } else {
        Err(CcgError::DimensionMismatch {
            what,
            expected,
            found,
        })
    }
}

fn check_finite_slice(what: &'static str, values: &[f64]) -> Result<(), CcgError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(CcgError::NonFinite(what))
    }
}

/// Up to 20,000 subsets are searched exhaustively for the best normals.
const MAX_EXHAUSTIVE_SUBSETS: usize = 20_000;
/// Normal subsets with |det N| below this (unit normals) are not used: P = N⁻¹ would amplify
/// rounding beyond the support inflation.
const MIN_NORMAL_DETERMINANT: f64 = 1e-4;

/// log of the parallelotope volume Π (hi_i − lo_i) / |det N| for the normals `subset`, or
/// None when they are too close to dependent.
fn log_volume(pool: &[DVector<f64>], slabs: &[(f64, f64)], subset: &[usize]) -> Option<f64> {
    let n = subset.len();
    let normals = DMatrix::from_fn(n, n, |r, c| pool[subset[r]][c]);
    let det = normals.determinant().abs();
    if det.is_nan() || det < MIN_NORMAL_DETERMINANT {
        return None;
    }
    let widths: f64 = subset
        .iter()
        .map(|&i| (slabs[i].1 - slabs[i].0).max(f64::MIN_POSITIVE).ln())
        .sum();
    Some(widths - det.ln())
}

/// The n normals of the pool with the smallest parallelotope volume; the axes (the first n
/// of the pool) are a candidate, so the result is never worse than the interval hull.
fn best_normals(pool: &[DVector<f64>], slabs: &[(f64, f64)], n: usize) -> Vec<usize> {
    let axes: Vec<usize> = (0..n).collect();
    let mut best = (
        log_volume(pool, slabs, &axes).unwrap_or(f64::INFINITY),
        axes,
    );
    if binomial(pool.len(), n) <= MAX_EXHAUSTIVE_SUBSETS {
        let mut subset: Vec<usize> = (0..n).collect();
        loop {
            if let Some(v) = log_volume(pool, slabs, &subset) {
                if v < best.0 {
                    best = (v, subset.clone());
                }
            }
            // Next combination in lexicographic order.
            let Some(i) = (0..n).rev().find(|&i| subset[i] < pool.len() - n + i) else {
                break;
            };
            subset[i] += 1;
            for j in i + 1..n {
                subset[j] = subset[j - 1] + 1;
            }
        }
        return best.1;
    }
    // Too many subsets: improve the axes by single swaps while the volume decreases.
    let mut improved = true;
    while improved {
        improved = false;
        for slot in 0..n {
            for candidate in 0..pool.len() {
                if best.1.contains(&candidate) {
                    continue;
                }
                let mut trial = best.1.clone();
                trial[slot] = candidate;
                if let Some(v) = log_volume(pool, slabs, &trial) {
                    if v < best.0 - 1e-12 {
                        best = (v, trial);
                        improved = true;
                    }
                }
            }
        }
    }
    best.1
}

/// The parallelotope {z : lo_i ≤ n_i·z ≤ hi_i} as a zonotope (N⁻¹ diag(half-widths),
/// N⁻¹ midpoints) with its volume. The centre gets one step of iterative refinement so that
/// its rounding does not grow with the distance from the origin.
fn parallelotope(
    pool: &[DVector<f64>],
    slabs: &[(f64, f64)],
    subset: &[usize],
) -> Option<(Zonotope, f64)> {
    let n = subset.len();
    let volume = log_volume(pool, slabs, subset)?.exp();
    let normals = DMatrix::from_fn(n, n, |r, c| pool[subset[r]][c]);
    let inverse = normals.clone().try_inverse()?;
    let mid = DVector::from_fn(n, |i, _| 0.5 * (slabs[subset[i]].0 + slabs[subset[i]].1));
    let half = DVector::from_fn(n, |i, _| 0.5 * (slabs[subset[i]].1 - slabs[subset[i]].0));
    let mut center = &inverse * &mid;
    let residual = &mid - &normals * &center;
    center += &inverse * residual;
    let generators = &inverse * DMatrix::from_diagonal(&half);
    Some((Zonotope::new(center, generators).ok()?, volume))
}

/// Volume of the zonotope with generators G ⊕ δ·I: 2^n Σ_{|S| = n} |det G_S| over the
/// n-subsets S of the columns; None when there are too many subsets to enumerate.
fn zonotope_volume(generators: &DMatrix<f64>, delta: f64) -> Option<f64> {
    let n = generators.nrows();
    let mut columns: Vec<DVector<f64>> = generators
        .column_iter()
        .filter(|g| g.amax() > 0.0)
        .map(|g| g.into_owned())
        .collect();
    if delta > 0.0 {
        for i in 0..n {
            let mut e = DVector::zeros(n);
            e[i] = delta;
            columns.push(e);
        }
    }
    if columns.len() < n {
        return Some(0.0);
    }
    if binomial(columns.len(), n) > MAX_EXHAUSTIVE_SUBSETS {
        return None;
    }
    let mut subset: Vec<usize> = (0..n).collect();
    let mut total = 0.0;
    loop {
        total += DMatrix::from_fn(n, n, |r, c| columns[subset[c]][r])
            .determinant()
            .abs();
        let Some(i) = (0..n).rev().find(|&i| subset[i] < columns.len() - n + i) else {
            break;
        };
        subset[i] += 1;
        for j in i + 1..n {
            subset[j] = subset[j - 1] + 1;
        }
    }
    Some(total * 2f64.powi(n as i32))
}

/// n linearly independent columns chosen greedily by largest residual after projecting out
/// the ones already chosen (pivoted Gram–Schmidt), as the columns of an n × n matrix.
fn independent_columns(columns: &[DVector<f64>], n: usize) -> Option<DMatrix<f64>> {
    let scale = columns.iter().map(|g| g.norm()).fold(0.0, f64::max);
    let mut chosen: Vec<usize> = Vec::with_capacity(n);
    let mut basis: Vec<DVector<f64>> = Vec::with_capacity(n);
    for _ in 0..n {
        let mut best: Option<(f64, usize, DVector<f64>)> = None;
        for (j, g) in columns.iter().enumerate() {
            if chosen.contains(&j) {
                continue;
            }
            let mut r = g.clone();
            for q in &basis {
                r -= q * q.dot(&r);
            }
            let norm = r.norm();
            if best.as_ref().is_none_or(|b| norm > b.0) {
                best = Some((norm, j, r));
            }
        }
        let (norm, j, r) = best?;
        if norm <= 1e-9 * scale {
            return None;
        }
        chosen.push(j);
        basis.push(r / norm);
    }
    Some(DMatrix::from_fn(n, n, |r, c| columns[chosen[c]][r]))
}

fn binomial(n: usize, k: usize) -> usize {
    if k > n {
        return 0;
    }
    let k = k.min(n - k);
    let mut value: usize = 1;
    for i in 0..k {
        value = value.saturating_mul(n - i) / (i + 1);
    }
    value
}
