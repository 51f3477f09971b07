//! Monte-Carlo soundness of the `tight` error-bound mode (docs/error-bounds.md) against the exact
//! unicycle `unicycle::flow`, in the scenarios `default`, `wall-0.15` and
//! `horizon6-wall-0.15`, each run once through the service in `tight` mode.
//!
//! 1. Starts in X_k (vertices first) driven by the planned inputs stay in every predicted
//!    X_{k+j} at the named steps 0, 1, 5, 10, 15, 20 and the last.
//! 2. Random inputs inside the accepted boxes U_j keep the states inside the tube
//!    G_{j+1} = [A_j G_j, B_j diag(box half-widths), G_{L_j}] built from the accepted
//!    iterate's linearisation (every `tight` step).
//! 3. The one-step remainder |φ − (A_j x + B_j u + e_j)| never exceeds L_j over
//!    Θ_j × U_j (every `tight` step, every j), and the largest ratio is close to 1.
//! 4. Negative control: with L halved the same check finds samples outside.
//!
//! What each `tight` step was accepted under (the accepted iterate's nominal plan ū, boxes
//! U_j, models and L_j, and every iterate of the schedule) is read from the planner's own
//! record, `PlanStep::tight`; the sessions' plans are checked to be the accepted iterates'.
//!
//! Samples are vertices first, then uniform ξ ∈ [−1, 1]^m; inputs are box corners, then
//! random points of the box with each coordinate at an endpoint with probability 1/4
//! each. All randomness is a seeded ChaCha8.

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use zonoplan::core::config::Walls;
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::interval::Interval;
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::planner::{IterateKind, PlanRule, Planner, TightIterate, TightTrace};
use zonoplan::core::session::{AppliedRule, SessionOutcome, SessionSpec, SessionStep};
use zonoplan::core::tight::{
    self, Linearisation, FIRST_SCHEDULE, GUESS_QPS, REFINE_SCHEDULE, WARM_SCHEDULE,
};
use zonoplan::core::unicycle::{flow, Input, State};
use zonoplan::core::zonotope::Zonotope;

use crate::support::certify::{verdict, PlannedTube, PreparedSet, TubeReport, CERT_SLACK};
use crate::support::requests::{scenario_request, serve_session};
use crate::support::sample::{
    all_vertices, biased, corner, model_step, random_in_box, state_of, uniform_coefficients,
    Sampler,
};

const SCENARIOS: [&str; 3] = ["default", "wall-0.15", "horizon6-wall-0.15"];
/// Starts per named step in test 1 (vertices included).
const TUBE_STARTS: usize = 2_000;
/// Trajectories per `tight` step in test 2 (vertex × corner trajectories included).
const BOX_TRAJECTORIES: usize = 2_000;
/// Random (θ, v, ω) per (step, j) in tests 3 and 4, besides the 8 corners.
const REMAINDER_SAMPLES: usize = 2_000;
/// Random starts per step that are also checked with the exact LP (besides vertices).
const LP_CROSS_CHECKS: usize = 100;

// ---------------------------------------------------------------------------------------
// Runs, and what the planner recorded of its trust-region iterations
// ---------------------------------------------------------------------------------------

struct Run {
    name: &'static str,
    spec: SessionSpec,
    steps: Vec<SessionStep>,
    outcome: SessionOutcome,
    /// Largest |Δu| between the session's plans and a fresh `Planner` re-planning each step
    /// from the same warm start.
    fresh_planner_diff: f64,
}

/// The planner's record of a step's trust-region iterations (every step of a `tight`
/// session has one).
fn trace(step: &SessionStep) -> &TightTrace {
    step.plan
        .tight
        .as_ref()
        .expect("a tight step records its iterates")
}

/// The accepted iterate of a step whose plan is a `tight` plan (`None` otherwise).
fn accepted(step: &SessionStep) -> Option<&TightIterate> {
    match step.plan.rule {
        PlanRule::Tight => Some(trace(step).accepted().expect("a tight plan was accepted")),
        _ => None,
    }
}

