#!/usr/bin/env bash
# Screenshot of a recording in the rerun web viewer, taken by headless Chromium.
#
#   crates/carina-viz/scripts/screenshot.sh RECORDING.rrd OUT.png [SETTLE_S]
#
# Serves the recording with the venv's `rerun RECORDING --serve-web` bound to 127.0.0.1 only,
# opens the viewer in Debian's headless `chromium` (apt-get install -y chromium), saves a
# 1600x1000 screenshot SETTLE_S seconds (default 20) after the viewer has loaded, then stops the
# server.
# Environment: RERUN (default .venv/bin/rerun), CHROMIUM (default: chromium on PATH),
# WEB_PORT / GRPC_PORT (default 9190 / 9976).
set -euo pipefail

if [ $# -lt 2 ]; then
  echo "usage: $0 RECORDING.rrd OUT.png [SETTLE_S]" >&2
  exit 2
fi
rrd=$(realpath "$1")
out=$(realpath -m "$2")
settle=${3:-20}
root=$(cd "$(dirname "$0")/../../.." && pwd)
rerun=${RERUN:-$root/.venv/bin/rerun}
chromium=${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}
web_port=${WEB_PORT:-9190}
grpc_port=${GRPC_PORT:-9976}

[ -f "$rrd" ] || { echo "screenshot: no recording at $rrd" >&2; exit 1; }
[ -x "$rerun" ] || { echo "screenshot: $rerun missing: run \`make venv\`" >&2; exit 1; }
[ -n "$chromium" ] || { echo "screenshot: chromium missing: apt-get install -y chromium" >&2; exit 1; }

work=$(mktemp -d)
status=0
server_pid=
cleanup() {
  if [ -n "$server_pid" ]; then
    # The venv's `rerun` is a launcher that starts the real binary as a child: stop the group.
    kill -- "-$server_pid" 2>/dev/null || kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

setsid "$rerun" "$rrd" --serve-web --bind 127.0.0.1 --web-viewer-port "$web_port" --port "$grpc_port" \
  >"$work/server.log" 2>&1 &
server_pid=$!

viewer="http://127.0.0.1:$web_port"
for _ in $(seq 1 150); do
  if python3 -c "import urllib.request,sys; urllib.request.urlopen(sys.argv[1], timeout=1)" "$viewer/" 2>/dev/null; then
    break
  fi
  kill -0 "$server_pid" 2>/dev/null || { cat "$work/server.log" >&2; echo "screenshot: rerun exited" >&2; exit 1; }
  sleep 0.2
done

# The viewer page, pointed at the server's gRPC proxy that holds the recording.
url="$viewer/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A$grpc_port%2Fproxy"
rm -f "$out"
# Chromium's --screenshot/--virtual-time-budget captures before the viewer's WebAssembly has
# compiled, so the capture goes over the DevTools protocol once the page has loaded.
python3 "$(dirname "$0")/cdp_screenshot.py" "$chromium" "$url" "$out" --settle-s "$settle" \
  || status=$?
if [ "${status:-0}" -ne 0 ] || [ ! -s "$out" ]; then
  tail -n 20 "$work/server.log" >&2
  echo "screenshot: no screenshot of a loaded viewer (see above)" >&2
  exit 1
fi
echo "screenshot: $out ($url)"
