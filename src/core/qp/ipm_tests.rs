//! The Riccati interior-point method with its polish against Clarabel on the uncondensed
//! QP, judged as the active-set method is ([`super::agreement`]).

use super::agreement::{assert_agreement, check_expecting, expected_status, Agreement, Solver};
use super::interior_point::{InteriorPoint, IpmSettings};
use super::random::{random_instance, random_mixed, InstanceKind, ALL_KINDS};
use super::QpStatus;

fn agree(label: &str, seeds: std::ops::Range<u64>, max_n: usize, max_rows: usize) -> Agreement {
    let mut acc = Agreement::default();
    for seed in seeds {
        let (data, kind) = random_mixed(seed, max_n, max_rows);
        check_expecting(
            Solver::Riccati,
            seed,
            &data,
            kind,
            expected_status(&data, kind),
            &mut acc,
        );
    }
    assert_agreement(label, &acc);
    acc
}

#[test]
fn matches_clarabel_on_random_instances() {
    let acc = agree("riccati, mixed N ≤ 8", 0..1200, 8, 10);
    assert!(acc.infeasible >= 60, "{acc:?}");
    assert!(acc.with_state_rows_active >= acc.optimal / 3, "{acc:?}");
}

#[test]
fn matches_clarabel_on_long_horizons() {
    agree("riccati, mixed N ≤ 64", 5000..5150, 64, 4);
}

#[test]
fn every_kind_gets_the_status_its_construction_guarantees() {
    for (i, &kind) in ALL_KINDS.iter().enumerate() {
        for seed in 0..20u64 {
            let data = random_instance(seed * 31 + i as u64, 10, 3, kind);
            let mut ws = InteriorPoint::new(10, 3, IpmSettings::default());
            let s = ws.solve(&data.view());
            let want = expected_status(&data, kind).expect("3 rows per step");
            assert_eq!(s.status, want, "{kind:?} seed {seed}: {s:?}");
            if want == QpStatus::Infeasible {
                assert!(
                    s.iterations < IpmSettings::default().max_iter,
                    "{kind:?} {s:?}"
                );
            }
        }
    }
}

#[test]
fn solves_of_one_size_do_not_allocate() {
    let first = random_instance(1, 12, 5, InstanceKind::Generic);
    let mut ws = InteriorPoint::new(12, 5, IpmSettings::default());
    ws.solve(&first.view());
    let before = ws.capacities();
    for seed in 0..60 {
        let kind = ALL_KINDS[seed as usize % ALL_KINDS.len()];
        let data = random_instance(seed, 12, 5, kind);
        ws.solve(&data.view());
        assert_eq!(ws.capacities(), before, "seed {seed}");
    }
}
