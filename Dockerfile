# syntax=docker/dockerfile:1
#
# zonoplan: REST on :8080, gRPC on :50051.
#
#   docker build -t zonoplan:0.1.0 .
#   docker run --rm -p 8080:8080 -p 50051:50051 zonoplan:0.1.0
#
# Two stages: a Rust builder with a dependency layer that is rebuilt only when Cargo.toml,
# Cargo.lock, build.rs or proto/ change, and a distroless runtime (glibc + libgcc, no shell)
# that runs the binary as a numeric non-root user. Builder and runtime are both Debian 12, so
# the binary links against the same glibc it runs on.

ARG RUST_VERSION=1.95.0

# ---------------------------------------------------------------------------------------------
FROM rust:${RUST_VERSION}-slim-bookworm AS builder

WORKDIR /build

# No system protoc: build.rs compiles proto/ with protox. Refuse a stray one.
ENV PROTOC=/bin/false \
    CARGO_TERM_COLOR=never \
    CARGO_INCREMENTAL=0

# 1. Dependencies only. The manifest needs every target it declares to exist ([[bench]]
#    plan_step), so stub sources stand in for src/ and benches/; build.rs and proto/ are real,
#    so the generated gRPC code is cached with the dependencies. The cache mounts keep the
#    downloaded crates across builds; cargo locks its own package cache, so the default
#    sharing=shared is safe (and sharing=locked hangs older buildah/podman).
COPY Cargo.toml Cargo.lock build.rs ./
COPY proto ./proto
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/usr/local/cargo/git \
    mkdir -p src benches \
    && echo 'fn main() {}' > src/main.rs \
    && : > src/lib.rs \
    && echo 'fn main() {}' > benches/plan_step.rs \
    && cargo build --release --locked --bin zonoplan \
    && rm -rf src benches

# 2. The real sources (and the files they embed with include_str!). COPY keeps the context's
#    modification times, which can be older than the stubs: touch so cargo rebuilds the crate.
#    The release profile keeps line tables (debug = 1, for profiling): 48 MB. The image gets
#    the binary without DWARF but with its symbols (backtraces still name functions): 9 MB.
COPY src ./src
COPY benches ./benches
COPY scenarios ./scenarios
COPY openapi.yaml ./
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/usr/local/cargo/git \
    touch src/main.rs src/lib.rs \
    && cargo build --release --locked --bin zonoplan \
    && mkdir -p /out \
    && objcopy --strip-debug target/release/zonoplan /out/zonoplan \
    && /out/zonoplan --version

# ---------------------------------------------------------------------------------------------
# glibc, libgcc_s, ca-certificates, tzdata, /etc/passwd with nonroot = 65532; no shell.
FROM gcr.io/distroless/cc-debian12:nonroot AS runtime

ARG VERSION=0.1.0
ARG REVISION=unknown
ARG CREATED=unknown

LABEL org.opencontainers.image.title="zonoplan" \
      org.opencontainers.image.description="Passively safe trajectory planning for a unicycle with zonotopic state uncertainty: REST (:8080) and gRPC (:50051) planning service" \
      org.opencontainers.image.version="${VERSION}" \
      org.opencontainers.image.revision="${REVISION}" \
      org.opencontainers.image.created="${CREATED}" \
      org.opencontainers.image.licenses="MIT OR Apache-2.0" \
      org.opencontainers.image.base.name="gcr.io/distroless/cc-debian12:nonroot"

COPY --from=builder --chown=0:0 --chmod=0755 /out/zonoplan /usr/local/bin/zonoplan

# Listen on all interfaces inside the container (the binary's default is loopback only).
# Threads: the solver pool defaults to available_parallelism(), which follows the cgroup CPU
# quota; set ZONOPLAN_COMPUTE_THREADS to pin it.
ENV ZONOPLAN_HTTP_ADDR=0.0.0.0:8080 \
    ZONOPLAN_GRPC_ADDR=0.0.0.0:50051 \
    ZONOPLAN_LOG_FORMAT=json

EXPOSE 8080 50051

# Numeric, so a runtime can check runAsNonRoot without reading /etc/passwd.
USER 65532:65532

# distroless has no shell or curl: the binary probes its own /healthz (liveness, not readiness,
# so a draining container is not reported unhealthy), on the port of ZONOPLAN_HTTP_ADDR, and
# exits 0 (healthy) or 1. This needs the `zonoplan healthcheck` subcommand; a binary without
# it exits 2 and the container shows as unhealthy. Kubernetes ignores HEALTHCHECK and uses
# the probes in deploy/base/deployment.yaml.
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
    CMD ["/usr/local/bin/zonoplan", "healthcheck"]

# SIGTERM: readiness goes 503, wait ZONOPLAN_DRAIN_MS, close listeners, finish in-flight, exit 0.
STOPSIGNAL SIGTERM

ENTRYPOINT ["/usr/local/bin/zonoplan"]
CMD ["serve"]
