#!/usr/bin/env bash
# Contract fuzzing: schemathesis against the served openapi.yaml.
#
# Builds and starts `zonoplan serve` on free loopback ports, waits for /healthz, runs
# `st run http://127.0.0.1:PORT/openapi.yaml` with every check, a fixed seed and a bounded
# number of examples, stops the server and exits non-zero on any failure (with the curl
# reproduction that schemathesis prints).
#
# Environment (all optional):
#   ZONOPLAN_BIN       the binary to serve (default: build target/debug/zonoplan)
#   ST_SEED            hypothesis seed (default 42)
#   ST_MAX_EXAMPLES    examples per operation and phase (default 150)
#   ST_EXTRA_ARGS      more `st run` flags, e.g. "--continue-on-failure" to list every
#                      failure rather than the first of each kind
set -euo pipefail

cd "$(dirname "$0")/.."
ROOT=$(pwd)
SEED=${ST_SEED:-42}
MAX_EXAMPLES=${ST_MAX_EXAMPLES:-150}

log() { printf 'schemathesis.sh: %s\n' "$*" >&2; }

if ! command -v st >/dev/null 2>&1 || ! python3 -c 'import schemathesis' >/dev/null 2>&1; then
    log "installing schemathesis"
    python3 -m pip install -q schemathesis
fi
ST=$(command -v st || true)
if [ -z "$ST" ]; then
    ST="python3 -m schemathesis.cli"
fi

if [ -z "${ZONOPLAN_BIN:-}" ]; then
    # openapi.yaml is compiled in (include_str!), so a stale binary would serve a stale spec.
    cargo build --quiet --bin zonoplan
    ZONOPLAN_BIN="$ROOT/target/debug/zonoplan"
fi

# shellcheck source=.ci/serve_lib.sh
. "$ROOT/.ci/serve_lib.sh"

# A 10 s compute budget (default 30 s) bounds the cost of any request that slips past the
# work cap in the hooks below. `--checks all` turns on max_response_time (10 s by default);
# it is set to 25 s instead: the server must answer within its budget (a 504 when the work
# does not fit), and 10 s would flag a documented 504 that took 10.02 s on a loaded
# 2-core machine. Requests time out after 30 s.
start_server /healthz --budget-ms 10000

# Hooks: two rules of the API cannot be written in JSON Schema, so a schema-valid body can
# still (rightly) get 422: walls.x_min < walls.x_max (and y), and 1 <= round(duration / step)
# <= 10000 for a session, where step and duration may come from the named scenario. The
# hook repairs just those in *positive* cases, so positive_data_acceptance stays meaningful
# (every other schema-valid body must be accepted). It also caps a positive session at 100
# steps and at 500 steps times horizon (5 with include_plans, whose whole-JSON reply is
# limited to 8 MiB) so that the run stays bounded (at 1000, a 16-step N = 59 `tight` session
# toward far waypoints took the debug build past its 10 s budget on the loaded CI machine). Obstacles, per-step references and paths
# have rules of their own (a convex,
# non-degenerate polygon, a non-zero normal, a start set clear of every obstacle, a reference
# list of exactly N points, not both `reference` and `path`): positive cases get each
# obstacle moved far from the start set (keeping its kind and vertex count) and the rest
# fitted. Negative cases are sent as generated.
#
# The NDJSON alternative of POST /v1/sessions: schemathesis never asks for it, so the hook
# sends about half of the positive session cases with `Accept: application/x-ndjson`
# (chosen by a CRC of the body, so a seed still reproduces the run), and a check validates
# every line against SessionStreamLine (steps k = 0, 1, ... in order, then the summary whose
# metrics.steps counts them, or a last `{"error": problem}` line). The NDJSON deserializer
# hands the built-in schema check the last line, since the spec's schema is one line's.
mkdir -p "$WORK/hooks"
cat >"$WORK/hooks/zonoplan_hooks.py" <<'EOF'
import copy
import json
import math
import zlib

import jsonschema
import schemathesis

NDJSON = "application/x-ndjson"

