//! The MPC QP in its original, uncondensed form: simulation, objective and violations
//! evaluated on the states directly, and a Clarabel solve of z = [dx_0..dx_N, du_0..du_{N−1}]
//! with the dynamics as equality rows. The test oracle of the condensed dual solver; it
//! shares no code with [`super::condense`] or [`super::active_set`].

use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::SVector;

use super::MpcQp;
use crate::core::conic::{classify, SolveOutcome, Triplets};

/// dx_0..dx_N under u = (du_0..du_{N−1}).
pub fn simulate<const NX: usize, const NU: usize>(
    qp: &MpcQp<'_, NX, NU>,
    u: &[f64],
) -> Vec<SVector<f64, NX>> {
    let mut x = Vec::with_capacity(qp.horizon + 1);
    x.push(qp.dx0);
    for j in 0..qp.horizon {
        let du = SVector::<f64, NU>::from_column_slice(&u[NU * j..NU * (j + 1)]);
        x.push(qp.a[j] * x[j] + qp.b[j] * du + qp.c[j]);
    }
    x
}

/// The objective of the module docs at u, from the simulated states.
pub fn objective<const NX: usize, const NU: usize>(qp: &MpcQp<'_, NX, NU>, u: &[f64]) -> f64 {
    let x = simulate(qp, u);
    let mut f = 0.0;
    for (j, xj) in x.iter().enumerate() {
        let (w, q) = (qp.w[j], qp.q[j]);
        f += w[0] * xj[0] * xj[0] + w[1] * xj[1] * xj[1] + q[0] * xj[0] + q[1] * xj[1];
    }
    for j in 0..qp.horizon {
        let du = &u[NU * j..NU * (j + 1)];
        let mut input = qp.r[0] * du[0] * du[0];
        for i in 1..NU {
            input += qp.r[i] * du[i] * du[i];
        }
        f += input;
    }
    f
}

/// Largest violation over every row (normalised to |a| = 1) and box bound at u.
pub fn max_violation<const NX: usize, const NU: usize>(qp: &MpcQp<'_, NX, NU>, u: &[f64]) -> f64 {
    let x = simulate(qp, u);
    let mut v = f64::NEG_INFINITY;
    for j in 0..=qp.horizon {
        for r in 0..qp.rows_per_step {
            let k = j * qp.rows_per_step + r;
            let a = qp.rows[k];
            let s = a[0].hypot(a[1]).max(f64::MIN_POSITIVE);
            v = v.max((a[0] * x[j][0] + a[1] * x[j][1] - qp.bounds[k]) / s);
        }
    }
    for j in 0..qp.horizon {
        for k in 0..NU {
            v = v.max(u[NU * j + k] - qp.input_hi[j][k]);
            v = v.max(qp.input_lo[j][k] - u[NU * j + k]);
        }
    }
    for e in qp.extra {
        let j = e.step;
        let du = |j: usize| std::array::from_fn(|k| u[NU * j + k]);
        let here = if j < qp.horizon { du(j) } else { [0.0; NU] };
        let before = if j > 0 { du(j - 1) } else { [0.0; NU] };
        let dx: [f64; NX] = std::array::from_fn(|i| x[j][i]);
        v = v.max(-e.room(dx, here, before));
    }
    v
}

/// Clarabel's answer on the uncondensed QP.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSolution {
    pub outcome: SolveOutcome,
    /// Clarabel reached its full accuracy (`Solved`, not `AlmostSolved`).
    pub full_accuracy: bool,
    /// du_0..du_{N−1} (empty unless optimal).
    pub u: Vec<f64>,
    /// ½z'Pz + q'z, the objective of the module docs.
    pub objective: f64,
}

/// Solves `qp` with Clarabel (tolerances 1e-10, presolve off, as the planner does).
pub fn solve_with_clarabel<const NX: usize, const NU: usize>(
    qp: &MpcQp<'_, NX, NU>,
) -> ReferenceSolution {
    let failed = ReferenceSolution {
        outcome: SolveOutcome::SolverFailure,
        full_accuracy: false,
        u: Vec::new(),
        objective: f64::NAN,
    };
    let Some(mut solver) = clarabel_solver(qp) else {
        return failed;
    };
    solver.solve();
    let sol = &solver.solution;
    let outcome = classify(sol.status);
    if outcome != SolveOutcome::Optimal {
        return ReferenceSolution { outcome, ..failed };
    }
    ReferenceSolution {
        outcome,
        full_accuracy: sol.status == SolverStatus::Solved,
        u: sol.x[NX * (qp.horizon + 1)..].to_vec(),
        objective: sol.obj_val,
    }
}

