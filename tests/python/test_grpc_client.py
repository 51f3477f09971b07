"""zonoplan's gRPC API as a real client in another language sees it.

The stubs are generated from ``proto/`` at test time (grpc_tools.protoc into a temporary
directory), so a proto that no longer matches the server shows up here. The server is the
built binary (env ``ZONOPLAN_BIN``, default ``target/debug/zonoplan``), started on free
loopback ports, polled on ``grpc.health.v1.Health/Check`` until SERVING, and stopped with
SIGTERM at the end, when it must exit 0.

Run with ``bash .ci/python_grpc.sh`` (or ``python3 -m pytest -q tests/python`` after
``cargo build``).
"""

from __future__ import annotations

import importlib
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import grpc
import pytest
from google.rpc import error_details_pb2
from grpc_health.v1 import health_pb2, health_pb2_grpc
from grpc_status import rpc_status

REPO = Path(__file__).resolve().parents[2]
PROTO_DIR = REPO / "proto"
REQUESTS_DIR = REPO / "examples" / "requests"
PROTO_FILE = PROTO_DIR / "zonoplan" / "v1" / "planner.proto"

STARTUP_TIMEOUT_S = 60.0
SHUTDOWN_TIMEOUT_S = 30.0
RPC_TIMEOUT_S = 60.0

# The default scenario's state (thesis Table 6.1).
THETA0 = 1.2566370614359172
DEFAULT_CENTER = [0.0, 0.0, THETA0]
DEFAULT_GENERATORS = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
DEFAULT_REFERENCE = [0.15, 2.0]
DEFAULT_X_MAX = 0.22
HORIZON = 4
SCENARIO_COUNT = 32


# --------------------------------------------------------------------------------------
# Fixtures: generated stubs, the server process, a channel.
# --------------------------------------------------------------------------------------


class Stubs:
    """The generated modules: ``pb`` (messages) and ``grpc`` (service stubs)."""

    def __init__(self, pb, pb_grpc):
        self.pb = pb
        self.grpc = pb_grpc


