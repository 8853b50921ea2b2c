#!/bin/bash
# A real one-node Slurm cluster on this machine (Debian's slurm-wlm and munge, started here as
# root and stopped by pid at the end) runs deploy/slurm/: ero-server.sbatch as a job of its own
# on loopback, ero-workers.sbatch as a two-task job array, one array task cancelled with scancel
# while the project runs and a third worker submitted late. The project's downloaded results
# must equal `ero run`'s for the same spec and seed.
#   slurm_test.sh ERO ERO_SERVER ERO_WORKER
# Never skipped: where the cluster cannot start (not root, a package missing, a daemon that
# dies) it says why and fails.
set -u
ERO=$(realpath "$1") SERVER=$(realpath "$2") WORKER=$(realpath "$3")
source_dir=$(cd "$(dirname "$0")/.." && pwd)
fail() { echo "FAIL: $*"; exit 1; }

[ "$(id -u)" = 0 ] || fail "a Slurm cluster needs root to start (run as root; scripts/setup.sh --test installs slurm-wlm and munge)"
for tool in munged mungekey slurmctld slurmd sbatch squeue scancel sinfo; do
  command -v $tool >/dev/null 2>&1 || fail "$tool is missing: apt-get install slurm-wlm munge (scripts/setup.sh --test)"
done
[ "$(dirname "$SERVER")" = "$(dirname "$WORKER")" ] || bin_dirs_differ=1

