# The flapsweep image: the release binary (the API and the worker in one), its migrations and its
# configs on a slim Debian. docs/deploy.md documents the build; .ci/run checks this file against it.
#
#   docker build -t flapsweep .
#   docker run --rm flapsweep worker --help

FROM rust:1.95-bookworm AS build
WORKDIR /src
# The manifests first, so that the dependency layer is cached while the sources change.
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY benches benches
COPY examples examples
COPY migrations migrations
COPY web web
COPY configs configs
RUN cargo build --release --locked --bin flapsweep

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --home-dir /opt/flapsweep flapsweep
COPY --from=build /src/target/release/flapsweep /usr/local/bin/flapsweep
COPY migrations /opt/flapsweep/migrations
COPY configs /opt/flapsweep/configs
WORKDIR /opt/flapsweep
USER flapsweep
EXPOSE 8080
ENTRYPOINT ["flapsweep"]
CMD ["serve", "--bind", "0.0.0.0:8080"]
