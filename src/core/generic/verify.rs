//! Monte-Carlo verification of a model's plan (`POST /v1/verify`, docs/motion-models.md,
//! "Verify"): the unicycle's check of `core::verify` for any [`Vehicle`]. States of X_k are
//! driven through the model's exact flow ([`Model::flow`]) and counted in the sets that
//! claim to contain them:
//!
//! - **planned**: under the plan's inputs u_{k+j}, against its predicted sets X_{k+j} (5.70);
//! - **tube**: under inputs drawn in U afresh at every step, against the *all-input tube*
//!   X^U_{j+1} = x̄_{j+1} + A_j (X^U_j − x̄_j) ⊕ B_j (U − ū_j) ⊕ L_j, the model linearised
//!   along u* held with the `sound` remainder over the whole of U ((5.65)–(5.66) for any
//!   model; [`all_input_tube`]).
//!
//! Between the samples, every trajectory is checked against the walls and obstacles (the
//! footprint's exact clearance when there is one) at `instants` instants per step.
//!
//! **Membership without facets.** A zonotope of five states and a hundred generators has
//! millions of facets, so the unicycle's half-space test does not carry over. Each sample
//! instead carries its coefficients: x_0 = c_0 + G_0 ξ, and by (5.70)
//! x_{j+1} − c_{j+1} = A_j G_j ζ_j + r_j, where A_j G_j are G_{j+1}'s leading columns and the
//! residual r_j is taken up by the trailing columns diag(L_j) (for the tube, B_j U's columns
//! come between, with the drawn input's coefficients). ζ_{j+1} = (ζ_j, r_j / L_j) then solves
//! G_{j+1} ζ = x_{j+1} − c_{j+1}, so ‖ζ‖_∞ ≤ 1 proves x_{j+1} ∈ X_{j+1}. When the proof
//! fails (‖ζ‖_∞ > 1, or a residual on an axis without a column), the exact LP of
//! [`Zonotope::containment_norm`] decides: the count is exact either way, and the LP runs
//! only where the bound would be broken.

