#!/usr/bin/env bash
# kinserve's position IK against the CPU IK solvers on PyPI (Robotics Toolbox ik_LM,
# OptIK, Klampt, TRAC-IK), same targets, same seeds, same run, one thread each; every
# answer re-checked by Pinocchio. kinserve is measured in process (examples/ik_bench.rs),
# over gRPC (one target per call, and one batched call) and over HTTP (batched).
# Prints the table, also written to target/ik-bench/results.md (and results.json).
#
#   benches/ik/run.sh                    # from anywhere
#   COUNT=1000 benches/ik/run.sh         # a quick run
#
# Environment:
#   COUNT=10000          targets per robot
#   ROBOTS="panda ur5e iiwa14"
#   IK_VENV=/tmp/ik-venv virtual env with requirements.txt (created if missing)
#   PYTHON=python3.11    interpreter that creates it
#   SOLVERS=             compare.py's --solvers (default: all)
#   WARMUP=200           untimed solves before each timed pass
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
OUT="$ROOT/target/ik-bench"
VENV="${IK_VENV:-/tmp/ik-venv}"
PYTHON="${PYTHON:-python3.11}"
COUNT="${COUNT:-10000}"
ROBOTS="${ROBOTS:-panda ur5e iiwa14}"
WARMUP="${WARMUP:-200}"
mkdir -p "$OUT"

# ---------------------------------------------------------------- venv
echo "== venv $VENV"
if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check --upgrade pip || true
fi
PY="$VENV/bin/python"
module_of() { # PyPI name -> module to import
  case "$1" in
    pin) echo pinocchio ;;
    roboticstoolbox-python) echo roboticstoolbox ;;
    optik-py) echo optik ;;
    Klampt | klampt) echo klampt ;;
    *) echo "$1" ;;
  esac
}
SKIPS="$OUT/skipped.tsv"
: > "$SKIPS"
while IFS= read -r line; do
  line="${line%%#*}"
  line="$(echo "$line" | xargs)"
  [ -z "$line" ] && continue
  pkg="${line%%[=<>!~ ]*}"
  mod="$(module_of "$pkg")"
  if ! "$VENV/bin/pip" install -q --disable-pip-version-check "$line" > "$OUT/pip-$pkg.log" 2>&1; then
    reason="pip install $line failed: $(grep -v '^\s*$' "$OUT/pip-$pkg.log" | tail -1 | cut -c1-200)"
  elif ! err="$("$PY" -c "import $mod" 2>&1)"; then
    reason="import $mod failed: $(echo "$err" | tail -1 | cut -c1-200)"
  else
    echo "   $line: ok"
    continue
  fi
  if [ "$mod" = pinocchio ] || [ "$mod" = numpy ]; then
    echo "   $reason" >&2
    echo "$line is required (targets and re-check): stopping" >&2
    exit 1
  fi
  echo "   $pkg: SKIPPED ($reason)"
  printf '%s\t%s\n' "$mod" "$reason" >> "$SKIPS"
done < "$HERE/requirements.txt"
# The kinserve Python client (gRPC and HTTP rows), from this checkout.
CLIENT_OK=1
if ! "$VENV/bin/pip" install -q --disable-pip-version-check "$ROOT/clients/python" > "$OUT/pip-client.log" 2>&1; then
  if "$PY" -c 'import kinserve' 2> /dev/null; then
    echo "   kinserve client: pip install clients/python failed ($(tail -1 "$OUT/pip-client.log")); using the one installed"
  else
    CLIENT_OK=0
    echo "   kinserve client: SKIPPED, no gRPC/HTTP rows (pip install clients/python failed: $(tail -1 "$OUT/pip-client.log"))"
  fi
elif ! "$PY" -c 'import kinserve' 2> /dev/null; then
  CLIENT_OK=0
  echo "   kinserve client: SKIPPED, no gRPC/HTTP rows (import kinserve failed)"
else
  echo "   kinserve client (clients/python): ok"
fi

