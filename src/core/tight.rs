//! The `tight` mode (docs/error-bounds.md): linearise the exact one-step map along a nominal
//! plan, bound the remainder only for a box of inputs around it, and accept a plan only when
//! its inputs lie in the boxes its bounds were computed for. Trust-region iterations shrink
//! the boxes; the one MPC solver is re-used for all of them (data updates only).
//!
//! Soundness, by induction over j: if x_j ∈ X_{k+j} (so θ_j ∈ Θ_j) and u_j ∈ U_j, then
//! φ(x_j, u_j) ∈ A_j X_{k+j} + B_j u_j + e_j ⊕ L_j = X_{k+j+1}.

use nalgebra::SVector;

use super::config::InputBox;
use super::interval::Interval;
use super::model::unicycle::Unicycle;
use super::model::{Boxes, Model};
use super::mpc::StepModel;
use super::unicycle::{Input, State};

/// Trust-region fractions at the first step (no warm start) and after a warm start whose
/// guess and check failed.
pub const FIRST_SCHEDULE: [f64; 6] = [1.0, 0.5, 0.5, 0.2, 0.05, 0.01];
pub const WARM_SCHEDULE: [f64; 2] = [0.5, 0.01];
/// The refinement about an accepted guess: trust regions shrinking five-fold, each tried
/// first with a guess over boxes of `REFINE_GUESS_RATIO` of it. Measured on the 16 presets
/// (RESULTS.md): two stages leave up to 2 mm of e_p to the L = 0 floor, three 0.4 mm.
pub const REFINE_SCHEDULE: [f64; 3] = [0.2, 0.04, 0.008];
pub const REFINE_GUESS_RATIO: f64 = 0.2;

/// Guess and check (docs/error-bounds.md, "Guess and check"): the QPs tried at most, the
/// trust region the guessed plans are held to (the whole of U would let a plan linearised
/// about a stopped vehicle drive into a wall it cannot turn away from), the boxes of the
/// first guess, and how far a guess grows past the bound it missed.
pub const GUESS_QPS: usize = 3;
pub const GUESS_BOX_FRACTION: f64 = 0.5;
pub const GUESS_SEED_FRACTION: f64 = 0.05;
pub const GUESS_GROWTH: f64 = 1.5;

/// Within this (m, or units of the inputs) a row or a trust-region face counts as active:
/// far above rounding, and above Clarabel's interior-point answers too (about 1e-6 in u),
/// so that both solvers take the same refinement decisions.
pub const ACTIVE_TOL: f64 = 1e-5;

/// Everything the QP of one trust-region iteration needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearisation {
    /// Delta models dx_{j+1} = A_j dx_j + B_j du_j + c_j about (x*, u*), j = 0..N−1.
    pub models: Vec<StepModel>,
    /// Bounds on du_j = u_j − u*.
    pub boxes: Vec<InputBox>,
    /// Half-widths of L_{k+j}, j = 0..N (the last one under the last box, for reporting).
    pub model_error: Vec<State>,
    /// The state ranges of the tube, j = 0..N (the position unbounded: no bound reads it).
    pub ranges: Vec<[Interval; 3]>,
}

impl Linearisation {
    /// The θ range Θ_j of the tube.
    pub fn theta(&self, j: usize) -> Interval {
        self.ranges[j][2]
    }
}

/// The trust-region boxes U_j = [ū_j − s, ū_j + s] ∩ (u* + U), absolute, s the step of
/// `fraction` ([`InputBox::trust_step`]; f·(dv_max, dω_max) for the thesis's U).
pub fn boxes(
    nominal: &[Input],
    u_op: &Input,
    limits: &InputBox,
    fraction: f64,
) -> Vec<(Input, Input)> {
    let (lo_u, hi_u) = (u_op + limits.lo, u_op + limits.hi);
    let step = limits.trust_step(fraction);
    nominal
        .iter()
        .map(|u| {
            let u = Input::new(u[0].clamp(lo_u[0], hi_u[0]), u[1].clamp(lo_u[1], hi_u[1]));
            let lo = Input::new((u[0] - step[0]).max(lo_u[0]), (u[1] - step[1]).max(lo_u[1]));
            let hi = Input::new((u[0] + step[0]).min(hi_u[0]), (u[1] + step[1]).min(hi_u[1]));
            (lo, hi)
        })
        .collect()
}

