//! Protobuf messages ↔ the JSON wire model. Requests are mapped onto the wire model and then
//! validated by the same conversions as REST, so both transports accept, reject and answer
//! alike; replies are rendered to the wire model first, so the numbers are the same bits.

use super::pb;
use crate::api::json::{
    AccelerationLimitsJson, BlockJson, BoxJson, CcgJson, ConfigJson, ConstraintsJson, FailureJson,
    FootprintJson, HeadingJson, InputBoundsJson, InputLimitsJson, MeasurementJson, MetricsJson,
    ModelJson, ObstacleJson, OperatingPointJson, PassiveSafetyEchoJson, PassiveSafetyJson,
    PathJson, PlanRequestJson, PlanResponseJson, PropagateRequestJson, PropagateResponseJson,
    PropagationInputJson, ReferenceJson, ScenarioJson, SessionRequestJson, SessionStepJson,
    UncertainInputJson, VerifyRequestJson, VerifyResponseJson, WallsJson, WeightsJson,
    ZonotopeJson,
};
use crate::api::FieldViolation;

fn non_empty(v: &[f64]) -> Option<Vec<f64>> {
    (!v.is_empty()).then(|| v.to_vec())
}

fn columns(gens: &[pb::Vector]) -> Vec<Vec<f64>> {
    gens.iter().map(|g| g.values.clone()).collect()
}

fn zonotope_in(z: &pb::Zonotope) -> ZonotopeJson {
    ZonotopeJson {
        center: z.center.clone(),
        generators: columns(&z.generators),
    }
}

fn walls_in(w: &pb::Walls) -> WallsJson {
    WallsJson {
        x_min: w.x_min,
        x_max: w.x_max,
        y_min: w.y_min,
        y_max: w.y_max,
    }
}

fn config_in(c: &pb::Config) -> ConfigJson {
    ConfigJson {
        step: c.step,
        horizon: c.horizon,
        operating_point: c.operating_point.as_ref().map(|op| OperatingPointJson {
            state: non_empty(&op.state),
            input: non_empty(&op.input),
        }),
        input_limits: c.input_limits.as_ref().map(|l| InputLimitsJson {
            dv_max: l.dv_max,
            dw_max: l.dw_max,
        }),
        input_bounds: c.input_bounds.as_ref().map(|b| InputBoundsJson {
            lower: b.lower.clone(),
            upper: b.upper.clone(),
        }),
        model: c.model.as_ref().map(model_in),
        weights: c.weights.as_ref().map(|w| WeightsJson {
            position: non_empty(&w.position),
            terminal: non_empty(&w.terminal),
            input: non_empty(&w.input),
        }),
        error_bound: c.error_bound.clone(),
        linearization: c.linearization.clone(),
        qp_solver: c.qp_solver.clone(),
        passive_safety: c.passive_safety.as_ref().map(|p| PassiveSafetyJson {
            failures: (!p.failures.is_empty()).then(|| p.failures.clone()),
            horizon: p.horizon,
            enabled: p.enabled,
        }),
        footprint: c.footprint.as_ref().map(|f| FootprintJson {
            kind: f.kind.clone(),
            radius: f.radius,
            vertices: (!f.vertices.is_empty())
                .then(|| f.vertices.iter().map(|p| p.values.clone()).collect()),
        }),
        acceleration_limits: c
            .acceleration_limits
            .as_ref()
            .map(|a| AccelerationLimitsJson {
                linear: a.linear.clone(),
                angular: a.angular,
                lateral: non_empty(&a.lateral),
            }),
    }
}

/// The resolved constraint of a reply.
pub fn passive_echo_out(p: &PassiveSafetyEchoJson) -> pb::PassiveSafety {
    pb::PassiveSafety {
        failures: p.failures.clone(),
        horizon: Some(p.horizon),
        enabled: None,
    }
}

fn obstacle_in(o: &pb::Obstacle, i: usize) -> Result<ObstacleJson, FieldViolation> {
    use pb::obstacle::Kind;
    Ok(match &o.kind {
        Some(Kind::HalfPlane(h)) => ObstacleJson::HalfPlane {
            normal: h.normal.clone(),
            offset: h.offset,
        },
        Some(Kind::Polygon(p)) => ObstacleJson::Polygon {
            vertices: columns(&p.vertices),
            velocity: non_empty(&p.velocity),
        },
        Some(Kind::Disc(d)) => ObstacleJson::Disc {
            center: d.center.clone(),
            radius: d.radius,
            velocity: non_empty(&d.velocity),
        },
        None => {
            return Err(FieldViolation {
                field: format!("/obstacles/{i}"),
                message: "needs one of half_plane, polygon, disc".into(),
            })
        }
    })
}

