//! Planning any motion model (docs/motion-models.md): the MPC of (4.5) with (5.68)–(5.71)
//! over a [`Model`]'s own states and inputs, the `tight` trust regions of
//! docs/error-bounds.md, and Algorithm 2's closed loop.
//!
//! The thesis's unicycle (and the Ackermann vehicle, which is the unicycle under a steering
//! limit) keeps its own tuned planner (`core::planner`, with the guess-and-check steps,
//! passive safety as a constraint and the acceleration rows); the omnidirectional base and the
//! dynamic unicycle are planned here. Every piece here reads the model only through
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

pub mod fail_safe;
pub mod mpc;
pub mod passive;
pub mod planner;
pub mod session;
pub mod verify;

use nalgebra::SVector;

use super::config::ErrorBoundMode;
use super::footprint::Footprint;
use super::geometry::Point;
use super::interval::Interval;
use super::model::omni::Omni;
use super::model::unicycle_dynamic::UnicycleDynamic;
use super::model::Model;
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

    /// A bound on the distance (m) any state with components in `ranges` travels, as an arc
    /// length, over `horizon` seconds while holding `input`: its positions stay within it of
    /// where they started, whatever the heading.
    fn reach(&self, ranges: &[Interval; NX], input: &SVector<f64, NU>, horizon: f64) -> f64;

    /// The fastest the vehicle can follow a path under `cfg` (m/s): how far ahead a path's
    /// reference may run (`core::path::TimedPath`).
    fn max_speed(&self, cfg: &ModelConfig<NX, NU>) -> f64;

    /// The most affine pieces [`Self::brake_reach`] returns.
    const BRAKE_PIECES: usize = 1;

    /// A bound on how far along the unit `direction` the `brake` failure moves the vehicle
    /// over `steps` steps of h, from a state with components in `ranges` and the input before
    /// it in `previous` (docs/motion-models.md, "Passive safety"): max a·(p(t) − p(0)) over
    /// the window. The failure's input is [`Self::brake_input`] at each step's start, within
    /// the acceleration limits from the one before, as sessions and `verify` apply it. The
    /// bound is the largest of at most [`Self::BRAKE_PIECES`] functions affine in the input
    /// before, so that each can be a term of a QP row.
    fn brake_reach(
        &self,
        ranges: &[Interval; NX],
        previous: &[Interval; NU],
        cfg: &ModelConfig<NX, NU>,
        steps_along: (usize, Point),
    ) -> Vec<BrakeReach<NU>>;

    /// The headings the vehicle passes through over the same window.
    fn brake_headings(
        &self,
        ranges: &[Interval; NX],
        previous: &[Interval; NU],
        cfg: &ModelConfig<NX, NU>,
        steps: usize,
    ) -> Interval;
}

/// d ≤ offset + slope·u (m): one affine piece of a brake's reach over a box of inputs u.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeReach<const NU: usize> {
    pub offset: f64,
    pub slope: [f64; NU],
}

impl<const NU: usize> BrakeReach<NU> {
    fn constant(d: f64) -> Self {
        Self {
            offset: outward(d),
            slope: [0.0; NU],
        }
    }

    /// The piece at u.
    pub fn at(&self, u: &SVector<f64, NU>) -> f64 {
        self.offset + (0..NU).map(|i| self.slope[i] * u[i]).sum::<f64>()
    }

    /// Its largest value over the box.
    pub fn farthest(&self, previous: &[Interval; NU]) -> f64 {
        let term = |i: usize| (self.slope[i] * previous[i].lo).max(self.slope[i] * previous[i].hi);
        self.offset + (0..NU).map(term).sum::<f64>()
    }
}

/// The chords of a function convex on [lo, hi] through lo, `knot` (when strictly inside) and
/// hi, as (offset, slope): its linear interpolant there, the largest of these lines, lies
/// above it.
fn chords(f: impl Fn(f64) -> f64, lo: f64, knot: f64, hi: f64) -> Vec<(f64, f64)> {
    let line = |a: f64, b: f64| {
        let (fa, fb) = (f(a), f(b));
        let slope = if b > a { (fb - fa) / (b - a) } else { 0.0 };
        (fa - slope * a, slope)
    };
    if lo < knot && knot < hi {
        vec![line(lo, knot), line(knot, hi)]
    } else {
        vec![line(lo, hi)]
    }
}

