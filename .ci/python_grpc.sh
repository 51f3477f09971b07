#!/usr/bin/env bash
# The Python tests (tests/python): the gRPC client (stubs generated from proto/ at test time)
# and the OTLP trace export to a real receiver (grpcio serving opentelemetry-proto's
# TraceService), each driving a real `zonoplan serve`. Uses $ZONOPLAN_BIN when set; otherwise builds and uses
# target/debug/zonoplan. Exits with pytest's status; "no tests collected" (5) is a failure.
set -euo pipefail
cd "$(dirname "$0")/.."

# CI runs as root; pip's warning about that is noise here.
PIP_ROOT_USER_ACTION=ignore python3 -m pip install -q -r tests/python/requirements.txt

if [[ -z "${ZONOPLAN_BIN:-}" ]]; then
    cargo build --quiet
    ZONOPLAN_BIN="$PWD/target/debug/zonoplan"
fi
export ZONOPLAN_BIN

# No .pytest_cache or __pycache__ left in the work tree.
export PYTHONDONTWRITEBYTECODE=1
status=0
python3 -m pytest -q -p no:cacheprovider tests/python || status=$?
if [[ $status -eq 5 ]]; then
    echo "python_grpc: pytest collected no tests" >&2
    exit 1
fi
exit "$status"
