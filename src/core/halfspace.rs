//! Exact half-space (H-) representations of 2-D and 3-D zonotopes (5.1), for point membership
//! without an LP, and the vertex polygon of a 2-D zonotope, for exact Euclidean distances.
//!
//! A full-dimensional zonotope Z = (G, c) is the intersection of the slabs
//! |n·(x − c)| ≤ w(n) = Σ_m |n·g_m| over its facet normals n: in R³ the cross products
//! g_i × g_j of non-parallel generator pairs, in R² the perpendiculars of the generators;
//! n·c ± w(n) is the support function h_Z(±n). Hence
//! ρ(p) = max_n |n·(p − c)| / w(n) is the gauge of Z − c: the least t with p − c ∈ t(Z − c),
//! which is also the least ‖ξ‖_∞ with G ξ = p − c (t(Z − c) = G·tB_∞), the value of the LP
//! [`Zonotope::containment_norm`]; p ∈ Z iff ρ(p) ≤ 1.
//!
//! Degenerate generator sets, so that the answer is right in every case:
//! - zero generators are dropped (they add nothing to the set);
//! - parallel generators (sine of their angle ≤ [`PARALLEL_SIN`]) are merged into
//!   g + sign(g·g′) g′, which spans exactly the same segment sum when they are exactly
//!   parallel (and within [`PARALLEL_SIN`]·|g′| of it otherwise); unmerged, their cross
//!   product would be a tiny vector whose direction is mostly rounding (relative error
//!   ~ε/sin: the threshold ~√ε balances the two errors);
//! - when every generator lies on a line or in a plane (the distance of the set from that
//!   line or plane is at most [`FLAT_REL`] × its size), the set is described inside that
//!   affine hull (its 1-D or 2-D facets) together with the hull's equations, which a point
//!   must satisfy within a slack; off the hull the gauge is +∞, as the LP reports an
//!   infeasible G ξ = p − c.

use nalgebra::Vector3;

use super::geometry::{
    boundary_distance, is_finite, norm, polygon_contains, signed_area, sort_generators, sub,
    zonogon_walk,
};
use super::zonotope::Zonotope;

/// Generators whose angle has a sine at most this are merged as parallel.
pub const PARALLEL_SIN: f64 = 1e-8;
/// A set within this fraction of its size (Σ‖g‖) of a line or a plane is treated as lying in it.
pub const FLAT_REL: f64 = 1e-10;
/// Slack of the affine-hull equations of a lower-dimensional set: this fraction of its size…
pub const HULL_SLACK_REL: f64 = 1e-9;
/// …plus this much per unit of coordinate magnitude (rounding of p − c).
pub const HULL_SLACK_ABS: f64 = 1e-12;

/// Errors from building a representation or querying it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HalfspaceError {
    #[error("only 2-D and 3-D zonotopes are supported, got dimension {0}")]
    UnsupportedDimension(usize),
    #[error("the zonotope or the point has a non-finite entry")]
    NonFinite,
    #[error("the point has {got} entries but the set is {expected}-dimensional")]
    DimensionMismatch { expected: usize, got: usize },
}

/// One inequality a·x ≤ b (or equation a·x = b) of an H-representation.
#[derive(Debug, Clone, PartialEq)]
pub struct Facet {
    /// Unit normal a (length = the set's dimension).
    pub normal: Vec<f64>,
    pub offset: f64,
}

/// The H-representation of a 2-D or 3-D zonotope, prepared for fast gauge evaluation.
///
/// 2-D sets are embedded in R³ with a zero third coordinate; all arithmetic is in R³.
#[derive(Debug, Clone, PartialEq)]
pub struct Halfspaces {
    dim: usize,
    rank: usize,
    center: Vector3<f64>,
    /// The reduced generators (zero ones dropped, parallel ones merged).
    generators: Vec<Vector3<f64>>,
    /// Unit facet normals n inside the affine hull; both ±n are facets.
    normals: Vec<Vector3<f64>>,
    /// w(n) = Σ |n·g| > 0 per normal.
    widths: Vec<f64>,
    /// n / w(n): the gauge is max |scaled·(p − c)|.
    scaled: Vec<Vector3<f64>>,
    /// Orthonormal basis of the complement of span(G) in the ambient space.
    complement: Vec<Vector3<f64>>,
    /// Σ ‖g‖ over the reduced generators (m).
    extent: f64,
}

