//! Thesis §5.2: the CCG set propagation algorithm (5.19)–(5.32), made sound.
//!
//! One step of the unicycle from a position set Z (a 2-D CCG) with heading θ ∈ [θ_n − d,
//! θ_n + d] under input (v, ω) for h seconds:
//!
//! 1. The displacement over the step for heading θ is one fixed vector rotated by θ:
//!    D(θ) = R(θ) e. For the second-order model (5.19) e = m_0 = h v (1, hω/2), so its length
//!    is r = h v √(1 + ω²h²/4) (5.20); for the exact unicycle under constant input
//!    e = e_0 = (v/ω)(sin ωh, 1 − cos ωh) = v h sinc(ωh/2) (cos ωh/2, sin ωh/2), of length
//!    v h |sinc(ωh/2)|.
//! 2. Over the heading interval the displacements form an arc of radius r; p_1, p_2 and p_n
//!    are its ends and its middle, the displacements at θ_n + d, θ_n − d and θ_n (5.21).
//! 3. S, the circle segment of radius r cut by the chord p_1p_2 (5.22)–(5.28), is the convex
//!    hull of that arc.
//! 4. T = S ⊕ Z ⊕ L (5.29)–(5.32), with L the model-error set (5.30).
//!
//! Readings (docs/thesis-reading.md, R27–R34), and where this module departs from the letter:
//! - **The generator sets of S.** (5.28) says C_S is "two unit ℓ_2 norm balls and a unit ℓ_∞
//!   norm ball"; two one-dimensional ℓ_2 balls would be a square, not the disc the text
//!   describes. Read: one ℓ_2 block of size 2 over (ξ_x, ξ_y) (the disc of radius r) and one
//!   ℓ_∞ block of size 1 (the slack ξ_c).
//! - **The chord constraint in normal form.** (5.23) writes y as a function of x and divides
//!   by y_n (and its first expression, −y_n/x_n, is the slope of p_n itself, not of the
//!   perpendicular; the explicit fraction, −x_n/y_n, is right). It fails when the motion is
//!   along x (y_n = 0) and, for y_n < 0, gives s < 0 so the slack interval [0, s] of (5.26)
//!   is empty. With n = p_n/|p_n| the same set is n·z ∈ [n·p_1, n·p_n] (equal to (5.26)–(5.27)
//!   after multiplying by y_n/|p_n| when y_n > 0; [`CircleSegment::thesis_line`] gives the
//!   thesis's a, b, s for the comparison). The constraint row is divided by r.
//! - **Large heading spreads.** The hull of an arc of half-angle d < π is the disc cut by its
//!   chord for every d — for d > π/2 the chord lies on the far side of the centre and
//!   n·p_1 < 0 — and for d ≥ π the arc is the whole circle and S the whole disc.
//! - **Degenerate cases.** d = 0 or r = 0 (v = 0, or ωh a non-zero multiple of 2π for the
//!   exact model) make S the single point p_n: T is then Z translated, plus L.
//! - **The model error L** (5.30) bounds the difference between the model used and the exact
//!   unicycle over the whole heading interval and position set (the thesis measured it with
//!   ode45 at the nominal heading only). It does not depend on the position (both models
//!   translate the position by D(θ)). For [`Model::Thesis`] the difference is
//!   R(θ)(m_0 − e_0), whose length δ = |m_0 − e_0| is the same for every θ: the ℓ_2 ball of
//!   radius δ is the smallest ball about 0 that holds it (δ is attained at every heading).
//!   The alternative is the box with the exact maxima of |x| and |y| of R(θ)(m_0 − e_0)
//!   over the interval ([`max_abs_cos`], [`max_abs_sin`]); the smaller of the two by area
//!   is used (the ball unless the interval keeps the error near one axis: the box's area is
//!   4δ² |cos|_max |sin|_max against πδ²). For [`Model::Exact`], S ⊕ Z is
//!   already the convex hull of the reachable set and L only covers rounding: a ball of
//!   radius 1e-12 + 1e-12 r. Every quantity of S is a handful of correctly rounded
//!   operations on numbers of size ≤ r (relative error a few 1e-16), so this leaves a margin
//!   of more than 100× over the rounding; the absolute term covers r = 0.
//! - **Uncertain ω.** The thesis runs the algorithm for several ω values and returns the
//!   sets together ([`Propagation::sets`]); that does not cover the ω between the samples.
//!   [`Propagation::envelope`] does: the displacement is ρ(ω) (cos ψ, sin ψ) with
//!   ψ = θ + φ(ω), φ(ω) = ωh/2 and ρ(ω) = v h sinc(ωh/2) (exact), or φ(ω) = atan(hω/2) and
//!   ρ(ω) = h v √(1 + ω²h²/4) (thesis). Over θ ∈ Θ, ω ∈ Ω this lies in the annular sector
//!   with angles Ψ = Θ + φ(Ω) and radii [ρ_min, ρ_max] (both exact: ρ is monotone in |ω|
//!   on the ranges used). Its convex hull lies in the disc of radius ρ_max cut by
//!   n·z ≥ ρ_min cos β, with n the bisector of Ψ and β its half-width, when β ≤ π/2; for
//!   π/2 < β < π the cut n·z ≥ ρ_max cos β is still valid; for β ≥ π no cut. That is again
//!   a (5.28)-shaped set. For the thesis model L is a ball of radius max_{ω∈Ω} δ(ω). For
//!   the exact model with h max|ω| > 2π (sinc changes sign: more than a full turn in one
//!   step) the envelope is the disc of radius v h, the path length.
//! - **Thin caps.** Below a half-angle of [`THIN_SEGMENT_HALF_ANGLE`] the (5.28) CCG is
//!   replaced by its bounding box in the (n, n⊥) frame (see [`CircleSegment::to_ccg`]): the
//!   conic support of a cap that thin is looser than the box.
//! - **Outer polygons** use K evenly spaced directions rotated so that one is the chord's
//!   outward normal, which puts a polygon edge on the chord of T (see [`PropagatedSet`]).
//! - **The heading after the step** is Θ + hΩ (the thesis writes [ω θ_min, ω θ_max], a
//!   typo for [θ_min + ωh, θ_max + ωh]).
//! - [`funnel`] iterates the sound set (the envelope when ω is uncertain) K steps, feeding
//!   T and the next heading interval back in (Figure 5.5).