/// A model linearised along a nominal plan ([`linearise_model`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelLinearisation<const NX: usize, const NU: usize> {
    /// Delta models dx_{j+1} = A_j dx_j + B_j du_j + c_j about (x*, u*), j = 0..N−1.
    pub models: Vec<StepModel<NX, NU>>,
    /// Half-widths of L_{k+j}, j = 0..N (the last one under the last box, for reporting).
    pub model_error: Vec<SVector<f64, NX>>,
    /// The ranges of X_{k+j}'s states the bounds hold over, j = 0..N.
    pub ranges: Vec<[Interval; NX]>,
    /// The nominal's states x̄_j from x_k (the expansion points), j = 0..N.
    pub centres: Vec<SVector<f64, NX>>,
}

/// Linearises any model's flow along the nominal plan from the centre x_k, and bounds the
/// remainder over the tube's ranges and the absolute boxes (docs/error-bounds.md, `tight`,
/// "What it computes"): the ranges start at `start` (those of X_k) and move by the model's
/// [`Model::next_ranges`] under each box, so by induction over j every state of X_{k+j}
/// lies in them whenever the inputs lie in the boxes.
pub fn linearise_model<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    x_k: &SVector<f64, NX>,
    start: [Interval; NX],
    (x_op, u_op): (&SVector<f64, NX>, &SVector<f64, NU>),
    nominal: &[SVector<f64, NU>],
    abs_boxes: &[(SVector<f64, NU>, SVector<f64, NU>)],
    h: f64,
) -> ModelLinearisation<NX, NU> {
    let n = nominal.len();
    let mut lin = ModelLinearisation {
        models: Vec::with_capacity(n),
        model_error: Vec::with_capacity(n + 1),
        ranges: Vec::with_capacity(n + 1),
        centres: Vec::with_capacity(n + 1),
    };
    // The nominal input is kept inside its box, so the expansion point is in the box.
    let clamp = |u: &SVector<f64, NU>, (lo, hi): &(SVector<f64, NU>, SVector<f64, NU>)| {
        SVector::<f64, NU>::from_fn(|i, _| u[i].clamp(lo[i], hi[i]))
    };
    let intervals = |(lo, hi): &(SVector<f64, NU>, SVector<f64, NU>)| -> [Interval; NU] {
        std::array::from_fn(|i| Interval::new(lo[i], hi[i]))
    };
    let mut xbar = *x_k;
    let mut ranges = start;
    for (u, bx) in nominal.iter().zip(abs_boxes) {
        let ubar = clamp(u, bx);
        let (next, a, b) = model.flow_and_jacobians(&xbar, &ubar, h);
        let e = next - a * xbar - b * ubar;
        // In delta coordinates about (x*, u*): c_j = A_j x* + B_j u* + e_j − x*.
        lin.models.push(StepModel {
            a,
            b,
            offset: a * x_op + b * u_op + e - x_op,
        });
        let input = intervals(bx);
        let state = ranges;
        let l = model.remainder_bound(&Boxes { state, input }, (&xbar, &ubar), h);
        lin.model_error.push(SVector::from(l));
        lin.ranges.push(ranges);
        lin.centres.push(xbar);
        ranges = model.next_ranges(&ranges, &input, h);
        xbar = next;
    }
    // L_{k+N} is not used by the MPC; report the bound a further step under the last box.
    let last = abs_boxes.last().copied().unwrap_or((*u_op, *u_op));
    let ulast = clamp(nominal.last().unwrap_or(u_op), &last);
    let boxes = Boxes {
        state: ranges,
        input: intervals(&last),
    };
    lin.model_error.push(SVector::from(model.remainder_bound(
        &boxes,
        (&xbar, &ulast),
        h,
    )));
    lin.ranges.push(ranges);
    lin.centres.push(xbar);
    lin
}

