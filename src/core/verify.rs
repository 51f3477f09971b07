//! Monte-Carlo verification of one plan (`POST /v1/verify`): sample the state set X_k,
//! drive the samples through the exact unicycle (4.1) under zero-order hold
//! ([`flow`]), and measure how many stay in the sets that claim to contain them.
//!
//! Two kinds of samples, `samples` trajectories of each:
//! - **planned**: x_0 ∈ X_k driven by the plan's inputs u_{k+j}, checked against the
//!   predicted sets X_{k+j} of (5.70), j = 0..N (absent when the plan is infeasible);
//! - **tube**: x_0 ∈ X_k driven by inputs u* + du_j with du_j ∈ U (5.64) drawn afresh at every
//!   step, checked against the *all-input tube*
//!
//!   X^U_k = X_k,   X^U_{k+j+1} = A X^U_{k+j} ⊕ B U ⊕ {d} ⊕ L^U_{k+j}   (5.65)–(5.66),
//!
//!   with A, B the LTI model (5.47) about the plan's (x*, u*), U the zonotope (5.64) of
//!   du = u − u*, d = h f(x*, u*) the constant term (5.37) drops (kept in the sound modes,
//!   0 in `thesis`), and L^U_{k+j} Algorithm 1's bound over all of U: [`all_input_tube`],
//!   i.e. `reachable_estimates` shifted by x*. For `sound` and `thesis` L^U is the plan's own
//!   mode; for `tight`, whose L covers only the boxes around its plan, it is the `sound` L.
//!   The `thesis` L is not a valid bound (docs/error-bounds.md), and this check finds it.
//!
//! Starts and inputs (all from one ChaCha8 stream seeded with `seed`, so a seed gives the
//! same report every time). Vertex starts ξ ∈ {−1, 1}^m come first, then uniform
//! ξ ∈ [−1, 1]^m, mapped through the generators of X_k:
//! - planned: every vertex in binary order when 2^m ≤ ⌊S/4⌋ (else ⌊S/4⌋ random vertices),
//!   then uniform starts;
//! - tube: the first ⌊S/2⌋ start at vertices — each vertex with each constant corner of U
//!   when 4·2^m ≤ ⌊S/2⌋, the rest at random vertices with a random corner of U at every
//!   step; the other half start uniformly, alternately with a random corner at every step
//!   and with a random du whose coordinates are each at their lower or upper end with
//!   probability 1/4 and uniform otherwise.
//!
//! Between the samples: every trajectory is also checked against the walls and obstacles at
//! `instants` instants per step (τ = i·h/n, i = 1..n−1, by the exact flow (4.1) from the
//! step's start under its constant input, the obstacles where they are at that time), so
//! `wall_crossings` counts trajectories that cross at any of them. n = 1 checks the sample
//! times only.
//!
//! Membership is the exact half-space test of [`Halfspaces`] (no LP): a sample is inside when
//! its gauge is at most 1 + [`MEMBERSHIP_TOL`]. The excursion of a sample outside its set is
//! the exact Euclidean distance (m) of its position (x, y) from the set's (x, y) projection,
//! a convex [`Polygon`] (0 when the position lies in the projection although θ does not).

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::config::{ErrorBoundMode, InputBox, PlannerConfig};
use super::conic::SolveOutcome;
use super::continuation::ContinuationCheck;
use super::error_bound::{estimate, reachable_estimates, ErrorBoundInput};
use super::halfspace::{HalfspaceError, Halfspaces, Polygon};
use super::mpc::QpSettings;
use super::planner::{PlanInput, PlanStep};
use super::unicycle::{discretize, flow, Input, State};
use super::world::World;
use super::zonotope::Zonotope;

/// The most trajectories of each kind one check may sample.
pub const MAX_SAMPLES: usize = 100_000;
/// Relative tolerance on the gauge (on ‖ξ‖_∞) for a sample to count as inside: rounding only.
pub const MEMBERSHIP_TOL: f64 = 1e-9;
/// The most half-space evaluations one check may do (samples × facets summed over the sets
/// of both kinds): about a second of work, so that no request can hang a worker.
pub const MAX_WORK: u64 = 1_000_000_000;