/// What an iterate was, for comparing sequences: (trust-region fraction or guess box
/// fraction, is a guess).
fn label(it: &TightIterate) -> (f64, bool) {
    match it.kind {
        IterateKind::TrustRegion(f) => (f, false),
        IterateKind::Guess { box_fraction, .. } => (box_fraction, true),
    }
}

/// Checks the order of a step's iterates (docs/error-bounds.md, "One control step"):
/// without a warm start the first-step schedule; then, with a warm start or a certified
/// plan, 1..=GUESS_QPS guesses in the trust region GUESS_BOX_FRACTION, only the last one
/// possibly certified; after a certified guess each refinement fraction as a guess,
/// followed by its trust-region iterate when the guess was not certified, until the
/// accepted plan is settled; after none, with a warm start, the warm schedule.
fn check_sequence(rec: &TightTrace, warm: bool, at: &str) {
    let its = &rec.iterates;
    let mut pos = 0;
    let take = |pos: &mut usize, want: (f64, bool)| {
        let it = its
            .get(*pos)
            .unwrap_or_else(|| panic!("{at}: no iterate {want:?}"));
        assert_eq!(label(it), want, "{at}: iterate {pos}");
        *pos += 1;
        it.certified
    };
    let mut certified = false;
    if !warm {
        for &f in &FIRST_SCHEDULE {
            certified |= take(&mut pos, (f, false));
        }
    }
    if warm || certified {
        let search = (tight::GUESS_BOX_FRACTION, true);
        let mut covered = take(&mut pos, search);
        let mut guesses = 1;
        while !covered && its.get(pos).map(label) == Some(search) {
            covered = take(&mut pos, search);
            guesses += 1;
        }
        assert!(guesses <= GUESS_QPS, "{at}: {guesses} guesses");
        if covered {
            // Each stage runs until an accepted plan is settled.
            for &f in &REFINE_SCHEDULE {
                if rec.iterates[..pos]
                    .iter()
                    .rev()
                    .find(|it| it.certified)
                    .is_some_and(|it| it.settled)
                {
                    break;
                }
                if !take(&mut pos, (f, true)) {
                    take(&mut pos, (f, false));
                }
            }
        } else if warm {
            for &f in &WARM_SCHEDULE {
                take(&mut pos, (f, false));
            }
        }
    }
    assert_eq!(pos, its.len(), "{at}: iterates left over");
}

/// The least room the walls leave a set: bound less the set's support, over the walls set.
fn wall_room(walls: &Walls, set: &Zonotope) -> f64 {
    let c = set.center();
    let radius = |axis: usize| {
        set.generators()
            .row(axis)
            .iter()
            .map(|g| g.abs())
            .sum::<f64>()
    };
    [
        walls.x_max.map(|b| b - (c[0] + radius(0))),
        walls.x_min.map(|b| (c[0] - radius(0)) - b),
        walls.y_max.map(|b| b - (c[1] + radius(1))),
        walls.y_min.map(|b| (c[1] - radius(1)) - b),
    ]
    .into_iter()
    .flatten()
    .fold(f64::INFINITY, f64::min)
}