use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::ccg::{Block, Ccg, CcgError, Norm, SUPPORT_ABS_INFLATION, SUPPORT_REL_INFLATION};
use super::geometry::{dot, intersect_half_planes};
use super::interval::{max_abs_cos, max_abs_sin, Interval};
use super::unicycle::sinc;
use super::zonotope::Zonotope;

// Membership in an outer polygon, with an absolute tolerance (m); kept at this path for callers.
pub use super::geometry::polygon_contains;

/// Fewest support directions of an outer polygon.
pub const MIN_DIRECTIONS: usize = 3;
/// Most support directions of an outer polygon (the half-plane clipping is O(K²); a
/// position set with constraints costs one conic solve per direction).
pub const MAX_DIRECTIONS: usize = 4096;
/// Most ω samples of an interval (each costs one polygon).
pub const MAX_SAMPLES: usize = 64;
/// Most steps of a [`funnel`] (the CCG grows by 5 generators and 1 constraint per step).
pub const MAX_FUNNEL_STEPS: usize = 1000;
/// Below this half-angle (rad) [`CircleSegment::to_ccg`] encloses S by its bounding box in
/// the (n, n⊥) frame instead of (5.28): the cap is then so thin (s/r < 2e-6) that the conic
/// support of (5.28) is looser (about 1e-9 r/β, measured) than the box (s).
pub const THIN_SEGMENT_HALF_ANGLE: f64 = 2e-3;
/// Rounding allowance of L: absolute part (m).
const ROUNDING_ABS: f64 = 1e-12;
/// Rounding allowance of L: part relative to the travelled distance.
const ROUNDING_REL: f64 = 1e-12;

/// Which displacement the circle segment S is built from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Model {
    /// The exact unicycle under constant input: S ⊕ Z is the convex hull of the reachable
    /// set, L covers rounding only.
    #[default]
    Exact,
    /// The second-order model (5.19); L bounds its error against the exact unicycle.
    Thesis,
}

/// The angular velocity of the step (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AngularVelocity {
    /// A known value.
    Value(f64),
    /// Any value in [min, max]; `samples` evenly spaced values including both ends are
    /// propagated as the thesis does, and a sound envelope covers the whole interval.
    Interval { min: f64, max: f64, samples: usize },
}

/// One §5.2 step: everything `POST /v1/propagate` carries.
#[derive(Debug, Clone)]
pub struct PropagationRequest {
    /// Z, the position set (m), a 2-D CCG.
    pub position_set: Ccg,
    /// θ_n (rad).
    pub heading_nominal: f64,
    /// d ≥ 0 (rad): the heading is in [θ_n − d, θ_n + d].
    pub heading_deviation: f64,
    /// v ≥ 0 (m/s).
    pub speed: f64,
    pub angular_velocity: AngularVelocity,
    /// h > 0 (s).
    pub step: f64,
    pub model: Model,
    /// Support directions of the outer polygons, in [MIN_DIRECTIONS, MAX_DIRECTIONS].
    pub directions: usize,
}

/// The circle segment S = {z : |z| ≤ r, n·z ≥ n·p_1} of (5.22)–(5.28), centred at the
/// origin (it is a displacement; Z supplies the position).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleSegment {
    /// r (m), (5.20) for the thesis model.
    pub radius: f64,
    /// n, the unit direction of p_n (the bisector of the arc).
    pub normal: [f64; 2],
    /// n·p_1 = n·p_2 (m), in [−r, r].
    pub chord_offset: f64,
    /// s = r − n·p_1 (m) ≥ 0, the slack range of (5.25)–(5.26) in normal form; kept apart
    /// from `chord_offset` because 1 − cos d loses digits for small d.
    pub slack_width: f64,
}

/// The model-error set L of (5.30), centred at the origin (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ErrorSet {
    /// The disc of this radius (one ℓ_2 block).
    Ball { radius: f64 },
    /// The box diag(e_x, e_y) of (5.30) (one ℓ_∞ block).
    Box { half_widths: [f64; 2] },
}

