#!/usr/bin/env bash
# Supply chain as a gate: advisories (against the dated RustSec snapshot in shared/data, the
# live database being out of reach here), licences, bans and sources, by deny.toml.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v cargo-deny >/dev/null 2>&1; then
  echo "installing cargo-deny (about 5 minutes on 2 cores)"
  cargo install --locked cargo-deny >/dev/null
fi

bundle=$(ls ../shared/data/rustsec-advisory-db-*.bundle 2>/dev/null | head -n 1 || true)
if [ -z "$bundle" ]; then
  echo "no RustSec snapshot in ../shared/data: cannot check advisories offline" >&2
  exit 1
fi
snapshot=$(basename "$bundle" .bundle | sed 's/^rustsec-advisory-db-//')
db="$HOME/.cargo/advisory-dbs/advisory-db-3157b0e258782691"
if [ ! -d "$db/.git" ]; then
  rm -rf "$db"
  mkdir -p "$(dirname "$db")"
  git clone -q "$bundle" "$db"
fi
echo "RustSec advisory database: snapshot of $snapshot (offline)"
# `cargo deny --offline` reads `cargo metadata`, which needs every package of Cargo.lock, also
# those only other platforms build (anstyle-wincon, windows-sys): a fresh machine's builds
# never downloaded them.
cargo fetch --locked >/dev/null
cargo deny --offline check advisories bans licenses sources
