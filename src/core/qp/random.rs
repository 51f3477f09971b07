//! Seeded random MPC QPs, reproducible by (seed, N, rows per step, kind): unicycle-like
//! models (identity plus a θ column, B from a heading; with more states or inputs, the
//! shapes of [`random_model`]), walls and half-planes placed
//! around a nominal input so that they bind, and the awkward cases (duplicates, slabs,
//! degenerate boxes, instances ±1e-7 around the feasibility threshold).

use std::f64::consts::PI;

use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::reference::simulate;
use super::MpcQpData;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InstanceKind {
    /// Feasible by construction (a nominal input satisfies every row).
    Generic,
    /// As `Generic` with every entry of A_j and B_j perturbed (not unicycle-shaped).
    GeneralModel,
    /// Row 1 of every step duplicates row 0.
    Duplicates,
    /// Rows 0 and 1 form a slab a·p ∈ [β − width, β] of width 0 or 1e-4.
    Parallel,
    /// Some input components fixed: lo = hi.
    DegenerateBox,
    /// One row 1e-7 looser than the box's reach (the other rows never bind).
    BarelyFeasible,
    /// One row 1e-7 tighter than the box's reach: infeasible.
    BarelyInfeasible,
    /// Rows 0 and 1 of one step contradict each other by 0.01.
    Contradictory,
}

pub const ALL_KINDS: [InstanceKind; 8] = [
    InstanceKind::Generic,
    InstanceKind::GeneralModel,
    InstanceKind::Duplicates,
    InstanceKind::Parallel,
    InstanceKind::DegenerateBox,
    InstanceKind::BarelyFeasible,
    InstanceKind::BarelyInfeasible,
    InstanceKind::Contradictory,
];

/// The step the threshold kinds tighten, and the shift applied there.
const THRESHOLD_SHIFT: f64 = 1e-7;

/// A random instance; `rows_per_step` ≥ 2 for the kinds that pair rows (else they fall
/// back to `Generic`).
pub fn random_instance(
    seed: u64,
    horizon: usize,
    rows_per_step: usize,
    kind: InstanceKind,
) -> MpcQpData {
    random_instance_of::<3, 2>(seed, horizon, rows_per_step, kind)
}

/// One step's (A_j, B_j) about a heading θ: the position driven by the third state (the
/// unicycle's θ column) and by the first input along θ; the third state by the second
/// input; with a third input, the position across θ (an omnidirectional base's v_y); each
/// further state k ≥ 3 integrating input (k − 3) mod NU and driving the position along θ
/// (a second-order model's v and ω). (3, 2) draws what the unicycle-like instances always
/// drew, so their seeds keep their instances.
fn random_model<const NX: usize, const NU: usize>(
    rng: &mut ChaCha8Rng,
    h: f64,
    general: bool,
) -> (SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>) {
    const {
        assert!(
            NX >= 3 && NU >= 2,
            "a position, a heading and two inputs at least"
        )
    };
    let theta: f64 = rng.random_range(-PI..PI);
    let mut aj = SMatrix::<f64, NX, NX>::identity();
    aj[(0, 2)] = rng.random_range(-0.1..0.1);
    aj[(1, 2)] = rng.random_range(-0.1..0.1);
    let mut bj = SMatrix::<f64, NX, NU>::zeros();
    (bj[(0, 0)], bj[(1, 0)], bj[(2, 1)]) = (h * theta.cos(), h * theta.sin(), h);
    if NU >= 3 {
        (bj[(0, 2)], bj[(1, 2)]) = (-h * theta.sin(), h * theta.cos());
    }
    for k in 3..NX {
        bj[(k, (k - 3) % NU)] = h;
        aj[(0, k)] = h * theta.cos();
        aj[(1, k)] = h * theta.sin();
    }
    if general {
        aj += SMatrix::<f64, NX, NX>::from_fn(|_, _| rng.random_range(-0.05..0.05));
        bj += SMatrix::<f64, NX, NU>::from_fn(|_, _| rng.random_range(-0.02..0.02));
    }
    (aj, bj)
}