/// The most instants per step one check may ask for.
pub const MAX_INSTANTS: usize = 1000;

/// How many trajectories of each kind, the seed of the one random stream, and how many
/// instants per step the walls and obstacles are checked at (1: the sample times only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sampling {
    pub samples: usize,
    pub seed: u64,
    pub instants: usize,
}

/// Why a verification could not be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VerifyError {
    #[error("samples must be between 1 and {max}, got {requested}")]
    Samples { requested: usize, max: usize },
    #[error("instants must be between 1 and {max}, got {requested}")]
    Instants { requested: usize, max: usize },
    #[error("the state set must be 3-dimensional, got dimension {0}")]
    StateDimension(usize),
    #[error("{0} has a non-finite entry")]
    NonFinite(&'static str),
    #[error("invalid configuration: {0}")]
    InvalidConfig(&'static str),
    #[error("the plan does not fit the configuration: {0}")]
    PlanMismatch(String),
    #[error(
        "the check would evaluate {work} half-spaces, more than the limit {max}: ask for fewer \
         samples, a shorter horizon or fewer generators"
    )]
    TooMuchWork { work: u64, max: u64 },
    #[error(
        "the passive check would evaluate {work} exact flows, more than the limit {max}: ask \
         for fewer samples or instants, or a shorter failure horizon"
    )]
    TooManyFlows { work: u64, max: u64 },
    #[error(
        "more than {max} samples needed the containment LP (the coefficient proof failed for \
         them): ask for fewer samples"
    )]
    TooManyLps { max: usize },
    #[error("a containment LP failed: {0}")]
    Containment(String),
    #[error(transparent)]
    Halfspace(#[from] HalfspaceError),
    /// The deadline of the thread's work ([`super::budget`]) passed mid-check.
    #[error("the deadline passed after {done} of {total} sampled trajectories")]
    DeadlineExceeded { done: usize, total: usize },
}

/// Trajectories between two looks at the deadline: a few ms of work at the largest sets.
const DEADLINE_STRIDE: usize = 64;

pub(crate) fn check_deadline(done: usize, total: usize) -> Result<(), VerifyError> {
    if done.is_multiple_of(DEADLINE_STRIDE) && super::budget::expired() {
        return Err(VerifyError::DeadlineExceeded { done, total });
    }
    Ok(())
}

/// The figures of one horizon index j.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonCheck {
    pub j: usize,
    /// Fraction of planned samples in X_{k+j}; `None` without a plan.
    pub inside_planned: Option<f64>,
    /// Fraction of tube samples in X^U_{k+j}.
    pub inside_tube: f64,
    /// max(excursion_planned, excursion_tube) (m); 0 when every sample is inside.
    pub worst_excursion: f64,
    /// Largest distance (m) of a planned sample's (x, y) from the projection of X_{k+j}.
    pub excursion_planned: Option<f64>,
    /// Largest distance (m) of a tube sample's (x, y) from the projection of X^U_{k+j}.
    pub excursion_tube: f64,
    /// Largest gauge (‖ξ‖_∞ needed) among planned samples: how full the set is (≤ 1 inside;
    /// +∞ off the affine hull of a lower-dimensional set).
    pub max_gauge_planned: Option<f64>,
    /// The same for the tube samples.
    pub max_gauge_tube: f64,
}

