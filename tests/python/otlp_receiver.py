"""A small OTLP/gRPC trace receiver: ``opentelemetry.proto.collector.trace.v1.TraceService``
(the ``opentelemetry-proto`` package) served by grpcio, keeping every span it is sent.

Used by test_otlp_traces.py, and on its own as the collector of the tracing benchmark
(BENCHMARKS.md, "Tracing"), where it keeps only a count:

    python3 tests/python/otlp_receiver.py 127.0.0.1:4317

prints the spans received so far every 5 s, and the total on SIGINT/SIGTERM.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from concurrent import futures

import grpc
from opentelemetry.proto.collector.trace.v1 import (
    trace_service_pb2,
    trace_service_pb2_grpc,
)
from opentelemetry.proto.trace.v1 import trace_pb2


class Receiver(trace_service_pb2_grpc.TraceServiceServicer):
    """Keeps every exported span with its resource's string attributes (or, with
    ``keep=False``, only their number)."""

    def __init__(self, keep: bool = True):
        self.keep = keep
        self.count = 0
        self.port = 0
        self.spans: list[tuple[dict, trace_pb2.Span]] = []
        self.changed = threading.Condition()

    def Export(self, request, context):
        with self.changed:
            for rs in request.resource_spans:
                resource = {a.key: a.value.string_value for a in rs.resource.attributes}
                for ss in rs.scope_spans:
                    self.count += len(ss.spans)
                    if self.keep:
                        self.spans.extend((resource, span) for span in ss.spans)
            self.changed.notify_all()
        return trace_service_pb2.ExportTraceServiceResponse()

    def wait_for(self, pick, timeout: float):
        """Waits until ``pick(spans)`` is truthy and returns it (None at the timeout)."""
        deadline = time.monotonic() + timeout
        with self.changed:
            while True:
                found = pick([s for _, s in self.spans])
                if found or time.monotonic() >= deadline:
                    return found
                self.changed.wait(timeout=0.2)


def serve_receiver(address: str, keep: bool = True) -> tuple[Receiver, grpc.Server]:
    """Starts a receiver on ``address`` (port 0 picks one: see ``Receiver.port``)."""
    recv = Receiver(keep)
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=4))
    trace_service_pb2_grpc.add_TraceServiceServicer_to_server(recv, server)
    recv.port = server.add_insecure_port(address)
    server.start()
    return recv, server


def main() -> int:
    address = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1:4317"
    recv, server = serve_receiver(address, keep=False)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    print(f"otlp_receiver: listening on port {recv.port}", flush=True)
    while not stop.wait(5.0):
        print(f"otlp_receiver: {recv.count} spans", flush=True)
    server.stop(grace=1.0)
    print(f"otlp_receiver: {recv.count} spans in total", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
