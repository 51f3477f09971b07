//! Safe at every instant, not only at the samples (issue 26, docs/obstacles.md "Between the
//! samples"): the arc's bulge bound against the exact arc; Monte-Carlo over continuous time
//! in every preset under `sound` and `tight` (states drawn in each X_k, vertices first,
//! driven by the applied input through the exact unicycle and checked at 21 instants per
//! step by the independent check of `support::collide`); the same with the swept rows
//! switched off finds the crossings (the negative controls); random worlds of thin polygons
//! and small discs; the presets that broke the sample-time planner; the terminal stop.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use zonoplan::core::config::{ErrorBoundMode, PlannerConfig, Walls};
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::planner::Planner;
use zonoplan::core::session::{AppliedRule, SessionSpec, SessionStep};
use zonoplan::core::swept::{bulge, can_stop, stop_horizon};
use zonoplan::core::unicycle::{flow, Input, State};
use zonoplan::core::world::{Obstacle, World};
use zonoplan::core::zonotope::Zonotope;
use zonoplan::service::scenarios;

use crate::support::collide::point_in;
use crate::support::requests::{scenario_request, serve_session};
use crate::support::sample::{dv, uniform_coefficients, vertex_coefficients, Sampler};

/// Sub-intervals per step: 21 instants, both samples included.
const INSTANTS: usize = 20;

/// The presets added for issue 26.
const THIN_PRESETS: [&str; 4] = [
    "thin-wall",
    "thin-wall-waypoints",
    "thin-post",
    "sweeping-bar",
];

#[test]
fn the_bulge_bounds_every_arc_and_is_attained() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x26b);
    let (mut arcs, mut worst, mut best) = (0, 0.0f64, 0.0f64);
    for _ in 0..20_000 {
        let v: f64 = rng.random_range(-1.5..1.5);
        let w: f64 = rng.random_range(-4.0..4.0);
        let h: f64 = rng.random_range(0.01..0.5);
        let x0 = State::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-4.0..4.0),
        );
        let u = Input::new(v, w);
        let p1 = flow(&x0, &u, h);
        let b = bulge(h, v.abs(), w.abs());
        let mut dev = 0.0f64;
        for i in 0..=400 {
            let s = i as f64 / 400.0;
            let p = flow(&x0, &u, s * h);
            let chord = [(1.0 - s) * x0[0] + s * p1[0], (1.0 - s) * x0[1] + s * p1[1]];
            dev = dev.max((p[0] - chord[0]).hypot(p[1] - chord[1]));
        }
        assert!(dev <= b + 1e-15, "v {v} ω {w} h {h}: {dev} > {b}");
        if b > 1e-9 {
            worst = worst.max(dev / b);
            best = best.max(dev / b);
        }
        arcs += 1;
    }
    println!("{arcs} arcs, largest deviation / bound {worst:.5}");
    // Not vacuous: for small ωh the sagitta (v/ω)(1 − cos(ωh/2)) is h²vω/8 to first order.
    assert!(best > 0.99, "{best}");
}

/// Whether p is inside an obstacle or across a wall at time t (the independent check).
fn violates(p: [f64; 2], spec: &SessionSpec, t: f64) -> bool {
    let w = &spec.walls;
    w.x_max.is_some_and(|q| p[0] > q)
        || w.x_min.is_some_and(|o| p[0] < o)
        || w.y_max.is_some_and(|q| p[1] > q)
        || w.y_min.is_some_and(|o| p[1] < o)
        || spec.obstacles.iter().any(|o| point_in(p, o, t))
}

/// What the continuous-time Monte-Carlo found in one session.
#[derive(Debug, Default, Clone, Copy)]
struct Sweep {
    /// Trajectories (a state of X_k driven by u_k over one step).
    draws: usize,
    /// Points checked (draws × instants).
    points: usize,
    /// Points inside an obstacle or across a wall, at steps that applied their plan.
    hits: usize,
    /// The same at the other steps (the fallbacks, branch `fallback`'s part of issue 26).
    fallback_hits: usize,
    /// Hits strictly between two samples (at neither end of the step).
    between: usize,
}

