//! The figures drawn from real sessions and plans: each SVG is rendered with resvg and its
//! pixels checked against the data — inside a drawn set the colour is the composite of the
//! fills covering that point, inside a wall's band it is the wall colour, far from every
//! drawn thing it is the background.

use nalgebra::DVector;
use resvg::tiny_skia::Pixmap;

use zonoplan::core::config::{ErrorBoundMode, Walls};
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::planner::{PlanStep, Planner};
use zonoplan::core::session::{SessionOutcome, SessionSpec, SessionStep};
use zonoplan::core::unicycle::State;
use zonoplan::core::world::Obstacle;
use zonoplan::core::zonotope::Zonotope;
use zonoplan::plot::style::{self, Rgb, SET_OPACITY};
use zonoplan::plot::{
    convex_hull, obstacle_region, plan_svg, polygon_contains, session_svg, sets_svg,
    zonotope_polygon, Figure, LabelledPoints, LabelledPolygon, PanelMap, PlanFigureData,
    PlanFigureOptions, PlotError, Point, PolygonStyle, SessionFigureData, SessionFigureOptions,
    SetsFigureOptions, MOVING_POSITIONS, OMEGA_PANEL, PLAN_PANEL, SETS_FIGURE_PANEL, SETS_PANEL,
    SPEED_PANEL, STATES_PANEL,
};

use crate::support::requests::{core_session, scenario_request, session_request};
use crate::support::sample::segment_distance;
use crate::support::svg::{centroid, filled_polygons, hex, render_svg};

// ---------------------------------------------------------------- data from the real core

fn spec(scenario: &str) -> SessionSpec {
    scenario_request(scenario, None, None).spec
}

fn first_plan(spec: &SessionSpec) -> PlanStep {
    let mut planner = Planner::new(
        spec.config.clone(),
        spec.reference,
        spec.walls,
        QpSettings::default(),
    );
    let x_op = planner.operating_state(&spec.initial_state, None);
    planner.plan(&spec.initial_state, &x_op)
}

fn xy(z: &Zonotope) -> Point {
    [z.center()[0], z.center()[1]]
}

// ---------------------------------------------------------------- rendering and pixels

fn render(fig: &Figure) -> Pixmap {
    let pixmap = render_svg(&fig.svg);
    assert_eq!((pixmap.width(), pixmap.height()), (fig.width, fig.height));
    pixmap
}

/// The SVG has every one of `texts` (titles, axis labels, legend entries).
#[track_caller]
fn assert_labels(fig: &Figure, texts: &[&str]) {
    for text in texts {
        assert!(fig.svg.contains(text), "the SVG has no {text:?}");
    }
}

fn pixel(pm: &Pixmap, (x, y): (f64, f64)) -> Rgb {
    let c = pm
        .pixel(x.floor() as u32, y.floor() as u32)
        .expect("pixel inside the image")
        .demultiply();
    Rgb(c.red(), c.green(), c.blue())
}

fn close(a: Rgb, b: Rgb, tol: i32) -> bool {
    (i32::from(a.0) - i32::from(b.0)).abs() <= tol
        && (i32::from(a.1) - i32::from(b.1)).abs() <= tol
        && (i32::from(a.2) - i32::from(b.2)).abs() <= tol
}

fn assert_colour(pm: &Pixmap, at: (f64, f64), want: Rgb, what: &str) {
    let got = pixel(pm, at);
    assert!(
        close(got, want, 4),
        "{what}: pixel {at:?} is {got:?}, expected {want:?}"
    );
}

/// Some pixel within `r` pixels of `at` has (about) `want`.
fn near_colour(pm: &Pixmap, at: (f64, f64), r: i32, want: Rgb) -> bool {
    (-r..=r).any(|dx| {
        (-r..=r).any(|dy| {
            let p = (at.0 + f64::from(dx), at.1 + f64::from(dy));
            p.0 >= 0.0 && p.1 >= 0.0 && close(pixel(pm, p), want, 12)
        })
    })
}

fn non_white(pm: &Pixmap) -> usize {
    pm.pixels()
        .iter()
        .filter(|c| c.alpha() > 0 && (c.red() < 250 || c.green() < 250 || c.blue() < 250))
        .count()
}

/// Distance from `p` to the segment [a, b] (pixels).
fn seg_dist(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    segment_distance([p.0, p.1], [a.0, a.1], [b.0, b.1])
}

