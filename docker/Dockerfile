# ERO's three images from one multi-stage build: ero-server, ero-worker and the ero client, each
# a Debian 12 runtime with exactly the shared libraries its binary loads, run as a non-root user.
#   docker build -f docker/Dockerfile --target ero-server -t ero-server .
#   docker build -f docker/Dockerfile --target ero-worker -t ero-worker .
#   docker build -f docker/Dockerfile --target ero -t ero .
# or all at once with docker/compose.yaml (docs/deploy.md). Pass
# --build-arg ERO_GIT_COMMIT=$(git rev-parse --short=12 HEAD) for `--version` to name the commit
# (.dockerignore leaves .git out of the build context).
# Checked in this project's CI: DeployTest holds each LIBRARIES list to
# docker/runtime-packages.sh (ldd, dpkg -S) of the binary built here; the CI machines have no
# container engine, so no image is built or run there (docs/deploy.md says what was run).
ARG DEBIAN=debian:12

# The build: the project's own set-up and build scripts, as on a developer's machine.
FROM ${DEBIAN} AS build
WORKDIR /src
COPY . .
ARG ERO_GIT_COMMIT=""
RUN ./scripts/build.sh -DERO_BUILD_TESTS=OFF -DERO_BUILD_BENCH=OFF \
      -DERO_GIT_COMMIT="${ERO_GIT_COMMIT}" \
 && strip build/server/ero-server build/worker/ero-worker build/client/ero

# What every runtime image shares: the user (uid 10001) and its home.
FROM ${DEBIAN} AS runtime
RUN groupadd --system --gid 10001 ero \
 && useradd --system --uid 10001 --gid ero --home-dir /var/lib/ero --create-home ero
WORKDIR /var/lib/ero

FROM runtime AS ero-server
ARG LIBRARIES="libabsl20220623 libbrotli1 libc-ares2 libc6 libcivetweb1 libcpp-httplib0.11 \
  libfmt9 libgcc-s1 libgrpc++1.51 libgrpc29 libjemalloc2 libprometheus-cpp-core1.0 \
  libprometheus-cpp-pull1.0 libprotobuf32 libre2-9 libspdlog1.10 libsqlite3-0 libssl3 libstdc++6 \
  zlib1g"
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends ${LIBRARIES} \
 && rm -rf /var/lib/apt/lists/* \
 && mkdir -p /var/lib/ero/data && chown ero:ero /var/lib/ero/data
COPY --from=build /src/build/server/ero-server /usr/local/bin/ero-server
USER ero
VOLUME /var/lib/ero/data
# gRPC (clients and workers), the health service alone (plaintext, for probes), metrics.
EXPOSE 50051 50052 9090
ENTRYPOINT ["ero-server"]
CMD ["--listen", "0.0.0.0:50051", "--plaintext", "--data-dir", "/var/lib/ero/data", \
     "--health-listen", "0.0.0.0:50052", "--metrics", "0.0.0.0:9090", "--drain-seconds", "2"]

FROM runtime AS ero-worker
# ca-certificates: `--tls` trusts the system's CAs.
ARG LIBRARIES="libabsl20220623 libc-ares2 libc6 libccd2 libfmt9 libgcc-s1 libgrpc++1.51 \
  libgrpc29 libjemalloc2 libode8 libprotobuf32 libre2-9 libspdlog1.10 libssl3 libstdc++6 \
  zlib1g"
ARG EXTRA="ca-certificates"
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      ${LIBRARIES} ${EXTRA} \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/worker/ero-worker /usr/local/bin/ero-worker
USER ero
# --server from ERO_SERVER, the token from ERO_WORKER_TOKEN or --token-file; threads: one per
# core the container may use.
ENTRYPOINT ["ero-worker"]

FROM runtime AS ero
ARG LIBRARIES="libabsl20220623 libbrotli1 libc-ares2 libc6 libccd2 libcpp-httplib0.11 libfmt9 \
  libgcc-s1 libgrpc++1.51 libgrpc29 libjemalloc2 libode8 libprotobuf32 libre2-9 libspdlog1.10 \
  libsqlite3-0 libssl3 libstdc++6 zlib1g"
ARG EXTRA="ca-certificates"
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      ${LIBRARIES} ${EXTRA} \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/client/ero /usr/local/bin/ero
COPY --from=build --chown=ero:ero /src/examples /var/lib/ero/examples
USER ero
ENTRYPOINT ["ero"]
