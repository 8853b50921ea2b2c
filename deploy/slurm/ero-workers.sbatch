#!/bin/bash
# ero-worker processes as a Slurm job array: one worker per array task, with as many simulation
# threads as the task has CPUs. Workers keep no state, so an array of any size, started at any
# time, joins a running project, and a task cancelled or preempted loses nothing (its leases go
# back to the server). docs/deploy.md.
#
#   sbatch --array=0-99 --cpus-per-task=16 deploy/slurm/ero-workers.sbatch [ero-worker options...]
#
# Settings, from the environment sbatch passes on (all optional):
#   ERO_BIN_DIR            folder with ero-worker (default: PATH)
#   ERO_SERVER             the server's host:port; default: read from ERO_ADDRESS_FILE
#   ERO_ADDRESS_FILE       written by ero-server.sbatch (default $HOME/.ero-server.address);
#                          waited for, until the server job it names runs, up to
#                          ERO_WAIT_SECONDS (default 600)
#   ERO_WORKER_TOKEN_FILE  the server's worker token (or ERO_WORKER_TOKEN itself)
#   ERO_TLS_CA             the CA that signed the server's certificate (PEM): connect with TLS
#   ERO_TLS=1              connect with TLS, trusting the system's CAs
#   ERO_STOP_GRACE         seconds a worker finishes its tasks after SIGTERM (default 20; keep
#                          it below the cluster's KillWait, after which SIGKILL comes)
#SBATCH --job-name=ero-workers
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=ero-workers-%A_%a.out
set -euo pipefail

bin=${ERO_BIN_DIR:+$ERO_BIN_DIR/}ero-worker
address_file=${ERO_ADDRESS_FILE:-$HOME/.ero-server.address}
server=${ERO_SERVER:-}
# The address file is current when the job it names is running (a file a finished server job
# left names a job that is not).
current() {
  [ -s "$address_file" ] || return 1
  local job
  job=$(sed -n 2p "$address_file")
  [ -n "$job" ] && command -v squeue >/dev/null || return 0
  [ "$(squeue --noheader --jobs="$job" --format=%T 2>/dev/null)" = RUNNING ]
}
if [ -z "$server" ]; then
  for _ in $(seq "${ERO_WAIT_SECONDS:-600}"); do
    current && break
    sleep 1
  done
  current || { echo "error: no running server's address in $address_file" >&2; exit 2; }
  server=$(head -n 1 "$address_file")
fi
threads=${SLURM_CPUS_PER_TASK:-1}
# JOB_TASK@host for an array's task, JOB@host for a job of one worker.
if [ -n "${SLURM_ARRAY_JOB_ID:-}" ]; then
  name=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}@$(hostname -s)
else
  name=${SLURM_JOB_ID:-local}@$(hostname -s)
fi
args=(--server "$server" --threads "$threads" --name "$name"
      --stop-grace "${ERO_STOP_GRACE:-20}")
[ -n "${ERO_WORKER_TOKEN_FILE:-}" ] && args+=(--token-file "$ERO_WORKER_TOKEN_FILE")
[ -n "${ERO_TLS_CA:-}" ] && args+=(--tls-ca "$ERO_TLS_CA")
[ "${ERO_TLS:-0}" = 1 ] && args+=(--tls)
echo "ero-worker $name: $threads threads for $server"
exec "$bin" "${args[@]}" "$@"