/// [`random_instance`] for NX states and NU inputs (position first, [`random_model`]'s
/// models): input 0 in [0, 1], the others in [−0.785, 0.785].
pub fn random_instance_of<const NX: usize, const NU: usize>(
    seed: u64,
    horizon: usize,
    rows_per_step: usize,
    kind: InstanceKind,
) -> MpcQpData<NX, NU> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nh = horizon;
    let h = 0.1;
    let general = kind == InstanceKind::GeneralModel;
    let mut a = Vec::with_capacity(nh);
    let mut b = Vec::with_capacity(nh);
    let mut c = Vec::with_capacity(nh);
    for _ in 0..nh {
        let (aj, bj) = random_model::<NX, NU>(&mut rng, h, general);
        a.push(aj);
        b.push(bj);
        c.push(SVector::<f64, NX>::from_fn(|_, _| {
            rng.random_range(-0.01..0.01)
        }));
    }
    let dx0 = SVector::<f64, NX>::from_fn(|i, _| {
        let r = if i < 2 { 0.05 } else { 0.2 };
        rng.random_range(-r..r)
    });
    let mut w: Vec<[f64; 2]> = (0..nh)
        .map(|_| [rng.random_range(0.0..5.0), rng.random_range(0.0..5.0)])
        .collect();
    w.push([rng.random_range(0.0..20.0), rng.random_range(0.0..20.0)]);
    // Linear terms pull the positions outward, so that rows bind.
    let q: Vec<[f64; 2]> = (0..=nh)
        .map(|_| [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)])
        .collect();
    let r: [f64; NU] = std::array::from_fn(|_| rng.random_range(0.01..1.0));
    let lo: [f64; NU] = std::array::from_fn(|k| if k == 0 { 0.0 } else { -0.785 });
    let hi: [f64; NU] = std::array::from_fn(|k| if k == 0 { 1.0 } else { 0.785 });
    let mut input_lo = vec![lo; nh];
    let mut input_hi = vec![hi; nh];
    if kind == InstanceKind::DegenerateBox {
        for j in 0..nh {
            for k in 0..NU {
                if rng.random_bool(0.4) {
                    let v = rng.random_range(input_lo[j][k]..=input_hi[j][k]);
                    input_lo[j][k] = v;
                    input_hi[j][k] = v;
                }
            }
        }
    }

    // A nominal input in the box: the generic rows admit it.
    let u_nom: Vec<f64> = (0..NU * nh)
        .map(|i| {
            let (lo, hi) = (input_lo[i / NU][i % NU], input_hi[i / NU][i % NU]);
            lo + (hi - lo) * rng.random::<f64>()
        })
        .collect();

    let mut data = MpcQpData {
        horizon: nh,
        a,
        b,
        c,
        dx0,
        w,
        q,
        r,
        rows_per_step,
        rows: Vec::with_capacity((nh + 1) * rows_per_step),
        bounds: Vec::with_capacity((nh + 1) * rows_per_step),
        input_lo,
        input_hi,
        extra: Vec::new(),
    };
    let x_nom = simulate(&data.view(), &u_nom);
    let axes = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]];
    let angles: Vec<f64> = (0..rows_per_step)
        .map(|_| rng.random_range(-PI..PI))
        .collect();
    for (j, xj) in x_nom.iter().enumerate() {
        for (slot, &angle) in angles.iter().enumerate() {
            // Walls keep their normal over the horizon; half-planes turn a little.
            let normal = if slot < 4 {
                axes[slot]
            } else {
                let t = angle + 0.05 * j as f64;
                [t.cos(), t.sin()]
            };
            let margin = rng.random_range(0.0..0.03);
            data.rows.push(normal);
            data.bounds
                .push(normal[0] * xj[0] + normal[1] * xj[1] + margin);
        }
    }
    if rows_per_step < 2 {
        return data;
    }
    let rps = rows_per_step;
    match kind {
        InstanceKind::Duplicates => {
            for j in 0..=nh {
                data.rows[j * rps + 1] = data.rows[j * rps];
                data.bounds[j * rps + 1] = data.bounds[j * rps];
            }
        }
        InstanceKind::Parallel => {
            let width = if rng.random_bool(0.5) { 0.0 } else { 1e-4 };
            for j in 1..=nh {
                let n = data.rows[j * rps];
                let at_nom = n[0] * x_nom[j][0] + n[1] * x_nom[j][1];
                data.bounds[j * rps] = at_nom + width;
                data.rows[j * rps + 1] = [-n[0], -n[1]];
                data.bounds[j * rps + 1] = -at_nom;
            }
        }
        InstanceKind::Contradictory => {
            let j = rng.random_range(1..=nh);
            let n = data.rows[j * rps];
            data.rows[j * rps + 1] = [-n[0], -n[1]];
            data.bounds[j * rps + 1] = -data.bounds[j * rps] - 0.01;
        }
        InstanceKind::BarelyFeasible | InstanceKind::BarelyInfeasible => {
            // Other rows out of the box's reach; row 0 of step j* at its reach ± 1e-7.
            let (reach_lo, reach_hi) = box_reach(&data);
            for j in 0..=nh {
                for r in 0..rps {
                    let k = j * rps + r;
                    data.bounds[k] = reach_hi[k] + 0.1;
                }
            }
            let js = rng.random_range(0..=nh);
            let shift = if kind == InstanceKind::BarelyFeasible {
                THRESHOLD_SHIFT
            } else {
                -THRESHOLD_SHIFT
            };
            data.bounds[js * rps] = reach_lo[js * rps] + shift;
        }
        _ => {}
    }
    data
}

