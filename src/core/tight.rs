//! The `tight` mode (docs/error-bounds.md): linearise the exact one-step map along a nominal
//! plan, bound the remainder only for a box of inputs around it, and accept a plan only when
//! its inputs lie in the boxes its bounds were computed for. Trust-region iterations shrink
//! the boxes; the one MPC solver is re-used for all of them (data updates only).
//!
//! Soundness, by induction over j: if x_j ∈ X_{k+j} (so θ_j ∈ Θ_j) and u_j ∈ U_j, then
//! φ(x_j, u_j) ∈ A_j X_{k+j} + B_j u_j + e_j ⊕ L_j = X_{k+j+1}.

use super::config::InputBox;
use super::interval::{max_abs_cos_sin, Interval};
use super::mpc::StepModel;
use super::unicycle::{flow_and_jacobians, Input, State};

/// Relative and absolute inflation of every bound, to absorb floating-point rounding.
const INFLATION_REL: f64 = 1e-9;
const INFLATION_ABS: f64 = 1e-12;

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

/// The remainder bound [ℓ_x, ℓ_y] of the first-order expansion of φ at z̄ = (θ̄, v̄, ω̄)
/// over θ ∈ Θ, v ∈ V, ω ∈ Ω (docs/error-bounds.md: Lagrange form, interval bounds on the second
/// derivatives; the box is hulled with z̄). φ is affine in x and y, so they do not enter.
///
/// With g = v h S(ωh/2) cos ψ, ψ = θ + ωh/2, S = sinc: |S| ≤ 1, |∂S/∂ω| ≤ (h/2)² |ω|/3,
/// |∂²S/∂ω²| ≤ (h/2)²/3, and
/// ℓ_x = ½ v h mc Δθ² + h ms ΔθΔv + v h (S1 ms + mc h/2) ΔθΔω + h (S1 mc + ms h/2) ΔvΔω
///       + ½ v h (S2 mc + S1 ms h + mc h²/4) Δω²; ℓ_y exchanges mc and ms.
pub fn remainder_bound(
    theta: Interval,
    v: Interval,
    w: Interval,
    at: (f64, f64, f64),
    h: f64,
) -> [f64; 2] {
    let ww = w.hull(&Interval::point(at.2));
    Remainder::new(
        theta,
        v,
        w,
        at,
        Interval::new(0.5 * h * ww.lo, 0.5 * h * ww.hi),
    )
    .at(h)
}

/// [`remainder_bound`] for every step length τ ∈ [0, `tau_max`] at once: the heading
/// ψ = θ + ωτ/2 is bounded over the whole range (θ + [min(0, ω) τ_max/2, max(0, ω) τ_max/2]),
/// a superset of each τ's own, so [`Remainder::at`] of any such τ is a valid bound; the
/// maxima of |cos ψ| and |sin ψ| are then computed once (the failure continuations of
/// `fail_safe` need one bound per sample of one trajectory).
pub fn remainder_up_to(
    theta: Interval,
    v: Interval,
    w: Interval,
    at: (f64, f64, f64),
    tau_max: f64,
) -> Remainder {
    let ww = w.hull(&Interval::point(at.2));
    let half = 0.5 * tau_max.max(0.0);
    let turn = Interval::new(half * ww.lo.min(0.0), half * ww.hi.max(0.0));
    Remainder::new(theta, v, w, at, turn)
}

/// The remainder bound of [`remainder_bound`] with the step length left free: the
/// distances of the box from the expansion point and the maxima of |cos ψ|, |sin ψ|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Remainder {
    d_th: f64,
    d_v: f64,
    d_w: f64,
    vm: f64,
    wm: f64,
    mc: f64,
    ms: f64,
}

impl Remainder {
    /// Over θ ∈ Θ, v ∈ V, ω ∈ Ω hulled with z̄, and ψ ∈ Θ + `turn`.
    fn new(theta: Interval, v: Interval, w: Interval, at: (f64, f64, f64), turn: Interval) -> Self {
        let (th0, v0, w0) = at;
        let th = theta.hull(&Interval::point(th0));
        let vv = v.hull(&Interval::point(v0));
        let ww = w.hull(&Interval::point(w0));
        let psi = th.add(&turn);
        let (mc, ms) = max_abs_cos_sin(&psi);
        Self {
            d_th: th.max_distance_from(th0),
            d_v: vv.max_distance_from(v0),
            d_w: ww.max_distance_from(w0),
            vm: vv.mag(),
            wm: ww.mag(),
            mc,
            ms,
        }
    }