/// Every vertex of X_k (all of them for up to 10 generators) and `uniform` more points,
/// each driven by the applied u_k through the exact unicycle, checked at `INSTANTS` + 1
/// instants of [k·h, (k + 1)·h].
fn sweep_session(spec: &SessionSpec, steps: &[SessionStep], uniform: usize) -> Sweep {
    let h = spec.config.step;
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0026);
    let mut out = Sweep::default();
    for s in steps {
        let sampler = Sampler::new(&s.state);
        let mut coefficients = vertex_coefficients(&sampler.columns, &mut rng);
        for _ in 0..uniform {
            coefficients.push(uniform_coefficients(sampler.columns.len(), &mut rng));
        }
        for xi in &coefficients {
            let x0 = sampler.at(xi);
            out.draws += 1;
            for i in 0..=INSTANTS {
                let tau = h * i as f64 / INSTANTS as f64;
                let x = flow(&x0, &s.control, tau);
                out.points += 1;
                if violates([x[0], x[1]], spec, s.time + tau) {
                    if s.applied == AppliedRule::Plan {
                        out.hits += 1;
                    } else {
                        out.fallback_hits += 1;
                    }
                    if i != 0 && i != INSTANTS {
                        out.between += 1;
                    }
                }
            }
        }
    }
    out
}

fn run(name: &str, mode: &str, swept: bool) -> (SessionSpec, Vec<SessionStep>) {
    let mut req = scenario_request(name, Some(mode), None);
    req.spec.config.swept = swept;
    let (steps, _) = serve_session(&req);
    (req.spec, steps)
}

#[test]
fn no_state_enters_an_obstacle_or_crosses_a_wall_at_any_instant_in_any_preset() {
    let (mut draws, mut points, mut fallback) = (0, 0, 0);
    // The unicycle's presets; the motion models' are swept in `model_planning`.
    let unicycle = scenarios::all().iter().filter(|s| !s.is_generic_model());
    for name in unicycle.map(|s| s.name.as_str()) {
        for mode in ["sound", "tight"] {
            let (spec, steps) = run(name, mode, true);
            let found = sweep_session(&spec, &steps, 12);
            println!(
                "{name:<22} {mode:<6} {:>6} draws {:>7} points: {} inside, {} at fallback steps",
                found.draws, found.points, found.hits, found.fallback_hits
            );
            assert_eq!(found.hits, 0, "{name} {mode}: {found:?}");
            draws += found.draws;
            points += found.points;
            fallback += found.fallback_hits;
        }
    }
    println!("{draws} draws, {points} points; {fallback} points inside at fallback steps");
    assert!(points >= 1_000_000, "{points}");
}

#[test]
fn without_the_swept_rows_the_same_check_finds_the_crossings() {
    for (name, mode, must_bite) in [
        ("slalom", "tight", true),
        ("thin-wall", "tight", true),
        ("thin-wall", "sound", false),
        ("thin-post", "tight", false),
        ("sweeping-bar", "tight", true),
        ("sweeping-bar", "sound", false),
    ] {
        let (spec, steps) = run(name, mode, false);
        let off = sweep_session(&spec, &steps, 12);
        let (spec, steps) = run(name, mode, true);
        let on = sweep_session(&spec, &steps, 12);
        println!(
            "{name} {mode}: swept rows off {} points inside ({} between samples, {} at \
             fallback steps) of {}; on {} ({} at fallback steps)",
            off.hits + off.fallback_hits,
            off.between,
            off.fallback_hits,
            off.points,
            on.hits,
            on.fallback_hits
        );
        if must_bite {
            assert!(off.hits > 0, "{name} {mode}: the check does not bite");
        }
        assert_eq!(on.hits, 0, "{name} {mode}");
    }
}