/// Checks that each step's record is the plan it reports (the accepted iterate is the last
/// certified one, its fraction and L are the plan's, the trust-region fractions are the
/// ones the warm start and the guesses call for, each iterate's boxes and linearisation are
/// `tight::boxes`/`tight::hull_boxes` and `tight::linearise` of its nominal, and a
/// certified guess covers the sound bound over its boxes), and that a fresh `Planner` given
/// the same warm start plans the same; returns the largest |Δu| of the latter.
fn check_records(name: &str, spec: &SessionSpec, steps: &[SessionStep]) -> f64 {
    let cfg = &spec.config;
    let u_op = cfg.operating_input;
    let mut warm: Option<Vec<Input>> = None;
    let mut fresh_diff = 0.0f64;
    let mut settled_steps = 0;
    for step in steps {
        let plan = &step.plan;
        let rec = trace(step);
        let at = format!("{name} k={}", step.k);
        check_sequence(rec, warm.is_some(), &at);
        let last_certified = rec.iterates.iter().rposition(|i| i.certified);
        assert_eq!(rec.accepted, last_certified, "{at}");
        let x_k = state_of(step.state.center());
        let theta_radius: f64 = step.state.generators().row(2).iter().map(|g| g.abs()).sum();
        for it in &rec.iterates {
            if let IterateKind::TrustRegion(f) = it.kind {
                let abs_boxes = tight::boxes(&it.nominal, &u_op, &cfg.input_set(), f);
                assert_eq!(it.abs_boxes, abs_boxes, "{at}");
            }
            let mut lin = tight::linearise(
                &x_k,
                theta_radius,
                &plan.x_op,
                &u_op,
                &it.nominal,
                &it.abs_boxes,
                cfg.step,
            );
            if let IterateKind::Guess { needed, .. } = &it.kind {
                assert_eq!(
                    *needed, lin.model_error,
                    "{at}: the bound a guess must cover"
                );
                if it.certified {
                    assert!(tight::covers(&it.linearisation.model_error, needed), "{at}");
                }
                lin.model_error.clone_from(&it.linearisation.model_error);
            }
            assert_eq!(it.linearisation, lin, "{at}");
        }
        match (rec.accepted(), plan.rule) {
            (Some(a), PlanRule::Tight) => {
                assert_eq!(plan.trust_region, a.fraction(), "{at}");
                assert_eq!(plan.qp_solves as usize, rec.iterates.len());
                assert_eq!(plan.qp.outcome, SolveOutcome::Optimal);
                if let IterateKind::Guess { .. } = a.kind {
                    let controls = plan.qp.controls.as_ref().expect("a plan");
                    assert_eq!(a.abs_boxes, tight::hull_boxes(&a.nominal, controls), "{at}");
                }
                // A settled plan (refinement stopped) leaves every wall more than
                // ACTIVE_TOL of room at j ≥ 1, measured here on its own predicted sets.
                if a.settled {
                    settled_steps += 1;
                    let margin = QpSettings::default().wall_margin;
                    let sets = plan.qp.predicted.as_ref().expect("a plan");
                    for set in &sets[1..] {
                        let room = wall_room(&spec.walls, set) - margin;
                        assert!(
                            room > tight::ACTIVE_TOL,
                            "{at}: settled with {room:e} m of room"
                        );
                    }
                }
                // The plan's L_j are the accepted iterate's half-widths.
                assert_eq!(
                    plan.qp.model_error, a.linearisation.model_error,
                    "{at}: L differs from the record"
                );
            }
            (None, PlanRule::SoundFallback | PlanRule::None) => {
                assert_eq!(plan.qp_solves as usize, rec.iterates.len() + 1);
            }
            (a, rule) => panic!(
                "{at}: record accepted {:?}, plan rule {rule:?}",
                a.map(|a| &a.kind)
            ),
        }
        // The route a client of POST /v1/plan takes: a fresh planner given the warm start.
        // Its solver equilibrates on this step's first problem, not on the session's, so
        // it agrees to solver accuracy rather than bit for bit.
        let mut fresh = Planner::new(
            cfg.clone(),
            spec.reference,
            spec.walls,
            QpSettings::default(),
        );
        fresh.set_warm_start(warm.clone());
        let again = fresh.plan(&step.state, &plan.x_op);
        assert_eq!(
            (again.rule, again.trust_region),
            (plan.rule, plan.trust_region)
        );
        if let (Some(a), Some(b)) = (&again.qp.controls, &plan.qp.controls) {
            for (a, b) in a.iter().zip(b) {
                fresh_diff = fresh_diff.max((a - b).amax());
            }
        }
        warm = match (step.applied, &plan.qp.controls) {
            (AppliedRule::Plan, Some(c)) => Some(tight::shift_plan(c)),
            _ => None,
        };
    }
    assert!(
        settled_steps > 0,
        "{name}: no settled step, so that check never ran"
    );
    fresh_diff
}

fn run_scenario(name: &'static str) -> Run {
    let req = scenario_request(name, Some("tight"), None);
    let (steps, outcome) = serve_session(&req);
    let fresh_planner_diff = check_records(name, &req.spec, &steps);
    Run {
        name,
        spec: req.spec,
        steps,
        outcome,
        fresh_planner_diff,
    }
}