    /// [ℓ_x, ℓ_y] for step length `h` (valid for the h the heading range was made for).
    pub fn at(&self, h: f64) -> [f64; 2] {
        let Self {
            d_th,
            d_v,
            d_w,
            vm,
            wm,
            mc,
            ms,
        } = *self;
        let q = 0.25 * h * h;
        let (s1, s2) = (q * wm / 3.0, q / 3.0);
        let bound = |c: f64, s: f64| {
            0.5 * vm * h * c * d_th * d_th
                + h * s * d_th * d_v
                + vm * h * (s1 * s + c * h / 2.0) * d_th * d_w
                + h * (s1 * c + s * h / 2.0) * d_v * d_w
                + 0.5 * vm * h * (s2 * c + s1 * s * h + c * h * h / 4.0) * d_w * d_w
        };
        let inflate = |x: f64| x * (1.0 + INFLATION_REL) + INFLATION_ABS;
        [inflate(bound(mc, ms)), inflate(bound(ms, mc))]
    }
}

/// Everything the QP of one trust-region iteration needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearisation {
    /// Delta models dx_{j+1} = A_j dx_j + B_j du_j + c_j about (x*, u*), j = 0..N−1.
    pub models: Vec<StepModel>,
    /// Bounds on du_j = u_j − u*.
    pub boxes: Vec<InputBox>,
    /// Half-widths of L_{k+j}, j = 0..N (the last one under the last box, for reporting).
    pub model_error: Vec<State>,
    /// The θ ranges Θ_j of the tube, j = 0..N.
    pub theta: Vec<Interval>,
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

/// Linearises φ along the nominal plan from the centre x_k, and bounds the remainder over
/// the tube's θ ranges and the boxes (docs/error-bounds.md, `tight`, "What it computes").
pub fn linearise(
    x_k: &State,
    theta_radius: f64,
    x_op: &State,
    u_op: &Input,
    nominal: &[Input],
    abs_boxes: &[(Input, Input)],
    h: f64,
) -> Linearisation {
    let n = nominal.len();
    let mut models = Vec::with_capacity(n);
    let mut model_error = Vec::with_capacity(n + 1);
    let mut theta = Vec::with_capacity(n + 1);
    let mut xbar = *x_k;
    let mut th = Interval::centered(x_k[2], theta_radius);
    for j in 0..n {
        // The nominal input is kept inside its box, so the expansion point is in the box.
        let (lo, hi) = abs_boxes[j];
        let ubar = Input::new(
            nominal[j][0].clamp(lo[0], hi[0]),
            nominal[j][1].clamp(lo[1], hi[1]),
        );
        let (next, a, b) = flow_and_jacobians(&xbar, &ubar, h);
        let e = next - a * xbar - b * ubar;
        // In delta coordinates about (x*, u*): c_j = A_j x* + B_j u* + e_j − x*.
        models.push(StepModel {
            a,
            b,
            offset: a * x_op + b * u_op + e - x_op,
        });
        let l = remainder_bound(
            th,
            Interval::new(lo[0], hi[0]),
            Interval::new(lo[1], hi[1]),
            (xbar[2], ubar[0], ubar[1]),
            h,
        );
        model_error.push(State::new(l[0], l[1], 0.0));
        theta.push(th);
        th = th.add(&Interval::new(h * lo[1], h * hi[1]));
        xbar = next;
    }
    // L_{k+N} is not used by the MPC; report the bound a further step under the last box.
    let last = abs_boxes.last().copied().unwrap_or((*u_op, *u_op));
    let ulast = nominal.last().copied().unwrap_or(*u_op);
    let l = remainder_bound(
        th,
        Interval::new(last.0[0], last.1[0]),
        Interval::new(last.0[1], last.1[1]),
        (
            xbar[2],
            ulast[0].clamp(last.0[0], last.1[0]),
            ulast[1].clamp(last.0[1], last.1[1]),
        ),
        h,
    );
    model_error.push(State::new(l[0], l[1], 0.0));
    theta.push(th);
    Linearisation {
        models,
        boxes: delta_boxes(abs_boxes, u_op),
        model_error,
        theta,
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
pub fn shift_plan(controls: &[Input]) -> Vec<Input> {
    let mut next: Vec<Input> = controls.iter().skip(1).copied().collect();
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