#[test]
fn thin_obstacles_are_passed_where_waypoints_allow_and_never_jumped() {
    for name in THIN_PRESETS {
        let req = scenario_request(name, Some("tight"), None);
        let (steps, outcome) = serve_session(&req);
        let m = &outcome.metrics;
        println!(
            "{name}: e_p {:.5} m at {}, {} infeasible, clearance {:?}",
            m.min_position_error, m.min_error_step, m.infeasible_steps, m.min_clearance
        );
        assert_eq!(m.violations, 0, "{name}");
        if name == "thin-wall" {
            // No way round in sight: the vehicle stays on the near side of the wall.
            assert!(
                m.min_position_error > 0.9,
                "{name}: {}",
                m.min_position_error
            );
            for s in &steps {
                assert!(
                    s.state.center()[1] < 1.0,
                    "{name}: past the wall at {}",
                    s.k
                );
            }
        } else {
            assert!(
                m.min_position_error <= 0.05,
                "{name}: e_p {}",
                m.min_position_error
            );
            assert_eq!(m.infeasible_steps, 0, "{name}");
        }
    }
}

/// A thin wall (1–2 cm thick, 10–60 cm long, any angle), a small disc (0.5–3 cm) or a thin
/// bar, near the way from the start, sometimes moving.
fn thin_obstacle(rng: &mut ChaCha8Rng) -> Option<Obstacle> {
    let c = [rng.random_range(-0.4..0.4), rng.random_range(0.05..0.6)];
    let velocity = if rng.random_bool(0.3) {
        [rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3)]
    } else {
        [0.0, 0.0]
    };
    if rng.random_bool(0.6) {
        let a: f64 = rng.random_range(0.0..std::f64::consts::PI);
        let (len, thick) = (rng.random_range(0.1..0.6), rng.random_range(0.01..0.02));
        let (d, n) = (
            [a.cos() * len / 2.0, a.sin() * len / 2.0],
            [-a.sin() * thick / 2.0, a.cos() * thick / 2.0],
        );
        let v = [
            [c[0] - d[0] - n[0], c[1] - d[1] - n[1]],
            [c[0] + d[0] - n[0], c[1] + d[1] - n[1]],
            [c[0] + d[0] + n[0], c[1] + d[1] + n[1]],
            [c[0] - d[0] + n[0], c[1] - d[1] + n[1]],
        ];
        Obstacle::polygon(&v, velocity).ok()
    } else {
        Obstacle::disc(c, rng.random_range(0.005..0.03), velocity).ok()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, .. ProptestConfig::default() })]

    /// Random worlds of thin walls and small discs that leave the start clear: an
    /// `optimal` plan's trajectories (states of X_k, vertices first, driven by the plan
    /// through the exact unicycle, 21 instants per step) never touch an obstacle over the
    /// whole horizon, and its last set admits the certified stop.
    #[test]
    fn plans_among_thin_obstacles_are_clear_at_every_instant(
        seed in any::<u64>(), tight in any::<bool>(), count in 1usize..6,
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start = Zonotope::new(
            dv(&[0.0, 0.0, rng.random_range(0.0..std::f64::consts::TAU)]),
            nalgebra::DMatrix::from_diagonal_element(3, 3, 0.01),
        ).unwrap();
        let time = rng.random_range(0.0..2.0);
        let obstacles: Vec<Obstacle> = (0..count).filter_map(|_| thin_obstacle(&mut rng)).collect();
        let world = World::new(Walls::default(), obstacles.clone());
        let horizon = rng.random_range(2..9);
        prop_assume!(world.stop_is_clear(time, &start, 0.1 * horizon as f64 + 0.1));
        let mut config = PlannerConfig {
            horizon,
            error_bound: if tight { ErrorBoundMode::Tight } else { ErrorBoundMode::Sound },
            operating_input: Input::new(0.0, 0.0),
            ..PlannerConfig::default()
        };
        config.input_limits.dv_max = 0.3;
        let h = config.step;
        prop_assert!(can_stop(&config.operating_input, &config.input_set()));
        let goal = [rng.random_range(-0.6..0.6), rng.random_range(0.2..1.5)];
        let mut planner = Planner::new(config, goal, world.clone(), QpSettings::default());
        planner.set_time(time);
        let x_op = planner.operating_state(&start, None);
        let step = planner.plan(&start, &x_op);
        match step.outcome() {
            SolveOutcome::Optimal => {
                let controls = step.qp.controls.as_ref().expect("an optimal plan has inputs");
                let sets = step.qp.predicted.as_ref().expect("and sets");
                let sampler = Sampler::new(&start);
                let mut coefficients = vertex_coefficients(&sampler.columns, &mut rng);
                for _ in 0..24 {
                    coefficients.push(uniform_coefficients(3, &mut rng));
                }
                for xi in &coefficients {
                    let mut x = sampler.at(xi);
                    for (j, u) in controls.iter().enumerate() {
                        for i in 0..=INSTANTS {
                            let tau = h * i as f64 / INSTANTS as f64;
                            let p = flow(&x, u, tau);
                            let t = time + j as f64 * h + tau;
                            for (k, o) in obstacles.iter().enumerate() {
                                prop_assert!(
                                    !point_in([p[0], p[1]], o, t),
                                    "step {} instant {}: inside obstacle {} ({:?})", j, i, k, o
                                );
                            }
                        }
                        x = flow(&x, u, h);
                    }
                }
                // The terminal condition: X_{k+N} clear of every obstacle over the stop
                // horizon with the vehicle still, by core's check and by sampling.
                let last = &sets[horizon];
                let t_n = time + horizon as f64 * h;
                let t_stop = stop_horizon(horizon, h);
                prop_assert!(world.stop_is_clear(t_n, last, t_stop));
                let end = Sampler::new(last);
                for xi in vertex_coefficients(&end.columns, &mut rng) {
                    let p = end.at(&xi);
                    for i in 0..=INSTANTS {
                        let t = t_n + t_stop * i as f64 / INSTANTS as f64;
                        for o in &obstacles {
                            prop_assert!(!point_in([p[0], p[1]], o, t), "the stop meets {:?}", o);
                        }
                    }
                }
            }
            SolveOutcome::Infeasible => {}
            other => prop_assert!(false, "unexpected outcome {:?}", other),
        }
    }
}