/// The three closed loops, run (and their records checked) once per test binary.
fn runs() -> &'static [Run] {
    static RUNS: std::sync::OnceLock<Vec<Run>> = std::sync::OnceLock::new();
    RUNS.get_or_init(|| {
        let started = Instant::now();
        let runs: Vec<Run> = SCENARIOS.iter().map(|&s| run_scenario(s)).collect();
        for run in &runs {
            let m = &run.outcome.metrics;
            let tight_steps = run.steps.iter().filter_map(accepted).count();
            let mut fractions: Vec<(Option<f64>, usize, usize)> = Vec::new();
            for step in &run.steps {
                let rec = trace(step);
                let (Some(a), Some(i)) = (accepted(step), rec.accepted) else {
                    continue;
                };
                match fractions
                    .iter_mut()
                    .find(|(f, it, _)| *f == a.fraction() && *it == i + 1)
                {
                    Some((_, _, n)) => *n += 1,
                    None => fractions.push((a.fraction(), i + 1, 1)),
                }
            }
            let iterates = run
                .steps
                .iter()
                .map(|s| trace(s).iterates.len())
                .sum::<usize>();
            let certified = run
                .steps
                .iter()
                .flat_map(|s| &trace(s).iterates)
                .filter(|i| i.certified)
                .count();
            println!(
                "[run] {:>18}: K = {}, tight plans {tight_steps}, infeasible {}, e_p {:.5}, \
                 certified iterates {certified} of {iterates}, QPs/step {:.3}, accepted \
                 (f or None for a guess, iterate, steps): {fractions:?}; every record is \
                 the plan; a fresh Planner with the warm start agrees to max |Δu| = {:.1e}",
                run.name,
                m.steps,
                m.infeasible_steps,
                m.min_position_error,
                m.qp_solves as f64 / m.steps as f64,
                run.fresh_planner_diff,
            );
            assert!(run.fresh_planner_diff <= 1e-6);
        }
        println!(
            "[run] 3 sessions run and checked in {:.2} s",
            started.elapsed().as_secs_f64()
        );
        runs
    })
}

/// 0, 1, 5, 10, 15, 20 and the last step.
fn named_steps(k_total: usize) -> Vec<usize> {
    let mut ks: Vec<usize> = [0, 1, 5, 10, 15, 20, k_total.saturating_sub(1)]
        .into_iter()
        .filter(|&k| k < k_total)
        .collect();
    ks.dedup();
    ks
}

/// The known columns of a tube set are X_k's and the inputs'; the rest are L columns,
/// which must be axis-aligned for the certificate.
fn prepared(set: Zonotope, is_l: impl Fn(usize) -> bool) -> PreparedSet {
    let p = PreparedSet::new(set, is_l);
    assert!(p.certifiable, "an L column is not axis-aligned");
    p
}

// ---------------------------------------------------------------------------------------
// Test 1: the planned inputs keep exact trajectories in the predicted sets
// ---------------------------------------------------------------------------------------

fn planned_tube_check(run: &Run, rng: &mut ChaCha8Rng) -> TubeReport {
    let h = run.spec.config.step;
    let mut rep = TubeReport::default();
    for k in named_steps(run.steps.len()) {
        let step = &run.steps[k];
        let qp = &step.plan.qp;
        assert_eq!(
            qp.outcome,
            SolveOutcome::Optimal,
            "{} k={k}: no plan ({:?})",
            run.name,
            step.plan.rule
        );
        let (Some(controls), Some(predicted)) = (&qp.controls, &qp.predicted) else {
            panic!("{} k={k}: optimal without a plan", run.name);
        };
        let m0 = step.state.num_generators();
        let tube = PlannedTube {
            label: format!("{} k={k}", run.name),
            state: &step.state,
            controls,
            sets: predicted
                .iter()
                .map(|z| prepared(z.clone(), |i| i >= m0))
                .collect(),
            h,
        };
        let mut starts = all_vertices(m0);
        let n_vertices = starts.len();
        starts.extend((n_vertices..TUBE_STARTS).map(|_| uniform_coefficients(m0, rng)));
        tube.check(&mut rep, &starts, n_vertices + LP_CROSS_CHECKS, true);
    }
    rep
}

