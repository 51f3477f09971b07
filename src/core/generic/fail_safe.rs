//! Passive safety as a constraint for any model (docs/motion-models.md, "Passive safety"):
//! the unicycle's rows of `core::fail_safe`, read through [`Model`]. Every predicted set's
//! continuation under an actuation failure stays clear of the walls and obstacles at every
//! instant of the failure horizon T.
//!
//! For predicted step j the set is X_{k+j} = {x* + dx_j + G_j ξ}, its states within the tube's
//! ranges R_j. Under a constant input u the flow for τ seconds, expanded at the tube's
//! expansion point x̄_j and an input ū,
//!
//! ```text
//! φ_τ(x, u) ∈ φ_τ(x̄_j, ū) + A_τ (x − x̄_j) + B_τ (u − ū) ⊕ L_τ,
//! ```
//!
//! L_τ = `Model::remainder_bound` with step τ over R_j and the input's box, widened by the
//! flow's enclosure half-widths and the rounding allowance as the tube's L_j are. So the
//! continuation at τ lies in S_τ = {φ_τ(x̄_j, ū) + A_τ (x* + dx_j − x̄_j) + B_τ (du_j + u* − ū)}
//! ⊕ A_τ G_j ⊕ L_τ, affine in the QP's variables: each half-plane a·p ≤ β gives the row
//! a·P(A_τ dx_j + B_τ du_j) ≤ β − a·P(φ_τ + A_τ (x* − x̄_j) + B_τ (u* − ū)) − h_{P A_τ G_j}(a)
//! − |a|·|P L_τ| − the footprint's support over the window's headings − the bulge.
//!
//! - a held input (`zero`: u = 0, the velocity models stand and the dynamic unicycle coasts;
//!   `nominal`: u*; `brake` of a velocity model without acceleration limits: its stop input)
//!   from t_{k+j}, τ = 0, σ, …, Mh (M = ⌈T/h⌉), j = 1..N, with no du_j (B_τ (u − ū) = 0);
//! - `stuck`: u_{k+j} held, j = 0..N−1: its first step is the plan's own (the swept rows keep
//!   it clear), then τ = h, h + σ, …, (M + 1)h, ū the centre of the step's input box and L_τ
//!   over the box.
//!
//! σ = Mh/S with S = ⌈M/6⌉ segments. Between two samples the input is constant, so the
//! swept rule holds for any spacing: both ends of a segment against one half-plane (an
//! obstacle's in its moving frame, `Obstacle::swept_separator`), each held off it by the
//! bulge σ²·sup|p̈|/8 over the window's ranges (`Model::step_ranges` over the whole window,
//! `Model::position_acceleration`); a wall is one half-plane for every sample.

use nalgebra::{DMatrix, SMatrix, SVector};

use super::mpc::{support, Body, Tube, ROW_MARGIN};
use super::planner::ROUNDING_ALLOWANCE;
use super::{ModelConfig, Vehicle};
use crate::core::config::{FailureMode, PassiveSafety};
use crate::core::geometry::Point;
use crate::core::interval::Interval;
use crate::core::model::{Boxes, Model};
use crate::core::qp::ExtraRow;
use crate::core::world::World;

/// Segments of the failure window, one per about six steps of h (as the unicycle's).
const STEPS_PER_SEGMENT: usize = 6;

/// What the actuator does after a failure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FailureInput<const NU: usize> {
    /// This input, from the failure on.
    Held(SVector<f64, NU>),
    /// The input of the step the failure happens in, held.
    Stuck,
    /// [`Vehicle::brake_input`] at each step's start, within the acceleration limits from the
    /// input before: an input that changes as the vehicle slows. `pieces` is the model's
    /// [`Vehicle::BRAKE_PIECES`]: the rows per wall and obstacle at each step.
    Brake { pieces: usize },
}

/// Passive safety as a constraint: the failures (named, each with its input) and T (s).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelPassive<const NU: usize> {
    pub failures: Vec<(FailureMode, FailureInput<NU>)>,
    pub horizon: f64,
}

impl<const NU: usize> ModelPassive<NU> {
    /// The failures and T, as replies echo them.
    pub fn resolved(&self) -> PassiveSafety {
        let modes: Vec<FailureMode> = self.failures.iter().map(|(m, _)| *m).collect();
        PassiveSafety::new(&modes, self.horizon)
    }

    /// M = ⌈T/h⌉ (at least 1).
    pub fn steps(&self, h: f64) -> usize {
        let m = (self.horizon / h - 1e-9).ceil();
        if m.is_finite() && m >= 1.0 {
            m as usize
        } else {
            1
        }
    }

    /// S = ⌈M/6⌉.
    pub fn segments(&self, h: f64) -> usize {
        self.steps(h).div_ceil(STEPS_PER_SEGMENT)
    }

