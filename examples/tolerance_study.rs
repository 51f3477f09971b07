//! How accurately Clarabel determines du at the planner's tolerances (see BENCHMARKS.md).
//!
//! `cargo run --release --example tolerance_study`
//!
//! Part 1: the QPs of every step of the thesis-mode default (wall 0.22) and wall-0.15
//! sessions, taken from a run at `QpSettings::default()`, are solved again at three
//! tolerance settings, and du (all N inputs, the raw solver output before clamping) is
//! compared with a tight reference solve.
//! Part 2: the thesis-mode default, wall-0.15, wall-0.19 and no-wall sessions are run at each
//! setting, and e_p / t(e_p) are compared with the thesis's Table 6.4.
//! Part 3: the same closed loops compared step by step with the reference run: a small
//! difference in du moves the next state, and the next QP's solution can be much more
//! sensitive to the state than to the tolerance.

use std::f64::consts::PI;
use std::ops::ControlFlow;
use std::time::Instant;

use clarabel::solver::{DefaultSettingsBuilder, IPSolver, SolverStatus};
use nalgebra::{DMatrix, DVector};

use zonoplan::core::config::{ErrorBoundMode, PlannerConfig, Walls};
use zonoplan::core::error_bound::estimate_step;
use zonoplan::core::mpc::{QpLayout, QpSettings, StepData, StepModel};
use zonoplan::core::session::{run_session, MeasurementUpdate, SessionSpec};
use zonoplan::core::unicycle::{discretize, State};
use zonoplan::core::zonotope::Zonotope;

const REFERENCE: [f64; 2] = [0.15, 2.0];

/// One tolerance setting of the study.
struct Variant {
    name: &'static str,
    settings: QpSettings,
    /// Clarabel's iterative refinement (the planner always turns it off).
    refine: bool,
    /// Clarabel's `DefaultSettings::default()` untouched (presolve, refinement, 200
    /// iterations, 1e-8), instead of the planner's settings.
    clarabel_defaults: bool,
}

fn variants() -> Vec<Variant> {
    let with_tol = |tol: f64, max_iter: u32| QpSettings {
        tol_gap_abs: tol,
        tol_gap_rel: tol,
        tol_feas: tol,
        max_iter,
        time_limit: 10.0,
        ..QpSettings::default()
    };
    let variant = |name, settings, refine, clarabel_defaults| Variant {
        name,
        settings,
        refine,
        clarabel_defaults,
    };
    vec![
        variant(
            "QpSettings::default() (1e-10)",
            QpSettings::default(),
            false,
            false,
        ),
        variant(
            "Clarabel default tolerances (1e-8)",
            with_tol(1e-8, 100),
            false,
            false,
        ),
        variant(
            "reference (1e-12, 500 it)",
            with_tol(1e-12, 500),
            false,
            false,
        ),
        variant(
            "reference + refinement (1e-12)",
            with_tol(1e-12, 500),
            true,
            false,
        ),
        variant(
            "Clarabel `DefaultSettings::default()`",
            with_tol(1e-8, 200),
            true,
            true,
        ),
    ]
}

fn spec(x_max: Option<f64>) -> SessionSpec {
    let g = DMatrix::from_diagonal_element(3, 3, 0.01);
    SessionSpec {
        initial_state: Zonotope::new(DVector::from_vec(vec![0.0, 0.0, 2.0 * PI / 5.0]), g.clone())
            .expect("3 x 3 generators"),
        reference: REFERENCE,
        walls: Walls::new(None, x_max, None, None),
        obstacles: vec![],
        path: None,
        config: PlannerConfig {
            error_bound: ErrorBoundMode::Thesis,
            ..PlannerConfig::default()
        },
        duration: 3.0,
        measurement_generators: g,
        update: MeasurementUpdate::Replace,
        measurement_seed: 0,
        failure: None,
    }
}

/// The result of one QP solve: raw du_0..du_{N−1}, status, iterations.
struct Solved {
    du: Vec<[f64; 2]>,
    status: SolverStatus,
    iterations: u32,
}