dir=$(mktemp -d /tmp/ero-slurm.XXXXXX)
chmod 755 "$dir"
pids=()
cleanup() {
  rc=$?
  if [ -n "${SLURM_CONF:-}" ]; then
    scancel --full --quiet --user=root 2>/dev/null
    sleep 1
  fi
  for f in slurmd slurmctld munge/munged; do
    [ -s "$dir/$f.pid" ] && kill "$(cat "$dir/$f.pid")" 2>/dev/null
  done
  sleep 0.5
  for f in slurmd slurmctld munge/munged; do
    [ -s "$dir/$f.pid" ] && kill -9 "$(cat "$dir/$f.pid")" 2>/dev/null
  done
  # Whatever a job left behind (a worker whose job was killed with its step).
  pkill -9 -f "$dir/" 2>/dev/null
  if [ $rc != 0 ]; then
    for log in "$dir"/*.log "$dir"/*.out "$dir"/munge/*.log; do
      [ -f "$log" ] && { echo "--- $log"; tail -n 30 "$log"; }
    done
  fi
  rm -rf "$dir"
  exit $rc
}
trap cleanup EXIT

# Munge: its own key, socket and daemon, run as the munge user.
mkdir -p "$dir/munge" && chown munge:munge "$dir/munge" && chmod 755 "$dir/munge"
runuser -u munge -- mungekey --create --keyfile="$dir/munge/munge.key" \
  || fail "mungekey could not create a key"
runuser -u munge -- munged --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
  --seed-file="$dir/munge/munged.seed" || fail "munged did not start"

# Slurm: one node, this host, on ports of this test's own.
node=$(hostname -s)
base=$((20000 + $$ % 20000))
mkdir -p "$dir/state" "$dir/spool"
cat >"$dir/slurm.conf" <<CONF
ClusterName=ero-test
SlurmctldHost=$node
SlurmUser=root
SlurmctldPort=$base
SlurmdPort=$((base + 1))
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
KillWait=5
# Four CPUs on a two-core machine: the server's job and three workers' run at once.
SlurmdParameters=config_overrides
NodeName=$node CPUs=4 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
slurmctld || fail "slurmctld did not start"
slurmd || fail "slurmd did not start"
for _ in $(seq 60); do
  state=$(sinfo --noheader --format=%T 2>/dev/null)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "$state" = idle ] || fail "the node is not idle after 30 s (sinfo: '$state')"
echo "cluster up: $(sinfo --noheader --format='%P %D %T %N %c')"

# The server's job, on loopback, with tokens.
head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$dir/client.token"
head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$dir/worker.token"
port=$((base + 2))
export ERO_BIN_DIR=$(dirname "$SERVER") ERO_ADDRESS_FILE=$dir/address
export ERO_WORKER_TOKEN_FILE=$dir/worker.token
submit() {  # sbatch ..., prints the job id
  sbatch --parsable --chdir="$dir" "$@" | cut -d';' -f1
}
server_job=$(ERO_LISTEN=127.0.0.1:$port ERO_DATA_DIR=$dir/data \
  ERO_CLIENT_TOKEN_FILE=$dir/client.token \
  submit --output="$dir/server-%j.out" "$source_dir/deploy/slurm/ero-server.sbatch") \
  || fail "sbatch ero-server.sbatch"
for _ in $(seq 100); do [ -s "$dir/address" ] && break; sleep 0.2; done
[ -s "$dir/address" ] || fail "ero-server.sbatch wrote no address"
address=$(head -n 1 "$dir/address")
[ "$(sed -n 2p "$dir/address")" = "$server_job" ] || fail "the address file does not name job $server_job"
[ "$address" = "127.0.0.1:$port" ] || fail "address file says '$address', not 127.0.0.1:$port"
grep -q "ero-server address: 127.0.0.1:$port" "$dir"/server-*.out || fail "the job's output names no address"
client() { "$ERO" --server "$address" --token-file "$dir/client.token" "$@"; }
for _ in $(seq 100); do client list >/dev/null 2>&1 && break; sleep 0.2; done
client list >/dev/null || fail "the server job is not answering on $address"

# Two workers as a job array; worker binaries from the same build.
if [ -n "${bin_dirs_differ:-}" ]; then export ERO_BIN_DIR=$(dirname "$WORKER"); fi
array=$(submit --array=0-1 --output="$dir/workers-%A_%a.out" \
  "$source_dir/deploy/slurm/ero-workers.sbatch") || fail "sbatch --array=0-1 ero-workers.sbatch"
for _ in $(seq 150); do
  registered=$(client workers 2>/dev/null)
  echo "$registered" | grep -q " ${array}_0@" && echo "$registered" | grep -q " ${array}_1@" && break
  sleep 0.2
done
echo "$registered" | grep -q " ${array}_1@" || fail "the array's workers did not register: $registered"
squeue --noheader --format='%i %T' | grep -q "^${array}_1 RUNNING" || fail "array task 1 is not running"

cat >"$dir/spec.txtpb" <<'SPEC'
name: "slurm" population_size: 24 generations: 40 initial_population: RANDOM
evaluation { seconds: 20 }
SPEC
id=$(client submit "$dir/spec.txtpb") || fail "submit"
generation() { client status "$id" --json | sed -n 's/.*"generation": *\([0-9]*\).*/\1/p' | head -1; }
done_by() {  # tasks done by the worker whose name starts with $1
  client workers | awk -v w="$1" 'index($2, w) == 1 {print $5}' | head -1
}
# Array task 1 works, then is cancelled mid-run.
for _ in $(seq 300); do
  g=$(generation)
  [ "${g:-0}" -ge 3 ] && [ "$(done_by "${array}_1@")" -gt 0 ] 2>/dev/null && break
  sleep 0.1
done
[ "${g:-0}" -ge 3 ] || fail "the project did not reach generation 3"
[ "${g:-0}" -lt 35 ] || fail "the project is at generation $g already: too late to cancel mid-run"
scancel "${array}_1" || fail "scancel ${array}_1"
echo "cancelled array task ${array}_1 in generation $g"
# A worker started late joins the running project.
late=$(submit --output="$dir/late-%j.out" "$source_dir/deploy/slurm/ero-workers.sbatch") \
  || fail "sbatch a late worker"
timeout 300 "$ERO" --server "$address" --token-file "$dir/client.token" watch "$id" \
  >"$dir/watch.log" 2>&1 || fail "watch: $(tail -n 3 "$dir/watch.log")"
client status "$id" | grep -q "^state *finished" || fail "the project did not finish: $(client status "$id")"
late_done=$(done_by "${late}@")
[ "${late_done:-0}" -gt 0 ] || fail "the late worker (job $late) evaluated nothing: $(client workers)"
for _ in $(seq 50); do
  squeue --noheader --format=%i | grep -q "^${array}_1$" || break
  sleep 0.2
done
squeue --noheader --format=%i | grep -q "^${array}_1$" && fail "array task 1 still in the queue"
grep -q "signal 15" "$dir/workers-${array}_1.out" \
  || fail "the cancelled worker did not see SIGTERM: $(cat "$dir/workers-${array}_1.out")"
client download "$id" -o "$dir/got" >/dev/null || fail "download"
"$ERO" run "$dir/spec.txtpb" --out "$dir/local" --quiet || fail "ero run"
if ! diff -r "$dir/local" "$dir/got" >/dev/null; then
  diff -r "$dir/local" "$dir/got" | head
  fail "the results differ from ero run's"
fi
# The server's job ends on scancel: SIGTERM, and it stops by itself.
scancel "$server_job"
for _ in $(seq 150); do
  squeue --noheader --format=%i | grep -q "^$server_job$" || break
  sleep 0.2
done
grep -q "ero-server stopped" "$dir"/server-*.out || fail "the server's job did not stop cleanly"
echo "ok: server job $server_job, worker array $array (task 1 cancelled in generation $g), late worker $late ($late_done tasks); results equal ero run's"