use nalgebra::{DMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::planner::{linearise_widened, ModelStep};
use super::session::pose;
use super::{ModelConfig, Vehicle};
use crate::core::config::{ErrorBoundMode, FailureMode, PassiveSafety};
use crate::core::conic::SolveOutcome;
use crate::core::continuation::{flows, start_coefficients, ContinuationCheck};
use crate::core::halfspace::Polygon;
use crate::core::interval::Interval;
use crate::core::verify::{
    check_deadline, check_sampling, crosses, horizon_checks, random_vertex, uniform_coefficients,
    vertex, vertex_count_within, PlannedStarts, Sampling, VerifyError, VerifyReport, MAX_WORK,
    MEMBERSHIP_TOL,
};
use crate::core::world::World;
use crate::core::zonotope::Zonotope;

/// The most containment LPs one check may solve (each a few milliseconds at the largest
/// sets): only samples the coefficient proof cannot place need one.
pub const MAX_LPS: usize = 2_000;
/// The most work of a model's passive check, its flows weighed by `Model::FLOW_WORK`:
/// about a second (2 000 000 of the dynamic unicycle's flows, 20 000 000 of omni's).
pub const MAX_CONTINUATION_WORK: u64 = 80_000_000;
/// Relative size of a residual on an axis with no column of L_j that still counts as zero.
const RESIDUAL_TOL: f64 = 1e-12;

/// X = c + G ξ with fixed-size columns.
struct Sampler<const NX: usize> {
    center: SVector<f64, NX>,
    columns: Vec<SVector<f64, NX>>,
}

impl<const NX: usize> Sampler<NX> {
    fn new(z: &Zonotope) -> Result<Self, VerifyError> {
        if z.dim() != NX {
            return Err(VerifyError::StateDimension(z.dim()));
        }
        let finite = z.center().iter().chain(z.generators().iter());
        if !finite.into_iter().all(|x| x.is_finite()) {
            return Err(VerifyError::NonFinite("the state set"));
        }
        Ok(Self {
            center: SVector::from_column_slice(z.center().as_slice()),
            columns: (0..z.num_generators())
                .map(|i| SVector::from_column_slice(z.generators().column(i).as_slice()))
                .collect(),
        })
    }

    fn at(&self, xi: &[f64]) -> SVector<f64, NX> {
        self.columns
            .iter()
            .zip(xi)
            .fold(self.center, |x, (g, &c)| x + g * c)
    }
}

/// One set of a tube as the proof reads it: its leading columns (the previous set's moved,
/// and for the all-input tube B_j U's), and L_j's axis-aligned trailing columns.
struct Target<const NX: usize> {
    set: Zonotope,
    center: SVector<f64, NX>,
    leading: Vec<SVector<f64, NX>>,
    /// (axis, half-width) of each trailing column; `None` when they are not axis-aligned,
    /// one per axis (the LP then decides every sample).
    trailing: Option<Vec<(usize, f64)>>,
    /// The (x, y) projection, drawn when a sample is outside.
    polygon: Option<Polygon>,
}

impl<const NX: usize> Target<NX> {
    /// `leading` columns are the set's first ones, the rest are L_j's.
    fn new(set: Zonotope, leading: usize) -> Self {
        let g = set.generators();
        let column = |i: usize| SVector::<f64, NX>::from_column_slice(g.column(i).as_slice());
        let leading = leading.min(g.ncols());
        let mut seen = [false; NX];
        let trailing: Option<Vec<(usize, f64)>> = (leading..g.ncols())
            .map(|i| {
                let c = column(i);
                let axis = (0..NX).find(|&r| c[r] != 0.0)?;
                let alone = (0..NX).all(|r| r == axis || c[r] == 0.0);
                (alone && !std::mem::replace(&mut seen[axis], true)).then(|| (axis, c[axis]))
            })
            .collect();
        Self {
            center: SVector::from_column_slice(set.center().as_slice()),
            leading: (0..leading).map(column).collect(),
            trailing,
            polygon: None,
            set,
        }
    }
}

/// Counts of one kind of samples, and the LPs they needed.
struct Tally {
    counts: crate::core::verify::Tally,
    lps: usize,
}

impl Tally {
    fn new(sets: usize) -> Self {
        Self {
            counts: crate::core::verify::Tally::new(sets),
            lps: 0,
        }
    }

    /// Counts x in `target` (j): by its coefficients when they prove it, else by the LP.
    fn observe<const NX: usize>(
        &mut self,
        j: usize,
        target: &mut Target<NX>,
        x: &SVector<f64, NX>,
        proof: Option<f64>,
    ) -> Result<(), VerifyError> {
        let gauge = match proof {
            Some(g) if g <= 1.0 + MEMBERSHIP_TOL => g,
            _ => {
                self.lps += 1;
                if self.lps > MAX_LPS {
                    return Err(VerifyError::TooManyLps { max: MAX_LPS });
                }
                let p = nalgebra::DVector::from_column_slice(x.as_slice());
                target
                    .set
                    .containment_norm(&p)
                    .map_err(|e| VerifyError::Containment(e.to_string()))?
            }
        };
        let c = &mut self.counts;
        c.max_gauge[j] = c.max_gauge[j].max(gauge);
        if gauge <= 1.0 + MEMBERSHIP_TOL {
            c.inside[j] += 1;
        } else {
            if target.polygon.is_none() {
                target.polygon = Some(Polygon::projection(&target.set, [0, 1])?);
            }
            let d = target
                .polygon
                .as_ref()
                .map_or(0.0, |p| p.distance([x[0], x[1]]));
            c.excursion[j] = c.excursion[j].max(d);
        }
        Ok(())
    }
}

/// A sample's coefficients in the set it is in (`None` once the proof broke).
type Coefficients = Option<(Vec<f64>, f64)>;

/// ζ_{j+1} from ζ_j (with the drawn input's coefficients appended for the all-input tube)
/// and x_{j+1}: the module docs' proof.
fn next_coefficients<const NX: usize>(
    mut zeta: Vec<f64>,
    gauge: f64,
    next: &Target<NX>,
    x: &SVector<f64, NX>,
) -> Coefficients {
    let trailing = next.trailing.as_ref()?;
    if zeta.len() != next.leading.len() {
        return None;
    }
    let mut r = x - next.center;
    for (g, z) in next.leading.iter().zip(&zeta) {
        r -= g * *z;
    }
    let mut gauge = gauge;
    let mut taken = [false; NX];
    for &(axis, l) in trailing {
        let z = r[axis] / l;
        gauge = gauge.max(z.abs());
        zeta.push(z);
        taken[axis] = true;
    }
    let stray = (0..NX).any(|i| !taken[i] && r[i].abs() > RESIDUAL_TOL * (1.0 + x[i].abs()));
    (!stray && gauge.is_finite()).then_some((zeta, gauge))
}

/// Where the trajectories are checked between the samples.
struct Surroundings<'a> {
    world: &'a World,
    t0: f64,
    h: f64,
    instants: usize,
    /// Whether the first target is the set the samples start in.
    starts_in_first: bool,
}

