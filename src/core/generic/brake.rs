//! The `brake` failure's motion (docs/motion-models.md, "Passive safety"): how far along a
//! direction, and through which headings, a vehicle that brakes from a tube's set gets over a
//! failure window, as affine pieces in the input before so that each is a term of a QP row
//! (`fail_safe`'s brake rows). [`super::Vehicle::brake_motion`] gives it per model.

use nalgebra::SVector;

use super::ModelConfig;
use crate::core::geometry::Point;
use crate::core::interval::Interval;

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

/// What a brake from one set does over its window, whatever the direction.
#[derive(Debug, Clone, PartialEq)]
pub struct BrakeMotion {
    /// S ≥ ∫|ṗ| over the window (m).
    pub arc: f64,
    /// The headings the vehicle passes through.
    pub headings: Interval,
    /// D_c(u_c) ≥ ∫|v_c| for the body-frame velocities v_x and v_y, as the largest of these
    /// chords (offset, slope) in the input u_c each is (none: v_y = 0); `None`: the arc
    /// alone.
    #[allow(clippy::type_complexity)]
    pub body: Option<([Vec<(f64, f64)>; 2], [Option<usize>; 2])>,
}

impl BrakeMotion {
    /// A bound on max a·(p(t) − p(0)) for the unit a, as the largest of its pieces, over the
    /// box `previous` of the input before. With θ_c the middle of the headings and r their
    /// half-width, a·Δp = ∫ b·R(θ − θ_c) v ≤ |b_x| D_x(u_x) + |b_y| D_y(u_y) + 2 sin(r/2)·S,
    /// b = R(θ_c)ᵀa (O1; |R(φ) − I| = 2|sin(φ/2)|); S alone (a·Δp ≤ |Δp|) when that is
    /// smaller at the box's centre, or without `body`.
    pub fn along<const NU: usize>(
        &self,
        a: Point,
        previous: &[Interval; NU],
    ) -> Vec<BrakeReach<NU>> {
        let Some((chords, inputs)) = &self.body else {
            return vec![BrakeReach::constant(self.arc)];
        };
        let h = self.headings;
        let (centre, r) = (0.5 * (h.lo + h.hi), 0.5 * h.width());
        let (sin, cos) = centre.sin_cos();
        let b = [
            (a[0] * cos + a[1] * sin).abs(),
            (-a[0] * sin + a[1] * cos).abs(),
        ];
        let turn = 2.0 * (0.5 * r.min(std::f64::consts::PI)).sin() * self.arc;
        let at_centre: f64 = turn
            + (0..2)
                .map(|c| {
                    let u = inputs[c].map_or(0.0, |i| 0.5 * (previous[i].lo + previous[i].hi));
                    let most = chords[c].iter().map(|(o, s)| o + s * u);
                    b[c] * most.fold(0.0, f64::max)
                })
                .sum::<f64>();
        if at_centre >= self.arc {
            return vec![BrakeReach::constant(self.arc)];
        }
        // Rounding: 1e-9 of the distances outward, as in `outward`.
        let rounding = 1e-9 * self.arc + 1e-12;
        chords[0]
            .iter()
            .flat_map(|&(ox, sx)| {
                chords[1].iter().map(move |&(oy, sy)| {
                    let mut slope = [0.0; NU];
                    for (c, s) in [(0, sx), (1, sy)] {
                        if let Some(i) = inputs[c] {
                            slope[i] += b[c] * s;
                        }
                    }
                    BrakeReach {
                        offset: b[0] * ox + b[1] * oy + turn + rounding,
                        slope,
                    }
                })
            })
            .collect()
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

/// Rounding of a bound summed over steps: a relative 1e-9 outward, as the error bounds are
/// inflated, and 1e-12.
fn outward(d: f64) -> f64 {
    d * (1.0 + 1e-9) + 1e-12
}

/// The largest |x| over `i`.
fn magnitude(i: Interval) -> f64 {
    i.lo.abs().max(i.hi.abs())
}

/// Which inputs of a velocity-input model are its body-frame velocities and its turn rate:
/// the omni base's (v_x, v_y, ω), the unicycle's (v, ω) with no lateral velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct VelocityInputs {
    pub forward: usize,
    pub lateral: Option<usize>,
    pub turn: usize,
}

/// The brake of a velocity-input model ((O1), (4.1)): step i's input is the stop s within the
/// limits from step i − 1's, so i steps after u it is f_i(u) = median(s, u + i·lo·h,
/// u + i·hi·h) (lo ≤ 0 ≤ hi; s at once without limits). D_c(u) = Σ_i h |f_i(u)| ≥ ∫|v_c| is
/// convex on U (|f_i| is u's distance to an interval when s = 0, and f_i keeps one sign when
/// U excludes 0), so below its chords through the box's ends and s;
/// S = Σ_i h·|(max |v_x|, max |v_y|)| over the box; the heading turns by at most
/// Σ_i h·max |ω_i|.
pub(super) fn velocity_inputs<const NX: usize, const NU: usize>(
    inputs: VelocityInputs,
    (stop, previous): (&SVector<f64, NU>, &[Interval; NU]),
    heading: Interval,
    cfg: &ModelConfig<NX, NU>,
    steps: usize,
) -> BrakeMotion {
    let h = cfg.step;
    let after = |c: usize, i: usize, u: f64| match &cfg.rates {
        Some(r) => {
            let t = i as f64 * h;
            stop[c].max(u + r.lo[c] * t).min(u + r.hi[c] * t)
        }
        None => stop[c],
    };
    let largest = |c: Option<usize>, i: usize| {
        c.map_or(0.0, |c| {
            let u = previous[c];
            magnitude(Interval::new(after(c, i, u.lo), after(c, i, u.hi)))
        })
    };
    let velocities = [Some(inputs.forward), inputs.lateral];
    let arc: f64 = (1..=steps)
        .map(|i| h * largest(velocities[0], i).hypot(largest(velocities[1], i)))
        .sum();
    let turn = outward((1..=steps).map(|i| h * largest(Some(inputs.turn), i)).sum());
    let body = velocities.map(|c| match c {
        Some(c) => {
            let distance = |u: f64| (1..=steps).map(|i| h * after(c, i, u).abs()).sum();
            chords(distance, previous[c].lo, stop[c], previous[c].hi)
        }
        None => vec![(0.0, 0.0)],
    });
    BrakeMotion {
        arc,
        headings: Interval::new(heading.lo - turn, heading.hi + turn),
        body: Some((body, velocities)),
    }
}

/// The dynamic unicycle's brake (D2): v' = a, and a step of its brake input
/// a = clamp(−v/h, a_min, a_max) maps v to clamp(0, v + a_min h, v + a_max h), monotone in v,
/// so V's ends bound the next V (any a of U under rates on a, which this brake does not
/// track). v is linear over the step, so ∫|v| ≤ Σ h(|v_i| + |v_{i+1}|)/2 (|·| is convex); ω
/// brakes by α the same way, and the heading turns by at most ∫|ω|.
pub(super) fn unicycle_dynamic(
    ranges: &[Interval; 5],
    cfg: &ModelConfig<5, 2>,
    steps: usize,
) -> BrakeMotion {
    let turn = outward(braked_integral(ranges[4], 1, cfg, steps));
    BrakeMotion {
        arc: braked_integral(ranges[3], 0, cfg, steps),
        headings: Interval::new(ranges[2].lo - turn, ranges[2].hi + turn),
        body: None,
    }
}

/// ∫|x| over `steps` steps of the dynamic unicycle's brake of the rate x whose derivative is
/// input `input` (v by a, ω by α), from x in `x`.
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
    use crate::core::generic::{test_config, InputRates, Vehicle};
    use crate::core::model::omni::Omni;
    use crate::core::model::unicycle::Unicycle;
    use crate::core::model::unicycle_dynamic::UnicycleDynamic;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `test_config` with `rates`.
    fn model_config<const NX: usize, const NU: usize>(
        lower: [f64; NU],
        upper: [f64; NU],
        rates: Option<InputRates<NU>>,
    ) -> ModelConfig<NX, NU> {
        ModelConfig {
            rates,
            ..test_config(lower, upper, Vec::new())
        }
    }