/// The result of one verification.
#[derive(Debug, Clone, PartialEq)]
pub struct VerifyReport {
    pub samples: usize,
    pub seed: u64,
    /// Instants per step at which the walls and obstacles were checked.
    pub instants: usize,
    /// The plan's error-bound mode.
    pub mode: ErrorBoundMode,
    /// The mode whose Algorithm 1 bound the all-input tube uses.
    pub tube_mode: ErrorBoundMode,
    /// X^U_{k+j}, j = 0..N (absolute coordinates).
    pub tube: Vec<Zonotope>,
    /// j = 0..N.
    pub by_j: Vec<HorizonCheck>,
    /// Samples of both kinds whose position crosses a wall or enters an obstacle (at that
    /// instant's time) at some instant of some step, each counted once.
    pub wall_crossings: usize,
    /// Planned samples that cross a wall or enter an obstacle (a failure of the plan);
    /// `None` without a plan.
    pub wall_crossings_planned: Option<usize>,
    /// Tube samples that do (arbitrary inputs in U are not constrained by the walls or
    /// obstacles, so these are expected near one).
    pub wall_crossings_tube: usize,
    /// The failures' continuations from every predicted set, when asked for
    /// ([`super::continuation`]), with the failure horizon T they ran over.
    pub continuations: Option<(f64, Vec<ContinuationCheck>)>,
}

/// A plan request plus the sampling of the check.
#[derive(Debug, Clone, PartialEq)]
pub struct VerifyRequest {
    pub plan: PlanInput,
    pub sampling: Sampling,
}

/// The plan and its verification.
#[derive(Debug, Clone, PartialEq)]
pub struct Verification {
    pub plan: PlanStep,
    pub report: VerifyReport,
}

// ---------------------------------------------------------------------------------------
// Sampling (public so that tests share it)
// ---------------------------------------------------------------------------------------

/// A 3-D zonotope with fixed-size columns, for fast evaluation of G ξ + c.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSampler {
    center: State,
    columns: Vec<State>,
}

impl StateSampler {
    /// # Errors
    /// `StateDimension` unless Z is 3-D; `NonFinite` for NaN or ±∞ entries.
    pub fn new(z: &Zonotope) -> Result<Self, VerifyError> {
        if z.dim() != 3 {
            return Err(VerifyError::StateDimension(z.dim()));
        }
        let c = z.center();
        let columns: Vec<State> = z
            .generators()
            .column_iter()
            .map(|g| State::new(g[0], g[1], g[2]))
            .collect();
        let center = State::new(c[0], c[1], c[2]);
        if !center
            .iter()
            .chain(columns.iter().flatten())
            .all(|x| x.is_finite())
        {
            return Err(VerifyError::NonFinite("the state set"));
        }
        Ok(Self { center, columns })
    }

    pub fn num_generators(&self) -> usize {
        self.columns.len()
    }

    /// G ξ + c (missing coefficients count as 0).
    pub fn at(&self, xi: &[f64]) -> State {
        let mut p = self.center;
        for (g, &x) in self.columns.iter().zip(xi) {
            p += g * x;
        }
        p
    }
}

/// 2^m when it is at most `limit` (and fits), else `None`.
pub fn vertex_count_within(m: usize, limit: usize) -> Option<usize> {
    let count = 1usize.checked_shl(u32::try_from(m).ok()?)?;
    (count <= limit).then_some(count)
}

/// The vertex coefficients ξ ∈ {−1, 1}^m numbered `index` in binary order (bit i set ⇒
/// ξ_i = +1).
pub fn vertex(m: usize, index: usize) -> Vec<f64> {
    (0..m)
        .map(|i| {
            if i < usize::BITS as usize && index >> i & 1 == 1 {
                1.0
            } else {
                -1.0
            }
        })
        .collect()
}

/// Random vertex coefficients: each ξ_i = ±1 with probability 1/2.
pub fn random_vertex<R: Rng + ?Sized>(m: usize, rng: &mut R) -> Vec<f64> {
    (0..m)
        .map(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 })
        .collect()
}

/// Uniform coefficients ξ ∈ [−1, 1]^m.
pub fn uniform_coefficients<R: Rng + ?Sized>(m: usize, rng: &mut R) -> Vec<f64> {
    (0..m).map(|_| rng.random_range(-1.0..=1.0)).collect()
}

/// The four corners of U (5.64): dv ∈ {0, dv_max}, dω ∈ {−dω_max, dω_max} for the
/// thesis's U; of any box of du, its lower and upper ends.
pub fn input_corners(l: InputBox) -> [Input; 4] {
    [
        Input::new(l.lo[0], l.lo[1]),
        Input::new(l.lo[0], l.hi[1]),
        Input::new(l.hi[0], l.lo[1]),
        Input::new(l.hi[0], l.hi[1]),
    ]
}