# step (s) and duration (s) of the presets in scenarios/scenarios.json
SCENARIOS = {
    "default": (0.1, 3.0),
    "wall-0.15": (0.1, 3.0),
    "wall-0.19": (0.1, 3.0),
    "no-wall": (0.1, 3.0),
    "horizon6-wall-0.15": (0.1, 3.0),
    "horizon6-wall-0.19": (0.1, 3.0),
    "horizon6-wall-0.22": (0.1, 3.0),
    "horizon6-no-wall": (0.1, 3.0),
    "uncertainty-0.05": (0.1, 3.0),
    "uncertainty-0.005": (0.1, 3.0),
    "step-0.05": (0.05, 3.0),
    "step-0.2": (0.2, 3.0),
    "actuation-wall-0.15": (0.1, 5.0),
    "actuation-wall-0.19": (0.1, 5.0),
    "actuation-wall-0.22": (0.1, 5.0),
    "actuation-no-wall": (0.1, 5.0),
    "diagonal-wall": (0.1, 8.0),
    "slalom": (0.1, 10.0),
    "doorway": (0.1, 8.0),
    "disc-field": (0.1, 8.0),
    "crossing": (0.1, 8.0),
    "thin-wall": (0.1, 8.0),
    "thin-wall-waypoints": (0.1, 14.0),
    "thin-post": (0.1, 8.0),
    "sweeping-bar": (0.1, 10.0),
    "passive-wall": (0.1, 3.0),
    "passive-crossing": (0.1, 8.0),
    "path-speed": (0.1, 8.0),
    "diff-drive-discs": (0.1, 25.0),
    "ackermann-turn": (0.1, 10.0),
    "omni-doorway": (0.1, 10.0),
    "dynamic-discs": (0.1, 16.0),
}
# The presets planned with passive safety (its rows refuse `thesis` and `riccati`).
PASSIVE_PRESETS = {"passive-wall", "passive-crossing"}
# Positive cases with passive safety: at most this many QP rows of it (the server's limit
# is 5000), and a session of at most this many steps (its steps cost more).
PASSIVE_ROWS = 400
PASSIVE_SESSION_STEPS = 5
NO_WALL = 1e20


def _is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _order_walls(walls):
    if not isinstance(walls, dict):
        return
    for lo, hi in (("x_min", "x_max"), ("y_min", "y_max")):
        a, b = walls.get(lo), walls.get(hi)
        if not (_is_number(a) and _is_number(b)) or abs(a) >= NO_WALL or abs(b) >= NO_WALL:
            continue
        if a > b:
            walls[lo], walls[hi] = b, a
        elif a == b:
            walls[lo] = None