/// Whether the vehicle at x (its pose) touches a wall or an obstacle at time t.
fn touches<const NX: usize>(world: &World, t: f64, x: &SVector<f64, NX>) -> bool {
    crosses(world, t, &pose(x))
}

/// Drives x_0 = X_k(ξ) through the flow under `input(j)` (an input and its coefficients in
/// U's columns, empty for the planned tube), counting x_j in `targets[j]`.
fn trajectory<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    (x0, xi): (SVector<f64, NX>, Vec<f64>),
    mut input: impl FnMut(usize) -> (SVector<f64, NU>, Vec<f64>),
    targets: &mut [Target<NX>],
    around: &Surroundings<'_>,
    tally: &mut Tally,
) -> Result<(), VerifyError> {
    // ξ are coefficients in X_k: a proof in the first target only when it is X_k.
    let gauge0 = xi.iter().fold(0.0_f64, |g, z| g.max(z.abs()));
    let mut coefficients: Coefficients = around.starts_in_first.then_some((xi, gauge0));
    let mut x = x0;
    let mut crossed = false;
    for j in 0..targets.len() {
        let proof = coefficients.as_ref().map(|(_, g)| *g);
        tally.observe(j, &mut targets[j], &x, proof)?;
        let t = around.t0 + j as f64 * around.h;
        crossed |= touches(around.world, t, &x);
        if j + 1 == targets.len() {
            break;
        }
        let (u, eta) = input(j);
        // Instant by instant, each from the last (the flow is a semigroup): short flows
        // are the cheap ones. x_{j+1} itself is the flow over h from x_j.
        let dt = around.h / around.instants as f64;
        let mut at = x;
        for i in 1..around.instants {
            if crossed {
                break;
            }
            at = model.flow(&at, &u, dt);
            crossed |= touches(around.world, t + dt * i as f64, &at);
        }
        x = model.flow(&x, &u, around.h);
        coefficients = coefficients.and_then(|(mut zeta, g)| {
            let g = eta.iter().fold(g, |g, e| g.max(e.abs()));
            zeta.extend(eta);
            next_coefficients(zeta, g, &targets[j + 1], &x)
        });
    }
    tally.counts.crossings += usize::from(crossed);
    Ok(())
}

