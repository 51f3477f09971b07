//! Samplers: points of zonotopes (vertices first, then uniform coefficients), of balls and
//! boxes, of input boxes (corners, and endpoints with probability 1/4 per coordinate), and
//! random zonotopes and directions. All randomness is the caller's seeded ChaCha8.

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use zonoplan::core::config::InputLimits;
use zonoplan::core::mpc::StepModel;
use zonoplan::core::unicycle::{Input, State};
use zonoplan::core::zonotope::Zonotope;

pub fn dv(v: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(v)
}

pub fn state_of(v: &DVector<f64>) -> State {
    State::new(v[0], v[1], v[2])
}

/// A random zonotope: centre in [−2, 2]^n, generators in [−1, 1]^{n×m}.
pub fn random_zonotope(rng: &mut ChaCha8Rng, n: usize, m: usize) -> Zonotope {
    let c = DVector::from_fn(n, |_, _| rng.random_range(-2.0..2.0));
    let g = DMatrix::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
    Zonotope::new(c, g).unwrap()
}

/// A random direction with entries in [−1, 1] (not normalised, norm above 1e-3).
pub fn random_direction(rng: &mut ChaCha8Rng, n: usize) -> DVector<f64> {
    loop {
        let d = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        if d.norm() > 1e-3 {
            return d;
        }
    }
}

/// A uniform point of the unit ℓ_2 ball in R^n (rejection from the cube).
pub fn sample_ball(rng: &mut ChaCha8Rng, n: usize) -> DVector<f64> {
    loop {
        let u = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        if u.norm() <= 1.0 {
            return u;
        }
    }
}

/// A point G ξ + c of `z` with ξ uniform in [−1, 1]^m.
pub fn sample_zonotope(rng: &mut ChaCha8Rng, z: &Zonotope) -> DVector<f64> {
    z.point_at(&DVector::from_column_slice(&uniform_coefficients(
        z.num_generators(),
        rng,
    )))
}

/// A 3-D zonotope with fixed-size columns, for fast point evaluation.
pub struct Sampler {
    pub center: State,
    pub columns: Vec<State>,
}

impl Sampler {
    pub fn new(z: &Zonotope) -> Self {
        Self {
            center: state_of(z.center()),
            columns: z
                .generators()
                .column_iter()
                .map(|c| State::new(c[0], c[1], c[2]))
                .collect(),
        }
    }

    /// The point with coefficients ξ (missing coefficients are 0).
    pub fn at(&self, xi: &[f64]) -> State {
        let mut p = self.center;
        for (g, &x) in self.columns.iter().zip(xi) {
            p += g * x;
        }
        p
    }
}

/// States of a set to start trajectories from: its extremal vertices along ±x, ±y, ±θ, then
/// `random` random vertices and `uniform` uniform points.
pub fn starts(set: &Zonotope, rng: &mut ChaCha8Rng, random: usize, uniform: usize) -> Vec<State> {
    let sampler = Sampler::new(set);
    let m = sampler.columns.len();
    let mut xis: Vec<Vec<f64>> = Vec::new();
    for axis in 0..3 {
        for s in [-1.0, 1.0] {
            xis.push(
                sampler
                    .columns
                    .iter()
                    .map(|g| if g[axis] < 0.0 { -s } else { s })
                    .collect(),
            );
        }
    }
    for _ in 0..random {
        xis.push(
            (0..m)
                .map(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 })
                .collect(),
        );
    }
    for _ in 0..uniform {
        xis.push(uniform_coefficients(m, rng));
    }
    xis.iter().map(|xi| sampler.at(xi)).collect()
}

/// Every vertex coefficient vector ξ ∈ {−1, 1}^m (m ≤ 10).
pub fn all_vertices(m: usize) -> Vec<Vec<f64>> {
    assert!(m <= 10, "{m} generators: too many vertices to list");
    (0..1usize << m)
        .map(|mask| {
            (0..m)
                .map(|i| if mask >> i & 1 == 1 { 1.0 } else { -1.0 })
                .collect()
        })
        .collect()
}

fn random_sign(rng: &mut ChaCha8Rng) -> f64 {
    if rng.random_bool(0.5) {
        1.0
    } else {
        -1.0
    }
}

/// Vertex coefficient vectors ξ ∈ {−1, 1}^m: all of them when m ≤ 10; otherwise, for each
/// axis and sign, 16 vertices extremal along that axis (ξ_i = s·sign(g_i,axis), the rest
/// random) and 256 random vertices.
pub fn vertex_coefficients(columns: &[State], rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let m = columns.len();
    if m <= 10 {
        return all_vertices(m);
    }
    let mut out = Vec::new();
    for axis in 0..3 {
        for s in [-1.0, 1.0] {
            for _ in 0..16 {
                out.push(
                    columns
                        .iter()
                        .map(|g| {
                            if g[axis] != 0.0 {
                                s * g[axis].signum()
                            } else {
                                random_sign(rng)
                            }
                        })
                        .collect(),
                );
            }
        }
    }
    for _ in 0..256 {
        out.push((0..m).map(|_| random_sign(rng)).collect());
    }
    out
}

/// ξ uniform in [−1, 1]^m.
pub fn uniform_coefficients(m: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..m).map(|_| rng.random_range(-1.0..=1.0)).collect()
}

/// A point of [lo, hi]: lo or hi with probability 1/4 each, else uniform.
pub fn biased(lo: f64, hi: f64, rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..4u8) {
        0 => lo,
        1 => hi,
        _ => rng.random_range(lo..=hi),
    }
}

/// An end of [lo, hi] (either with probability 1/2) when `corner`, else [`biased`]: the
/// Monte-Carlo checks of a remainder bound draw the corners of the box first, where it peaks.
pub fn end_or_biased(lo: f64, hi: f64, corner: bool, rng: &mut ChaCha8Rng) -> f64 {
    if !corner {
        biased(lo, hi, rng)
    } else if rng.random_bool(0.5) {
        lo
    } else {
        hi
    }
}

/// A box of inputs [lo, hi] (absolute or relative to u*, as the caller uses it).
pub type InputBox = (Input, Input);

/// U relative to u*: dv ∈ [0, dv_max], dω ∈ [−dω_max, dω_max].
pub fn limits_box(l: InputLimits) -> InputBox {
    let u = l.input_box();
    (u.lo, u.hi)
}

/// A point of the box, each coordinate `biased` (v first, then ω).
pub fn random_in_box(b: &InputBox, rng: &mut ChaCha8Rng) -> Input {
    Input::new(biased(b.0[0], b.1[0], rng), biased(b.0[1], b.1[1], rng))
}

/// Corner `c` (0..4) of a box: bit 0 picks v, bit 1 picks ω.
pub fn corner(b: &InputBox, c: usize) -> Input {
    Input::new(
        if c & 1 == 0 { b.0[0] } else { b.1[0] },
        if c & 2 == 0 { b.0[1] } else { b.1[1] },
    )
}

/// The four corners of a box.
pub fn corners(b: &InputBox) -> [Input; 4] {
    [corner(b, 0), corner(b, 1), corner(b, 2), corner(b, 3)]
}

/// The affine model of one horizon step in absolute coordinates, as the MPC uses it:
/// x⁺ = x* + A (x − x*) + B (u − u*) + c.
pub fn model_step(m: &StepModel, x_op: &State, u_op: &Input, x: &State, u: &Input) -> State {
    x_op + m.a * (x - x_op) + m.b * (u - u_op) + m.offset
}

/// Distance from p to the segment [a, b].
pub fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (ap[0] - t * ab[0]).hypot(ap[1] - t * ab[1])
}
