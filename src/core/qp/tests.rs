//! The condensed dual solver against Clarabel on the uncondensed QP, and against the
//! simulated objective and rows (which share no code with the solver).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::agreement::{
    assert_agreement, check_against_clarabel, check_expecting, max_abs_diff, rel_diff, Agreement,
    Solver,
};
use super::random::{random_instance, random_mixed, InstanceKind, ALL_KINDS};
use super::reference::solve_with_clarabel;
use super::*;
use crate::core::conic::SolveOutcome;

fn workspace_for(data: &MpcQpData) -> QpWorkspace {
    QpWorkspace::new(data.horizon, data.rows_per_step, QpSettings::default())
}

#[test]
fn matches_clarabel_on_random_instances() {
    let mut acc = Agreement::default();
    let instances = 1200;
    for seed in 0..instances {
        let (data, kind) = random_mixed(seed, 8, 10);
        check_against_clarabel(seed, &data, kind, &mut acc);
    }
    assert_agreement("mixed N ≤ 8", &acc);
    // The instances exercise the interesting cases, and a broken oracle cannot pass the
    // test vacuously.
    let n = instances as usize;
    assert!(
        acc.clarabel_failures + acc.clarabel_reduced <= n / 10,
        "{acc:?}"
    );
    assert!(acc.clarabel_less_accurate <= n / 100, "{acc:?}");
    assert!(acc.infeasible >= n / 20, "{acc:?}");
    assert!(acc.with_state_rows_active >= acc.optimal / 3, "{acc:?}");
}

#[test]
fn threshold_instances_land_on_the_right_side() {
    let mut acc = Agreement::default();
    for seed in 0..200 {
        for kind in [InstanceKind::BarelyFeasible, InstanceKind::BarelyInfeasible] {
            let horizon = 1 + (seed as usize % 6);
            let data = random_instance(seed, horizon, 3, kind);
            let mut ws = workspace_for(&data);
            let s = ws.solve(&data.view(), WarmStart::Cold);
            let expected = if kind == InstanceKind::BarelyFeasible {
                QpStatus::Optimal
            } else {
                QpStatus::Infeasible
            };
            assert_eq!(s.status, expected, "seed {seed} {kind:?}");
            check_against_clarabel(seed, &data, kind, &mut acc);
        }
    }
    assert_agreement("threshold ±1e-7", &acc);
}

#[test]
fn larger_horizons_match_clarabel() {
    let mut acc = Agreement::default();
    for seed in 0..60 {
        let kind = ALL_KINDS[seed as usize % ALL_KINDS.len()];
        let data = random_instance(10_000 + seed, 16 + (seed as usize % 3) * 8, 8, kind);
        check_against_clarabel(seed, &data, kind, &mut acc);
    }
    assert_agreement("N 16..32", &acc);
}

#[test]
fn warm_start_from_the_previous_active_set() {
    let mut cold_total = 0;
    let mut warm_total = 0;
    for seed in 0..300 {
        let (data, _) = random_mixed(seed, 8, 10);
        let qp = data.view();
        let mut ws = workspace_for(&data);
        let cold = ws.solve(&qp, WarmStart::Cold);
        if cold.status != QpStatus::Optimal {
            continue;
        }
        let u_cold = ws.u().to_vec();
        let warm = ws.solve(&qp, WarmStart::Previous);
        assert_eq!(warm.status, QpStatus::Optimal, "seed {seed}");
        assert!(max_abs_diff(ws.u(), &u_cold) <= 1e-9, "seed {seed}");
        assert!(
            rel_diff(warm.objective, cold.objective) <= 1e-12,
            "seed {seed}"
        );
        assert!(
            warm.iterations <= cold.iterations,
            "seed {seed}: {warm:?} vs {cold:?}"
        );
        cold_total += cold.iterations;
        warm_total += warm.iterations;
    }
    eprintln!("same problem: cold {cold_total} iterations, warm {warm_total}");
    assert!(warm_total < cold_total);
}

