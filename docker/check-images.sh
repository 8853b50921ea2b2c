#!/bin/bash
# Runs the three images' binaries, each in its own image's file system (chroot as uid 10001:
# with only its own libraries; no container runtime can start containers on this project's
# machines), as one server, one worker and the client: a quick project submitted, watched,
# downloaded, and compared with `ero run` in the client's; exits 1 when they differ.
# Needs the images built with podman (docs/deploy.md, "Containers"): localhost/ero-server,
# localhost/ero-worker, localhost/ero. Root (chroot). Not part of the test suite: building the
# images takes about 15 minutes on two cores and needs a base image (mmdebstrap).
set -u
for t in ero-server ero-worker ero; do
  podman rm -f chk-$t >/dev/null 2>&1
  podman create --name chk-$t localhost/$t >/dev/null || exit 1
done
S=$(podman mount chk-ero-server) W=$(podman mount chk-ero-worker) C=$(podman mount chk-ero)
as_ero() { root=$1; shift; chroot --userspec=10001:10001 "$root" env HOME=/var/lib/ero "$@"; }
as_ero "$S" /usr/local/bin/ero-server --listen 127.0.0.1:50931 --data-dir /var/lib/ero/data \
  --metrics 127.0.0.1:50932 > /tmp/chk-server.log 2>&1 &
sleep 1
as_ero "$W" /usr/local/bin/ero-worker --server 127.0.0.1:50931 --name image-worker > /tmp/chk-worker.log 2>&1 &
sleep 1
cd "$C/var/lib/ero"
id=$(as_ero "$C" sh -c 'cd /var/lib/ero && ero --server 127.0.0.1:50931 submit examples/quick_look.txtpb')
as_ero "$C" sh -c "cd /var/lib/ero && ero --server 127.0.0.1:50931 watch $id | tail -1 && ero --server 127.0.0.1:50931 download $id -o results/got && ero run examples/quick_look.txtpb --out results/local --quiet && ero --server 127.0.0.1:50931 workers"
rc=0
diff -r "$C/var/lib/ero/results/local" "$C/var/lib/ero/results/got" && echo "images: results equal ero run's" || rc=1
curl -s http://127.0.0.1:50932/metrics | grep -E "^ero_(build_info|results_accepted_total)"
pkill -f "listen 127.0.0.1:50931"; pkill -f "image-worker"; sleep 1
for t in ero-server ero-worker ero; do podman umount chk-$t >/dev/null; podman rm -f chk-$t >/dev/null; done
exit $rc
