#!/usr/bin/env bash
# The dashboard and the alert rules against a real Prometheus (Debian's `prometheus` package)
# scraping a running zonoplan on loopback:
#   1. promtool check rules deploy/prometheus/alerts.yaml, and promtool test rules
#      deploy/prometheus/alerts_test.yaml (a firing and a quiet case per alert);
#   2. zonoplan serve (--max-in-flight 1) gets traffic: REST and gRPC plans (zonoplan
#      loadtest), a session, a 4xx, and a 503 shed (a stalled NDJSON session reader holds the
#      only admission slot while a plan arrives);
#   3. Prometheus scrapes it every second, with alerts.yaml loaded; the traffic is sent once
#      before the first scrape (so every series exists from the start) and once more after it,
#      and the script waits until Prometheus has scraped the final request count (a
#      condition, not a fixed sleep);
#   4. checks, and fails on any miss:
#      - every query of deploy/grafana/zonoplan.json ($job and $instance as the "All" value
#        `.+`, $__rate_interval as 1m) returns at least one series;
#      - every alert's expression with its threshold removed (the trailing `> N`) returns at
#        least one series;
#      - every metric name either file uses has a series in Prometheus;
#      - Prometheus loaded every rule of alerts.yaml, with health "ok".
#   A metric listed in PENDING_METRICS (none by default) that the binary does not export at
#   all is reported as PENDING instead of failing, for a dashboard ahead of its binary.
# Uses $ZONOPLAN_BIN when set; otherwise builds target/debug/zonoplan.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
PENDING_METRICS=${PENDING_METRICS-}

log() { printf 'prometheus.sh: %s\n' "$*" >&2; }

if ! command -v prometheus >/dev/null 2>&1 || ! command -v promtool >/dev/null 2>&1; then
    log "installing Debian's prometheus"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends prometheus >/dev/null
fi
python3 -c 'import yaml' 2>/dev/null || PIP_ROOT_USER_ACTION=ignore python3 -m pip install -q pyyaml

log "$(prometheus --version 2>&1 | head -n1)"
promtool check rules deploy/prometheus/alerts.yaml
(cd deploy/prometheus && promtool test rules alerts_test.yaml)

if [ -z "${ZONOPLAN_BIN:-}" ]; then
    cargo build --quiet --bin zonoplan
    ZONOPLAN_BIN="$ROOT/target/debug/zonoplan"
fi
export ZONOPLAN_BIN

# shellcheck source=.ci/serve_lib.sh
. "$ROOT/.ci/serve_lib.sh"
PROM_PID=""
# shellcheck disable=SC2317  # invoked by the EXIT trap
cleanup_all() {
    if [ -n "$PROM_PID" ] && kill -0 "$PROM_PID" 2>/dev/null; then
        kill "$PROM_PID" 2>/dev/null || true
        wait "$PROM_PID" 2>/dev/null || true
    fi
    cleanup
}
trap cleanup_all EXIT

# One admission slot, so a stalled stream makes the next plan a deterministic 503; a long
# write timeout, so the stalled stream lives until the script lets it go.
start_server /readyz --max-in-flight 1 --write-timeout-ms 120000
PROM_PORT=$(free_port)
while [ "$PROM_PORT" = "$HTTP_PORT" ] || [ "$PROM_PORT" = "$GRPC_PORT" ]; do PROM_PORT=$(free_port); done
PROM="http://127.0.0.1:$PROM_PORT"