    fn largest<const NU: usize>(pieces: &[BrakeReach<NU>], u: &SVector<f64, NU>) -> f64 {
        pieces
            .iter()
            .map(|p| p.at(u))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The farthest along `a` from its start a brake run through the exact flow gets,
    /// checked at ten instants a step, and its headings: what `BrakeMotion::along` and
    /// its `headings` must bound.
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
            held = model.admissible(&cfg.rates.map_or(b, |r| r.reachable(&b, &held, h)));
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
        let d = UnicycleDynamic
            .brake_motion(&ranges, &[Interval::point(0.0); 2], &cfg, 20)
            .along(up, &[Interval::point(0.0); 2]);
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
        let d = Omni
            .brake_motion(&still, &point, &omni, 20)
            .along(up, &point);
        let at = SVector::<f64, 3>::new(0.0, 1.0, 0.0);
        assert!((largest(&d, &at) - 0.95).abs() < 1e-8, "{d:?}");
        // Across the motion, at a fixed heading, it moves nothing.
        let d = Omni
            .brake_motion(&still, &point, &omni, 20)
            .along([1.0, 0.0], &point);
        assert!(largest(&d, &at).abs() < 1e-8, "{d:?}");
        // Over the whole of U's v_y (both signs): four pieces, the chords through −1, 0, 1;
        // at 0.5 m/s the bound is 0.475 m, the run 0.225 m.
        let box_u = [
            Interval::new(-1.0, 1.0),
            Interval::new(-1.0, 1.0),
            Interval::point(0.0),
        ];
        let d = Omni
            .brake_motion(&still, &box_u, &omni, 20)
            .along(up, &box_u);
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
            let bound = largest(
                &Omni
                    .brake_motion(&ranges, &previous, &omni, 20)
                    .along(a, &previous),
                &u,
            );
            let (run, turn) = braked(&Omni, &omni, (x, u), (20, a));
            let within = Omni.brake_motion(&ranges, &previous, &omni, 20).headings;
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
            let pieces = UnicycleDynamic
                .brake_motion(&ranges, &none, &dynamic, 12)
                .along(a, &none);
            let bound = largest(&pieces, &SVector::zeros());
            let (run, turn) = braked(&UnicycleDynamic, &dynamic, (x, SVector::zeros()), (12, a));
            let within = UnicycleDynamic
                .brake_motion(&ranges, &none, &dynamic, 12)
                .headings;
            turned &= within.lo <= turn.lo && turn.hi <= within.hi;
            worst = worst.max(run / bound);
            past_half += usize::from(run > 0.5 * bound);
        }
        let rates = InputRates {
            lo: [-0.5, -2.0],
            hi: [0.3, 2.0],
        };
        let unicycle = model_config::<3, 2>([-0.2, -1.0], [1.0, 1.0], Some(rates));
        for _ in 0..2000 {
            let previous = [span(&mut rng, -0.2, 1.0), span(&mut rng, -1.0, 1.0)];
            let u = SVector::<f64, 2>::from_fn(|i, _| {
                rng.random_range(previous[i].lo..=previous[i].hi)
            });
            let heading = span(&mut rng, -3.0, 3.0);
            let x = SVector::<f64, 3>::new(0.0, 0.0, rng.random_range(heading.lo..=heading.hi));
            let ranges = [Interval::WHOLE, Interval::WHOLE, heading];
            let a = direction(&mut rng);
            let motion = Unicycle.brake_motion(&ranges, &previous, &unicycle, 20);
            let bound = largest(&motion.along(a, &previous), &u);
            let (run, turn) = braked(&Unicycle, &unicycle, (x, u), (20, a));
            turned &= motion.headings.lo <= turn.lo && turn.hi <= motion.headings.hi;
            worst = worst.max(run / bound);
            past_half += usize::from(run > 0.5 * bound);
        }
        println!(
            "  brake runs: farthest / bound at most {worst:.4}; {past_half} of 6000 past half"
        );
        assert!(worst <= 1.0, "{worst}");
        assert!(turned, "a run turned outside its headings");
        assert!(past_half > 150, "{past_half}");
    }
}