/// One propagated set: T for one ω value, or the envelope for an ω interval.
#[derive(Debug, Clone)]
pub struct PropagatedSet {
    /// [ω_min, ω_max] (rad/s) this set covers; equal ends for one value.
    pub angular_velocity: [f64; 2],
    /// T = S ⊕ Z ⊕ L (5.29).
    pub set: Ccg,
    /// The bounding box of T as (min, max) (m).
    pub bounding_box: ([f64; 2], [f64; 2]),
    /// The outer polygon of T from its support function (the sum of its summands', exact
    /// by (5.31)) in `directions` evenly spaced directions, one of them the chord's outward
    /// normal −n; counter-clockwise (m).
    pub polygon: Vec<[f64; 2]>,
    /// The heading interval after the step as (nominal, deviation) (rad).
    pub heading: (f64, f64),
    /// S of step 3 (of this step, for a funnel entry).
    pub segment: CircleSegment,
    /// L of (5.30).
    pub model_error: ErrorSet,
}

/// Wall-clock time of a [`propagate`] call (µs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timing {
    /// Building the CCGs T.
    pub build_us: f64,
    /// Outer polygons and bounding boxes (support values and half-plane clipping).
    pub polygon_us: f64,
    pub total_us: f64,
}

/// The answer to one [`PropagationRequest`].
#[derive(Debug, Clone)]
pub struct Propagation {
    /// One set per ω value (one for a known ω; the samples for an interval).
    pub sets: Vec<PropagatedSet>,
    /// For an ω interval: the sound set covering every ω in it.
    pub envelope: Option<PropagatedSet>,
    pub timing: Timing,
}

impl Propagation {
    /// The set that contains every reachable position: the envelope for an ω interval,
    /// else the one set.
    ///
    /// # Panics
    /// If `sets` is empty and there is no envelope (never for the output of [`propagate`]).
    pub fn sound_set(&self) -> &PropagatedSet {
        self.envelope.as_ref().unwrap_or(&self.sets[0])
    }
}

/// Errors of [`propagate`] and [`funnel`]. `Invalid` names the request field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PropagationError {
    #[error("{field}: {message}")]
    Invalid {
        field: &'static str,
        message: String,
    },
    #[error("set operation failed: {0}")]
    Ccg(#[from] CcgError),
}

fn invalid(field: &'static str, message: impl Into<String>) -> PropagationError {
    PropagationError::Invalid {
        field,
        message: message.into(),
    }
}

/// R(θ) e.
fn rotate(theta: f64, e: [f64; 2]) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [c * e[0] - s * e[1], s * e[0] + c * e[1]]
}

/// e with D(θ) = R(θ) e: the displacement over one step at heading 0 (m).
/// Thesis: the first two rows of B u in (5.19) at θ = 0, m_0 = h v (1, hω/2).
/// Exact: e_0 = (v/ω)(sin ωh, 1 − cos ωh) = v h sinc(ωh/2) (cos ωh/2, sin ωh/2), which is
/// the straight line h v (1, 0) at ω = 0 and keeps its digits for small |ωh|.
pub fn heading_frame_displacement(model: Model, speed: f64, omega: f64, step: f64) -> [f64; 2] {
    let hv = step * speed;
    match model {
        Model::Thesis => [hv, hv * 0.5 * step * omega],
        Model::Exact => {
            let a = 0.5 * omega * step;
            let (s, c) = a.sin_cos();
            let r = hv * sinc(a);
            [r * c, r * s]
        }
    }
}

/// The displacement over one step at heading θ, D(θ) = R(θ) e (m); (5.21) for the thesis
/// model.
pub fn displacement(model: Model, heading: f64, speed: f64, omega: f64, step: f64) -> [f64; 2] {
    rotate(
        heading,
        heading_frame_displacement(model, speed, omega, step),
    )
}

/// The distance travelled |D(θ)| (m), independent of θ: (5.20) r = h v √(1 + ω²h²/4) for
/// the thesis model, v h |sinc(ωh/2)| (the chord of the arc) for the exact one.
pub fn travelled_distance(model: Model, speed: f64, omega: f64, step: f64) -> f64 {
    let hv = step * speed;
    match model {
        Model::Thesis => hv * 1f64.hypot(0.5 * omega * step),
        Model::Exact => hv * sinc(0.5 * omega * step).abs(),
    }
}

/// δ = |m_0 − e_0| (m), the thesis model's error for one step, the same at every heading:
/// m_0 − e_0 = h v (1 − sinc(2a), a (1 − sinc²(a))) with a = ωh/2.
pub fn thesis_model_error_norm(speed: f64, omega: f64, step: f64) -> f64 {
    let [ex, ey] = thesis_error_vector(speed, omega, step);
    ex.hypot(ey)
}

/// m_0 − e_0 in the heading frame (m).
fn thesis_error_vector(speed: f64, omega: f64, step: f64) -> [f64; 2] {
    let a = 0.5 * omega * step;
    let hv = step * speed;
    let s = sinc(a);
    [hv * (1.0 - sinc(2.0 * a)), hv * a * (1.0 - s * s)]
}

fn rounding(radius: f64) -> f64 {
    ROUNDING_ABS + ROUNDING_REL * radius
}