/// Distance in pixels from pixel `p` to the closed path through `poly` (data coordinates).
fn dist_to_outline(map: &PanelMap, p: (f64, f64), poly: &[Point], closed: bool) -> f64 {
    let px: Vec<(f64, f64)> = poly.iter().map(|v| map.to_pixel(*v)).collect();
    let n = px.len();
    if n == 1 {
        return (p.0 - px[0].0).hypot(p.1 - px[0].1);
    }
    let segs = if closed { n } else { n - 1 };
    (0..segs)
        .map(|i| seg_dist(p, px[i], px[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// The drawn things near which no pixel is checked: outlines and lines (with a margin).
struct Scene<'a> {
    map: &'a PanelMap,
    /// Filled polygons in drawing order, with fill colour and opacity.
    fills: Vec<(Vec<Point>, Rgb, f64)>,
    /// Outlines and open lines (closed?).
    strokes: Vec<(Vec<Point>, bool)>,
    /// Markers: centre and radius (pixels).
    markers: Vec<(Point, f64)>,
}

impl Scene<'_> {
    fn clear_of_strokes(&self, p: (f64, f64), margin: f64) -> bool {
        self.fills
            .iter()
            .all(|(poly, _, _)| dist_to_outline(self.map, p, poly, true) > margin)
            && self
                .strokes
                .iter()
                .all(|(poly, closed)| dist_to_outline(self.map, p, poly, *closed) > margin)
            && self.markers.iter().all(|(c, r)| {
                let q = self.map.to_pixel(*c);
                (p.0 - q.0).hypot(p.1 - q.1) > r + margin
            })
    }

    /// The colour at data point `d`: the fills covering it, composited over `below`.
    fn expected(&self, d: Point, below: Rgb) -> Rgb {
        self.fills
            .iter()
            .filter(|(poly, _, _)| polygon_contains(poly, d))
            .fold(below, |acc, (_, c, a)| c.over(acc, *a))
    }

    /// A pixel inside `poly`, at least `margin` pixels from every stroke and marker.
    fn interior_pixel(&self, poly: &[Point], margin: f64) -> Option<(f64, f64)> {
        let px: Vec<(f64, f64)> = poly.iter().map(|v| self.map.to_pixel(*v)).collect();
        let (x0, x1) = px
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let (y0, y1) = px
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let mut y = y0.floor();
        while y <= y1 {
            let mut x = x0.floor();
            while x <= x1 {
                let centre = (x + 0.5, y + 0.5);
                if polygon_contains(poly, self.map.to_data(centre))
                    && self.clear_of_strokes(centre, margin)
                {
                    return Some(centre);
                }
                x += 1.0;
            }
            y += 1.0;
        }
        None
    }

    /// A pixel of the plotting area at least `margin` pixels from everything drawn.
    fn empty_pixel(&self, margin: f64) -> Option<(f64, f64)> {
        let (xa, xb) = (self.map.pixel_x[0] + margin, self.map.pixel_x[1] - margin);
        let (ya, yb) = (self.map.pixel_y[1] + margin, self.map.pixel_y[0] - margin);
        let mut y = ya;
        while y < yb {
            let mut x = xa;
            while x < xb {
                let p = (x.floor() + 0.5, y.floor() + 0.5);
                let d = self.map.to_data(p);
                if self.clear_of_strokes(p, margin)
                    && self
                        .fills
                        .iter()
                        .all(|(poly, _, _)| !polygon_contains(poly, d))
                {
                    return Some(p);
                }
                x += 7.0;
            }
            y += 7.0;
        }
        None
    }
}

// ---------------------------------------------------------------- the session figure

fn session_scene<'a>(
    map: &'a PanelMap,
    steps: &[SessionStep],
    outcome: &SessionOutcome,
    reference: Point,
) -> Scene<'a> {
    let sets: Vec<&Zonotope> = steps
        .iter()
        .map(|s| &s.state)
        .chain([&outcome.final_state])
        .collect();
    let fills = sets
        .iter()
        .enumerate()
        .map(|(k, z)| {
            (
                zonotope_polygon(z, [0, 1]).unwrap(),
                style::session_set_colour(k),
                SET_OPACITY,
            )
        })
        .collect();
    let path: Vec<Point> = sets.iter().map(|z| xy(z)).collect();
    Scene {
        map,
        fills,
        strokes: vec![(path, false)],
        markers: vec![(reference, 10.0)],
    }
}

/// The figure with unequal axes, which make the small sets large enough to probe inside.
fn session_unequal(data: &SessionFigureData<'_>) -> Figure {
    let options = SessionFigureOptions {
        equal_axes: false,
        ..SessionFigureOptions::default()
    };
    session_svg(data, &options).unwrap()
}

/// The figure data of `plan`, the first plan of `spec` (at time 0, before any obstacle).
fn first_plan_data<'a>(
    spec: &'a SessionSpec,
    plan: &'a PlanStep,
    k: Option<usize>,
) -> PlanFigureData<'a> {
    PlanFigureData {
        state: &spec.initial_state,
        plan,
        reference: spec.reference,
        walls: spec.walls,
        obstacles: &[],
        time: 0.0,
        step: spec.config.step,
        k,
    }
}

/// The plan figure with unequal axes.
fn plan_unequal(data: &PlanFigureData<'_>) -> Figure {
    let options = PlanFigureOptions {
        equal_axes: false,
        ..PlanFigureOptions::default()
    };
    plan_svg(data, &options).unwrap()
}