/// min and max of a·p_j over the input box, per row (p_j is affine in u, separable).
pub fn box_reach<const NX: usize, const NU: usize>(
    data: &MpcQpData<NX, NU>,
) -> (Vec<f64>, Vec<f64>) {
    let qp = data.view();
    let n = NU * data.horizon;
    let zero = vec![0.0; n];
    let x0 = simulate(&qp, &zero);
    let mut lo: Vec<f64> = Vec::with_capacity(data.rows.len());
    let mut hi: Vec<f64> = Vec::with_capacity(data.rows.len());
    for (k, a) in data.rows.iter().enumerate() {
        let j = k / data.rows_per_step.max(1);
        let v = a[0] * x0[j][0] + a[1] * x0[j][1];
        lo.push(v);
        hi.push(v);
    }
    for i in 0..n {
        let mut e = zero.clone();
        e[i] = 1.0;
        let xe = simulate(&qp, &e);
        let (ulo, uhi) = (data.input_lo[i / NU][i % NU], data.input_hi[i / NU][i % NU]);
        for (k, a) in data.rows.iter().enumerate() {
            let j = k / data.rows_per_step;
            let coef = a[0] * (xe[j][0] - x0[j][0]) + a[1] * (xe[j][1] - x0[j][1]);
            lo[k] += (coef * ulo).min(coef * uhi);
            hi[k] += (coef * ulo).max(coef * uhi);
        }
    }
    (lo, hi)
}

/// An instance with N, rows per step and kind drawn from the seed too (N ≤ `max_horizon`,
/// rows per step ≤ `max_rows`).
pub fn random_mixed(seed: u64, max_horizon: usize, max_rows: usize) -> (MpcQpData, InstanceKind) {
    random_mixed_of::<3, 2>(seed, max_horizon, max_rows)
}

/// [`random_mixed`] for NX states and NU inputs ([`random_instance_of`]).
pub fn random_mixed_of<const NX: usize, const NU: usize>(
    seed: u64,
    max_horizon: usize,
    max_rows: usize,
) -> (MpcQpData<NX, NU>, InstanceKind) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let horizon = rng.random_range(1..=max_horizon);
    let rows = rng.random_range(0..=max_rows);
    let kind = ALL_KINDS[rng.random_range(0..ALL_KINDS.len())];
    (random_instance_of(seed, horizon, rows, kind), kind)
}
