#!/bin/sh
# Hosts that are really apart: ero-server in one network namespace, two ero-workers in two
# others, joined to it by veth pairs on their own subnets, the client in the server's
# namespace. The project's results must equal those of `ero run` on this host.
#   netns_test.sh ERO ERO_SERVER ERO_WORKER
# Needs root (ip netns); exits 77 (skipped) with a message where that is not permitted.
set -u
ERO=$1 SERVER=$2 WORKER=$3
if [ "$(id -u)" != 0 ]; then echo "skipped: ip netns needs root"; exit 77; fi
if ! command -v ip >/dev/null 2>&1; then echo "skipped: no ip command (iproute2)"; exit 77; fi
tag=ero$$
srv=$tag-srv w1=$tag-w1 w2=$tag-w2
dir=$(mktemp -d)
cleanup() {
  rc=$?
  for ns in $srv $w1 $w2; do
    ip netns pids $ns 2>/dev/null | xargs -r kill -9 2>/dev/null
    ip netns del $ns 2>/dev/null
  done
  rm -rf "$dir"
  exit $rc
}
trap cleanup EXIT
if ! ip netns add $srv 2>"$dir/err"; then
  echo "skipped: ip netns add not permitted here: $(cat "$dir/err")"; exit 77
fi
ip netns add $w1 && ip netns add $w2 || { echo "FAIL: ip netns add"; exit 1; }
# srv <-> w1 on 10.77.1.0/24, srv <-> w2 on 10.77.2.0/24.
ip link add ${tag}a type veth peer name ${tag}b || { echo "FAIL: veth"; exit 1; }
ip link add ${tag}c type veth peer name ${tag}d || { echo "FAIL: veth"; exit 1; }
ip link set ${tag}a netns $srv && ip link set ${tag}b netns $w1
ip link set ${tag}c netns $srv && ip link set ${tag}d netns $w2
ip -n $srv addr add 10.77.1.1/24 dev ${tag}a && ip -n $w1 addr add 10.77.1.2/24 dev ${tag}b
ip -n $srv addr add 10.77.2.1/24 dev ${tag}c && ip -n $w2 addr add 10.77.2.2/24 dev ${tag}d
for ns in $srv $w1 $w2; do ip -n $ns link set lo up; done
ip -n $srv link set ${tag}a up && ip -n $srv link set ${tag}c up
ip -n $w1 link set ${tag}b up && ip -n $w2 link set ${tag}d up

cat > "$dir/spec.txtpb" <<'SPEC'
name: "netns" population_size: 16 generations: 3 initial_population: RANDOM
evaluation { seconds: 10 }
SPEC
port=50917
ip netns exec $srv "$SERVER" --listen 0.0.0.0:$port --plaintext --data-dir "$dir/data" >"$dir/server.log" 2>&1 &
ip netns exec $w1 "$WORKER" --server 10.77.1.1:$port --threads 1 --name w1 >"$dir/w1.log" 2>&1 &
ip netns exec $w2 "$WORKER" --server 10.77.2.1:$port --threads 1 --name w2 >"$dir/w2.log" 2>&1 &
# The workers cannot see each other, nor the server's loopback.
if ip netns exec $w1 ping -c1 -W1 10.77.2.2 >/dev/null 2>&1; then
  echo "FAIL: the worker namespaces are not apart"; exit 1
fi
client() { ip netns exec $srv "$ERO" --server 127.0.0.1:$port "$@"; }
# Both workers registered before the project goes in, so that both get work.
for i in $(seq 100); do
  registered=$(client workers 2>/dev/null)
  echo "$registered" | grep -q " w1 " && echo "$registered" | grep -q " w2 " && break
  sleep 0.1
done
id=$(client submit "$dir/spec.txtpb") || { echo "FAIL: submit"; cat "$dir/server.log"; exit 1; }
timeout 120 sh -c "ip netns exec $srv '$ERO' --server 127.0.0.1:$port watch $id" >"$dir/watch.log" 2>&1 \
  || { echo "FAIL: watch"; cat "$dir/watch.log" "$dir/server.log" "$dir/w1.log" "$dir/w2.log"; exit 1; }
client download "$id" -o "$dir/got" >/dev/null || { echo "FAIL: download"; exit 1; }
workers=$(client workers 2>&1)
echo "$workers" | grep -q " w1 " && echo "$workers" | grep -q " w2 " \
  || { echo "FAIL: both workers should be registered:"; echo "$workers"; exit 1; }
# Both did some of the work.
for w in w1 w2; do
  done_tasks=$(echo "$workers" | awk -v w=$w '$2 == w {print $5}')
  [ "${done_tasks:-0}" -gt 0 ] || { echo "FAIL: $w evaluated nothing"; echo "$workers"; exit 1; }
done
"$ERO" run "$dir/spec.txtpb" --out "$dir/local" --quiet || { echo "FAIL: ero run"; exit 1; }
if ! diff -r "$dir/local" "$dir/got" >/dev/null; then
  echo "FAIL: the results differ from ero run's"; diff -r "$dir/local" "$dir/got" | head; exit 1
fi
echo "ok: server and two workers in separate namespaces; results equal ero run's"