#[test]
fn session_figure_puts_every_set_where_the_data_says() {
    let spec = spec("default");
    let (steps, outcome) = core_session(&spec);
    assert_eq!(steps.len(), 30);
    let data = SessionFigureData::new(&spec, &steps, Some(&outcome.final_state));
    let fig = session_unequal(&data);
    assert_eq!((fig.width, fig.height), (1000, 800));
    assert_labels(
        &fig,
        &[
            "x (m)",
            "y (m)",
            "t (s)",
            "θ (rad)",
            "v (m/s)",
            "ω (rad/s)",
            "X_k, k even",
            "X_k, k odd",
            "centre path",
            "reference (0.15, 2) m",
            "wall x_max = 0.22 m (beyond: shaded)",
            "interval hull",
            "v applied",
            "limits v*, v* + dv_max",
            "limits ω* ± dω_max",
            "Closed-loop session: K = 30 steps",
        ],
    );
    let pm = render(&fig);
    assert!(non_white(&pm) > 20_000, "too little drawn");

    let map = fig.panel(SETS_PANEL).expect("panel (a)");
    let scene = session_scene(map, &steps, &outcome, spec.reference);
    {
        // A tall figure makes the 2-cm sets tall enough to probe every one of them: a pixel
        // inside each (clear of outlines and the path) shows the fills covering it.
        let tall = session_svg(
            &data,
            &SessionFigureOptions {
                equal_axes: false,
                height: 2400,
                ..SessionFigureOptions::default()
            },
        )
        .unwrap();
        let tall_pm = render(&tall);
        let tall_map = tall.panel(SETS_PANEL).unwrap();
        let tall_scene = session_scene(tall_map, &steps, &outcome, spec.reference);
        let mut unchecked = Vec::new();
        for (k, (poly, _, _)) in tall_scene.fills.iter().enumerate() {
            match tall_scene.interior_pixel(poly, 2.0) {
                Some(p) => {
                    let want = tall_scene.expected(tall_map.to_data(p), Rgb::WHITE);
                    assert_colour(&tall_pm, p, want, &format!("inside X_{k}"));
                }
                None => unchecked.push(k),
            }
        }
        // The last sets pile up at the reference: their outlines leave no clear pixel.
        assert!(
            unchecked.len() <= 4 && unchecked.iter().all(|&k| k >= 25),
            "sets without a clear pixel: {unchecked:?}"
        );
    }
    // An isolated set (no other set's box touches it) shows exactly its own fill.
    let boxes: Vec<_> = scene
        .fills
        .iter()
        .map(|(p, _, _)| zonoplan::plot::geometry::Bounds::of(p))
        .collect();
    let isolated = (0..boxes.len())
        .find(|&i| (0..boxes.len()).all(|j| j == i || !boxes[i].intersects(&boxes[j])))
        .expect("an isolated set");
    let p = scene
        .interior_pixel(&scene.fills[isolated].0, 2.0)
        .expect("a clear pixel");
    assert_colour(
        &pm,
        p,
        style::session_set_colour(isolated).over(Rgb::WHITE, SET_OPACITY),
        "isolated set",
    );
    // The band beyond x_max = 0.22.
    assert!(map.x_range[1] > 0.22 && map.x_range[0] < 0.0);
    let band = [
        0.5 * (0.22 + map.x_range[1]),
        0.5 * (map.y_range[0] + map.y_range[1]),
    ];
    assert_colour(&pm, map.to_pixel(band), Rgb::WALL, "wall band");
    let left_of_wall = [0.22 - 0.3 * (map.x_range[1] - 0.22), map.y_range[0] + 0.01];
    assert!(!near_colour(&pm, map.to_pixel(left_of_wall), 1, Rgb::WALL));
    // Far from everything: background.
    let empty = scene.empty_pixel(12.0).expect("an empty pixel");
    assert_colour(&pm, empty, Rgb::WHITE, "background of panel (a)");

    // Panel (b): the centre's y at t_10 is on the y line; (c): v applied over step 10.
    let states = fig.panel(STATES_PANEL).unwrap();
    let s10 = &steps[10];
    let y_line = states.to_pixel([s10.time, s10.state.center()[1]]);
    assert!(
        near_colour(&pm, y_line, 2, style::STATE_COLOURS[1]),
        "y line at t_10"
    );
    let speed = fig.panel(SPEED_PANEL).unwrap();
    let v_at = speed.to_pixel([s10.time + 0.5 * spec.config.step, s10.control[0]]);
    assert!(
        near_colour(&pm, v_at, 2, style::INPUT_COLOUR),
        "v at step 10"
    );
    let omega = fig.panel(OMEGA_PANEL).unwrap();
    let w_at = omega.to_pixel([s10.time + 0.5 * spec.config.step, s10.control[1]]);
    assert!(
        near_colour(&pm, w_at, 2, style::INPUT_COLOUR),
        "ω at step 10"
    );
    // The time axes span the run; the ω axis shows ±dω_max.
    assert!(states.x_range[0] == 0.0 && (states.x_range[1] - 3.0).abs() < 1e-12);
    let dw = spec.config.input_limits.dw_max;
    assert!(omega.y_range[0] < -dw && omega.y_range[1] > dw);
    let empty_b = (
        0.5 * (states.pixel_x[0] + states.pixel_x[1]),
        states.pixel_y[1] + 3.0,
    );
    assert_colour(&pm, empty_b, Rgb::WHITE, "top of panel (b)");
}