fn finite(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Zero generators dropped, parallel ones merged (module docs).
fn reduce(columns: impl Iterator<Item = Vector3<f64>>) -> Vec<Vector3<f64>> {
    let mut out: Vec<Vector3<f64>> = Vec::new();
    for g in columns {
        if g.iter().all(|x| *x == 0.0) {
            continue;
        }
        let gn = g.norm();
        match out
            .iter_mut()
            .find(|r| r.cross(&g).norm() <= PARALLEL_SIN * r.norm() * gn)
        {
            Some(r) if r.dot(&g) >= 0.0 => *r += g,
            Some(r) => *r -= g,
            None => out.push(g),
        }
    }
    out
}

/// A unit vector orthogonal to the unit vector d.
fn orthogonal_unit(d: &Vector3<f64>) -> Vector3<f64> {
    // Cross with the axis least aligned with d: well conditioned.
    let axis = (0..3)
        .min_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs()))
        .unwrap_or(0);
    let mut e = Vector3::zeros();
    e[axis] = 1.0;
    d.cross(&e).normalize()
}

impl Halfspaces {
    /// The H-representation of Z (module docs for the degenerate cases).
    ///
    /// # Errors
    /// `UnsupportedDimension` unless Z is 2-D or 3-D; `NonFinite` for NaN or ±∞ entries.
    pub fn new(z: &Zonotope) -> Result<Self, HalfspaceError> {
        let dim = z.dim();
        if dim != 2 && dim != 3 {
            return Err(HalfspaceError::UnsupportedDimension(dim));
        }
        let embed = |v: &[f64]| Vector3::new(v[0], v[1], if dim == 3 { v[2] } else { 0.0 });
        let center = embed(z.center().as_slice());
        let columns: Vec<Vector3<f64>> = z
            .generators()
            .column_iter()
            .map(|c| embed(c.as_slice()))
            .collect();
        if !finite(&center) || !columns.iter().all(finite) {
            return Err(HalfspaceError::NonFinite);
        }
        let generators = reduce(columns.into_iter());
        let extent: f64 = generators.iter().map(|g| g.norm()).sum();
        let e_z = Vector3::z();
        let (rank, normals, complement) = if generators.is_empty() {
            let basis = if dim == 3 {
                vec![Vector3::x(), Vector3::y(), e_z]
            } else {
                vec![Vector3::x(), Vector3::y()]
            };
            (0, Vec::new(), basis)
        } else {
            let longest = generators
                .iter()
                .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                .map(|g| g.normalize())
                .unwrap_or_else(Vector3::x);
            let off_line: f64 = generators
                .iter()
                .map(|g| (g - longest * longest.dot(g)).norm())
                .sum();
            if off_line <= FLAT_REL * extent {
                // A segment: one slab along the line, the rest are hull equations.
                let complement = if dim == 3 {
                    let a = orthogonal_unit(&longest);
                    vec![a, longest.cross(&a).normalize()]
                } else {
                    vec![Vector3::new(-longest[1], longest[0], 0.0).normalize()]
                };
                (1, vec![longest], complement)
            } else {
                // The plane of the best-conditioned pair (2-D: the plane itself, e_z).
                let plane = if dim == 2 {
                    e_z
                } else {
                    let mut best = (0.0, e_z);
                    for (i, a) in generators.iter().enumerate() {
                        for b in &generators[i + 1..] {
                            let c = a.cross(b);
                            let cn = c.norm();
                            if cn > best.0 {
                                best = (cn, c / cn);
                            }
                        }
                    }
                    best.1
                };
                let thickness: f64 = generators.iter().map(|g| plane.dot(g).abs()).sum();
                if dim == 2 || thickness <= FLAT_REL * extent {
                    // The facets inside the plane: normals ν × g in it, perpendicular to g.
                    // A generator along ν (possible only at the rounding level) has no
                    // in-plane facet.
                    let normals = generators
                        .iter()
                        .map(|g| plane.cross(g))
                        .filter(|n| n.norm() > 0.0)
                        .map(|n| n.normalize())
                        .collect();
                    let complement = if dim == 3 { vec![plane] } else { Vec::new() };
                    (2, normals, complement)
                } else {
                    let mut normals = Vec::with_capacity(generators.len().pow(2) / 2);
                    for (i, a) in generators.iter().enumerate() {
                        for b in &generators[i + 1..] {
                            // Merged generators are never parallel: |a × b| > 0.
                            let n = a.cross(b);
                            if n.norm() > 0.0 {
                                normals.push(n.normalize());
                            }
                        }
                    }
                    (3, normals, Vec::new())
                }
            }
        };
        let widths: Vec<f64> = normals
            .iter()
            .map(|n| generators.iter().map(|g| n.dot(g).abs()).sum())
            .collect();
        // A zero width would mean the set is flat along n: only possible at the rounding
        // level, below the thresholds above. Such a normal becomes a hull equation.
        let mut kept_normals = Vec::with_capacity(normals.len());
        let mut kept_widths = Vec::with_capacity(normals.len());
        let mut complement = complement;
        for (n, w) in normals.into_iter().zip(widths) {
            if w > 0.0 {
                kept_normals.push(n);
                kept_widths.push(w);
            } else {
                complement.push(n);
            }
        }
        let scaled = kept_normals
            .iter()
            .zip(&kept_widths)
            .map(|(n, w)| n / *w)
            .collect();
        Ok(Self {
            dim,
            rank,
            center,
            generators,
            normals: kept_normals,
            widths: kept_widths,
            scaled,
            complement,
            extent,
        })
    }

