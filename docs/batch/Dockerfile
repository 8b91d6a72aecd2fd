# illume on Debian 12 with lavapipe: build in one stage, run in a slim one.
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN scripts/setup.sh && cargo build --release -p illume-cli

FROM debian:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends libvulkan1 mesa-vulkan-drivers \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/illume /usr/local/bin/illume
ENTRYPOINT []