#[test]
fn session_figure_defaults_to_equal_axes() {
    let spec = spec("wall-0.15");
    let (steps, outcome) = core_session(&spec);
    let data = SessionFigureData::new(&spec, &steps, Some(&outcome.final_state));
    let fig = session_svg(&data, &SessionFigureOptions::default()).unwrap();
    let map = fig.panel(SETS_PANEL).unwrap();
    let (sx, sy) = map.pixels_per_unit();
    assert!((sx - sy).abs() < 1e-6 * sx, "{sx} vs {sy} px/m");
    assert!(fig.svg.contains("wall x_max = 0.15 m"));
    let pm = render(&fig);
    let band = [
        0.5 * (0.15 + map.x_range[1]),
        0.5 * (map.y_range[0] + map.y_range[1]),
    ];
    assert_colour(&pm, map.to_pixel(band), Rgb::WALL, "wall band");
    let scene = session_scene(map, &steps, &outcome, spec.reference);
    let empty = scene.empty_pixel(12.0).expect("an empty pixel");
    assert_colour(&pm, empty, Rgb::WHITE, "background");
}

#[test]
fn session_figure_marks_true_states_and_a_failure() {
    let spec = spec("default");
    let (steps, outcome) = core_session(&spec);
    // Under `replace` the vehicle is at the centre of each X_k.
    let truth: Vec<State> = steps
        .iter()
        .map(|s| &s.state)
        .chain([&outcome.final_state])
        .map(|z| State::new(z.center()[0], z.center()[1], z.center()[2]))
        .collect();
    let mut data = SessionFigureData::new(&spec, &steps, Some(&outcome.final_state));
    data.true_states = Some(&truth);
    let fig = session_svg(
        &data,
        &SessionFigureOptions {
            failure_step: Some(12),
            equal_axes: false,
            ..SessionFigureOptions::default()
        },
    )
    .unwrap();
    assert!(fig.svg.contains("failure at k = 12"));
    assert!(fig.svg.contains("true state"));
    let pm = render(&fig);
    // The dashed vertical line at t = 1.2 s: some pixel of a short run of it is purple.
    let states = fig.panel(STATES_PANEL).unwrap();
    let (x, _) = states.to_pixel([1.2, 0.0]);
    let top = states.pixel_y[1] + 20.0;
    let hit =
        (0..24).any(|dy| near_colour(&pm, (x, top + f64::from(dy)), 1, style::FAILURE_COLOUR));
    assert!(hit, "no failure line at t = 1.2 s");
    // X_12 is outlined in the failure colour.
    let map = fig.panel(SETS_PANEL).unwrap();
    let poly = zonotope_polygon(&steps[12].state, [0, 1]).unwrap();
    let corner = map.to_pixel(poly[0]);
    assert!(
        near_colour(&pm, corner, 2, style::FAILURE_COLOUR),
        "X_12 outline"
    );
    // A true-state dot at x_5 (drawn over the path, black).
    let dot = map.to_pixel([truth[5][0], truth[5][1]]);
    assert!(near_colour(&pm, dot, 1, style::TRUE_STATE_COLOUR));
}

#[test]
fn session_figure_survives_degenerate_input() {
    let spec = spec("default");
    let (steps, outcome) = core_session(&spec);
    // No steps at all, with and without a final set.
    for final_state in [None, Some(&outcome.final_state)] {
        let data = SessionFigureData::new(&spec, &[], final_state);
        let fig = session_svg(&data, &SessionFigureOptions::default()).unwrap();
        assert!(non_white(&render(&fig)) > 1000, "axes are drawn");
        assert!(fig.svg.contains("K = 0 steps"));
    }
    // Zero-width sets (points) are drawn as dots where they are.
    let mut few: Vec<SessionStep> = steps[..3].to_vec();
    for s in &mut few {
        s.state = Zonotope::point(s.state.center().clone());
    }
    let point = Zonotope::point(outcome.final_state.center().clone());
    let data = SessionFigureData::new(&spec, &few, Some(&point));
    let fig = session_unequal(&data);
    let pm = render(&fig);
    let map = fig.panel(SETS_PANEL).unwrap();
    let at = map.to_pixel(xy(&few[1].state));
    assert!(
        near_colour(&pm, at, 1, style::session_set_colour(1)),
        "the point X_1"
    );
    // Far and sentinel walls: no 1e20-wide band, the far one listed as off view.
    let walls = Walls {
        x_min: Some(-1e99),
        x_max: Some(100.0),
        y_min: None,
        y_max: Some(f64::INFINITY),
    };
    let mut data = SessionFigureData::new(&spec, &steps, Some(&outcome.final_state));
    data.walls = walls;
    let fig = session_svg(&data, &SessionFigureOptions::default()).unwrap();
    assert!(fig.svg.contains("wall x_max = 100 m (off view)"));
    assert!(!fig.svg.contains("x_min"));
    let map = fig.panel(SETS_PANEL).unwrap();
    assert!(map.x_range[1] < 5.0 && map.y_range[1] < 5.0, "{map:?}");
    // Non-finite data is an error, not a panic.
    let mut data = SessionFigureData::new(&spec, &steps, None);
    data.reference = [f64::NAN, 0.0];
    assert!(matches!(
        session_svg(&data, &SessionFigureOptions::default()),
        Err(PlotError::NonFinite(_))
    ));
    let mut bad = steps[..2].to_vec();
    bad[1].state = Zonotope::point(DVector::from_column_slice(&[0.0, f64::NAN, 0.0]));
    let data = SessionFigureData::new(&spec, &bad, None);
    assert!(session_svg(&data, &SessionFigureOptions::default()).is_err());
    let data = SessionFigureData::new(&spec, &steps, None);
    let tiny = SessionFigureOptions {
        width: 10,
        ..SessionFigureOptions::default()
    };
    assert!(matches!(
        session_svg(&data, &tiny),
        Err(PlotError::Size { .. })
    ));
}