    /// The ambient dimension (2 or 3).
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The dimension of the affine hull (0 = a point, 1 = a segment, …).
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// The generators after dropping zero ones and merging parallel ones.
    pub fn reduced_generators(&self) -> usize {
        self.generators.len()
    }

    /// Number of inequalities of [`Self::facets`] (each normal gives two).
    pub fn num_facets(&self) -> usize {
        2 * self.normals.len()
    }

    /// The inequalities a·x ≤ b: ±n·x ≤ ±n·c + w(n). Within the affine hull (see
    /// [`Self::equations`]) they describe Z exactly.
    pub fn facets(&self) -> Vec<Facet> {
        let mut out = Vec::with_capacity(self.num_facets());
        for (n, w) in self.normals.iter().zip(&self.widths) {
            for s in [1.0, -1.0] {
                let a = n * s;
                out.push(Facet {
                    normal: a.as_slice()[..self.dim].to_vec(),
                    offset: a.dot(&self.center) + w,
                });
            }
        }
        out
    }

    /// The equations a·x = b of the affine hull (none when Z is full-dimensional).
    pub fn equations(&self) -> Vec<Facet> {
        self.complement
            .iter()
            .map(|a| Facet {
                normal: a.as_slice()[..self.dim].to_vec(),
                offset: a.dot(&self.center),
            })
            .collect()
    }