    /// The failures whose rows are written: a held input listed twice (`zero` and `nominal`
    /// at u* = 0, or `brake` at the stop input 0) once.
    fn distinct(&self) -> Vec<FailureInput<NU>> {
        let mut out: Vec<FailureInput<NU>> = Vec::new();
        for (_, f) in &self.failures {
            if !out.contains(f) {
                out.push(*f);
            }
        }
        out
    }

    /// The rows it adds to a QP of horizon N in a world of `walls` walls and `obstacles`
    /// obstacles: per failure and predicted step, S + 1 per wall and 2S per obstacle (one
    /// per wall and obstacle for `brake`).
    pub fn row_count(&self, horizon: usize, h: f64, walls: usize, obstacles: usize) -> usize {
        let s = self.segments(h);
        self.distinct()
            .iter()
            .map(|f| match f {
                FailureInput::Brake { pieces } => horizon * (walls + obstacles) * pieces,
                _ => horizon * (walls * (s + 1) + obstacles * 2 * s),
            })
            .sum()
    }
}

/// One sample of a continuation: the position rows of φ_τ, A_τ, B_τ and L_τ at the expansion
/// point, and P A_τ G_j.
struct Sample<const NX: usize, const NU: usize> {
    centre: Point,
    a: SMatrix<f64, 2, NX>,
    b: SMatrix<f64, 2, NU>,
    spread: DMatrix<f64>,
    error: Point,
}

/// Appends the passive rows of the QP of `tube` (module docs) to `rows`.
#[allow(clippy::too_many_arguments)]
pub fn push_rows<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    cfg: &ModelConfig<NX, NU>,
    passive: &ModelPassive<NU>,
    tube: &Tube<'_, NX, NU>,
    generators: &[DMatrix<f64>],
    (world, walls): (&World, &[(Point, f64)]),
    rows: &mut Vec<ExtraRow<NX, NU>>,
) {
    let (n, h) = (cfg.horizon, cfg.step);
    let m = passive.steps(h);
    let s = passive.segments(h);
    let sigma = m as f64 * h / s as f64;
    let u_op = cfg.operating_input;
    for failure in passive.distinct() {
        if let FailureInput::Brake { pieces } = failure {
            let at = (world, walls);
            push_brake_rows(model, cfg, (m, pieces), tube, generators, at, rows);
            continue;
        }
        for j in 0..n {
            // The failure's set, its input box, expansion input and first instant.
            let (step, input, ubar, first) = match failure {
                FailureInput::Held(u) => (
                    j + 1,
                    std::array::from_fn(|i| Interval::point(u[i])),
                    u,
                    0.0,
                ),
                // (`brake` wrote its own rows above.)
                FailureInput::Stuck | FailureInput::Brake { .. } => {
                    let (lo, hi) = tube.boxes[j];
                    let input = std::array::from_fn(|i| Interval::new(lo[i], hi[i]));
                    (j, input, (lo + hi) * 0.5, h)
                }
            };
            let input: [Interval; NU] = input;
            let xbar = tube.lin.centres[step];
            let ranges = tube.lin.ranges[step];
            let window = model.step_ranges(&ranges, &input, first + m as f64 * h);
            let bulge =
                sigma * sigma * model.position_acceleration(&window, &input) / 8.0 * (1.0 + 1e-9);
            let body = Body::over(&world.footprint, window[2]);
            let boxes = Boxes {
                state: ranges,
                input,
            };
            let samples: Vec<Sample<NX, NU>> = (0..=s)
                .map(|i| {
                    let tau = first + i as f64 * sigma;
                    sample(model, (&xbar, &ubar), &boxes, tau, &generators[step])
                })
                .collect();
            // The part of each row's left side fixed by the tube: φ_τ(x̄, ū) + A_τ (x* − x̄_j)
            // + B_τ (u* − ū), and the extent of A_τ G_j, L_τ and the body along a.
            let offset = |p: &Sample<NX, NU>, a: Point| {
                let c = p.a * (tube.x_op - xbar) + p.b * (u_op - ubar);
                a[0] * (p.centre[0] + c[0]) + a[1] * (p.centre[1] + c[1])
            };
            let extent = |p: &Sample<NX, NU>, a: Point| {
                support(&p.spread, a)
                    + a[0].abs() * p.error[0]
                    + a[1].abs() * p.error[1]
                    + body.support(a)
            };
            let mut push = |p: &Sample<NX, NU>, a: Point, beta: f64| {
                let e = a[0] * p.a.row(0) + a[1] * p.a.row(1);
                let f = a[0] * p.b.row(0) + a[1] * p.b.row(1);
                let held = matches!(failure, FailureInput::Held(_));
                rows.push(ExtraRow {
                    step,
                    state: std::array::from_fn(|i| e[i]),
                    input: if held {
                        [0.0; NU]
                    } else {
                        std::array::from_fn(|i| f[i])
                    },
                    previous: [0.0; NU],
                    bound: beta - offset(p, a) - extent(p, a) - bulge - ROW_MARGIN,
                });
            };
            for &(a, beta) in walls {
                for p in &samples {
                    push(p, a, beta);
                }
            }
            let t0 = tube.time + (step as f64) * h;
            for obstacle in &world.obstacles {
                for i in 0..s {
                    let (p, q) = (&samples[i], &samples[i + 1]);
                    let tau = first + i as f64 * sigma;
                    let (a, beta_start, beta_end) = obstacle.swept_separator(
                        t0 + tau,
                        sigma,
                        p.centre,
                        q.centre,
                        |a| extent(p, a),
                        |a| extent(q, a),
                    );
                    push(p, a, beta_start);
                    push(q, a, beta_end);
                }
            }
        }
    }
}