// ---------------------------------------------------------------- the plan figure

fn plan_scene<'a>(
    map: &'a PanelMap,
    state: &Zonotope,
    plan: &PlanStep,
    reference: Point,
) -> Scene<'a> {
    let tube: Vec<Zonotope> = plan
        .qp
        .predicted
        .clone()
        .unwrap_or_else(|| vec![state.clone()]);
    let n = tube.len() - 1;
    let centres: Vec<Point> = tube.iter().map(xy).collect();
    let fills: Vec<_> = tube
        .iter()
        .enumerate()
        .map(|(j, z)| {
            (
                zonotope_polygon(z, [0, 1]).unwrap(),
                style::tube_colour(j, n),
                SET_OPACITY,
            )
        })
        .collect();
    let mut strokes: Vec<(Vec<Point>, bool)> = plan
        .qp
        .model_error_sets()
        .iter()
        .enumerate()
        .map(|(j, l)| {
            let at = centres[j.min(n)];
            let poly = zonotope_polygon(l, [0, 1]).unwrap();
            (
                poly.iter().map(|v| [v[0] + at[0], v[1] + at[1]]).collect(),
                true,
            )
        })
        .collect();
    strokes.push((centres.clone(), false));
    let mut markers: Vec<(Point, f64)> = centres.iter().map(|c| (*c, 4.0)).collect();
    markers.push((reference, 10.0));
    Scene {
        map,
        fills,
        strokes,
        markers,
    }
}

#[test]
fn plan_figure_draws_the_predicted_tube_and_the_l_sets() {
    // `tight` (the default) has small L sets; `thesis` has Table 6.5's large ones.
    for mode in [ErrorBoundMode::Tight, ErrorBoundMode::Thesis] {
        let mut spec = spec("default");
        spec.config.error_bound = mode;
        let plan = first_plan(&spec);
        let tube = plan
            .qp
            .predicted
            .as_ref()
            .expect("the first plan is feasible");
        assert_eq!(tube.len(), spec.config.horizon + 1);
        let data = first_plan_data(&spec, &plan, Some(0));
        // Unequal axes make the small sets large enough to probe inside.
        let fig = plan_unequal(&data);
        assert_eq!((fig.width, fig.height), (800, 800));
        assert_labels(
            &fig,
            &[
                "Plan at k = 0: N = 4, optimal",
                "x (m)",
                "y (m)",
                "X_k (j = 0)",
                "X_k+j, j = 1..4 (graded)",
                "L_k+j at the centre of X_k+j",
                "planned centres",
                "reference (0.15, 2) m (off view)",
                "wall x_max = 0.22 m",
            ],
        );
        let pm = render(&fig);
        assert!(non_white(&pm) > 5_000);
        let map = fig.panel(PLAN_PANEL).unwrap();
        let scene = plan_scene(map, &spec.initial_state, &plan, spec.reference);
        for (j, (poly, _, _)) in scene.fills.iter().enumerate() {
            let p = scene
                .interior_pixel(poly, 2.0)
                .unwrap_or_else(|| panic!("{mode:?}: no clear pixel in X_k+{j}"));
            let d = map.to_data(p);
            let below = if d[0] > 0.22 { Rgb::WALL } else { Rgb::WHITE };
            let what = format!("{mode:?}: inside X_k+{j}");
            assert_colour(&pm, p, scene.expected(d, below), &what);
        }
        // L_k+N is outlined around the last predicted centre: its top-right corner.
        let r = plan.qp.model_error_sets().last().unwrap().radius();
        let c = xy(&tube[tube.len() - 1]);
        let corner = map.to_pixel([c[0] + r[0], c[1] + r[1]]);
        let centre = map.to_pixel(c);
        if (corner.0 - centre.0).hypot(corner.1 - centre.1) > 8.0 {
            assert!(
                near_colour(&pm, corner, 2, style::MODEL_ERROR_COLOUR),
                "{mode:?}: L_k+N corner"
            );
        } else {
            assert_eq!(mode, ErrorBoundMode::Tight, "thesis-mode L sets are large");
        }
        let empty = scene.empty_pixel(12.0).expect("an empty pixel");
        assert_colour(&pm, empty, Rgb::WHITE, "background");
        // Default options: equal axes.
        let fig = plan_svg(&data, &PlanFigureOptions::default()).unwrap();
        let (sx, sy) = fig.panel(PLAN_PANEL).unwrap().pixels_per_unit();
        assert!((sx - sy).abs() < 1e-6 * sx);
    }
}