/// The all-input tube X^U_{k+j}, j = 0..N (module docs), and for each set the number of its
/// leading columns (the previous set's moved, then B_j U's).
pub fn all_input_tube<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    state: &Zonotope,
    cfg: &ModelConfig<NX, NU>,
) -> Vec<(Zonotope, usize)> {
    let (lo, hi) = (cfg.lower, cfg.upper);
    let centre_u = (lo + hi) * 0.5;
    let half = (hi - lo) * 0.5;
    let x_k = SVector::<f64, NX>::from_column_slice(state.center().as_slice());
    let radius = state.radius();
    let start: [Interval; NX] = std::array::from_fn(|i| Interval::centered(x_k[i], radius[i]));
    let u_star = SVector::<f64, NU>::from_fn(|i, _| cfg.operating_input[i].max(lo[i]).min(hi[i]));
    let nominal = vec![u_star; cfg.horizon];
    let boxes = vec![(lo, hi); cfg.horizon];
    let lin = linearise_widened(model, cfg.step, (&x_k, &u_star), start, &nominal, &boxes);
    let mut out = vec![(state.clone(), 0)];
    let mut centre = x_k;
    let mut g = state.generators().clone();
    for (j, m) in lin.models.iter().enumerate() {
        let a = DMatrix::from_fn(NX, NX, |r, c| m.a[(r, c)]);
        let bu = DMatrix::from_fn(NX, NU, |r, i| m.b[(r, i)] * half[i]);
        let l = lin.model_error[j];
        let errors: Vec<usize> = (0..NX).filter(|&i| l[i] > 0.0).collect();
        let moved = a * &g;
        let leading = moved.ncols() + NU;
        let mut next = DMatrix::zeros(NX, leading + errors.len());
        next.columns_mut(0, moved.ncols()).copy_from(&moved);
        next.columns_mut(moved.ncols(), NU).copy_from(&bu);
        for (k, &i) in errors.iter().enumerate() {
            next[(i, leading + k)] = l[i];
        }
        centre = lin.centres[j + 1] + m.a * (centre - lin.centres[j]) + m.b * (centre_u - u_star);
        g = next;
        let z = Zonotope::new(
            nalgebra::DVector::from_column_slice(centre.as_slice()),
            g.clone(),
        )
        .expect("NX rows");
        out.push((z, leading));
    }
    out
}

/// A point of U from its coefficients η ∈ [−1, 1]^NU.
fn input_at<const NU: usize>(
    centre: &SVector<f64, NU>,
    half: &SVector<f64, NU>,
    eta: &[f64],
) -> SVector<f64, NU> {
    SVector::from_fn(|i, _| centre[i] + half[i] * eta[i])
}

/// η of a corner of U: bit i of `index` picks the upper end of input i.
fn corner(nu: usize, index: usize) -> Vec<f64> {
    (0..nu)
        .map(|i| if index >> i & 1 == 1 { 1.0 } else { -1.0 })
        .collect()
}

/// η of a random input: each coordinate at an end with probability 1/4 each, uniform
/// otherwise (as the unicycle's check draws du).
fn random_input<R: Rng + ?Sized>(nu: usize, rng: &mut R) -> Vec<f64> {
    (0..nu)
        .map(|_| match rng.random_range(0..4u8) {
            0 => -1.0,
            1 => 1.0,
            _ => rng.random_range(-1.0..=1.0),
        })
        .collect()
}