fn obstacles_in(list: &[pb::Obstacle]) -> Result<Option<Vec<ObstacleJson>>, FieldViolation> {
    if list.is_empty() {
        return Ok(None);
    }
    list.iter()
        .enumerate()
        .map(|(i, o)| obstacle_in(o, i))
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

fn obstacle_out(o: &ObstacleJson) -> pb::Obstacle {
    use pb::obstacle::Kind;
    let kind = match o {
        ObstacleJson::HalfPlane { normal, offset } => Kind::HalfPlane(pb::HalfPlane {
            normal: normal.clone(),
            offset: *offset,
        }),
        ObstacleJson::Polygon { vertices, velocity } => Kind::Polygon(pb::Polygon {
            vertices: vertices.iter().map(|v| vector(v)).collect(),
            velocity: velocity.clone().unwrap_or_default(),
        }),
        ObstacleJson::Disc {
            center,
            radius,
            velocity,
        } => Kind::Disc(pb::Disc {
            center: center.clone(),
            radius: *radius,
            velocity: velocity.clone().unwrap_or_default(),
        }),
    };
    pb::Obstacle { kind: Some(kind) }
}

fn path_in(p: &pb::Path) -> PathJson {
    PathJson {
        waypoints: columns(&p.waypoints),
        switch_radius: p.switch_radius,
        speed: p.speed,
    }
}

fn path_out(p: &PathJson) -> pb::Path {
    pb::Path {
        waypoints: p.waypoints.iter().map(|w| vector(w)).collect(),
        switch_radius: p.switch_radius,
        speed: p.speed,
    }
}

/// `reference` (one point) or `reference_steps` (one per predicted step), not both.
fn reference_in(point: &[f64], steps: &[pb::Vector]) -> Result<ReferenceJson, FieldViolation> {
    match (point.is_empty(), steps.is_empty()) {
        (_, true) => Ok(ReferenceJson::Point(point.to_vec())),
        (true, false) => Ok(ReferenceJson::PerStep(columns(steps))),
        (false, false) => Err(FieldViolation {
            field: "/reference".into(),
            message: "give reference or reference_steps, not both".into(),
        }),
    }
}

/// The wire reference as the two protobuf fields (point, per step).
fn reference_out(r: &ReferenceJson) -> (Vec<f64>, Vec<pb::Vector>) {
    match r {
        ReferenceJson::Point(p) => (p.clone(), Vec::new()),
        ReferenceJson::PerStep(list) => (Vec::new(), list.iter().map(|p| vector(p)).collect()),
    }
}

/// # Errors
/// A missing `state` (a required message).
pub fn plan_request(r: &pb::PlanRequest) -> Result<PlanRequestJson, FieldViolation> {
    let state = r.state.as_ref().ok_or_else(|| FieldViolation {
        field: "/state".into(),
        message: "is required".into(),
    })?;
    Ok(PlanRequestJson {
        state: zonotope_in(state),
        reference: reference_in(&r.reference, &r.reference_steps)?,
        walls: r.walls.as_ref().map(walls_in),
        obstacles: obstacles_in(&r.obstacles)?,
        time: r.time,
        config: r.config.as_ref().map(config_in),
        warm_start: (!r.warm_start.is_empty()).then(|| columns(&r.warm_start)),
        previous_input: non_empty(&r.previous_input),
    })
}

/// # Errors
/// An obstacle with no shape.
pub fn session_request(r: &pb::SessionRequest) -> Result<SessionRequestJson, FieldViolation> {
    Ok(SessionRequestJson {
        scenario: r.scenario.clone(),
        initial_state: r.initial_state.as_ref().map(zonotope_in),
        reference: non_empty(&r.reference),
        path: r.path.as_ref().map(path_in),
        walls: r.walls.as_ref().map(walls_in),
        obstacles: obstacles_in(&r.obstacles)?,
        config: r.config.as_ref().map(config_in),
        duration: r.duration,
        measurement: r.measurement.as_ref().map(|m| MeasurementJson {
            generators: m.generators.as_ref().map(|g| columns(&g.generators)),
            update: m.update.clone(),
            seed: m.seed,
        }),
        include_plans: r.include_plans,
        failure: r.failure.as_ref().map(|f| FailureJson {
            at_step: f.at_step,
            mode: f.mode.clone(),
        }),
    })
}

/// `config.model`: the kind's message carries its state bounds.
fn model_in(m: &pb::Model) -> ModelJson {
    let range = |r: &Option<pb::StateRange>| r.as_ref().map(|r| vec![r.min, r.max]);
    let (heading, speed, yaw_rate) = match &m.bounds {
        Some(pb::model::Bounds::Omni(o)) => (range(&o.heading), None, None),
        Some(pb::model::Bounds::UnicycleDynamic(d)) => {
            (range(&d.heading), range(&d.speed), range(&d.yaw_rate))
        }
        None => (None, None, None),
    };
    ModelJson {
        kind: m.kind.clone(),
        wheelbase: m.wheelbase,
        max_steering: m.max_steering,
        heading,
        speed,
        yaw_rate,
    }
}

fn model_out(m: &ModelJson) -> pb::Model {
    let range = |r: &Option<Vec<f64>>| {
        r.as_ref().map(|r| pb::StateRange {
            min: r.first().copied().unwrap_or_default(),
            max: r.get(1).copied().unwrap_or_default(),
        })
    };
    let any = m.heading.is_some() || m.speed.is_some() || m.yaw_rate.is_some();
    let bounds = match m.kind.as_str() {
        "omni" if any => Some(pb::model::Bounds::Omni(pb::OmniModel {
            heading: range(&m.heading),
        })),
        "unicycle_dynamic" if any => Some(pb::model::Bounds::UnicycleDynamic(
            pb::UnicycleDynamicModel {
                heading: range(&m.heading),
                speed: range(&m.speed),
                yaw_rate: range(&m.yaw_rate),
            },
        )),
        _ => None,
    };
    pb::Model {
        kind: m.kind.clone(),
        wheelbase: m.wheelbase,
        max_steering: m.max_steering,
        bounds,
    }
}

fn vector(values: &[f64]) -> pb::Vector {
    pb::Vector {
        values: values.to_vec(),
    }
}

pub fn zonotope_out(z: &ZonotopeJson) -> pb::Zonotope {
    pb::Zonotope {
        center: z.center.clone(),
        generators: z.generators.iter().map(|g| vector(g)).collect(),
    }
}

pub fn plan_response(p: &PlanResponseJson) -> pb::PlanResponse {
    pb::PlanResponse {
        status: p.status.clone(),
        controls: p.controls.iter().flatten().map(|u| vector(u)).collect(),
        predicted: p.predicted.iter().flatten().map(zonotope_out).collect(),
        model_error: p.model_error.iter().map(zonotope_out).collect(),
        tightening: p.tightening.iter().map(|r| vector(r)).collect(),
        cost: p.cost,
        solver: Some(pb::SolverInfo {
            iterations: p.solver.iterations,
            solve_time_us: p.solver.solve_time_us,
            name: p.solver.name.clone(),
        }),
        timing_us: Some(pb::Timing {
            error_estimation: p.timing_us.error_estimation,
            solve: p.timing_us.solve,
            total: p.timing_us.total,
        }),
        operating_point: p.operating_point.clone(),
        error_bound: p.error_bound.clone(),
        rule: p.rule.clone(),
        qp_solves: p.qp_solves,
        trust_region: p.trust_region,
        passive_safety: p.passive_safety.as_ref().map(passive_echo_out),
        steering: p.steering.clone().unwrap_or_default(),
    }
}

pub fn session_step(s: &SessionStepJson) -> pb::SessionStep {
    pb::SessionStep {
        k: s.k as u64,
        time: s.time,
        state: Some(zonotope_out(&s.state)),
        control: Some(vector(&s.control)),
        status: s.status.clone(),
        applied: s.applied.clone(),
        certified: s.certified,
        certificate: s.certificate.clone(),
        plan: s.plan.as_ref().map(plan_response),
        true_state: s.true_state.as_ref().map(|x| vector(x)),
        measurement: s.measurement.as_ref().map(|y| vector(y)),
        target: Some(vector(&s.target)),
        clearance: s.clearance,
        steering: s.steering,
    }
}

pub fn metrics(m: &MetricsJson) -> pb::Metrics {
    pb::Metrics {
        min_position_error: m.min_position_error,
        min_error_step: m.min_error_step as u64,
        steps: m.steps as u64,
        violations: m.violations as u64,
        min_clearance: m.min_clearance,
        infeasible_steps: m.infeasible_steps as u64,
        uncertified_steps: m.uncertified_steps as u64,
        elapsed_ms: m.elapsed_ms,
        mean_width: m.mean_width.clone(),
        estimate_misses: m.estimate_misses as u64,
        estimate_resets: m.estimate_resets as u64,
        qp_solves: m.qp_solves as u64,
        qp_solves_by_solver: Some(pb::QpSolves {
            clarabel: m.qp_solves_by_solver.clarabel,
            active_set: m.qp_solves_by_solver.active_set,
            riccati: m.qp_solves_by_solver.riccati,
        }),
        qp_fallbacks: m.qp_fallbacks,
        failure: m
            .failure_first_crossing_step
            .map(|first| pb::FailureOutcome {
                first_crossing_step: first.map(|k| k as u64),
                set_first_crossing_step: m
                    .failure_set_first_crossing_step
                    .flatten()
                    .map(|k| k as u64),
                min_clearance_horizon: m.failure_min_clearance_horizon.flatten(),
                min_true_clearance_horizon: m.failure_min_true_clearance_horizon.flatten(),
                struck_by_moving_obstacle: m.failure_struck_by_moving_obstacle.unwrap_or(false),
            }),
        path: match (m.max_path_distance, m.mean_path_distance) {
            (Some(max), Some(mean)) => Some(pb::PathOutcome {
                time_to_path_end: m.time_to_path_end.flatten(),
                max_path_distance: max,
                mean_path_distance: mean,
            }),
            _ => None,
        },
    }
}

pub fn walls_out(w: &WallsJson) -> pb::Walls {
    pb::Walls {
        x_min: w.x_min,
        x_max: w.x_max,
        y_min: w.y_min,
        y_max: w.y_max,
    }
}

pub fn config_out(c: &ConfigJson) -> pb::Config {
    pb::Config {
        step: c.step,
        horizon: c.horizon,
        operating_point: c.operating_point.as_ref().map(|op| pb::OperatingPoint {
            state: op.state.clone().unwrap_or_default(),
            input: op.input.clone().unwrap_or_default(),
        }),
        input_limits: c.input_limits.as_ref().map(|l| pb::InputLimits {
            dv_max: l.dv_max,
            dw_max: l.dw_max,
        }),
        input_bounds: c.input_bounds.as_ref().map(|b| pb::InputBounds {
            lower: b.lower.clone(),
            upper: b.upper.clone(),
        }),
        model: c.model.as_ref().map(model_out),
        weights: c.weights.as_ref().map(|w| pb::Weights {
            position: w.position.clone().unwrap_or_default(),
            terminal: w.terminal.clone().unwrap_or_default(),
            input: w.input.clone().unwrap_or_default(),
        }),
        error_bound: c.error_bound.clone(),
        linearization: c.linearization.clone(),
        qp_solver: c.qp_solver.clone(),
        passive_safety: c.passive_safety.as_ref().map(|p| pb::PassiveSafety {
            failures: p.failures.clone().unwrap_or_default(),
            horizon: p.horizon,
            enabled: p.enabled,
        }),
        footprint: c.footprint.as_ref().map(|f| pb::Footprint {
            kind: f.kind.clone(),
            radius: f.radius,
            vertices: f
                .vertices
                .iter()
                .flatten()
                .map(|p| pb::Vector { values: p.clone() })
                .collect(),
        }),
        acceleration_limits: c
            .acceleration_limits
            .as_ref()
            .map(|a| pb::AccelerationLimits {
                linear: a.linear.clone(),
                angular: a.angular,
                lateral: a.lateral.clone().unwrap_or_default(),
            }),
    }
}

/// The wire model as the protobuf message (the inverse of [`plan_request`]), for clients.
pub fn plan_request_out(r: &PlanRequestJson) -> pb::PlanRequest {
    let (reference, reference_steps) = reference_out(&r.reference);
    pb::PlanRequest {
        state: Some(zonotope_out(&r.state)),
        reference,
        walls: r.walls.as_ref().map(walls_out),
        config: r.config.as_ref().map(config_out),
        warm_start: r.warm_start.iter().flatten().map(|u| vector(u)).collect(),
        obstacles: r.obstacles.iter().flatten().map(obstacle_out).collect(),
        time: r.time,
        reference_steps,
        previous_input: r.previous_input.clone().unwrap_or_default(),
    }
}

/// The wire session request as the protobuf message (the inverse of [`session_request`]).
pub fn session_request_out(r: &SessionRequestJson) -> pb::SessionRequest {
    pb::SessionRequest {
        scenario: r.scenario.clone(),
        initial_state: r.initial_state.as_ref().map(zonotope_out),
        reference: r.reference.clone().unwrap_or_default(),
        walls: r.walls.as_ref().map(walls_out),
        config: r.config.as_ref().map(config_out),
        duration: r.duration,
        measurement: r.measurement.as_ref().map(measurement_out),
        include_plans: r.include_plans,
        failure: r.failure.as_ref().map(|f| pb::Failure {
            at_step: f.at_step,
            mode: f.mode.clone(),
        }),
        obstacles: r.obstacles.iter().flatten().map(obstacle_out).collect(),
        path: r.path.as_ref().map(path_out),
    }
}

fn measurement_out(m: &MeasurementJson) -> pb::Measurement {
    pb::Measurement {
        generators: m.generators.as_ref().map(|g| pb::GeneratorList {
            generators: g.iter().map(|c| vector(c)).collect(),
        }),
        update: m.update.clone(),
        seed: m.seed,
    }
}

pub fn scenario(name: &str, s: &ScenarioJson) -> pb::Scenario {
    pb::Scenario {
        name: name.to_string(),
        description: s.description.clone(),
        source: s.source.clone(),
        initial_state: Some(zonotope_out(&s.initial_state)),
        reference: s.reference.clone(),
        walls: Some(walls_out(&s.walls)),
        config: Some(config_out(&s.config)),
        duration: s.duration,
        measurement: Some(measurement_out(&s.measurement)),
        obstacles: s.obstacles.iter().map(obstacle_out).collect(),
        path: s.path.as_ref().map(path_out),
    }
}

/// A JSON pointer of the wire model as the protobuf field path of BadRequest
/// (`/state/generators/0/1` → `state.generators[0].values[1]`).
pub fn field_path(pointer: &str) -> String {
    let mut segments: Vec<&str> = pointer.split('/').filter(|s| !s.is_empty()).collect();
    // A propagate request's `input` is the oneof `known` (a Vector) or `uncertain`.
    if segments.first() == Some(&"input") {
        match segments.get(1) {
            Some(s) if s.parse::<usize>().is_ok() => {
                segments.splice(0..1, ["known", "values"]);
            }
            Some(_) => segments[0] = "uncertain",
            None => {}
        }
    }
    let mut out = String::new();
    let mut prev_was_generator_index = false;
    for (i, seg) in segments.iter().enumerate() {
        if seg.parse::<usize>().is_ok() {
            if prev_was_generator_index {
                out.push_str(".values");
                prev_was_generator_index = false;
            } else {
                // Lists of Vector messages: generators, constraint rows, warm starts.
                prev_was_generator_index =
                    i > 0 && matches!(segments[i - 1], "generators" | "matrix" | "warm_start");
            }
            out.push_str(&format!("[{seg}]"));
        } else {
            prev_was_generator_index = false;
            if !out.is_empty() {
                out.push('.');
            }
            // The measurement's generators are wrapped in a GeneratorList.
            if *seg == "generators" && i > 0 && segments[i - 1] == "measurement" {
                out.push_str("generators.");
            }
            out.push_str(&seg.replace("~1", "/").replace("~0", "~"));
        }
    }
    out
}

fn ccg_in(c: &pb::Ccg) -> CcgJson {
    CcgJson {
        center: c.center.clone(),
        generators: columns(&c.generators),
        constraints: c.constraints.as_ref().map(|k| ConstraintsJson {
            matrix: columns(&k.matrix),
            vector: k.vector.clone(),
        }),
        blocks: (!c.blocks.is_empty()).then(|| {
            c.blocks
                .iter()
                .map(|b| BlockJson {
                    norm: b.norm.clone(),
                    size: b.size,
                })
                .collect()
        }),
    }
}

fn ccg_out(c: &CcgJson) -> pb::Ccg {
    pb::Ccg {
        center: c.center.clone(),
        generators: c.generators.iter().map(|g| vector(g)).collect(),
        constraints: c.constraints.as_ref().map(|k| pb::Constraints {
            matrix: k.matrix.iter().map(|r| vector(r)).collect(),
            vector: k.vector.clone(),
        }),
        blocks: c
            .blocks
            .iter()
            .flatten()
            .map(|b| pb::Block {
                norm: b.norm.clone(),
                size: b.size,
            })
            .collect(),
    }
}

fn required<T>(field: &str, x: Option<T>) -> Result<T, FieldViolation> {
    x.ok_or_else(|| FieldViolation {
        field: field.into(),
        message: "is required".into(),
    })
}

/// # Errors
/// A missing `position_set`, `heading` or `input`.
pub fn propagate_request(r: &pb::PropagateRequest) -> Result<PropagateRequestJson, FieldViolation> {
    let set = required("/position_set", r.position_set.as_ref())?;
    let heading = required("/heading", r.heading.as_ref())?;
    let input = match required("/input", r.input.as_ref())? {
        pb::propagate_request::Input::Known(u) => PropagationInputJson::Known(u.values.clone()),
        pb::propagate_request::Input::Uncertain(u) => {
            PropagationInputJson::Uncertain(UncertainInputJson {
                speed: u.speed,
                angular_velocity: u.angular_velocity.clone(),
                samples: u.samples,
            })
        }
    };
    Ok(PropagateRequestJson {
        position_set: ccg_in(set),
        heading: HeadingJson {
            nominal: heading.nominal,
            deviation: heading.deviation,
        },
        input,
        step: r.step,
        model: r.model.clone(),
        directions: r.directions,
    })
}

/// The wire request as the protobuf message (the inverse of [`propagate_request`]).
pub fn propagate_request_out(r: &PropagateRequestJson) -> pb::PropagateRequest {
    pb::PropagateRequest {
        position_set: Some(ccg_out(&r.position_set)),
        heading: Some(pb::Heading {
            nominal: r.heading.nominal,
            deviation: r.heading.deviation,
        }),
        input: Some(match &r.input {
            PropagationInputJson::Known(u) => pb::propagate_request::Input::Known(vector(u)),
            PropagationInputJson::Uncertain(u) => {
                pb::propagate_request::Input::Uncertain(pb::UncertainInput {
                    speed: u.speed,
                    angular_velocity: u.angular_velocity.clone(),
                    samples: u.samples,
                })
            }
        }),
        step: r.step,
        model: r.model.clone(),
        directions: r.directions,
    }
}

fn box_out(b: &BoxJson) -> pb::Box2 {
    pb::Box2 {
        min: b.min.to_vec(),
        max: b.max.to_vec(),
    }
}

fn heading_out(h: &HeadingJson) -> pb::Heading {
    pb::Heading {
        nominal: h.nominal,
        deviation: h.deviation,
    }
}

pub fn propagate_response(p: &PropagateResponseJson) -> pb::PropagateResponse {
    pb::PropagateResponse {
        sets: p
            .sets
            .iter()
            .map(|s| pb::PropagatedSet {
                angular_velocity: s.angular_velocity,
                set: Some(ccg_out(&s.set)),
                bounding_box: Some(box_out(&s.bounding_box)),
                polygon: s.polygon.iter().map(|v| vector(v)).collect(),
                heading: Some(heading_out(&s.heading)),
            })
            .collect(),
        envelope: p.envelope.as_ref().map(|e| pb::Envelope {
            angular_velocity: e.angular_velocity.to_vec(),
            set: Some(ccg_out(&e.set)),
            bounding_box: Some(box_out(&e.bounding_box)),
            polygon: e.polygon.iter().map(|v| vector(v)).collect(),
            heading: Some(heading_out(&e.heading)),
        }),
        model: p.model.clone(),
        timing_us: Some(pb::PropagateTiming {
            build: p.timing_us.build,
            polygon: p.timing_us.polygon,
            total: p.timing_us.total,
        }),
    }
}

/// # Errors
/// A missing `state`.
pub fn verify_request(r: &pb::VerifyRequest) -> Result<VerifyRequestJson, FieldViolation> {
    let state = required("/state", r.state.as_ref())?;
    Ok(VerifyRequestJson {
        state: zonotope_in(state),
        reference: reference_in(&r.reference, &r.reference_steps)?,
        walls: r.walls.as_ref().map(walls_in),
        obstacles: obstacles_in(&r.obstacles)?,
        time: r.time,
        config: r.config.as_ref().map(config_in),
        warm_start: (!r.warm_start.is_empty()).then(|| columns(&r.warm_start)),
        samples: r.samples,
        seed: r.seed,
        instants: r.instants,
        passive: r.passive,
        previous_input: non_empty(&r.previous_input),
    })
}

/// The wire request as the protobuf message (the inverse of [`verify_request`]).
pub fn verify_request_out(r: &VerifyRequestJson) -> pb::VerifyRequest {
    let (reference, reference_steps) = reference_out(&r.reference);
    pb::VerifyRequest {
        state: Some(zonotope_out(&r.state)),
        reference,
        reference_steps,
        obstacles: r.obstacles.iter().flatten().map(obstacle_out).collect(),
        time: r.time,
        walls: r.walls.as_ref().map(walls_out),
        config: r.config.as_ref().map(config_out),
        warm_start: r.warm_start.iter().flatten().map(|u| vector(u)).collect(),
        samples: r.samples,
        seed: r.seed,
        instants: r.instants,
        passive: r.passive,
        previous_input: r.previous_input.clone().unwrap_or_default(),
    }
}

pub fn verify_response(v: &VerifyResponseJson) -> pb::VerifyResponse {
    pb::VerifyResponse {
        plan: Some(plan_response(&v.plan)),
        samples: v.samples as u64,
        seed: v.seed,
        instants: v.instants as u64,
        tube_error_bound: v.tube_error_bound.clone(),
        per_step: v
            .per_step
            .iter()
            .map(|c| pb::HorizonCheck {
                j: c.j as u64,
                inside_planned: c.inside_planned,
                inside_tube: c.inside_tube,
                worst_excursion: c.worst_excursion,
                excursion_planned: c.excursion_planned,
                excursion_tube: c.excursion_tube,
            })
            .collect(),
        wall_crossings: v.wall_crossings as u64,
        wall_crossings_planned: v.wall_crossings_planned.map(|n| n as u64),
        wall_crossings_tube: v.wall_crossings_tube as u64,
        passive: v
            .passive
            .iter()
            .flatten()
            .map(|c| pb::ContinuationCheck {
                failure: c.failure.clone(),
                horizon: c.horizon,
                trajectories: c.trajectories as u64,
                crossings: c.crossings as u64,
                least_clearance: c.least_clearance,
                first_crossing_step: c.first_crossing_step.map(|j| j as u64),
                first_crossing_after: c.first_crossing_after,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::field_path;

    #[test]
    fn pointers_become_protobuf_paths() {
        assert_eq!(field_path("/state/center/2"), "state.center[2]");
        assert_eq!(
            field_path("/state/generators/0/1"),
            "state.generators[0].values[1]"
        );
        assert_eq!(field_path("/config/horizon"), "config.horizon");
        assert_eq!(
            field_path("/measurement/generators/3/0"),
            "measurement.generators.generators[3].values[0]"
        );
        assert_eq!(field_path("/reference"), "reference");
        assert_eq!(field_path("/input/1"), "known.values[1]");
        assert_eq!(field_path("/input/samples"), "uncertain.samples");
        assert_eq!(
            field_path("/input/angular_velocity/0"),
            "uncertain.angular_velocity[0]"
        );
        assert_eq!(
            field_path("/position_set/constraints/matrix/0/1"),
            "position_set.constraints.matrix[0].values[1]"
        );
        assert_eq!(field_path("/warm_start/2/0"), "warm_start[2].values[0]");
        assert_eq!(
            field_path("/config/operating_point/input/1"),
            "config.operating_point.input[1]"
        );
    }
}
