//! Planning any motion model (docs/motion-models.md): the MPC of (4.5) with (5.68)–(5.71)
//! over a [`Model`]'s own states and inputs, the `tight` trust regions of
//! docs/error-bounds.md, and Algorithm 2's closed loop.
//!
//! The service plans the omnidirectional base and the dynamic unicycle here. The thesis's
//! unicycle and the Ackermann car (the unicycle under a steering limit) are planned here too
//! (`Unicycle`, `Ackermann`, with the steering as rows, [`Vehicle::curvature`]), checked
//! against their own tuned planner (`core::planner`: the thesis's (5.47), its `thesis` mode,
//! the guess-and-check steps), which the service keeps for them and their goldens
//! (docs/motion-models.md, "One core"). Every piece here reads the model only through
//! [`Model`] and [`Vehicle`]: the flow and its Jacobians, the remainder bound over the
//! tube's boxes, the ranges the states keep within and between the samples, the bound on the
//! position's acceleration that makes a step's swept set, and how the vehicle stops.
//!
//! | file | job |
//! |---|---|
//! | `mod.rs` | the configuration, [`Vehicle`] |
//! | [`mpc`] | one QP: walls, obstacles and state bounds, tightened by the generators, swept |
//! | [`planner`] | one control step: `sound` (one QP over U) or `tight` (trust regions) |
//! | [`session`] | Algorithm 2: the exact plant, the measurement update, certified fallbacks |

pub mod brake;
pub mod fail_safe;
pub mod mpc;
pub mod passive;
pub mod planner;
pub mod session;
pub mod verify;

use nalgebra::SVector;

use super::config::ErrorBoundMode;
use super::footprint::Footprint;
use super::interval::Interval;
use super::model::ackermann::Ackermann;
use super::model::omni::Omni;
use super::model::unicycle::Unicycle;
use super::model::unicycle_dynamic::UnicycleDynamic;
use super::model::Model;
use brake::BrakeMotion;
use fail_safe::ModelPassive;

/// A bound on one state component over every predicted set (the dynamic unicycle's v and ω):
/// lo ≤ x_i ≤ hi for every state of X_{k+j}, j = 1..N (a constraint of the QP).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateBound {
    pub component: usize,
    pub lo: f64,
    pub hi: f64,
}

/// Everything one step of a model's MPC needs besides the state set and the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelConfig<const NX: usize, const NU: usize> {
    /// h (s).
    pub step: f64,
    /// N.
    pub horizon: usize,
    /// u*: the nominal plan without a warm start, and the point du = u − u* is measured from.
    pub operating_input: SVector<f64, NU>,
    /// U as absolute bounds on u.
    pub lower: SVector<f64, NU>,
    pub upper: SVector<f64, NU>,
    pub state_bounds: Vec<StateBound>,
    /// Position weights W (j < N), the terminal weight (j = N) and the input weights R.
    pub position_weight: [f64; 2],
    pub terminal_weight: [f64; 2],
    pub input_weight: [f64; NU],
    pub footprint: Footprint,
    /// `sound` or `tight` (`thesis` is the unicycle's reading only).
    pub error_bound: ErrorBoundMode,
    /// Limits on consecutive inputs (a velocity-input model's accelerations); `None`: free.
    pub rates: Option<InputRates<NU>>,
    /// Passive safety as a constraint ([`fail_safe`]); `None`: none.
    pub passive: Option<ModelPassive<NU>>,
}

/// Limits on consecutive inputs (docs/acceleration-limits.md, for any velocity-input model):
/// u_j − u_{j−1} ∈ [lo·h, hi·h] componentwise, lo ≤ 0 ≤ hi per second (m/s², rad/s²); the
/// first input is limited against the last applied one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputRates<const NU: usize> {
    pub lo: [f64; NU],
    pub hi: [f64; NU],
}

impl<const NU: usize> InputRates<NU> {
    /// The input nearest to `u`, coordinate by coordinate, that one step of h reaches from
    /// `previous`: what a fallback applies, so that no applied input breaks the limits.
    pub fn reachable(
        &self,
        u: &SVector<f64, NU>,
        previous: &SVector<f64, NU>,
        h: f64,
    ) -> SVector<f64, NU> {
        SVector::from_fn(|i, _| {
            u[i].max(previous[i] + self.lo[i] * h)
                .min(previous[i] + self.hi[i] * h)
        })
    }
}