/// A corner of U chosen uniformly.
pub fn random_corner<R: Rng + ?Sized>(l: InputBox, rng: &mut R) -> Input {
    input_corners(l)[rng.random_range(0..4usize)]
}

/// A random du ∈ U: each coordinate at its lower or upper end with probability 1/4 each,
/// uniform in between otherwise.
pub fn random_input<R: Rng + ?Sized>(l: InputBox, rng: &mut R) -> Input {
    let mut pick = |lo: f64, hi: f64| match rng.random_range(0..4u8) {
        0 => lo,
        1 => hi,
        _ => rng.random_range(lo..=hi),
    };
    let dv = pick(l.lo[0], l.hi[0]);
    let dw = pick(l.lo[1], l.hi[1]);
    Input::new(dv, dw)
}

// ---------------------------------------------------------------------------------------
// The all-input tube
// ---------------------------------------------------------------------------------------

/// The mode whose Algorithm 1 bound covers every input of U for a plan of `mode`.
pub fn tube_mode(mode: ErrorBoundMode) -> ErrorBoundMode {
    match mode {
        ErrorBoundMode::Thesis => ErrorBoundMode::Thesis,
        ErrorBoundMode::Sound | ErrorBoundMode::Tight => ErrorBoundMode::Sound,
    }
}

/// The all-input tube X^U_{k+j}, j = 0..N (module docs): (5.65)–(5.66) with Algorithm 1's
/// L over all of U in [`tube_mode`], linearised about (x*, u*), in absolute coordinates.
/// Index 0 is X_k itself. The state set must be 3-D (checked by [`verify_plan`]).
pub fn all_input_tube(state: &Zonotope, x_op: &State, config: &PlannerConfig) -> Vec<Zonotope> {
    let mode = tube_mode(config.error_bound);
    let u_op = config.operating_input;
    let model = discretize(x_op, &u_op, config.step);
    let x_op_v = DVector::from_column_slice(x_op.as_slice());
    // T_k = X_k − x* (5.63).
    let delta = state.translate(&-&x_op_v);
    let input = ErrorBoundInput {
        delta_set: &delta,
        x_op,
        u_op: &u_op,
        limits: config.input_set(),
        model: &model,
        step: config.step,
        horizon: config.horizon,
        mode,
    };
    let half_widths = estimate(&input);
    let mut sets: Vec<Zonotope> = reachable_estimates(&input, &half_widths)
        .iter()
        .map(|t| t.translate(&x_op_v))
        .collect();
    // (c − x*) + x* may differ from c in the last bit.
    sets[0] = state.clone();
    sets
}

// ---------------------------------------------------------------------------------------
// The check
// ---------------------------------------------------------------------------------------

/// A set prepared for membership and distance queries.
struct Target {
    halfspaces: Halfspaces,
    polygon: Polygon,
}

impl Target {
    fn new(z: &Zonotope) -> Result<Self, HalfspaceError> {
        Ok(Self {
            halfspaces: Halfspaces::new(z)?,
            polygon: Polygon::projection(z, [0, 1])?,
        })
    }
}

/// Counts of one kind of samples, per set (every model's check: `core::generic::verify`
/// counts its own samples in it).
pub(crate) struct Tally {
    pub(crate) inside: Vec<usize>,
    pub(crate) excursion: Vec<f64>,
    pub(crate) max_gauge: Vec<f64>,
    pub(crate) crossings: usize,
}

