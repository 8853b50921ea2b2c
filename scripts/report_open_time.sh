#!/usr/bin/env bash
# How long a report takes to open, in real time (docs/report.md, "Size and speed"): writes the
# report of RESULTS_DIR, serves it on loopback and opens it TRIES times in headless Chromium
# (1200 x 800, WebGL through SwiftShader), printing when the page's self-test says each chart
# in view was drawn (ms since the page began to load). Chromium's virtual time is not used:
# it freezes the page's clock while scripts run.
#   scripts/report_open_time.sh RESULTS_DIR [TRIES]
set -euo pipefail
results=${1:?usage: $0 RESULTS_DIR [TRIES]}
tries=${2:-3}
root="$(cd "$(dirname "$0")/.." && pwd)"
work=$(mktemp -d)
trap 'kill "$server" 2>/dev/null || true; rm -rf "$work"' EXIT
"$root/build/client/ero" report "$results" -o "$work/report.html"
# The page under test in a frame; a second frame that answers after 10 s holds the outer
# page's load (when --dump-dom prints it) until the self-test has been copied out.
cat > "$work/open.html" <<'HTML'
<html><body><iframe id="report" src="report.html#selftest" style="width:1200px;height:800px"></iframe>
<script>
const poll = setInterval(() => {
  const test = document.getElementById('report').contentDocument.getElementById('ero-selftest');
  if (!test) return;
  const pre = document.createElement('pre');
  pre.id = 'copied';
  pre.textContent = test.textContent;
  document.body.appendChild(pre);
  clearInterval(poll);
}, 50);
</script><iframe src="/hold"></iframe></body></html>
HTML
cat > "$work/serve.py" <<'PY'
import http.server, socketserver, sys, time
class Handler(http.server.SimpleHTTPRequestHandler):
    def do_GET(self):
        if self.path == '/hold':
            time.sleep(10)
            self.send_response(204)
            self.end_headers()
            return
        super().do_GET()
    def log_message(self, *args):
        pass
socketserver.ThreadingTCPServer.allow_reuse_address = True
with socketserver.ThreadingTCPServer(('127.0.0.1', 0), Handler) as s:
    print(s.server_address[1], flush=True)
    s.serve_forever()
PY
(cd "$work" && exec python3 serve.py > port) &
server=$!
until [ -s "$work/port" ]; do sleep 0.1; done
port=$(cat "$work/port")
for i in $(seq 1 "$tries"); do
  rm -rf "$work/profile"
  chromium --headless --no-sandbox --use-gl=swiftshader --enable-unsafe-swiftshader \
      --disable-gpu-sandbox --no-first-run --window-size=1300,900 \
      --user-data-dir="$work/profile" --dump-dom "http://127.0.0.1:$port/open.html" 2>/dev/null |
    grep -o '"drawn_in_view_ms":{[^}]*}' || echo "try $i: no self-test"
done