impl<const NX: usize, const NU: usize> ModelConfig<NX, NU> {
    /// U as intervals.
    pub fn input_intervals(&self) -> [Interval; NU] {
        std::array::from_fn(|i| Interval::new(self.lower[i], self.upper[i]))
    }
}

/// What the closed loop needs of a vehicle beyond its [`Model`]: how it stops.
pub trait Vehicle<const NX: usize, const NU: usize>: Model<NX, NU> {
    /// The input of U the loop applies to stop (the `stop` fallback and the `brake`
    /// failure): the velocity models' input nearest to standing still, the dynamic
    /// unicycle's hardest braking.
    fn stop_input(&self, lower: &SVector<f64, NU>, upper: &SVector<f64, NU>) -> SVector<f64, NU>;

    /// The `brake` failure's input over one step of h from the state x (issue 28: decelerate
    /// until the vehicle stands): [`Self::stop_input`] for the velocity models, whose stop is
    /// an input; the dynamic unicycle's hardest braking, eased within the step so that v and ω
    /// end at 0 rather than reverse.
    fn brake_input(
        &self,
        _x: &SVector<f64, NX>,
        lower: &SVector<f64, NU>,
        upper: &SVector<f64, NU>,
        _h: f64,
    ) -> SVector<f64, NU> {
        self.stop_input(lower, upper)
    }

    /// κ (1/m) when the steering limits the second input, a yaw rate, to |u_1| ≤ κ|u_0| (the
    /// single-track car, docs/ackermann.md (A4)): the MPC then plans each step in the cone of
    /// its direction ([`mpc`]); `None`: the vehicle turns freely.
    fn curvature(&self) -> Option<f64> {
        None
    }

    /// What the vehicle makes of an input it is given (a fallback's, a failure's, after the
    /// acceleration limits): `u` itself, but the car's ω limited by its steering.
    fn admissible(&self, u: &SVector<f64, NU>) -> SVector<f64, NU> {
        *u
    }

    /// A bound on the distance (m) any state with components in `ranges` travels, as an arc
    /// length, over `horizon` seconds while holding `input`: its positions stay within it of
    /// where they started, whatever the heading.
    fn reach(&self, ranges: &[Interval; NX], input: &SVector<f64, NU>, horizon: f64) -> f64;

    /// The fastest the vehicle can follow a path under `cfg` (m/s): how far ahead a path's
    /// reference may run (`core::path::TimedPath`).
    fn max_speed(&self, cfg: &ModelConfig<NX, NU>) -> f64;

    /// The most affine pieces [`BrakeMotion::along`] returns for this model.
    const BRAKE_PIECES: usize = 1;

    /// What the `brake` failure does over `steps` steps of h from a state with components in
    /// `ranges` and the input before it in `previous` (`brake`; docs/motion-models.md,
    /// "Passive safety"): the failure's input is [`Self::brake_input`] at each step's start,
    /// within the acceleration limits from the one before, as sessions and `verify` apply it.
    fn brake_motion(
        &self,
        ranges: &[Interval; NX],
        previous: &[Interval; NU],
        cfg: &ModelConfig<NX, NU>,
        steps: usize,
    ) -> BrakeMotion;
}

/// The point of [lo, hi] nearest to 0 (max-then-min: no panic on a reversed range).
pub(super) fn nearest_zero(lo: f64, hi: f64) -> f64 {
    0.0_f64.max(lo).min(hi)
}

impl Vehicle<3, 3> for Omni {
    /// The input nearest to (0, 0, 0): the base stands still when U allows it.
    fn stop_input(&self, lower: &SVector<f64, 3>, upper: &SVector<f64, 3>) -> SVector<f64, 3> {
        SVector::from_fn(|i, _| nearest_zero(lower[i], upper[i]))
    }

    /// The speed |(v_x, v_y)| is constant under a constant input (O1).
    fn reach(&self, _ranges: &[Interval; 3], input: &SVector<f64, 3>, horizon: f64) -> f64 {
        input[0].hypot(input[1]) * horizon.max(0.0)
    }

    /// The largest |(v_x, v_y)| of U.
    fn max_speed(&self, cfg: &ModelConfig<3, 3>) -> f64 {
        let mag = |i: usize| cfg.lower[i].abs().max(cfg.upper[i].abs());
        mag(0).hypot(mag(1))
    }

    /// Two chords for each of v_x and v_y.
    const BRAKE_PIECES: usize = 4;