/// The figures of every horizon index from the two kinds' counts of `samples` each.
pub(crate) fn horizon_checks(
    planned: Option<&Tally>,
    tube: &Tally,
    samples: usize,
) -> Vec<HorizonCheck> {
    let fraction = |count: usize| count as f64 / samples as f64;
    (0..tube.inside.len())
        .map(|j| {
            let excursion_planned = planned.map(|t| t.excursion[j]);
            HorizonCheck {
                j,
                inside_planned: planned.map(|t| fraction(t.inside[j])),
                inside_tube: fraction(tube.inside[j]),
                worst_excursion: tube.excursion[j].max(excursion_planned.unwrap_or(0.0)),
                excursion_planned,
                excursion_tube: tube.excursion[j],
                max_gauge_planned: planned.map(|t| t.max_gauge[j]),
                max_gauge_tube: tube.max_gauge[j],
            }
        })
        .collect()
}

impl Tally {
    pub(crate) fn new(sets: usize) -> Self {
        Self {
            inside: vec![0; sets],
            excursion: vec![0.0; sets],
            max_gauge: vec![0.0; sets],
            crossings: 0,
        }
    }

    fn observe(&mut self, j: usize, target: &Target, x: &State) {
        let g = target.halfspaces.gauge(x);
        self.max_gauge[j] = self.max_gauge[j].max(g);
        if g <= 1.0 + MEMBERSHIP_TOL {
            self.inside[j] += 1;
        } else {
            let d = target.polygon.distance([x[0], x[1]]);
            self.excursion[j] = self.excursion[j].max(d);
        }
    }
}

/// Whether the position of x is strictly beyond a wall (4.4) or in an obstacle at time t.
pub(crate) fn crosses(world: &World, t: f64, x: &State) -> bool {
    if !world.footprint.is_point() {
        return world.pose_clearance(t, x).is_some_and(|d| d < 0.0);
    }
    let walls = &world.walls;
    walls.x_max.is_some_and(|q| x[0] > q)
        || walls.x_min.is_some_and(|o| x[0] < o)
        || walls.y_max.is_some_and(|q| x[1] > q)
        || walls.y_min.is_some_and(|o| x[1] < o)
        || world.obstacle_at(t, x).is_some()
}

/// Where the samples are checked: the walls and obstacles, from time t0 in steps of h, at
/// `instants` instants per step.
struct Surroundings<'a> {
    world: &'a World,
    t0: f64,
    h: f64,
    instants: usize,
}

/// Drives x_0 through the exact flow with `input(j)` and records x_j against `targets[j]`.
fn trajectory(
    x0: State,
    mut input: impl FnMut(usize) -> Input,
    targets: &[Target],
    around: &Surroundings<'_>,
    tally: &mut Tally,
) {
    let mut x = x0;
    let mut crossed = false;
    for (j, target) in targets.iter().enumerate() {
        tally.observe(j, target, &x);
        let t = around.t0 + j as f64 * around.h;
        crossed |= crosses(around.world, t, &x);
        if j + 1 < targets.len() {
            let u = input(j);
            // The instants inside the step, once a crossing is found no more are needed.
            for i in 1..around.instants {
                if crossed {
                    break;
                }
                let tau = around.h * i as f64 / around.instants as f64;
                crossed |= crosses(around.world, t + tau, &flow(&x, &u, tau));
            }
            x = flow(&x, &u, around.h);
        }
    }
    if crossed {
        tally.crossings += 1;
    }
}

pub(crate) fn check_sampling(s: Sampling) -> Result<(), VerifyError> {
    if s.samples == 0 || s.samples > MAX_SAMPLES {
        return Err(VerifyError::Samples {
            requested: s.samples,
            max: MAX_SAMPLES,
        });
    }
    if s.instants == 0 || s.instants > MAX_INSTANTS {
        return Err(VerifyError::Instants {
            requested: s.instants,
            max: MAX_INSTANTS,
        });
    }
    Ok(())
}

