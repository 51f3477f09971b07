#!/usr/bin/env bash
# The console in a real browser (tests/browser): Debian's chromium driven by Playwright for
# Python against a real `zonoplan serve` on free loopback ports. Installs chromium with apt-get
# when it is missing (sudo only when not root), Playwright and pytest in a venv under target/
# (never `playwright install`: it downloads a browser of its own). Uses $ZONOPLAN_BIN when set;
# otherwise builds and uses target/debug/zonoplan. Screenshots go to target/browser/. Exits
# with pytest's status; "no tests collected" (5) is a failure.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

log() { printf 'browser.sh: %s\n' "$*" >&2; }
started=$(date +%s)

if ! command -v chromium >/dev/null 2>&1; then
    log "installing chromium (apt-get)"
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
log "$(chromium --version 2>/dev/null || echo 'chromium: no version')"

VENV=${BROWSER_VENV:-"$ROOT/target/browser-venv"}
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --disable-pip-version-check -r tests/browser/requirements.txt

if [ -z "${ZONOPLAN_BIN:-}" ]; then
    # The console's files are compiled in (include_str!), so a stale binary serves a stale page.
    cargo build --quiet --bin zonoplan
    ZONOPLAN_BIN="$ROOT/target/debug/zonoplan"
fi
export ZONOPLAN_BIN
log "setup took $(( $(date +%s) - started )) s"

# shellcheck source=.ci/serve_lib.sh
. "$ROOT/.ci/serve_lib.sh"

# The default limits, as a user's `zonoplan serve` has them (the 10,000-step stream must fit
# the default 30 s compute budget).
start_server /readyz

mkdir -p "$ROOT/target/browser"
export ZONOPLAN_URL="$BASE"
export PYTHONDONTWRITEBYTECODE=1
status=0
"$VENV/bin/python" -m pytest -q -s -p no:cacheprovider tests/browser || status=$?
if [[ $status -eq 5 ]]; then
    log "pytest collected no tests"
    exit 1
fi
if ! kill -0 "$SERVER_PID" 2>/dev/null; then
    log "the server died during the run:"
    tail -50 "$WORK/server.log" >&2
    status=1
fi
if [ "$status" -ne 0 ]; then
    log "failed (exit $status); server log tail:"
    tail -20 "$WORK/server.log" >&2
fi
log "took $(( $(date +%s) - started )) s in all"
exit "$status"