/// Rounding of a reach summed over steps: a relative 1e-9 outward, as the error bounds are
/// inflated, and 1e-12 m.
fn outward(d: f64) -> f64 {
    d * (1.0 + 1e-9) + 1e-12
}

/// The largest |x| over `i`.
fn magnitude(i: Interval) -> f64 {
    i.lo.abs().max(i.hi.abs())
}

/// The point of [lo, hi] nearest to 0 (max-then-min: no panic on a reversed range).
fn nearest_zero(lo: f64, hi: f64) -> f64 {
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

    /// Step i's input is the stop s within the limits from step i − 1's, so i steps after u
    /// it is f_i(u) = median(s, u + i·lo·h, u + i·hi·h) (lo ≤ 0 ≤ hi; s at once without
    /// limits). With θ_c the middle of the window's headings and r their half-width,
    /// a·(p(t) − p(0)) = ∫ b·R(θ − θ_c) v ≤ Σ_c |b_c| D_c(u_c) + 2 sin(r/2)·S (O1), b = R(θ_c)ᵀa,
    /// D_c(u) = Σ_i h |f_i(u)| ≥ ∫|v_c| and S = Σ_i h·|(max |v_x|, max |v_y|)| over the box ≥ ∫|v|.
    /// D_c is convex on U (|f_i| is u's distance to an interval when s = 0, and f_i keeps one
    /// sign when U excludes 0), so below its chords through the box's ends and s: the largest
    /// of at most four affine pieces. S alone (a·Δp ≤ |Δp|) is taken when it is smaller at the
    /// box's centre.
    fn brake_reach(
        &self,
        ranges: &[Interval; 3],
        previous: &[Interval; 3],
        cfg: &ModelConfig<3, 3>,
        (steps, direction): (usize, Point),
    ) -> Vec<BrakeReach<3>> {
        let h = cfg.step;
        let brake = OmniBrake::new(self, cfg);
        let arc: f64 = (1..=steps)
            .map(|i| {
                let mag = |c: usize| magnitude(brake.after_box(c, i, previous[c]));
                h * mag(0).hypot(mag(1))
            })
            .sum();
        let headings = self.brake_headings(ranges, previous, cfg, steps);
        let (centre, r) = (0.5 * (headings.lo + headings.hi), 0.5 * headings.width());
        let (sin, cos) = centre.sin_cos();
        let b = [
            (direction[0] * cos + direction[1] * sin).abs(),
            (-direction[0] * sin + direction[1] * cos).abs(),
        ];
        let turn = 2.0 * (0.5 * r.min(std::f64::consts::PI)).sin() * arc;
        let pieces: [Vec<(f64, f64)>; 2] = std::array::from_fn(|c| {
            let distance = |u: f64| (1..=steps).map(|i| h * brake.after(c, i, u).abs()).sum();
            chords(distance, previous[c].lo, brake.stop[c], previous[c].hi)
        });
        let at_centre: f64 = turn
            + (0..2)
                .map(|c| {
                    let u = 0.5 * (previous[c].lo + previous[c].hi);
                    let most = pieces[c].iter().map(|(o, s)| o + s * u);
                    b[c] * most.fold(0.0, f64::max)
                })
                .sum::<f64>();
        if at_centre >= arc {
            return vec![BrakeReach::constant(arc)];
        }
        // Rounding: 1e-9 of the distances outward, as in `outward`.
        let rounding = 1e-9 * arc + 1e-12;
        pieces[0]
            .iter()
            .flat_map(|&(ox, sx)| {
                pieces[1].iter().map(move |&(oy, sy)| BrakeReach {
                    offset: b[0] * ox + b[1] * oy + turn + rounding,
                    slope: [b[0] * sx, b[1] * sy, 0.0],
                })
            })
            .collect()
    }

    /// |θ(t) − θ(0)| ≤ Σ_i h |f_i(ω)| over ω's box.
    fn brake_headings(
        &self,
        ranges: &[Interval; 3],
        previous: &[Interval; 3],
        cfg: &ModelConfig<3, 3>,
        steps: usize,
    ) -> Interval {
        let brake = OmniBrake::new(self, cfg);
        let turn: f64 = (1..=steps)
            .map(|i| cfg.step * magnitude(brake.after_box(2, i, previous[2])))
            .sum();
        let turn = outward(turn);
        Interval::new(ranges[2].lo - turn, ranges[2].hi + turn)
    }
}