    fn brake_motion(
        &self,
        ranges: &[Interval; 3],
        previous: &[Interval; 3],
        cfg: &ModelConfig<3, 3>,
        steps: usize,
    ) -> BrakeMotion {
        let stop = self.stop_input(&cfg.lower, &cfg.upper);
        let inputs = brake::VelocityInputs {
            forward: 0,
            lateral: Some(1),
            turn: 2,
        };
        brake::velocity_inputs(inputs, (&stop, previous), ranges[2], cfg, steps)
    }
}

/// The thesis's unicycle (4.1) through this module's planner: the cross-check of
/// `core::planner`, which plans it in the service (docs/motion-models.md, "One core").
impl Vehicle<3, 2> for Unicycle {
    /// v and ω nearest to 0: the unicycle stands when U allows it.
    fn stop_input(&self, lower: &SVector<f64, 2>, upper: &SVector<f64, 2>) -> SVector<f64, 2> {
        SVector::from_fn(|i, _| nearest_zero(lower[i], upper[i]))
    }

    /// The speed |v| is constant under a constant input (4.1).
    fn reach(&self, _ranges: &[Interval; 3], input: &SVector<f64, 2>, horizon: f64) -> f64 {
        input[0].abs() * horizon.max(0.0)
    }

    /// The largest |v| of U.
    fn max_speed(&self, cfg: &ModelConfig<3, 2>) -> f64 {
        cfg.lower[0].abs().max(cfg.upper[0].abs())
    }

    /// Two chords of v.
    const BRAKE_PIECES: usize = 2;

    fn brake_motion(
        &self,
        ranges: &[Interval; 3],
        previous: &[Interval; 2],
        cfg: &ModelConfig<3, 2>,
        steps: usize,
    ) -> BrakeMotion {
        let stop = self.stop_input(&cfg.lower, &cfg.upper);
        let inputs = brake::VelocityInputs {
            forward: 0,
            lateral: None,
            turn: 1,
        };
        brake::velocity_inputs(inputs, (&stop, previous), ranges[2], cfg, steps)
    }
}

/// The single-track car (docs/ackermann.md): the unicycle's stop, reach and brake, its yaw
/// rate held to its steering.
impl Vehicle<3, 2> for Ackermann {
    fn stop_input(&self, lower: &SVector<f64, 2>, upper: &SVector<f64, 2>) -> SVector<f64, 2> {
        Unicycle.stop_input(lower, upper)
    }

    fn curvature(&self) -> Option<f64> {
        Some(self.curvature)
    }

    fn admissible(&self, u: &SVector<f64, 2>) -> SVector<f64, 2> {
        Ackermann::admissible(self, u)
    }

    fn reach(&self, ranges: &[Interval; 3], input: &SVector<f64, 2>, horizon: f64) -> f64 {
        Unicycle.reach(ranges, input, horizon)
    }

    fn max_speed(&self, cfg: &ModelConfig<3, 2>) -> f64 {
        Unicycle.max_speed(cfg)
    }

    const BRAKE_PIECES: usize = 2;

    /// The unicycle's: the steering leaves v as it is, and moves ω toward 0 only, so by
    /// induction over the steps each applied |ω| stays within the unicycle brake's (whose stop
    /// is ω = 0 when U holds it, the step from a smaller |ω| reaching no farther).
    fn brake_motion(
        &self,
        ranges: &[Interval; 3],
        previous: &[Interval; 2],
        cfg: &ModelConfig<3, 2>,
        steps: usize,
    ) -> BrakeMotion {
        Unicycle.brake_motion(ranges, previous, cfg, steps)
    }
}

impl Vehicle<5, 2> for UnicycleDynamic {
    /// a = the least acceleration of U (braking when it is negative), α nearest to 0.
    fn stop_input(&self, lower: &SVector<f64, 2>, upper: &SVector<f64, 2>) -> SVector<f64, 2> {
        SVector::<f64, 2>::new(lower[0].min(upper[0]), nearest_zero(lower[1], upper[1]))
    }

    /// a = −v/h and α = −ω/h (the stop at the step's end, (D2)) within U: at U's hardest
    /// deceleration until one step can stop the vehicle, never past the stop.
    fn brake_input(
        &self,
        x: &SVector<f64, 5>,
        lower: &SVector<f64, 2>,
        upper: &SVector<f64, 2>,
        h: f64,
    ) -> SVector<f64, 2> {
        let toward_rest = |rate: f64, i: usize| {
            let target = if rate.is_finite() { rate } else { 0.0 };
            target.max(lower[i]).min(upper[i])
        };
        SVector::<f64, 2>::new(toward_rest(-x[3] / h, 0), toward_rest(-x[4] / h, 1))
    }