#[test]
fn tight_planned_tube_contains_exact_trajectories() {
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(0x7197_0001);
    let mut total = TubeReport::default();
    for run in runs() {
        assert!(run.outcome.completed);
        assert_eq!(
            run.outcome.metrics.infeasible_steps, 0,
            "{}: infeasible steps",
            run.name
        );
        let named = named_steps(run.steps.len());
        let rules: Vec<&str> = named
            .iter()
            .map(|&k| run.steps[k].plan.rule.as_str())
            .collect();
        let rep = planned_tube_check(run, &mut rng);
        println!(
            "[tight tube] {:>18}: steps {named:?} (rules {rules:?}), j = 0..{}: {}",
            run.name,
            run.spec.config.horizon,
            rep.summary()
        );
        assert_eq!(rep.steps, named.len());
        assert_eq!(rep.trajectories, TUBE_STARTS * named.len());
        rep.assert_all_inside(&format!("{}: the predicted sets", run.name));
        total.absorb(&rep);
    }
    total.assert_all_inside("all presets");
    println!(
        "[tight tube] {}, 100 % inside ({:.2} s)",
        total.summary(),
        started.elapsed().as_secs_f64()
    );
}

// ---------------------------------------------------------------------------------------
// Test 2: random inputs in the accepted boxes keep states in the box tube
// ---------------------------------------------------------------------------------------

/// The tube of the accepted iterate for every input in the boxes:
/// c_{j+1} = A_j c_j + B_j ū^c_j + e_j (ū^c the box centres),
/// G_{j+1} = [A_j G_j, B_j diag(box half-widths), diag(ℓ_x, ℓ_y)].
/// Columns of G_j: X_k's m0, then per i < j two input columns and two L columns.
fn box_tube(state: &Zonotope, a: &TightIterate, x_op: &State, u_op: &Input) -> Vec<PreparedSet> {
    let lin = &a.linearisation;
    let n = lin.models.len();
    let m0 = state.num_generators();
    let mut c = state_of(state.center());
    let mut g = state.generators().clone();
    let mut out = Vec::with_capacity(n + 1);
    let is_l = move |i: usize| i >= m0 && (i - m0) % 4 >= 2;
    out.push(prepared(
        Zonotope::new(state.center().clone(), g.clone()).unwrap(),
        is_l,
    ));
    for j in 0..n {
        let m = &lin.models[j];
        let (lo, hi) = a.abs_boxes[j];
        let uc = 0.5 * (lo + hi);
        let hw = 0.5 * (hi - lo);
        c = model_step(m, x_op, u_op, &c, &uc);
        let am = nalgebra::DMatrix::from_column_slice(3, 3, m.a.as_slice());
        let ag = &am * &g;
        let cols = ag.ncols();
        let mut next = nalgebra::DMatrix::zeros(3, cols + 4);
        next.columns_mut(0, cols).copy_from(&ag);
        for i in 0..3 {
            next[(i, cols)] = m.b[(i, 0)] * hw[0];
            next[(i, cols + 1)] = m.b[(i, 1)] * hw[1];
        }
        let l = lin.model_error[j];
        next[(0, cols + 2)] = l[0];
        next[(1, cols + 3)] = l[1];
        g = next;
        out.push(prepared(
            Zonotope::new(
                nalgebra::DVector::from_column_slice(c.as_slice()),
                g.clone(),
            )
            .unwrap(),
            is_l,
        ));
    }
    out
}

