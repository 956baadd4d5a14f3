# grasplab: the service image. Not built in CI (no Docker engine there); its steps mirror the
# README's run command (scripts/serve.sh): build the playground's files (scripts/build-web.sh:
# the WASM package and the vendored npm packages), build the `grasplab` binary in release, then
# `grasplab serve`.

# --- build ---------------------------------------------------------------------------------
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
# gcc for the bundled SQLite (rusqlite's `bundled` feature); node and npm for web/vendor.
RUN apt-get update && apt-get install -y --no-install-recommends gcc libc6-dev nodejs npm \
    && rm -rf /var/lib/apt/lists/*
COPY . .
RUN scripts/build-web.sh \
    && cargo build --release --locked -p grasplab \
    && cp target/release/grasplab /usr/local/bin/grasplab

# --- run -----------------------------------------------------------------------------------
FROM debian:bookworm-slim
RUN apt-get update && apt-get install -y --no-install-recommends ca-certificates curl \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /var/lib/grasplab --create-home grasplab
COPY --from=build /usr/local/bin/grasplab /usr/local/bin/grasplab
COPY --from=build /src/web /srv/grasplab/web
COPY --from=build /src/scenarios /srv/grasplab/scenarios
USER grasplab
WORKDIR /srv/grasplab
VOLUME ["/var/lib/grasplab"]
ENV GRASPLAB_ADDR=0.0.0.0:8080 \
    GRASPLAB_DATA_DIR=/var/lib/grasplab \
    GRASPLAB_WEB_DIR=/srv/grasplab/web
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=5s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# SIGTERM (docker stop) shuts down gracefully: running jobs finish or go back to the queue.
STOPSIGNAL SIGTERM
ENTRYPOINT ["grasplab"]
CMD ["serve"]