# ---------------------------------------------------------------- build
echo "== build kinserve (release) and examples/ik_bench"
(cd "$ROOT" && cargo build --release --bin kinserve --example ik_bench)
BIN="$ROOT/target/release/kinserve"
IK_BENCH="$ROOT/target/release/examples/ik_bench"

# One core for the server, the other for the client side (compare.py, the solvers
# and ik_bench), when there are two; taskset only where it exists.
NCPU="$(nproc)"
if command -v taskset > /dev/null && [ "$NCPU" -ge 2 ]; then
  SERVER_CPU=(taskset -c 0)
  CLIENT_CPU=(taskset -c 1)
else
  SERVER_CPU=()
  CLIENT_CPU=()
fi

# ---------------------------------------------------------------- server
SERVER_PID=""
stop_server() {
  if [ -n "$SERVER_PID" ] && kill -0 "$SERVER_PID" 2> /dev/null; then
    kill "$SERVER_PID" 2> /dev/null || true
    wait "$SERVER_PID" 2> /dev/null || true
  fi
}
trap stop_server EXIT INT TERM

SOLVER_ARGS=()
if [ -n "${SOLVERS:-}" ]; then
  SOLVER_ARGS=(--solvers "$SOLVERS")
fi
SERVER_ARGS=()
if [ "$CLIENT_OK" = 1 ]; then
  read -r HTTP_PORT GRPC_PORT < <("$PY" -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])
for x in s: x.close()')
  echo "== kinserve on 127.0.0.1:$HTTP_PORT (HTTP), 127.0.0.1:$GRPC_PORT (gRPC), --threads 1 --io-threads 1"
  "${SERVER_CPU[@]}" "$BIN" --http-addr "127.0.0.1:$HTTP_PORT" --grpc-addr "127.0.0.1:$GRPC_PORT" \
    --robots-dir "$ROOT/robots" --threads 1 --io-threads 1 --shutdown-grace-ms 1000 \
    > "$OUT/server.log" 2>&1 &
  SERVER_PID=$!
  for _ in $(seq 1 100); do
    if curl -fs "http://127.0.0.1:$HTTP_PORT/readyz" > /dev/null 2>&1; then break; fi
    if ! kill -0 "$SERVER_PID" 2> /dev/null; then
      echo "kinserve exited; see $OUT/server.log" >&2
      tail -5 "$OUT/server.log" >&2
      exit 1
    fi
    sleep 0.2
  done
  curl -fs "http://127.0.0.1:$HTTP_PORT/readyz" > /dev/null
  SERVER_ARGS=(--http "http://127.0.0.1:$HTTP_PORT" --grpc "127.0.0.1:$GRPC_PORT")
fi

# ---------------------------------------------------------------- run
{
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), nproc $NCPU"
  echo "kernel $(uname -r); $(rustc -V 2> /dev/null || echo 'rustc ?'); $("$PY" -V)"
  echo "kinserve $(git -C "$ROOT" rev-parse --short HEAD 2> /dev/null || echo '?')$(git -C "$ROOT" diff --quiet HEAD -- src examples/ik_bench.rs 2> /dev/null || echo ' (+ uncommitted changes)')"
  echo "COUNT=$COUNT ROBOTS=\"$ROBOTS\"; pinning: server '${SERVER_CPU[*]:-none}', client side '${CLIENT_CPU[*]:-none}'"
  echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
} > "$OUT/machine.txt"
cat "$OUT/machine.txt"

echo "== compare"
OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 RAYON_NUM_THREADS=1 \
  "${CLIENT_CPU[@]}" "$PY" "$HERE/compare.py" --root "$ROOT" --out "$OUT" --count "$COUNT" \
  --robots "$ROBOTS" --warmup "$WARMUP" --ik-bench "$IK_BENCH" --skip-reasons "$SKIPS" \
  "${SERVER_ARGS[@]}" "${SOLVER_ARGS[@]}"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/machine.txt"
{ cat "$OUT/machine.txt"; echo; cat "$OUT/results.md"; } > "$OUT/results.md.tmp" && mv "$OUT/results.md.tmp" "$OUT/results.md"
echo "== done: $OUT/results.md"