#[test]
fn an_infeasible_plan_draws_what_exists() {
    // X_0 straddles x_max = 0.005: no plan keeps it inside.
    let mut spec = spec("default");
    spec.walls = Walls::new(None, Some(0.005), None, None);
    spec.reference = [-0.05, 0.1];
    let plan = first_plan(&spec);
    assert!(plan.qp.predicted.is_none(), "{:?}", plan.qp.outcome);
    let data = first_plan_data(&spec, &plan, None);
    let fig = plan_unequal(&data);
    assert!(fig.svg.contains("infeasible"), "title says infeasible");
    assert!(fig.svg.contains("L_k+j at the centre of X_k"));
    let pm = render(&fig);
    let map = fig.panel(PLAN_PANEL).unwrap();
    let scene = plan_scene(map, &spec.initial_state, &plan, spec.reference);
    let x0 = &scene.fills[0].0;
    let p = scene.interior_pixel(x0, 2.5).expect("a clear pixel in X_0");
    let d = map.to_data(p);
    let below = if d[0] > 0.005 { Rgb::WALL } else { Rgb::WHITE };
    assert_colour(&pm, p, scene.expected(d, below), "inside X_0");
}

// ---------------------------------------------------------------- the generic sets figure

#[test]
fn sets_figure_draws_plain_polygons_and_points() {
    let square = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let per_omega: Vec<Vec<Point>> = (0..3)
        .map(|i| {
            let dx = 1.5 + 0.6 * f64::from(i);
            convex_hull(&[[dx, 0.2], [dx + 0.4, 0.3], [dx + 0.2, 0.8], [dx + 0.2, 0.4]]).unwrap()
        })
        .collect();
    let fill = |c: Rgb| PolygonStyle::filled(c);
    let mut polygons = vec![LabelledPolygon {
        label: "initial set".into(),
        vertices: square.clone(),
        style: PolygonStyle {
            fill: Some(Rgb::BLACK),
            fill_opacity: 0.5,
            stroke: Some(Rgb::BLACK),
            stroke_width: 1,
        },
    }];
    for p in &per_omega {
        polygons.push(LabelledPolygon {
            label: "per-ω sets".into(),
            vertices: p.clone(),
            style: fill(Rgb::BLUE),
        });
    }
    polygons.push(LabelledPolygon {
        label: "a point set".into(),
        vertices: vec![[0.5, 1.8]],
        style: fill(Rgb::RED),
    });
    let points = vec![LabelledPoints {
        label: "samples".into(),
        points: vec![[2.0, 1.5], [2.2, 1.6]],
        colour: Rgb::GREEN,
        radius: 3,
    }];
    let fig = sets_svg(
        "Fig. 5.4: one propagation step",
        &polygons,
        &points,
        &SetsFigureOptions::default(),
    )
    .unwrap();
    assert_eq!(
        fig.svg.matches("per-ω sets").count(),
        1,
        "one legend entry per label"
    );
    assert_labels(
        &fig,
        &[
            "Fig. 5.4: one propagation step",
            "initial set",
            "samples",
            "x (m)",
            "y (m)",
        ],
    );
    let pm = render(&fig);
    let map = fig.panel(SETS_FIGURE_PANEL).unwrap();
    // The square's centre: black at 50 % over white.
    assert_colour(
        &pm,
        map.to_pixel([0.5, 0.5]),
        Rgb::BLACK.over(Rgb::WHITE, 0.5),
        "square",
    );
    let tri = &per_omega[1];
    let c = [
        tri.iter().map(|p| p[0]).sum::<f64>() / tri.len() as f64,
        tri.iter().map(|p| p[1]).sum::<f64>() / tri.len() as f64,
    ];
    assert_colour(
        &pm,
        map.to_pixel(c),
        Rgb::BLUE.over(Rgb::WHITE, SET_OPACITY),
        "per-ω set",
    );
    assert!(
        near_colour(&pm, map.to_pixel([0.5, 1.8]), 1, Rgb::RED),
        "the point set"
    );
    assert!(
        near_colour(&pm, map.to_pixel([2.0, 1.5]), 1, Rgb::GREEN),
        "a sample"
    );
    assert_colour(
        &pm,
        map.to_pixel([1.2, 1.4]),
        Rgb::WHITE,
        "between the sets",
    );
    let (sx, sy) = map.pixels_per_unit();
    assert!((sx - sy).abs() < 1e-6 * sx);
    // Far from the origin with a tiny span, and spans too large to draw.
    let offset = |d: f64| {
        vec![LabelledPolygon {
            label: "far".into(),
            vertices: vec![[1e6, 1e6], [1e6 + d, 1e6], [1e6, 1e6 + d]],
            style: fill(Rgb::RED),
        }]
    };
    let fig = sets_svg("far", &offset(1e-3), &[], &SetsFigureOptions::default()).unwrap();
    let map = fig.panel(SETS_FIGURE_PANEL).unwrap();
    assert!(map.x_range[0] < 1e6 && map.x_range[1] > 1e6 + 1e-3);
    let pm = render(&fig);
    let inside = map.to_pixel([1e6 + 2e-4, 1e6 + 2e-4]);
    assert_colour(
        &pm,
        inside,
        Rgb::RED.over(Rgb::WHITE, SET_OPACITY),
        "far polygon",
    );
    let huge = [LabelledPolygon {
        label: String::new(),
        vertices: vec![[-1e308, 0.0], [1e308, 0.0], [0.0, 1.0]],
        style: fill(Rgb::RED),
    }];
    assert!(matches!(
        sets_svg("huge", &huge, &[], &SetsFigureOptions::default()),
        Err(PlotError::Range(_))
    ));
    // Nothing to draw is still a figure; NaN is an error.
    assert!(sets_svg("empty", &[], &[], &SetsFigureOptions::default()).is_ok());
    let bad = [LabelledPolygon {
        label: String::new(),
        vertices: vec![[f64::NAN, 0.0]],
        style: fill(Rgb::RED),
    }];
    assert!(sets_svg("bad", &bad, &[], &SetsFigureOptions::default()).is_err());
}