/// The next MPC step: the same instance with perturbed data, warm-started from the last
/// active set. Not guaranteed fewer iterations per instance, so compared in total.
#[test]
fn warm_start_on_a_perturbed_problem() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut cold_total, mut warm_total, mut solved) = (0, 0, 0);
    for seed in 0..300 {
        let data = random_instance(seed, 6, 8, InstanceKind::Generic);
        let mut ws = workspace_for(&data);
        if ws.solve(&data.view(), WarmStart::Cold).status != QpStatus::Optimal {
            continue;
        }
        let mut next = data.clone();
        next.dx0 += nalgebra::Vector3::from_fn(|_, _| rng.random_range(-1e-3..1e-3));
        for b in &mut next.bounds {
            *b += rng.random_range(0.0..1e-3);
        }
        let warm = ws.solve(&next.view(), WarmStart::Previous);
        let u_warm = ws.u().to_vec();
        let cold = ws.solve(&next.view(), WarmStart::Cold);
        assert_eq!(warm.status, cold.status, "seed {seed}");
        if cold.status == QpStatus::Optimal {
            assert!(max_abs_diff(&u_warm, ws.u()) <= 1e-8, "seed {seed}");
            cold_total += cold.iterations;
            warm_total += warm.iterations;
            solved += 1;
        }
    }
    eprintln!("perturbed ({solved} solved): cold {cold_total} iterations, warm {warm_total}");
    assert!(warm_total < cold_total);
}

/// An infeasibility proof carries over to the next solve from `Previous`: the same
/// problem is answered with no dual step, and the instance 2e-7 looser (feasible) is not
/// refused by it but solved exactly as from cold.
#[test]
fn infeasibility_certificate_answers_the_same_problem_and_not_a_feasible_one() {
    let (mut iterated, mut certified) = (0, 0);
    for seed in 0..300 {
        let horizon = 1 + (seed as usize % 8);
        let bad = random_instance(seed, horizon, 3, InstanceKind::BarelyInfeasible);
        let good = random_instance(seed, horizon, 3, InstanceKind::BarelyFeasible);
        let mut ws = workspace_for(&bad);
        let first = ws.solve(&bad.view(), WarmStart::Cold);
        assert_eq!(first.status, QpStatus::Infeasible, "seed {seed}");
        let again = ws.solve(&bad.view(), WarmStart::Previous);
        assert_eq!(again.status, QpStatus::Infeasible, "seed {seed}");
        if first.iterations > 0 {
            // Not the step-0 rows, which condensing rejects before any dual step.
            iterated += 1;
            if again.iterations == 0 {
                certified += 1;
            }
        }
        let warm = ws.solve(&good.view(), WarmStart::Previous);
        let mut fresh = workspace_for(&good);
        let cold = fresh.solve(&good.view(), WarmStart::Cold);
        assert_eq!(cold.status, QpStatus::Optimal, "seed {seed}");
        assert_eq!(
            warm.status,
            QpStatus::Optimal,
            "seed {seed}: the proof held on a feasible QP"
        );
        assert!(max_abs_diff(ws.u(), fresh.u()) <= 1e-9, "seed {seed}");
    }
    eprintln!("{certified} of {iterated} proofs answered the same problem again");
    assert!(
        iterated >= 200 && certified == iterated,
        "{certified} of {iterated}"
    );
}

