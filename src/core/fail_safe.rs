//! Passive safety as a constraint (docs/error-bounds.md, "Passive safety"): the rows that
//! keep every predicted set's continuation under an actuation failure clear of the walls
//! and obstacles, at every instant of the failure horizon T.
//!
//! For predicted step j the set is X_{k+j} = {x* + dx_j + G_j ξ}. Under a constant input u
//! the exact flow for τ seconds, F_τ(x, u) = φ_τ(x, u) ((4.1) under zero-order hold, the
//! [`flow`] of step τ), is expanded at (x̄_j, ū):
//!
//! ```text
//! F_τ(x, u) ∈ F_τ(x̄_j, ū) + A_τ (x − x̄_j) + B_τ (u − ū) ⊕ L_τ,
//! ```
//!
//! L_τ the Lagrange remainder of `model::unicycle::remainder_bound` with step τ over θ ∈ Θ_j (the
//! tube's heading range) and u in its box ([`remainder_up_to`]: one heading range for
//! every τ of the continuation). So the continuation at τ lies in the zonotope
//! S_τ = {d_τ + A_τ dx_j + B_τ du_j} ⊕ A_τ G_j ⊕ L_τ, affine in the QP's variables:
//! its rows are a·(A_τ dx_j + B_τ du_j) ≤ β − a·d_τ − h_{A_τ G_j}(a) − h_{L_τ}(a).
//!
//! - `stuck` holds u_{k+j}: the actuator may stick at any instant of step j, so S_τ for
//!   τ = h, h + σ, …, (M + 1)h covers [t_{k+j}, t_{k+j+1} + T] (M = ⌈T/h⌉, σ = Mh/S for
//!   S = ⌈M/6⌉ segments); its first step is the plan's own, which the swept rows keep clear.
//! - `nominal` holds u* from t_{k+j}: S_τ for τ = h, …, Mh, with B_τ du_j absent. With
//!   ω* = 0 every trajectory is a straight segment, p(τ) = p + v*·τ·(cos θ, sin θ), affine
//!   in τ: the two ends τ = 0 and τ = Mh alone bound every instant (the bulge is 0), and
//!   so one segment replaces the M.
//!   With u* = 0 it is the `zero` continuation: no rows of its own when `zero` is listed.
//! - `zero` (v = ω = 0) stays in X_{k+j}: the plan's own rows keep it clear of the walls
//!   and the static obstacles; a moving obstacle must not run into it within T (the stop
//!   row of [`Obstacle::stop_separator`] at every j).
//!
//! Between two samples of a continuation the input is constant, so the swept-set rule of
//! [`super::swept`] applies unchanged for any spacing σ: both ends of each segment tightened
//! by the arc's bulge over σ, each obstacle's two rows sharing one half-plane in its moving
//! frame.
//!
//! **Out of reach.** The vehicle's speed is at most v̄ (the largest |v| of the boxes and of
//! u*), so from X_k it stays within P_k ⊕ disc(v̄·t) (P_k the positions of X_k). A wall or
//! obstacle farther than that from P_k over the whole window of a continuation (a moving
//! one swept along its velocity, as in [`super::certificate::stop_clearance`]) cannot be
//! touched by it by a sample's time: its rows there would be redundant, and are written as
//! the row 0 ≤ 1 instead, so that the QP's pattern stays fixed while the solvers skip them.

use std::borrow::Borrow;
use std::cell::RefCell;

use nalgebra::{DMatrix, Matrix3, Matrix3x2};

use super::config::InputBox;
use super::config::{FailureMode, PassiveSafety};
use super::geometry::{convex_hull, Point};
use super::interval::Interval;
use super::model::unicycle::{remainder_up_to, Remainder};
use super::mpc::StepData;
use super::qp::ExtraRow;
use super::swept::{bulge, bulge_over};
use super::unicycle::{flow, flow_and_jacobians, Input, State};
use super::world::{position_polygon, Obstacle};
use super::zonotope::Zonotope;

/// The row written for a wall or obstacle out of reach: 0 ≤ 1.
fn redundant(step: usize) -> ExtraRow {
    ExtraRow {
        step,
        state: [0.0; 3],
        input: [0.0; 2],
        previous: [0.0; 2],
        bound: 1.0,
    }
}