#[test]
fn tight_box_inputs_keep_states_in_the_tube() {
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(0x7197_0002);
    let mut totals = TubeReport::default();
    for run in runs() {
        let cfg = &run.spec.config;
        let (h, u_op) = (cfg.step, cfg.operating_input);
        let mut rep = TubeReport::default();
        let mut skipped = Vec::new();
        let named = named_steps(run.steps.len());
        for step in &run.steps {
            let Some(a) = accepted(step) else {
                skipped.push(step.k);
                continue;
            };
            rep.begin_step();
            let qp = &step.plan.qp;
            let controls = qp.controls.as_ref().expect("accepted plans have inputs");
            // Acceptance: the plan's inputs lie in the boxes its bounds were computed for,
            // and the nominal it was linearised about is the box's expansion point.
            for (j, (u, b)) in controls.iter().zip(&a.abs_boxes).enumerate() {
                for i in 0..2 {
                    assert!(
                        b.0[i] <= u[i] && u[i] <= b.1[i],
                        "{} k={} j={j}: input {u:?} outside its box {b:?}",
                        run.name,
                        step.k
                    );
                    assert!(b.0[i] <= a.nominal[j][i] && a.nominal[j][i] <= b.1[i]);
                }
            }
            let tube = box_tube(&step.state, a, &step.plan.x_op, &u_op);
            // The predicted sets of the plan lie in the box tube (same L, fewer inputs):
            // their centres are points of it.
            for (j, (p, z)) in tube
                .iter()
                .zip(qp.predicted.as_ref().expect("accepted plans have sets"))
                .enumerate()
            {
                let c = state_of(z.center());
                for i in 0..3 {
                    assert!(
                        p.lower[i] - CERT_SLACK <= c[i] && c[i] <= p.upper[i] + CERT_SLACK,
                        "{} k={} j={j}: plan centre outside the box tube's hull",
                        run.name,
                        step.k
                    );
                }
            }
            let m0 = step.state.num_generators();
            let sampler = Sampler::new(&step.state);
            let vertices = all_vertices(m0);
            for t in 0..BOX_TRAJECTORIES {
                rep.begin_trajectory();
                // Vertex starts with constant corner inputs first, then random.
                let (xi0, corner_ix) = if t < 4 * vertices.len() {
                    (vertices[t / 4].clone(), Some(t % 4))
                } else {
                    (uniform_coefficients(m0, &mut rng), None)
                };
                let mut known = xi0.clone();
                let mut x = sampler.at(&xi0);
                for (j, p) in tube.iter().enumerate() {
                    let v = verdict(p, &x, &known, true);
                    let at = || {
                        format!(
                            "{} k={} j={j} ξ0={xi0:?} x_j={:?} centre={:?}",
                            run.name,
                            step.k,
                            x.as_slice(),
                            p.center.as_slice()
                        )
                    };
                    if named.contains(&step.k) && t < 4 * vertices.len() + LP_CROSS_CHECKS {
                        rep.cross_check(p, &x, v, at);
                    }
                    rep.record(v, at);
                    if j < a.abs_boxes.len() {
                        let b = &a.abs_boxes[j];
                        let u = match corner_ix {
                            Some(c) => corner(b, c),
                            None => random_in_box(b, &mut rng),
                        };
                        let (uc, hw) = (0.5 * (b.0 + b.1), 0.5 * (b.1 - b.0));
                        for i in 0..2 {
                            known.push(if hw[i] > 0.0 {
                                (u[i] - uc[i]) / hw[i]
                            } else {
                                0.0
                            });
                        }
                        x = flow(&x, &u, h);
                    }
                }
            }
        }
        println!(
            "[tight box tube] {:>18}: not tight: {skipped:?}; {}",
            run.name,
            rep.summary()
        );
        // Every step of the three sessions is a tight plan (measured: no sound fallback), so
        // every step is checked, each with all BOX_TRAJECTORIES trajectories.
        assert_eq!(
            skipped,
            Vec::<usize>::new(),
            "{}: steps not tight",
            run.name
        );
        assert_eq!(rep.steps, run.steps.len());
        assert!(
            rep.per_step.iter().all(|&n| n == BOX_TRAJECTORIES),
            "{}: trajectories per step {:?}",
            run.name,
            rep.per_step
        );
        rep.assert_all_inside(&format!("{}: the box tube", run.name));
        totals.absorb(&rep);
    }
    totals.assert_all_inside("all presets");
    println!(
        "[tight box tube] {}, 100 % inside ({:.2} s)",
        totals.summary(),
        started.elapsed().as_secs_f64()
    );
}