/// Builds (with `Mpc::solve`'s own `QpLayout::assemble`) and solves the planner's QP for
/// one step.
fn solve_step(
    cfg: &PlannerConfig,
    x_max: Option<f64>,
    state: &Zonotope,
    x_op: &State,
    v: &Variant,
) -> Solved {
    let n = cfg.horizon;
    let model = discretize(x_op, &cfg.operating_input, cfg.step);
    let half_widths = estimate_step(cfg, state, x_op, &model, cfg.error_bound);
    let models = vec![StepModel::constant(&model, cfg.error_bound.keeps_drift()); n];
    let layout = QpLayout::new(
        n,
        &Walls::new(None, x_max, None, None).into(),
        cfg.weights,
        cfg.input_set(),
        v.settings.wall_margin,
    )
    .with_swept(cfg.swept_rows());
    let step = StepData {
        state,
        x_op,
        u_op: &cfg.operating_input,
        models: &models,
        model_error: &half_widths,
        input_bounds: None,
        passive_bounds: None,
        passive_rooms: None,
        passive_flows: None,
        time: 0.0,
        step: cfg.step,
        expected: None,
        nominal: None,
    };
    let problem = layout.assemble(&step, &REFERENCE.into());
    let settings = if v.clarabel_defaults {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .expect("valid settings")
    } else {
        let mut settings = v.settings.clarabel().expect("valid settings");
        settings.iterative_refinement_enable = v.refine;
        settings
    };
    let mut solver = layout
        .solver(&step, &problem, settings)
        .expect("valid QP data");
    solver.solve();
    let x = &solver.solution.x;
    let iu = |j: usize| layout.input_index(j);
    Solved {
        du: (0..n).map(|j| [x[iu(j)], x[iu(j) + 1]]).collect(),
        status: solver.solution.status,
        iterations: solver.solution.iterations,
    }
}

/// (state, x*) of every step of a session run at `QpSettings::default()`.
fn session_steps(spec: &SessionSpec) -> Vec<(Zonotope, State)> {
    let mut steps = Vec::new();
    run_session(spec, QpSettings::default(), |s| {
        steps.push((s.state, s.plan.x_op));
        ControlFlow::Continue(())
    });
    steps
}

fn max_abs_diff(a: &[[f64; 2]], b: &[[f64; 2]], only_first: bool) -> [f64; 2] {
    let take = if only_first { 1 } else { a.len() };
    let mut m = [0.0f64; 2];
    for (x, y) in a.iter().zip(b).take(take) {
        for i in 0..2 {
            m[i] = m[i].max((x[i] - y[i]).abs());
        }
    }
    m
}

