# Sourced by the CI scripts that test a live server (.ci/browser.sh, .ci/schemathesis.sh):
# a work dir removed on exit, two free loopback ports, and a server started and waited for.
# The caller defines `log` and sets ZONOPLAN_BIN.

WORK=$(mktemp -d)
SERVER_PID=""
# shellcheck disable=SC2317  # invoked by the EXIT trap
cleanup() {
    if [ -n "$SERVER_PID" ] && kill -0 "$SERVER_PID" 2>/dev/null; then
        kill "$SERVER_PID" 2>/dev/null || true
        wait "$SERVER_PID" 2>/dev/null || true
    fi
    rm -rf "$WORK"
}
trap cleanup EXIT

free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()'
}
HTTP_PORT=$(free_port)
GRPC_PORT=$(free_port)
while [ "$GRPC_PORT" = "$HTTP_PORT" ]; do GRPC_PORT=$(free_port); done
BASE="http://127.0.0.1:$HTTP_PORT"

# start_server PROBE [serve flags...]: starts `zonoplan serve` on the two ports with the
# given extra flags and waits until GET PROBE (/readyz or /healthz) answers.
start_server() {
    local probe=$1
    shift
    RUST_LOG=${RUST_LOG:-warn} "$ZONOPLAN_BIN" serve --http "127.0.0.1:$HTTP_PORT" \
        --grpc "127.0.0.1:$GRPC_PORT" "$@" >"$WORK/server.log" 2>&1 &
    SERVER_PID=$!
    for _ in $(seq 1 100); do
        if curl -fsS "$BASE$probe" >/dev/null 2>&1; then
            break
        fi
        if ! kill -0 "$SERVER_PID" 2>/dev/null; then
            log "the server exited before $probe answered:"
            cat "$WORK/server.log" >&2
            exit 1
        fi
        sleep 0.2
    done
    curl -fsS "$BASE$probe" >/dev/null || { log "no $probe from $BASE"; exit 1; }
    log "server $SERVER_PID on $BASE"
}