@pytest.fixture(scope="session")
def stubs(tmp_path_factory) -> Stubs:
    out = tmp_path_factory.mktemp("zonoplan_stubs")
    cmd = [
        sys.executable,
        "-m",
        "grpc_tools.protoc",
        f"-I{PROTO_DIR}",
        f"--python_out={out}",
        f"--grpc_python_out={out}",
        str(PROTO_FILE),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert done.returncode == 0, f"protoc failed ({done.returncode}):\n{done.stderr}"
    generated = out / "zonoplan" / "v1"
    assert (generated / "planner_pb2.py").is_file(), sorted(out.rglob("*"))
    assert (generated / "planner_pb2_grpc.py").is_file(), sorted(out.rglob("*"))
    # planner_pb2_grpc imports `zonoplan.v1.planner_pb2`, so the root goes on sys.path.
    sys.path.insert(0, str(out))
    importlib.invalidate_caches()
    pb = importlib.import_module("zonoplan.v1.planner_pb2")
    pb_grpc = importlib.import_module("zonoplan.v1.planner_pb2_grpc")
    return Stubs(pb, pb_grpc)


def _binary() -> Path:
    raw = os.environ.get("ZONOPLAN_BIN", "target/debug/zonoplan")
    path = Path(raw)
    if not path.is_absolute():
        path = REPO / path
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(
            f"server binary {path} not found or not executable: run `cargo build` "
            "or set ZONOPLAN_BIN"
        )
    return path


def _free_ports(n: int) -> list[int]:
    """n distinct free loopback ports (held open together so they differ)."""
    socks = []
    try:
        for _ in range(n):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _log_tail(path: Path, lines: int = 40) -> str:
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return "<no log>"
    return "\n".join(text.splitlines()[-lines:])


class Server:
    def __init__(self, proc: subprocess.Popen, http_port: int, grpc_port: int, log: Path):
        self.proc = proc
        self.http_port = http_port
        self.grpc_port = grpc_port
        self.log = log

    @property
    def grpc_target(self) -> str:
        return f"127.0.0.1:{self.grpc_port}"

    def url(self, path: str) -> str:
        return f"http://127.0.0.1:{self.http_port}{path}"


def _wait_serving(proc: subprocess.Popen, target: str, deadline: float) -> str | None:
    """Polls Health/Check until SERVING; returns None when serving, else why not."""
    why = "no answer yet"
    with grpc.insecure_channel(target) as channel:
        health = health_pb2_grpc.HealthStub(channel)
        while time.monotonic() < deadline:
            if proc.poll() is not None:
                return f"server exited early with status {proc.returncode}"
            try:
                reply = health.Check(health_pb2.HealthCheckRequest(service=""), timeout=1.0)
                if reply.status == health_pb2.HealthCheckResponse.SERVING:
                    return None
                why = f"health status {reply.status}"
            except grpc.RpcError as e:
                why = f"health check: {e.code()}"
            time.sleep(0.1)
    return f"not SERVING within {STARTUP_TIMEOUT_S} s ({why})"


def start_server(logdir: Path, extra_args: tuple[str, ...] = (), env: dict | None = None) -> Server:
    """`zonoplan serve` on two free loopback ports with `extra_args`, once Health/Check says
    SERVING. The free ports could be taken between probing and binding: tries a few times."""
    binary = _binary()
    failures = []
    for attempt in range(3):
        http_port, grpc_port = _free_ports(2)
        log = logdir / f"server-{attempt}.log"
        with open(log, "wb") as out:
            proc = subprocess.Popen(
                [
                    str(binary),
                    "serve",
                    "--http",
                    f"127.0.0.1:{http_port}",
                    "--grpc",
                    f"127.0.0.1:{grpc_port}",
                    *extra_args,
                ],
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=subprocess.STDOUT,
                cwd=REPO,
                env={**os.environ, "NO_COLOR": "1", **(env or {})},
            )
        why = _wait_serving(
            proc, f"127.0.0.1:{grpc_port}", time.monotonic() + STARTUP_TIMEOUT_S
        )
        if why is None:
            return Server(proc, http_port, grpc_port, log)
        failures.append(f"attempt {attempt}: {why}\n{_log_tail(log)}")
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    pytest.fail("zonoplan serve did not start:\n" + "\n\n".join(failures))


def stop_server(srv: Server) -> None:
    """SIGTERM, then the clean exit 0 within SHUTDOWN_TIMEOUT_S."""
    proc = srv.proc
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=SHUTDOWN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            pytest.fail(
                f"server did not exit within {SHUTDOWN_TIMEOUT_S} s of SIGTERM:\n"
                + _log_tail(srv.log)
            )
    assert proc.returncode == 0, (
        f"server exited {proc.returncode} after SIGTERM (want 0):\n" + _log_tail(srv.log)
    )


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    srv = start_server(tmp_path_factory.mktemp("zonoplan_server"))
    try:
        yield srv
    finally:
        stop_server(srv)


@pytest.fixture(scope="session")
def channel(server):
    ch = grpc.insecure_channel(server.grpc_target)
    grpc.channel_ready_future(ch).result(timeout=STARTUP_TIMEOUT_S)
    yield ch
    ch.close()


@pytest.fixture(scope="session")
def planner(channel, stubs):
    return stubs.grpc.PlannerStub(channel)


# --------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------


def zonotope(pb, center, generators):
    return pb.Zonotope(
        center=list(center), generators=[pb.Vector(values=list(g)) for g in generators]
    )


def default_plan_request(pb, center=None, config=None):
    return pb.PlanRequest(
        state=zonotope(pb, DEFAULT_CENTER if center is None else center, DEFAULT_GENERATORS),
        reference=DEFAULT_REFERENCE,
        walls=pb.Walls(x_max=DEFAULT_X_MAX),
        config=config,
    )


def bad_request_of(err: grpc.RpcError):
    """The google.rpc.Status of a failed call and its decoded BadRequest details."""
    status = rpc_status.from_call(err)
    assert status is not None, (
        f"no grpc-status-details-bin trailer on {err.code()} {err.details()!r}"
    )
    assert status.code == grpc.StatusCode.INVALID_ARGUMENT.value[0], status
    found = []
    for detail in status.details:
        if detail.Is(error_details_pb2.BadRequest.DESCRIPTOR):
            br = error_details_pb2.BadRequest()
            assert detail.Unpack(br)
            found.append(br)
    assert found, f"no google.rpc.BadRequest among the details: {status.details}"
    return status, found


def assert_finite_zonotope(z, dim=3):
    assert len(z.center) == dim, z
    assert all(math.isfinite(c) for c in z.center), z
    for g in z.generators:
        assert len(g.values) == dim, z
        assert all(math.isfinite(x) for x in g.values), z


def assert_optimal_plan(reply, error_bound):
    assert reply.status == "optimal", reply.status
    assert reply.error_bound == error_bound
    assert len(reply.controls) == HORIZON
    for u in reply.controls:
        assert len(u.values) == 2, u
        assert all(math.isfinite(x) for x in u.values), u
    assert len(reply.predicted) == HORIZON + 1
    for z in reply.predicted:
        assert_finite_zonotope(z)
    # X_k itself is the first predicted set.
    assert list(reply.predicted[0].center) == pytest.approx(DEFAULT_CENTER, abs=1e-12)
    assert len(reply.model_error) == HORIZON + 1
    assert reply.HasField("cost") and math.isfinite(reply.cost)


# --------------------------------------------------------------------------------------
# Tests
# --------------------------------------------------------------------------------------


def test_health_check_serving(channel):
    health = health_pb2_grpc.HealthStub(channel)
    overall = health.Check(health_pb2.HealthCheckRequest(service=""), timeout=RPC_TIMEOUT_S)
    assert overall.status == health_pb2.HealthCheckResponse.SERVING
    planner = health.Check(
        health_pb2.HealthCheckRequest(service="zonoplan.v1.Planner"), timeout=RPC_TIMEOUT_S
    )
    assert planner.status == health_pb2.HealthCheckResponse.SERVING


def test_plan_default_state(planner, stubs):
    reply = planner.Plan(default_plan_request(stubs.pb), timeout=RPC_TIMEOUT_S)
    assert_optimal_plan(reply, "tight")
    # The wall x <= 0.22 holds for every predicted set (the plan is passively safe).
    for z in reply.predicted:
        x_extent = sum(abs(g.values[0]) for g in z.generators)
        assert z.center[0] + x_extent <= DEFAULT_X_MAX + 1e-9


def test_plan_among_obstacles_keeps_every_set_clear(planner, stubs):
    pb = stubs.pb
    req = default_plan_request(pb)
    # A half-plane at an angle: x - 0.25 y <= 0.05, which the first plan must respect.
    req.obstacles.append(pb.Obstacle(half_plane=pb.HalfPlane(normal=[1.0, -0.25], offset=0.05)))
    req.obstacles.append(
        pb.Obstacle(disc=pb.Disc(center=[-0.3, 0.6], radius=0.05, velocity=[0.1, 0.0]))
    )
    req.time = 0.5
    reply = planner.Plan(req, timeout=RPC_TIMEOUT_S)
    assert_optimal_plan(reply, "tight")
    norm = math.hypot(1.0, 0.25)
    for z in reply.predicted:
        support = sum(abs(g.values[0] - 0.25 * g.values[1]) for g in z.generators) / norm
        assert (z.center[0] - 0.25 * z.center[1]) / norm + support <= 0.05 / norm + 1e-9


def assert_invalid_argument_naming(call, field):
    """`call()` fails with INVALID_ARGUMENT whose BadRequest names `field`."""
    with pytest.raises(grpc.RpcError) as err:
        call()
    assert err.value.code() == grpc.StatusCode.INVALID_ARGUMENT
    _, bad_requests = bad_request_of(err.value)
    fields = [v.field for br in bad_requests for v in br.field_violations]
    assert field in fields, fields


def test_a_non_convex_polygon_is_invalid_argument_naming_its_vertices(planner, stubs):
    pb = stubs.pb
    req = default_plan_request(pb)
    bowtie = [pb.Vector(values=v) for v in ([1, 1], [2, 2], [2, 1], [1, 2])]
    req.obstacles.append(pb.Obstacle(polygon=pb.Polygon(vertices=bowtie)))
    assert_invalid_argument_naming(
        lambda: planner.Plan(req, timeout=RPC_TIMEOUT_S), "obstacles[0].vertices"
    )


def test_plan_thesis_error_bound(planner, stubs):
    pb = stubs.pb
    sound = planner.Plan(default_plan_request(pb), timeout=RPC_TIMEOUT_S)
    thesis = planner.Plan(
        default_plan_request(pb, config=pb.Config(error_bound="thesis")), timeout=RPC_TIMEOUT_S
    )
    assert_optimal_plan(thesis, "thesis")
    # The thesis's reading of Algorithm 1 gives a different (smaller) L_{k+1} than sound.
    assert thesis.model_error[1] != sound.model_error[1]


def test_qp_solver_is_named_and_an_unknown_one_is_invalid_argument(planner, stubs):
    pb = stubs.pb
    for asked in ("clarabel", "active_set"):
        reply = planner.Plan(
            default_plan_request(pb, config=pb.Config(qp_solver=asked)), timeout=RPC_TIMEOUT_S
        )
        assert_optimal_plan(reply, "tight")
        assert reply.solver.name == asked
    unknown = default_plan_request(pb, config=pb.Config(qp_solver="nope"))
    assert_invalid_argument_naming(
        lambda: planner.Plan(unknown, timeout=RPC_TIMEOUT_S), "config.qp_solver"
    )


def test_passive_safety_is_echoed_and_refused_under_thesis(planner, stubs):
    pb = stubs.pb
    passive = pb.PassiveSafety(failures=["stuck", "zero"], horizon=0.4)
    reply = planner.Plan(
        default_plan_request(pb, config=pb.Config(passive_safety=passive)),
        timeout=RPC_TIMEOUT_S,
    )
    assert_optimal_plan(reply, "tight")
    assert list(reply.passive_safety.failures) == ["zero", "stuck"]
    assert abs(reply.passive_safety.horizon - 0.4) < 1e-12
    # Off by default: the message is absent.
    plain = planner.Plan(default_plan_request(pb), timeout=RPC_TIMEOUT_S)
    assert not plain.HasField("passive_safety")
    refused = default_plan_request(
        pb, config=pb.Config(error_bound="thesis", passive_safety=pb.PassiveSafety())
    )
    assert_invalid_argument_naming(
        lambda: planner.Plan(refused, timeout=RPC_TIMEOUT_S), "config.passive_safety"
    )
    # A preset with it on streams its summary with the echo.
    events = list(
        planner.RunSession(
            pb.SessionRequest(scenario="passive-wall", duration=0.5), timeout=RPC_TIMEOUT_S
        )
    )
    summary = events[-1].summary
    assert list(summary.passive_safety.failures) == ["nominal", "zero", "stuck"]
    assert summary.metrics.violations == 0


def test_a_path_at_a_speed_from_python(planner, stubs):
    pb = stubs.pb
    # The preset lists its speed; its run reports how it followed the path.
    reply = planner.ListScenarios(pb.ListScenariosRequest(), timeout=RPC_TIMEOUT_S)
    preset = next(s for s in reply.scenarios if s.name == "path-speed")
    assert preset.path.HasField("speed") and preset.path.speed == pytest.approx(0.4)
    events = list(
        planner.RunSession(pb.SessionRequest(scenario="path-speed"), timeout=RPC_TIMEOUT_S)
    )
    metrics = events[-1].summary.metrics
    assert metrics.HasField("path") and metrics.path.HasField("time_to_path_end")
    assert 4.78 <= metrics.path.time_to_path_end <= 5.3
    assert 0 <= metrics.path.mean_path_distance <= metrics.path.max_path_distance
    # A session without a path has no path metrics; a speed of 0 is refused by name.
    short = pb.SessionRequest(scenario="default", duration=0.3)
    plain = list(planner.RunSession(short, timeout=RPC_TIMEOUT_S))
    assert not plain[-1].summary.metrics.HasField("path")
    bad = pb.SessionRequest(path=pb.Path(waypoints=[pb.Vector(values=[0.0, 1.0])], speed=0.0))
    assert_invalid_argument_naming(
        lambda: list(planner.RunSession(bad, timeout=RPC_TIMEOUT_S)), "path.speed"
    )


def test_omni_and_dynamic_models_from_python(planner, stubs):
    pb = stubs.pb
    # The omnidirectional base passes the doorway sideways: three inputs a step, its
    # heading within the preset's bound, nothing touched.
    events = list(
        planner.RunSession(pb.SessionRequest(scenario="omni-doorway"), timeout=RPC_TIMEOUT_S)
    )
    steps = [e.step for e in events[:-1]]
    assert all(len(s.control.values) == 3 for s in steps)
    assert all(abs(s.state.center[2]) <= 0.1 + 1e-9 for s in steps)
    metrics = events[-1].summary.metrics
    assert metrics.violations == 0 and metrics.infeasible_steps == 0
    assert metrics.min_position_error < 0.05
    # A plan of the dynamic unicycle: five states, (a, alpha) within the bounds given.
    dim = 5
    gens = [pb.Vector(values=[0.01 if i == j else 0.0 for i in range(dim)]) for j in range(dim)]
    model = pb.Model(
        kind="unicycle_dynamic",
        unicycle_dynamic=pb.UnicycleDynamicModel(speed=pb.StateRange(min=0.0, max=0.8)),
    )
    req = pb.PlanRequest(
        state=pb.Zonotope(center=[0.0, 0.0, 0.0, 0.5, 0.0], generators=gens),
        reference=[3.0, 1.0],
        config=pb.Config(
            horizon=10,
            model=model,
            input_bounds=pb.InputBounds(lower=[-1.0, -2.0], upper=[0.3, 2.0]),
        ),
    )
    reply = planner.Plan(req, timeout=RPC_TIMEOUT_S)
    assert reply.status == "optimal"
    assert len(reply.controls) == 10
    for u in reply.controls:
        assert -1.0 - 1e-9 <= u.values[0] <= 0.3 + 1e-9
        assert -2.0 - 1e-9 <= u.values[1] <= 2.0 + 1e-9
    # Every predicted set keeps v within [0, 0.8]: its centre and half-width in v.
    for z in reply.predicted[1:]:
        half = sum(abs(g.values[3]) for g in z.generators)
        assert z.center[3] + half <= 0.8 + 1e-7 and z.center[3] - half >= -1e-7
    # A model's fields of another model are INVALID_ARGUMENT naming them.
    req.config.model.CopyFrom(pb.Model(kind="omni", wheelbase=1.0))
    assert_invalid_argument_naming(
        lambda: planner.Plan(req, timeout=RPC_TIMEOUT_S), "config.model.wheelbase"
    )


def test_run_session_wall_015(planner, stubs):
    pb = stubs.pb
    events = list(
        planner.RunSession(pb.SessionRequest(scenario="wall-0.15"), timeout=RPC_TIMEOUT_S)
    )
    kinds = [e.WhichOneof("event") for e in events]
    assert kinds == ["step"] * 30 + ["summary"], kinds
    steps = [e.step for e in events[:-1]]
    assert [s.k for s in steps] == list(range(30))
    for s in steps:
        assert_finite_zonotope(s.state)
        assert len(s.control.values) == 2
        assert s.status == "optimal", (s.k, s.status)
    summary = events[-1].summary
    assert summary.HasField("metrics") and summary.HasField("final_state")
    assert_finite_zonotope(summary.final_state)
    assert summary.metrics.steps == 30
    assert summary.metrics.violations == 0
    assert summary.metrics.infeasible_steps == 0
    counts = summary.metrics.qp_solves_by_solver
    assert summary.metrics.qp_solves == counts.clarabel + counts.active_set > 0
    assert summary.metrics.qp_fallbacks == 0


def test_list_scenarios(planner, stubs):
    reply = planner.ListScenarios(stubs.pb.ListScenariosRequest(), timeout=RPC_TIMEOUT_S)
    names = [s.name for s in reply.scenarios]
    assert len(names) == SCENARIO_COUNT, names
    assert len(set(names)) == SCENARIO_COUNT, names
    assert {"default", "wall-0.15", "step-0.05"} <= set(names)
    default = next(s for s in reply.scenarios if s.name == "default")
    assert list(default.initial_state.center) == pytest.approx(DEFAULT_CENTER)
    assert list(default.reference) == pytest.approx(DEFAULT_REFERENCE)


def test_plan_nan_center_is_invalid_argument(planner, stubs):
    request = default_plan_request(stubs.pb, center=[0.0, 0.0, float("nan")])
    with pytest.raises(grpc.RpcError) as info:
        planner.Plan(request, timeout=RPC_TIMEOUT_S)
    err = info.value
    assert err.code() == grpc.StatusCode.INVALID_ARGUMENT, (err.code(), err.details())
    _, bad_requests = bad_request_of(err)
    fields = [v.field for br in bad_requests for v in br.field_violations]
    assert "state.center[2]" in fields, fields
    for br in bad_requests:
        for v in br.field_violations:
            assert v.description, v


def test_run_session_unknown_scenario_is_invalid_argument(planner, stubs):
    request = stubs.pb.SessionRequest(scenario="no-such-scenario")
    with pytest.raises(grpc.RpcError) as info:
        for _ in planner.RunSession(request, timeout=RPC_TIMEOUT_S):
            pass
    err = info.value
    assert err.code() == grpc.StatusCode.INVALID_ARGUMENT, (err.code(), err.details())
    _, bad_requests = bad_request_of(err)
    fields = [v.field for br in bad_requests for v in br.field_violations]
    assert "scenario" in fields, fields


def test_run_session_tiny_timeout_is_deadline_exceeded(planner, stubs, channel):
    pb = stubs.pb
    # 500 s at h = 0.05 s is 10 000 steps: far longer than 1 ms.
    request = pb.SessionRequest(scenario="step-0.05", duration=500.0)
    kinds = []
    started = time.monotonic()
    with pytest.raises(grpc.RpcError) as info:
        for event in planner.RunSession(request, timeout=0.001):
            kinds.append(event.WhichOneof("event"))
    elapsed = time.monotonic() - started
    err = info.value
    assert err.code() == grpc.StatusCode.DEADLINE_EXCEEDED, (err.code(), err.details())
    assert "summary" not in kinds
    assert elapsed < 10.0, elapsed
    # The server is unharmed and still answers.
    health = health_pb2_grpc.HealthStub(channel)
    reply = health.Check(health_pb2.HealthCheckRequest(service=""), timeout=RPC_TIMEOUT_S)
    assert reply.status == health_pb2.HealthCheckResponse.SERVING
    plan = planner.Plan(default_plan_request(pb), timeout=RPC_TIMEOUT_S)
    assert plan.status == "optimal"


# --------------------------------------------------------------------------------------
# Propagate (thesis section 5.2) and Verify
# --------------------------------------------------------------------------------------


def example_request(name):
    return json.loads((REQUESTS_DIR / f"{name}.json").read_text())


def ccg_message(pb, c):
    fields = dict(
        center=c["center"],
        generators=[pb.Vector(values=g) for g in c.get("generators", [])],
        blocks=[pb.Block(norm=b["norm"], size=b["size"]) for b in c.get("blocks", [])],
    )
    if c.get("constraints") is not None:
        fields["constraints"] = pb.Constraints(
            matrix=[pb.Vector(values=row) for row in c["constraints"]["matrix"]],
            vector=c["constraints"]["vector"],
        )
    return pb.Ccg(**fields)


def propagate_message(pb, r):
    """The JSON request of examples/requests as a PropagateRequest."""
    fields = dict(
        position_set=ccg_message(pb, r["position_set"]),
        heading=pb.Heading(**r["heading"]),
        step=r["step"],
    )
    if isinstance(r["input"], list):
        fields["known"] = pb.Vector(values=r["input"])
    else:
        fields["uncertain"] = pb.UncertainInput(**r["input"])
    for key in ("model", "directions"):
        if key in r:
            fields[key] = r[key]
    return pb.PropagateRequest(**fields)


def assert_finite_points(points):
    for p in points:
        assert len(p.values) == 2, p
        assert all(math.isfinite(x) for x in p.values), p


def test_propagate_fig5_4_bounding_box(planner, stubs):
    """Thesis Fig. 5.4: a disc of radius 0.05 m, heading pi/5 +- pi/10, v = 1 m/s,
    w = pi/4 rad/s, h = 0.5 s. The exact end positions are the disc plus the arc of
    radius r = 2 (v/w) sin(w h / 2) over the directions theta + w h / 2 in
    [0.1625 pi, 0.3625 pi] (first quadrant), so their bounding box is known in closed form."""
    pb = stubs.pb
    request = example_request("propagate_fig5_4")
    reply = planner.Propagate(propagate_message(pb, request), timeout=RPC_TIMEOUT_S)
    assert reply.model == "exact"
    assert not reply.HasField("envelope")
    assert len(reply.sets) == 1
    (s,) = reply.sets
    assert s.angular_velocity == pytest.approx(math.pi / 4, abs=1e-15)
    v, w, h, radius = 1.0, math.pi / 4, 0.5, 0.05
    r = 2 * (v / w) * math.sin(w * h / 2)
    lo_phi = math.pi / 5 - math.pi / 10 + w * h / 2
    hi_phi = math.pi / 5 + math.pi / 10 + w * h / 2
    exact_min = [r * math.cos(hi_phi) - radius, r * math.sin(lo_phi) - radius]
    exact_max = [r * math.cos(lo_phi) + radius, r * math.sin(hi_phi) + radius]
    box = s.bounding_box
    for i in range(2):
        # An outer bound, tight to the conic solver's accuracy.
        assert box.min[i] <= exact_min[i] + 1e-12, (i, list(box.min), exact_min)
        assert box.max[i] >= exact_max[i] - 1e-12, (i, list(box.max), exact_max)
        assert exact_min[i] - box.min[i] < 1e-7, (i, list(box.min), exact_min)
        assert box.max[i] - exact_max[i] < 1e-7, (i, list(box.max), exact_max)
    assert len(s.polygon) == request["directions"]
    assert_finite_points(s.polygon)
    # The outer polygon hugs the set: its vertices stay within 1 mm of the bounding box.
    for p in s.polygon:
        assert box.min[0] - 1e-3 <= p.values[0] <= box.max[0] + 1e-3, p
        assert box.min[1] - 1e-3 <= p.values[1] <= box.max[1] + 1e-3, p
    assert s.heading.nominal == pytest.approx(math.pi / 5 + w * h, abs=1e-15)
    assert s.heading.deviation == pytest.approx(math.pi / 10, abs=1e-15)
    # The set T = S + Z + L: the blocks cover its generators.
    assert sum(b.size for b in s.set.blocks) == len(s.set.generators)
    assert {b.norm for b in s.set.blocks} <= {"inf", "2"}
    assert reply.timing_us.total >= reply.timing_us.build >= 0.0


def test_propagate_fig5_5_samples_and_envelope(planner, stubs):
    pb = stubs.pb
    request = example_request("propagate_fig5_5")
    reply = planner.Propagate(propagate_message(pb, request), timeout=RPC_TIMEOUT_S)
    lo, hi = request["input"]["angular_velocity"]
    assert [s.angular_velocity for s in reply.sets] == pytest.approx([lo, 0.0, hi], abs=1e-15)
    assert reply.HasField("envelope")
    env = reply.envelope
    assert list(env.angular_velocity) == [lo, hi]
    # The envelope holds every omega of the interval, so each sample's set is inside it.
    for s in reply.sets:
        for i in range(2):
            assert env.bounding_box.min[i] <= s.bounding_box.min[i] + 1e-9
            assert env.bounding_box.max[i] >= s.bounding_box.max[i] - 1e-9
    assert env.heading.deviation >= request["heading"]["deviation"]
    assert_finite_points(env.polygon)


def test_propagate_bad_blocks_is_invalid_argument(planner, stubs):
    pb = stubs.pb
    request = example_request("propagate_fig5_4")
    request["position_set"]["blocks"] = [{"norm": "2", "size": 3}]
    request["directions"] = 2000
    with pytest.raises(grpc.RpcError) as info:
        planner.Propagate(propagate_message(pb, request), timeout=RPC_TIMEOUT_S)
    err = info.value
    assert err.code() == grpc.StatusCode.INVALID_ARGUMENT, (err.code(), err.details())
    _, bad_requests = bad_request_of(err)
    fields = [v.field for br in bad_requests for v in br.field_violations]
    assert "position_set.blocks" in fields, fields
    assert "directions" in fields, fields


def verify_message(pb, error_bound, samples, seed):
    return pb.VerifyRequest(
        state=zonotope(pb, DEFAULT_CENTER, DEFAULT_GENERATORS),
        reference=DEFAULT_REFERENCE,
        walls=pb.Walls(x_max=DEFAULT_X_MAX),
        config=pb.Config(horizon=HORIZON, error_bound=error_bound),
        samples=samples,
        seed=seed,
    )


def test_verify_sound_and_thesis(planner, stubs):
    pb = stubs.pb
    fractions = {}
    for mode in ("sound", "thesis"):
        reply = planner.Verify(verify_message(pb, mode, 4000, 1), timeout=RPC_TIMEOUT_S)
        assert_optimal_plan(reply.plan, mode)
        assert reply.samples == 4000 and reply.seed == 1
        assert reply.tube_error_bound == mode
        assert [c.j for c in reply.per_step] == list(range(HORIZON + 1))
        for c in reply.per_step:
            assert c.HasField("inside_planned")
            assert 0.0 <= c.inside_planned <= 1.0, c
            assert 0.0 <= c.inside_tube <= 1.0, c
            assert c.worst_excursion >= 0.0 and math.isfinite(c.worst_excursion), c
        assert reply.HasField("wall_crossings_planned")
        fractions[mode] = [
            (c.inside_planned, c.inside_tube, c.worst_excursion) for c in reply.per_step
        ]
    # Sound: every sample stays in its set; thesis: some leave (docs/error-bounds.md).
    assert all(f == (1.0, 1.0, 0.0) for f in fractions["sound"]), fractions["sound"]
    assert fractions["thesis"][0][0] == 1.0
    assert any(p < 1.0 and e > 0.0 for p, _, e in fractions["thesis"]), fractions["thesis"]


def test_verify_a_dynamic_unicycle_plan_with_its_failures(planner, stubs):
    pb = stubs.pb
    # The dynamic unicycle among two discs: every sample stays in its predicted sets and in
    # the all-input tube, and each of the four failures is run from every predicted set.
    dim = 5
    gens = [pb.Vector(values=[0.01 if i == j else 0.0 for i in range(dim)]) for j in range(dim)]
    model = pb.Model(
        kind="unicycle_dynamic",
        unicycle_dynamic=pb.UnicycleDynamicModel(speed=pb.StateRange(min=0.0, max=1.0)),
    )
    req = pb.VerifyRequest(
        state=pb.Zonotope(center=[0.0, 0.0, 0.0, 0.5, 0.0], generators=gens),
        reference=[3.0, 0.5],
        obstacles=[
            pb.Obstacle(disc=pb.Disc(center=[1.5, 1.0], radius=0.4)),
            pb.Obstacle(disc=pb.Disc(center=[2.0, -0.8], radius=0.4)),
        ],
        config=pb.Config(
            horizon=10,
            model=model,
            input_bounds=pb.InputBounds(lower=[-1.0, -2.0], upper=[0.3, 2.0]),
        ),
        samples=200,
        seed=4,
        instants=5,
        passive=True,
    )
    reply = planner.Verify(req, timeout=RPC_TIMEOUT_S)
    assert reply.plan.status == "optimal"
    assert reply.samples == 200 and reply.tube_error_bound == "sound"
    assert [c.j for c in reply.per_step] == list(range(11))
    for c in reply.per_step:
        assert c.inside_planned == 1.0 and c.inside_tube == 1.0, c
    assert reply.wall_crossings_planned == 0
    assert [c.failure for c in reply.passive] == ["nominal", "zero", "stuck", "brake"]
    assert all(c.trajectories >= 200 * 10 for c in reply.passive)
    # Passive safety as a constraint: a coast (zero acceleration) of 1 s from every predicted
    # set stays clear, and the reply echoes it; the check then runs only `zero`.
    req.config.passive_safety.CopyFrom(pb.PassiveSafety(failures=["zero"], horizon=1.0))
    reply = planner.Verify(req, timeout=RPC_TIMEOUT_S)
    assert reply.plan.status == "optimal"
    assert list(reply.plan.passive_safety.failures) == ["zero"]
    assert [c.failure for c in reply.passive] == ["zero"]
    assert reply.passive[0].crossings == 0
    # The brake (a toward v = 0 at each step's start) as a constraint too.
    req.config.passive_safety.CopyFrom(pb.PassiveSafety(failures=["brake"], horizon=1.0))
    reply = planner.Verify(req, timeout=RPC_TIMEOUT_S)
    assert reply.plan.status == "optimal"
    assert [c.failure for c in reply.passive] == ["brake"]
    assert reply.passive[0].crossings == 0 and reply.passive[0].trajectories >= 200 * 10
    # A field of another model is INVALID_ARGUMENT naming it.
    req.config.model.CopyFrom(pb.Model(kind="unicycle_dynamic", wheelbase=1.0))
    assert_invalid_argument_naming(
        lambda: planner.Verify(req, timeout=RPC_TIMEOUT_S), "config.model.wheelbase"
    )


def test_verify_samples_out_of_range_is_invalid_argument(planner, stubs):
    pb = stubs.pb
    for samples in (0, 100001):
        with pytest.raises(grpc.RpcError) as info:
            planner.Verify(verify_message(pb, "sound", samples, 0), timeout=RPC_TIMEOUT_S)
        err = info.value
        assert err.code() == grpc.StatusCode.INVALID_ARGUMENT, (err.code(), err.details())
        _, bad_requests = bad_request_of(err)
        fields = [v.field for br in bad_requests for v in br.field_violations]
        assert fields == ["samples"], fields