// ---------------------------------------------------------------------------------------
// Tests 3 and 4: the one-step remainder against L_j
// ---------------------------------------------------------------------------------------

#[derive(Debug, Default)]
struct RemainderReport {
    samples: usize,
    /// Samples with |r_x| > s·ℓ_x or |r_y| > s·ℓ_y (s = the scale of L checked).
    outside: usize,
    max_ratio: f64,
    max_ratio_x: f64,
    max_ratio_y: f64,
    max_theta: f64,
    worst: String,
    /// Per fraction f (`None`: a guess): max ratio.
    by_fraction: Vec<(Option<f64>, f64)>,
}

/// Which linearisations the remainder check samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    /// The accepted iterate of every `tight` step (the bounds the plans rely on).
    Accepted,
    /// Every certified guess (accepted or refined afterwards), against the guessed L.
    Guesses,
    /// Every iterate of every step, certified or not (f up to 1: boxes up to U), against
    /// the sound bound over its boxes (a guess's `needed`).
    All,
}

/// A linearisation to sample: its fraction f (`None`: a guess), boxes U_j, model, and the
/// L_j to compare with.
type Chosen<'a> = (
    Option<f64>,
    &'a [(Input, Input)],
    &'a Linearisation,
    &'a [State],
);

/// What the remainder check samples of an iterate, against the L its QP was given.
fn given(it: &TightIterate) -> Chosen<'_> {
    let lin = &it.linearisation;
    (it.fraction(), &it.abs_boxes, lin, &lin.model_error)
}

/// The same, against the sound bound over its boxes.
fn sound(it: &TightIterate) -> Chosen<'_> {
    let lin = &it.linearisation;
    match &it.kind {
        IterateKind::Guess { needed, .. } => (None, &it.abs_boxes, lin, needed),
        IterateKind::TrustRegion(_) => given(it),
    }
}

/// Samples (θ, v, ω) ∈ Θ_j × U_j (the 8 corners first) for every j < N of the chosen
/// linearisations and compares φ with the affine model; `scale` multiplies L (1 for the
/// check, ½ for the negative control).
fn remainder_check(run: &Run, which: Which, scale: f64, rng: &mut ChaCha8Rng) -> RemainderReport {
    let cfg = &run.spec.config;
    let (h, u_op) = (cfg.step, cfg.operating_input);
    let mut rep = RemainderReport::default();
    for step in &run.steps {
        let iterates = &trace(step).iterates;
        let chosen: Vec<Chosen<'_>> = match which {
            Which::Accepted => accepted(step).into_iter().map(given).collect(),
            Which::Guesses => iterates
                .iter()
                .filter(|it| it.certified && it.fraction().is_none())
                .map(given)
                .collect(),
            Which::All => iterates.iter().map(sound).collect(),
        };
        let x_op = step.plan.x_op;
        for (fraction, boxes, lin, bound) in chosen {
            let mut iterate_max = 0.0f64;
            for j in 0..lin.models.len() {
                let m = &lin.models[j];
                let l = bound[j];
                let th: Interval = lin.theta(j);
                let b = boxes[j];
                let mut eval = |theta: f64, u: Input, rep: &mut RemainderReport| {
                    // x and y do not enter the remainder; take x*'s.
                    let x = State::new(x_op[0], x_op[1], theta);
                    let r = flow(&x, &u, h) - model_step(m, &x_op, &u_op, &x, &u);
                    rep.samples += 1;
                    let (rx, ry) = (r[0].abs() / l[0], r[1].abs() / l[1]);
                    if r[0].abs() > scale * l[0] || r[1].abs() > scale * l[1] {
                        rep.outside += 1;
                    }
                    rep.max_ratio_x = rep.max_ratio_x.max(rx);
                    rep.max_ratio_y = rep.max_ratio_y.max(ry);
                    rep.max_theta = rep.max_theta.max(r[2].abs());
                    iterate_max = iterate_max.max(rx.max(ry));
                    if rx.max(ry) > rep.max_ratio {
                        rep.max_ratio = rx.max(ry);
                        rep.worst = format!(
                            "{} k={} j={j} f={fraction:?} θ={theta} u={:?} Θ=[{}, {}] U=[{:?}, \
                             {:?}] r={:?} L={:?}",
                            run.name,
                            step.k,
                            u.as_slice(),
                            th.lo,
                            th.hi,
                            b.0.as_slice(),
                            b.1.as_slice(),
                            r.as_slice(),
                            l.as_slice()
                        );
                    }
                };
                for t in [th.lo, th.hi] {
                    for cix in 0..4 {
                        eval(t, corner(&b, cix), &mut rep);
                    }
                }
                for _ in 0..REMAINDER_SAMPLES {
                    let t = biased(th.lo, th.hi, rng);
                    let u = random_in_box(&b, rng);
                    eval(t, u, &mut rep);
                }
            }
            match rep.by_fraction.iter_mut().find(|(f, _)| *f == fraction) {
                Some((_, r)) => *r = r.max(iterate_max),
                None => rep.by_fraction.push((fraction, iterate_max)),
            }
        }
    }
    rep
}

