//! Monte-Carlo soundness of the `tight` error-bound mode (TIGHT.md) against the exact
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
//! The accepted iterate's nominal plan ū (the one its QP was linearised about) is not part
//! of `PlanStep`, so it is reconstructed by replaying the trust-region loop of
//! `Planner::plan_tight` with the public pieces (`tight::boxes`, `tight::linearise`,
//! `Mpc::solve`) on one `Mpc` per run. Clarabel keeps the equilibration of its first
//! problem across data updates, so the replay solves the same problems in the same order
//! as the session (step 0 at f = 1 first) and is checked to reproduce the session's
//! controls, trust-region fraction and L exactly.
//!
//! Samples are vertices first, then uniform ξ ∈ [−1, 1]^m; inputs are box corners, then
//! random points of the box with each coordinate at an endpoint with probability 1/4
//! each. All randomness is a seeded ChaCha8.

use std::ops::ControlFlow;
use std::sync::OnceLock;
use std::time::Instant;

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::api::json::{ConfigJson, SessionRequestJson};
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::interval::Interval;
use zonoplan::core::mpc::{Mpc, QpResult, QpSettings, StepData, StepModel};
use zonoplan::core::planner::{PlanRule, Planner};
use zonoplan::core::session::{AppliedRule, SessionOutcome, SessionSpec, SessionStep};
use zonoplan::core::tight::{self, Linearisation, FIRST_SCHEDULE, WARM_SCHEDULE};
use zonoplan::core::unicycle::{flow, Input, State};
use zonoplan::core::zonotope::Zonotope;
use zonoplan::service::request::SessionRequest;
use zonoplan::service::PlannerService;

const SCENARIOS: [&str; 3] = ["default", "wall-0.15", "horizon6-wall-0.15"];
/// Starts per named step in test 1 (vertices included).
const TUBE_STARTS: usize = 2_000;
/// Trajectories per `tight` step in test 2 (vertex × corner trajectories included).
const BOX_TRAJECTORIES: usize = 2_000;
/// Random (θ, v, ω) per (step, j) in tests 3 and 4, besides the 8 corners.
const REMAINDER_SAMPLES: usize = 2_000;
/// Relative tolerance on ‖ξ‖_∞ of a containment certificate or LP.
const CONTAINS_TOL: f64 = 1e-7;
/// Residual allowed in an explicit certificate x = G ξ + c (m, rad).
const CERT_SLACK: f64 = 1e-12;
/// Random starts per step that are also checked with the exact LP (besides vertices).
const LP_CROSS_CHECKS: usize = 100;

// ---------------------------------------------------------------------------------------
// Runs and the replay of the trust-region loop
// ---------------------------------------------------------------------------------------

/// The accepted trust-region iterate of one `tight` step, as the planner computed it.
struct Accepted {
    /// ū: the nominal plan the accepted QP was linearised about (absolute inputs).
    nominal: Vec<Input>,
    fraction: f64,
    /// U_j (absolute inputs).
    abs_boxes: Vec<(Input, Input)>,
    lin: Linearisation,
    qp: QpResult,
    /// The accepted iterate's 1-based position in the schedule.
    iterate: usize,
}

/// One trust-region iterate (feasible or not): its boxes and linearisation.
struct Iterate {
    fraction: f64,
    abs_boxes: Vec<(Input, Input)>,
    lin: Linearisation,
    feasible: bool,
}

struct Run {
    name: &'static str,
    spec: SessionSpec,
    steps: Vec<SessionStep>,
    outcome: SessionOutcome,
    /// Per step: the accepted iterate (None when the step was not a `tight` plan).
    accepted: Vec<Option<Accepted>>,
    /// Per step: every trust-region iterate of the schedule, in order.
    iterates: Vec<Vec<Iterate>>,
    /// Largest |Δu| between the session's plans and a fresh `Planner` re-planning each step
    /// from the same warm start.
    fresh_planner_diff: f64,
}

fn request(name: &str) -> SessionRequest {
    SessionRequest::from_json(SessionRequestJson {
        scenario: Some(name.into()),
        config: Some(ConfigJson {
            error_bound: Some("tight".into()),
            ..ConfigJson::default()
        }),
        ..SessionRequestJson::default()
    })
    .expect("valid scenario request")
}