/// The omni base's brake: its stop input and the limits toward it.
struct OmniBrake<'a> {
    stop: SVector<f64, 3>,
    cfg: &'a ModelConfig<3, 3>,
}

impl<'a> OmniBrake<'a> {
    fn new(model: &Omni, cfg: &'a ModelConfig<3, 3>) -> Self {
        Self {
            stop: model.stop_input(&cfg.lower, &cfg.upper),
            cfg,
        }
    }

    /// Input c, i steps after u: f_i(u) (monotone in u).
    fn after(&self, c: usize, i: usize, u: f64) -> f64 {
        match &self.cfg.rates {
            Some(r) => {
                let t = i as f64 * self.cfg.step;
                self.stop[c].max(u + r.lo[c] * t).min(u + r.hi[c] * t)
            }
            None => self.stop[c],
        }
    }

    /// Input c, i steps after any input of `u`.
    fn after_box(&self, c: usize, i: usize, u: Interval) -> Interval {
        Interval::new(self.after(c, i, u.lo), self.after(c, i, u.hi))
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

    /// v' = a (D2): from v a step of [`Self::brake_input`] ends at v + clamp(−v/h, a_lo, a_hi)·h
    /// = clamp(0, v + a_lo h, v + a_hi h), monotone in v, so V's ends bound the next V (any a
    /// of U under rates on a, which this brake does not track). v is linear over the step, so
    /// its arc ∫|v| is at most h(|v_i| + |v_{i+1}|)/2 (|·| is convex), and a·Δp ≤ |Δp| ≤ ∫|v|.
    /// A constant: the speed is a state, bounded by the tube's range.
    fn brake_reach(
        &self,
        ranges: &[Interval; 5],
        _previous: &[Interval; 2],
        cfg: &ModelConfig<5, 2>,
        (steps, _direction): (usize, Point),
    ) -> Vec<BrakeReach<2>> {
        vec![BrakeReach::constant(braked_integral(
            ranges[3], 0, cfg, steps,
        ))]
    }

    /// ω brakes as v does, by α (D2): |θ(t) − θ(0)| ≤ ∫|ω|.
    fn brake_headings(
        &self,
        ranges: &[Interval; 5],
        _previous: &[Interval; 2],
        cfg: &ModelConfig<5, 2>,
        steps: usize,
    ) -> Interval {
        let turn = outward(braked_integral(ranges[4], 1, cfg, steps));
        Interval::new(ranges[2].lo - turn, ranges[2].hi + turn)
    }
}

/// ∫|x| over `steps` steps of the dynamic unicycle's brake of the rate x whose derivative is
/// input `input` (v by a, ω by α), from x in `x` (see `brake_reach`).
fn braked_integral(x: Interval, input: usize, cfg: &ModelConfig<5, 2>, steps: usize) -> f64 {
    let h = cfg.step;
    let (lo, hi) = (cfg.lower[input] * h, cfg.upper[input] * h);
    let next = |v: Interval| match cfg.rates {
        None => Interval::new(
            0.0_f64.max(v.lo + lo).min(v.lo + hi),
            0.0_f64.max(v.hi + lo).min(v.hi + hi),
        ),
        Some(_) => Interval::new(v.lo + lo, v.hi + hi),
    };
    let mut v = x;
    let mut integral = 0.0;
    for _ in 0..steps {
        let w = next(v);
        integral += 0.5 * h * (magnitude(v) + magnitude(w));
        v = w;
    }
    integral
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::footprint::Footprint;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// h = 0.1 s, N = 20 over U = [lower, upper], with `rates`.
    fn model_config<const NX: usize, const NU: usize>(
        lower: [f64; NU],
        upper: [f64; NU],
        rates: Option<InputRates<NU>>,
    ) -> ModelConfig<NX, NU> {
        ModelConfig {
            step: 0.1,
            horizon: 20,
            operating_input: SVector::zeros(),
            lower: SVector::from(lower),
            upper: SVector::from(upper),
            state_bounds: Vec::new(),
            position_weight: [1.0; 2],
            terminal_weight: [1.0; 2],
            input_weight: [1.0; NU],
            footprint: Footprint::Point,
            error_bound: ErrorBoundMode::Tight,
            rates,
            passive: None,
        }
    }

    fn largest<const NU: usize>(pieces: &[BrakeReach<NU>], u: &SVector<f64, NU>) -> f64 {
        pieces
            .iter()
            .map(|p| p.at(u))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The farthest along `a` from its start a brake run through the exact flow gets,
    /// checked at ten instants a step, and its headings: what `brake_reach` and
    /// `brake_headings` must bound.
    fn braked<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
        model: &M,
        cfg: &ModelConfig<NX, NU>,
        (x, before): (SVector<f64, NX>, SVector<f64, NU>),
        (steps, a): (usize, Point),
    ) -> (f64, Interval) {
        let (mut x, mut held, h) = (x, before, cfg.step);
        let (mut farthest, mut headings) = (0.0_f64, Interval::point(x[2]));
        for _ in 0..steps {
            let b = model.brake_input(&x, &cfg.lower, &cfg.upper, h);
            held = cfg.rates.map_or(b, |r| r.reachable(&b, &held, h));
            for _ in 0..10 {
                x = model.flow(&x, &held, h / 10.0);
                farthest = farthest.max(a[0] * x[0] + a[1] * x[1]);
                headings = Interval::new(headings.lo.min(x[2]), headings.hi.max(x[2]));
            }
        }
        (farthest, headings)
    }

    #[test]
    fn the_brake_s_reach_is_exact_on_a_ramp_and_bounds_every_run() {
        let up: Point = [0.0, 1.0];
        // The dynamic unicycle from 0.8 m/s at a_min = −0.4: 2 s to the stop, 0.8 m.
        let cfg = model_config::<5, 2>([-0.4, -0.2], [0.3, 0.2], None);
        let mut ranges = [Interval::point(0.0); 5];
        ranges[3] = Interval::point(0.8);
        let d = UnicycleDynamic.brake_reach(&ranges, &[Interval::point(0.0); 2], &cfg, (20, up));
        assert_eq!(d.len(), 1);
        assert!((d[0].offset - 0.8).abs() < 1e-8, "{d:?}");
        // The omni base at 1 m/s in y, −0.5 m/s² of rate: Σ_{i=1..20} 0.1(1 − 0.05 i) = 0.95 m.
        let rates = InputRates {
            lo: [-0.5, -0.5, -1.0],
            hi: [0.5, 0.5, 1.0],
        };
        let omni = model_config::<3, 3>([-1.0, -1.0, -0.5], [1.0, 1.0, 0.5], Some(rates));
        let still = [Interval::point(0.0); 3];
        let point = [
            Interval::point(0.0),
            Interval::point(1.0),
            Interval::point(0.0),
        ];
        let d = Omni.brake_reach(&still, &point, &omni, (20, up));
        let at = SVector::<f64, 3>::new(0.0, 1.0, 0.0);
        assert!((largest(&d, &at) - 0.95).abs() < 1e-8, "{d:?}");
        // Across the motion, at a fixed heading, it moves nothing.
        let d = Omni.brake_reach(&still, &point, &omni, (20, [1.0, 0.0]));
        assert!(largest(&d, &at).abs() < 1e-8, "{d:?}");
        // Over the whole of U's v_y (both signs): four pieces, the chords through −1, 0, 1;
        // at 0.5 m/s the bound is 0.475 m, the run 0.225 m.
        let box_u = [
            Interval::new(-1.0, 1.0),
            Interval::new(-1.0, 1.0),
            Interval::point(0.0),
        ];
        let d = Omni.brake_reach(&still, &box_u, &omni, (20, up));
        assert_eq!(d.len(), 4, "{d:?}");
        let half = SVector::<f64, 3>::new(0.0, 0.5, 0.0);
        assert!((largest(&d, &half) - 0.475).abs() < 1e-8, "{d:?}");

        // Monte-Carlo: random states, inputs before and directions; every run's farthest
        // point and headings within the bounds, and some run past half of the reach (it is
        // not loose by 2).
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut worst, mut past_half, mut turned) = (0.0_f64, 0, true);
        let direction = |rng: &mut ChaCha8Rng| {
            let phi: f64 = rng.random_range(-3.2..3.2);
            [phi.cos(), phi.sin()]
        };
        let span = |rng: &mut ChaCha8Rng, lo: f64, hi: f64| {
            let (a, b) = (rng.random_range(lo..hi), rng.random_range(lo..hi));
            Interval::new(f64::min(a, b), f64::max(a, b))
        };
        for _ in 0..2000 {
            let previous = [
                span(&mut rng, -1.0, 1.0),
                span(&mut rng, -1.0, 1.0),
                span(&mut rng, -0.5, 0.5),
            ];
            let u = SVector::<f64, 3>::from_fn(|i, _| {
                rng.random_range(previous[i].lo..=previous[i].hi)
            });
            let heading = span(&mut rng, -3.0, 3.0);
            let x = SVector::<f64, 3>::new(0.0, 0.0, rng.random_range(heading.lo..=heading.hi));
            let ranges = [Interval::WHOLE, Interval::WHOLE, heading];
            let a = direction(&mut rng);
            let bound = largest(&Omni.brake_reach(&ranges, &previous, &omni, (20, a)), &u);
            let (run, turn) = braked(&Omni, &omni, (x, u), (20, a));
            let within = Omni.brake_headings(&ranges, &previous, &omni, 20);
            turned &= within.lo <= turn.lo && turn.hi <= within.hi;
            worst = worst.max(run / bound);
            past_half += usize::from(run > 0.5 * bound);
        }
        let dynamic = model_config::<5, 2>([-1.0, -2.84], [0.3, 2.84], None);
        for _ in 0..2000 {
            let mut ranges = [Interval::WHOLE; 5];
            ranges[2] = span(&mut rng, -3.0, 3.0);
            ranges[3] = span(&mut rng, -0.5, 1.0);
            ranges[4] = span(&mut rng, -1.0, 1.0);
            let x = SVector::<f64, 5>::from_fn(|i, _| match i {
                2..=4 => rng.random_range(ranges[i].lo..=ranges[i].hi),
                _ => 0.0,
            });
            let a = direction(&mut rng);
            let none = [Interval::WHOLE; 2];
            let pieces = UnicycleDynamic.brake_reach(&ranges, &none, &dynamic, (12, a));
            let bound = largest(&pieces, &SVector::zeros());
            let (run, turn) = braked(&UnicycleDynamic, &dynamic, (x, SVector::zeros()), (12, a));
            let within = UnicycleDynamic.brake_headings(&ranges, &none, &dynamic, 12);
            turned &= within.lo <= turn.lo && turn.hi <= within.hi;
            worst = worst.max(run / bound);
            past_half += usize::from(run > 0.5 * bound);
        }
        println!(
            "  brake runs: farthest / bound at most {worst:.4}; {past_half} of 4000 past half"
        );
        assert!(worst <= 1.0, "{worst}");
        assert!(turned, "a run turned outside its headings");
        assert!(past_half > 100, "{past_half}");
    }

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