/// How far each wall and obstacle is from X_k's positions P_k (an obstacle swept along its
/// velocity over the longest window of any continuation, so that one distance per obstacle
/// serves every continuation: a shorter window only brings it nearer to being out of reach).
/// The same for every QP of one control step (X_k, its time and the layout's window), so a
/// planner computes it once per step ([`super::mpc::QpLayout::passive_rooms`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Rooms {
    wall: Vec<f64>,
    obstacle: Vec<f64>,
    /// The longest window (s) the obstacles were swept over.
    window: f64,
}

impl Rooms {
    /// The rooms of X_k = `state` at `time` for the walls and obstacles of `fs` over the
    /// longest window of a layout of horizon N = `horizon` and step `h`.
    pub fn new(fs: &FailSafe<'_>, state: &Zonotope, time: f64, (horizon, h): (usize, f64)) -> Self {
        let window = fs.window(horizon, h);
        // The walls need only the support of X_k along their normals; the obstacles its
        // position polygon (computed only when there are obstacles).
        let (c, g) = (state.center(), state.generators());
        let wall = fs
            .walls
            .iter()
            .map(|&(a, b)| {
                let extent: f64 = (0..g.ncols())
                    .map(|i| (a[0] * g[(0, i)] + a[1] * g[(1, i)]).abs())
                    .sum();
                let room = b - (a[0] * c[0] + a[1] * c[1]) - extent;
                if room.is_finite() {
                    room
                } else {
                    f64::NEG_INFINITY
                }
            })
            .collect();
        let polygon = if fs.obstacles.is_empty() {
            None
        } else {
            position_polygon(state)
        };
        let obstacle = fs
            .obstacles
            .iter()
            .map(|o| {
                // A set with non-finite entries: everything is in reach.
                let Some(p) = &polygon else {
                    return f64::NEG_INFINITY;
                };
                let w = o.velocity();
                let swept = if o.is_moving() {
                    let back = p
                        .iter()
                        .map(|q| [q[0] - w[0] * window, q[1] - w[1] * window]);
                    convex_hull(&p.iter().copied().chain(back).collect::<Vec<_>>())
                } else {
                    p.clone()
                };
                o.clearance(time, &swept)
            })
            .collect();
        Self {
            wall,
            obstacle,
            window,
        }
    }
}

/// The rooms of X_k with the speed bound v̄ and the rows' margin.
struct Start<'r> {
    wall_room: &'r [f64],
    obstacle_room: &'r [f64],
    speed: f64,
    margin: f64,
}

impl Start<'_> {
    /// How far a vehicle from X_k that drives at most `drive` s (within the longest window)
    /// can reach: with the rows' margin, which holds the body's reach (docs/footprint.md
    /// (F4)), a wall or obstacle is in reach when its room is within it.
    fn radius(&self, drive: f64) -> f64 {
        self.speed * drive + self.margin
    }
}

/// What the rows of one layout are made of: the failures and T, the walls as unit
/// half-planes a·p ≤ b, the obstacles, the wall margin of every row.
#[derive(Debug, Clone, Copy)]
pub struct FailSafe<'a> {
    pub passive: &'a PassiveSafety,
    pub walls: &'a [(Point, f64)],
    pub obstacles: &'a [Obstacle],
    pub margin: f64,
}

/// The nominal tube along which the continuations are expanded: the expected states x̄_j
/// (the exact flow of the nominal plan, clamped into the boxes, from the centre of X_k),
/// the inputs ū_j and the heading ranges Θ_j, j = 0..N. The states and inputs are those
/// kept in [`Flows`].
#[derive(Debug, Clone, PartialEq)]
pub struct Tube<'f> {
    pub states: &'f [State],
    pub inputs: &'f [Input],
    pub theta: Vec<Interval>,
}

