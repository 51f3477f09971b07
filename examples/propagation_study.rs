//! How conservative the §5.2 set propagation is, measured (RESULTS.md, "§5.2 set
//! propagation: soundness and conservatism").
//!
//! `cargo run --release --example propagation_study`
//!
//! For the Figure 5.4 case (one ω), the Figure 5.5 case (ω ∈ [−π/8, π/8], h = 0.05: one
//! step, and the last of 20 funnel steps), both models: the area of T's outer polygon
//! (K = 256 and 1024 support directions) over the area of the convex hull of more than
//! 1,000,000 exact end positions (`unicycle::flow`) including boundary samples, next to the
//! same ratio for zonotopes: the minimum-perimeter zonotope with M fixed generator
//! directions (M = 2 is the box; 4, 8, 16 evenly spaced in [0, π)) containing T's outer
//! polygon (an LP solved with Clarabel), the same containing the sample hull (the tightest
//! M-direction zonotope of the reachable set this study computes), and
//! `Ccg::enclosing_zonotope`. A sample hull is an inner approximation, so every ratio of an
//! enclosure is ≥ 1 up to the sampling's own shortfall.

use std::f64::consts::{FRAC_PI_4, FRAC_PI_8, PI};
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DVector, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use zonoplan::core::ccg::Ccg;
use zonoplan::core::geometry::{convex_hull, polygon_area, polygon_contains};
use zonoplan::core::propagation::{
    funnel, propagate, AngularVelocity, Model, PropagatedSet, PropagationRequest,
};
use zonoplan::core::unicycle::flow;

const RADIUS: f64 = 0.05;
const HEADING: f64 = PI / 5.0;
const DEVIATION: f64 = PI / 10.0;
const FUNNEL_STEPS: usize = 20;
const ZONOTOPE_DIRECTIONS: [usize; 4] = [2, 4, 8, 16];

fn request(
    model: Model,
    omega: AngularVelocity,
    step: f64,
    directions: usize,
) -> PropagationRequest {
    PropagationRequest {
        position_set: Ccg::ball(DVector::zeros(2), RADIUS),
        heading_nominal: HEADING,
        heading_deviation: DEVIATION,
        speed: 1.0,
        angular_velocity: omega,
        step,
        model,
        directions,
    }
}

fn fig55_omega() -> AngularVelocity {
    AngularVelocity::Interval {
        min: -FRAC_PI_8,
        max: FRAC_PI_8,
        samples: 3,
    }
}

fn circle(i: usize, n: usize) -> [f64; 2] {
    let a = 2.0 * PI * i as f64 / n as f64;
    [RADIUS * a.cos(), RADIUS * a.sin()]
}

fn grid(lo: f64, hi: f64, i: usize, n: usize) -> f64 {
    if i == n {
        hi
    } else {
        lo + (hi - lo) * i as f64 / n as f64
    }
}

fn end(p: [f64; 2], theta: f64, omegas: impl IntoIterator<Item = f64>, h: f64) -> [f64; 2] {
    let mut x = Vector3::new(p[0], p[1], theta);
    for w in omegas {
        x = flow(&x, &Vector2::new(1.0, w), h);
    }
    [x[0], x[1]]
}