/// The next MPC step after an infeasible one: data perturbed both ways, so some become
/// feasible. From `Previous` (the proof tried first) every status and answer is the cold
/// solve's.
#[test]
fn after_an_infeasible_step_warm_answers_are_the_cold_ones() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut steps, mut certified, mut became_feasible) = (0, 0, 0);
    for seed in 0..1500 {
        let (data, _) = random_mixed(seed, 8, 10);
        let mut ws = workspace_for(&data);
        if ws.solve(&data.view(), WarmStart::Cold).status != QpStatus::Infeasible {
            continue;
        }
        let mut next = data.clone();
        let scale = [1e-6, 1e-3, 2e-2][seed as usize % 3];
        next.dx0 += nalgebra::Vector3::from_fn(|_, _| rng.random_range(-scale..scale));
        for b in &mut next.bounds {
            *b += rng.random_range(-scale..scale);
        }
        let warm = ws.solve(&next.view(), WarmStart::Previous);
        let mut fresh = workspace_for(&next);
        let cold = fresh.solve(&next.view(), WarmStart::Cold);
        assert_eq!(warm.status, cold.status, "seed {seed}");
        steps += 1;
        match cold.status {
            QpStatus::Optimal => {
                became_feasible += 1;
                assert!(max_abs_diff(ws.u(), fresh.u()) <= 1e-8, "seed {seed}");
            }
            QpStatus::Infeasible if warm.iterations == 0 && cold.iterations > 0 => certified += 1,
            _ => {}
        }
    }
    eprintln!("{steps} steps after an infeasible one: {certified} answered by the proof, {became_feasible} feasible");
    assert!(steps >= 100 && certified >= steps / 3 && became_feasible >= 10);
}

#[test]
fn contradictory_rows_are_infeasible_well_under_the_cap() {
    for seed in 0..50 {
        let data = random_instance(seed, 8, 6, InstanceKind::Contradictory);
        let mut ws = workspace_for(&data);
        let s = ws.solve(&data.view(), WarmStart::Cold);
        assert_eq!(s.status, QpStatus::Infeasible, "seed {seed}");
        let n = 2 * data.horizon;
        let cap = 10 * (n + ws.numbering().n_constraints()) + 50;
        assert!(
            s.iterations < cap / 10,
            "seed {seed}: {} iterations",
            s.iterations
        );
    }
}

#[test]
fn violated_step_zero_row_is_infeasible() {
    let mut data = random_instance(3, 4, 2, InstanceKind::Generic);
    let n = data.rows[0];
    data.bounds[0] = n[0] * data.dx0[0] + n[1] * data.dx0[1] - 1e-7;
    let mut ws = workspace_for(&data);
    assert_eq!(
        ws.solve(&data.view(), WarmStart::Cold).status,
        QpStatus::Infeasible
    );
    // Clarabel certifies or stops short; it must not call it solved.
    assert_ne!(
        solve_with_clarabel(&data.view()).outcome,
        SolveOutcome::Optimal
    );
}

#[test]
fn edge_cases_match_clarabel() {
    let mut acc = Agreement::default();
    for seed in 0..100 {
        // N = 1.
        let data = random_instance(seed, 1, 4, InstanceKind::Generic);
        check_against_clarabel(seed, &data, InstanceKind::Generic, &mut acc);
        // No state rows.
        let data = random_instance(seed, 5, 0, InstanceKind::Generic);
        check_against_clarabel(seed, &data, InstanceKind::Generic, &mut acc);
        // Every box degenerate: u is fixed.
        let mut data = random_instance(seed, 4, 4, InstanceKind::Generic);
        for j in 0..data.horizon {
            data.input_hi[j] = data.input_lo[j];
        }
        let mut ws = workspace_for(&data);
        let s = ws.solve(&data.view(), WarmStart::Cold);
        if s.status == QpStatus::Optimal {
            let fixed: Vec<f64> = data.input_lo.iter().flatten().copied().collect();
            assert!(max_abs_diff(ws.u(), &fixed) <= 1e-12, "seed {seed}");
        }
        check_expecting(
            Solver::ActiveSet,
            seed,
            &data,
            InstanceKind::DegenerateBox,
            None,
            &mut acc,
        );
    }
    assert_agreement("edge cases", &acc);
}