def _bound_steps(body):
    scenario = body.get("scenario") or "default"
    if scenario not in SCENARIOS:
        return
    step, duration = SCENARIOS[scenario]
    config = body.get("config")
    if isinstance(config, dict) and config.get("step") is not None:
        step = config["step"]
    if body.get("duration") is not None:
        duration = body["duration"]
    if not (_is_number(step) and 1e-4 <= step <= 1 and _is_number(duration) and duration > 0):
        return
    # The work of a session grows with K * N: cap it so that a debug-built server on a
    # shared 2-core machine answers well within its 10 s budget (a 504 past the budget is
    # documented and right, but schemathesis counts every 5xx as a server error).
    n = config.get("horizon") if isinstance(config, dict) else None
    n = int(n) if _is_number(n) and 1 <= n <= 64 else DEFAULT_HORIZON
    cap = 5 if body.get("include_plans") is True else min(100, max(5, SESSION_WORK // n))
    k = math.floor(duration / step + 0.5)
    if not 1 <= k <= cap:
        k = min(max(k, 1), cap)
        body["duration"] = step * k
        k = math.floor(body["duration"] / step + 0.5)
    # failure.at_step must lie below K (a whole-number float such as 3.0 counts as an integer).
    failure = body.get("failure")
    at_step = failure.get("at_step") if isinstance(failure, dict) else None
    if _is_number(at_step) and float(at_step).is_integer() and k >= 1:
        failure["at_step"] = min(int(at_step), k - 1)


# Obstacles of positive cases: far from the start set, FAR m from its centre on each axis
# (more than 64 generators of at most 1e3 m can reach, and more than 100 steps of at most
# 1 s at 100 m/s can move an obstacle), still within the 1e6 m coordinate limit.
FAR = 5e5
# Steps times horizon of a positive session case (see _bound_steps).
SESSION_WORK = 500
OBSTACLE_SIZE = 10.0
DEFAULT_HORIZON = 4


def _centre(body, key):
    s = body.get(key)
    c = s.get("center") if isinstance(s, dict) else None
    if isinstance(c, list) and len(c) >= 2 and all(_is_number(x) for x in c[:2]):
        return c[0], c[1]
    # A session without initial_state starts from its scenario's, at the origin.
    return 0.0, 0.0


def _away(c):
    return c - FAR if c >= 0 else c + FAR


def _placed(o, far, t):
    """Where an obstacle must be given so that it is at `far` at time t; drops a velocity
    that would need a position beyond the coordinate limit."""
    v = o.get("velocity")
    if isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v):
        base = (far[0] - v[0] * t, far[1] - v[1] * t)
        if max(abs(base[0]), abs(base[1])) <= 9e5:
            return base
        o["velocity"] = None
    return far


def _repair_obstacles(body, centre_key, t):
    obstacles = body.get("obstacles")
    if not isinstance(obstacles, list):
        return
    cx, cy = _centre(body, centre_key)
    far = (_away(cx), _away(cy))
    for o in obstacles:
        if not isinstance(o, dict):
            continue
        kind = o.get("kind")
        if kind == "half_plane":
            # The obstacle x < cx - FAR (or x > cx + FAR): |offset| <= FAR.
            o["normal"] = [-1, 0] if cx >= 0 else [1, 0]
            o["offset"] = FAR - cx if cx >= 0 else cx + FAR
        elif kind == "polygon":
            vertices = o.get("vertices")
            n = min(max(len(vertices), 3), 64) if isinstance(vertices, list) else 3
            px, py = _placed(o, far, t)
            o["vertices"] = [
                [px + OBSTACLE_SIZE * math.cos(2 * math.pi * i / n),
                 py + OBSTACLE_SIZE * math.sin(2 * math.pi * i / n)]
                for i in range(n)
            ]
        elif kind == "disc":
            o["center"] = list(_placed(o, far, t))
            r = o.get("radius")
            o["radius"] = min(r, OBSTACLE_SIZE) if _is_number(r) and r > 0 else OBSTACLE_SIZE


def _repair_world(body, path):
    if path == "/v1/sessions":
        _repair_obstacles(body, "initial_state", 0.0)
        if body.get("reference") is not None and body.get("path") is not None:
            body["reference"] = None
        return
    t = body.get("time")
    _repair_obstacles(body, "state", t if _is_number(t) else 0.0)
    reference = body.get("reference")
    if isinstance(reference, list) and reference and all(isinstance(p, list) for p in reference):
        config = body.get("config")
        n = config.get("horizon") if isinstance(config, dict) else None
        n = int(n) if _is_number(n) and 1 <= n <= 64 else DEFAULT_HORIZON
        body["reference"] = (reference + [reference[-1]] * n)[:n]


# Positive propagate and verify cases: the rules the spec states in words. A CCG's block
# sizes add up to its generators (the columns are split among the given blocks), each
# constraint row has one entry per generator and the vector one per row, and b = 0 (xi = 0
# is feasible, so the set is never empty); omega_min <= omega_max; and directions are capped
# at 32 (directions x sets <= 8192 holds then), which also bounds the run.
PROPAGATE_DIRECTIONS = 32
# Samples of a positive verify case: samples x (half-spaces of the sets) stays below the
# 1e9 limit for any horizon and state (about 4e6 half-spaces at N = 64 with 64 generators).
VERIFY_SAMPLES = 100


def _repair_ccg(s):
    if not isinstance(s, dict):
        return
    gens = s.get("generators")
    n = len(gens) if isinstance(gens, list) else 0
    blocks = s.get("blocks")
    if isinstance(blocks, list) and all(isinstance(b, dict) for b in blocks):
        if n == 0:
            s["blocks"] = []
        elif not blocks:
            s["blocks"] = None
        else:
            blocks = blocks[:n]
            for b in blocks[:-1]:
                b["size"] = 1
            blocks[-1]["size"] = n - (len(blocks) - 1)
            s["blocks"] = blocks
    k = s.get("constraints")
    if isinstance(k, dict) and isinstance(k.get("matrix"), list):
        rows = [r for r in k["matrix"] if isinstance(r, list)]
        k["matrix"] = [(r + [0] * n)[:n] for r in rows]
        k["vector"] = [0] * len(rows)


def _repair_propagate(body):
    _repair_ccg(body.get("position_set"))
    u = body.get("input")
    if isinstance(u, dict):
        w = u.get("angular_velocity")
        if isinstance(w, list) and len(w) == 2 and all(_is_number(x) for x in w):
            u["angular_velocity"] = sorted(w)
    d = body.get("directions")
    body["directions"] = min(d, PROPAGATE_DIRECTIONS) if isinstance(d, int) else PROPAGATE_DIRECTIONS


def _repair_verify(body):
    _order_walls(body.get("walls"))
    s = body.get("samples")
    body["samples"] = min(s, VERIFY_SAMPLES) if isinstance(s, int) else VERIFY_SAMPLES


def _repair_passive(body, path):
    """Passive safety in a positive case: only where the spec allows it (`sound` or `tight`,
    a solver other than `riccati`), with few enough rows for a debug build's budget; a
    session with it on is kept short."""
    config = body.get("config")
    config = config if isinstance(config, dict) else None
    passive = config.get("passive_safety") if config else None
    preset = path == "/v1/sessions" and (body.get("scenario") or "default") in PASSIVE_PRESETS
    on = (isinstance(passive, dict) and passive.get("enabled") is not False) or (
        preset and not (isinstance(passive, dict) and passive.get("enabled") is False))
    if not on:
        return
    refused = config is not None and (
        config.get("error_bound") == "thesis" or config.get("qp_solver") == "riccati")
    n = config.get("horizon") if config else None
    n = int(n) if _is_number(n) and 1 <= n <= 64 else (6 if preset else DEFAULT_HORIZON)
    step = config.get("step") if config else None
    step = step if _is_number(step) and 1e-4 <= step <= 1 else 0.1
    t = passive.get("horizon") if isinstance(passive, dict) else None
    m = math.ceil(t / step - 1e-9) if _is_number(t) and t > 0 else n
    obstacles = body.get("obstacles")
    k = len(obstacles) if isinstance(obstacles, list) else (1 if preset else 0)
    rows = (n + 1) * (4 * (m + 1) + 2 * k * m) + n * (4 * m + 2 * k * m) + k * (n + 1)
    if refused or rows > PASSIVE_ROWS or m > 64:
        if config is None:
            body["config"] = config = {}
        config["passive_safety"] = {"enabled": False}
        return
    if path == "/v1/sessions":
        duration = body.get("duration")
        if not _is_number(duration) or duration <= 0 or duration / step > PASSIVE_SESSION_STEPS:
            body["duration"] = step * PASSIVE_SESSION_STEPS
        body["include_plans"] = False


def _repair_body_and_limits(body):
    """A footprint and acceleration limits as the spec states them in words: a convex
    polygon (here a small regular one with the generated count of vertices), a disc of at
    most 1 m; a_min <= 0 <= a_max; no acceleration rows for a named `riccati` solver."""
    config = body.get("config")
    if not isinstance(config, dict):
        return
    f = config.get("footprint")
    if isinstance(f, dict):
        if f.get("kind") == "polygon":
            v = f.get("vertices")
            n = min(max(len(v), 3), 32) if isinstance(v, list) else 4
            f["vertices"] = [[0.01 * math.cos(2 * math.pi * i / n),
                              0.01 * math.sin(2 * math.pi * i / n)] for i in range(n)]
            f.pop("radius", None)
        elif f.get("kind") == "disc":
            r = f.get("radius")
            f["radius"] = min(r, 1.0) if _is_number(r) and r > 0 else 0.01
            f.pop("vertices", None)
        else:
            f.pop("radius", None)
            f.pop("vertices", None)
    a = config.get("acceleration_limits")
    if isinstance(a, dict):
        lin = a.get("linear")
        if isinstance(lin, list) and len(lin) == 2 and all(_is_number(x) for x in lin):
            a["linear"] = [min(min(lin), 0), max(max(lin), 0)]
        if config.get("qp_solver") == "riccati":
            config["acceleration_limits"] = None
    a = config.get("acceleration_limits")
    brakes = isinstance(a, dict) and isinstance(a.get("linear"), list) and \
        len(a["linear"]) == 2 and _is_number(a["linear"][0]) and a["linear"][0] < 0
    p = config.get("passive_safety")
    if isinstance(p, dict) and isinstance(p.get("failures"), list) and not brakes:
        kept = [f for f in p["failures"] if f != "brake"]
        p["failures"] = kept or None


def _repair_inputs_and_model(body):
    """Input bounds and a model as the spec states them in words: lower <= upper
    componentwise; an ackermann model's u* an input its steering allows (|w*| <= |v*| tan
    max_steering / wheelbase), and no steering rows for a named `riccati` solver."""
    config = body.get("config")
    if not isinstance(config, dict):
        return
    b = config.get("input_bounds")
    if isinstance(b, dict):
        lo, hi = b.get("lower"), b.get("upper")
        if isinstance(lo, list) and isinstance(hi, list) and len(lo) == len(hi) == 2 and \
                all(_is_number(x) for x in lo + hi):
            b["lower"], b["upper"] = [min(x, y) for x, y in zip(lo, hi)], \
                [max(x, y) for x, y in zip(lo, hi)]
    m = config.get("model")
    if not (isinstance(m, dict) and m.get("kind") == "ackermann"):
        return
    if config.get("qp_solver") == "riccati":
        config["model"] = None
        return
    wheelbase, steering = m.get("wheelbase"), m.get("max_steering")
    if not (_is_number(wheelbase) and _is_number(steering) and wheelbase > 0):
        return
    op = config.get("operating_point")
    u = op.get("input") if isinstance(op, dict) else None
    if isinstance(u, list) and len(u) == 2 and all(_is_number(x) for x in u):
        w = abs(u[0]) * math.tan(steering) / wheelbase
        u[1] = max(-w, min(w, u[1])) * (1 - 1e-9)


# The motion models of docs/motion-models.md: their presets, and the states and inputs of
# the models planned by core::generic (which refuse the unicycle's own fields).
MODEL_PRESETS = {"omni-doorway": "omni", "dynamic-discs": "unicycle_dynamic"}
MODEL_SIZES = {"omni": (3, 3), "unicycle_dynamic": (5, 2)}
MODEL_HORIZON = 20


def _fit(v, n, fill):
    return (list(v) + [fill] * n)[:n] if isinstance(v, list) else v


def _fit_set(z, n):
    if not isinstance(z, dict):
        return
    if isinstance(z.get("center"), list):
        z["center"] = _fit(z["center"], n, 0.0)
    if isinstance(z.get("generators"), list):
        z["generators"] = [_fit(g, n, 0.0) for g in z["generators"] if isinstance(g, list)]


def _repair_motion_model(body, path):
    """A model's rules the spec states in words: the state set and the inputs sized for the
    model, no unicycle-only fields for `omni` and `unicycle_dynamic`, a state range with
    min < max; `POST /v1/verify` takes the unicycle and ackermann models only, and a
    unicycle's session does not start from a motion-model preset."""
    config = body.get("config")
    model = config.get("model") if isinstance(config, dict) else None
    given = model.get("kind") if isinstance(model, dict) else None
    preset = MODEL_PRESETS.get(body.get("scenario") or "default") if path == "/v1/sessions" else None
    kind = given or preset
    if path == "/v1/verify" or kind not in MODEL_SIZES:
        if kind in MODEL_SIZES:
            config["model"] = None
        if preset:
            body["scenario"] = "default"
        for key in ("state", "initial_state"):
            _fit_set(body.get(key), 3)
        if path == "/v1/sessions":
            m = body.get("measurement")
            if isinstance(m, dict) and isinstance(m.get("generators"), list):
                m["generators"] = [_fit(g, 3, 0.0) for g in m["generators"] if isinstance(g, list)]
        if isinstance(config, dict):
            a = config.get("acceleration_limits")
            if isinstance(a, dict):
                a["lateral"] = None
            b = config.get("input_bounds")
            if isinstance(b, dict):
                lo, hi = _fit(b.get("lower"), 2, 0.0), _fit(b.get("upper"), 2, 0.0)
                if isinstance(lo, list) and isinstance(hi, list) and \
                        all(_is_number(x) for x in lo + hi):
                    lo, hi = [min(x, y) for x, y in zip(lo, hi)], \
                        [max(x, y) for x, y in zip(lo, hi)]
                b["lower"], b["upper"] = lo, hi
            w = config.get("weights")
            if isinstance(w, dict):
                w["input"] = _fit(w.get("input"), 2, 1.0)
            op = config.get("operating_point")
            if isinstance(op, dict):
                op["input"] = _fit(op.get("input"), 2, 0.0)
        if isinstance(body.get("warm_start"), list):
            body["warm_start"] = [_fit(u, 2, 0.0) for u in body["warm_start"]]
        return
    nx, nu = MODEL_SIZES[kind]
    if not isinstance(config, dict):
        body["config"] = config = {}
    for key in ("input_limits", "passive_safety"):
        config[key] = None
    a = config.get("acceleration_limits")
    if kind != "omni":
        config["acceleration_limits"] = None
    elif isinstance(a, dict):
        lat = a.get("lateral")
        if isinstance(lat, list) and len(lat) == 2 and all(_is_number(x) for x in lat):
            a["lateral"] = [min(min(lat), 0), max(max(lat), 0)]
    if config.get("error_bound") == "thesis":
        config["error_bound"] = None
    if config.get("linearization") not in (None, "current"):
        config["linearization"] = None
    if config.get("qp_solver") not in (None, "auto", "active_set"):
        config["qp_solver"] = None
    op = config.get("operating_point")
    if isinstance(op, dict):
        op["state"] = None
        op["input"] = _fit(op.get("input"), nu, 0.0)
    b = config.get("input_bounds")
    if isinstance(b, dict):
        lo, hi = _fit(b.get("lower"), nu, -1.0), _fit(b.get("upper"), nu, 1.0)
        if isinstance(lo, list) and isinstance(hi, list) and all(_is_number(x) for x in lo + hi):
            lo, hi = [min(x, y) for x, y in zip(lo, hi)], [max(x, y) for x, y in zip(lo, hi)]
        b["lower"], b["upper"] = lo, hi
    w = config.get("weights")
    if isinstance(w, dict) and isinstance(w.get("input"), list):
        w["input"] = [x if _is_number(x) and x > 0 else 1.0 for x in _fit(w["input"], nu, 1.0)]
    if isinstance(model, dict):
        model["wheelbase"] = None
        model["max_steering"] = None
        for key in ("heading", "speed", "yaw_rate"):
            r = model.get(key)
            if kind == "omni" and key != "heading":
                model.pop(key, None)
            elif isinstance(r, list) and len(r) == 2 and all(_is_number(x) for x in r):
                lo, hi = min(r), max(r)
                model[key] = [lo, hi if hi > lo else lo + 1.0]
    # A horizon the debug build plans within its budget over a whole session; a plan's
    # per-step references were fitted to the unicycle's default N = 4 (`_repair_world`).
    if not _is_number(config.get("horizon")):
        config["horizon"] = MODEL_HORIZON if path == "/v1/sessions" else DEFAULT_HORIZON
    if path == "/v1/plan":
        body.pop("previous_input", None)
        _fit_set(body.get("state"), nx)
        if isinstance(body.get("warm_start"), list):
            body["warm_start"] = [_fit(u, nu, 0.0) for u in body["warm_start"]]
        return
    # A session: the given start and G_M sized for the model (a preset of another model's
    # are extended by the server, v = w = 0).
    _fit_set(body.get("initial_state"), nx)
    m = body.get("measurement")
    if isinstance(m, dict) and isinstance(m.get("generators"), list):
        m["generators"] = [_fit(g, nx, 0.0) for g in m["generators"] if isinstance(g, list)]


@schemathesis.hook
def map_case(ctx, case):
    meta = case.meta
    if meta is None or not meta.generation.mode.is_positive or not isinstance(case.body, dict):
        return case
    # Generated cases can share nested objects (the coverage phase derives many from one
    # template): repair a copy, so one case's repair does not reach into another's body.
    case.body = copy.deepcopy(case.body)
    path = case.operation.path
    if path in ("/v1/plan", "/v1/sessions"):
        _order_walls(case.body.get("walls"))
    if path in ("/v1/plan", "/v1/sessions", "/v1/verify"):
        _repair_world(case.body, path)
    if path == "/v1/propagate":
        _repair_propagate(case.body)
    if path == "/v1/verify":
        _repair_verify(case.body)
    if path in ("/v1/plan", "/v1/sessions", "/v1/verify"):
        _repair_passive(case.body, path)
        _repair_body_and_limits(case.body)
        _repair_inputs_and_model(case.body)
        _repair_motion_model(case.body, path)
    if path == "/v1/sessions":
        _bound_steps(case.body)
        if zlib.crc32(json.dumps(case.body, sort_keys=True).encode()) % 2:
            case.headers = {**(case.headers or {}), "Accept": NDJSON}
    return case


def _lines(content):
    return [json.loads(line) for line in content.decode("utf-8").splitlines() if line.strip()]


@schemathesis.deserializer(NDJSON)
def ndjson_last_line(ctx, response):
    lines = _lines(response.content)
    if not lines:
        raise ValueError("an empty NDJSON stream")
    return lines[-1]


_VALIDATORS = {}


def _validator(raw, name):
    key = (id(raw), name)
    if key not in _VALIDATORS:
        schema = {"$ref": f"#/components/schemas/{name}", "components": raw["components"]}
        _VALIDATORS[key] = jsonschema.Draft202012Validator(schema)
    return _VALIDATORS[key]


@schemathesis.check
def ndjson_stream_conformance(ctx, response, case):
    content_type = ",".join(response.headers.get("content-type", []))
    if response.status_code != 200 or not content_type.startswith(NDJSON):
        return None
    raw = case.operation.schema.raw_schema
    lines = _lines(response.content)
    if not lines:
        raise AssertionError("the NDJSON stream is empty")
    for i, line in enumerate(lines):
        errors = sorted(_validator(raw, "SessionStreamLine").iter_errors(line), key=str)
        if errors:
            raise AssertionError(f"NDJSON line {i} does not match SessionStreamLine: {errors[0].message}")
    *steps, last = lines
    step = _validator(raw, "SessionStep")
    for i, line in enumerate(steps):
        if not step.is_valid(line) or line["k"] != i:
            raise AssertionError(f"NDJSON line {i} is not step k = {i}: {json.dumps(line)[:200]}")
    if "error" in last:
        return None
    if not _validator(raw, "SessionSummary").is_valid(last):
        raise AssertionError(f"the last NDJSON line is not the summary: {json.dumps(last)[:200]}")
    if last["metrics"]["steps"] != len(steps):
        raise AssertionError(f"metrics.steps = {last['metrics']['steps']} but {len(steps)} step lines")
    return None
EOF

cd "$WORK"
set +e
# $ST and $ST_EXTRA_ARGS are word-split on purpose.
# shellcheck disable=SC2086
PYTHONPATH="$WORK/hooks" SCHEMATHESIS_HOOKS=zonoplan_hooks \
    timeout 1800 $ST run "$BASE/openapi.yaml" \
    --checks all \
    --max-examples "$MAX_EXAMPLES" \
    --seed "$SEED" \
    --workers 1 \
    --request-timeout 30 \
    --max-response-time 25 \
    --generation-database none \
    --no-color \
    ${ST_EXTRA_ARGS:-}
STATUS=$?
set -e

if ! kill -0 "$SERVER_PID" 2>/dev/null; then
    log "the server died during the run:"
    tail -50 "$WORK/server.log" >&2
    STATUS=1
fi
if [ "$STATUS" -ne 0 ]; then
    log "schemathesis failed (exit $STATUS); server log tail:"
    tail -20 "$WORK/server.log" >&2
fi
exit "$STATUS"