/// Verifies a model's plan `step` for the state set `state` it was made for (module docs);
/// the report is the unicycle's, its tube the all-input tube's sets (mode `sound`).
///
/// # Errors
/// As `core::verify::verify_plan`, and `TooManyLps` when more than [`MAX_LPS`] samples need
/// the LP (only a broken bound makes them).
pub fn verify_model_plan<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    (state, world, time): (&Zonotope, &World, f64),
    cfg: &ModelConfig<NX, NU>,
    step: &ModelStep<NX, NU>,
    sampling: Sampling,
) -> Result<VerifyReport, VerifyError> {
    check_sampling(sampling)?;
    let sampler = Sampler::<NX>::new(state)?;
    let planned = match (&step.plan.controls, &step.plan.predicted, step.plan.outcome) {
        (Some(c), Some(p), SolveOutcome::Optimal) if c.len() + 1 == p.len() => Some((c, p)),
        _ => None,
    };
    let tube = all_input_tube(model, state, cfg);
    // Per sample: a coefficient update per generator of every set, and the flows.
    let sizes =
        |sets: &[&Zonotope]| -> u64 { sets.iter().map(|z| z.num_generators() as u64 + 1).sum() };
    let flows = (sampling.instants as u64) * cfg.horizon as u64 * M::FLOW_WORK;
    let planned_work = planned.map_or(0, |(_, p)| sizes(&p.iter().collect::<Vec<_>>()) + flows);
    let tube_work = sizes(&tube.iter().map(|(z, _)| z).collect::<Vec<_>>()) + flows;
    let work = sampling.samples as u64 * (planned_work + tube_work) * 5;
    if work > MAX_WORK {
        return Err(VerifyError::TooMuchWork {
            work,
            max: MAX_WORK,
        });
    }
    let (s, m) = (sampling.samples, sampler.columns.len());
    let mut rng = ChaCha8Rng::seed_from_u64(sampling.seed);
    let around = Surroundings {
        world,
        t0: time,
        h: cfg.step,
        instants: sampling.instants,
        starts_in_first: planned.is_none_or(|(_, p)| p[0] == *state),
    };
    let start = |xi: Vec<f64>| (sampler.at(&xi), xi);

    let planned_tally = match planned {
        Some((controls, predicted)) => {
            let mut targets: Vec<Target<NX>> = predicted
                .iter()
                .enumerate()
                .map(|(j, z)| {
                    let leading = j
                        .checked_sub(1)
                        .map_or(0, |i| predicted[i].num_generators());
                    Target::new(z.clone(), leading)
                })
                .collect();
            let mut tally = Tally::new(targets.len());
            let starts = PlannedStarts::new(m, s);
            for i in 0..s {
                check_deadline(i, 2 * s)?;
                let xi = starts.at(i, &mut rng);
                let input = |j: usize| (controls[j], Vec::new());
                trajectory(model, start(xi), input, &mut targets, &around, &mut tally)?;
            }
            Some(tally)
        }
        None => None,
    };

    let (centre_u, half) = ((cfg.lower + cfg.upper) * 0.5, (cfg.upper - cfg.lower) * 0.5);
    let tube_sets: Vec<Zonotope> = tube.iter().map(|(z, _)| z.clone()).collect();
    let mut targets: Vec<Target<NX>> = tube.into_iter().map(|(z, l)| Target::new(z, l)).collect();
    // The all-input tube starts at X_k itself.
    let around = Surroundings {
        starts_in_first: true,
        ..around
    };
    let mut tally = Tally::new(targets.len());
    let half_s = s / 2;
    let corners = 1usize << NU;
    let enumerated = vertex_count_within(m, half_s / corners);
    for i in 0..s {
        check_deadline(s + i, 2 * s)?;
        // A start, and a rule for the inputs: a constant corner of U, a random corner at
        // every step, or a random input at every step.
        let (xi, constant, corner_each_step) = if i < half_s {
            match enumerated {
                Some(count) if i < corners * count => {
                    (vertex(m, i / corners), Some(corner(NU, i % corners)), false)
                }
                _ => (random_vertex(m, &mut rng), None, true),
            }
        } else {
            (uniform_coefficients(m, &mut rng), None, i % 2 == 0)
        };
        let rng = &mut rng;
        let input = |_: usize| {
            let eta = match &constant {
                Some(c) => c.clone(),
                None if corner_each_step => corner(NU, rng.random_range(0..corners)),
                None => random_input(NU, rng),
            };
            (input_at(&centre_u, &half, &eta), eta)
        };
        trajectory(model, start(xi), input, &mut targets, &around, &mut tally)?;
    }

    let planned_counts = planned_tally.as_ref().map(|t| &t.counts);
    let by_j = horizon_checks(planned_counts, &tally.counts, s);
    let wall_crossings_planned = planned_counts.map(|t| t.crossings);
    Ok(VerifyReport {
        samples: s,
        seed: sampling.seed,
        instants: sampling.instants,
        mode: cfg.error_bound,
        tube_mode: ErrorBoundMode::Sound,
        tube: tube_sets,
        by_j,
        wall_crossings: tally.counts.crossings + wall_crossings_planned.unwrap_or(0),
        wall_crossings_planned,
        wall_crossings_tube: tally.counts.crossings,
        continuations: None,
    })
}