fn check_config(c: &PlannerConfig) -> Result<(), VerifyError> {
    if !(c.step.is_finite() && c.step > 0.0) {
        return Err(VerifyError::InvalidConfig(
            "step must be finite and positive",
        ));
    }
    let l = c.input_limits;
    if !(l.dv_max.is_finite() && l.dw_max.is_finite() && l.dv_max >= 0.0 && l.dw_max >= 0.0) {
        return Err(VerifyError::InvalidConfig(
            "input limits must be finite and non-negative",
        ));
    }
    if let Some(b) = c.input_bounds {
        let ordered = (0..2)
            .all(|i| b.lower[i].is_finite() && b.upper[i].is_finite() && b.lower[i] <= b.upper[i]);
        if !ordered {
            return Err(VerifyError::InvalidConfig(
                "input bounds must be finite with lower <= upper",
            ));
        }
    }
    if !c.operating_input.iter().all(|x| x.is_finite()) {
        return Err(VerifyError::InvalidConfig(
            "the operating input must be finite",
        ));
    }
    Ok(())
}

/// A plan's inputs u_{k+j} and predicted sets X_{k+j}.
type Planned<'a> = (&'a [Input], &'a [Zonotope]);

/// The plan's inputs and predicted sets when it has them, checked against the horizon.
fn planned_part(plan: &PlanStep, horizon: usize) -> Result<Option<Planned<'_>>, VerifyError> {
    let (Some(controls), Some(predicted), SolveOutcome::Optimal) =
        (&plan.qp.controls, &plan.qp.predicted, plan.qp.outcome)
    else {
        return Ok(None);
    };
    if controls.len() != horizon || predicted.len() != horizon + 1 {
        return Err(VerifyError::PlanMismatch(format!(
            "{} inputs and {} predicted sets for horizon {horizon} (expected {horizon} and {})",
            controls.len(),
            predicted.len(),
            horizon + 1
        )));
    }
    if let Some(z) = predicted.iter().find(|z| z.dim() != 3) {
        return Err(VerifyError::PlanMismatch(format!(
            "a predicted set has dimension {}",
            z.dim()
        )));
    }
    if !controls.iter().flatten().all(|x| x.is_finite()) {
        return Err(VerifyError::NonFinite("the plan's inputs"));
    }
    Ok(Some((controls, predicted)))
}

/// The planned samples' starts in a set of `m` generators (module docs): every vertex in
/// binary order when 2^m ≤ ⌊S/4⌋ (else ⌊S/4⌋ random vertices), then uniform points.
pub(crate) struct PlannedStarts {
    m: usize,
    vertices: usize,
    enumerated: bool,
}

impl PlannedStarts {
    pub(crate) fn new(m: usize, samples: usize) -> Self {
        let enumerated = vertex_count_within(m, samples / 4);
        Self {
            m,
            vertices: enumerated.unwrap_or(samples / 4),
            enumerated: enumerated.is_some(),
        }
    }

    /// The coefficients of start i.
    pub(crate) fn at<R: Rng + ?Sized>(&self, i: usize, rng: &mut R) -> Vec<f64> {
        match (i < self.vertices, self.enumerated) {
            (true, true) => vertex(self.m, i),
            (true, false) => random_vertex(self.m, rng),
            (false, _) => uniform_coefficients(self.m, rng),
        }
    }
}

