# ERO on Debian 12: builds the project with the same scripts a developer uses and runs `ero`.
#   docker build -f docker/Dockerfile -t ero .
#   docker run --rm ero simulate examples/creatures/snake.json
# (Not built in this project's CI: the CI machines have no Docker engine.)
FROM debian:12 AS build
WORKDIR /ero
COPY . .
RUN ./scripts/setup.sh --test && ./scripts/build.sh \
 && ctest --test-dir build --output-on-failure -j"$(nproc)"

FROM debian:12
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libode8 libprotobuf32 libfmt9 libgrpc++1.51 libcpp-httplib0.11 \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /ero
COPY --from=build /ero/build/client/ero /usr/local/bin/ero
COPY --from=build /ero/examples /ero/examples
ENTRYPOINT ["ero"]
