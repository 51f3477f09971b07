//! Performance of the `tight` error-bound mode (docs/error-bounds.md) in the 16 scenarios of Chapter 6,
//! run through the service as a client would: e_p against the `thesis` mode (which it must
//! match or beat), feasibility, wall safety, and the number of QPs per control step.
//!
//! Every session is run once per test binary and shared by the tests (`nominal_runs`,
//! `perturbed_runs`). Perturbed initial states: for each scenario, 4 centres drawn
//! uniformly in ±3 mm (x, y) and ±0.02 rad (θ) around the scenario's (ChaCha8, fixed seed),
//! the generators unchanged; the `thesis` mode is re-run from the same initial state.

use std::ops::ControlFlow;
use std::sync::OnceLock;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::api::json::ZonotopeJson;
use zonoplan::core::planner::PlanRule;
use zonoplan::core::session::SessionMetrics;
use zonoplan::core::tight::{FIRST_SCHEDULE, GUESS_QPS, REFINE_SCHEDULE};
use zonoplan::service::{scenarios, PlannerService};

use crate::support::requests::scenario_request;

/// QPs a `tight` step may solve (docs/error-bounds.md, "One control step"): the first
/// schedule, the guesses, two per refinement fraction, one `sound` fallback; a warm step
/// the same without the first schedule. The target for the mean is 5.
const MAX_WARM_STEP_QPS: usize = GUESS_QPS + 2 * REFINE_SCHEDULE.len() + 1;
const MAX_FIRST_STEP_QPS: usize = FIRST_SCHEDULE.len() + MAX_WARM_STEP_QPS;
const QP_TARGET: f64 = 5.0;
/// Perturbed initial states per scenario (besides the nominal one).
const PERTURBATIONS: usize = 4;
const PERTURB_XY: f64 = 0.003;
const PERTURB_THETA: f64 = 0.02;
/// The price of soundness e_p(tight) − e_p(L = 0) from perturbed states: the 1 mm
/// holds in the nominal presets (price_of_soundness.rs); from perturbed states the largest
/// measured is 1.35 mm (step-0.2, RESULTS.md), so this guards against regressions only.
const MAX_PERTURBED_GAP: f64 = 2e-3;
/// The goal for the worst e_p(tight)/e_p(thesis).
const WORST_RATIO_GOAL: f64 = 0.75;

/// The result of one session.
#[derive(Debug, Clone)]
struct Outcome {
    metrics: SessionMetrics,
    /// Steps planned by an accepted `tight` iterate / by the `sound` fallback / by no plan.
    rules: [usize; 3],
    /// QPs solved at k = 0 (no warm start: the first-step schedule) and at k ≥ 1.
    qps_first: usize,
    qps_rest: usize,
    /// The most QPs of one warm-started step.
    max_qps_warm: usize,
}

impl Outcome {
    fn e_p(&self) -> f64 {
        self.metrics.min_position_error
    }

    fn qps_per_step(&self) -> f64 {
        self.metrics.qp_solves as f64 / self.metrics.steps as f64
    }

    /// Mean QPs per warm-started step (k ≥ 1).
    fn qps_per_warm_step(&self) -> f64 {
        self.qps_rest as f64 / (self.metrics.steps - 1) as f64
    }
}

fn run(scenario: &str, mode: &str, initial_state: Option<ZonotopeJson>) -> Outcome {
    run_with(scenario, mode, initial_state, false)
}