impl<'f> Tube<'f> {
    /// Along `step.nominal` (u* where absent) inside the step's boxes. Θ_{j+1} = Θ_j + h·Ω_j:
    /// θ has no model error, so this holds for every state of X_{k+j} under every input of
    /// the boxes (the recursion of `tight::linearise` and of Algorithm 1's θ interval). The
    /// states come from `flows` when they hold this tube's (else they are computed and kept
    /// there, its samples forgotten). Returns the tube and the samples' store.
    pub fn along(
        step: &StepData<'_>,
        boxes: &[InputBox],
        flows: &'f mut Flows,
    ) -> (Self, &'f mut Samples) {
        let n = boxes.len();
        let c = step.state.center();
        let radius: f64 = step.state.generators().row(2).iter().map(|g| g.abs()).sum();
        let x0 = State::new(c[0], c[1], c[2]);
        let mut th = Interval::centered(c[2], radius);
        let mut theta = Vec::with_capacity(n + 1);
        // The inputs are written over the kept ones in place: the key is compared as it is
        // built, without a vector of its own.
        let mut fresh = flows.x0 == Some(x0) && flows.step == step.step && flows.inputs.len() == n;
        flows.inputs.truncate(n);
        for (j, bx) in boxes.iter().enumerate() {
            let (lo, hi) = (step.u_op + bx.lo, step.u_op + bx.hi);
            let u = step
                .nominal
                .and_then(|n| n.get(j))
                .copied()
                .unwrap_or(*step.u_op);
            let u = Input::new(u[0].clamp(lo[0], hi[0]), u[1].clamp(lo[1], hi[1]));
            match flows.inputs.get_mut(j) {
                Some(kept) if *kept == u => {}
                Some(kept) => (*kept, fresh) = (u, false),
                None => {
                    flows.inputs.push(u);
                    fresh = false;
                }
            }
            theta.push(th);
            th = th.add(&Interval::new(step.step * lo[1], step.step * hi[1]));
        }
        theta.push(th);
        if !fresh {
            let mut x = x0;
            flows.states.clear();
            flows.states.push(x);
            for u in &flows.inputs {
                x = flow(&x, u, step.step);
                flows.states.push(x);
            }
            flows.samples.0.clear();
            (flows.x0, flows.step) = (Some(x0), step.step);
        }
        let tube = Self {
            states: &flows.states,
            inputs: &flows.inputs,
            theta,
        };
        (tube, &mut flows.samples)
    }
}

/// The exact flows a nominal tube's rows need: its states and every continuation sample's
/// (F_τ, A_τ, B_τ), in the order [`FailSafe::rows`] takes them. They depend only on x_k, h
/// and the tube's inputs, so the QPs of one control step along one nominal plan (a missed
/// guess, the next guess or trust region, the check of a guess) share them: a planner keeps
/// one per step and passes it in [`StepData::passive_flows`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Flows {
    /// The key: x_k's centre, h and the tube's inputs.
    x0: Option<State>,
    step: f64,
    inputs: Vec<Input>,
    states: Vec<State>,
    samples: Samples,
}

/// The continuation samples' (F_τ, A_τ, B_τ) of one [`Flows`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples(Vec<(State, Matrix3<f64>, Matrix3x2<f64>)>);

impl Samples {
    /// The flow of sample `index` for `x`, `u`, `tau`: kept from an earlier call, or
    /// computed now (the samples are asked for in the same order every time).
    fn sample(
        &mut self,
        index: usize,
        x: &State,
        u: &Input,
        tau: f64,
    ) -> (State, Matrix3<f64>, Matrix3x2<f64>) {
        if let Some(f) = self.0.get(index) {
            return *f;
        }
        debug_assert_eq!(index, self.0.len());
        let f = flow_and_jacobians(x, u, tau);
        self.0.push(f);
        f
    }
}

/// One continuation sample S_τ as the QP sees it (module docs).
struct Sample<'g> {
    /// d_τ: the constant part (absolute coordinates).
    offset: State,
    /// ∂/∂dx_j and ∂/∂du_j (zero for `nominal`).
    a: Matrix3<f64>,
    b: Matrix3x2<f64>,
    /// G_j (the generators of S_τ are A_τ G_j: their support along a is that of G_j along
    /// A_τ'a, so the product is never formed).
    generators: &'g DMatrix<f64>,
    /// Half-widths of L_τ in x and y.
    remainder: [f64; 2],
    /// Where the set is expected: F_τ(x̄_j, ū).
    expected: Point,
}

impl<'g> Sample<'g> {
    /// X_{k+j} itself (τ = 0): no map, no remainder.
    fn identity(x_op: &State, g: &'g DMatrix<f64>, expected: &State) -> Self {
        Self {
            offset: *x_op,
            a: Matrix3::identity(),
            b: Matrix3x2::zeros(),
            generators: g,
            remainder: [0.0, 0.0],
            expected: [expected[0], expected[1]],
        }
    }