traffic() {
    "$ZONOPLAN_BIN" loadtest --target "http://127.0.0.1:$HTTP_PORT" --rate 0 --concurrency 1 \
        --requests 20 --duration 30 >"$WORK/load-http.txt"
    "$ZONOPLAN_BIN" loadtest --target "grpc://127.0.0.1:$GRPC_PORT" --rate 0 --concurrency 1 \
        --requests 20 --duration 30 >"$WORK/load-grpc.txt"
    curl -fsS "$BASE/v1/sessions" -H 'content-type: application/json' \
        -d '{"scenario": "wall-0.15", "duration": 1.0}' >/dev/null
    local code
    code=$(curl -s -o /dev/null -w '%{http_code}' "$BASE/v1/plan" -d '{"state": {}}')
    [ "$code" = 400 ] || [ "$code" = 422 ] || { log "malformed plan got $code, not 4xx"; exit 1; }
    # The shed: a session stream whose reader never reads holds the only slot.
    python3 - "$HTTP_PORT" <<'EOF'
import json, socket, sys, time, urllib.request
port = int(sys.argv[1])
base = f"http://127.0.0.1:{port}"
def in_flight():
    text = urllib.request.urlopen(base + "/metrics", timeout=10).read().decode()
    return next(int(float(l.split()[1])) for l in text.splitlines()
                if l.startswith("zonoplan_requests_in_flight "))
body = json.dumps({"scenario": "default", "duration": 1000.0, "include_plans": True}).encode()
s = socket.socket()
s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
s.connect(("127.0.0.1", port))
s.sendall(b"POST /v1/sessions HTTP/1.1\r\nHost: x\r\nAccept: application/x-ndjson\r\n"
          b"Content-Type: application/json\r\nContent-Length: %d\r\n\r\n" % len(body) + body)
deadline = time.monotonic() + 30
while in_flight() != 1:
    if time.monotonic() > deadline:
        sys.exit("the stalled session never held the slot")
    time.sleep(0.05)
req = urllib.request.Request(base + "/v1/plan", method="POST",
                             data=b'{"state": {"center": [0, 0, 0]}, "reference": [0, 1]}')
try:
    urllib.request.urlopen(req, timeout=10)
    sys.exit("a plan beside the stalled session was admitted; expected 503")
except urllib.error.HTTPError as e:
    if e.code != 503:
        sys.exit(f"a plan beside the stalled session got {e.code}; expected 503")
s.close()
deadline = time.monotonic() + 30
while in_flight() != 0:
    if time.monotonic() > deadline:
        sys.exit("the stalled session kept its slot after its reader left")
    time.sleep(0.05)
EOF
}

log "traffic, round 1 (before the first scrape)"
traffic

cat >"$WORK/prometheus.yml" <<EOF
global:
  scrape_interval: 1s
  evaluation_interval: 1s
rule_files:
  - $ROOT/deploy/prometheus/alerts.yaml
scrape_configs:
  - job_name: zonoplan
    static_configs:
      - targets: ["127.0.0.1:$HTTP_PORT"]
EOF
promtool check config "$WORK/prometheus.yml" >/dev/null
prometheus --config.file="$WORK/prometheus.yml" --storage.tsdb.path="$WORK/tsdb" \
    --web.listen-address="127.0.0.1:$PROM_PORT" >"$WORK/prometheus.log" 2>&1 &
PROM_PID=$!
log "prometheus $PROM_PID on $PROM"

# wait_for PROMQL: until the query returns a series whose value is > 0 (60 s at most).
wait_for() {
    python3 - "$PROM" "$1" <<'EOF' || { log "timed out waiting for: $1"; tail -n 20 "$WORK/prometheus.log" >&2; exit 1; }
import json, sys, time, urllib.parse, urllib.request
prom, q = sys.argv[1], sys.argv[2]
deadline = time.monotonic() + 60
while time.monotonic() < deadline:
    try:
        url = prom + "/api/v1/query?" + urllib.parse.urlencode({"query": q})
        res = json.load(urllib.request.urlopen(url, timeout=5))["data"]["result"]
        if res and float(res[0]["value"][1]) > 0:
            sys.exit(0)
    except OSError:
        pass
    time.sleep(0.2)
sys.exit(1)
EOF
}
wait_for 'count_over_time(up{job="zonoplan"}[5m]) >= 2 and up{job="zonoplan"} == 1'