/// Verifies a ready plan for the state set X_k it was made for (module docs).
///
/// # Errors
/// `Samples` outside 1..=[`MAX_SAMPLES`]; `StateDimension`, `NonFinite`, `InvalidConfig` for
/// bad inputs; `PlanMismatch` if the plan does not have the configured horizon;
/// `TooMuchWork` above [`MAX_WORK`]; `Halfspace` if a set has non-finite entries.
pub fn verify_plan(
    state: &Zonotope,
    world: &World,
    time: f64,
    config: &PlannerConfig,
    plan: &PlanStep,
    sampling: Sampling,
) -> Result<VerifyReport, VerifyError> {
    check_sampling(sampling)?;
    check_config(config)?;
    let sampler = StateSampler::new(state)?;
    if !plan.x_op.iter().all(|x| x.is_finite()) {
        return Err(VerifyError::NonFinite("the operating point"));
    }
    let planned = planned_part(plan, config.horizon)?;
    let tube = all_input_tube(state, &plan.x_op, config);
    let tube_targets = tube
        .iter()
        .map(Target::new)
        .collect::<Result<Vec<_>, _>>()?;
    let planned_targets = match planned {
        Some((_, predicted)) => Some(
            predicted
                .iter()
                .map(Target::new)
                .collect::<Result<Vec<_>, _>>()?,
        ),
        None => None,
    };
    let facets = |ts: &[Target]| -> u64 {
        ts.iter()
            .map(|t| t.halfspaces.num_facets() as u64 / 2 + 1)
            .sum()
    };
    // An instant's flow and check weigh about one half-space evaluation.
    let instants = (sampling.instants as u64 - 1) * config.horizon as u64;
    let kinds = 1 + u64::from(planned_targets.is_some());
    let work = sampling.samples as u64
        * (facets(&tube_targets) + planned_targets.as_deref().map_or(0, facets) + kinds * instants);
    if work > MAX_WORK {
        return Err(VerifyError::TooMuchWork {
            work,
            max: MAX_WORK,
        });
    }

    let (s, m, h) = (sampling.samples, sampler.num_generators(), config.step);
    let (limits, u_op) = (config.input_set(), config.operating_input);
    let mut rng = ChaCha8Rng::seed_from_u64(sampling.seed);
    let around = Surroundings {
        world,
        t0: time,
        h,
        instants: sampling.instants,
    };
    let planned_tally = match (planned, &planned_targets) {
        (Some((controls, _)), Some(targets)) => {
            let mut tally = Tally::new(targets.len());
            let starts = PlannedStarts::new(m, s);
            for i in 0..s {
                check_deadline(i, 2 * s)?;
                let xi = starts.at(i, &mut rng);
                trajectory(
                    sampler.at(&xi),
                    |j| controls[j],
                    targets,
                    &around,
                    &mut tally,
                );
            }
            Some(tally)
        }
        _ => None,
    };
    let mut tube_tally = Tally::new(tube_targets.len());
    let half = s / 2;
    let enumerated = vertex_count_within(m, half / 4);
    let corners = input_corners(limits);
    for i in 0..s {
        check_deadline(s + i, 2 * s)?;
        // Which start, and which rule for the inputs: a constant corner, a random corner
        // per step, or a random du per step.
        let (xi, constant, corner_each_step) = if i < half {
            match enumerated {
                Some(count) if i < 4 * count => (vertex(m, i / 4), Some(corners[i % 4]), false),
                _ => (random_vertex(m, &mut rng), None, true),
            }
        } else {
            (uniform_coefficients(m, &mut rng), None, i % 2 == 0)
        };
        let rng = &mut rng;
        trajectory(
            sampler.at(&xi),
            |_| {
                let du = match constant {
                    Some(c) => c,
                    None if corner_each_step => random_corner(limits, rng),
                    None => random_input(limits, rng),
                };
                u_op + du
            },
            &tube_targets,
            &around,
            &mut tube_tally,
        );
    }

    let by_j = horizon_checks(planned_tally.as_ref(), &tube_tally, s);
    let wall_crossings_planned = planned_tally.as_ref().map(|t| t.crossings);
    Ok(VerifyReport {
        samples: s,
        seed: sampling.seed,
        instants: sampling.instants,
        mode: config.error_bound,
        tube_mode: tube_mode(config.error_bound),
        tube,
        by_j,
        wall_crossings: tube_tally.crossings + wall_crossings_planned.unwrap_or(0),
        wall_crossings_planned,
        wall_crossings_tube: tube_tally.crossings,
        continuations: None,
    })
}

/// Plans one step as `POST /v1/plan` does (warm start, operating point, planner) and verifies
/// the plan.
///
/// # Errors
/// As [`verify_plan`]; the sampling and the state are checked before the QP is solved.
pub fn plan_and_verify(
    req: &VerifyRequest,
    settings: QpSettings,
) -> Result<Verification, VerifyError> {
    let p = &req.plan;
    check_sampling(req.sampling)?;
    check_config(&p.config)?;
    StateSampler::new(&p.state)?;
    let plan = p.plan(settings);
    let report = verify_plan(&p.state, &p.world(), p.time, &p.config, &plan, req.sampling)?;
    Ok(Verification { plan, report })
}