    /// A_τ'(a, 0): the row's coefficients on dx_j.
    fn pulled_back(&self, a: Point) -> [f64; 3] {
        [
            a[0] * self.a[(0, 0)] + a[1] * self.a[(1, 0)],
            a[0] * self.a[(0, 1)] + a[1] * self.a[(1, 1)],
            a[0] * self.a[(0, 2)] + a[1] * self.a[(1, 2)],
        ]
    }

    /// h_S(a) less the centre: Σ_i |(A_τ'a)·g_i| over the columns of G_j, and L_τ's.
    fn extent(&self, a: Point) -> f64 {
        let c = self.pulled_back(a);
        let g = self.generators;
        let generators: f64 = (0..g.ncols())
            .map(|i| (c[0] * g[(0, i)] + c[1] * g[(1, i)] + c[2] * g[(2, i)]).abs())
            .sum();
        generators + a[0].abs() * self.remainder[0] + a[1].abs() * self.remainder[1]
    }

    /// The row a·p ≤ β on every point of S_τ, with the wall margin.
    fn row(&self, step: usize, a: Point, beta: f64, margin: f64) -> ExtraRow {
        let state = self.pulled_back(a);
        let input = [
            a[0] * self.b[(0, 0)] + a[1] * self.b[(1, 0)],
            a[0] * self.b[(0, 1)] + a[1] * self.b[(1, 1)],
        ];
        let centre = a[0] * self.offset[0] + a[1] * self.offset[1];
        ExtraRow {
            step,
            state,
            input,
            previous: [0.0; 2],
            bound: beta - centre - self.extent(a) - margin,
        }
    }
}

/// How many rows [`FailSafe::rows`] writes for horizon N, step h and u*: fixed per layout,
/// so that the QP's pattern never changes.
pub fn row_count(
    passive: &PassiveSafety,
    horizon: usize,
    h: f64,
    u_op: &Input,
    walls: usize,
    obstacles: &[Obstacle],
) -> usize {
    let m = passive.steps(h);
    let (nw, no) = (walls, obstacles.len());
    let moving = obstacles.iter().filter(|o| o.is_moving()).count();
    let mut rows = 0;
    if passive.has(FailureMode::Zero) {
        rows += moving * (horizon + 1);
    }
    if writes_nominal(passive, u_op) {
        rows += (horizon + 1)
            * match nominal_segments(m, u_op) {
                1 => nw + 2 * no,
                _ => nw * (m + 1) + 2 * no * m,
            };
    }
    if passive.has(FailureMode::Stuck) {
        rows += horizon * (nw * stuck_wall_samples(m) + 2 * no * stuck_segments(m));
    }
    rows
}

/// How many steps of h one segment of a `stuck` continuation spans at most (0.6 s at the
/// thesis's h): measured (BENCHMARKS.md, "Passive safety as a constraint"), each segment's
/// rows cost as much as a step's and its bulge grows with σ².
const STUCK_STRIDE: usize = 6;

/// The segments the `stuck` continuation over (h, (M + 1)h] is cut into: ⌈M / stride⌉ of
/// σ = M·h / segments each. Any spacing is sound with its own bulge (module docs).
fn stuck_segments(m: usize) -> usize {
    m.div_ceil(STUCK_STRIDE).max(1)
}

/// Rows per wall of a `stuck` continuation of M steps: one per sample after the first when
/// the segments are steps of h, else one per sample (module docs).
fn stuck_wall_samples(m: usize) -> usize {
    let s = stuck_segments(m);
    if s == m {
        s
    } else {
        s + 1
    }
}

/// Whether `nominal` has rows of its own: with u* = 0 its continuation is X_{k+j} standing
/// still, the `zero` failure's, whose rows (the plan's own for the walls and the static
/// obstacles, the stop rows for the moving ones) already keep it clear when `zero` is listed.
fn writes_nominal(passive: &PassiveSafety, u_op: &Input) -> bool {
    passive.has(FailureMode::Nominal)
        && !(passive.has(FailureMode::Zero) && u_op[0] == 0.0 && u_op[1] == 0.0)
}

/// The arc's bulge of a step of h under u*.
fn nominal_bulge(h: f64, u_op: &Input) -> f64 {
    bulge(h, u_op[0], u_op[1])
}

/// The segments the `nominal` continuation is cut into: one when ω* = 0 (a straight
/// line, module docs), else the M steps of h.
fn nominal_segments(m: usize, u_op: &Input) -> usize {
    if u_op[1] == 0.0 {
        1
    } else {
        m
    }
}