impl CircleSegment {
    /// The convex hull of the arc {r (cos ψ, sin ψ) : |ψ − ψ_n| ≤ β}: the disc cut by the
    /// chord through the arc's ends. β ≥ π gives the whole disc.
    pub fn of_arc(radius: f64, center_angle: f64, half_angle: f64) -> Self {
        let beta = half_angle.clamp(0.0, PI);
        let (s, c) = center_angle.sin_cos();
        let half_sin = (0.5 * beta).sin();
        Self {
            radius,
            normal: [c, s],
            chord_offset: radius * beta.cos(),
            slack_width: 2.0 * radius * half_sin * half_sin,
        }
    }

    /// β, the half-angle of the arc the chord cuts off (rad), in [0, π].
    pub fn half_angle(&self) -> f64 {
        if self.radius <= 0.0 {
            return 0.0;
        }
        // s = 2 r sin²(β/2): accurate for small β where acos(offset / r) is not.
        2.0 * (0.5 * self.slack_width / self.radius)
            .sqrt()
            .min(1.0)
            .asin()
    }

    /// p_n = r n, the nominal displacement (5.21).
    pub fn pn(&self) -> [f64; 2] {
        [self.radius * self.normal[0], self.radius * self.normal[1]]
    }

    /// p_1, the chord end at the larger heading, θ_n + d (5.21).
    pub fn p1(&self) -> [f64; 2] {
        rotate(self.half_angle(), self.pn())
    }

    /// p_2, the chord end at the smaller heading, θ_n − d (5.21).
    pub fn p2(&self) -> [f64; 2] {
        rotate(-self.half_angle(), self.pn())
    }

    /// Whether S is a single point (r = 0 or d = 0).
    pub fn is_point(&self) -> bool {
        self.radius == 0.0 || self.slack_width == 0.0
    }

    /// Whether the chord is redundant and S is the whole disc.
    pub fn is_disc(&self) -> bool {
        self.radius > 0.0 && self.chord_offset <= -self.radius
    }

    /// The thesis's chord line y = a x + b and slack range s of (5.23)–(5.25), computed
    /// from p_n and p_1 as written; `None` when y_n = 0, where (5.23) divides by zero.
    /// For y_n > 0 it is the normal form multiplied by |p_n| / y_n; for y_n < 0 it gives
    /// s < 0, an empty slack interval [0, s] in (5.26).
    pub fn thesis_line(&self) -> Option<(f64, f64, f64)> {
        let [xn, yn] = self.pn();
        if yn == 0.0 {
            return None;
        }
        let a = -xn / yn; // (5.23), explicit fraction
        let [x1, y1] = self.p1();
        let b = y1 - a * x1; // (5.24)
        let s = yn - a * xn - b; // (5.25)
        Some((a, b, s))
    }

    /// The support function h_S(u) = max_{z ∈ S} u·z in closed form: r|u| when u points
    /// into the arc's angular range, else the better chord end.
    pub fn support(&self, u: [f64; 2]) -> f64 {
        let norm = u[0].hypot(u[1]);
        if norm == 0.0 || self.radius == 0.0 {
            return 0.0;
        }
        if dot(u, self.normal) >= norm * self.chord_offset / self.radius {
            self.radius * norm
        } else {
            dot(u, self.p1()).max(dot(u, self.p2()))
        }
    }

    /// The support function of the set [`compose`] adds for this S (the point p_n, the
    /// disc, the thin-cap box of [`CircleSegment::to_ccg`], or S itself), in closed form.
    pub fn ccg_support(&self, u: [f64; 2]) -> f64 {
        if self.is_point() {
            return dot(u, self.pn());
        }
        if self.is_disc() {
            return self.radius * u[0].hypot(u[1]);
        }
        let beta = self.half_angle();
        if beta < THIN_SEGMENT_HALF_ANGLE && self.chord_offset >= 0.0 {
            let along = dot(u, self.normal);
            let across = dot(u, [-self.normal[1], self.normal[0]]);
            return (self.chord_offset + 0.5 * self.slack_width) * along
                + 0.5 * self.slack_width * along.abs()
                + self.radius * beta.sin() * across.abs();
        }
        self.support(u)
    }

    /// Membership with an absolute tolerance (m).
    pub fn contains(&self, p: [f64; 2], tol: f64) -> bool {
        p[0].hypot(p[1]) <= self.radius + tol && dot(p, self.normal) >= self.chord_offset - tol
    }