#[test]
fn every_swept_plan_of_the_moving_presets_ends_in_a_certified_stop() {
    for name in ["crossing", "sweeping-bar"] {
        for mode in ["sound", "tight"] {
            let req = scenario_request(name, Some(mode), None);
            let spec = &req.spec;
            let (n, h) = (spec.config.horizon, spec.config.step);
            assert!(can_stop(
                &spec.config.operating_input,
                &spec.config.input_set()
            ));
            let (steps, _) = serve_session(&req);
            let world = spec.world();
            let mut checked = 0;
            for s in &steps {
                let Some(sets) = s.plan.qp.predicted.as_ref() else {
                    continue;
                };
                if s.plan.qp.outcome != SolveOutcome::Optimal {
                    continue;
                }
                let t_n = s.time + n as f64 * h;
                assert!(
                    world.stop_is_clear(t_n, &sets[n], stop_horizon(n, h)),
                    "{name} {mode} step {}",
                    s.k
                );
                checked += 1;
            }
            println!("{name} {mode}: {checked} plans end in a certified stop");
            assert!(checked > 0);
        }
    }
}

/// A thin wall (1–2 cm thick, 20–80 cm long, any angle) somewhere on the way from the start
/// to the goal (0.15, 2.0).
fn random_thin_wall(rng: &mut ChaCha8Rng) -> Option<Obstacle> {
    let c = [rng.random_range(-0.3..0.4), rng.random_range(0.3..1.8)];
    let a: f64 = rng.random_range(0.0..std::f64::consts::PI);
    let (len, thick) = (rng.random_range(0.2..0.8), rng.random_range(0.01..0.02));
    let (d, n) = (
        [a.cos() * len / 2.0, a.sin() * len / 2.0],
        [-a.sin() * thick / 2.0, a.cos() * thick / 2.0],
    );
    let v = [
        [c[0] - d[0] - n[0], c[1] - d[1] - n[1]],
        [c[0] + d[0] - n[0], c[1] + d[1] - n[1]],
        [c[0] + d[0] + n[0], c[1] + d[1] + n[1]],
        [c[0] - d[0] + n[0], c[1] - d[1] + n[1]],
    ];
    Obstacle::polygon(&v, [0.0, 0.0]).ok()
}

