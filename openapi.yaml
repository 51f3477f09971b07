openapi: 3.1.0
info:
  title: zonoplan
  version: "1.0.0"
  summary: Passively safe trajectory planning for a unicycle with zonotopic state uncertainty.
  description: |
    The REST side of the zonoplan API, v1 (the gRPC side is proto/zonoplan/v1/planner.proto;
    docs/api.md is an overview of both, docs/error-bounds.md explains the error-bound
    modes and docs/thesis-reading.md the reading of the thesis). It plans one MPC step
    (thesis Algorithm 1 + eq. 4.5) for a state set given as a zonotope, runs a whole
    closed-loop simulation (Algorithm 2) against the exact unicycle (eq. 4.1), propagates a
    position set one step with the §5.2 CCG algorithm, and checks a plan by Monte-Carlo
    sampling of the exact unicycle.

    Units everywhere: metres (m), radians (rad), seconds (s), m/s and rad/s. A state is
    [x (m), y (m), θ (rad)]; an input is [v (m/s), ω (rad/s)]. All numbers are finite JSON
    numbers; `null` means "absent" wherever a field is optional.

    Request bodies are JSON objects that reject unknown fields. A body that is not valid JSON
    for the endpoint (syntax, a wrong type, an unknown or missing required field) gets
    **400**; well-formed JSON whose values break a limit below gets **422**, listing every
    offending field. Every error body is `application/problem+json` (RFC 9457) with an
    `errors` list of `{pointer, detail}` naming each offending field by JSON pointer
    (RFC 6901).

    Request IDs: send `X-Request-Id` (1 to 128 visible ASCII characters, 0x21 to 0x7E) to
    have it used for the request; any other value, or none, gets one made by the server (32
    hex digits). Every reply carries it in its `X-Request-Id` header, a problem+json body as
    `request_id`, and every log line the request causes as the span field `request_id`.

    Limits: horizon N in 1..64; step h in [1e-4, 1] s; at most 64 generators per state or
    measurement zonotope; |x|, |y| of positions, references, walls and operating points at
    most 1e6 m; |θ| at most 1e3 rad; |generator entry| at most 1e3; input limits in (0, 100]
    and |operating input| at most 100; weights in [0, 1e12]; a session has at most 10 000
    steps; a propagated position set has at most 64 generators, 64 constraints and 64
    blocks, and |constraint matrix entry| at most 1e3, |constraint vector entry| at most
    1e6; a propagation's speed is in [0, 100] m/s, |ω| at most 100 rad/s, the heading
    deviation in [0, π], 2..16 ω samples and 3..1024 directions; a verification draws
    1..100 000 samples of each kind; a request has at most 64 obstacles, a polygon 3..64
    vertices, |obstacle velocity component| at most 100 m/s, a path 1..1024 waypoints and a
    positive switch radius (default 0.05 m), and a plan's start `time` lies in [0, 1e6] s;
    request bodies are limited to 1 MiB (1 048 576 bytes).

    Some rules cannot be written in JSON Schema and are enforced by the server (422):
    `walls.x_min < walls.x_max` and `walls.y_min < walls.y_max` when both are walls (plan
    and verify requests and sessions); a session's K = `round(duration / step)` must lie
    in 1..10 000, and its `failure.at_step` below K; a propagated set's block sizes add up
    to its number of generators, each constraint row has one entry per generator and the
    constraint vector one entry per row, the set is not empty, ω_min ≤ ω_max, and
    directions × sets is at most 8192 (512 when the position set has constraints, each
    direction then being one conic solve); a verification does at most 1e9 half-space
    evaluations (see POST /v1/verify); a polygon obstacle is convex and not degenerate (no
    repeated consecutive vertices, no three collinear in a row, no self-intersection), a
    half-plane's normal is not zero, the start set does not touch any obstacle at the start
    time (422 naming `/obstacles/i`), a `reference` list has exactly N points, and a session
    gives `reference` or `path`, not both.

    With `Accept: image/svg+xml`, POST /v1/plan, /v1/sessions and /v1/propagate answer 200
    with an SVG figure of the result (`Content-Type: image/svg+xml`) for the same request
    body; errors stay `application/problem+json`.

    This document describes what the server serves, including these fields beyond the
    basic v1 shapes: a plan's
    `operating_point`, `error_bound`, `rule`, `qp_solves` and `trust_region`, a session
    step's `applied`, the metrics `mean_width`, `estimate_misses`, `estimate_resets`,
    `qp_solves`, `qp_solves_by_solver`, `qp_fallbacks`,
    `failure_set_first_crossing_step` and `failure_min_true_clearance_horizon`, a
    propagation's `envelope`, `model` and per-set `heading`, and a verification's
    `samples`, `seed`, `tube_error_bound`, `excursion_planned`, `excursion_tube`,
    `wall_crossings_planned` and `wall_crossings_tube` (its per-j figures are the list
    `per_step`, and the plan is the field `plan`), and the world beyond walls: requests'
    `obstacles`, `time`, per-step `reference` lists and a session's `path`, a session
    step's `target` and `clearance`, the metric `failure_struck_by_moving_obstacle`, and a
    scenario's `obstacles` and `path`; the solver choice `config.qp_solver` with the
    plan's `solver.name`; and a path's `speed` with the metrics `time_to_path_end`,
    `max_path_distance` and `mean_path_distance`.
  license:
    name: MIT OR Apache-2.0
    identifier: MIT OR Apache-2.0
servers:
  - url: /
tags:
  - name: planning
    description: One MPC step, closed-loop sessions and the Monte-Carlo check of a plan.
  - name: sets
    description: The thesis's §5.2 set propagation with constrained convex generators.
  - name: scenarios
    description: The presets of scenarios.json, the thesis's sixteen Chapter 6 scenarios and five with obstacles.
  - name: operations
    description: Health, readiness, metrics and this document.
  - name: console
    description: The browser console, a single page that drives this API from the server's own origin (docs/console.md).