    /// S as the CCG of (5.28) in normal form: z = r ξ_xy with ‖ξ_xy‖_2 ≤ 1 and the slack
    /// ξ_c ∈ [−1, 1] in (n·(r ξ_xy) − (s/2) ξ_c) / r = (n·p_1 + s/2) / r, i.e.
    /// n·z = n·p_1 + (s/2)(ξ_c + 1) ∈ [n·p_1, n·p_1 + s] (5.26)–(5.27).
    /// The whole disc is the ball; a cap thinner than [`THIN_SEGMENT_HALF_ANGLE`] is
    /// enclosed by its bounding box in the (n, n⊥) frame. A point has no (5.28) form with a
    /// strictly feasible interior: check [`CircleSegment::is_point`] first ([`compose`]
    /// translates Z instead).
    ///
    /// # Errors
    /// From [`Ccg::new`].
    pub fn to_ccg(&self) -> Result<Ccg, CcgError> {
        let r = self.radius;
        if self.is_disc() {
            return Ok(Ccg::ball(DVector::zeros(2), r));
        }
        let beta = self.half_angle();
        if beta < THIN_SEGMENT_HALF_ANGLE && self.chord_offset >= 0.0 {
            // The box n·z ∈ [n·p_1, r], |n⊥·z| ≤ r sin β holds S (for z in the disc with
            // n·z ≥ r cos β ≥ 0, |n⊥·z| ≤ √(r² − (n·z)²) ≤ r sin β); it exceeds S by at
            // most s = 2 r sin²(β/2) < 2e-6 r, less than the conic support's looseness on
            // such a thin cap.
            let [nx, ny] = self.normal;
            let mid = self.chord_offset + 0.5 * self.slack_width;
            let half_chord = r * beta.sin();
            let zonotope = Zonotope::new(
                DVector::from_column_slice(&[mid * nx, mid * ny]),
                DMatrix::from_column_slice(
                    2,
                    2,
                    &[
                        0.5 * self.slack_width * nx,
                        0.5 * self.slack_width * ny,
                        -half_chord * ny,
                        half_chord * nx,
                    ],
                ),
            )
            .expect("2-D centre and 2 × 2 generators");
            return Ok(Ccg::from_zonotope(&zonotope));
        }
        let generators = DMatrix::from_row_slice(2, 3, &[r, 0.0, 0.0, 0.0, r, 0.0]);
        let half_s = 0.5 * self.slack_width / r;
        let a = DMatrix::from_row_slice(1, 3, &[self.normal[0], self.normal[1], -half_s]);
        let b = DVector::from_element(1, self.chord_offset / r + half_s);
        Ccg::new(
            DVector::zeros(2),
            generators,
            a,
            b,
            vec![
                Block {
                    norm: Norm::Two,
                    size: 2,
                },
                Block {
                    norm: Norm::Inf,
                    size: 1,
                },
            ],
        )
    }
}

impl ErrorSet {
    /// The support function h_L(u) (m).
    pub fn support(&self, u: [f64; 2]) -> f64 {
        match *self {
            ErrorSet::Ball { radius } => radius * u[0].hypot(u[1]),
            ErrorSet::Box { half_widths } => {
                half_widths[0] * u[0].abs() + half_widths[1] * u[1].abs()
            }
        }
    }

    /// Area (m²), the criterion between the ball and the box.
    pub fn area(&self) -> f64 {
        match *self {
            ErrorSet::Ball { radius } => PI * radius * radius,
            ErrorSet::Box { half_widths } => 4.0 * half_widths[0] * half_widths[1],
        }
    }

    /// L as a CCG: the ball, or the zonotope diag(e_x, e_y) of (5.30).
    pub fn to_ccg(&self) -> Ccg {
        match *self {
            ErrorSet::Ball { radius } => Ccg::ball(DVector::zeros(2), radius),
            ErrorSet::Box { half_widths } => Ccg::from_zonotope(&Zonotope::axis_box(
                DVector::zeros(2),
                &DVector::from_column_slice(&half_widths),
            )),
        }
    }
}

/// One step of the motion for one ω from the heading interval [θ_n − d, θ_n + d]: what
/// its displacement set S and model error L depend on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    pub model: Model,
    pub heading_nominal: f64,
    pub heading_deviation: f64,
    pub speed: f64,
    pub omega: f64,
    pub step: f64,
}

impl Motion {
    /// (model, θ_n, d, v, ω, h).
    pub fn new(
        model: Model,
        heading_nominal: f64,
        heading_deviation: f64,
        speed: f64,
        omega: f64,
        step: f64,
    ) -> Self {
        Self {
            model,
            heading_nominal,
            heading_deviation,
            speed,
            omega,
            step,
        }
    }

    fn travelled(&self) -> f64 {
        travelled_distance(self.model, self.speed, self.omega, self.step)
    }

    /// S for one ω (steps 1–3): the hull of the arc of the model's displacements over
    /// [θ_n − d, θ_n + d].
    pub fn circle_segment(&self) -> CircleSegment {
        let e = heading_frame_displacement(self.model, self.speed, self.omega, self.step);
        let radius = self.travelled();
        // The phase of e: atan(hω/2) (thesis) or ωh/2 (+π where sinc < 0) (exact).
        let phase = if radius > 0.0 { e[1].atan2(e[0]) } else { 0.0 };
        CircleSegment::of_arc(radius, self.heading_nominal + phase, self.heading_deviation)
    }

    /// L for one ω (5.30): what separates the model's end positions from the exact ones
    /// over the whole heading interval, plus rounding.
    pub fn model_error(&self) -> ErrorSet {
        let eps = rounding(self.travelled());
        match self.model {
            Model::Exact => ErrorSet::Ball { radius: eps },
            Model::Thesis => {
                // exact − model = −R(θ)(m_0 − e_0), θ ∈ Θ: an arc of radius δ.
                let err = thesis_error_vector(self.speed, self.omega, self.step);
                let delta = err[0].hypot(err[1]);
                let ball = ErrorSet::Ball {
                    radius: delta + eps,
                };
                if delta == 0.0 {
                    return ball;
                }
                let chi = err[1].atan2(err[0]);
                let angles = Interval::centered(self.heading_nominal + chi, self.heading_deviation);
                let boxed = ErrorSet::Box {
                    half_widths: [
                        delta * max_abs_cos(&angles) + eps,
                        delta * max_abs_sin(&angles) + eps,
                    ],
                };
                if boxed.area() < ball.area() {
                    boxed
                } else {
                    ball
                }
            }
        }
    }
}