/// The 30 random worlds of 2–5 thin walls, `tight` sessions of the `thin-wall`
/// vehicle (up to 10 cm per step): with the swept rows no sampled state is inside a wall at
/// any instant of a planned step; without them some sessions cross walls between samples.
#[test]
fn random_worlds_of_thin_walls_are_never_crossed_between_samples() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x3026);
    let base = scenario_request("thin-wall", Some("tight"), None);
    let (mut worlds, mut on_points, mut on_fallback, mut off_sessions, mut off_points) =
        (0, 0, 0, 0, 0);
    while worlds < 30 {
        let count = rng.random_range(2..=5);
        let walls: Vec<Obstacle> = (0..count)
            .filter_map(|_| random_thin_wall(&mut rng))
            .collect();
        let world = World::new(Walls::default(), walls.clone());
        if world
            .clearance(0.0, &base.spec.initial_state)
            .is_none_or(|d| d < 0.05)
        {
            continue;
        }
        worlds += 1;
        let mut req = base.clone();
        req.spec.obstacles = walls;
        req.spec.duration = 6.0;
        let (steps, _) = serve_session(&req);
        let on = sweep_session(&req.spec, &steps, 4);
        assert_eq!(on.hits, 0, "world {worlds}: {:?}", req.spec.obstacles);
        on_points += on.points;
        on_fallback += on.fallback_hits;
        req.spec.config.swept = false;
        let (steps, _) = serve_session(&req);
        let off = sweep_session(&req.spec, &steps, 4);
        off_points += off.hits;
        off_sessions += usize::from(off.hits > 0);
    }
    println!(
        "30 worlds: swept rows on, {on_points} points checked, 0 inside at planned steps \
         ({on_fallback} at fallback steps); off, {off_sessions} sessions with {off_points} \
         points inside a wall"
    );
    assert!(off_sessions > 0, "the negative control does not bite");
}

/// What the swept rows cost per step, in-process (printed, not asserted: timings on a
/// shared machine are for reading): the same `tight` session with and without them.
#[test]
fn what_the_swept_rows_cost_per_step() {
    for name in [
        "default",
        "wall-0.15",
        "slalom",
        "disc-field",
        "crossing",
        "thin-wall-waypoints",
    ] {
        let mut best = [f64::INFINITY; 2];
        for _ in 0..3 {
            for (i, swept) in [false, true].into_iter().enumerate() {
                let mut req = scenario_request(name, Some("tight"), None);
                req.spec.config.swept = swept;
                let (steps, outcome) = serve_session(&req);
                let per_step = outcome.metrics.elapsed_ms * 1e3 / steps.len().max(1) as f64;
                best[i] = best[i].min(per_step);
            }
        }
        println!(
            "{name:<20} tight: {:.1} µs per step without the swept rows, {:.1} µs with ({:+.0} %)",
            best[0],
            best[1],
            100.0 * (best[1] / best[0] - 1.0)
        );
    }
}