/// `run`, optionally as the L = 0 floor (`PlannerConfig::zero_model_error`).
fn run_with(
    scenario: &str,
    mode: &str,
    initial_state: Option<ZonotopeJson>,
    floor: bool,
) -> Outcome {
    let mut req = scenario_request(scenario, Some(mode), initial_state);
    req.spec.config.zero_model_error = floor;
    let mut rules = [0; 3];
    let (mut qps_first, mut qps_rest) = (0, 0);
    let mut max_qps_warm = 0;
    let outcome = PlannerService::default()
        .run_session(&req, |step| {
            if step.k == 0 {
                qps_first += step.plan.qp_solves as usize;
            } else {
                qps_rest += step.plan.qp_solves as usize;
                max_qps_warm = max_qps_warm.max(step.plan.qp_solves as usize);
            }
            match step.plan.rule {
                PlanRule::Tight => rules[0] += 1,
                PlanRule::SoundFallback => rules[1] += 1,
                PlanRule::None => rules[2] += 1,
                PlanRule::Direct => {}
            }
            ControlFlow::Continue(())
        })
        .expect("session runs");
    assert!(outcome.completed, "{scenario} ({mode}) stopped early");
    assert_eq!(outcome.metrics.steps, req.spec.steps());
    assert_eq!(outcome.metrics.qp_solves, qps_first + qps_rest);
    Outcome {
        metrics: outcome.metrics,
        rules,
        qps_first,
        qps_rest,
        max_qps_warm,
    }
}

/// One scenario from its own initial state in the three modes.
struct NominalRun {
    name: &'static str,
    thesis: Outcome,
    sound: Outcome,
    tight: Outcome,
}

/// The runs `make` gives, made once for every test that asks, with how long they took.
fn once<T>(
    cell: &'static OnceLock<Vec<T>>,
    what: &str,
    make: impl FnOnce() -> Vec<T>,
) -> &'static [T] {
    cell.get_or_init(|| {
        let started = Instant::now();
        let runs = make();
        let secs = started.elapsed().as_secs_f64();
        println!("[runs] {} {what} in {secs:.2} s", runs.len());
        runs
    })
}

fn nominal_runs() -> &'static [NominalRun] {
    static RUNS: OnceLock<Vec<NominalRun>> = OnceLock::new();
    once(&RUNS, "scenarios × 3 modes", || {
        scenarios::thesis_names()
            .map(|name| NominalRun {
                name,
                thesis: run(name, "thesis", None),
                sound: run(name, "sound", None),
                tight: run(name, "tight", None),
            })
            .collect()
    })
}

/// One perturbed initial state of a scenario in `thesis` and `tight` mode.
struct PerturbedRun {
    name: &'static str,
    /// Offset of the initial centre from the scenario's (x, y, θ).
    offset: [f64; 3],
    thesis: Outcome,
    tight: Outcome,
    /// `tight` with L = 0: what the planner reaches with no linearisation error at all.
    floor: Outcome,
}

fn perturbed_runs() -> &'static [PerturbedRun] {
    static RUNS: OnceLock<Vec<PerturbedRun>> = OnceLock::new();
    once(&RUNS, "perturbed initial states × 2 modes", || {
        let mut rng = ChaCha8Rng::seed_from_u64(0x7197_0100);
        let mut runs = Vec::new();
        for name in scenarios::thesis_names() {
            let base = &scenarios::get(name)
                .expect("listed scenario")
                .spec
                .initial_state;
            for _ in 0..PERTURBATIONS {
                let offset = [
                    rng.random_range(-PERTURB_XY..=PERTURB_XY),
                    rng.random_range(-PERTURB_XY..=PERTURB_XY),
                    rng.random_range(-PERTURB_THETA..=PERTURB_THETA),
                ];
                let initial = ZonotopeJson {
                    center: base.center.iter().zip(offset).map(|(c, d)| c + d).collect(),
                    generators: base.generators.clone(),
                };
                runs.push(PerturbedRun {
                    name,
                    offset,
                    thesis: run(name, "thesis", Some(initial.clone())),
                    tight: run(name, "tight", Some(initial.clone())),
                    floor: run_with(name, "tight", Some(initial), true),
                });
            }
        }
        runs
    })
}

fn median(xs: &mut [f64]) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    }
}