/// The sound displacement set S for every ω ∈ [ω_min, ω_max] and heading in
/// [θ_n − d, θ_n + d], and its model error L (see the module notes, "Uncertain ω").
pub fn envelope_geometry(
    model: Model,
    heading_nominal: f64,
    heading_deviation: f64,
    speed: f64,
    omega_min: f64,
    omega_max: f64,
    step: f64,
) -> (CircleSegment, ErrorSet) {
    let hv = step * speed;
    let (a_lo, a_hi) = (0.5 * omega_min * step, 0.5 * omega_max * step);
    let min_abs = if a_lo <= 0.0 && a_hi >= 0.0 {
        0.0
    } else {
        a_lo.abs().min(a_hi.abs())
    };
    let max_abs = a_lo.abs().max(a_hi.abs());
    // Radii and phases over Ω. ρ is monotone in |a| on the ranges used: sinc decreases on
    // [0, π], √(1 + a²) increases everywhere; φ increases in ω for both models.
    let (rho_min, rho_max, phi_lo, phi_hi, delta_max) = match model {
        Model::Exact => {
            if max_abs > PI {
                // sinc changes sign: more than a full turn within the step. The
                // displacement is no longer than the path, v h; the whole disc.
                let seg = CircleSegment::of_arc(hv, heading_nominal, PI);
                return (
                    seg,
                    ErrorSet::Ball {
                        radius: rounding(hv),
                    },
                );
            }
            (hv * sinc(max_abs), hv * sinc(min_abs), a_lo, a_hi, 0.0)
        }
        Model::Thesis => {
            // δ(a) is even and, for |a| ≤ π/2, both components of m_0 − e_0 grow with |a|
            // (1 − sinc(2a) and |a|(1 − sinc²(a)), sinc decreasing on [0, π]); beyond,
            // |m_0 − e_0| ≤ |m_0| + |e_0| ≤ h v (√(1 + a²) + 1).
            let delta = if max_abs <= FRAC_PI_2 {
                thesis_model_error_norm(speed, 2.0 * max_abs / step, step)
            } else {
                hv * (1f64.hypot(max_abs) + 1.0)
            };
            (
                hv * 1f64.hypot(min_abs),
                hv * 1f64.hypot(max_abs),
                a_lo.atan(),
                a_hi.atan(),
                delta,
            )
        }
    };
    let error = ErrorSet::Ball {
        radius: delta_max + rounding(rho_max),
    };
    let beta = heading_deviation + 0.5 * (phi_hi - phi_lo);
    let center = heading_nominal + 0.5 * (phi_lo + phi_hi);
    if beta >= PI || rho_max == 0.0 {
        return (CircleSegment::of_arc(rho_max, center, PI), error);
    }
    let (s, c) = center.sin_cos();
    let half_sin = (0.5 * beta).sin();
    // A point at angle α (|α| ≤ β) from n with radius ρ ∈ [ρ_min, ρ_max] has
    // n·z = ρ cos α ≥ ρ_min cos β when cos β ≥ 0, and ≥ ρ_max cos β when cos β < 0.
    let (chord_offset, slack_width) = if beta <= FRAC_PI_2 {
        (
            rho_min * beta.cos(),
            (rho_max - rho_min) + 2.0 * rho_min * half_sin * half_sin,
        )
    } else {
        (rho_max * beta.cos(), 2.0 * rho_max * half_sin * half_sin)
    };
    let segment = CircleSegment {
        radius: rho_max,
        normal: [c, s],
        chord_offset,
        slack_width,
    };
    (segment, error)
}

/// Step 4, (5.29)/(5.31): T = S ⊕ Z ⊕ L, generators in that order.
///
/// # Errors
/// From the CCG operations.
pub fn compose(
    segment: &CircleSegment,
    position_set: &Ccg,
    error: &ErrorSet,
) -> Result<Ccg, CcgError> {
    let moved = if segment.is_point() {
        let identity = DMatrix::identity(2, 2);
        let pn = segment.pn();
        position_set.affine_map(&identity, &DVector::from_column_slice(&pn))?
    } else {
        segment.to_ccg()?.minkowski_sum(position_set)?
    };
    moved.minkowski_sum(&error.to_ccg())
}

/// A request's inputs, checked once.
struct Checked {
    omegas: Vec<f64>,
    interval: Option<(f64, f64)>,
}

fn finite(field: &'static str, x: f64) -> Result<f64, PropagationError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(invalid(field, format!("must be finite (got {x})")))
    }
}