/// The failures' continuations from every predicted set of a model's plan (the unicycle's
/// `core::continuation` for any [`Vehicle`]): states drawn in X_{k+j} (vertices first, then
/// uniform points) driven by the failure's input through the exact flow and checked against
/// the walls and obstacles at `instants` instants per step of h over the failure's window:
///
/// - `stuck`: u_{k+j} held over [t_{k+j}, t_{k+j+1} + T];
/// - `nominal`: u* over [t_{k+j}, t_{k+j} + T];
/// - `zero`: the zero input (the velocity models stand, the dynamic unicycle coasts);
/// - `brake`: [`Vehicle::brake_input`] at each step's start, within the acceleration limits
///   from the input before (u_{k+j−1}, or the plan's first at j = 0).
///
/// # Errors
/// `TooManyFlows` above [`MAX_CONTINUATION_WORK`] (flows weighed by `Model::FLOW_WORK`);
/// `PlanMismatch` without a plan.
#[allow(clippy::too_many_arguments)]
pub fn check_model_continuations<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    step: &ModelStep<NX, NU>,
    (world, time): (&World, f64),
    cfg: &ModelConfig<NX, NU>,
    previous_input: Option<SVector<f64, NU>>,
    passive: &PassiveSafety,
    (samples, instants, seed): (usize, usize, u64),
) -> Result<Vec<ContinuationCheck>, VerifyError> {
    let (Some(predicted), Some(controls)) = (&step.plan.predicted, &step.plan.controls) else {
        return Err(VerifyError::PlanMismatch(
            "the plan has no predicted sets".into(),
        ));
    };
    let h = cfg.step;
    let m = passive.steps(h);
    let instants = instants.max(1);
    let work = flows(passive, h, (samples, instants), predicted.len());
    let most = MAX_CONTINUATION_WORK / M::FLOW_WORK;
    if work > most {
        return Err(VerifyError::TooManyFlows { work, max: most });
    }
    let total = samples * predicted.len() * passive.failures.len();
    let mut done = 0;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(passive.failures.len());
    let dt = h / instants as f64;
    for &mode in &passive.failures {
        let mut check = ContinuationCheck {
            mode,
            trajectories: 0,
            crossings: 0,
            least_clearance: None,
            first_crossing: None,
        };
        for (j, set) in predicted.iter().enumerate() {
            let steps = match mode {
                FailureMode::Stuck if j >= controls.len() => continue,
                FailureMode::Stuck => m + 1,
                _ => m,
            };
            let before = j
                .checked_sub(1)
                .map(|i| controls[i])
                .or(previous_input)
                .unwrap_or(controls[0]);
            let sampler = Sampler::<NX>::new(set)?;
            let g = sampler.columns.len();
            let vertices = vertex_count_within(g, samples / 2).unwrap_or(0);
            let t0 = time + j as f64 * h;
            for s in 0..samples {
                let xi = start_coefficients((s, samples), (g, vertices), &mut rng);
                let mut x = sampler.at(&xi);
                check.trajectories += 1;
                done += 1;
                check_deadline(done, total)?;
                let mut crossed = false;
                let mut held = before;
                for n in 0..steps {
                    let u = match mode {
                        FailureMode::Stuck => controls[j],
                        FailureMode::Nominal => cfg.operating_input,
                        FailureMode::Zero => SVector::zeros(),
                        FailureMode::Brake => {
                            let b = model.brake_input(&x, &cfg.lower, &cfg.upper, h);
                            model.admissible(&cfg.rates.map_or(b, |r| r.reachable(&b, &held, h)))
                        }
                    };
                    held = u;
                    // Instant by instant from the step's start, each from the last (the
                    // flow is a semigroup); the window's last instant after the loop.
                    for i in 0..instants {
                        let tau = (n * instants + i) as f64 * dt;
                        crossed |= observe(&mut check, world, t0 + tau, &x, (j, tau), crossed);
                        x = model.flow(&x, &u, dt);
                    }
                }
                let tau = (steps * instants) as f64 * dt;
                observe(&mut check, world, t0 + tau, &x, (j, tau), crossed);
            }
        }
        out.push(check);
    }
    Ok(out)
}

/// Records the clearance of the vehicle at x at time t in `check`; a first touch is counted
/// unless the trajectory `crossed` already. Whether it touches.
fn observe<const NX: usize>(
    check: &mut ContinuationCheck,
    world: &World,
    t: f64,
    x: &SVector<f64, NX>,
    (j, tau): (usize, f64),
    crossed: bool,
) -> bool {
    let Some(d) = world.pose_clearance(t, &pose(x)) else {
        return false;
    };
    check.least_clearance = Some(check.least_clearance.map_or(d, |b| b.min(d)));
    if d < 0.0 && !crossed {
        check.crossings += 1;
        check.first_crossing.get_or_insert((j, tau));
    }
    d < 0.0
}
