"""zonoplan's traces as a real OTLP receiver sees them.

A small OTLP/gRPC trace receiver (``opentelemetry.proto.collector.trace.v1.TraceService``
from the ``opentelemetry-proto`` package, served by grpcio) stands in for a collector. The
real binary (env ``ZONOPLAN_BIN``) is started with ``OTEL_EXPORTER_OTLP_ENDPOINT`` pointing
at it; a plan over REST and one over gRPC, each with a known ``traceparent`` and
``x-request-id``, must arrive as spans of the caller's trace: the request span a child of
the caller's span with the request ID as an attribute, and the admission, queue, compute and
reply beneath it.

With the receiver down (the endpoint a port that refuses connections), every plan is still
answered and the spans that could not be delivered are counted in
``zonoplan_trace_spans_dropped_total``.

Run with ``bash .ci/python_grpc.sh`` (it runs every test in tests/python).
"""

from __future__ import annotations

import json
import os
import secrets
import socket
import time
import urllib.request
from pathlib import Path

import grpc
import pytest
from opentelemetry.proto.trace.v1 import trace_pb2

from otlp_receiver import serve_receiver

# The server helpers and the generated stubs are the gRPC client test's.
from test_grpc_client import (  # noqa: F401  (stubs is a fixture)
    RPC_TIMEOUT_S,
    Server,
    _log_tail,
    default_plan_request,
    start_server,
    stop_server,
    stubs,
)

# Long enough for a debug build on a loaded machine; the tests wait for an outcome, never
# for a time.
ARRIVAL_TIMEOUT_S = 60.0

PLAN_JSON = {
    "state": {
        "center": [0.0, 0.0, 1.2566370614359172],
        "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]],
    },
    "reference": [0.15, 2.0],
    "walls": {"x_max": 0.22},
    "config": {"horizon": 4},
}


@pytest.fixture(scope="module")
def receiver():
    recv, server = serve_receiver("127.0.0.1:0")
    yield recv
    server.stop(grace=None)


def _start(tmp_path: Path, env: dict[str, str]) -> Server:
    # A shutdown bound well under the test's wait for the exit: the flush is bounded by it.
    return start_server(tmp_path, ("--shutdown-timeout-ms", "10000"), env)


def _post_plan(srv: Server, headers: dict[str, str]):
    req = urllib.request.Request(
        srv.url("/v1/plan"),
        data=json.dumps(PLAN_JSON).encode(),
        headers={"content-type": "application/json", **headers},
        method="POST",
    )
    with urllib.request.urlopen(req, timeout=RPC_TIMEOUT_S) as res:
        return res.status, dict(res.headers), json.loads(res.read())


def _attrs(span) -> dict:
    out = {}
    for a in span.attributes:
        v = a.value
        out[a.key] = getattr(v, v.WhichOneof("value")) if v.WhichOneof("value") else None
    return out


def _traceparent() -> tuple[str, str, str]:
    trace_id, span_id = secrets.token_hex(16), secrets.token_hex(8)
    return trace_id, span_id, f"00-{trace_id}-{span_id}-01"


def _trace(spans, trace_id: str):
    return [s for s in spans if s.trace_id.hex() == trace_id]


def _assert_request_trace(spans, trace_id, caller_span, request_id, name):
    """The request span is the caller's child with the request ID; the work is beneath it."""
    server = [s for s in spans if s.kind == trace_pb2.Span.SPAN_KIND_SERVER]
    assert len(server) == 1, [(s.name, s.kind) for s in spans]
    req = server[0]
    assert req.name == name
    assert req.parent_span_id.hex() == caller_span, (req.parent_span_id.hex(), caller_span)
    assert _attrs(req).get("request_id") == request_id, _attrs(req)
    admission = [e for e in req.events if e.name == "admission"]
    assert admission and _attrs(admission[0]).get("outcome") == "admitted", req.events
    by_name = {s.name: s for s in spans}
    for child in ("queue", "plan"):
        assert child in by_name, sorted(by_name)
        assert by_name[child].parent_span_id == req.span_id, child
    plan = by_name["plan"]
    attrs = _attrs(plan)
    assert attrs.get("qp_solves", 0) >= 1, attrs
    assert attrs.get("qp_outcome") == "optimal", attrs
    events = {e.name for e in plan.events}
    assert {"error_estimation", "qp_solves"} <= events, events
    assert "reply" in by_name and by_name["reply"].parent_span_id == plan.span_id
    return req


def _complete(trace_id):
    """A pick: the spans of the trace once its request, plan and reply spans are in."""

    def pick(spans):
        mine = _trace(spans, trace_id)
        names = {s.name for s in mine}
        if {"plan", "reply", "queue"} <= names and any(
            s.kind == trace_pb2.Span.SPAN_KIND_SERVER for s in mine
        ):
            return mine
        return None

    return pick


