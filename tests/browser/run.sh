#!/usr/bin/env bash
# The web inspector (GET /) in a real headless Chromium: Debian's `chromium`, driven by
# playwright-core (tests/browser/inspector.test.mjs) against the real release server.
#
#   cargo build --release && bash tests/browser/run.sh
#   KINSERVE_BIN=/path/to/kinserve bash tests/browser/run.sh
#
# Installs chromium with apt-get when /usr/bin/chromium is missing (needs root or sudo)
# and the node dependencies with `npm ci`; starts the server on free loopback ports,
# waits for /readyz, runs the test, stops the server. Screenshots and the server log go
# to target/browser/.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
BIN="${KINSERVE_BIN:-target/release/kinserve}"
OUT="$ROOT/target/browser"
mkdir -p "$OUT"

if [ ! -x "$BIN" ]; then
    echo "no server binary at $BIN: run \`cargo build --release\` or set KINSERVE_BIN" >&2
    exit 1
fi

if [ ! -x /usr/bin/chromium ]; then
    echo "== installing chromium (apt-get)"
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends chromium
fi
/usr/bin/chromium --version 2>/dev/null || true

echo "== npm ci (tests/browser)"
(cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)

# Two free loopback ports (the kernel picks them; released just before the server binds).
read -r HTTP_PORT GRPC_PORT < <(node -e '
const net = require("net");
const free = () => new Promise((ok) => { const s = net.createServer(); s.listen(0, "127.0.0.1", () => { const p = s.address().port; s.close(() => ok(p)); }); });
(async () => { const a = await free(); let b = await free(); while (b === a) b = await free(); console.log(a, b); })();
')
URL="http://127.0.0.1:$HTTP_PORT"

echo "== starting $BIN on $URL (gRPC 127.0.0.1:$GRPC_PORT)"
"$BIN" --http-addr "127.0.0.1:$HTTP_PORT" --grpc-addr "127.0.0.1:$GRPC_PORT" --robots-dir robots \
    >"$OUT/server.log" 2>&1 &
SERVER=$!
stop() {
    if kill -0 "$SERVER" 2>/dev/null; then
        kill -TERM "$SERVER" 2>/dev/null || true
        wait "$SERVER" 2>/dev/null || true
    fi
}
trap stop EXIT

ready=""
for _ in $(seq 1 150); do
    if ! kill -0 "$SERVER" 2>/dev/null; then
        echo "the server exited; its log:" >&2
        cat "$OUT/server.log" >&2
        exit 1
    fi
    if node -e 'fetch(process.argv[1]).then((r) => process.exit(r.ok ? 0 : 1), () => process.exit(1))' \
        "$URL/readyz"; then
        ready=1
        break
    fi
    sleep 0.2
done
if [ -z "$ready" ]; then
    echo "the server did not become ready in 30 s; its log:" >&2
    cat "$OUT/server.log" >&2
    exit 1
fi

echo "== the browser test"
KINSERVE_URL="$URL" SCREENSHOT_DIR="$OUT" node tests/browser/inspector.test.mjs
echo "== screenshots: $(ls "$OUT"/*.png | tr '\n' ' ')"
