# ERO on one Docker host: the server with its data on a volume, workers that scale, the client on
# demand. From the repository root (docs/deploy.md):
#   mkdir -p docker/secrets
#   openssl rand -hex 24 > docker/secrets/client.token
#   openssl rand -hex 24 > docker/secrets/worker.token
#   docker compose -f docker/compose.yaml up -d --scale worker=4
#   docker compose -f docker/compose.yaml run --rm client submit examples/swimming.txtpb
# Tokens come from the secrets above; to take them from the environment instead, leave out the
# --*-token-file arguments and the secrets, and set ERO_CLIENT_TOKEN and ERO_WORKER_TOKEN (server)
# and ERO_WORKER_TOKEN (workers) under `environment:`.
# DeployTest runs `docker-compose config` on this file; no container ran on the CI machines.

x-build: &build
  context: ..
  dockerfile: docker/Dockerfile
  args:
    ERO_GIT_COMMIT: ${ERO_GIT_COMMIT:-}

services:
  server:
    build:
      <<: *build
      target: ero-server
    image: ero-server:${ERO_TAG:-latest}
    command:
      - --listen=0.0.0.0:50051
      - --plaintext                 # the compose network only; TLS: docs/deploy.md
      - --data-dir=/var/lib/ero/data
      - --health-listen=0.0.0.0:50052
      - --metrics=0.0.0.0:9090
      - --drain-seconds=2
      - --client-token-file=/run/secrets/client_token
      - --worker-token-file=/run/secrets/worker_token
      - --log-format=json
    ports:
      - "127.0.0.1:50051:50051"     # the client, from this host
      - "127.0.0.1:9090:9090"       # Prometheus
    volumes:
      - ero-data:/var/lib/ero/data
    secrets: [client_token, worker_token]
    stop_grace_period: 30s          # SIGTERM: save the generation in progress, then stop
    restart: unless-stopped

  worker:
    build:
      <<: *build
      target: ero-worker
    image: ero-worker:${ERO_TAG:-latest}
    environment:
      ERO_SERVER: server:50051
    command:
      - --token-file=/run/secrets/worker_token
      - --stop-grace=20             # below stop_grace_period, after which SIGKILL comes
      - --log-format=json
    cpus: ${ERO_WORKER_CPUS:-2}     # each worker runs as many threads as this (its CPU limit)
    secrets: [worker_token]
    depends_on: [server]
    stop_grace_period: 30s
    restart: unless-stopped

  client:
    build:
      <<: *build
      target: ero
    image: ero:${ERO_TAG:-latest}
    profiles: [client]              # not started by `up`: `docker compose run --rm client ...`
    environment:
      ERO_SERVER: server:50051
    entrypoint: [ero, --token-file=/run/secrets/client_token]
    secrets: [client_token]
    volumes:
      - ../results:/var/lib/ero/results  # writable by uid 10001 (docs/deploy.md)

secrets:
  client_token:
    file: ./secrets/client.token
  worker_token:
    file: ./secrets/worker.token

volumes:
  ero-data: {}