/// The `brake` failure's rows (module docs): from X_{k+j}, j = 1..N, braking after u_{k+j−1}
/// moves the vehicle along a unit a at most `BrakeMotion::along` = max_p (o_p + s_p·u_{k+j−1})
/// over the M steps of the window, and turns it within its `headings` Θ
/// ([`Vehicle::brake_motion`]), so the set, moved so and with the footprint over Θ, stays off
/// a half-plane for the whole window.
/// Per piece p: a·P dx_j + s_p·du_{j−1} ≤ β − a·P x* − h_{P G_j}(a) − h_{body(Θ)}(a) − o_p −
/// s_p·u*, β a wall's, or an obstacle's over [t_{k+j}, t_{k+j} + Mh]
/// (`Obstacle::stop_separator`, the obstacle moving). A bound with fewer pieces than `pieces`
/// fills the rest with 0 ≤ 1, so that the QP's pattern stays.
fn push_brake_rows<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    cfg: &ModelConfig<NX, NU>,
    (steps, pieces): (usize, usize),
    tube: &Tube<'_, NX, NU>,
    generators: &[DMatrix<f64>],
    (world, walls): (&World, &[(Point, f64)]),
    rows: &mut Vec<ExtraRow<NX, NU>>,
) {
    let h = cfg.step;
    let (x_op, u_op) = (tube.x_op, cfg.operating_input);
    for j in 1..=cfg.horizon {
        let (lo, hi) = tube.boxes[j - 1];
        let previous = std::array::from_fn(|i| Interval::new(lo[i], hi[i]));
        let motion = model.brake_motion(&tube.lin.ranges[j], &previous, cfg, steps);
        let reach = |a: Point| motion.along(a, &previous);
        let body = Body::over(&world.footprint, motion.headings);
        let g = &generators[j];
        let extent = |a: Point| {
            let farthest = reach(a)
                .iter()
                .map(|r| r.farthest(&previous))
                .fold(0.0, f64::max);
            support(g, a) + body.support(a) + farthest
        };
        let centre = tube.lin.centres[j];
        let t_j = tube.time + j as f64 * h;
        let obstacles = world
            .obstacles
            .iter()
            .map(|o| o.stop_separator(t_j, steps as f64 * h, [centre[0], centre[1]], extent));
        for (a, beta) in walls.iter().copied().chain(obstacles) {
            let mut state = [0.0; NX];
            state[0] = a[0];
            state[1] = a[1];
            let fixed = beta - (a[0] * x_op[0] + a[1] * x_op[1]) - support(g, a) - body.support(a);
            let reach = reach(a);
            debug_assert!(reach.len() <= pieces && !reach.is_empty());
            for p in 0..pieces {
                rows.push(match reach.get(p) {
                    Some(r) => ExtraRow {
                        step: j,
                        state,
                        input: [0.0; NU],
                        previous: r.slope,
                        bound: fixed - r.at(&u_op) - ROW_MARGIN,
                    },
                    None => ExtraRow {
                        step: j,
                        state: [0.0; NX],
                        input: [0.0; NU],
                        previous: [0.0; NU],
                        bound: 1.0,
                    },
                });
            }
        }
    }
}

/// The continuation's sample at τ from the expansion point (the identity at τ = 0).
fn sample<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    (xbar, ubar): (&SVector<f64, NX>, &SVector<f64, NU>),
    boxes: &Boxes<NX, NU>,
    tau: f64,
    g: &DMatrix<f64>,
) -> Sample<NX, NU> {
    let (centre, a, b, error) = if tau > 0.0 {
        let (next, a, b) = model.flow_and_jacobians(xbar, ubar, tau);
        let l = model.remainder_bound(boxes, (xbar, ubar), tau);
        let w = model.flow_widths(xbar, ubar, tau);
        let allowance = |i: usize| l[i] + w[i] + ROUNDING_ALLOWANCE * (1.0 + next[i].abs());
        (next, a, b, [allowance(0), allowance(1)])
    } else {
        (*xbar, SMatrix::identity(), SMatrix::zeros(), [0.0, 0.0])
    };
    let pa: SMatrix<f64, 2, NX> = a.fixed_rows::<2>(0).into_owned();
    let pa_dyn = DMatrix::from_fn(2, NX, |r, c| pa[(r, c)]);
    Sample {
        centre: [centre[0], centre[1]],
        a: pa,
        b: b.fixed_rows::<2>(0).into_owned(),
        spread: pa_dyn * g,
        error,
    }
}