// ---------------------------------------------------------------- obstacles and paths

/// Where the panel shows each obstacle at each of `times` (a still one at the first), as
/// fills in drawing order: (region, colour, opacity); a position outside the view has none.
fn obstacle_fills(
    map: &PanelMap,
    obstacles: &[Obstacle],
    times: &[f64],
) -> Vec<(Vec<Point>, Rgb, f64)> {
    let mut out = Vec::new();
    for o in obstacles {
        let (at, opacity) = if o.is_moving() {
            (times, style::MOVING_OBSTACLE_OPACITY)
        } else {
            (&times[..1], style::OBSTACLE_OPACITY)
        };
        for &t in at {
            let region = obstacle_region(&o.at(t), map.x_range, map.y_range);
            if !region.is_empty() {
                out.push((region, style::OBSTACLE_COLOUR, opacity));
            }
        }
    }
    out
}

#[test]
fn plan_figure_draws_obstacles_at_the_predicted_step_times() {
    let mut spec = spec("default");
    let h = spec.config.step;
    let still = Obstacle::polygon(
        &[[-0.12, 0.05], [-0.05, 0.05], [-0.05, 0.15], [-0.12, 0.15]],
        [0.0, 0.0],
    )
    .unwrap();
    let moving = Obstacle::disc([-0.2, 0.3], 0.04, [0.2, 0.0]).unwrap();
    // The obstacle y < -0.015, just below X_0.
    let below = Obstacle::half_plane([0.0, -1.0], 0.015).unwrap();
    spec.obstacles = vec![still, moving, below];
    let mut planner = Planner::new(
        spec.config.clone(),
        spec.reference,
        spec.world(),
        QpSettings::default(),
    );
    let x_op = planner.operating_state(&spec.initial_state, None);
    let plan = planner.plan(&spec.initial_state, &x_op);
    assert!(plan.qp.predicted.is_some(), "feasible among the obstacles");
    let data = PlanFigureData {
        state: &spec.initial_state,
        plan: &plan,
        reference: spec.reference,
        walls: spec.walls,
        obstacles: &spec.obstacles,
        time: 0.0,
        step: h,
        k: Some(0),
    };
    let fig = plan_unequal(&data);
    let map = fig.panel(PLAN_PANEL).unwrap();
    let n = spec.config.horizon;
    let times: Vec<f64> = (0..=n).map(|j| j as f64 * h).collect();
    let fills = obstacle_fills(map, &spec.obstacles, &times);
    let moving_fills = fills
        .iter()
        .filter(|f| f.2 == style::MOVING_OBSTACLE_OPACITY)
        .count();
    assert_eq!(moving_fills, n + 1, "the disc is in view at every step");
    assert_eq!(fills.len(), n + 3, "and the polygon and the half-plane too");

    // One filled polygon per obstacle position, nothing else in the obstacle colour.
    let drawn = filled_polygons(&fig.svg, &hex(style::OBSTACLE_COLOUR));
    assert_eq!(drawn.len(), fills.len(), "obstacle fills in the SVG");
    let moving: Vec<(f64, f64)> = drawn
        .iter()
        .filter(|(opacity, _)| *opacity == style::MOVING_OBSTACLE_OPACITY)
        .map(|(_, pts)| centroid(pts))
        .collect();
    assert_eq!(moving.len(), n + 1);
    for pair in moving.windows(2) {
        assert!(
            pair[1].0 > pair[0].0 + 10.0,
            "the disc moves right: {moving:?}"
        );
    }
    assert_labels(
        &fig,
        &[
            "obstacle",
            "half-plane obstacle (beyond: shaded)",
            "moving obstacle at t = 0..0.4 s (5 positions)",
            "t = 0 s",
            "t = 0.4 s",
        ],
    );

    // The pixels: each obstacle region has its composite colour, the disc at t = 0 and at
    // t = N h included (clear of the time labels at their centres).
    let pm = render(&fig);
    let mut scene = plan_scene(map, &spec.initial_state, &plan, spec.reference);
    let labels = [
        map.to_data(moving[0]),
        map.to_data(moving[moving.len() - 1]),
    ];
    scene.markers.extend(labels.iter().map(|c| (*c, 30.0)));
    scene
        .strokes
        .extend(fills.iter().map(|(poly, _, _)| (poly.clone(), true)));
    let tube_fills = std::mem::take(&mut scene.fills);
    scene.fills = fills.clone();
    scene.fills.extend(tube_fills);
    for (i, (poly, _, _)) in fills.iter().enumerate() {
        let p = scene
            .interior_pixel(poly, 2.0)
            .unwrap_or_else(|| panic!("no clear pixel in obstacle fill {i}"));
        let d = map.to_data(p);
        let below = if d[0] > 0.22 { Rgb::WALL } else { Rgb::WHITE };
        let expected = scene.expected(d, below);
        assert_ne!(expected, below, "fill {i} covers its own pixel");
        assert_colour(&pm, p, expected, &format!("inside obstacle fill {i}"));
    }
}