def test_rest_and_grpc_plans_arrive_as_children_of_the_callers_span(
    receiver, stubs, tmp_path
):
    srv = _start(
        tmp_path,
        {
            "OTEL_EXPORTER_OTLP_ENDPOINT": f"http://127.0.0.1:{receiver.port}",
            "OTEL_SERVICE_NAME": "zonoplan-under-test",
            # Export within a fraction of a second instead of the default 5 s.
            "OTEL_BSP_SCHEDULE_DELAY": "100",
        },
    )
    try:
        rest_trace, rest_caller, rest_tp = _traceparent()
        status, headers, body = _post_plan(
            srv,
            {
                "traceparent": rest_tp,
                "tracestate": "vendor=opaque",
                "x-request-id": "otel-rest-1",
            },
        )
        assert status == 200 and body["status"] == "optimal", body
        assert headers.get("x-request-id") == "otel-rest-1"

        grpc_trace, grpc_caller, grpc_tp = _traceparent()
        with grpc.insecure_channel(f"127.0.0.1:{srv.grpc_port}") as channel:
            planner = stubs.grpc.PlannerStub(channel)
            reply = planner.Plan(
                default_plan_request(stubs.pb),
                metadata=(("traceparent", grpc_tp), ("x-request-id", "otel-grpc-2")),
                timeout=RPC_TIMEOUT_S,
            )
        assert reply.status == "optimal"

        rest = receiver.wait_for(_complete(rest_trace), ARRIVAL_TIMEOUT_S)
        assert rest, f"REST trace {rest_trace} not received:\n" + _log_tail(srv.log)
        req = _assert_request_trace(rest, rest_trace, rest_caller, "otel-rest-1", "POST /v1/plan")
        # The caller's tracestate is carried on.
        assert req.trace_state == "vendor=opaque", req.trace_state

        grpc_spans = receiver.wait_for(_complete(grpc_trace), ARRIVAL_TIMEOUT_S)
        assert grpc_spans, f"gRPC trace {grpc_trace} not received:\n" + _log_tail(srv.log)
        req = _assert_request_trace(
            grpc_spans, grpc_trace, grpc_caller, "otel-grpc-2", "zonoplan.v1.Planner/Plan"
        )
        attrs = _attrs(req)
        assert attrs.get("rpc.system") == "grpc", attrs
        assert attrs.get("rpc.grpc.status_code") == 0, attrs

        # A session: one span for the whole run, with its step and QP counts.
        session_trace, _, session_tp = _traceparent()
        req = urllib.request.Request(
            srv.url("/v1/sessions"),
            data=json.dumps({"scenario": "wall-0.15", "duration": 1.0}).encode(),
            headers={"content-type": "application/json", "traceparent": session_tp},
            method="POST",
        )
        with urllib.request.urlopen(req, timeout=RPC_TIMEOUT_S) as res:
            assert res.status == 200
            res.read()

        def session_span(spans):
            return [s for s in _trace(spans, session_trace) if s.name == "session"]

        found = receiver.wait_for(session_span, ARRIVAL_TIMEOUT_S)
        assert found and len(found) == 1, _log_tail(srv.log)
        attrs = _attrs(found[0])
        assert attrs.get("steps", 0) >= 1, attrs
        assert attrs.get("qp_solves", 0) >= attrs["steps"], attrs
        assert attrs.get("completed") is True, attrs

        with receiver.changed:
            resources = {r.get("service.name") for r, _ in receiver.spans}
            names = {s.name for _, s in receiver.spans}
        assert resources == {"zonoplan-under-test"}, resources
        # The health checks that saw the server up, and probes in general, are not traced.
        assert not [n for n in names if "health" in n.lower() or n.startswith("GET ")], names
    finally:
        stop_server(srv)


def test_a_request_without_traceparent_starts_a_trace_of_its_own(receiver, tmp_path):
    srv = _start(
        tmp_path,
        {
            "OTEL_EXPORTER_OTLP_ENDPOINT": f"http://127.0.0.1:{receiver.port}",
            "OTEL_BSP_SCHEDULE_DELAY": "100",
        },
    )
    try:
        status, _, _ = _post_plan(
            srv, {"traceparent": "00-not-a-trace-01", "x-request-id": "otel-root-3"}
        )
        assert status == 200

        def pick(spans):
            return [
                s
                for s in spans
                if s.kind == trace_pb2.Span.SPAN_KIND_SERVER
                and _attrs(s).get("request_id") == "otel-root-3"
            ]

        found = receiver.wait_for(pick, ARRIVAL_TIMEOUT_S)
        assert found, _log_tail(srv.log)
        assert found[0].parent_span_id == b"", found[0]
        assert len(found[0].trace_id) == 16 and found[0].trace_id != bytes(16)
    finally:
        stop_server(srv)


def _dropped(srv: Server) -> float:
    with urllib.request.urlopen(srv.url("/metrics"), timeout=RPC_TIMEOUT_S) as res:
        text = res.read().decode()
    for line in text.splitlines():
        if line.startswith("zonoplan_trace_spans_dropped_total "):
            return float(line.split()[1])
    raise AssertionError("zonoplan_trace_spans_dropped_total not exported:\n" + text[:2000])


def test_a_collector_that_is_down_costs_spans_not_answers(tmp_path):
    # A bound socket that never listens: connections to it are refused, and no other
    # process can take the port meanwhile.
    closed = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    closed.bind(("127.0.0.1", 0))
    port = closed.getsockname()[1]
    srv = _start(
        tmp_path,
        {
            "OTEL_EXPORTER_OTLP_ENDPOINT": f"http://127.0.0.1:{port}",
            # A queue smaller than one plan's spans: it overflows within the first request
            # whatever the machine's speed, and every export that is tried fails.
            "OTEL_BSP_MAX_QUEUE_SIZE": "2",
            "OTEL_BSP_SCHEDULE_DELAY": "100",
            "OTEL_EXPORTER_OTLP_TIMEOUT": "1000",
        },
    )
    try:
        assert _dropped(srv) == 0
        n = 20
        answered = 0
        for i in range(n):
            _, _, tp = _traceparent()
            status, _, body = _post_plan(srv, {"traceparent": tp, "x-request-id": f"down-{i}"})
            assert status == 200 and body["status"] == "optimal", body
            answered += 1
        assert answered == n
        deadline = time.monotonic() + ARRIVAL_TIMEOUT_S
        while _dropped(srv) == 0 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert _dropped(srv) > 0, _log_tail(srv.log)
    finally:
        stop_server(srv)
        closed.close()