/// A Clarabel solver of the uncondensed QP (`None` if Clarabel rejects the data).
pub fn clarabel_solver<const NX: usize, const NU: usize>(
    qp: &MpcQp<'_, NX, NU>,
) -> Option<DefaultSolver<f64>> {
    let nh = qp.horizon;
    let rps = qp.rows_per_step;
    let ix = |j: usize| NX * j;
    let iu = |j: usize| NX * (nh + 1) + NU * j;
    let n_vars = NX * (nh + 1) + NU * nh;

    let mut p = Triplets::with_capacity((2 + NU) * nh + 2);
    let mut q = vec![0.0; n_vars];
    for j in 0..=nh {
        for i in 0..2 {
            p.push(ix(j) + i, ix(j) + i, 2.0 * qp.w[j][i]);
            q[ix(j) + i] = qp.q[j][i];
        }
    }
    for j in 0..nh {
        for i in 0..NU {
            p.push(iu(j) + i, iu(j) + i, 2.0 * qp.r[i]);
        }
    }

    let n_eq = NX * (nh + 1);
    let n_ineq = rps * (nh + 1) + 2 * NU * nh + qp.extra.len();
    let mut a = Triplets::with_capacity(
        NX + NX * (1 + NX + NU) * nh
            + 2 * rps * (nh + 1)
            + 2 * NU * nh
            + (NX + 2 * NU) * qp.extra.len(),
    );
    let mut b = vec![0.0; n_eq + n_ineq];
    for i in 0..NX {
        a.push(i, ix(0) + i, 1.0);
        b[i] = qp.dx0[i];
    }
    for j in 0..nh {
        let r0 = NX + NX * j;
        for i in 0..NX {
            a.push(r0 + i, ix(j + 1) + i, 1.0);
            for l in 0..NX {
                a.push(r0 + i, ix(j) + l, -qp.a[j][(i, l)]);
            }
            for l in 0..NU {
                a.push(r0 + i, iu(j) + l, -qp.b[j][(i, l)]);
            }
            b[r0 + i] = qp.c[j][i];
        }
    }
    let mut row = n_eq;
    for j in 0..=nh {
        for r in 0..rps {
            let k = j * rps + r;
            let n = qp.rows[k];
            let s = n[0].hypot(n[1]);
            let s = if s > 0.0 { s } else { 1.0 };
            a.push(row, ix(j), n[0] / s);
            a.push(row, ix(j) + 1, n[1] / s);
            b[row] = qp.bounds[k] / s;
            row += 1;
        }
    }
    for j in 0..nh {
        for k in 0..NU {
            a.push(row, iu(j) + k, 1.0);
            b[row] = qp.input_hi[j][k];
            a.push(row + 1, iu(j) + k, -1.0);
            b[row + 1] = -qp.input_lo[j][k];
            row += 2;
        }
    }
    // Rows over (dx_j, du_j, du_{j−1}), as the condensing reads them (`ExtraRow`).
    for e in qp.extra {
        let j = e.step;
        let mut push = |col: usize, c: f64| {
            if c != 0.0 {
                a.push(row, col, c);
            }
        };
        for i in 0..NX {
            push(ix(j) + i, e.state[i]);
        }
        for i in 0..NU {
            if j < nh {
                push(iu(j) + i, e.input[i]);
            }
            if j > 0 {
                push(iu(j - 1) + i, e.previous[i]);
            }
        }
        b[row] = e.bound;
        row += 1;
    }
    let cones = [
        SupportedConeT::ZeroConeT(n_eq),
        SupportedConeT::NonnegativeConeT(n_ineq),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .presolve_enable(false)
        .build()
        .expect("static settings are valid");
    let p = p.into_csc(n_vars, n_vars);
    let a = a.into_csc(n_eq + n_ineq, n_vars);
    DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()
}