/// The same data a `tight` iteration hands to the MPC.
fn step_data<'a>(
    state: &'a Zonotope,
    x_op: &'a State,
    u_op: &'a Input,
    lin: &'a Linearisation,
) -> StepData<'a> {
    StepData {
        state,
        x_op,
        u_op,
        models: &lin.models,
        model_error: &lin.model_error,
        input_bounds: Some(&lin.boxes),
    }
}

fn state_of(v: &DVector<f64>) -> State {
    State::new(v[0], v[1], v[2])
}

fn theta_radius(z: &Zonotope) -> f64 {
    z.generators().row(2).iter().map(|g| g.abs()).sum()
}

/// Replays `Planner::plan_tight` for every step of a session and returns the accepted
/// iterates, checking that the replay reproduces the session's plans exactly.
fn replay(
    name: &str,
    spec: &SessionSpec,
    steps: &[SessionStep],
    fresh_diff: &std::cell::Cell<f64>,
) -> (Vec<Option<Accepted>>, Vec<Vec<Iterate>>) {
    let cfg = &spec.config;
    let u_op = cfg.operating_input;
    let mut mpc = Mpc::new(
        cfg.horizon,
        spec.walls,
        cfg.weights,
        cfg.input_limits,
        QpSettings::default(),
    );
    let mut warm: Option<Vec<Input>> = None;
    let mut out = Vec::with_capacity(steps.len());
    let mut all = Vec::with_capacity(steps.len());
    for step in steps {
        let state = &step.state;
        let x_k = state_of(state.center());
        let x_op = step.plan.x_op;
        let warm_used = warm.clone();
        let (mut nominal, schedule): (Vec<Input>, &[f64]) = match warm.take() {
            Some(w) => (
                tight::fit_warm_start(&w, cfg.horizon, &u_op),
                &WARM_SCHEDULE,
            ),
            None => (vec![u_op; cfg.horizon], &FIRST_SCHEDULE),
        };
        let mut accepted = None;
        let mut iterates = Vec::with_capacity(schedule.len());
        for (i, &fraction) in schedule.iter().enumerate() {
            let abs_boxes = tight::boxes(&nominal, &u_op, &cfg.input_limits, fraction);
            let lin = tight::linearise(
                &x_k,
                theta_radius(state),
                &x_op,
                &u_op,
                &nominal,
                &abs_boxes,
                cfg.step,
            );
            let qp = mpc.solve(&step_data(state, &x_op, &u_op, &lin), spec.reference);
            iterates.push(Iterate {
                fraction,
                abs_boxes: abs_boxes.clone(),
                lin: lin.clone(),
                feasible: qp.outcome == SolveOutcome::Optimal,
            });
            if let (SolveOutcome::Optimal, Some(controls)) = (qp.outcome, &qp.controls) {
                let next = controls.clone();
                accepted = Some(Accepted {
                    nominal: std::mem::replace(&mut nominal, next),
                    fraction,
                    abs_boxes,
                    lin,
                    qp,
                    iterate: i + 1,
                });
            }
        }
        let plan = &step.plan;
        match (&accepted, plan.rule) {
            (Some(a), PlanRule::Tight) => {
                assert_eq!(
                    plan.trust_region,
                    Some(a.fraction),
                    "{name} k={}: replayed fraction differs",
                    step.k
                );
                assert_eq!(
                    plan.qp.controls, a.qp.controls,
                    "{name} k={}: replayed controls differ from the session's",
                    step.k
                );
                assert_eq!(
                    plan.qp.model_error, a.qp.model_error,
                    "{name} k={}: replayed L differs from the session's",
                    step.k
                );
                assert_eq!(plan.qp.predicted, a.qp.predicted);
                assert_eq!(plan.qp_solves as usize, schedule.len());
            }
            (None, PlanRule::SoundFallback | PlanRule::None) => {}
            (a, rule) => panic!(
                "{name} k={}: replay accepted {:?}, session rule {rule:?}",
                step.k,
                a.as_ref().map(|a| a.fraction)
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
        fresh.set_warm_start(warm_used);
        let again = fresh.plan(state, &x_op);
        assert_eq!(
            (again.rule, again.trust_region),
            (plan.rule, plan.trust_region)
        );
        if let (Some(a), Some(b)) = (&again.qp.controls, &plan.qp.controls) {
            for (a, b) in a.iter().zip(b) {
                fresh_diff.set(fresh_diff.get().max((a - b).amax()));
            }
        }
        warm = match (step.applied, &plan.qp.controls) {
            (AppliedRule::Plan, Some(c)) => Some(tight::shift_plan(c)),
            _ => None,
        };
        out.push(accepted);
        all.push(iterates);
    }
    (out, all)
}

fn run_scenario(name: &'static str) -> Run {
    let req = request(name);
    let mut steps = Vec::new();
    let outcome = PlannerService::default()
        .run_session(&req, |step| {
            steps.push(step);
            ControlFlow::Continue(())
        })
        .expect("session runs");
    let fresh_diff = std::cell::Cell::new(0.0);
    let (accepted, iterates) = replay(name, &req.spec, &steps, &fresh_diff);
    Run {
        name,
        spec: req.spec,
        steps,
        outcome,
        accepted,
        iterates,
        fresh_planner_diff: fresh_diff.get(),
    }
}

/// The three closed loops, run (and replayed) once per test binary.
fn runs() -> &'static [Run] {
    static RUNS: OnceLock<Vec<Run>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let started = Instant::now();
        let runs: Vec<Run> = SCENARIOS.iter().map(|&s| run_scenario(s)).collect();
        for run in &runs {
            let m = &run.outcome.metrics;
            let tight_steps = run.accepted.iter().flatten().count();
            let mut fractions: Vec<(f64, usize, usize)> = Vec::new();
            for a in run.accepted.iter().flatten() {
                match fractions
                    .iter_mut()
                    .find(|(f, i, _)| *f == a.fraction && *i == a.iterate)
                {
                    Some((_, _, n)) => *n += 1,
                    None => fractions.push((a.fraction, a.iterate, 1)),
                }
            }
            let iterates = run.iterates.iter().flatten().count();
            let feasible = run.iterates.iter().flatten().filter(|i| i.feasible).count();
            println!(
                "[run] {:>18}: K = {}, tight plans {tight_steps}, infeasible {}, e_p {:.5}, \
                 feasible trust-region iterates {feasible} of {iterates}, \
                 QPs/step {:.3}, accepted (f, iterate, steps): {fractions:?}; the replay \
                 reproduces every plan exactly; a fresh Planner with the warm start agrees to \
                 max |Δu| = {:.1e}",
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
            "[run] 3 sessions run and replayed in {:.2} s",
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

// ---------------------------------------------------------------------------------------
// Sampling
// ---------------------------------------------------------------------------------------

/// A zonotope with fixed-size columns, for fast point evaluation.
struct Sampler {
    center: State,
    columns: Vec<State>,
}

impl Sampler {
    fn new(z: &Zonotope) -> Self {
        Self {
            center: state_of(z.center()),
            columns: z
                .generators()
                .column_iter()
                .map(|c| State::new(c[0], c[1], c[2]))
                .collect(),
        }
    }

    fn at(&self, xi: &[f64]) -> State {
        let mut p = self.center;
        for (g, &x) in self.columns.iter().zip(xi) {
            p += g * x;
        }
        p
    }
}

/// Every vertex coefficient vector ξ ∈ {−1, 1}^m (X_k has 3 generators here).
fn vertex_coefficients(m: usize) -> Vec<Vec<f64>> {
    assert!(m <= 10, "X_k with {m} generators");
    (0..1usize << m)
        .map(|mask| {
            (0..m)
                .map(|i| if mask >> i & 1 == 1 { 1.0 } else { -1.0 })
                .collect()
        })
        .collect()
}

fn uniform_coefficients(m: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..m).map(|_| rng.random_range(-1.0..=1.0)).collect()
}

/// A point of [lo, hi]: lo or hi with probability 1/4 each, else uniform.
fn biased(lo: f64, hi: f64, rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..4u8) {
        0 => lo,
        1 => hi,
        _ => rng.random_range(lo..=hi),
    }
}

fn random_in_box(b: &(Input, Input), rng: &mut ChaCha8Rng) -> Input {
    Input::new(biased(b.0[0], b.1[0], rng), biased(b.0[1], b.1[1], rng))
}

/// Corner `c` (0..4) of a box: bit 0 picks v, bit 1 picks ω.
fn corner(b: &(Input, Input), c: usize) -> Input {
    Input::new(
        if c & 1 == 0 { b.0[0] } else { b.1[0] },
        if c & 2 == 0 { b.0[1] } else { b.1[1] },
    )
}

/// The affine model of horizon step j in absolute coordinates, as the MPC uses it:
/// x⁺ = x* + A_j (x − x*) + B_j (u − u*) + c_j = A_j x + B_j u + e_j.
fn model_step(m: &StepModel, x_op: &State, u_op: &Input, x: &State, u: &Input) -> State {
    x_op + m.a * (x - x_op) + m.b * (u - u_op) + m.offset
}

// ---------------------------------------------------------------------------------------
// Fast exact containment
// ---------------------------------------------------------------------------------------

/// A zonotope whose generators are [known columns | axis-aligned L columns], prepared for
/// the certificate of `soundness.rs`: the coefficients of the known columns are those the
/// sampled trajectory was built with; the residual is spread evenly over the L columns
/// of each axis. A certificate with ‖ξ‖_∞ ≤ 1 + 1e-7 and an explicitly recomputed residual
/// ≤ 1e-12 proves membership (the residual is far below the LP's own tolerance); otherwise
/// the exact LP (`Zonotope::contains`) decides.
struct PreparedSet {
    set: Zonotope,
    center: State,
    columns: Vec<State>,
    lower: State,
    upper: State,
    /// `Some(axis)` for an L column (a multiple of e_x or e_y), `None` for a known one.
    l_axis: Vec<Option<usize>>,
}

impl PreparedSet {
    /// `is_l(i)` says whether column i is an L column (it must then be axis-aligned).
    fn new(set: Zonotope, is_l: impl Fn(usize) -> bool) -> Self {
        let s = Sampler::new(&set);
        let (lo, hi) = set.interval_hull();
        let l_axis = s
            .columns
            .iter()
            .enumerate()
            .map(|(i, g)| {
                if !is_l(i) {
                    return None;
                }
                match (g[0] != 0.0, g[1] != 0.0, g[2] != 0.0) {
                    (true, false, false) => Some(0),
                    (false, true, false) => Some(1),
                    _ => panic!("L column {i} is not axis-aligned: {g:?}"),
                }
            })
            .collect();
        Self {
            center: s.center,
            columns: s.columns,
            lower: state_of(&lo),
            upper: state_of(&hi),
            l_axis,
            set,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Verdict {
    Certified { fill: f64 },
    OutsideHull,
    Lp(bool),
}

/// `known` holds the coefficients of the known columns, in column order.
fn verdict(p: &PreparedSet, x: &State, known: &[f64]) -> Verdict {
    if (0..3).any(|i| x[i] < p.lower[i] - CERT_SLACK || x[i] > p.upper[i] + CERT_SLACK) {
        return Verdict::OutsideHull;
    }
    let mut r = x - p.center;
    let mut sums = [0.0f64; 2];
    let mut it = known.iter();
    for (g, axis) in p.columns.iter().zip(&p.l_axis) {
        match axis {
            None => r -= g * *it.next().expect("a coefficient per known column"),
            Some(a) => sums[*a] += g[*a].abs(),
        }
    }
    assert!(it.next().is_none(), "more coefficients than known columns");
    let coef = |a: usize| if sums[a] > 0.0 { r[a] / sums[a] } else { 0.0 };
    let (cx, cy) = (coef(0), coef(1));
    let mut q = p.center;
    let mut norm = 0.0f64;
    let mut it = known.iter();
    for (g, axis) in p.columns.iter().zip(&p.l_axis) {
        let c = match axis {
            None => *it.next().expect("checked above"),
            Some(a) => g[*a].signum() * if *a == 0 { cx } else { cy },
        };
        norm = norm.max(c.abs());
        q += g * c;
    }
    if norm <= 1.0 + CONTAINS_TOL && (q - x).amax() <= CERT_SLACK {
        return Verdict::Certified {
            fill: cx.abs().max(cy.abs()),
        };
    }
    let inside = p
        .set
        .contains(&DVector::from_column_slice(x.as_slice()), CONTAINS_TOL)
        .expect("containment LP solves");
    Verdict::Lp(inside)
}

#[derive(Debug, Default)]
struct TubeReport {
    steps: usize,
    trajectories: usize,
    points: usize,
    certified: usize,
    lp: usize,
    lp_cross_checks: usize,
    max_lp_norm: f64,
    max_fill: f64,
    outside: usize,
    first_outside: Option<String>,
}

impl TubeReport {
    fn record(&mut self, v: Verdict, describe: impl FnOnce() -> String) {
        self.points += 1;
        let inside = match v {
            Verdict::Certified { fill } => {
                self.certified += 1;
                self.max_fill = self.max_fill.max(fill);
                true
            }
            Verdict::Lp(inside) => {
                self.lp += 1;
                inside
            }
            Verdict::OutsideHull => false,
        };
        if !inside {
            self.outside += 1;
            if self.first_outside.is_none() {
                self.first_outside = Some(format!("{} ({v:?})", describe()));
            }
        }
    }

    /// The exact LP on a point already decided, which must agree with a certificate.
    fn cross_check(&mut self, p: &PreparedSet, x: &State, v: Verdict, at: impl Fn() -> String) {
        let norm = p
            .set
            .containment_norm(&DVector::from_column_slice(x.as_slice()))
            .expect("containment LP solves");
        self.lp_cross_checks += 1;
        self.max_lp_norm = self.max_lp_norm.max(norm);
        if matches!(v, Verdict::Certified { .. }) {
            assert!(
                norm <= 1.0 + CONTAINS_TOL,
                "certificate and LP disagree at {}: LP norm {norm}",
                at()
            );
        }
    }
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
        rep.steps += 1;
        let m0 = step.state.num_generators();
        let prepared: Vec<PreparedSet> = predicted
            .iter()
            .map(|z| PreparedSet::new(z.clone(), |i| i >= m0))
            .collect();
        let sampler = Sampler::new(&step.state);
        let mut starts = vertex_coefficients(m0);
        let n_vertices = starts.len();
        starts.extend((n_vertices..TUBE_STARTS).map(|_| uniform_coefficients(m0, rng)));
        for (s, xi0) in starts.iter().enumerate() {
            rep.trajectories += 1;
            let mut x = sampler.at(xi0);
            for (j, p) in prepared.iter().enumerate() {
                let v = verdict(p, &x, xi0);
                let at = || {
                    format!(
                        "{} k={k} j={j} ξ0={xi0:?} x_j={:?} centre={:?}",
                        run.name,
                        x.as_slice(),
                        p.center.as_slice()
                    )
                };
                if s < n_vertices + LP_CROSS_CHECKS {
                    rep.cross_check(p, &x, v, at);
                }
                rep.record(v, at);
                if j < controls.len() {
                    x = flow(&x, &controls[j], h);
                }
            }
        }
    }
    rep
}

#[test]
fn tight_planned_tube_contains_exact_trajectories() {
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(0x7197_0001);
    let mut total = (0, 0);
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
            "[tight tube] {:>18}: steps {named:?} (rules {rules:?}), {} trajectories, {} points \
             (j = 0..{}): {} certified, {} by LP, {} LP cross-checks (max ‖ξ‖ {:.9}), max \
             L-tube fill {:.4}, outside {}",
            run.name,
            rep.trajectories,
            rep.points,
            run.spec.config.horizon,
            rep.certified,
            rep.lp,
            rep.lp_cross_checks,
            rep.max_lp_norm,
            rep.max_fill,
            rep.outside
        );
        assert_eq!(rep.steps, named.len());
        assert_eq!(rep.trajectories, TUBE_STARTS * named.len());
        assert_eq!(
            rep.outside,
            0,
            "{}: {} points leave the predicted sets; first: {}",
            run.name,
            rep.outside,
            rep.first_outside.unwrap_or_default()
        );
        total.0 += rep.trajectories;
        total.1 += rep.points;
    }
    println!(
        "[tight tube] {} trajectories, {} points, 100 % inside ({:.2} s)",
        total.0,
        total.1,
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
fn box_tube(state: &Zonotope, a: &Accepted, x_op: &State, u_op: &Input) -> Vec<PreparedSet> {
    let n = a.lin.models.len();
    let m0 = state.num_generators();
    let mut c = state_of(state.center());
    let mut g = state.generators().clone();
    let mut out = Vec::with_capacity(n + 1);
    let is_l = move |i: usize| i >= m0 && (i - m0) % 4 >= 2;
    out.push(PreparedSet::new(
        Zonotope::new(state.center().clone(), g.clone()).unwrap(),
        is_l,
    ));
    for j in 0..n {
        let m = &a.lin.models[j];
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
        let l = a.lin.model_error[j];
        next[(0, cols + 2)] = l[0];
        next[(1, cols + 3)] = l[1];
        g = next;
        out.push(PreparedSet::new(
            Zonotope::new(DVector::from_column_slice(c.as_slice()), g.clone()).unwrap(),
            is_l,
        ));
    }
    out
}

#[test]
fn tight_box_inputs_keep_states_in_the_tube() {
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(0x7197_0002);
    let mut totals = (0, 0, 0);
    for run in runs() {
        let cfg = &run.spec.config;
        let (h, u_op) = (cfg.step, cfg.operating_input);
        let mut rep = TubeReport::default();
        let mut skipped = Vec::new();
        let named = named_steps(run.steps.len());
        for (step, accepted) in run.steps.iter().zip(&run.accepted) {
            let Some(a) = accepted else {
                skipped.push(step.k);
                continue;
            };
            rep.steps += 1;
            let controls = a.qp.controls.as_ref().expect("accepted plans have inputs");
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
                .zip(a.qp.predicted.as_ref().expect("accepted plans have sets"))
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
            let vertices = vertex_coefficients(m0);
            for t in 0..BOX_TRAJECTORIES {
                rep.trajectories += 1;
                // Vertex starts with constant corner inputs first, then random.
                let (xi0, corner_ix) = if t < 4 * vertices.len() {
                    (vertices[t / 4].clone(), Some(t % 4))
                } else {
                    (uniform_coefficients(m0, &mut rng), None)
                };
                let mut known = xi0.clone();
                let mut x = sampler.at(&xi0);
                for (j, p) in tube.iter().enumerate() {
                    let v = verdict(p, &x, &known);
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
            "[tight box tube] {:>18}: {} tight steps (not tight: {skipped:?}), {} trajectories, \
             {} points: {} certified, {} by LP, {} LP cross-checks (max ‖ξ‖ {:.9}), max L-tube \
             fill {:.4}, outside {}",
            run.name,
            rep.steps,
            rep.trajectories,
            rep.points,
            rep.certified,
            rep.lp,
            rep.lp_cross_checks,
            rep.max_lp_norm,
            rep.max_fill,
            rep.outside
        );
        assert!(rep.steps > 0);
        for k in &named {
            assert!(
                !skipped.contains(k),
                "{}: named step {k} is not a tight plan",
                run.name
            );
        }
        assert_eq!(
            rep.outside,
            0,
            "{}: {} points leave the box tube; first: {}",
            run.name,
            rep.outside,
            rep.first_outside.unwrap_or_default()
        );
        totals.0 += rep.steps;
        totals.1 += rep.trajectories;
        totals.2 += rep.points;
    }
    println!(
        "[tight box tube] {} steps, {} trajectories, {} points, 100 % inside ({:.2} s)",
        totals.0,
        totals.1,
        totals.2,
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
    /// Per accepted fraction f: max ratio.
    by_fraction: Vec<(f64, f64)>,
}

/// Which linearisations the remainder check samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    /// The accepted iterate of every `tight` step (the bounds the plans rely on).
    Accepted,
    /// Every trust-region iterate of every step, feasible or not (f up to 1: boxes up to U).
    All,
}

/// A linearisation to sample: its fraction f, boxes U_j and model.
type Chosen<'a> = (f64, &'a [(Input, Input)], &'a Linearisation);

/// Samples (θ, v, ω) ∈ Θ_j × U_j (the 8 corners first) for every j < N of the chosen
/// linearisations and compares φ with the affine model; `scale` multiplies L (1 for the
/// check, ½ for the negative control).
fn remainder_check(run: &Run, which: Which, scale: f64, rng: &mut ChaCha8Rng) -> RemainderReport {
    let cfg = &run.spec.config;
    let (h, u_op) = (cfg.step, cfg.operating_input);
    let mut rep = RemainderReport::default();
    for ((step, accepted), iterates) in run.steps.iter().zip(&run.accepted).zip(&run.iterates) {
        let chosen: Vec<Chosen<'_>> = match which {
            Which::Accepted => accepted
                .iter()
                .map(|a| (a.fraction, a.abs_boxes.as_slice(), &a.lin))
                .collect(),
            Which::All => iterates
                .iter()
                .map(|it| (it.fraction, it.abs_boxes.as_slice(), &it.lin))
                .collect(),
        };
        let x_op = step.plan.x_op;
        for (fraction, boxes, lin) in chosen {
            let mut iterate_max = 0.0f64;
            for j in 0..lin.models.len() {
                let m = &lin.models[j];
                let l = lin.model_error[j];
                let th: Interval = lin.theta[j];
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
                            "{} k={} j={j} f={fraction} θ={theta} u={:?} Θ=[{}, {}] U=[{:?}, \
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
    for which in [Which::Accepted, Which::All] {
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
    for which in [Which::Accepted, Which::All] {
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