impl FailSafe<'_> {
    /// The longest window of any continuation from X_k: a stuck one from X_{k+N−1} ends at
    /// t_k + (N + M)h; a nominal or zero one from X_{k+N} at t_k + N h + T.
    fn window(&self, horizon: usize, h: f64) -> f64 {
        (horizon + self.passive.steps(h)) as f64 * h + self.passive.horizon
    }

    /// Every row, in the order of [`row_count`]: `zero`, `nominal`, `stuck`, each by step j.
    /// `generators` are G_{X_{k+j}}, j = 0..N; `boxes` the bounds on du_j.
    pub fn rows(
        &self,
        step: &StepData<'_>,
        boxes: &[InputBox],
        generators: &[impl Borrow<DMatrix<f64>>],
        out: &mut Vec<ExtraRow>,
    ) {
        let mut own = Flows::default();
        let mut kept = step.passive_flows.map(RefCell::borrow_mut);
        let flows = kept.as_deref_mut().unwrap_or(&mut own);
        let (tube, flows) = Tube::along(step, boxes, flows);
        let mut next_sample = 0;
        let n = boxes.len();
        let h = step.step;
        let speed = boxes
            .iter()
            .map(|b| {
                (step.u_op[0] + b.lo[0])
                    .abs()
                    .max((step.u_op[0] + b.hi[0]).abs())
            })
            .fold(step.u_op[0].abs(), f64::max);
        let m = self.passive.steps(h);
        let computed;
        let rooms = match step.passive_rooms {
            Some(r) if r.window == self.window(n, h) => r,
            _ => {
                computed = Rooms::new(self, step.state, step.time, (n, h));
                &computed
            }
        };
        let start = Start {
            wall_room: &rooms.wall,
            obstacle_room: &rooms.obstacle,
            speed: speed * (1.0 + 1e-9),
            margin: self.margin,
        };
        let time = |j: usize| step.time + j as f64 * h;
        let t_fail = self.passive.horizon;
        if self.passive.has(FailureMode::Zero) {
            for (j, g) in generators.iter().map(Borrow::borrow).enumerate() {
                let at = [tube.states[j][0], tube.states[j][1]];
                let x = Sample::identity(step.x_op, g, &tube.states[j]);
                let jh = j as f64 * h;
                let r = start.radius(jh);
                for (o, &room) in self.obstacles.iter().zip(start.obstacle_room) {
                    if !o.is_moving() {
                        continue;
                    }
                    out.push(if room <= r {
                        let (a, beta) = o.stop_separator(time(j), t_fail, at, |d| x.extent(d));
                        x.row(j, a, beta, self.margin)
                    } else {
                        redundant(j)
                    });
                }
            }
        }
        if writes_nominal(self.passive, step.u_op) {
            let b = nominal_bulge(h, step.u_op);
            let (v, w) = (step.u_op[0], step.u_op[1]);
            let segments = nominal_segments(m, step.u_op);
            let sigma = (m / segments) as f64 * h;
            let mut samples = Vec::with_capacity(segments + 1);
            for (j, g) in generators.iter().map(Borrow::borrow).enumerate() {
                let xbar = &tube.states[j];
                let (vi, wi) = (Interval::point(v), Interval::point(w));
                let l = remainder_up_to(tube.theta[j], vi, wi, (xbar[2], v, w), m as f64 * h);
                samples.clear();
                samples.push(Sample::identity(step.x_op, g, xbar));
                for i in 1..=segments {
                    let tau = i as f64 * sigma;
                    let f = flows.sample(next_sample, xbar, step.u_op, tau);
                    next_sample += 1;
                    samples.push(self.sample(step, xbar, g, (step.u_op, false), &l, (tau, f)));
                }
                // X_{k+j}'s own wall rows bound it at τ = 0 unless u* turns (then its arc's
                // bulge, larger than none, is on rows of its own).
                let first_wall = usize::from(segments == 1);
                let drive = (j as f64 * h, sigma);
                self.chain(
                    j,
                    &samples,
                    first_wall,
                    (time(j), sigma, b),
                    (&start, drive),
                    out,
                );
            }
        }
        if self.passive.has(FailureMode::Stuck) {
            let segments = stuck_segments(m);
            let sigma = m as f64 * h / segments as f64;
            let mut samples = Vec::with_capacity(segments + 1);
            for j in 0..n {
                let g = generators[j].borrow();
                let (lo, hi) = (step.u_op + boxes[j].lo, step.u_op + boxes[j].hi);
                let (v, w) = (Interval::new(lo[0], hi[0]), Interval::new(lo[1], hi[1]));
                let b = bulge_over(sigma, step.u_op, &boxes[j]);
                let (xbar, held) = (&tube.states[j], tube.inputs[j]);
                let at = (xbar[2], held[0], held[1]);
                let l = remainder_up_to(tube.theta[j], v, w, at, (m + 1) as f64 * h);
                samples.clear();
                samples.extend((0..=segments).map(|i| {
                    let tau = h + i as f64 * sigma;
                    let f = flows.sample(next_sample, xbar, &held, tau);
                    next_sample += 1;
                    self.sample(step, xbar, g, (&held, true), &l, (tau, f))
                }));
                // samples[0] is τ = h (X_{k+j+1}): the plan's own wall rows bound it less the
                // bulge of a step of h, enough when the segments are steps of h; a longer
                // segment's bulge needs both its ends tightened by it, so then the walls are
                // on samples[0] too. The obstacles on every segment from h to (M + 1)h.
                let first_wall = usize::from(segments == m);
                let drive = ((j + 1) as f64 * h, sigma);
                let timing = (time(j + 1), sigma, b);
                self.chain(j, &samples, first_wall, timing, (&start, drive), out);
            }
        }
    }

    /// S_τ for the continuation of X_{k+j} (generators `g`) expanded at (`xbar`, `held`),
    /// the input a decision variable when `free` (else data), L_τ from `remainder`, the flow
    /// (F_τ, A_τ, B_τ) at (`xbar`, `held`) given.
    fn sample<'g>(
        &self,
        step: &StepData<'_>,
        xbar: &State,
        g: &'g DMatrix<f64>,
        (held, free): (&Input, bool),
        remainder: &Remainder,
        (tau, (next, a, b)): (f64, (State, Matrix3<f64>, Matrix3x2<f64>)),
    ) -> Sample<'g> {
        let l = remainder.at(tau);
        // d_τ = F(x̄, ū) + A (x* − x̄) + B (u* − ū); the u part only when u is free.
        let mut offset = next + a * (step.x_op - xbar);
        let b = if free {
            offset += b * (step.u_op - held);
            b
        } else {
            Matrix3x2::zeros()
        };
        Sample {
            offset,
            a,
            b,
            generators: g,
            remainder: l,
            expected: [next[0], next[1]],
        }
    }

    /// The rows of one continuation: every wall on samples[`first_wall`..], every obstacle
    /// on both ends of every segment between consecutive samples, each less the bulge `b`;
    /// samples[0] is at time `t0`, σ apart, and `drive` = (d0, σ) its drive from X_k and
    /// theirs (d0 + i·σ). A wall or obstacle out of the reach of `start` by a sample's time
    /// (a segment's end) gets its rows there as [`redundant`].
    fn chain(
        &self,
        j: usize,
        samples: &[Sample],
        first_wall: usize,
        (t0, sigma, b): (f64, f64, f64),
        (start, (d0, dh)): (&Start, (f64, f64)),
        out: &mut Vec<ExtraRow>,
    ) {
        for (i, s) in samples.iter().enumerate().skip(first_wall) {
            let r = start.radius(d0 + i as f64 * dh);
            for (&(a, bound), &room) in self.walls.iter().zip(start.wall_room) {
                out.push(if room <= r {
                    s.row(j, a, bound - b, self.margin)
                } else {
                    redundant(j)
                });
            }
        }
        for (i, pair) in samples.windows(2).enumerate() {
            let (from, to) = (&pair[0], &pair[1]);
            let t = t0 + i as f64 * sigma;
            let r = start.radius(d0 + (i + 1) as f64 * dh);
            for (o, &room) in self.obstacles.iter().zip(start.obstacle_room) {
                if room > r {
                    out.extend([redundant(j), redundant(j)]);
                    continue;
                }
                let (a, start, end) = o.swept_separator(
                    t,
                    sigma,
                    from.expected,
                    to.expected,
                    |d| from.extent(d),
                    |d| to.extent(d),
                );
                out.push(from.row(j, a, start - b, self.margin));
                out.push(to.row(j, a, end - b, self.margin));
            }
        }
    }
}