/// Failures of the `tight` demands for one run against its `thesis` twin.
fn check(label: &str, tight: &Outcome, thesis: &Outcome, failures: &mut Vec<String>) {
    let m = &tight.metrics;
    if tight.e_p() > thesis.e_p() {
        failures.push(format!(
            "{label}: e_p(tight) {:.6} > e_p(thesis) {:.6}",
            tight.e_p(),
            thesis.e_p()
        ));
    }
    if m.infeasible_steps > 0 {
        failures.push(format!("{label}: {} infeasible steps", m.infeasible_steps));
    }
    if m.violations > 0 || m.min_clearance.is_some_and(|c| c < 0.0) {
        failures.push(format!(
            "{label}: {} wall violations (clearance {:?})",
            m.violations, m.min_clearance
        ));
    }
}

#[test]
fn tight_beats_thesis_in_every_scenario() {
    let runs = nominal_runs();
    assert_eq!(runs.len(), 16);
    println!(
        "| scenario | K | e_p thesis | e_p sound | e_p tight | tight/thesis | sound/thesis | \
         infeasible thesis/sound/tight | tight rules tight/fallback/none | QPs/step |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut failures = Vec::new();
    for r in runs {
        let (th, so, ti) = (&r.thesis, &r.sound, &r.tight);
        println!(
            "| {} | {} | {:.5} | {:.5} | {:.5} | {:.3} | {:.2} | {}/{}/{} | {}/{}/{} | {:.2} |",
            r.name,
            ti.metrics.steps,
            th.e_p(),
            so.e_p(),
            ti.e_p(),
            ti.e_p() / th.e_p(),
            so.e_p() / th.e_p(),
            th.metrics.infeasible_steps,
            so.metrics.infeasible_steps,
            ti.metrics.infeasible_steps,
            ti.rules[0],
            ti.rules[1],
            ti.rules[2],
            ti.qps_per_step()
        );
        check(r.name, ti, th, &mut failures);
    }
    assert!(
        failures.is_empty(),
        "tight mode demands failed: {failures:#?}"
    );
}

#[test]
fn tight_beats_thesis_from_perturbed_initial_states() {
    let mut failures = Vec::new();
    let mut ratios = Vec::new();
    let mut worst = (0.0f64, String::new());
    let mut largest_gap = f64::NEG_INFINITY;
    for r in nominal_runs() {
        check(
            &format!("{} nominal", r.name),
            &r.tight,
            &r.thesis,
            &mut failures,
        );
        ratios.push((r.name, r.tight.e_p() / r.thesis.e_p()));
    }
    for r in perturbed_runs() {
        let label = format!(
            "{} offset ({:+.4}, {:+.4}, {:+.4})",
            r.name, r.offset[0], r.offset[1], r.offset[2]
        );
        check(&label, &r.tight, &r.thesis, &mut failures);
        let ratio = r.tight.e_p() / r.thesis.e_p();
        if ratio > worst.0 {
            worst = (
                ratio,
                format!(
                    "{label}: e_p tight {:.6}, thesis {:.6}, L = 0 floor {:.6}",
                    r.tight.e_p(),
                    r.thesis.e_p(),
                    r.floor.e_p()
                ),
            );
        }
        // The worst-ratio goal (0.75) is not the error bound's to meet where the
        // planner with no linearisation error at all stays above it: there the bound must
        // cost nothing.
        let gap = r.tight.e_p() - r.floor.e_p();
        largest_gap = largest_gap.max(gap);
        if gap > MAX_PERTURBED_GAP {
            failures.push(format!(
                "{label}: e_p(tight) − e_p(L = 0) = {:.3} mm",
                gap * 1e3
            ));
        }
        if ratio > WORST_RATIO_GOAL {
            let floor_ratio = r.floor.e_p() / r.thesis.e_p();
            println!(
                "[perturbed] {label}: tight/thesis {ratio:.3}, the L = 0 floor's {floor_ratio:.3}"
            );
            if gap > 1e-6 {
                failures.push(format!(
                    "{label}: ratio {ratio:.3} above {WORST_RATIO_GOAL} and {:.4} mm above the floor",
                    gap * 1e3
                ));
            }
        }
        ratios.push((r.name, ratio));
    }
    for r in nominal_runs() {
        let ratio = r.tight.e_p() / r.thesis.e_p();
        if ratio > worst.0 {
            worst = (ratio, format!("{} nominal", r.name));
        }
    }
    println!("| scenario | ratios e_p(tight)/e_p(thesis), nominal first | median | worst |");
    println!("|---|---|---|---|");
    for r in nominal_runs() {
        let mut mine: Vec<f64> = ratios
            .iter()
            .filter(|(n, _)| *n == r.name)
            .map(|(_, x)| *x)
            .collect();
        let listed = mine
            .iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(", ");
        let max = mine.iter().copied().fold(0.0, f64::max);
        println!(
            "| {} | {listed} | {:.3} | {max:.3} |",
            r.name,
            median(&mut mine)
        );
    }
    let mut all: Vec<f64> = ratios.iter().map(|(_, x)| *x).collect();
    let n = all.len();
    let below = all.iter().filter(|&&x| x <= 1.0).count();
    println!(
        "[perturbed] {n} runs (16 scenarios × 5 initial states): e_p(tight) ≤ e_p(thesis) in \
         {below}; ratio median {:.3}, worst {:.3} ({})",
        median(&mut all),
        worst.0,
        worst.1
    );
    println!(
        "[perturbed] largest e_p(tight) − e_p(L = 0) over the {} perturbed runs: {:.3} mm",
        n - 16,
        largest_gap * 1e3
    );
    assert_eq!(n, 16 * (PERTURBATIONS + 1));
    assert!(
        failures.is_empty(),
        "tight mode demands failed: {failures:#?}"
    );
}

/// QPs per step, bounded by the algorithm of docs/error-bounds.md ("One control step"),
/// and their means printed against the target of 5.
///
/// The first step solves the 6 fractions of its schedule, then (when one was certified) up
/// to `GUESS_QPS` guesses and the refinement (one or two QPs per fraction); a warm-started
/// step the guesses, then the refinement or the warm schedule; one more for a `sound`
/// fallback. Those are the maxima checked here; the means are what RESULTS.md reports.
#[test]
fn tight_needs_few_qps_per_step() {
    let mut failures = Vec::new();
    let mut worst = (0.0f64, "");
    let mut exempt = Vec::new();
    let all = nominal_runs()
        .iter()
        .map(|r| (r.name, "nominal", &r.tight))
        .chain(
            perturbed_runs()
                .iter()
                .map(|r| (r.name, "perturbed", &r.tight)),
        );
    for (name, kind, t) in all {
        let (q, warm, k) = (t.qps_per_step(), t.qps_per_warm_step(), t.metrics.steps);
        if kind == "nominal" {
            println!(
                "[qps] {name:>20}: {} QPs over {k} steps = {q:.3} per step (k = 0: {}, k ≥ 1: \
                 {warm:.3} per step)",
                t.metrics.qp_solves, t.qps_first
            );
        }
        if q > worst.0 {
            worst = (q, name);
        }
        if t.qps_first > MAX_FIRST_STEP_QPS {
            failures.push(format!("{name} ({kind}): {} QPs at k = 0", t.qps_first));
        }
        if t.max_qps_warm > MAX_WARM_STEP_QPS {
            failures.push(format!(
                "{name} ({kind}): {} QPs at a warm-started step",
                t.max_qps_warm
            ));
        }
        if q > QP_TARGET && kind == "nominal" {
            exempt.push(format!("{name}: {q:.3}"));
        }
    }
    println!(
        "[qps] worst mean {:.3} ({}); above the target of {QP_TARGET} on average: {exempt:?}",
        worst.0, worst.1
    );
    assert!(
        failures.is_empty(),
        "more QPs than the algorithm allows: {failures:?}"
    );
}
