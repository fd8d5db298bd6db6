# tilth job service: `docker build -t tilth .` then
# `docker run -p 8080:8080 -v tilth-data:/data tilth`.
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
# .cargo/config.toml (x86-64-v3) is left out: the image is built for the x86-64 baseline, so that
# it runs on any x86-64 host.
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY migrations migrations
COPY benches benches
COPY tests tests
RUN cargo build --release --locked --bin tilth \
    && strip target/release/tilth

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends curl ca-certificates \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /data tilth \
    && mkdir -p /data && chown tilth /data
COPY --from=build /src/target/release/tilth /usr/local/bin/tilth
USER tilth
VOLUME /data
ENV TILTH_ADDR=0.0.0.0:8080 TILTH_DB=/data/tilth.db
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=5s \
    CMD curl -fsS http://127.0.0.1:8080/readyz || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["tilth", "serve"]