/// Exact end positions of one step: a boundary grid (disc boundary × headings × ω, ends
/// included) plus uniform random samples.
fn one_step_samples(
    omega: (f64, f64),
    h: f64,
    grid_n: (usize, usize, usize),
    random: usize,
) -> Vec<[f64; 2]> {
    let (lo, hi) = (HEADING - DEVIATION, HEADING + DEVIATION);
    let (nc, nt, nw) = grid_n;
    let mut out = Vec::with_capacity(nc * (nt + 1) * (nw + 1) + random);
    for k in 0..=nw {
        let w = if nw == 0 {
            omega.0
        } else {
            grid(omega.0, omega.1, k, nw)
        };
        for j in 0..=nt {
            let theta = grid(lo, hi, j, nt);
            for i in 0..nc {
                out.push(end(circle(i, nc), theta, [w], h));
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..random {
        let a = rng.random_range(0.0..2.0 * PI);
        let r = RADIUS * rng.random::<f64>().sqrt();
        let theta = rng.random_range(lo..=hi);
        let w = rng.random_range(omega.0..=omega.1);
        out.push(end([r * a.cos(), r * a.sin()], theta, [w], h));
    }
    out
}

/// Exact positions after FUNNEL_STEPS steps with ω chosen per step in [−π/8, π/8]: every
/// one-switch bang-bang sequence and the constant ones (the extremal controls of the
/// heading integrator) from the disc boundary and a heading grid, then random bang-bang and
/// random uniform sequences.
fn funnel_samples(h: f64) -> Vec<[f64; 2]> {
    let (lo, hi) = (HEADING - DEVIATION, HEADING + DEVIATION);
    let (wl, wh) = (-FRAC_PI_8, FRAC_PI_8);
    let mut sequences: Vec<Vec<f64>> = Vec::new();
    for switch in 0..=FUNNEL_STEPS {
        for (first, second) in [(wl, wh), (wh, wl)] {
            sequences.push(
                (0..FUNNEL_STEPS)
                    .map(|k| if k < switch { first } else { second })
                    .collect(),
            );
        }
    }
    for c in 0..=8 {
        let w = grid(wl, wh, c, 8);
        sequences.push(vec![w; FUNNEL_STEPS]);
    }
    let mut out = Vec::new();
    for seq in &sequences {
        for j in 0..=10 {
            let theta = grid(lo, hi, j, 10);
            for i in 0..360 {
                out.push(end(circle(i, 360), theta, seq.iter().copied(), h));
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    while out.len() < 1_100_000 {
        let i = rng.random_range(0..720);
        let theta = if rng.random_bool(0.5) {
            if rng.random_bool(0.5) {
                lo
            } else {
                hi
            }
        } else {
            rng.random_range(lo..=hi)
        };
        let bang = rng.random_bool(0.5);
        let seq: Vec<f64> = (0..FUNNEL_STEPS)
            .map(|_| {
                if bang {
                    if rng.random_bool(0.5) {
                        wl
                    } else {
                        wh
                    }
                } else {
                    rng.random_range(wl..=wh)
                }
            })
            .collect();
        out.push(end(circle(i, 720), theta, seq, h));
    }
    out
}

/// h_P(n) = max over the polygon's vertices of n·v.
fn polygon_support(polygon: &[[f64; 2]], n: [f64; 2]) -> f64 {
    polygon
        .iter()
        .map(|v| n[0] * v[0] + n[1] * v[1])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The minimum-perimeter zonotope with generator directions g_j = (cos jπ/M, sin jπ/M)
/// containing the convex polygon: minimise Σ l_j over (c, l ≥ 0) subject to
/// h_Z(n) = c·n + Σ_j l_j |g_j·n| ≥ h_P(n) for every edge normal n = ±g_j^⊥ of Z (a convex
/// polygon lies in Z iff it does in each of Z's edge half-planes). Returns Z's area,
/// 4 Σ_{i<j} l_i l_j |g_i × g_j|.
fn min_perimeter_zonotope_area(polygon: &[[f64; 2]], m: usize) -> f64 {
    let g: Vec<[f64; 2]> = (0..m)
        .map(|j| {
            let a = PI * j as f64 / m as f64;
            [a.cos(), a.sin()]
        })
        .collect();
    let n_var = 2 + m;
    let mut rows = Vec::new();
    let mut b = Vec::new();
    for gj in &g {
        for sign in [1.0, -1.0] {
            let n = [-sign * gj[1], sign * gj[0]];
            let mut row = vec![0.0; n_var];
            row[0] = -n[0];
            row[1] = -n[1];
            for (k, gk) in g.iter().enumerate() {
                row[2 + k] = -(gk[0] * n[0] + gk[1] * n[1]).abs();
            }
            rows.push(row);
            b.push(-polygon_support(polygon, n));
        }
    }
    for k in 0..m {
        let mut row = vec![0.0; n_var];
        row[2 + k] = -1.0;
        rows.push(row);
        b.push(0.0);
    }
    let a = CscMatrix::from(&rows);
    let p = CscMatrix::zeros((n_var, n_var));
    let mut q = vec![1.0; n_var];
    q[0] = 0.0;
    q[1] = 0.0;
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .expect("valid settings");
    let cones = [SupportedConeT::NonnegativeConeT(rows.len())];
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).expect("LP setup");
    solver.solve();
    assert!(
        matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ),
        "zonotope LP: {:?}",
        solver.solution.status
    );
    let l: Vec<f64> = solver.solution.x[2..].iter().map(|x| x.max(0.0)).collect();
    // Clarabel's feasibility tolerance (1e-12) is far below the area digits printed.
    let mut area = 0.0;
    for i in 0..m {
        for j in i + 1..m {
            area += 4.0 * l[i] * l[j] * (g[i][0] * g[j][1] - g[i][1] * g[j][0]).abs();
        }
    }
    area
}

/// Area of the zonotope `Ccg::enclosing_zonotope` gives, 4 Σ_{i<j} |g_i × g_j|.
fn enclosing_zonotope_area(set: &Ccg) -> f64 {
    let z = set.enclosing_zonotope().expect("enclosing zonotope");
    let g = z.generators();
    let mut area = 0.0;
    for i in 0..g.ncols() {
        for j in i + 1..g.ncols() {
            area += 4.0 * (g[(0, i)] * g[(1, j)] - g[(1, i)] * g[(0, j)]).abs();
        }
    }
    area
}

struct Row {
    case: String,
    samples: usize,
    outside: usize,
    ccg_256: f64,
    ccg_1024: f64,
    zono_t: Vec<f64>,
    zono_hull: Vec<f64>,
    enclosing: f64,
}

fn measure(
    case: String,
    set_256: &PropagatedSet,
    set_1024: &PropagatedSet,
    samples: &[[f64; 2]],
) -> Row {
    let hull = convex_hull(samples);
    let hull_area = polygon_area(&hull);
    let outside = samples
        .iter()
        .filter(|&&p| !polygon_contains(&set_1024.polygon, p, 1e-10))
        .count();
    Row {
        case,
        samples: samples.len(),
        outside,
        ccg_256: polygon_area(&set_256.polygon) / hull_area,
        ccg_1024: polygon_area(&set_1024.polygon) / hull_area,
        zono_t: ZONOTOPE_DIRECTIONS
            .iter()
            .map(|&m| min_perimeter_zonotope_area(&set_1024.polygon, m) / hull_area)
            .collect(),
        zono_hull: ZONOTOPE_DIRECTIONS
            .iter()
            .map(|&m| min_perimeter_zonotope_area(&hull, m) / hull_area)
            .collect(),
        enclosing: enclosing_zonotope_area(&set_1024.set) / hull_area,
    }
}

fn main() {
    let start = Instant::now();
    let mut rows = Vec::new();
    let fig54_samples = one_step_samples((FRAC_PI_4, FRAC_PI_4), 0.5, (1000, 999, 0), 200_000);
    let fig55_samples = one_step_samples((-FRAC_PI_8, FRAC_PI_8), 0.05, (500, 99, 20), 100_000);
    let funnel_points = funnel_samples(0.05);
    for model in [Model::Exact, Model::Thesis] {
        let name = format!("{model:?}").to_lowercase();
        let fig54 = |k| request(model, AngularVelocity::Value(FRAC_PI_4), 0.5, k);
        let a = propagate(&fig54(256)).expect("Fig 5.4");
        let b = propagate(&fig54(1024)).expect("Fig 5.4");
        rows.push(measure(
            format!("Fig 5.4, {name}"),
            &a.sets[0],
            &b.sets[0],
            &fig54_samples,
        ));

        let fig55 = |k| request(model, fig55_omega(), 0.05, k);
        let a = propagate(&fig55(256)).expect("Fig 5.5");
        let b = propagate(&fig55(1024)).expect("Fig 5.5");
        rows.push(measure(
            format!("Fig 5.5 one step (envelope), {name}"),
            a.sound_set(),
            b.sound_set(),
            &fig55_samples,
        ));

        let a = funnel(&fig55(256), FUNNEL_STEPS).expect("funnel");
        let b = funnel(&fig55(1024), FUNNEL_STEPS).expect("funnel");
        rows.push(measure(
            format!("Fig 5.5 funnel, step {FUNNEL_STEPS}, {name}"),
            &a[FUNNEL_STEPS - 1],
            &b[FUNNEL_STEPS - 1],
            &funnel_points,
        ));
    }
    println!("area(enclosure) / area(convex hull of the exact samples)\n");
    println!(
        "| case | samples | outside T | T, K = 256 | T, K = 1024 | {} | enclosing_zonotope |",
        ZONOTOPE_DIRECTIONS
            .map(|m| format!("Z_{m} ⊇ T"))
            .join(" | ")
    );
    println!(
        "|---|---|---|---|---|{}---|",
        "---|".repeat(ZONOTOPE_DIRECTIONS.len())
    );
    for r in &rows {
        println!(
            "| {} | {} | {} | {:.4} | {:.4} | {} | {:.4} |",
            r.case,
            r.samples,
            r.outside,
            r.ccg_256,
            r.ccg_1024,
            r.zono_t
                .iter()
                .map(|x| format!("{x:.4}"))
                .collect::<Vec<_>>()
                .join(" | "),
            r.enclosing
        );
    }
    println!("\nthe tightest M-direction zonotope of the sampled reachable set (⊇ its hull):\n");
    println!(
        "| case | {} |",
        ZONOTOPE_DIRECTIONS
            .map(|m| format!("Z_{m} ⊇ hull"))
            .join(" | ")
    );
    println!("|---|{}", "---|".repeat(ZONOTOPE_DIRECTIONS.len()));
    for r in &rows {
        println!(
            "| {} | {} |",
            r.case,
            r.zono_hull
                .iter()
                .map(|x| format!("{x:.4}"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    println!("\n({:.1} s)", start.elapsed().as_secs_f64());
}
