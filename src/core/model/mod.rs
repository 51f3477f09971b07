//! The motion models beyond the thesis's unicycle ([`super::unicycle`]), one file a model
//! (docs/ one page a model): its state and input, its exact flow under a zero-order-hold
//! input (or a validated enclosure of it), its Jacobians and a sound Lagrange-remainder
//! bound over boxes of its states and inputs, the bounds a planner linearising it needs.
//! [`Model`] is the one interface they all give, the unicycle's included ([`unicycle`]).
//! The QP solvers are generic over the state and input sizes (`core::qp`); `core::generic`
//! plans any model through this interface, the thesis's unicycle keeping its own planner.

pub mod ackermann;
pub mod omni;
pub mod unicycle;
pub mod unicycle_dynamic;

use nalgebra::{SMatrix, SVector};

use super::interval::Interval;

/// A box of states and inputs, one interval a component (a component a model's flow is
/// affine in may be left as anything: it does not enter the remainder).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Boxes<const NX: usize, const NU: usize> {
    pub state: [Interval; NX],
    pub input: [Interval; NU],
}

/// What a motion model gives a planner: NX states, the position (x, y) first, and NU
/// inputs held constant over a step of h seconds (zero-order hold).
pub trait Model<const NX: usize, const NU: usize> {
    /// Its `config.model` kind.
    const KIND: &'static str;
    /// What one [`Model::flow`] costs, in updates of a sample's coefficients in a 5-state
    /// set: how `POST /v1/verify` weighs its flows against its work limit (a closed form is
    /// a few; the dynamic unicycle's Taylor model, measured, about 40).
    const FLOW_WORK: u64 = 4;

    /// φ(x, u) after h seconds: the exact flow, or the centre of a validated enclosure of
    /// it whose half-widths [`Model::flow_widths`] gives.
    fn flow(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>, h: f64) -> SVector<f64, NX> {
        self.flow_and_jacobians(x, u, h).0
    }

    /// Half-widths w with the exact flow in [φ − w, φ + w]: zero for a closed form (whose
    /// rounding the remainder bounds' inflation covers).
    fn flow_widths(&self, _x: &SVector<f64, NX>, _u: &SVector<f64, NU>, _h: f64) -> [f64; NX] {
        [0.0; NX]
    }

    /// φ(x, u) with A = ∂φ/∂x and B = ∂φ/∂u at (x, u); φ is [`Model::flow`]'s.
    #[allow(clippy::type_complexity)]
    fn flow_and_jacobians(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        h: f64,
    ) -> (SVector<f64, NX>, SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>);

    /// Per state component, a bound on |φ(x, u) − φ(x̄, ū) − A (x − x̄) − B (u − ū)| for every
    /// (x, u) of `boxes` hulled with the expansion point `at` = (x̄, ū): the Lagrange
    /// remainder of the first-order expansion, sound for `sound` and `tight`.
    fn remainder_bound(
        &self,
        boxes: &Boxes<NX, NU>,
        at: (&SVector<f64, NX>, &SVector<f64, NU>),
        h: f64,
    ) -> [f64; NX];

    /// A box holding every state one step of h reaches from the state box under the input
    /// box, for the components the remainder bounds read (the heading and any speeds; the
    /// position, which no bound reads, may be [`Interval::WHOLE`]): the ranges of the next
    /// predicted step's bound.
    fn next_ranges(&self, state: &[Interval; NX], input: &[Interval; NU], h: f64)
        -> [Interval; NX];

    /// A box holding every state at every instant of a step of h from the state box under
    /// the input box (the heading the footprint turns through between the samples, the speeds
    /// of [`Model::position_acceleration`]). The default, the hull of both ends, holds for a
    /// model whose non-position states move linearly within a step (θ + ωτ, v + aτ).
    fn step_ranges(
        &self,
        state: &[Interval; NX],
        input: &[Interval; NU],
        h: f64,
    ) -> [Interval; NX] {
        let next = self.next_ranges(state, input, h);
        std::array::from_fn(|i| state[i].hull(&next[i]))
    }

    /// The state component input i is the rate of (ẋ_s = u_i), if any: the dynamic
    /// unicycle's a of v and α of ω. The `tight` trust regions of `core::generic::planner`
    /// read it: no more of such an input is useful than moves its state across its bound
    /// over the horizon.
    fn rate_of(&self, _input: usize) -> Option<usize> {
        None
    }

    /// A bound on |p̈|, the acceleration of the position, over states in `ranges` (those of
    /// [`Model::step_ranges`]) and inputs in `input`: a step then strays at most h²|p̈|/8
    /// beyond the chord between its own ends (`core::swept`, the swept rows of
    /// `core::generic`).
    fn position_acceleration(&self, ranges: &[Interval; NX], input: &[Interval; NU]) -> f64;
}

/// The bulge of a step of h over the boxes: h²·|p̈|/8 ([`Model::position_acceleration`] over
/// [`Model::step_ranges`]), inflated by a relative 1e-9 for rounding as `core::swept::bulge`.
pub fn step_bulge<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    state: &[Interval; NX],
    input: &[Interval; NU],
    h: f64,
) -> f64 {
    let ranges = model.step_ranges(state, input, h);
    let b = h * h * model.position_acceleration(&ranges, input) / 8.0;
    b * (1.0 + 1e-9)
}
