#!/usr/bin/env bash
# The service overhead, measured with kinserve-load against a release server in its own
# process, each figure next to its baseline from the same run:
#
#   * batched FK (1000 configurations a request) over gRPC, over HTTP/JSON and over
#     HTTP with protobuf bodies, against
#     the in-process batch engine doing the same requests (`--transport inproc`);
#   * 1-configuration FK requests at 32 concurrent streams over gRPC, against the empty
#     handler (gRPC health check) at the same concurrency: with every process's
#     default threads (32 connections, one stream each), and with the two cores
#     split between the two processes (a second server with `--io-threads 1`,
#     `kinserve-load --client-threads 1`, 32 streams on one connection), where the
#     client's and the server's threads no longer take turns on a core;
#   * the floor under any TCP transport (examples/tcp_floor.rs): the CPU time that
#     bare loopback TCP takes to carry the same request and answer sizes, with nothing
#     else done; from it and the in-process figure, the most that any server on TCP
#     could reach on this machine with the client beside it.
#
#   benches/wire.sh                      # ~1 minute; DURATION=10s for longer runs
#
# Environment: DURATION (each run, default 6s), ROBOT (panda), BATCH (1000),
# CONCURRENCY (batched runs, 4), ROUNDS (1; with more, the median of each figure),
# BIN (a directory holding prebuilt `kinserve` and `kinserve-load`, e.g. those of an
# older commit for an A/B run; default: build them), OUT (where results go).
# Writes $OUT/*.json and prints a table (also $OUT/table.md); OUT defaults to
# wire-bench/ under the cargo target directory (CARGO_TARGET_DIR when set).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
OUT="${OUT:-$TARGET/wire-bench}"
DURATION="${DURATION:-6s}"
ROBOT="${ROBOT:-panda}"
BATCH="${BATCH:-1000}"
CONC="${CONCURRENCY:-4}"
ROUNDS="${ROUNDS:-1}"
mkdir -p "$OUT"
rm -f "$OUT"/*.json

if [ -z "${BIN:-}" ]; then
  (cd "$ROOT" && cargo build --release --bins --example tcp_floor)
  BIN="$TARGET/release"
fi

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
HTTP_PORT=$(free_port)
GRPC_PORT=$(free_port)
"$BIN/kinserve" --http-addr "127.0.0.1:$HTTP_PORT" --grpc-addr "127.0.0.1:$GRPC_PORT" \
  --robots-dir "$ROOT/robots" >"$OUT/server.log" 2>&1 &
SERVER=$!
SPLIT_HTTP_PORT=$(free_port)
SPLIT_GRPC_PORT=$(free_port)
"$BIN/kinserve" --http-addr "127.0.0.1:$SPLIT_HTTP_PORT" --grpc-addr "127.0.0.1:$SPLIT_GRPC_PORT" \
  --robots-dir "$ROOT/robots" --io-threads 1 >"$OUT/server-split.log" 2>&1 &
SPLIT=$!
trap 'kill $SERVER $SPLIT 2>/dev/null || true; wait $SERVER $SPLIT 2>/dev/null || true' EXIT
for port in "$HTTP_PORT" "$SPLIT_HTTP_PORT"; do
  for _ in $(seq 100); do
    curl -sf "http://127.0.0.1:$port/readyz" >/dev/null 2>&1 && break
    sleep 0.1
  done
done

# The batched requests' sizes on the wire, for tcp_floor: q (8·B·n bytes) and the
# answer's poses (8·B·K·16 bytes, K = the robot's tips), plus their few other fields.
read -r REQ_BYTES ANS_BYTES < <(curl -sf "http://127.0.0.1:$HTTP_PORT/v1/robots/$ROBOT" | python3 -c "
import json, sys
d = json.load(sys.stdin); b = $BATCH
print(8 * b * d['dof'] + 32, 8 * b * len(d['tips']) * 16 + 64 + sum(len(t) + 2 for t in d['tips']))")
FLOOR="$BIN/examples/tcp_floor"
[ -x "$FLOOR" ] || FLOOR="$TARGET/release/examples/tcp_floor"

load() { # name args...
  local name=$1; shift
  "$BIN/kinserve-load" --no-progress --duration "$DURATION" --robot "$ROBOT" \
    --json "$OUT/$name.json" "$@" >"$OUT/$name.txt" 2>&1 || true
  tail -3 "$OUT/$name.txt" | head -2 | sed "s/^/  [$name] /"
}
for r in $(seq 1 "$ROUNDS"); do
  echo "== round $r/$ROUNDS (load average $(cut -d' ' -f1 /proc/loadavg))"
  load "inproc-r$r" --transport inproc --op fk --batch "$BATCH" --concurrency "$CONC" --robots-dir "$ROOT/robots"
  load "grpc-r$r" --transport grpc --target "127.0.0.1:$GRPC_PORT" --op fk --batch "$BATCH" --concurrency "$CONC"
  load "http-r$r" --transport http --target "127.0.0.1:$HTTP_PORT" --op fk --batch "$BATCH" --concurrency "$CONC"
  load "httppb-r$r" --transport http --http-body protobuf --target "127.0.0.1:$HTTP_PORT" --op fk --batch "$BATCH" --concurrency "$CONC"
  load "health-r$r" --transport grpc --target "127.0.0.1:$GRPC_PORT" --op health --concurrency 32
  load "unary-r$r" --transport grpc --target "127.0.0.1:$GRPC_PORT" --op fk --batch 1 --concurrency 32
  load "health-split-r$r" --transport grpc --target "127.0.0.1:$SPLIT_GRPC_PORT" --op health \
    --concurrency 32 --connections 1 --client-threads 1
  load "unary-split-r$r" --transport grpc --target "127.0.0.1:$SPLIT_GRPC_PORT" --op fk --batch 1 \
    --concurrency 32 --connections 1 --client-threads 1
  if [ -x "$FLOOR" ]; then
    "$FLOOR" --request "$REQ_BYTES" --answer "$ANS_BYTES" --concurrency "$CONC" \
      --seconds "${DURATION%s}" >"$OUT/floor-r$r.json" 2>/dev/null || true
    sed "s/^/  [floor-r$r] /" "$OUT/floor-r$r.json"
  fi
done

python3 - "$OUT" "$ROUNDS" <<'EOF'
import json, statistics, sys, os
out, rounds = sys.argv[1], int(sys.argv[2])
def res(name):
    vals = []
    for r in range(1, rounds + 1):
        p = os.path.join(out, f"{name}-r{r}.json")
        if os.path.exists(p):
            vals.append(json.load(open(p))["results"])
    return vals
def med(name, key, sub=None):
    v = [x[key][sub] if sub else x[key] for x in res(name)]
    return statistics.median(v) if v else float("nan")
inproc = med("inproc", "requests_per_s")
grpc = med("grpc", "requests_per_s")
http = med("http", "requests_per_s")
httppb = med("httppb", "requests_per_s")
health = med("health", "requests_per_s")
unary = med("unary", "requests_per_s")
p99 = med("unary", "latency_us", "p99")
health_p99 = med("health", "latency_us", "p99")
health_split = med("health-split", "requests_per_s")
unary_split = med("unary-split", "requests_per_s")
p99_split = med("unary-split", "latency_us", "p99")
health_p99_split = med("health-split", "latency_us", "p99")
def floor_cpu():
    v = []
    for r in range(1, rounds + 1):
        p = os.path.join(out, f"floor-r{r}.json")
        try:
            v.append(json.load(open(p))["cpu_us_per_request"])
        except (OSError, ValueError, KeyError):
            pass
    return statistics.median(v) if v else None
floor = floor_cpu()
errors = {n: sum(x["errors"] for x in res(n))
          for n in ["inproc", "grpc", "http", "httppb", "health", "unary", "health-split", "unary-split"]}
rows = [
    ("batched FK over gRPC / in process", f"{grpc:.0f} / {inproc:.0f} req/s", grpc / inproc, "≥ 0.6"),
    ("batched FK over HTTP/JSON / in process", f"{http:.0f} / {inproc:.0f} req/s", http / inproc, "≥ 0.25"),
    ("batched FK over HTTP/protobuf / in process", f"{httppb:.0f} / {inproc:.0f} req/s", httppb / inproc, "(binary option)"),
    ("1-config FK at 32 streams / empty handler", f"{unary:.0f} / {health:.0f} req/s", unary / health, "≥ 0.7"),
]
lines = ["| measure | figures | ratio | target |", "|---|---:|---:|---|"]
for name, fig, ratio, target in rows:
    lines.append(f"| {name} | {fig} | {ratio:.2f} | {target} |")
lines.append(f"| 1-config FK at 32 streams, p99 latency (empty handler's: {health_p99:.0f} µs) | {p99:.0f} µs | | ≤ 1000 µs |")
lines.append(f"| the same, cores split (server --io-threads 1, client 1 thread, 1 connection) / empty handler | "
             f"{unary_split:.0f} / {health_split:.0f} req/s | {unary_split / health_split:.2f} | ≥ 0.7 |")
lines.append(f"| its p99 latency (empty handler's: {health_p99_split:.0f} µs) | {p99_split:.0f} µs | | ≤ 1000 µs |")
if floor is not None:
    # The in-process run keeps every core busy: its CPU time per request is
    # cores / rate. A TCP transport costs at least that plus the bare TCP floor.
    cores = os.cpu_count() or 1
    inproc_cpu = cores * 1e6 / inproc
    lines.append(
        f"| ceiling of any TCP transport / in process (bare TCP: {floor:.0f} µs CPU a request, "
        f"in process {inproc_cpu:.0f} µs) | | {inproc_cpu / (inproc_cpu + floor):.2f} | |"
    )
text = "\n".join(lines)
print(text)
print("errors:", errors)
open(os.path.join(out, "table.md"), "w").write(text + "\n")
EOF
