#!/bin/bash
# ero-server as a Slurm job of its own: one task, one CPU (the server evaluates nothing), for as
# long as the partition allows. It writes its address (host:port, then its job id) to
# ERO_ADDRESS_FILE and to the job's output; the workers' job (ero-workers.sbatch) reads it from there. docs/deploy.md.
#
#   sbatch deploy/slurm/ero-server.sbatch [ero-server options...]
#
# Settings, from the environment sbatch passes on (all optional):
#   ERO_BIN_DIR            folder with ero-server (default: PATH)
#   ERO_PORT               port to listen on (default 50051)
#   ERO_LISTEN             host:port to listen on (default 0.0.0.0:$ERO_PORT: every interface)
#   ERO_DATA_DIR           the server's --data-dir (default $HOME/ero-data; a shared or local
#                          disk of the node, kept between jobs: a new job goes on where it stopped)
#   ERO_ADDRESS_FILE       where to write host:port (default $HOME/.ero-server.address)
#   ERO_TLS_CERT, ERO_TLS_KEY   TLS certificate and key (PEM); without them the server listens
#                          in plaintext, for a trusted cluster network only
#   ERO_CLIENT_TOKEN_FILE, ERO_WORKER_TOKEN_FILE   token files (or ERO_CLIENT_TOKEN and
#                          ERO_WORKER_TOKEN themselves)
# On the job's end (scancel, or its time limit) Slurm sends SIGTERM: the server saves the
# generation in progress and stops; KillWait (slurm.conf) must leave it a few seconds.
#SBATCH --job-name=ero-server
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=ero-server-%j.out
set -euo pipefail

bin=${ERO_BIN_DIR:+$ERO_BIN_DIR/}ero-server
port=${ERO_PORT:-50051}
listen=${ERO_LISTEN:-0.0.0.0:$port}
data_dir=${ERO_DATA_DIR:-$HOME/ero-data}
address_file=${ERO_ADDRESS_FILE:-$HOME/.ero-server.address}

host=${listen%:*}
if [ "$host" = 0.0.0.0 ] || [ "$host" = "[::]" ]; then
  host=$(hostname -f 2>/dev/null || hostname)
fi
args=(--listen "$listen" --data-dir "$data_dir")
if [ -n "${ERO_TLS_CERT:-}" ]; then
  args+=(--tls-cert "$ERO_TLS_CERT" --tls-key "${ERO_TLS_KEY:?ERO_TLS_CERT needs ERO_TLS_KEY}")
elif [ "${listen%:*}" != 127.0.0.1 ] && [ "${listen%:*}" != localhost ]; then
  args+=(--plaintext)
fi
[ -n "${ERO_CLIENT_TOKEN_FILE:-}" ] && args+=(--client-token-file "$ERO_CLIENT_TOKEN_FILE")
[ -n "${ERO_WORKER_TOKEN_FILE:-}" ] && args+=(--worker-token-file "$ERO_WORKER_TOKEN_FILE")

mkdir -p "$data_dir"
# Written before the server listens (workers retry until it does): the address, then this job's
# id, by which workers tell this server's file from one a finished job left.
printf '%s\n%s\n' "$host:${listen##*:}" "${SLURM_JOB_ID:-}" >"$address_file.tmp"
mv "$address_file.tmp" "$address_file"
echo "ero-server address: $host:${listen##*:} (job ${SLURM_JOB_ID:-none}, written to $address_file)"
exec "$bin" "${args[@]}" "$@"