/// The unicycle's [`linearise_model`]: Θ_k = θ_k ± `theta_radius` (X_k's heading range),
/// the θ ranges Θ_j reported beside the models.
pub fn linearise(
    x_k: &State,
    theta_radius: f64,
    x_op: &State,
    u_op: &Input,
    nominal: &[Input],
    abs_boxes: &[(Input, Input)],
    h: f64,
) -> Linearisation {
    let start = [
        Interval::WHOLE,
        Interval::WHOLE,
        Interval::centered(x_k[2], theta_radius),
    ];
    let lin = linearise_model(&Unicycle, x_k, start, (x_op, u_op), nominal, abs_boxes, h);
    Linearisation {
        models: lin.models,
        boxes: delta_boxes(abs_boxes, u_op),
        model_error: lin.model_error,
        ranges: lin.ranges,
    }
}

/// Absolute boxes as bounds on du = u − u*.
pub fn delta_boxes(abs_boxes: &[(Input, Input)], u_op: &Input) -> Vec<InputBox> {
    abs_boxes
        .iter()
        .map(|(lo, hi)| InputBox {
            lo: lo - u_op,
            hi: hi - u_op,
        })
        .collect()
}

/// Per step j, the box spanned by the nominal input and the planned one (absolute): the
/// inputs whose remainder a plan linearised along the nominal needs bounded.
pub fn hull_boxes(nominal: &[Input], controls: &[Input]) -> Vec<(Input, Input)> {
    nominal
        .iter()
        .zip(controls)
        .map(|(a, b)| (a.inf(b), a.sup(b)))
        .collect()
}

/// Whether a planned input lies on a face of its trust-region box that is not a face of
/// u* + U: a larger box could let the plan move further (within `tol`).
pub fn presses_trust_region(
    controls: &[Input],
    abs_boxes: &[(Input, Input)],
    u_op: &Input,
    limits: &InputBox,
    tol: f64,
) -> bool {
    let (lo_u, hi_u) = (u_op + limits.lo, u_op + limits.hi);
    controls.iter().zip(abs_boxes).any(|(u, (lo, hi))| {
        (0..2).any(|i| {
            (u[i] - lo[i] <= tol && lo[i] > lo_u[i] + tol)
                || (hi[i] - u[i] <= tol && hi[i] < hi_u[i] - tol)
        })
    })
}

/// Whether the guessed bounds cover the sound ones componentwise at every step the MPC
/// uses (j < N: the last entry only reports a further step).
pub fn covers(guess: &[State], bound: &[State]) -> bool {
    let used = bound.len().saturating_sub(1);
    guess.len() >= used
        && guess
            .iter()
            .zip(bound)
            .take(used)
            .all(|(g, b)| g.iter().zip(b.iter()).all(|(g, b)| g >= b))
}

/// The next guess: the larger of the last guess and the bound it had to cover, grown by
/// [`GUESS_GROWTH`] so that a plan moving a little further is still covered.
pub fn enlarge(guess: &[State], bound: &[State]) -> Vec<State> {
    guess
        .iter()
        .zip(bound)
        .map(|(g, b)| g.sup(b) * GUESS_GROWTH)
        .collect()
}

/// The warm start for the next step: the applied plan shifted by one, its last input
/// repeated (docs/error-bounds.md, "One control step", step 1).
pub fn shift_plan<U: Copy>(controls: &[U]) -> Vec<U> {
    let mut next: Vec<U> = controls.iter().skip(1).copied().collect();
    if let Some(last) = controls.last() {
        next.push(*last);
    }
    next
}

/// A warm start of any length fitted to the horizon: truncated, or padded with its last
/// input (u* when empty).
pub fn fit_warm_start(warm: &[Input], horizon: usize, u_op: &Input) -> Vec<Input> {
    let pad = warm.last().copied().unwrap_or(*u_op);
    (0..horizon)
        .map(|j| warm.get(j).copied().unwrap_or(pad))
        .collect()
}