#[test]
fn tight_remainder_never_exceeds_l() {
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(0x7197_0003);
    for which in [Which::Accepted, Which::Guesses, Which::All] {
        let (mut total, mut overall, mut worst) = (0, 0.0f64, String::new());
        for run in runs() {
            let rep = remainder_check(run, which, 1.0, &mut rng);
            println!(
                "[tight remainder, {which:?}] {:>18}: {} samples, outside L {}, max |r|/L = \
                 {:.6} (x {:.6}, y {:.6}; by f: {:?}), max |r_θ| = {:.1e}",
                run.name,
                rep.samples,
                rep.outside,
                rep.max_ratio,
                rep.max_ratio_x,
                rep.max_ratio_y,
                rep.by_fraction
                    .iter()
                    .map(|(f, r)| (*f, (r * 1e6).round() / 1e6))
                    .collect::<Vec<_>>(),
                rep.max_theta
            );
            println!("    worst sample: {}", rep.worst);
            assert!(rep.samples > 0);
            assert!(
                rep.outside == 0 && rep.max_ratio <= 1.0,
                "{} ({which:?}): {} samples exceed L; worst ratio {} at {}",
                run.name,
                rep.outside,
                rep.max_ratio,
                rep.worst
            );
            // θ is linear in both φ and the model: rounding only.
            assert!(rep.max_theta <= 1e-12, "θ remainder {}", rep.max_theta);
            total += rep.samples;
            if rep.max_ratio > overall {
                overall = rep.max_ratio;
                worst = rep.worst;
            }
        }
        println!(
            "[tight remainder, {which:?}] {total} samples, none outside L; largest |r|/L = \
             {overall:.6}"
        );
        println!("    at {worst}");
        if which == Which::Accepted {
            assert!(
                overall > 0.9,
                "the bound should be nearly attained (max ratio {overall})"
            );
        }
    }
    println!(
        "[tight remainder] done in {:.2} s",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn halved_l_is_exceeded() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x7197_0004);
    for which in [Which::Accepted, Which::Guesses, Which::All] {
        let mut total = (0, 0);
        for run in runs() {
            let rep = remainder_check(run, which, 0.5, &mut rng);
            println!(
                "[negative control: L/2, {which:?}] {:>18}: {} of {} samples ({:.2} %) outside \
                 L/2, max |r|/(L/2) = {:.4}",
                run.name,
                rep.outside,
                rep.samples,
                100.0 * rep.outside as f64 / rep.samples as f64,
                2.0 * rep.max_ratio
            );
            assert!(
                rep.outside > 0,
                "{} ({which:?}): the check must find samples outside L/2",
                run.name
            );
            total.0 += rep.outside;
            total.1 += rep.samples;
        }
        println!(
            "[negative control: L/2, {which:?}] {} of {} samples outside: the check bites",
            total.0, total.1
        );
    }
}