paths:
  /v1/plan:
    post:
      tags: [planning]
      operationId: plan
      summary: One MPC step (Algorithm 1 + eq. 4.5).
      description: |
        Bounds the linearisation error over the horizon by a Lagrange remainder
        (Algorithm 1), propagates the state set through the linear model (eq. 5.70),
        tightens the walls, and one separating half-plane per obstacle and predicted step,
        by its extent (eq. 5.71) and solves the MPC quadratic program (eq. 4.5). An infeasible problem is a valid answer: 200 with
        `status: "infeasible"` and `controls`, `predicted` and `cost` null.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "#/components/schemas/PlanRequest"
            examples:
              readme:
                summary: The README's request (thesis Table 6.1, wall x <= 0.22 m)
                value:
                  state:
                    center: [0, 0, 1.2566370614359172]
                    generators: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
                  reference: [0.15, 2]
                  walls:
                    x_max: 0.22
                  config:
                    horizon: 4
                    error_bound: sound
              full:
                summary: Every config field set (the Table 6.1 values)
                value:
                  state:
                    center: [0, 0, 1.2566370614359172]
                    generators: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
                  reference: [0.15, 2]
                  walls:
                    x_min: null
                    x_max: 0.22
                    y_min: null
                    y_max: null
                  config:
                    step: 0.1
                    horizon: 4
                    operating_point:
                      state: [0, 0, 1.2566370614359172]
                      input: [0.05, 0]
                    input_limits:
                      dv_max: 1.0
                      dw_max: 0.7853981633974483
                    weights:
                      position: [10000, 10000]
                      terminal: [1000000, 1000000]
                      input: [1000, 1000]
                    error_bound: thesis
                    linearization: fixed
                    qp_solver: auto
              infeasible:
                summary: A point state already past the wall (200, status infeasible; the default error bound, tight)
                value:
                  state:
                    center: [0.3, 0, 1.2566370614359172]
                  reference: [0.15, 2]
                  walls:
                    x_max: 0.22
                  config:
                    horizon: 1
              warm_start:
                summary: The tight mode started from a previous plan's inputs
                value:
                  state:
                    center: [0, 0, 1.2566370614359172]
                    generators: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
                  reference: [0.15, 2]
                  walls:
                    x_max: 0.22
                  config:
                    horizon: 2
                    error_bound: tight
                  warm_start: [[1.05, 0.785], [1.05, 0.785]]
              obstacles:
                summary: A square obstacle in the way and the wall x <= 0.22 m (docs/api.md)
                value:
                  state:
                    center: [0, 0, 1.2566370614359172]
                    generators: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
                  reference: [0.15, 2]
                  walls:
                    x_max: 0.22
                  obstacles:
                    - kind: polygon
                      vertices: [[0.02, 0.25], [0.12, 0.25], [0.12, 0.35], [0.02, 0.35]]
              moving:
                summary: A disc moving across, 1.5 s into a run, and one target per step
                value:
                  state:
                    center: [0.05, 0.5, 1.4]
                    generators: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
                  reference: [[0.06, 0.6], [0.07, 0.7], [0.08, 0.8], [0.09, 0.9]]
                  obstacles:
                    - kind: disc
                      center: [-0.4, 0.8]
                      radius: 0.05
                      velocity: [0.2, 0]
                    - kind: half_plane
                      normal: [1, 0]
                      offset: 0.3
                  time: 1.5
                  config:
                    horizon: 4
      responses:
        "200":
          description: |
            The plan (also when the problem is infeasible); with `Accept: image/svg+xml`,
            its figure (the predicted tube X_{k+j} with the L_{k+j} boxes and the walls,
            as the thesis's Figs. 6.7 and 6.8).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/RequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/PlanResponse"
              examples:
                optimal:
                  summary: The README's request with horizon 1 (computed with `qp_solver` clarabel; the default `auto` runs `active_set` here, whose numbers agree to its tolerance)
                  value:
                    status: optimal
                    controls: [[1.0499999999941279, 0.11883644718547456]]
                    predicted:
                      - center: [0.0, 0.0, 1.2566370614359172]
                        generators: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
                      - center: [0.03241852936482075, 0.09987011483086553, 1.2685207061544648]
                        generators:
                          - [0.01, 0.0, 0.0]
                          - [0.0, 0.01, 0.0]
                          - [-0.00004755282581475769, 0.000015450849718747377, 0.01]
                          - [0.008790876656459763, 0.0, 0.0]
                          - [0.0, 0.0038710338625957603, 0.0]
                    model_error:
                      - center: [0.0, 0.0, 0.0]
                        generators: [[0.008790876656459763, 0.0, 0.0], [0.0, 0.0038710338625957603, 0.0], [0.0, 0.0, 0.0]]
                      - center: [0.0, 0.0, 0.0]
                        generators: [[0.01720595132613501, 0.0, 0.0], [0.0, 0.009183489750466869, 0.0], [0.0, 0.0, 0.0]]
                    tightening: [[0.01, 0.01], [0.018838429482274523, 0.013886484712314507]]
                    cost: 3665558.104850768
                    solver:
                      name: clarabel
                      iterations: 6
                      solve_time_us: 79.243
                    timing_us:
                      error_estimation: 6.288
                      solve: 109.523
                      total: 115.904
                    operating_point: [0.0, 0.0, 1.2566370614359172]
                    error_bound: sound
                    rule: direct
                    qp_solves: 1
                    trust_region: null
                    passive_safety: null
                infeasible:
                  summary: The infeasible request example (computed with `qp_solver` clarabel)
                  value:
                    status: infeasible
                    controls: null
                    predicted: null
                    model_error:
                      - center: [0.0, 0.0, 0.0]
                        generators: [[0.007760906154765651, 0.0, 0.0], [0.0, 0.0033204871464964695, 0.0], [0.0, 0.0, 0.0]]
                      - center: [0.0, 0.0, 0.0]
                        generators: [[0.016102664937102096, 0.0, 0.0], [0.0, 0.008410703334930368, 0.0], [0.0, 0.0, 0.0]]
                    tightening: [[0.0, 0.0], [0.007760906154765651, 0.0033204871464964695]]
                    cost: null
                    solver:
                      name: clarabel
                      iterations: 43
                      solve_time_us: 370.983
                    timing_us:
                      error_estimation: 93.126
                      solve: 1903.834
                      total: 2010.208
                    operating_point: [0.3, 0.0, 1.2566370614359172]
                    error_bound: tight
                    rule: none
                    qp_solves: 7
                    trust_region: null
                    passive_safety: null
            image/svg+xml:
              schema:
                type: string
                description: An SVG 1.1 document.
        "400":
          $ref: "#/components/responses/Malformed"
        "413":
          $ref: "#/components/responses/TooLarge"
        "422":
          $ref: "#/components/responses/Invalid"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Unavailable"
        "504":
          $ref: "#/components/responses/DeadlineExceeded"
  /v1/sessions:
    post:
      tags: [planning]
      operationId: runSession
      summary: A closed-loop simulation (Algorithm 2).
      description: |
        Runs K = round(duration / step) control steps of Algorithm 2: at each step k the
        planner plans from the state set X_k, the first input u_k is applied to the exact
        unicycle (eq. 4.1) under zero-order hold, and the next state set is the measurement
        set centred on the true state (`measurement.update: replace`, the thesis's
        Chapter 6 convention). Every request field is optional: the named `scenario`
        (default `"default"`) supplies the rest; `config` is overlaid field by field on the
        scenario's. An empty body is the same as `{}`.

        The whole reply is one JSON document (`application/json`, at most 8 MiB: a longer
        run gets 422 and must stream). With `Accept: application/x-ndjson` the reply
        streams instead: one `SessionStep` JSON object per line, as each step is made, then
        one `SessionSummary` line (`final_state` and `metrics`). An error after the stream
        started (the compute budget running out) ends it with a line `{"error": Problem}`;
        errors found before it starts (validation, overload) are ordinary problem
        responses. A client that goes away stops the run within one step.
      requestBody:
        required: false
        content:
          application/json:
            schema:
              $ref: "#/components/schemas/SessionRequest"
            examples:
              scenario:
                summary: A preset, shortened to one second
                value:
                  scenario: wall-0.15
                  duration: 1.0
              overrides:
                summary: The default scenario with a new reference, horizon and plans included
                value:
                  scenario: default
                  initial_state:
                    center: [0, 0, 1.2566370614359172]
                    generators: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
                  reference: [0.15, 2]
                  walls:
                    x_max: 0.22
                  config:
                    horizon: 6
                    error_bound: sound
                  duration: 0.5
                  measurement:
                    generators: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
                    update: replace
                  include_plans: true
              path:
                summary: Waypoints around a still polygon, past a moving disc
                value:
                  scenario: no-wall
                  duration: 1.5
                  path:
                    waypoints: [[0.1, 0.5], [0.0, 1.0], [0.05, 1.5]]
                    switch_radius: 0.1
                  obstacles:
                    - kind: polygon
                      vertices: [[0.15, 0.7], [0.3, 0.7], [0.3, 0.9], [0.15, 0.9]]
                    - kind: disc
                      center: [-0.5, 1.2]
                      radius: 0.05
                      velocity: [0.1, 0]
              path_speed:
                summary: The path-speed preset's waypoints followed at 0.3 m/s
                value:
                  scenario: path-speed
                  duration: 1.0
                  path:
                    waypoints: [[0.3, 0.6], [0.0, 1.2], [0.3, 1.8]]
                    switch_radius: 0.1
                    speed: 0.3
      responses:
        "200":
          description: |
            The run: the whole result as one JSON document, or (with
            `Accept: application/x-ndjson`) one JSON object per line: a `SessionStep` per
            step, then a `SessionSummary`, or a `SessionStreamError` if the run failed
            after the stream started; or (with `Accept: image/svg+xml`) the run's figure
            (X_k in the plane, x, y and θ against time, the model's inputs against time -
            v and ω for the unicycle, v_x, v_y, ω for omni, a, α for unicycle_dynamic - as
            the thesis's Figs. 6.1-6.3; with `intersect` also the vehicle's true states, with
            a `failure` its step marked).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/RequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SessionResponse"
              examples:
                short:
                  summary: "`{\"duration\": 0.2}` (two steps of the default scenario; computed with `qp_solver` clarabel)"
                  value:
                    steps:
                      - k: 0
                        time: 0.0
                        state:
                          center: [0.0, 0.0, 1.2566370614359172]
                          generators: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
                        control: [1.05, 0.7853981633805621]
                        status: optimal
                        applied: plan
                        certified: true
                        certificate: plan
                        target: [0.15, 2.0]
                        clearance: 0.18047524252747524
                      - k: 1
                        time: 0.1
                        state:
                          center: [0.028493922383151238, 0.101031827858784, 1.3351768777739734]
                          generators: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
                        control: [1.05, 0.7853981620921893]
                        status: optimal
                        applied: plan
                        certified: true
                        certificate: plan
                        target: [0.15, 2.0]
                        clearance: 0.15999602325128404
                    final_state:
                      center: [0.048973141666252995, 0.20398781569260177, 1.4137166939831924]
                      generators: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
                    metrics:
                      min_position_error: 1.7988513535824517
                      min_error_step: 2
                      steps: 2
                      violations: 0
                      min_clearance: 0.15999602325128404
                      infeasible_steps: 0
                      uncertified_steps: 0
                      elapsed_ms: 7.66
                      mean_width: [0.02, 0.02, 0.02]
                      estimate_misses: 0
                      estimate_resets: 0
                      qp_solves: 8
                      qp_solves_by_solver: {clarabel: 8, active_set: 0, riccati: 0}
                      qp_fallbacks: 0
                    passive_safety: null
            application/x-ndjson:
              schema:
                $ref: "#/components/schemas/SessionStreamLine"
              example: |
                {"k":0,"time":0.0,"state":{"center":[0.0,0.0,1.2566370614359172],"generators":[[0.01,0.0,0.0],[0.0,0.01,0.0],[0.0,0.0,0.01]]},"control":[1.05,0.7853981633805621],"status":"optimal","applied":"plan","certified":true,"certificate":"plan","target":[0.15,2.0],"clearance":0.18047524252747524}
                {"k":1,"time":0.1,"state":{"center":[0.028493922383151238,0.101031827858784,1.3351768777739734],"generators":[[0.01,0.0,0.0],[0.0,0.01,0.0],[0.0,0.0,0.01]]},"control":[1.05,0.7853981620921893],"status":"optimal","applied":"plan","certified":true,"certificate":"plan","target":[0.15,2.0],"clearance":0.15999602325128404}
                {"final_state":{"center":[0.048973141666252995,0.20398781569260177,1.4137166939831924],"generators":[[0.01,0.0,0.0],[0.0,0.01,0.0],[0.0,0.0,0.01]]},"metrics":{"min_position_error":1.7988513535824517,"min_error_step":2,"steps":2,"violations":0,"min_clearance":0.15999602325128404,"infeasible_steps":0,"uncertified_steps":0,"elapsed_ms":7.65497,"mean_width":[0.02,0.02,0.02],"estimate_misses":0,"estimate_resets":0,"qp_solves":8,"qp_solves_by_solver":{"clarabel":8,"active_set":0,"riccati":0},"qp_fallbacks":0},"passive_safety":null}
            image/svg+xml:
              schema:
                type: string
                description: An SVG 1.1 document.
        "400":
          $ref: "#/components/responses/Malformed"
        "413":
          $ref: "#/components/responses/TooLarge"
        "422":
          description: |
            A value breaks a limit, the scenario is unknown, round(duration / step) is not in
            1..10 000, or the whole-JSON reply would exceed 8 MiB (pointer `/duration`, or
            `/include_plans` when plans are included: stream it with
            `Accept: application/x-ndjson`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Unavailable"
        "504":
          $ref: "#/components/responses/DeadlineExceeded"
  /v1/propagate:
    post:
      tags: [sets]
      operationId: propagate
      summary: One step of the §5.2 CCG set propagation algorithm.
      description: |
        Propagates a position set Z (a constrained convex generator, thesis eq. 5.11) one
        step h of the unicycle with the heading anywhere in [θ_n − d, θ_n + d] and the speed
        v: the circle segment S of eqs. 5.20-5.28 holds the displacements (from the exact
        unicycle under constant input, or from the second-order model of eq. 5.19 with
        `model: thesis`), L of eq. 5.30 bounds the model's error (rounding only for
        `exact`), and the propagated set is T = S ⊕ Z ⊕ L (eq. 5.29), again a CCG.

        With a known input `[v, ω]` the reply has one set. With
        `{"speed": v, "angular_velocity": [ω_min, ω_max], "samples": n}` it has one set per
        sampled ω (n evenly spaced values, both ends included, as the thesis's Figure 5.5
        propagates them) and an `envelope`, one set that contains the positions reached
        with every ω in the interval. Each set comes with its bounding box and the outer
        polygon from its support function in `directions` evenly spaced directions (one
        conic solve each).

        Rules the server enforces beyond the schema (422): the block sizes add up to the
        number of generators; each constraint row has one entry per generator and
        `constraints.vector` one entry per row; ω_min ≤ ω_max; directions × sets is at most
        8192 support evaluations (512 when the position set has constraints: each is then
        a conic solve), where sets is 1 for `[v, ω]` and samples + 1 (the samples
        and the envelope) for an interval; and the position set is not empty (its
        constraints have a solution).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "#/components/schemas/PropagateRequest"
            examples:
              fig5_4:
                summary: Thesis Figure 5.4 (a disc of radius 0.05 m, known input; examples/requests/propagate_fig5_4.json)
                value:
                  position_set:
                    center: [0, 0]
                    generators: [[0.05, 0], [0, 0.05]]
                    blocks: [{norm: "2", size: 2}]
                  heading:
                    nominal: 0.6283185307179586
                    deviation: 0.3141592653589793
                  input: [1.0, 0.7853981633974483]
                  step: 0.5
                  model: exact
                  directions: 256
              fig5_5:
                summary: One step of thesis Figure 5.5 (ω uncertain in [-π/8, π/8], three samples and the envelope; examples/requests/propagate_fig5_5.json)
                value:
                  position_set:
                    center: [0, 0]
                    generators: [[0.05, 0], [0, 0.05]]
                    blocks: [{norm: "2", size: 2}]
                  heading:
                    nominal: 0.6283185307179586
                    deviation: 0.3141592653589793
                  input:
                    speed: 1.0
                    angular_velocity: [-0.39269908169872414, 0.39269908169872414]
                    samples: 3
                  step: 0.05
                  directions: 64
              constrained_thesis:
                summary: A constrained zonotope (one ℓ_∞ block, A ξ = b) through the second-order model (5.19)
                value:
                  position_set:
                    center: [0, 0]
                    generators: [[0.05, 0], [0, 0.05], [0.05, 0.05]]
                    constraints:
                      matrix: [[1, 1, -1]]
                      vector: [0]
                  heading:
                    nominal: 0
                    deviation: 0.1
                  input: [0.5, 0]
                  step: 0.2
                  model: thesis
                  directions: 16
      responses:
        "200":
          description: |
            The propagated sets; with `Accept: image/svg+xml`, their figure (Z, the sets T
            and the envelope in the plane, with exact end positions sampled from the
            unicycle, as the thesis's Fig. 5.4).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/RequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/PropagateResponse"
              examples:
                fig5_4:
                  summary: The fig5_4 request with `directions` 8
                  value:
                    sets:
                      - angular_velocity: 0.7853981633974483
                        set:
                          center: [0.0, 0.0]
                          generators: [[0.4967934255721029, 0.0], [0.0, 0.4967934255721029], [0.0, 0.0], [0.05, 0.0], [0.0, 0.05], [1.496793425572103e-12, 0.0], [0.0, 1.496793425572103e-12]]
                          constraints:
                            matrix: [[0.6788007455329418, 0.7343225094356856, -0.024471741852423214, 0.0, 0.0, 0.0, 0.0]]
                            vector: [0.9755282581475767]
                          blocks: [{norm: "2", size: 2}, {norm: "inf", size: 1}, {norm: "2", size: 2}, {norm: "2", size: 2}]
                        bounding_box:
                          min: [0.15798740080745638, 0.192743816116964]
                          max: [0.48345028317092115, 0.501159561056733]
                        polygon: [[0.15883904642386273, 0.42850185705182015], [0.41471856090465664, 0.19196926685565574], [0.45610798423356985, 0.1935954617272345], [0.48422483242914466, 0.22401209674166186], [0.48124863682862634, 0.29976133305545893], [0.2610789360225761, 0.5032841110318041], [0.18532969974253444, 0.5003079154326121], [0.15721285155065548, 0.4698912804221828]]
                        heading:
                          nominal: 1.0210176124166828
                          deviation: 0.3141592653589793
                    envelope: null
                    model: exact
                    timing_us:
                      build: 72.39
                      polygon: 33363.947
                      total: 33437.416
            image/svg+xml:
              schema:
                type: string
                description: An SVG 1.1 document.
        "400":
          $ref: "#/components/responses/Malformed"
        "413":
          $ref: "#/components/responses/TooLarge"
        "422":
          description: |
            A value breaks a limit or one of the rules above (problem type
            `urn:zonoplan:problem:invalid-request`); `errors` lists every offending field,
            e.g. `/position_set/blocks` when the block sizes do not add up, `/directions`
            when directions × sets is over 8192, `/position_set` when the set is empty.
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
              example:
                type: "urn:zonoplan:problem:invalid-request"
                title: Invalid request
                status: 422
                detail: "/position_set/blocks: block sizes must add up to the 2 generators, got 3; /input/samples: must be between 2 and 16 (both ends are sampled), got 40"
                errors:
                  - pointer: /position_set/blocks
                    detail: "block sizes must add up to the 2 generators, got 3"
                  - pointer: /input/samples
                    detail: "must be between 2 and 16 (both ends are sampled), got 40"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Unavailable"
        "504":
          $ref: "#/components/responses/DeadlineExceeded"
  /v1/verify:
    post:
      tags: [planning]
      operationId: verify
      summary: One plan, checked by Monte-Carlo sampling of the model's exact flow.
      description: |
        Plans exactly as POST /v1/plan does for the same plan fields, then drives sampled
        states through the exact unicycle (eq. 4.1) under zero-order hold and counts how
        many stay in the sets that claim to contain them. Two kinds of trajectories,
        `samples` of each, all from one random stream seeded with `seed` (the same request
        gives the same report):

        - *planned*: x_0 ∈ X_k driven by the plan's inputs u_{k+j}, checked against the
          predicted sets X_{k+j} of eq. 5.70, j = 0..N (absent when the plan is not optimal);
        - *tube*: x_0 ∈ X_k driven by inputs u* + du_j with du_j ∈ U (eq. 5.64) drawn afresh
          at every step, checked against the all-input tube of eqs. 5.65-5.66, whose model
          error is Algorithm 1's bound over all of U in the plan's mode (`sound` for a
          `tight` plan, whose L covers only its own input boxes).

        Starts are vertices of X_k first, then uniform; membership is the exact half-space
        test of each set, and an excursion is the exact distance (m) of a sample's position
        from the set's (x, y) projection. With `error_bound: sound` every sample stays
        inside; the `thesis` reading of Algorithm 1 (docs/error-bounds.md) is not a valid
        bound, and this check shows it.

        Between the samples, every trajectory is also checked against the walls and
        obstacles at `instants` instants per step (default 20) by the exact flow, so
        `wall_crossings` counts crossings in continuous time (a jump through a thin
        obstacle included).

        The work is bounded (422 at `/samples` otherwise): samples × (the half-spaces of the
        sets checked, summed over both kinds, plus (instants − 1) N per kind) is at most 1e9; ask for fewer samples, a
        shorter horizon or fewer generators. The walls rule of POST /v1/plan applies.

        The `omni` and `unicycle_dynamic` models (docs/motion-models.md, "Verify") are checked
        the same way through their own exact flow: the all-input tube is the model linearised
        along u* with the `sound` remainder over all of U, and membership is proved by each
        sample's coefficients in the set's generators (the exact LP decides where that proof
        fails, at most 2 000 samples a request). `passive: true` runs all four failures
        (`brake` included) over N·h; at most 2 000 000 of the dynamic unicycle's flows, 20 000 000 of omni's (422 at `/passive`).
        `unicycle_dynamic`'s default is 2 000 samples (its flow costs ten times more).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "#/components/schemas/VerifyRequest"
            examples:
              thesis:
                summary: The default state under the thesis's error bound (examples/requests/verify_default.json)
                value:
                  state:
                    center: [0, 0, 1.2566370614359172]
                    generators: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
                  reference: [0.15, 2]
                  walls:
                    x_max: 0.22
                  config:
                    error_bound: thesis
                  samples: 10000
                  seed: 1
              sound:
                summary: The same plan with the sound error bound (every sample stays inside)
                value:
                  state:
                    center: [0, 0, 1.2566370614359172]
                    generators: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
                  reference: [0.15, 2]
                  walls:
                    x_max: 0.22
                  config:
                    horizon: 4
                    error_bound: sound
                  samples: 2000
                  seed: 7
      responses:
        "200":
          description: The plan and its check (also when the plan is infeasible; then only the tube is checked).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/RequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/VerifyResponse"
              examples:
                thesis:
                  summary: The thesis example with horizon 1 and 1000 samples (computed with `qp_solver` clarabel)
                  value:
                    plan:
                      status: optimal
                      controls: [[1.0499999999940706, 0.11883644723194338]]
                      predicted:
                        - center: [0.0, 0.0, 1.2566370614359172]
                          generators: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
                        - center: [0.03087344439293319, 0.09511483224938788, 1.2685207061591115]
                          generators:
                            - [0.01, 0.0, 0.0]
                            - [0.0, 0.01, 0.0]
                            - [-0.00004755282581475769, 0.000015450849718747377, 0.01]
                            - [0.0009556916420583272, 0.0, 0.0]
                            - [0.0, 0.00032328244571984405, 0.0]
                      model_error:
                        - center: [0.0, 0.0, 0.0]
                          generators: [[0.0009556916420583272, 0.0, 0.0], [0.0, 0.00032328244571984405, 0.0], [0.0, 0.0, 0.0]]
                        - center: [0.0, 0.0, 0.0]
                          generators: [[0.008783196035784778, 0.0, 0.0], [0.0, 0.003851932313566144, 0.0], [0.0, 0.0, 0.0]]
                      tightening: [[0.01, 0.01], [0.011003244467873085, 0.010338733295438591]]
                      cost: 3684017.7606682605
                      solver:
                        name: clarabel
                        iterations: 6
                        solve_time_us: 241.218
                      timing_us:
                        error_estimation: 39.009
                        solve: 537.068
                        total: 580.635
                      operating_point: [0.0, 0.0, 1.2566370614359172]
                      error_bound: thesis
                      rule: direct
                      qp_solves: 1
                      trust_region: null
                      passive_safety: null
                    samples: 1000
                    seed: 1
                    instants: 20
                    tube_error_bound: thesis
                    per_step:
                      - j: 0
                        inside_planned: 1.0
                        inside_tube: 1.0
                        worst_excursion: 0.0
                        excursion_planned: 0.0
                        excursion_tube: 0.0
                      - j: 1
                        inside_planned: 0.771
                        inside_tube: 0.794
                        worst_excursion: 0.006219963509756368
                        excursion_planned: 0.004911327914055505
                        excursion_tube: 0.006219963509756368
                    wall_crossings: 0
                    wall_crossings_planned: 0
                    wall_crossings_tube: 0
                    passive: null
        "400":
          $ref: "#/components/responses/Malformed"
        "413":
          $ref: "#/components/responses/TooLarge"
        "422":
          description: |
            A value breaks a limit (as for POST /v1/plan, and `samples` in 1..100 000), or
            the check would do more than 1e9 half-space evaluations (pointer `/samples`).
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
              example:
                type: "urn:zonoplan:problem:invalid-request"
                title: Invalid request
                status: 422
                detail: "/samples: the check would evaluate 5514400000 half-spaces, more than the limit 1000000000: ask for fewer samples, a shorter horizon or fewer generators"
                errors:
                  - pointer: /samples
                    detail: "the check would evaluate 5514400000 half-spaces, more than the limit 1000000000: ask for fewer samples, a shorter horizon or fewer generators"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Unavailable"
        "504":
          $ref: "#/components/responses/DeadlineExceeded"
  /v1/scenarios:
    get:
      tags: [scenarios]
      operationId: listScenarios
      summary: The 16 thesis presets, in file order, with their full parameters.
      responses:
        "200":
          description: All presets.
          content:
            application/json:
              schema:
                type: object
                required: [scenarios]
                properties:
                  scenarios:
                    type: array
                    minItems: 1
                    items:
                      $ref: "#/components/schemas/Scenario"
  /v1/scenarios/{name}:
    get:
      tags: [scenarios]
      operationId: getScenario
      summary: One preset by name.
      parameters:
        - name: name
          in: path
          required: true
          description: The preset's name (any other name gets 404).
          schema:
            $ref: "#/components/schemas/ScenarioName"
          example: wall-0.15
      responses:
        "200":
          description: The preset.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Scenario"
        "404":
          $ref: "#/components/responses/NotFound"
  /healthz:
    get:
      tags: [operations]
      operationId: healthz
      summary: Liveness (the process serves HTTP).
      responses:
        "200":
          description: Alive.
          content:
            application/json:
              schema:
                type: object
                required: [status]
                properties:
                  status:
                    const: ok
  /readyz:
    get:
      tags: [operations]
      operationId: readyz
      summary: Readiness (503 once shutdown has begun, while in-flight work drains).
      responses:
        "200":
          description: Ready for traffic.
          content:
            application/json:
              schema:
                type: object
                required: [status]
                properties:
                  status:
                    const: ready
        "503":
          description: Shutting down (problem type `urn:zonoplan:problem:shutting-down`).
          headers:
            Retry-After:
              $ref: "#/components/headers/RetryAfter"
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
  /metrics:
    get:
      tags: [operations]
      operationId: metrics
      summary: Prometheus metrics (text exposition format 0.0.4).
      responses:
        "200":
          description: Request counts and latencies by route, in-flight and shed requests, QP iterations and statuses, QPs by solver (`zonoplan_qp_solves_total{solver}`) and active-set fallbacks to Clarabel (`zonoplan_qp_fallbacks_total`), session steps, process metrics.
          content:
            text/plain:
              schema:
                type: string
  /openapi.yaml:
    get:
      tags: [operations]
      operationId: openapi
      summary: This document, as served by the binary.
      responses:
        "200":
          description: The OpenAPI document.
          content:
            application/yaml:
              schema:
                type: object
                required: [openapi, info, paths]
  /:
    get:
      tags: [console]
      operationId: console
      summary: The browser console (HTML), compiled into the binary.
      description: |
        A single page that runs sessions over this API and draws them (docs/console.md). It
        loads only the files under `/console/` and contacts only this origin; the headers
        below come with it and with every console file.
      responses:
        "200":
          description: The console's page.
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/ConsoleCsp"
            X-Content-Type-Options:
              $ref: "#/components/headers/NoSniff"
            Referrer-Policy:
              $ref: "#/components/headers/NoReferrer"
            X-Frame-Options:
              $ref: "#/components/headers/FrameDeny"
            Cache-Control:
              $ref: "#/components/headers/NoCache"
          content:
            text/html:
              schema:
                type: string
  /console/{asset}:
    get:
      tags: [console]
      operationId: consoleAsset
      summary: One of the console's style sheet and JavaScript modules.
      parameters:
        - name: asset
          in: path
          required: true
          description: The file's name (any other name gets 404).
          schema:
            type: string
            enum: [console.js, console.css, api.js, geometry.js, view.js, world.js, run.js]
          example: console.js
      responses:
        "200":
          description: The file (`text/javascript` for a module, `text/css` for the style sheet).
          headers:
            Content-Security-Policy:
              $ref: "#/components/headers/ConsoleCsp"
            X-Content-Type-Options:
              $ref: "#/components/headers/NoSniff"
            Referrer-Policy:
              $ref: "#/components/headers/NoReferrer"
            X-Frame-Options:
              $ref: "#/components/headers/FrameDeny"
            Cache-Control:
              $ref: "#/components/headers/NoCache"
          content:
            text/javascript:
              schema:
                type: string
            text/css:
              schema:
                type: string
        "404":
          $ref: "#/components/responses/NotFound"
components:
  headers:
    ConsoleCsp:
      description: "Same origin only, no inline script or style: `default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'`."
      required: true
      schema:
        type: string
    NoSniff:
      description: "`nosniff`: the browser keeps to the content type."
      required: true
      schema:
        type: string
        const: nosniff
    NoReferrer:
      description: "`no-referrer`."
      required: true
      schema:
        type: string
        const: no-referrer
    FrameDeny:
      description: "`DENY`: the console is never framed."
      required: true
      schema:
        type: string
        const: DENY
    NoCache:
      description: "`no-cache`: the files change with the binary, so a browser revalidates them."
      required: true
      schema:
        type: string
        const: no-cache
    RequestId:
      description: |
        The request's ID: the caller's `X-Request-Id` when it was 1 to 128 visible ASCII
        characters (0x21 to 0x7E), else one the server made (32 hex digits). Every reply
        carries it, and every log line the request caused; a problem+json body repeats it
        as `request_id`.
      required: true
      schema:
        type: string
        pattern: "^[!-~]{1,128}$"
    RetryAfter:
      description: Seconds to wait before retrying.
      required: true
      schema:
        type: integer
        minimum: 0
  responses:
    Malformed:
      description: |
        The body is not valid JSON for the endpoint: a syntax error, a wrong type, a missing
        required field or an unknown field (problem type
        `urn:zonoplan:problem:malformed-request`; `errors` names the field, `""` for the
        whole body).
      headers:
        X-Request-Id:
          $ref: "#/components/headers/RequestId"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
          example:
            type: "urn:zonoplan:problem:malformed-request"
            title: Malformed request body
            status: 400
            detail: "unknown field `bogus`, expected one of `state`, `reference`, `walls`, `config` at line 1 column 71"
            errors:
              - pointer: /bogus
                detail: "unknown field `bogus`, expected one of `state`, `reference`, `walls`, `config` at line 1 column 71"
    TooLarge:
      description: The body is over 1 MiB (1 048 576 bytes) (problem type `urn:zonoplan:problem:too-large`).
      headers:
        X-Request-Id:
          $ref: "#/components/headers/RequestId"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    Invalid:
      description: |
        Well-formed JSON whose values break the limits (problem type
        `urn:zonoplan:problem:invalid-request`); `errors` lists every offending field.
      headers:
        X-Request-Id:
          $ref: "#/components/headers/RequestId"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
          example:
            type: "urn:zonoplan:problem:invalid-request"
            title: Invalid request
            status: 422
            detail: "/state/center/2: must be between -1000 and 1000, got 10000; /walls/x_min: must be below x_max; /config/horizon: must be between 1 and 64, got 0"
            errors:
              - pointer: /state/center/2
                detail: "must be between -1000 and 1000, got 10000"
              - pointer: /walls/x_min
                detail: must be below x_max
              - pointer: /config/horizon
                detail: "must be between 1 and 64, got 0"
    NotFound:
      description: No such resource (problem type `urn:zonoplan:problem:not-found`). Unrouted paths get the same 404.
      headers:
        X-Request-Id:
          $ref: "#/components/headers/RequestId"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    Unavailable:
      description: |
        The server is at its concurrency limit and shed the request at once (problem type
        `urn:zonoplan:problem:overloaded`), or it is shutting down
        (`urn:zonoplan:problem:shutting-down`). Retry after `Retry-After` seconds.
      headers:
        X-Request-Id:
          $ref: "#/components/headers/RequestId"
        Retry-After:
          $ref: "#/components/headers/RetryAfter"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    DeadlineExceeded:
      description: |
        The compute budget (default 30 s, `--budget-ms`) ran out before the work finished
        (problem type `urn:zonoplan:problem:deadline-exceeded`).
      headers:
        X-Request-Id:
          $ref: "#/components/headers/RequestId"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    Internal:
      description: |
        Something that must not happen (a non-finite result, a panic); no internals are
        sent (problem type `urn:zonoplan:problem:internal`).
      headers:
        X-Request-Id:
          $ref: "#/components/headers/RequestId"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
  schemas:
    Problem:
      description: RFC 9457 problem details. Every error of the REST API has this body.
      type: object
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          description: "`urn:zonoplan:problem:` followed by one of malformed-request, invalid-request, not-found, method-not-allowed, too-large, overloaded, shutting-down, deadline-exceeded, internal."
          pattern: "^urn:zonoplan:problem:[a-z-]+$"
        title:
          type: string
        status:
          type: integer
          minimum: 400
          maximum: 599
          description: The HTTP status code.
        detail:
          type: string
        errors:
          type: array
          description: Each offending field (absent when no field is to blame).
          items:
            $ref: "#/components/schemas/ProblemField"
        request_id:
          type: string
          pattern: "^[!-~]{1,128}$"
          description: The request's ID, as in the `X-Request-Id` response header (the caller's when valid, else made by the server). Present in every problem+json reply; absent in a `SessionStreamError` line of a stream, whose reply header carries it.
    ProblemField:
      type: object
      required: [pointer, detail]
      properties:
        pointer:
          type: string
          description: JSON pointer (RFC 6901) into the request body; `""` is the whole body.
        detail:
          type: string
    Coordinate:
      description: A position coordinate (m).
      type: number
      minimum: -1000000
      maximum: 1000000
    Heading:
      description: A heading θ (rad).
      type: number
      minimum: -1000
      maximum: 1000
    State3:
      description: A state [x (m), y (m), θ (rad)].
      type: array
      prefixItems:
        - $ref: "#/components/schemas/Coordinate"
        - $ref: "#/components/schemas/Coordinate"
        - $ref: "#/components/schemas/Heading"
      items: false
      minItems: 3
      maxItems: 3
    ReplyState3:
      description: |
        A state of a reply [x (m), y (m), θ (rad)]: finite numbers, not held to the bounds of
        a request's `State3`. Over a session the heading accumulates the vehicle's rotation
        and a measurement adds its noise, so |θ_k| ≤ |θ_0| + k·h·max|ω| + (the measurement's
        heading half-width, Σ|G_θ|): a valid request (|θ_0| ≤ 1000, generators ≤ 1000 each)
        can be answered with headings beyond ±1000 rad; likewise |x|, |y| can pass 1e6 m.
        Five entries [x, y, θ, v, ω] for `unicycle_dynamic`.
      type: array
      items:
        type: number
      minItems: 3
      maxItems: 5
    Position2:
      description: A position [x (m), y (m)].
      type: array
      items:
        $ref: "#/components/schemas/Coordinate"
      minItems: 2
      maxItems: 2
    Generator3:
      description: One generator (a column of G) [x (m), y (m), θ (rad)].
      type: array
      items:
        type: number
        minimum: -1000
        maximum: 1000
      minItems: 3
      maxItems: 3
    Generators3:
      description: The generator vectors (columns of G); an empty list is a point.
      type: array
      maxItems: 64
      items:
        $ref: "#/components/schemas/Generator3"
    Zonotope3:
      description: |
        A state set, the zonotope Z = {G ξ + c : ||ξ||_∞ ≤ 1} of thesis eq. 5.1 in state
        space [x (m), y (m), θ (rad)]: `center` is c, `generators` the columns of G.
      type: object
      additionalProperties: false
      required: [center]
      properties:
        center:
          $ref: "#/components/schemas/State3"
        generators:
          $ref: "#/components/schemas/Generators3"
          default: []
    State5:
      description: A state of `unicycle_dynamic` [x (m), y (m), θ (rad), v (m/s), ω (rad/s)].
      type: array
      prefixItems:
        - $ref: "#/components/schemas/Coordinate"
        - $ref: "#/components/schemas/Coordinate"
        - $ref: "#/components/schemas/Heading"
        - type: number
          minimum: -1000000
          maximum: 1000000
        - type: number
          minimum: -1000000
          maximum: 1000000
      items: false
      minItems: 5
      maxItems: 5
    Generator5:
      description: One generator of a `unicycle_dynamic` state set [x (m), y (m), θ (rad), v (m/s), ω (rad/s)].
      type: array
      items:
        type: number
        minimum: -1000
        maximum: 1000
      minItems: 5
      maxItems: 5
    Generators5:
      description: The generator vectors of a `unicycle_dynamic` state set; an empty list is a point.
      type: array
      maxItems: 64
      items:
        $ref: "#/components/schemas/Generator5"
    Zonotope5:
      description: |
        A state set of `config.model` `unicycle_dynamic` (docs/motion-models.md): the
        zonotope of thesis eq. 5.1 in [x, y, θ, v, ω].
      type: object
      additionalProperties: false
      required: [center]
      properties:
        center:
          $ref: "#/components/schemas/State5"
        generators:
          $ref: "#/components/schemas/Generators5"
          default: []
    StateSet:
      description: |
        The state set: three states [x, y, θ] for `unicycle`, `ackermann` and `omni`, five
        [x, y, θ, v, ω] for `unicycle_dynamic` (docs/motion-models.md); the dimension must be
        the model's (422 naming `center` otherwise).
      anyOf:
        - $ref: "#/components/schemas/Zonotope3"
        - $ref: "#/components/schemas/Zonotope5"
    Wall:
      description: |
        One wall coordinate (m). `null` (or absent) is no wall; so is any value of
        magnitude ≥ 1e20 (the thesis writes 1e99). Otherwise at most 1e6 in magnitude.
      anyOf:
        - type: "null"
        - type: number
          minimum: -1000000
          maximum: 1000000
        - type: number
          minimum: 1.0e+20
        - type: number
          maximum: -1.0e+20
    Walls:
      description: |
        Walls o ≤ p ≤ q on the position p = C x (thesis eq. 4.4). x_min < x_max and
        y_min < y_max when both are walls (checked by the server: 422).
      type: object
      additionalProperties: false
      properties:
        x_min:
          $ref: "#/components/schemas/Wall"
        x_max:
          $ref: "#/components/schemas/Wall"
        y_min:
          $ref: "#/components/schemas/Wall"
        y_max:
          $ref: "#/components/schemas/Wall"
    Velocity2:
      description: A constant velocity [vx, vy] (m/s), each component at most 100 in magnitude.
      type: array
      items:
        type: number
        minimum: -100
        maximum: 100
      minItems: 2
      maxItems: 2
    HalfPlaneObstacle:
      description: |
        The region normal · p > offset; its free side is normal · p ≤ offset. The normal need
        not be a unit vector (the server normalises it, offset with it) but must not be zero
        (422). A half-plane cannot move: it has no `velocity`.
      type: object
      additionalProperties: false
      required: [kind, normal, offset]
      properties:
        kind:
          type: string
          enum: [half_plane]
        normal:
          description: The outward normal [n_x, n_y], pointing into the obstacle.
          $ref: "#/components/schemas/Position2"
        offset:
          description: The offset (m) of the boundary line normal · p = offset.
          $ref: "#/components/schemas/Coordinate"
    PolygonObstacle:
      description: |
        A convex polygon, its vertices in either orientation. The server rejects (422) a
        polygon with repeated consecutive vertices, three collinear vertices in a row, a
        reflex corner or a self-intersecting boundary.
      type: object
      additionalProperties: false
      required: [kind, vertices]
      properties:
        kind:
          type: string
          enum: [polygon]
        vertices:
          description: 3 to 64 vertices [x, y] (m), in order around the polygon.
          type: array
          minItems: 3
          maxItems: 64
          items:
            $ref: "#/components/schemas/Position2"
        velocity:
          description: Moves the polygon by velocity · t at time t (default still).
          oneOf:
            - $ref: "#/components/schemas/Velocity2"
            - type: "null"
    DiscObstacle:
      description: A closed disc.
      type: object
      additionalProperties: false
      required: [kind, center, radius]
      properties:
        kind:
          type: string
          enum: [disc]
        center:
          description: The centre [x, y] (m) at time 0.
          $ref: "#/components/schemas/Position2"
        radius:
          description: m, positive.
          type: number
          exclusiveMinimum: 0
          maximum: 1000000
        velocity:
          description: Moves the disc by velocity · t at time t (default still).
          oneOf:
            - $ref: "#/components/schemas/Velocity2"
            - type: "null"
    Obstacle:
      description: |
        A region the predicted position sets must never touch (docs/api.md, "Obstacles, time
        and paths"), its shape picked by `kind`. For every predicted step the MPC keeps the
        whole set X_{k+j} on the free side of one separating half-plane per obstacle, with
        the same tightening (5.71) as the walls. A request whose start set already touches
        an obstacle (at the start time) gets 422 naming `/obstacles/i`.
      oneOf:
        - $ref: "#/components/schemas/HalfPlaneObstacle"
        - $ref: "#/components/schemas/PolygonObstacle"
        - $ref: "#/components/schemas/DiscObstacle"
      discriminator:
        propertyName: kind
        mapping:
          half_plane: "#/components/schemas/HalfPlaneObstacle"
          polygon: "#/components/schemas/PolygonObstacle"
          disc: "#/components/schemas/DiscObstacle"
    Obstacles:
      description: Up to 64 obstacles, besides the walls (default none).
      oneOf:
        - type: array
          maxItems: 64
          items:
            $ref: "#/components/schemas/Obstacle"
        - type: "null"
    StartTime:
      description: |
        The time t (s) of the request's state set, in [0, 1e6] (default 0): predicted step j
        is at t + j h, and a moving obstacle is shifted by velocity · (t + j h) there.
      type: [number, "null"]
      minimum: 0
      maximum: 1000000
      default: 0
    Reference:
      description: |
        The target: one position p_ref [x, y] (m) for every predicted step, or a list of
        exactly N positions [[x, y], ...], the j-th (from 1) the target of predicted step j
        and the last the terminal one (a list of another length is a 422).
      oneOf:
        - $ref: "#/components/schemas/Position2"
        - type: array
          minItems: 1
          maxItems: 64
          items:
            $ref: "#/components/schemas/Position2"
    Path:
      description: |
        Waypoints a session follows instead of one `reference`: each step aims at the first
        waypoint that the state set's centre has not yet come within `switch_radius` of, in
        order; the last waypoint is the goal (and what e_p is measured to).
      type: object
      additionalProperties: false
      required: [waypoints]
      properties:
        waypoints:
          description: 1 to 1024 positions [x, y] (m).
          type: array
          minItems: 1
          maxItems: 1024
          items:
            $ref: "#/components/schemas/Position2"
        switch_radius:
          description: m, positive (default 0.05).
          type: [number, "null"]
          exclusiveMinimum: 0
          maximum: 1000000
          default: 0.05
        speed:
          description: |
            m/s, in (0, 100]. Predicted step j of step k aims at the point of the polyline
            (from the centre of X_0 through the waypoints) reached at t_{k+j} = (k + j) h at
            this speed, in arc length, but no farther than s_k + j h v_max (s_k the vehicle's
            progress, v_max = v* + dv_max) and no farther than the end (docs/api.md, "Paths at
            a speed"). Absent (or null): waypoint by waypoint, as described above.
          type: [number, "null"]
          exclusiveMinimum: 0
          maximum: 100
    OperatingPoint:
      description: (x*, u*), the linearisation point of thesis eq. 5.35.
      type: object
      additionalProperties: false
      properties:
        state:
          description: |
            x* [x (m), y (m), θ (rad)], used only with `linearization: fixed` (default: the
            request's state centre for a plan, the initial state centre for a session).
          oneOf:
            - $ref: "#/components/schemas/State3"
            - type: "null"
        input:
          description: u* [v (m/s), ω (rad/s)], each at most 100 in magnitude (default [0.05, 0]); the model's inputs for `omni` (3) and `unicycle_dynamic` (default 0).
          oneOf:
            - type: array
              items:
                type: number
                minimum: -100
                maximum: 100
              minItems: 2
              maxItems: 3
            - type: "null"
    InputLimits:
      description: |
        The input set U of thesis eq. 5.64 on du = u - u*: dv in [0, dv_max] (m/s),
        dω in [-dw_max, dw_max] (rad/s).
      type: object
      additionalProperties: false
      properties:
        dv_max:
          description: m/s (default 1.0).
          type: [number, "null"]
          exclusiveMinimum: 0
          maximum: 100
        dw_max:
          description: rad/s (default π/4).
          type: [number, "null"]
          exclusiveMinimum: 0
          maximum: 100
    Model:
      description: |
        The motion model (docs/ackermann.md). `unicycle` (the default) is the thesis's, inputs
        (v, ω). `ackermann` is a kinematic single-track vehicle with `wheelbase` L (m, 0.001 to
        100) and `max_steering` δ_max (rad, in (0, 1.56]), inputs (v, δ): the planner
        plans (v, ω) with |ω| <= |v| tan δ_max / L (least turning radius L / tan δ_max) and
        replies report δ beside each control (`steering`). U (`input_limits` or
        `input_bounds`) is stated on (v, ω); with v < 0 in U the car reverses. u* must be an
        input the steering allows; not with a named `riccati` solver (422). `omni` (inputs
        (v_x, v_y, ω) in the body frame) and `unicycle_dynamic` (states (x, y, θ, v, ω),
        inputs (a, α)) are planned by the motion-model planner (docs/motion-models.md): U is
        `input_bounds` with one entry per input, state bounds are given here, and
        `input_limits`, `acceleration_limits` (for unicycle_dynamic), `operating_point.state`,
        `thesis`, `linearization: fixed` and the solvers other than `auto` and `active_set`
        are refused (422 naming the field); `passive_safety` is a constraint for every model,
        `brake` included (the omni base under acceleration limits and the dynamic unicycle
        brake by rows that bound how far and through which headings the brake takes them);
        `POST /v1/verify` takes every model.
      oneOf:
        - type: object
          additionalProperties: false
          required: [kind]
          properties:
            kind:
              type: string
              enum: [unicycle]
            wheelbase:
              type: "null"
            max_steering:
              type: "null"
            heading:
              type: "null"
            speed:
              type: "null"
            yaw_rate:
              type: "null"
        - type: object
          additionalProperties: false
          required: [kind, wheelbase, max_steering]
          properties:
            kind:
              type: string
              enum: [ackermann]
            wheelbase:
              description: m, 0.001 to 100.
              type: number
              minimum: 0.001
              maximum: 100
            max_steering:
              description: rad, in (0, 1.56] (π/2 is the pole of tan δ).
              type: number
              exclusiveMinimum: 0
              maximum: 1.56
            heading:
              type: "null"
            speed:
              type: "null"
            yaw_rate:
              type: "null"
        - type: object
          additionalProperties: false
          required: [kind]
          properties:
            kind:
              type: string
              enum: [omni]
            heading:
              oneOf:
                - $ref: "#/components/schemas/StateRange"
                - type: "null"
            speed:
              type: "null"
            yaw_rate:
              type: "null"
            wheelbase:
              type: "null"
            max_steering:
              type: "null"
        - type: object
          additionalProperties: false
          required: [kind]
          properties:
            kind:
              type: string
              enum: [unicycle_dynamic]
            heading:
              oneOf:
                - $ref: "#/components/schemas/StateRange"
                - type: "null"
            speed:
              description: "[v_min, v_max] (m/s) of every predicted set (default [0, 1])."
              oneOf:
                - $ref: "#/components/schemas/StateRange"
                - type: "null"
            yaw_rate:
              description: "[ω_min, ω_max] (rad/s) of every predicted set (default [-1, 1])."
              oneOf:
                - $ref: "#/components/schemas/StateRange"
                - type: "null"
            wheelbase:
              type: "null"
            max_steering:
              type: "null"
    StateRange:
      description: "[min, max], min < max (422 naming the field otherwise): a bound on one state of every predicted set; heading in rad (magnitude at most 1000), speed and yaw rate in m/s and rad/s (at most 100)."
      type: array
      items:
        type: number
        minimum: -100
        maximum: 100
      minItems: 2
      maxItems: 2
    InputBounds:
      description: |
        Absolute bounds on the inputs (docs/api.md, "Input bounds"): lower <= u <= upper
        componentwise, u = [v (m/s), ω (rad/s)] (`omni`: [v_x, v_y, ω]; `unicycle_dynamic`:
        [a (m/s²), α (rad/s²)]; the entries must be the model's inputs, 422 otherwise). When given they are U (about u*, du in
        [lower - u*, upper - u*]) and `input_limits` (the request's or its preset's) no longer
        applies; v < 0 (reverse) is allowed. 422 naming `lower` when lower > upper.
      type: object
      additionalProperties: false
      required: [lower, upper]
      properties:
        lower:
          description: "[v_min, ω_min], each in [-100, 100]."
          type: array
          minItems: 2
          maxItems: 3
          items:
            type: number
            minimum: -100
            maximum: 100
        upper:
          description: "[v_max, ω_max], each in [-100, 100], not below `lower`."
          type: array
          minItems: 2
          maxItems: 3
          items:
            type: number
            minimum: -100
            maximum: 100
    Weight2:
      description: The diagonal of a cost weight matrix, each entry in [0, 1e12].
      oneOf:
        - type: array
          items:
            type: number
            minimum: 0
            maximum: 1000000000000
          minItems: 2
          maxItems: 2
        - type: "null"
    WeightInput:
      description: The diagonal of R, one entry per input (2, or 3 for `omni`), each in [0, 1e12].
      oneOf:
        - type: array
          items:
            type: number
            minimum: 0
            maximum: 1000000000000
          minItems: 2
          maxItems: 3
        - type: "null"
    Weights:
      description: The diagonals of Q, Q_f and R of thesis eq. 4.5 (R weighs du = u - u*).
      type: object
      additionalProperties: false
      properties:
        position:
          $ref: "#/components/schemas/Weight2"
          description: diag Q on the position error (default [1e4, 1e4]).
        terminal:
          $ref: "#/components/schemas/Weight2"
          description: diag Q_f on the terminal position error (default [1e6, 1e6]).
        input:
          $ref: "#/components/schemas/WeightInput"
          description: diag R on du (default [1e3, 1e3]); one entry per input of the model, each > 0 for `omni` and `unicycle_dynamic`.
    Config:
      description: |
        Planner parameters; every field optional (and `null` is absent). Defaults are
        thesis Table 6.1 for a plan; for a session, the scenario's values.
      type: object
      additionalProperties: false
      properties:
        step:
          description: The step h (s), in [1e-4, 1] (default 0.1).
          type: [number, "null"]
          minimum: 0.0001
          maximum: 1
        horizon:
          description: The MPC horizon N, in 1..64 (default 4).
          type: [integer, "null"]
          minimum: 1
          maximum: 64
        operating_point:
          oneOf:
            - $ref: "#/components/schemas/OperatingPoint"
            - type: "null"
        input_limits:
          oneOf:
            - $ref: "#/components/schemas/InputLimits"
            - type: "null"
        input_bounds:
          oneOf:
            - $ref: "#/components/schemas/InputBounds"
            - type: "null"
        model:
          oneOf:
            - $ref: "#/components/schemas/Model"
            - type: "null"
        weights:
          oneOf:
            - $ref: "#/components/schemas/Weights"
            - type: "null"
        error_bound:
          description: |
            Which over-approximation of the linearisation error Algorithm 1 computes:
            `tight` (default; docs/error-bounds.md) bounds the remainder for a box of inputs around a
            nominal plan, with trust-region iterations, and accepts a plan only inside the
            boxes; `sound` is the valid bound of Algorithm 1 around (x*, u*);
            `thesis` is the thesis's reading, which reproduces its Tables 6.4-6.13 but is
            not a valid bound (docs/error-bounds.md).
          type: [string, "null"]
          enum: [tight, sound, thesis, null]
        linearization:
          description: |
            For `sound` and `thesis`, where x* comes from: `current` (default) is the current state centre at every
            step; `fixed` is `operating_point.state` (or the initial state centre) for a
            whole session.
          type: [string, "null"]
          enum: [current, fixed, null]
        qp_solver:
          description: |
            Which solver plans the step's QPs: `auto` (default) picks by the problem's size
            (the active-set method up to N = 24, the Riccati method beyond; BENCHMARKS.md, "QP
            solvers side by side"); `clarabel` is the conic interior-point solver (its answer polished
            exactly on its active set); `active_set` the condensed dual active-set method;
            `riccati` an interior-point method on the banded QP with Riccati-recursion Newton
            steps and the same polish; the last two hand a QP they fail on numerically to
            Clarabel (counted in `zonoplan_qp_fallbacks_total`). Every solver keeps the same
            wall margin semantics: no set may cross a wall by solver tolerance.
          type: [string, "null"]
          enum: [auto, clarabel, active_set, riccati, null]
        passive_safety:
          oneOf:
            - $ref: "#/components/schemas/PassiveSafety"
            - type: "null"
        footprint:
          oneOf:
            - $ref: "#/components/schemas/Footprint"
            - type: "null"
        acceleration_limits:
          oneOf:
            - $ref: "#/components/schemas/AccelerationLimits"
            - type: "null"
    AccelerationLimits:
      description: |
        Limits on consecutive inputs (docs/acceleration-limits.md): a_min h <= v_j - v_{j-1}
        <= a_max h and |ω_j - ω_{j-1}| <= α_max h for every planned input, the first against
        `previous_input` (a session: the last applied input, u* before the first step). Rows
        of the QP: not with a named `riccati` solver (422). Every input a session applies
        keeps them, its fallbacks included. For `omni`: `linear` on v_x, `lateral` on v_y
        (default `linear`), `angular` on ω (Nav2's ax, ay, az); `unicycle_dynamic` takes none
        (its inputs are its accelerations, 422).
      type: object
      additionalProperties: false
      required: [linear, angular]
      properties:
        lateral:
          description: "`omni` only (422 for the unicycle and ackermann models): [a_min, a_max] (m/s^2) on v_y, a_min <= 0 <= a_max, magnitudes at most 1000."
          oneOf:
            - type: array
              minItems: 2
              maxItems: 2
              items:
                type: number
                minimum: -1000
                maximum: 1000
            - type: "null"
        linear:
          description: "[a_min, a_max] (m/s^2), a_min <= 0 <= a_max, magnitudes at most 1000."
          type: array
          minItems: 2
          maxItems: 2
          items:
            type: number
            minimum: -1000
            maximum: 1000
        angular:
          description: α_max (rad/s^2), 0 to 1000.
          type: number
          minimum: 0
          maximum: 1000
    Footprint:
      description: |
        The vehicle's body about the reference point (docs/footprint.md), in the body frame (m;
        x ahead, y to the left). Every wall, obstacle, swept and passive-safety row covers the
        body rotated over the headings its set can have, and every clearance is the body's.
        `point` (the default) is the thesis's vehicle; `disc` needs `radius` (> 0, at most
        100); `polygon` needs 3 to 32 `vertices` of a convex polygon (either orientation, no
        repeated or collinear vertices, coordinates within 100). Anything else is 422 naming
        the field.
      oneOf:
        - type: object
          additionalProperties: false
          required: [kind]
          properties:
            kind:
              type: string
              enum: [point]
        - type: object
          additionalProperties: false
          required: [kind, radius]
          properties:
            kind:
              type: string
              enum: [disc]
            radius:
              type: number
              exclusiveMinimum: 0
              maximum: 100
        - type: object
          additionalProperties: false
          required: [kind, vertices]
          properties:
            kind:
              type: string
              enum: [polygon]
            vertices:
              type: array
              minItems: 3
              maxItems: 32
              items:
                type: array
                minItems: 2
                maxItems: 2
                items:
                  type: number
                  minimum: -100
                  maximum: 100
    PassiveSafety:
      description: |
        Passive safety as a constraint (docs/error-bounds.md, "Passive safety"): for every
        predicted step j and every listed failure, the continuation of X_{k+j} under the
        failure stays clear of every wall and obstacle (moving ones at their positions) at
        every instant of `horizon` seconds. `stuck` holds the plan's input u_{k+j} (from any
        instant of step j, so to t_{k+j+1} + T), `zero` is v = w = 0, `nominal` is u*. Off when
        absent. Needs `error_bound` `sound` or `tight` and a solver other than `riccati`
        (400 otherwise); its QP rows (N x ceil(T/h) x (walls + 2 obstacles)) are limited to
        5000 (422 beyond).
      type: object
      additionalProperties: false
      properties:
        failures:
          description: "The failures to survive (default stuck, zero, nominal; at least one). brake (to v = w = 0 within the acceleration limits, docs/acceleration-limits.md) needs config.acceleration_limits with a_min < 0 for the unicycle and ackermann models (422 otherwise); the omni base brakes to its stop input (within its acceleration limits when it has them) and the dynamic unicycle at its hardest deceleration (docs/motion-models.md, \"Passive safety\")."
          type: [array, "null"]
          minItems: 1
          items:
            type: string
            enum: [stuck, zero, nominal, brake]
        horizon:
          description: The failure horizon T (s), > 0 and at most 64 steps of h (default N h).
          type: [number, "null"]
          exclusiveMinimum: 0
        enabled:
          description: false plans without it (turns a preset's off); default true.
          type: [boolean, "null"]
    PassiveSafetyEcho:
      description: The passive-safety constraint a reply was planned under, resolved (null when off).
      type: [object, "null"]
      required: [failures, horizon]
      properties:
        failures:
          type: array
          items:
            type: string
            enum: [stuck, zero, nominal, brake]
        horizon:
          description: T (s).
          type: number
    PlanRequest:
      type: object
      additionalProperties: false
      required: [state, reference]
      properties:
        state:
          $ref: "#/components/schemas/StateSet"
          description: The state set X_k (thesis eq. 5.1), in the model's states.
        reference:
          $ref: "#/components/schemas/Reference"
          description: The target p_ref [x, y] (m), or one per predicted step j = 1..N.
        walls:
          oneOf:
            - $ref: "#/components/schemas/Walls"
            - type: "null"
        obstacles:
          $ref: "#/components/schemas/Obstacles"
        time:
          $ref: "#/components/schemas/StartTime"
        config:
          oneOf:
            - $ref: "#/components/schemas/Config"
            - type: "null"
        warm_start:
          $ref: "#/components/schemas/WarmStart"
        previous_input:
          $ref: "#/components/schemas/PreviousInput"
    PreviousInput:
      description: |
        The last applied input [v (m/s), ω (rad/s)], each at most 100 in magnitude: the first
        planned input is within `config.acceleration_limits` of it
        (docs/acceleration-limits.md). Ignored without acceleration limits; absent, the first
        input is free.
      oneOf:
        - type: array
          minItems: 2
          maxItems: 2
          items:
            type: number
            minimum: -100
            maximum: 100
        - type: "null"
    WarmStart:
      description: |
        The previous plan's inputs [v (m/s), ω (rad/s)], each at most 100 in magnitude,
        used by `tight` as the nominal plan to start from, as a session uses its own
        previous plan (1 to 64 inputs; fitted to the horizon: truncated, or padded with
        the last one). Ignored by `sound` and `thesis`.
      oneOf:
        - type: array
          minItems: 1
          maxItems: 64
          items:
            type: array
            items:
              type: number
              minimum: -100
              maximum: 100
            minItems: 2
            maxItems: 3
        - type: "null"
    VerifyRequest:
      description: A plan request (the same fields, limits and defaults as PlanRequest) plus the sampling of the check.
      type: object
      additionalProperties: false
      required: [state, reference]
      properties:
        state:
          $ref: "#/components/schemas/StateSet"
          description: The state set X_k (thesis eq. 5.1) the plan starts from and the samples are drawn from (three states, five for unicycle_dynamic).
        reference:
          $ref: "#/components/schemas/Reference"
          description: The target p_ref [x, y] (m), or one per predicted step j = 1..N.
        walls:
          oneOf:
            - $ref: "#/components/schemas/Walls"
            - type: "null"
        obstacles:
          $ref: "#/components/schemas/Obstacles"
        time:
          $ref: "#/components/schemas/StartTime"
        config:
          oneOf:
            - $ref: "#/components/schemas/Config"
            - type: "null"
        warm_start:
          $ref: "#/components/schemas/WarmStart"
        previous_input:
          $ref: "#/components/schemas/PreviousInput"
        samples:
          description: Trajectories of each kind (planned and tube), in 1..100 000 (default 10 000; 2 000 for unicycle_dynamic).
          type: [integer, "null"]
          minimum: 1
          maximum: 100000
          default: 10000
        seed:
          description: Seeds the one random stream of starts and inputs (default 0), so reports repeat.
          type: [integer, "null"]
          minimum: 0
          maximum: 18446744073709551615
        instants:
          description: Instants per step, in 1..1000 (default 20), at which every trajectory is checked against the walls and obstacles between the samples, by the exact flow from the step's start under its constant input (the obstacles where they are at that instant); 1 checks the sample times only.
          type: [integer, "null"]
          minimum: 1
          maximum: 1000
          default: 20
        passive:
          description: |
            Also run every failure of passive safety (docs/error-bounds.md, "Passive safety")
            from every predicted set of the plan: `samples` starts per set (vertices first),
            the failure's input held through the exact unicycle, checked at `instants`
            instants per step over the failure horizon. The failures and T are the plan's
            `config.passive_safety`, else all three over N h. At most 5e7 exact flows (400
            at `/passive` beyond).
          type: [boolean, "null"]
    ContinuationCheck:
      description: One failure's continuations from every predicted set of the verified plan.
      type: object
      required: [failure, horizon, trajectories, crossings, least_clearance, first_crossing_step, first_crossing_after]
      properties:
        failure:
          type: string
          enum: [stuck, zero, nominal, brake]
        horizon:
          description: T (s).
          type: number
        trajectories:
          type: integer
          minimum: 0
        crossings:
          description: Trajectories that touched a wall or an obstacle at some instant (0 is the claim of a plan made with passive safety).
          type: integer
          minimum: 0
        least_clearance:
          type: [number, "null"]
        first_crossing_step:
          description: The predicted step j the first crossing started from.
          type: [integer, "null"]
          minimum: 0
        first_crossing_after:
          description: Seconds after t_{k+j} at which it touched.
          type: [number, "null"]
    HorizonCheck:
      description: The check at horizon index j.
      type: object
      required: [j, inside_planned, inside_tube, worst_excursion, excursion_planned, excursion_tube]
      properties:
        j:
          type: integer
          minimum: 0
          maximum: 64
        inside_planned:
          description: The fraction of planned samples inside X_{k+j}; null without an optimal plan.
          type: [number, "null"]
          minimum: 0
          maximum: 1
        inside_tube:
          description: The fraction of tube samples inside the all-input tube's set at j.
          type: number
          minimum: 0
          maximum: 1
        worst_excursion:
          description: max(excursion_planned, excursion_tube) (m); 0 when every sample is inside.
          type: number
          minimum: 0
        excursion_planned:
          description: The largest distance (m) of a planned sample's position from the (x, y) projection of X_{k+j}; null without an optimal plan.
          type: [number, "null"]
          minimum: 0
        excursion_tube:
          description: The largest distance (m) of a tube sample's position from the (x, y) projection of the tube's set.
          type: number
          minimum: 0
    VerifyResponse:
      type: object
      required: [plan, samples, seed, instants, tube_error_bound, per_step, wall_crossings, wall_crossings_planned, wall_crossings_tube, passive]
      properties:
        plan:
          $ref: "#/components/schemas/PlanResponse"
          description: The plan, as POST /v1/plan answers it.
        samples:
          description: Trajectories of each kind.
          type: integer
          minimum: 1
          maximum: 100000
        seed:
          type: integer
          minimum: 0
        instants:
          description: Instants per step at which the walls and obstacles were checked (the request's `instants`).
          type: integer
          minimum: 1
          maximum: 1000
        tube_error_bound:
          description: The error-bound mode whose Algorithm 1 bound builds the all-input tube (`sound` for a `tight` plan).
          type: string
          enum: [sound, thesis]
        per_step:
          description: The checks at j = 0..N.
          type: array
          minItems: 2
          maxItems: 65
          items:
            $ref: "#/components/schemas/HorizonCheck"
        wall_crossings:
          description: Samples (of both kinds, each counted once) whose position crosses a wall or lies in an obstacle (at that instant's time) at some instant of some step (`instants` per step, the sample times included).
          type: integer
          minimum: 0
        wall_crossings_planned:
          description: Planned samples that cross a wall or enter an obstacle; null without an optimal plan.
          type: [integer, "null"]
          minimum: 0
        wall_crossings_tube:
          description: Tube samples that cross a wall or enter an obstacle.
          type: integer
          minimum: 0
        passive:
          description: With `passive`, one entry per failure; null otherwise.
          oneOf:
            - type: array
              items:
                $ref: "#/components/schemas/ContinuationCheck"
            - type: "null"
    Generator2:
      description: One generator (a column of G) [x (m), y (m)].
      type: array
      items:
        type: number
        minimum: -1000
        maximum: 1000
      minItems: 2
      maxItems: 2
    Block:
      description: One block of consecutive generator columns whose ξ-block lies in the unit ball of `norm`.
      type: object
      additionalProperties: false
      required: [norm, size]
      properties:
        norm:
          description: "`inf` (the unit ℓ_∞ ball, a box) or `2` (the unit ℓ_2 ball)."
          type: string
          enum: ["inf", "2"]
        size:
          description: The number of columns in the block; the sizes add up to the number of generators (422 otherwise).
          type: integer
          minimum: 1
          maximum: 64
    Constraints:
      description: "The linear constraints A ξ = b: `matrix` holds the rows of A (one entry per generator), `vector` b (one entry per row); 422 otherwise."
      type: object
      additionalProperties: false
      required: [matrix, vector]
      properties:
        matrix:
          type: array
          maxItems: 64
          items:
            type: array
            maxItems: 64
            items:
              type: number
              minimum: -1000
              maximum: 1000
        vector:
          type: array
          maxItems: 64
          items:
            $ref: "#/components/schemas/Coordinate"
    Ccg2:
      description: |
        A position set, the constrained convex generator
        Z = {G ξ + c : A ξ = b, ξ ∈ C_1 × … × C_p} of thesis eq. 5.11 in the plane
        [x (m), y (m)]: `center` is c, `generators` the columns of G, split into consecutive
        `blocks` whose ξ-blocks C_i are unit balls of their norms. Without `blocks` the
        columns form one `inf` block: a zonotope (eq. 5.1) without `constraints`, a
        constrained zonotope with them.
      type: object
      additionalProperties: false
      required: [center]
      properties:
        center:
          $ref: "#/components/schemas/Position2"
        generators:
          description: The generator vectors (columns of G); an empty list is a point.
          type: array
          maxItems: 64
          default: []
          items:
            $ref: "#/components/schemas/Generator2"
        constraints:
          description: "A ξ = b (absent or null: no constraints)."
          oneOf:
            - $ref: "#/components/schemas/Constraints"
            - type: "null"
        blocks:
          description: "The blocks, in column order (absent or null: one `inf` block of every column)."
          oneOf:
            - type: array
              maxItems: 64
              items:
                $ref: "#/components/schemas/Block"
            - type: "null"
    HeadingRange:
      description: The heading interval [θ_n − d, θ_n + d] (rad).
      type: object
      additionalProperties: false
      required: [nominal, deviation]
      properties:
        nominal:
          $ref: "#/components/schemas/Heading"
          description: θ_n (rad).
        deviation:
          description: d (rad), in [0, π].
          type: number
          minimum: 0
          maximum: 3.141592653589793
    KnownInput:
      description: A known input [v (m/s), ω (rad/s)], v in [0, 100], |ω| at most 100.
      type: array
      prefixItems:
        - type: number
          minimum: 0
          maximum: 100
        - type: number
          minimum: -100
          maximum: 100
      items: false
      minItems: 2
      maxItems: 2
    UncertainInput:
      description: A known speed and an angular velocity anywhere in [ω_min, ω_max] (ω_min ≤ ω_max, 422 otherwise).
      type: object
      additionalProperties: false
      required: [speed, angular_velocity]
      properties:
        speed:
          description: v (m/s), in [0, 100].
          type: number
          minimum: 0
          maximum: 100
        angular_velocity:
          description: "[ω_min, ω_max] (rad/s), each at most 100 in magnitude."
          type: array
          items:
            type: number
            minimum: -100
            maximum: 100
          minItems: 2
          maxItems: 2
        samples:
          description: How many evenly spaced ω values to propagate, both ends included, in 2..16 (default 3).
          type: [integer, "null"]
          minimum: 2
          maximum: 16
          default: 3
    PropagateRequest:
      type: object
      additionalProperties: false
      required: [position_set, heading, input, step]
      properties:
        position_set:
          $ref: "#/components/schemas/Ccg2"
          description: Z, the position set before the step.
        heading:
          $ref: "#/components/schemas/HeadingRange"
        input:
          description: The input of the step, `[v, ω]` or a speed with an ω interval.
          oneOf:
            - $ref: "#/components/schemas/KnownInput"
            - $ref: "#/components/schemas/UncertainInput"
        step:
          description: The step h (s), in [1e-4, 1].
          type: number
          minimum: 0.0001
          maximum: 1
        model:
          description: "`exact` (default: the exact unicycle under constant input; L covers rounding only) or `thesis` (the second-order model of eq. 5.19, with L bounding its error)."
          type: [string, "null"]
          enum: [exact, thesis, null]
        directions:
          description: Support directions of each outer polygon, in 3..1024 (default 256); directions × sets at most 8192.
          type: [integer, "null"]
          minimum: 3
          maximum: 1024
          default: 256
    Point2:
      description: A point [x (m), y (m)].
      type: array
      items:
        type: number
      minItems: 2
      maxItems: 2
    Ccg:
      description: A propagated position set (thesis eq. 5.11), in the request's form; `constraints` is absent when the set has none.
      type: object
      required: [center, generators, blocks]
      properties:
        center:
          $ref: "#/components/schemas/Point2"
        generators:
          type: array
          items:
            $ref: "#/components/schemas/Point2"
        constraints:
          type: object
          required: [matrix, vector]
          properties:
            matrix:
              type: array
              items:
                type: array
                items:
                  type: number
            vector:
              type: array
              items:
                type: number
        blocks:
          type: array
          items:
            type: object
            required: [norm, size]
            properties:
              norm:
                type: string
                enum: ["inf", "2"]
              size:
                type: integer
                minimum: 1
    BoundingBox:
      description: The smallest axis-aligned box around a set (m).
      type: object
      required: [min, max]
      properties:
        min:
          $ref: "#/components/schemas/Point2"
        max:
          $ref: "#/components/schemas/Point2"
    HeadingInterval:
      description: The heading interval after the step, [nominal − deviation, nominal + deviation] (rad).
      type: object
      required: [nominal, deviation]
      properties:
        nominal:
          type: number
        deviation:
          type: number
          minimum: 0
    PropagatedSet:
      description: T = S ⊕ Z ⊕ L (thesis eq. 5.29) for one ω value.
      type: object
      required: [angular_velocity, set, bounding_box, polygon, heading]
      properties:
        angular_velocity:
          description: ω (rad/s).
          type: number
        set:
          $ref: "#/components/schemas/Ccg"
        bounding_box:
          $ref: "#/components/schemas/BoundingBox"
        polygon:
          description: The outer polygon from T's support function in `directions` directions, counter-clockwise (m).
          type: array
          items:
            $ref: "#/components/schemas/Point2"
        heading:
          $ref: "#/components/schemas/HeadingInterval"
    Envelope:
      description: One set containing the positions reached with every ω in the interval.
      type: object
      required: [angular_velocity, set, bounding_box, polygon, heading]
      properties:
        angular_velocity:
          description: "[ω_min, ω_max] (rad/s)."
          $ref: "#/components/schemas/Point2"
        set:
          $ref: "#/components/schemas/Ccg"
        bounding_box:
          $ref: "#/components/schemas/BoundingBox"
        polygon:
          description: The outer polygon from the envelope's support function, counter-clockwise (m).
          type: array
          items:
            $ref: "#/components/schemas/Point2"
        heading:
          $ref: "#/components/schemas/HeadingInterval"
    PropagateResponse:
      type: object
      required: [sets, envelope, model, timing_us]
      properties:
        sets:
          description: One set per ω value (one for a known input; the samples, in increasing ω, for an interval; one when ω_min = ω_max).
          type: array
          minItems: 1
          maxItems: 16
          items:
            $ref: "#/components/schemas/PropagatedSet"
        envelope:
          description: For an ω interval with ω_min < ω_max, the set for all of it; null otherwise.
          oneOf:
            - $ref: "#/components/schemas/Envelope"
            - type: "null"
        model:
          description: The displacement model used.
          type: string
          enum: [exact, thesis]
        timing_us:
          description: Wall-clock time of the step's parts (µs).
          type: object
          required: [build, polygon, total]
          properties:
            build:
              description: Building the sets T.
              type: number
            polygon:
              description: The outer polygons and bounding boxes (the conic solves).
              type: number
            total:
              type: number
    ScenarioName:
      description: The presets of scenarios.json, the thesis's sixteen Chapter 6 scenarios, the nine with obstacles (docs/obstacles.md), the two with passive safety on (docs/error-bounds.md) and the path at a speed (docs/api.md, "Paths at a speed").
      type: string
      enum:
        - default
        - wall-0.15
        - wall-0.19
        - no-wall
        - horizon6-wall-0.15
        - horizon6-wall-0.19
        - horizon6-wall-0.22
        - horizon6-no-wall
        - uncertainty-0.05
        - uncertainty-0.005
        - step-0.05
        - step-0.2
        - actuation-wall-0.15
        - actuation-wall-0.19
        - actuation-wall-0.22
        - actuation-no-wall
        - diagonal-wall
        - slalom
        - doorway
        - disc-field
        - crossing
        - thin-wall
        - thin-wall-waypoints
        - thin-post
        - sweeping-bar
        - passive-wall
        - passive-crossing
        - path-speed
        - diff-drive-discs
        - ackermann-turn
        - omni-doorway
        - dynamic-discs
    Measurement:
      description: The measurement set M_{k+1} and how it updates the state set.
      type: object
      additionalProperties: false
      properties:
        generators:
          description: The measurement zonotope's generators (columns), centred on the true state (default the scenario's), in the model's states.
          anyOf:
            - $ref: "#/components/schemas/Generators3"
            - $ref: "#/components/schemas/Generators5"
            - type: "null"
        update:
          description: |
            `replace` (the thesis's Chapter 6 convention: X_{k+1} = M_{k+1}, centred on the
            true state; the default) or `intersect` (Algorithm 2 line 8: the true state
            evolves on its own, is measured with noise inside G_M, and X_{k+1} is a zonotope
            enclosing the prediction (eq. 5.72) intersected with M_{k+1} (eqs. 5.16, 5.10)).
          type: [string, "null"]
          enum: [replace, intersect, null]
        seed:
          description: Seeds the `intersect` measurement noise (default 0), so runs repeat.
          type: [integer, "null"]
          minimum: 0
          maximum: 18446744073709551615
    Failure:
      description: |
        An actuation failure: from step `at_step` on the planner is no longer obeyed
        (`nominal`: u = u*; `zero`: v = 0, ω = 0; `stuck`: the last applied input is held,
        u* at step 0). The run goes on for the rest of the duration.
      type: object
      additionalProperties: false
      required: [at_step, mode]
      properties:
        at_step:
          description: The failure step; must be below K = round(duration / step) (422 otherwise).
          type: integer
          minimum: 0
          maximum: 18446744073709551615
        mode:
          type: string
          enum: [nominal, zero, stuck, brake]
    SessionRequest:
      description: Every field optional (and `null` is absent); the scenario supplies the rest.
      type: object
      additionalProperties: false
      properties:
        scenario:
          description: The preset to start from (default `"default"`).
          oneOf:
            - $ref: "#/components/schemas/ScenarioName"
            - type: "null"
        initial_state:
          description: X_0 (thesis eq. 5.1), in the model's states.
          oneOf:
            - $ref: "#/components/schemas/StateSet"
            - type: "null"
        reference:
          description: The target position p_ref [x, y] (m). Not together with `path` (422).
          oneOf:
            - $ref: "#/components/schemas/Position2"
            - type: "null"
        path:
          description: Waypoints to follow instead of `reference` (either replaces the scenario's target).
          oneOf:
            - $ref: "#/components/schemas/Path"
            - type: "null"
        walls:
          oneOf:
            - $ref: "#/components/schemas/Walls"
            - type: "null"
        obstacles:
          $ref: "#/components/schemas/Obstacles"
          description: |
            Up to 64 obstacles (default the scenario's). Step k is at time k h, and a moving
            obstacle is shifted by velocity · k h there.
        config:
          description: Overlaid field by field on the scenario's config.
          oneOf:
            - $ref: "#/components/schemas/Config"
            - type: "null"
        duration:
          description: Simulated time (s); K = round(duration / step) steps, which must be in 1..10 000.
          type: [number, "null"]
          exclusiveMinimum: 0
          maximum: 1000000
        measurement:
          oneOf:
            - $ref: "#/components/schemas/Measurement"
            - type: "null"
        include_plans:
          description: Attach each step's full plan (default false).
          type: [boolean, "null"]
        failure:
          oneOf:
            - $ref: "#/components/schemas/Failure"
            - type: "null"
    Zonotope:
      description: |
        A zonotope of a response (thesis eq. 5.1) in state space [x (m), y (m), θ (rad)]
        ([x, y, θ, v (m/s), ω (rad/s)] for `unicycle_dynamic`). Predicted sets may have more
        than 64 generators.
      type: object
      required: [center, generators]
      properties:
        center:
          type: array
          items:
            type: number
          minItems: 3
          maxItems: 5
        generators:
          type: array
          items:
            type: array
            items:
              type: number
            minItems: 3
            maxItems: 5
    Input2:
      description: |
        An absolute input: [v (m/s), ω (rad/s)] for `unicycle` and `ackermann`, [v_x, v_y
        (m/s), ω (rad/s)] for `omni`, [a (m/s²), α (rad/s²)] for `unicycle_dynamic`.
      type: array
      items:
        type: number
      minItems: 2
      maxItems: 3
    SolveStatus:
      type: string
      enum: [optimal, infeasible, solver_failure]
    PlanResponse:
      description: One MPC step.
      type: object
      required: [status, controls, predicted, model_error, tightening, cost, solver, timing_us, operating_point, error_bound, rule, qp_solves, trust_region, passive_safety]
      properties:
        status:
          $ref: "#/components/schemas/SolveStatus"
        controls:
          description: The N absolute inputs u_{k+j} = du_j + u* (j = 0..N-1); null unless optimal.
          oneOf:
            - type: array
              minItems: 1
              maxItems: 64
              items:
                $ref: "#/components/schemas/Input2"
            - type: "null"
        steering:
          description: |
            An Ackermann vehicle's steering angle δ_j (rad) of each control (`config.model`
            ackermann; absent for a unicycle): its inputs are (v_j, δ_j), `controls` holds
            (v_j, ω_j), ω_j = v_j tan δ_j / L (docs/ackermann.md).
          type: array
          maxItems: 64
          items:
            type: number
        predicted:
          description: The predicted state sets X_{k+j}, j = 0..N (thesis eq. 5.70); null unless optimal.
          oneOf:
            - type: array
              minItems: 2
              maxItems: 65
              items:
                $ref: "#/components/schemas/Zonotope"
            - type: "null"
        model_error:
          description: The linearisation error sets L_{k+j}, j = 0..N (Algorithm 1), centred boxes.
          type: array
          minItems: 2
          maxItems: 65
          items:
            $ref: "#/components/schemas/Zonotope"
        tightening:
          description: The wall margin [r_x, r_y] (m) per j = 0..N (thesis eq. 5.71).
          type: array
          minItems: 2
          maxItems: 65
          items:
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
        cost:
          description: The value of the MPC cost (thesis eq. 4.5); null unless optimal.
          type: [number, "null"]
        solver:
          type: object
          required: [name, iterations, solve_time_us]
          properties:
            name:
              description: |
                The solver that produced the accepted (or last) QP: `clarabel`,
                `active_set` or `riccati`; `clarabel` when the chosen method failed
                numerically and Clarabel solved instead. Never `auto`.
              type: string
              enum: [clarabel, active_set, riccati]
            iterations:
              description: Solver iterations (Clarabel's interior-point or the active-set method's), over all the QPs of this plan.
              type: integer
              minimum: 0
            solve_time_us:
              description: Solver time of the accepted (or last) QP (µs).
              type: number
        timing_us:
          description: Wall-clock time of the step's parts (µs).
          type: object
          required: [error_estimation, solve, total]
          properties:
            error_estimation:
              type: number
            solve:
              type: number
            total:
              type: number
        operating_point:
          description: The x* used [x (m), y (m), θ (rad)] (for callers stepping their own loop); five entries for `unicycle_dynamic`.
          type: array
          items:
            type: number
          minItems: 3
          maxItems: 5
        error_bound:
          description: The error-bound mode used.
          type: string
          enum: [tight, sound, thesis]
        rule:
          description: |
            Which rule produced the plan: `direct` (one QP with Algorithm 1's bounds, modes
            `sound` and `thesis`), `tight` (an accepted trust-region iterate of the tight
            mode), `sound_fallback` (tight found no feasible iterate; the sound plan is
            used), `none` (no feasible plan).
          type: string
          enum: [direct, tight, sound_fallback, none]
        qp_solves:
          description: QPs solved for this plan (guesses, trust-region iterations and the fallback included).
          type: integer
          minimum: 1
        trust_region:
          description: The trust-region fraction of the accepted `tight` plan, in (0, 1]; null when guess and check accepted it, and for any other rule.
          type: [number, "null"]
          exclusiveMinimum: 0
          maximum: 1
        passive_safety:
          $ref: "#/components/schemas/PassiveSafetyEcho"
    SessionStep:
      description: Control step k of a session.
      type: object
      required: [k, time, state, control, status, applied, certified, certificate, target]
      properties:
        k:
          type: integer
          minimum: 0
        time:
          description: k h (s).
          type: number
        state:
          $ref: "#/components/schemas/Zonotope"
          description: The state set X_k.
        control:
          $ref: "#/components/schemas/Input2"
          description: The input u_k applied.
        steering:
          description: An Ackermann vehicle's steering angle δ_k (rad) of `control` (absent for a unicycle).
          type: number
        status:
          $ref: "#/components/schemas/SolveStatus"
          description: The QP's outcome at step k.
        applied:
          description: |
            Which rule produced `control`: `plan` (the first input of this step's optimal
            plan), `previous_plan` (the next input of the last optimal plan, its tail
            certified), `stop` (the braking input, certified), `operating_input` (u*, when
            no fallback had a certificate), `failure` (the failed actuator's input; the plan
            was computed but not obeyed).
          type: string
          enum: [plan, previous_plan, stop, operating_input, failure]
        certified:
          description: Whether `control` carries a certificate (`certificate` is `plan`, `previous_plan` or `stop`).
          type: boolean
        certificate:
          description: |
            What certifies `control` (docs/api.md, "Certified fallbacks"): `plan` (this
            step's optimal plan), `previous_plan` (the tail of the last optimal plan, whose
            inputs have been applied since: its predicted sets contain the true state and
            its swept set over this step is clear), `stop` (the braking input: v = 0, ω = 0
            when U contains them, else the input of U nearest to them; X_k held at it stays
            clear of every wall and obstacle, moving ones included, for N h), `none` (no
            certificate existed: u* applied, counted in `uncertified_steps` and in
            Prometheus `zonoplan_uncertified_steps_total`), `failure` (a failed actuator's
            input: not the planner's choice, neither certified nor counted).
          type: string
          enum: [plan, previous_plan, stop, none, failure]
        plan:
          $ref: "#/components/schemas/PlanResponse"
          description: "This step's plan (only with `include_plans: true`)."
        true_state:
          $ref: "#/components/schemas/ReplyState3"
          description: With `intersect`, the simulated vehicle x_k [x, y, θ].
        measurement:
          $ref: "#/components/schemas/ReplyState3"
          description: With `intersect`, the measurement y_k behind X_k.
        target:
          description: The target [x, y] (m) this step's plan aimed at (with a `path`, its current waypoint).
          type: array
          items:
            type: number
          minItems: 2
          maxItems: 2
        clearance:
          description: |
            A sound lower bound on the least signed distance (m) from the step's swept set to
            the walls and the obstacles: every position of X_k driven by u_k over
            [k h, (k+1) h], measured as the hull of the (x, y) projections of X_k and X_{k+1}
            (in each moving obstacle's frame) minus the arc's bulge h²|v||ω|/8 (negative =
            may overlap); absent without walls and obstacles.
          type: number
    Metrics:
      type: object
      required: [min_position_error, min_error_step, steps, violations, min_clearance, infeasible_steps, uncertified_steps, elapsed_ms, mean_width, estimate_misses, estimate_resets, qp_solves, qp_solves_by_solver, qp_fallbacks]
      properties:
        min_position_error:
          description: e_p = min over k = 0..K of ||C x_k - p_ref|| (m).
          type: number
          minimum: 0
        min_error_step:
          description: The k of e_p (Chapter 6's t(e_p)).
          type: integer
          minimum: 0
        steps:
          description: K.
          type: integer
          minimum: 0
        violations:
          description: The number of steps k < K whose swept set (X_k driven by u_k over [k h, (k+1) h], see SessionStep `clearance`) may cross a wall or touch an obstacle, plus 1 when X_K itself does at time K h.
          type: integer
          minimum: 0
        min_clearance:
          description: The least step `clearance` (a sound lower bound over each step's swept set, in continuous time) and X_K's clearance at time K h (m; negative = crossing); null without walls and obstacles.
          type: [number, "null"]
        infeasible_steps:
          description: Steps whose QP had no optimal solution.
          type: integer
          minimum: 0
        uncertified_steps:
          description: Steps whose applied input had no certificate (`certificate` `none`); failure steps are not counted.
          type: integer
          minimum: 0
        elapsed_ms:
          description: Wall-clock time of the run (ms).
          type: number
        mean_width:
          description: The mean full widths of the interval hulls of X_0..X_K, one per state - [x (m), y (m), θ (rad)], and v (m/s), ω (rad/s) for unicycle_dynamic.
          type: array
          items:
            type: number
            minimum: 0
          minItems: 3
          maxItems: 5
        estimate_misses:
          description: States k whose set X_k misses the true state (always 0 with `replace`).
          type: integer
          minimum: 0
        estimate_resets:
          description: "`intersect` updates whose intersection was empty, so X_{k+1} = M_{k+1}."
          type: integer
          minimum: 0
        qp_solves:
          description: QPs solved over the run (trust-region iterations and fallbacks included).
          type: integer
          minimum: 0
        qp_solves_by_solver:
          description: The same QPs by the solver that produced each outcome (`config.qp_solver`); every name is present, 0 when it did not run.
          type: object
          additionalProperties: false
          required: [clarabel, active_set, riccati]
          properties:
            clarabel:
              type: integer
              minimum: 0
            active_set:
              type: integer
              minimum: 0
            riccati:
              type: integer
              minimum: 0
        qp_fallbacks:
          description: Active-set or Riccati solves that failed numerically and were solved by Clarabel instead (counted under `clarabel` above).
          type: integer
          minimum: 0
        failure_first_crossing_step:
          description: With a `failure`, the first step after it whose true position crosses a wall or enters an obstacle (null if none).
          type: [integer, "null"]
          minimum: 0
        failure_set_first_crossing_step:
          description: With a `failure`, the first step after it whose set X_k crosses a wall or touches an obstacle (null if none).
          type: [integer, "null"]
          minimum: 0
        failure_min_clearance_horizon:
          description: With a `failure`, the least clearance (m) of the sets X_k over the N steps after it (null without walls and obstacles).
          type: [number, "null"]
        failure_min_true_clearance_horizon:
          description: With a `failure`, the least clearance (m) of the true position over the N steps after it.
          type: [number, "null"]
        failure_struck_by_moving_obstacle:
          description: |
            With a `failure`: whether the first obstacle the vehicle touched after it was a
            moving one, i.e. an obstacle ran into the failed vehicle (false if it touched none,
            or a still one first). A plan does not promise to avoid this.
          type: boolean
        time_to_path_end:
          description: |
            With a `path`: k h (s) of the first state X_k whose centre is within the path's
            `switch_radius` of its last waypoint (null if none). Absent without a path.
          type: [number, "null"]
          minimum: 0
        max_path_distance:
          description: |
            With a `path`: the largest distance (m) from the centres of X_0..X_K to the
            polyline from the centre of X_0 through the waypoints.
          type: number
          minimum: 0
        mean_path_distance:
          description: With a `path`, the mean of the same distances (m).
          type: number
          minimum: 0
    SessionResponse:
      type: object
      required: [steps, final_state, metrics, passive_safety]
      properties:
        steps:
          description: The K control steps, k = 0..K-1.
          type: array
          items:
            $ref: "#/components/schemas/SessionStep"
        final_state:
          $ref: "#/components/schemas/Zonotope"
          description: X_K.
        metrics:
          $ref: "#/components/schemas/Metrics"
        passive_safety:
          $ref: "#/components/schemas/PassiveSafetyEcho"
    SessionSummary:
      description: The last line of a streamed session.
      type: object
      required: [final_state, metrics, passive_safety]
      properties:
        final_state:
          $ref: "#/components/schemas/Zonotope"
        metrics:
          $ref: "#/components/schemas/Metrics"
        passive_safety:
          $ref: "#/components/schemas/PassiveSafetyEcho"
    SessionStreamError:
      description: The last line of a streamed session that failed after it started.
      type: object
      required: [error]
      properties:
        error:
          $ref: "#/components/schemas/Problem"
    SessionStreamLine:
      description: One line of the `application/x-ndjson` stream (each line is one JSON object).
      oneOf:
        - $ref: "#/components/schemas/SessionStep"
        - $ref: "#/components/schemas/SessionSummary"
        - $ref: "#/components/schemas/SessionStreamError"
    ScenarioConfig:
      description: A preset's config (fields it does not set are omitted).
      type: object
      properties:
        step:
          type: number
        horizon:
          type: integer
        operating_point:
          type: object
          properties:
            state:
              type: array
              items:
                type: number
            input:
              type: array
              items:
                type: number
        input_limits:
          type: object
          properties:
            dv_max:
              type: number
            dw_max:
              type: number
        input_bounds:
          $ref: "#/components/schemas/InputBounds"
        model:
          $ref: "#/components/schemas/Model"
        weights:
          type: object
          properties:
            position:
              type: array
              items:
                type: number
            terminal:
              type: array
              items:
                type: number
            input:
              type: array
              items:
                type: number
        error_bound:
          type: string
        linearization:
          type: string
        qp_solver:
          type: string
        passive_safety:
          $ref: "#/components/schemas/PassiveSafety"
        footprint:
          $ref: "#/components/schemas/Footprint"
        acceleration_limits:
          $ref: "#/components/schemas/AccelerationLimits"
    Scenario:
      description: A thesis preset with its full parameters; a session request with `scenario` set to its name starts from these.
      type: object
      required: [name, description, source, initial_state, reference, walls, config, duration, measurement]
      properties:
        name:
          $ref: "#/components/schemas/ScenarioName"
        description:
          type: string
        source:
          description: Where in the thesis it comes from (e.g. "Table 6.3").
          type: string
        initial_state:
          $ref: "#/components/schemas/Zonotope"
        reference:
          description: The goal (with a `path`, its last waypoint).
          type: array
          items:
            type: number
          minItems: 2
          maxItems: 2
        path:
          description: The waypoints the preset follows (absent for one reference).
          $ref: "#/components/schemas/Path"
        walls:
          type: object
          required: [x_min, x_max, y_min, y_max]
          properties:
            x_min:
              type: [number, "null"]
            x_max:
              type: [number, "null"]
            y_min:
              type: [number, "null"]
            y_max:
              type: [number, "null"]
        obstacles:
          description: The preset's obstacles (absent when it has none).
          type: array
          items:
            $ref: "#/components/schemas/Obstacle"
        config:
          $ref: "#/components/schemas/ScenarioConfig"
        duration:
          description: s.
          type: number
        measurement:
          type: object
          properties:
            generators:
              type: array
              items:
                type: array
                items:
                  type: number
            update:
              type: string