fn check(req: &PropagationRequest) -> Result<Checked, PropagationError> {
    if req.position_set.dim() != 2 {
        return Err(invalid(
            "position_set",
            format!("must be 2-D (got dimension {})", req.position_set.dim()),
        ));
    }
    finite("heading_nominal", req.heading_nominal)?;
    // finite() has ruled out NaN, so plain comparisons decide.
    if finite("heading_deviation", req.heading_deviation)? < 0.0 {
        return Err(invalid("heading_deviation", "must be ≥ 0"));
    }
    if finite("speed", req.speed)? < 0.0 {
        return Err(invalid("speed", "must be ≥ 0"));
    }
    if finite("step", req.step)? <= 0.0 {
        return Err(invalid("step", "must be > 0"));
    }
    if !(MIN_DIRECTIONS..=MAX_DIRECTIONS).contains(&req.directions) {
        return Err(invalid(
            "directions",
            format!("must be in [{MIN_DIRECTIONS}, {MAX_DIRECTIONS}]"),
        ));
    }
    if !(req.step * req.speed).is_finite() {
        return Err(invalid("speed", "step × speed overflows"));
    }
    let checked = match req.angular_velocity {
        AngularVelocity::Value(w) => Checked {
            omegas: vec![finite("angular_velocity", w)?],
            interval: None,
        },
        AngularVelocity::Interval { min, max, samples } => {
            finite("angular_velocity.min", min)?;
            finite("angular_velocity.max", max)?;
            if min > max {
                return Err(invalid("angular_velocity", "min must be ≤ max"));
            }
            if min == max {
                Checked {
                    omegas: vec![min],
                    interval: None,
                }
            } else {
                if !(2..=MAX_SAMPLES).contains(&samples) {
                    return Err(invalid(
                        "angular_velocity.samples",
                        format!("must be in [2, {MAX_SAMPLES}] (both ends are sampled)"),
                    ));
                }
                let n = (samples - 1) as f64;
                let omegas = (0..samples)
                    .map(|i| {
                        if i + 1 == samples {
                            max
                        } else {
                            min + (max - min) * (i as f64 / n)
                        }
                    })
                    .collect();
                Checked {
                    omegas,
                    interval: Some((min, max)),
                }
            }
        }
    };
    for &w in &checked.omegas {
        if !(req.step * w).is_finite() {
            return Err(invalid(
                "angular_velocity",
                "step × angular velocity overflows",
            ));
        }
    }
    Ok(checked)
}

/// The polygon, bounding box and the rest of a [`PropagatedSet`] from a built T, whose
/// summands after Z are `parts` (S and L of each step so far; of this step last).
fn finish(
    set: Ccg,
    z: &Ccg,
    parts: &[(CircleSegment, ErrorSet)],
    angular_velocity: [f64; 2],
    heading: (f64, f64),
    directions: usize,
) -> Result<PropagatedSet, CcgError> {
    let (segment, model_error) = *parts.last().expect("at least this step's S and L");
    let (polygon, bounding_box) = outer_polygon_by_parts(z, parts, directions, segment.normal)?;
    Ok(PropagatedSet {
        angular_velocity,
        bounding_box,
        polygon,
        heading,
        segment,
        model_error,
        set,
    })
}

/// T's outer polygon and bounding box from its support function
/// h_T = h_Z + Σ_j (h_{S_j} + h_{L_j}), which (5.31) makes exact: T is a Minkowski sum, so
/// its support function is the sum of its summands'. h_S and h_L are closed forms of the
/// sets [`compose`] builds; h_Z is [`Ccg::supports`] (closed form for a constraint-free Z,
/// else a certified conic bound). Each value is inflated as [`Ccg::support`] inflates its
/// own ([`SUPPORT_REL_INFLATION`], [`SUPPORT_ABS_INFLATION`]). This is the polygon
/// [`Ccg::outer_polygon`] would give with exact support values, without one conic solve
/// per direction on the large T (about 90 µs each, measured).
///
/// The K directions are evenly spaced with the first one −n, the chord's outward normal:
/// T's only long flat edge is the chord of S (Z and L are round), and a support direction
/// along its normal puts a polygon edge on it (otherwise the two neighbouring directions
/// cut a corner beyond the chord, an excess that shrinks only like 1/K: 0.65 % of the
/// Figure 5.4 area at K = 256 instead of 0.01 %).
fn outer_polygon_by_parts(
    z: &Ccg,
    parts: &[(CircleSegment, ErrorSet)],
    directions: usize,
    chord_normal: [f64; 2],
) -> Result<PolygonAndBox, CcgError> {
    let alpha = (-chord_normal[1]).atan2(-chord_normal[0]);
    let mut dirs: Vec<[f64; 2]> = (0..directions)
        .map(|i| {
            let a = alpha + 2.0 * PI * i as f64 / directions as f64;
            [a.cos(), a.sin()]
        })
        .collect();
    dirs.extend([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]);
    let z_dirs: Vec<DVector<f64>> = dirs.iter().map(|d| DVector::from_column_slice(d)).collect();
    let hz = z.supports(&z_dirs)?;
    let h: Vec<f64> = dirs
        .iter()
        .zip(&hz)
        .map(|(&u, &hz)| {
            let (value, magnitude) = parts.iter().fold((0.0, 0.0), |(v, m), (seg, err)| {
                let (hs, hl) = (seg.ccg_support(u), err.support(u));
                (v + hs + hl, m + hs.abs() + hl.abs())
            });
            hz + value + SUPPORT_REL_INFLATION * magnitude + SUPPORT_ABS_INFLATION
        })
        .collect();
    // The directions are evenly spaced (rotated), as `intersect_half_planes` needs.
    let planes: Vec<([f64; 2], f64)> = dirs[..directions]
        .iter()
        .copied()
        .zip(h[..directions].iter().copied())
        .collect();
    let polygon = intersect_half_planes(&planes, directions);
    let b = &h[directions..];
    Ok((polygon, ([-b[2], -b[3]], [b[0], b[1]])))
}