fn main() {
    let variants = variants();
    let cfg = spec(None).config;

    println!("## Part 1: du against the reference (thesis mode, every step)\n");
    println!(
        "| session | setting | statuses | iterations min/median/max | max abs(dv − dv_ref), all j | max abs(dω − dω_ref), all j | max abs(du_0 − du_0,ref) (v, ω) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (label, x_max) in [
        ("default (0.22)", Some(0.22)),
        ("wall 0.15", Some(0.15)),
        ("wall 0.19", Some(0.19)),
    ] {
        let steps = session_steps(&spec(x_max));
        let solved: Vec<Vec<Solved>> = variants
            .iter()
            .map(|v| {
                steps
                    .iter()
                    .map(|(state, x_op)| solve_step(&cfg, x_max, state, x_op, v))
                    .collect()
            })
            .collect();
        let reference = &solved[2];
        for (v, runs) in variants.iter().zip(&solved) {
            let mut statuses: Vec<String> =
                runs.iter().map(|s| format!("{:?}", s.status)).collect();
            statuses.sort();
            statuses.dedup();
            let mut its: Vec<u32> = runs.iter().map(|s| s.iterations).collect();
            its.sort_unstable();
            let (mut all, mut first) = ([0.0f64; 2], [0.0f64; 2]);
            for (s, r) in runs.iter().zip(reference) {
                let d = max_abs_diff(&s.du, &r.du, false);
                let d0 = max_abs_diff(&s.du, &r.du, true);
                for i in 0..2 {
                    all[i] = all[i].max(d[i]);
                    first[i] = first[i].max(d0[i]);
                }
            }
            println!(
                "| {label} | {} | {} | {}/{}/{} | {:.1e} | {:.1e} | {:.1e}, {:.1e} |",
                v.name,
                statuses.join(", "),
                its[0],
                its[its.len() / 2],
                its[its.len() - 1],
                all[0],
                all[1],
                first[0],
                first[1]
            );
        }
    }

    println!("\n## Part 2: e_p / t(e_p) of the thesis-mode sessions at each setting\n");
    println!("| setting | default (0.22) | wall 0.15 | wall 0.19 | no wall | QP iterations (4 sessions) | time (4 sessions, median of 21) |");
    println!("|---|---|---|---|---|---|---|");
    println!(
        "| thesis Table 6.4 | 0.00184 / 24 | 0.0749 / 25 | 0.0240 / 24 | 0.00991 / 24 | | 267 s |"
    );
    // Part 2 runs through `run_session`, i.e. the planner itself, which never refines.
    for v in variants
        .iter()
        .filter(|v| !v.refine && !v.clarabel_defaults)
    {
        let mut cells = Vec::new();
        let mut iterations = 0u32;
        for x_max in [Some(0.22), Some(0.15), Some(0.19), None] {
            let out = run_session(&spec(x_max), v.settings, |s| {
                iterations += s.plan.qp.iterations;
                ControlFlow::Continue(())
            });
            let m = out.metrics;
            let mut cell = format!("{:.5} / {}", m.min_position_error, m.min_error_step);
            if m.infeasible_steps > 0 || m.violations > 0 {
                cell += &format!(
                    " ({} infeasible, {} violations)",
                    m.infeasible_steps, m.violations
                );
            }
            cells.push(cell);
        }
        // Wall time of the four sessions: the median of 21 repetitions.
        let mut times: Vec<f64> = (0..21)
            .map(|_| {
                let t = Instant::now();
                for x_max in [Some(0.22), Some(0.15), Some(0.19), None] {
                    run_session(&spec(x_max), v.settings, |_| ControlFlow::Continue(()));
                }
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let elapsed = times[times.len() / 2];
        println!(
            "| {} | {} | {iterations} | {elapsed:.2} ms |",
            v.name,
            cells.join(" | ")
        );
    }

    println!("\n## Part 3: closed loop against the reference closed loop\n");
    println!("Per cell: max over k of abs(u_k − u_k,ref) for v and ω; max over k of abs(x_k − x_k,ref) for the position; the first k where abs(Δu) > 1e-4.\n");
    println!("| setting | default (0.22) | wall 0.15 | wall 0.19 | no wall |");
    println!("|---|---|---|---|---|");
    let trajectory = |x_max: Option<f64>, settings: QpSettings| {
        let mut out = Vec::new();
        run_session(&spec(x_max), settings, |s| {
            let c = s.state.center();
            out.push(([c[0], c[1]], [s.control[0], s.control[1]]));
            ControlFlow::Continue(())
        });
        out
    };
    let walls = [Some(0.22), Some(0.15), Some(0.19), None];
    let references: Vec<_> = walls
        .iter()
        .map(|&x_max| trajectory(x_max, variants[2].settings))
        .collect();
    for v in variants.iter().take(2) {
        let mut cells = Vec::new();
        for (&x_max, reference) in walls.iter().zip(&references) {
            let run = trajectory(x_max, v.settings);
            let (mut du, mut dx, mut first) = ([0.0f64; 2], 0.0f64, None);
            for (k, (a, r)) in run.iter().zip(reference).enumerate() {
                for i in 0..2 {
                    du[i] = du[i].max((a.1[i] - r.1[i]).abs());
                    dx = dx.max((a.0[i] - r.0[i]).abs());
                }
                if first.is_none() && du.iter().any(|&d| d > 1e-4) {
                    first = Some(k);
                }
            }
            cells.push(format!(
                "{:.1e}, {:.1e}; {:.1e}; {}",
                du[0],
                du[1],
                dx,
                first.map_or("never".to_string(), |k| format!("k = {k}"))
            ));
        }
        println!("| {} | {} |", v.name, cells.join(" | "));
    }
}
