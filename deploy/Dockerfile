# The `walker` binary and the repository's assets, for a Kubernetes Indexed Job
# (deploy/kubernetes/): docker build -f deploy/Dockerfile -t walker:latest .
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release -p walker-app --bin walker

FROM debian:bookworm-slim
COPY --from=build /src/target/release/walker /usr/local/bin/walker
COPY assets /walker/assets
WORKDIR /walker
ENTRYPOINT []