    /// The Euclidean distance from p to the affine hull c + span(G) (0 when full-dimensional).
    /// For a 2-D set the third entry of p is ignored.
    pub fn off_hull_distance(&self, p: &Vector3<f64>) -> f64 {
        let d = self.offset(p);
        self.complement
            .iter()
            .map(|a| a.dot(&d).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    fn offset(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let third = if self.dim == 3 { p[2] } else { 0.0 };
        Vector3::new(p[0], p[1], third) - self.center
    }

    /// The slack of the hull equations at p: a fraction of the set's size plus the rounding
    /// of p − c.
    fn hull_slack(&self, p: &Vector3<f64>) -> f64 {
        HULL_SLACK_REL * self.extent
            + HULL_SLACK_ABS * (1.0 + self.center.amax() + p.amax() + self.extent)
    }

    /// The gauge ρ(p) = min ‖ξ‖_∞ s.t. G ξ = p − c (module docs): ≤ 1 iff p ∈ Z; +∞ when p
    /// is off the affine hull of a lower-dimensional Z by more than the slack. For a 2-D
    /// set the third entry of p is ignored. NaN entries give NaN (never "inside").
    pub fn gauge(&self, p: &Vector3<f64>) -> f64 {
        let d = self.offset(p);
        if d.iter().any(|x| x.is_nan()) {
            return f64::NAN;
        }
        if !self.complement.is_empty() {
            let off = self
                .complement
                .iter()
                .map(|a| a.dot(&d).powi(2))
                .sum::<f64>()
                .sqrt();
            if off > self.hull_slack(p) {
                return f64::INFINITY;
            }
        }
        self.scaled
            .iter()
            .fold(0.0f64, |m, s| m.max(s.dot(&d).abs()))
    }

    /// [`Self::gauge`] for a point given as a slice of the set's dimension.
    ///
    /// # Errors
    /// `DimensionMismatch` for a wrong length; `NonFinite` for NaN or ±∞ entries.
    pub fn norm(&self, p: &[f64]) -> Result<f64, HalfspaceError> {
        if p.len() != self.dim {
            return Err(HalfspaceError::DimensionMismatch {
                expected: self.dim,
                got: p.len(),
            });
        }
        if !p.iter().all(|x| x.is_finite()) {
            return Err(HalfspaceError::NonFinite);
        }
        let v = Vector3::new(p[0], p[1], if self.dim == 3 { p[2] } else { 0.0 });
        Ok(self.gauge(&v))
    }

    /// p ∈ Z up to a relative tolerance: ρ(p) ≤ 1 + tol.
    ///
    /// # Errors
    /// As [`Self::norm`].
    pub fn contains(&self, p: &[f64], tol: f64) -> Result<bool, HalfspaceError> {
        Ok(self.norm(p)? <= 1.0 + tol)
    }
}

/// The convex polygon of a 2-D zonotope (or of the projection of a higher-dimensional one),
/// as its vertices in counter-clockwise order.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vertices: Vec<[f64; 2]>,
    /// Area below ~1e-12 × perimeter²: a segment or a point for distance purposes.
    flat: bool,
}

impl Polygon {
    /// The polygon of the zonotope's projection onto the coordinates `axes` (e.g. [0, 1]
    /// for the position (x, y) of a state set).
    ///
    /// Vertex chain of a 2-D zonotope: turn every generator into the upper half-plane and
    /// sort by angle; from c − Σ g walk +2g in that order, then −2g in the same order.
    ///
    /// # Errors
    /// `DimensionMismatch` if an axis is out of range; `NonFinite` for NaN or ±∞ entries.
    pub fn projection(z: &Zonotope, axes: [usize; 2]) -> Result<Self, HalfspaceError> {
        if axes.iter().any(|&a| a >= z.dim()) {
            return Err(HalfspaceError::DimensionMismatch {
                expected: z.dim(),
                got: axes[0].max(axes[1]) + 1,
            });
        }
        let c = [z.center()[axes[0]], z.center()[axes[1]]];
        let mut gens: Vec<[f64; 2]> = z
            .generators()
            .column_iter()
            .map(|g| [g[axes[0]], g[axes[1]]])
            .filter(|g| g[0] != 0.0 || g[1] != 0.0)
            .collect();
        if !is_finite(&c) || !gens.iter().all(is_finite) {
            return Err(HalfspaceError::NonFinite);
        }
        sort_generators(&mut gens);
        let mut vertices = zonogon_walk(c, &gens);
        // The walk returns to its start: drop the repeated vertex (keep one for a point).
        if vertices.len() > 1 {
            vertices.pop();
        }
        let n = vertices.len();
        let perimeter: f64 = (0..n)
            .map(|i| norm(sub(vertices[(i + 1) % n], vertices[i])))
            .sum();
        let flat = (2.0 * signed_area(&vertices)).abs() <= 1e-12 * perimeter * perimeter;
        Ok(Self { vertices, flat })
    }

    /// The polygon of a 2-D zonotope.
    ///
    /// # Errors
    /// As [`Self::projection`] (and `UnsupportedDimension` unless Z is 2-D).
    pub fn of_zonotope(z: &Zonotope) -> Result<Self, HalfspaceError> {
        if z.dim() != 2 {
            return Err(HalfspaceError::UnsupportedDimension(z.dim()));
        }
        Self::projection(z, [0, 1])
    }

    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }

    /// The Euclidean distance from p to the polygon (0 inside). For a polygon of (nearly)
    /// zero area (a segment or a point) it is the distance to its edges.
    pub fn distance(&self, p: [f64; 2]) -> f64 {
        if !self.flat && polygon_contains(&self.vertices, p, 0.0) {
            return 0.0;
        }
        boundary_distance(&self.vertices, p)
    }
}
