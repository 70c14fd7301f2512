# kinserve: multi-stage build. Needs no network beyond the crate registry (protos are
# compiled by protox inside build.rs: no protoc download).
# Any stable Rust >= 1.89 (nalgebra 0.35's MSRV; edition 2024).
FROM rust:1-slim-bookworm AS builder
WORKDIR /src
# Build dependencies first so that code changes do not refetch/rebuild them. Cargo
# refuses a manifest whose declared targets ([[bin]], [[bench]]) have no file, so each
# gets a stub here (tests/dockerfile.rs checks that none is missing), and a workspace
# whose members' manifests are missing: the load tool's (tools/kinserve-load) is
# copied and its main.rs stubbed too. It stays a stub: the image carries the server
# alone, built with `-p kinserve` (only its own dependencies and features).
COPY Cargo.toml Cargo.lock build.rs ./
COPY tools/kinserve-load/Cargo.toml ./tools/kinserve-load/
COPY proto ./proto
RUN mkdir -p src benches examples tools/kinserve-load/src \
    && echo 'fn main() {}' > src/main.rs && echo '' > src/lib.rs \
    && echo 'fn main() {}' > tools/kinserve-load/src/main.rs \
    && echo 'fn main() {}' > benches/core.rs && echo 'fn main() {}' > benches/json.rs \
    && echo 'fn main() {}' > examples/conformance.rs \
    && cargo build --release --locked -p kinserve --bin kinserve \
    && rm -rf src benches examples
COPY src ./src
COPY benches ./benches
COPY examples ./examples
RUN touch src/main.rs src/lib.rs build.rs \
    && cargo build --release --locked -p kinserve --bin kinserve \
    && strip target/release/kinserve

FROM debian:bookworm-slim AS runtime
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates curl \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin kinserve
COPY --from=builder /src/target/release/kinserve /usr/local/bin/kinserve
COPY robots /opt/kinserve/robots
USER 10001:10001
ENV KINSERVE_HTTP_ADDR=0.0.0.0:8080 \
    KINSERVE_GRPC_ADDR=0.0.0.0:50051 \
    KINSERVE_ROBOTS_DIR=/opt/kinserve/robots
EXPOSE 8080 50051
HEALTHCHECK --interval=10s --timeout=2s --start-period=5s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/kinserve"]