/// An outer polygon and a bounding box (min, max).
type PolygonAndBox = (Vec<[f64; 2]>, ([f64; 2], [f64; 2]));

fn micros(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e6
}

/// The built T with its pieces and heading, before the polygon.
struct Built {
    set: Ccg,
    segment: CircleSegment,
    error: ErrorSet,
    omega: [f64; 2],
    heading: (f64, f64),
}

fn build_one(req: &PropagationRequest, z: &Ccg, omega: f64) -> Result<Built, CcgError> {
    let (tn, d, v, h) = (
        req.heading_nominal,
        req.heading_deviation,
        req.speed,
        req.step,
    );
    let motion = Motion::new(req.model, tn, d, v, omega, h);
    let (segment, error) = (motion.circle_segment(), motion.model_error());
    Ok(Built {
        set: compose(&segment, z, &error)?,
        segment,
        error,
        omega: [omega, omega],
        heading: (tn + omega * h, d),
    })
}

fn build_envelope(
    req: &PropagationRequest,
    z: &Ccg,
    (lo, hi): (f64, f64),
) -> Result<Built, CcgError> {
    let (tn, d, h) = (req.heading_nominal, req.heading_deviation, req.step);
    let (segment, error) = envelope_geometry(req.model, tn, d, req.speed, lo, hi, h);
    Ok(Built {
        set: compose(&segment, z, &error)?,
        segment,
        error,
        omega: [lo, hi],
        // Θ + hΩ.
        heading: (tn + 0.5 * (lo + hi) * h, d + 0.5 * (hi - lo) * h),
    })
}

/// One §5.2 step for every requested ω (and the envelope of an ω interval), with outer
/// polygons and bounding boxes.
///
/// # Errors
/// `Invalid` for a bad request (non-finite values, d < 0, v < 0, h ≤ 0, ω_min > ω_max,
/// samples or directions out of range, a position set that is not 2-D); `Ccg` if a conic
/// solve fails.
pub fn propagate(req: &PropagationRequest) -> Result<Propagation, PropagationError> {
    let start = Instant::now();
    let checked = check(req)?;
    let built: Vec<Built> = checked
        .omegas
        .iter()
        .map(|&w| build_one(req, &req.position_set, w))
        .collect::<Result<_, _>>()?;
    let envelope = checked
        .interval
        .map(|iv| build_envelope(req, &req.position_set, iv))
        .transpose()?;
    let build_us = micros(start);
    let polygon_start = Instant::now();
    let to_set = |b: Built| {
        finish(
            b.set,
            &req.position_set,
            &[(b.segment, b.error)],
            b.omega,
            b.heading,
            req.directions,
        )
    };
    let sets = built.into_iter().map(to_set).collect::<Result<_, _>>()?;
    let envelope = envelope.map(to_set).transpose()?;
    Ok(Propagation {
        sets,
        envelope,
        timing: Timing {
            build_us,
            polygon_us: micros(polygon_start),
            total_us: micros(start),
        },
    })
}

/// Figure 5.5: `steps` consecutive §5.2 steps, each from the previous sound set (the
/// envelope for an ω interval) and heading interval. Entry k is the set after k + 1 steps.
///
/// # Errors
/// As [`propagate`]; `Invalid` for `steps` outside [1, MAX_FUNNEL_STEPS].
pub fn funnel(
    req: &PropagationRequest,
    steps: usize,
) -> Result<Vec<PropagatedSet>, PropagationError> {
    if !(1..=MAX_FUNNEL_STEPS).contains(&steps) {
        return Err(invalid(
            "steps",
            format!("must be in [1, {MAX_FUNNEL_STEPS}]"),
        ));
    }
    let checked = check(req)?;
    let mut current = req.clone();
    let mut out = Vec::with_capacity(steps);
    // T_k = Z_0 ⊕ S_1 ⊕ L_1 ⊕ … ⊕ S_k ⊕ L_k: the summands for the polygon.
    let mut parts = Vec::with_capacity(steps);
    for _ in 0..steps {
        let b = match checked.interval {
            Some(iv) => build_envelope(&current, &current.position_set, iv)?,
            None => build_one(&current, &current.position_set, checked.omegas[0])?,
        };
        let heading = b.heading;
        parts.push((b.segment, b.error));
        let set = finish(
            b.set,
            &req.position_set,
            &parts,
            b.omega,
            heading,
            req.directions,
        )?;
        current.position_set = set.set.clone();
        current.heading_nominal = heading.0;
        current.heading_deviation = heading.1;
        out.push(set);
    }
    Ok(out)
}
