//! Monte-Carlo check of passive safety (docs/error-bounds.md, "Passive safety"): for every
//! predicted set X_{k+j} of a plan and every failure, states drawn in X_{k+j} (its vertices
//! first, then uniform points) are driven by the failure's input through the exact unicycle
//! (4.1) and checked against the walls and obstacles, moving ones where they are, at
//! `instants` instants per step of h over the failure's window:
//!
//! - `stuck`: u_{k+j} held over [t_{k+j}, t_{k+j+1} + T] (j < N);
//! - `nominal`: u* over [t_{k+j}, t_{k+j} + T];
//! - `zero`: standing still over [t_{k+j}, t_{k+j} + T].
//!
//! It uses nothing of the planner's bounds: the exact flow [`flow`] from the drawn start,
//! and the exact clearance of the point ([`World::point_clearance`]).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::{FailureMode, PassiveSafety, PlannerConfig};
use super::planner::PlanStep;
use super::unicycle::{flow, Input};
use super::verify::{
    check_deadline, random_vertex, uniform_coefficients, vertex, vertex_count_within, StateSampler,
    VerifyError,
};
use super::world::World;

/// The most exact flows one check may evaluate (about a second of work).
pub const MAX_FLOWS: u64 = 50_000_000;

/// What one failure's continuations came to over every predicted step.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuationCheck {
    pub mode: FailureMode,
    /// Trajectories drawn (starts × predicted steps).
    pub trajectories: usize,
    /// Trajectories that touched a wall or an obstacle at some instant.
    pub crossings: usize,
    /// The least clearance (m) of any trajectory at any instant (`None` with nothing to hit).
    pub least_clearance: Option<f64>,
    /// The first crossing found: (predicted step j, seconds after t_{k+j}).
    pub first_crossing: Option<(usize, f64)>,
}

/// The exact flows a check of `passive`'s failures evaluates from `sets` predicted sets,
/// `samples` starts each, `instants` per step of h (at most ⌈T/h⌉ + 1 steps a run).
pub(crate) fn flows(
    passive: &PassiveSafety,
    h: f64,
    (samples, instants): (usize, usize),
    sets: usize,
) -> u64 {
    let m = passive.steps(h);
    (samples as u64)
        .saturating_mul(((m + 1) * instants.max(1) + 1) as u64)
        .saturating_mul(sets as u64)
        .saturating_mul(passive.failures.len() as u64)
}

/// A start's coefficients in a set of `g` generators: its `vertices` enumerated first, then
/// random vertices up to half the `samples`, then uniform points.
pub(crate) fn start_coefficients<R: rand::Rng + ?Sized>(
    (s, samples): (usize, usize),
    (g, vertices): (usize, usize),
    rng: &mut R,
) -> Vec<f64> {
    if s < vertices {
        vertex(g, s)
    } else if s < samples / 2 {
        random_vertex(g, rng)
    } else {
        uniform_coefficients(g, rng)
    }
}

/// One step of the brake failure after `last`: toward v = 0, ω = 0 within the limits.
fn brake_step(config: &PlannerConfig, last: &Input) -> Input {
    config.model.within_steering(&FailureMode::Brake.input(
        last,
        &config.operating_input,
        config.acceleration_limits.as_ref(),
        config.step,
    ))
}

/// The checks of `passive` (its failures, its T) on the plan `plan` made at time `time` in
/// `world`, with `samples` starts per predicted set and `instants` instants per step of h.
///
/// # Errors
/// A predicted set with non-finite entries, or no plan to check.
pub fn check_continuations(
    plan: &PlanStep,
    world: &World,
    config: &PlannerConfig,
    time: f64,
    passive: &PassiveSafety,
    (samples, instants, seed): (usize, usize, u64),
) -> Result<Vec<ContinuationCheck>, VerifyError> {
    let (Some(predicted), Some(controls)) = (&plan.qp.predicted, &plan.qp.controls) else {
        return Err(VerifyError::PlanMismatch(
            "the plan has no predicted sets".into(),
        ));
    };
    let h = config.step;
    let m = passive.steps(h);
    let instants = instants.max(1);
    let work = flows(passive, h, (samples, instants), predicted.len());
    if work > MAX_FLOWS {
        return Err(VerifyError::TooManyFlows {
            work,
            max: MAX_FLOWS,
        });
    }
    let total = samples * predicted.len() * passive.failures.len();
    let mut done = 0;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(passive.failures.len());
    for &mode in &passive.failures {
        let mut check = ContinuationCheck {
            mode,
            trajectories: 0,
            crossings: 0,
            least_clearance: None,
            first_crossing: None,
        };
        for (j, set) in predicted.iter().enumerate() {
            // The input of the failure's first step and how many steps of h it covers; a
            // braking actuator lowers it step by step (`FailureMode::input`) from the input
            // before step j (at j = 0 the fastest of U, which the plan's rows assumed).
            let (u, steps) = match mode {
                FailureMode::Stuck => match controls.get(j) {
                    Some(u) => (*u, m + 1),
                    None => continue,
                },
                FailureMode::Nominal => (config.operating_input, m),
                FailureMode::Zero => (Input::zeros(), m),
                FailureMode::Brake => {
                    let last = match j.checked_sub(1) {
                        Some(i) => controls[i],
                        None => {
                            let (u, b) = (config.operating_input, config.input_set());
                            let (slow, fast) = (u[0] + b.lo[0], u[0] + b.hi[0]);
                            let v = if slow.abs() > fast.abs() { slow } else { fast };
                            Input::new(v, u[1])
                        }
                    };
                    (brake_step(config, &last), m)
                }
            };
            let sampler = StateSampler::new(set)?;
            let g = sampler.num_generators();
            let vertices = vertex_count_within(g, samples / 2).unwrap_or(0);
            let t0 = time + j as f64 * h;
            for s in 0..samples {
                let xi = start_coefficients((s, samples), (g, vertices), &mut rng);
                let x0 = sampler.at(&xi);
                check.trajectories += 1;
                done += 1;
                check_deadline(done, total)?;
                let mut crossed = false;
                let (mut start, mut held) = (x0, u);
                for i in 0..=steps * instants {
                    if i > 0 && i % instants == 0 && mode == FailureMode::Brake {
                        // A new step of h: the brake lowers the input again.
                        start = flow(&start, &held, h);
                        held = brake_step(config, &held);
                    }
                    let tau = i as f64 * h / instants as f64;
                    let within = if mode == FailureMode::Brake {
                        tau - (i / instants) as f64 * h
                    } else {
                        tau
                    };
                    let x = if mode == FailureMode::Brake {
                        flow(&start, &held, within)
                    } else {
                        flow(&x0, &u, tau)
                    };
                    let d = world.pose_clearance(t0 + tau, &x);
                    if let Some(d) = d {
                        check.least_clearance = Some(check.least_clearance.map_or(d, |b| b.min(d)));
                        if d < 0.0 && !crossed {
                            crossed = true;
                            check.crossings += 1;
                            check.first_crossing.get_or_insert((j, tau));
                        }
                    }
                }
            }
        }
        out.push(check);
    }
    Ok(out)
}