    /// v(τ) = v + aτ (D2), so the arc length is ∫₀ᵀ |v + aτ| dτ, convex in v: its largest
    /// value over the v range is at one of its ends.
    fn reach(&self, ranges: &[Interval; 5], input: &SVector<f64, 2>, horizon: f64) -> f64 {
        let t = horizon.max(0.0);
        let a = input[0];
        let length = |v: f64| {
            // ∫₀ᵀ |v + aτ| dτ, split where v + aτ changes sign.
            let end = v + a * t;
            if v * end >= 0.0 {
                0.5 * (v.abs() + end.abs()) * t
            } else {
                let cross = -v / a;
                0.5 * v.abs() * cross + 0.5 * end.abs() * (t - cross)
            }
        };
        let v = ranges[3];
        length(v.lo).max(length(v.hi)) * (1.0 + 1e-9)
    }

    /// The upper state bound on v when there is one (else unbounded).
    fn max_speed(&self, cfg: &ModelConfig<5, 2>) -> f64 {
        cfg.state_bounds
            .iter()
            .filter(|b| b.component == 3)
            .map(|b| b.lo.abs().max(b.hi.abs()))
            .fold(f64::INFINITY, f64::min)
    }

    fn brake_motion(
        &self,
        ranges: &[Interval; 5],
        _previous: &[Interval; 2],
        cfg: &ModelConfig<5, 2>,
        steps: usize,
    ) -> BrakeMotion {
        brake::unicycle_dynamic(ranges, cfg, steps)
    }
}

/// The planner and brake tests' configuration: h = 0.1 s, N = 20 over U = [lower, upper].
#[cfg(test)]
pub(crate) fn test_config<const NX: usize, const NU: usize>(
    lower: [f64; NU],
    upper: [f64; NU],
    state_bounds: Vec<StateBound>,
) -> ModelConfig<NX, NU> {
    ModelConfig {
        step: 0.1,
        horizon: 20,
        operating_input: SVector::zeros(),
        lower: SVector::from(lower),
        upper: SVector::from(upper),
        state_bounds,
        position_weight: [1e4; 2],
        terminal_weight: [1e6; 2],
        input_weight: [100.0; NU],
        footprint: Footprint::Point,
        error_bound: ErrorBoundMode::Tight,
        rates: None,
        passive: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dynamic_reach_is_the_arc_length_of_the_braking() {
        let m = UnicycleDynamic;
        let ranges = [
            Interval::WHOLE,
            Interval::WHOLE,
            Interval::point(0.0),
            Interval::new(0.5, 1.0),
            Interval::point(0.0),
        ];
        let brake = SVector::<f64, 2>::new(-1.0, 0.0);
        // From 1 m/s at −1 m/s²: 0.5 m to the stop in 1 s, then 0.5 m back by T = 2 s; from
        // 0.5 m/s: 0.125 m to the stop in 0.5 s, then 1.125 m back (the longer, the bound).
        let d = m.reach(&ranges, &brake, 2.0);
        assert!((d - 1.25).abs() < 1e-8, "{d}");
        // Over 0.5 s: 1·0.5 − 0.5·0.25 = 0.375 m.
        let d = m.reach(&ranges, &brake, 0.5);
        assert!((d - 0.375).abs() < 1e-8, "{d}");
        // Coasting (a = 0) at up to 1 m/s: v·T.
        let d = m.reach(&ranges, &SVector::<f64, 2>::zeros(), 2.0);
        assert!((d - 2.0).abs() < 1e-8, "{d}");
    }

    #[test]
    fn the_omni_base_stops_when_u_allows_it() {
        let lo = SVector::<f64, 3>::new(-0.5, -0.5, -1.0);
        let hi = SVector::<f64, 3>::new(1.0, 0.5, 1.0);
        assert_eq!(Omni.stop_input(&lo, &hi), SVector::<f64, 3>::zeros());
        let lo = SVector::<f64, 3>::new(0.1, -0.5, -1.0);
        assert_eq!(Omni.stop_input(&lo, &hi)[0], 0.1);
    }
}