#[test]
fn session_figure_draws_obstacles_along_the_run_and_the_path() {
    let req = session_request(serde_json::json!({
        "scenario": "default",
        "obstacles": [
            {"kind": "polygon", "vertices": [[-0.25, 1.0], [-0.12, 1.0], [-0.12, 1.3], [-0.25, 1.3]]},
            {"kind": "disc", "center": [-0.4, 0.5], "radius": 0.12, "velocity": [0.0, 0.5]}
        ],
        "path": {"waypoints": [[0.05, 0.6], [0.1, 1.3], [0.15, 2.0]], "switch_radius": 0.1}
    }));
    let spec = req.spec;
    let (steps, outcome) = core_session(&spec);
    assert_eq!(steps.len(), 30);
    let data = SessionFigureData::new(&spec, &steps, Some(&outcome.final_state));
    let fig = session_svg(&data, &SessionFigureOptions::default()).unwrap();
    let map = fig.panel(SETS_PANEL).unwrap();

    // The disc at six evenly spaced states' times, 0 s and K h = 3 s among them.
    assert_eq!(MOVING_POSITIONS, 6);
    let times: Vec<f64> = (0..6).map(|i| f64::from(i) * 0.6).collect();
    let fills = obstacle_fills(map, &spec.obstacles, &times);
    assert_eq!(fills.len(), 7, "the polygon and six discs are in view");
    let drawn = filled_polygons(&fig.svg, &hex(style::OBSTACLE_COLOUR));
    assert_eq!(drawn.len(), 7, "obstacle fills in the SVG");
    let discs: Vec<(f64, f64)> = drawn
        .iter()
        .filter(|(opacity, _)| *opacity == style::MOVING_OBSTACLE_OPACITY)
        .map(|(_, pts)| centroid(pts))
        .collect();
    assert_eq!(discs.len(), 6);
    for (pair, t) in discs.windows(2).zip(&times[1..]) {
        // 0.3 m apart in y (pixel y grows downwards).
        let expected =
            map.to_pixel([-0.4, 0.5 + 0.5 * t]).1 - map.to_pixel([-0.4, 0.5 + 0.5 * (t - 0.6)]).1;
        assert!(
            (pair[1].1 - pair[0].1 - expected).abs() < 2.0,
            "the disc moves up by 0.3 m between positions: {discs:?}"
        );
    }
    assert_labels(
        &fig,
        &[
            "obstacle",
            "moving obstacle at t = 0..3 s (6 positions)",
            "t = 0 s",
            "t = 3 s",
            "path waypoints",
        ],
    );
    // The waypoints: one dot each in the path colour.
    let dots = fig
        .svg
        .lines()
        .filter(|l| {
            l.contains("<circle") && l.contains(&format!("fill=\"{}\"", hex(style::PATH_COLOUR)))
        })
        .count();
    assert_eq!(dots, 3, "one marker per waypoint");

    let pm = render(&fig);
    let faded = style::OBSTACLE_COLOUR.over(Rgb::WHITE, style::MOVING_OBSTACLE_OPACITY);
    for t in [0.0, 3.0] {
        // Above the time label at the centre.
        let p = map.to_pixel([-0.4, 0.5 + 0.5 * t + 0.07]);
        assert_colour(&pm, p, faded, &format!("the disc at t = {t} s"));
    }
    assert_colour(
        &pm,
        map.to_pixel([-0.185, 1.15]),
        style::OBSTACLE_COLOUR.over(Rgb::WHITE, style::OBSTACLE_OPACITY),
        "the polygon",
    );
    let between = map.to_pixel([-0.4, 0.5 + 0.15]);
    assert_colour(
        &pm,
        between,
        Rgb::WHITE,
        "between two positions of the disc",
    );
    // The goal's marker is under the reference's cross; the others show their colour.
    for w in spec
        .path
        .as_ref()
        .unwrap()
        .waypoints
        .iter()
        .filter(|w| **w != spec.reference)
    {
        assert!(
            near_colour(&pm, map.to_pixel(*w), 2, style::PATH_COLOUR),
            "waypoint {w:?}"
        );
    }
}