#[test]
fn solves_of_one_size_do_not_allocate() {
    let first = random_instance(1, 6, 8, InstanceKind::Generic);
    let mut ws = workspace_for(&first);
    let before = ws.capacities();
    for seed in 0..50 {
        let kind = ALL_KINDS[seed as usize % ALL_KINDS.len()];
        let data = random_instance(seed, 6, 8, kind);
        ws.solve(&data.view(), WarmStart::Cold);
        ws.solve(&data.view(), WarmStart::Previous);
        let junk: Vec<usize> = (0..200).collect();
        ws.solve(&data.view(), WarmStart::Given(&junk));
        assert_eq!(ws.capacities(), before, "seed {seed}");
    }
}

#[test]
fn given_warm_sets_with_junk_still_solve() {
    for seed in 0..100 {
        let (data, _) = random_mixed(seed, 6, 8);
        let mut ws = workspace_for(&data);
        let cold = ws.solve(&data.view(), WarmStart::Cold);
        let u_cold = ws.u().to_vec();
        // Every constraint, twice, and out-of-range ids: dependent and inconsistent sets.
        let total = ws.numbering().n_constraints();
        let junk: Vec<usize> = (0..total)
            .chain(0..total)
            .chain([total, total + 7])
            .collect();
        let warm = ws.solve(&data.view(), WarmStart::Given(&junk));
        assert_eq!(warm.status, cold.status, "seed {seed}");
        if cold.status == QpStatus::Optimal {
            assert!(max_abs_diff(ws.u(), &u_cold) <= 1e-8, "seed {seed}");
        }
    }
}

#[test]
fn constraint_numbering_round_trips() {
    let numbering: ConstraintNumbering = ConstraintNumbering {
        horizon: 5,
        rows_per_step: 3,
    };
    for id in 0..numbering.n_constraints() {
        let c = numbering.decode(id).expect("in range");
        assert_eq!(numbering.encode(c), id);
    }
    assert_eq!(numbering.decode(numbering.n_constraints()), None);
    assert_eq!(
        numbering.decode(numbering.n_state_rows() + 5),
        Some(Constraint::InputLower {
            step: 1,
            component: 0
        })
    );
}

/// Seconds per call of `f`: the fastest of `batches` batches of `reps` calls, so that
/// time descheduled on a loaded machine drops out.
fn fastest_per_call(batches: usize, reps: usize, mut f: impl FnMut()) -> f64 {
    use std::time::Instant;
    (0..batches)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_secs_f64() / reps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// Rough single-solve timings against Clarabel (run with `-- --ignored --nocapture`,
/// ideally `--release`). Prints only.
#[test]
#[ignore]
fn timing_against_clarabel() {
    use super::reference::clarabel_solver;
    use clarabel::solver::IPSolver;
    for horizon in [4, 16] {
        let (mut ours_cold, mut ours_warm, mut clarabel, mut count) = (0.0, 0.0, 0.0, 0);
        let (mut it_cold, mut active) = (0, 0);
        for seed in 0..100 {
            let data = random_instance(seed, horizon, 8, InstanceKind::Generic);
            let qp = data.view();
            let mut ws = workspace_for(&data);
            let s = ws.solve(&qp, WarmStart::Cold);
            if s.status != QpStatus::Optimal {
                continue;
            }
            it_cold += s.iterations;
            active += ws.active_set().len();
            ours_cold += fastest_per_call(20, 10, || {
                ws.solve(&qp, WarmStart::Cold);
            });
            ours_warm += fastest_per_call(20, 10, || {
                ws.solve(&qp, WarmStart::Previous);
            });
            let mut solver = clarabel_solver(&qp).expect("clarabel accepts the data");
            clarabel += fastest_per_call(5, 2, || solver.solve());
            count += 1;
        }
        let c = count as f64;
        eprintln!(
            "N={horizon}, 8 rows/step, {count} optimal instances: ours cold {:.2} µs ({:.1} it), \
             warm from its own active set {:.2} µs (0 it), clarabel solve {:.1} µs; mean active {:.1}",
            1e6 * ours_cold / c,
            it_cold as f64 / c,
            1e6 * ours_warm / c,
            1e6 * clarabel / c,
            active as f64 / c
        );
    }
}