log "traffic, round 2 (between scrapes, so the rates are not all 0)"
traffic
FINAL=$(curl -fsS "$BASE/metrics" | awk '/^zonoplan_http_requests_total/ { n += $2 } END { print n }')
wait_for "sum(zonoplan_http_requests_total{job=\"zonoplan\"}) >= $FINAL"
log "Prometheus has scraped all $FINAL REST requests counted so far"

python3 - "$PROM" "$BASE" "$PENDING_METRICS" <<'EOF'
import json, re, sys, urllib.parse, urllib.request
import yaml

prom, base, pending = sys.argv[1], sys.argv[2], set(sys.argv[3].split())

def query(q):
    url = prom + "/api/v1/query?" + urllib.parse.urlencode({"query": q})
    body = json.load(urllib.request.urlopen(url, timeout=10))
    if body.get("status") != "success":
        raise RuntimeError(f"{q}: {body}")
    return body["data"]["result"]

exported = {l.split("{")[0].split()[0] for l in urllib.request.urlopen(base + "/metrics").read().decode().splitlines()
            if l and not l.startswith("#")}
def family(name):
    # a histogram's _bucket/_sum/_count series belong to its family
    return re.sub(r"_(bucket|sum|count)$", "", name)
exported_families = {family(n) for n in exported}

NAME = re.compile(r"\b((?:zonoplan|process)_[a-z_]+)\b")
def is_pending(expr):
    return any(family(n) in pending and family(n) not in exported_families for n in NAME.findall(expr))

failures, passed, pend = [], 0, []
def check(what, expr):
    global passed
    if is_pending(expr):
        pend.append(what)
        print(f"PENDING  {what}: uses a metric this binary does not export yet ({', '.join(sorted(pending))})")
        return
    res = query(expr)
    if not res:
        failures.append(what)
        print(f"FAIL     {what}: no series\n         {expr}")
    else:
        passed += 1
        vals = ", ".join(r["value"][1] for r in res[:4])
        print(f"ok       {what}: {len(res)} series ({vals}{', ...' if len(res) > 4 else ''})")

names = set()
dash = json.load(open("deploy/grafana/zonoplan.json"))
n_dash = 0
for p in dash["panels"]:
    for t in p.get("targets", []):
        expr = t["expr"]
        names.update(NAME.findall(expr))
        q = expr.replace("$__rate_interval", "1m").replace("$job", ".+").replace("$instance", ".+")
        n_dash += 1
        check(f"dashboard '{p['title']}' {t['refId']}", q)

rules = yaml.safe_load(open("deploy/prometheus/alerts.yaml"))
n_alerts = 0
for g in rules["groups"]:
    for r in g["rules"]:
        expr = r["expr"].strip()
        names.update(NAME.findall(expr))
        m = re.fullmatch(r"(.*\S)\s*>\s*[0-9.]+", expr, re.S)
        if not m:
            failures.append(r["alert"])
            print(f"FAIL     alert {r['alert']}: its expression does not end in '> threshold'")
            continue
        n_alerts += 1
        check(f"alert {r['alert']} (threshold removed)", m.group(1))

for n in sorted(names):
    check(f"metric {n}", f'count({{__name__="{n}", job="zonoplan"}})')

loaded = [r for g in json.load(urllib.request.urlopen(prom + "/api/v1/rules"))["data"]["groups"] for r in g["rules"]]
bad = [r["name"] for r in loaded if r.get("health") != "ok"]
if len(loaded) != n_alerts or bad:
    failures.append("rules loaded")
    print(f"FAIL     Prometheus loaded {len(loaded)} rules (want {n_alerts}); unhealthy: {bad}")
else:
    print(f"ok       Prometheus loaded all {n_alerts} rules of alerts.yaml, health ok")

print(f"\n{n_dash} dashboard queries, {n_alerts} alert expressions, {len(names)} metric names: "
      f"{passed} ok, {len(pend)} pending, {len(failures)} failed")
sys.exit(1 if failures else 0)
EOF
