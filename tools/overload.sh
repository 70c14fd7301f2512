#!/usr/bin/env bash
# Overload test of a release kinserve, with a summary to record (README → Reliability).
#
#   bash tools/overload.sh              # defaults below; knobs as environment variables
#   DURATION=60s CONCURRENCY=256 BATCH=5000 bash tools/overload.sh
#
# 1. Builds `kinserve` and `kinserve-load` (release) and starts the server on free
#    loopback ports with its default limits (--max-in-flight 64, one CPU worker per core).
# 2. Capacity: kinserve-load (gRPC, `compute` on panda, BATCH configurations) at a
#    concurrency of 2 × cores, which keeps the CPU pool busy without shedding: the
#    admitted req/s the server computes.
# 3. Overload for DURATION: CONCURRENCY closed-loop tasks on gRPC and as many on HTTP,
#    the same large batches; meanwhile /healthz and grpc.health.v1 are probed at
#    HEALTH_RATE req/s each by kinserve-load (keep-alive connections), /healthz 5 times a
#    second by curl (a new connection each, as a Kubernetes probe), with latencies; the
#    server's VmRSS / VmHWM are
#    sampled from /proc/<pid>/status every 100 ms.
# 4. After the load: a normal HTTP request and a short gRPC run must succeed with no
#    error, and the capacity run is repeated.
# 5. Shutdown under load: the overload is started again, and once the compute slots are
#    full the server gets SIGTERM; the time until it exits and its exit status are measured.
#
# Exit status: non-zero when a check fails (health answered with errors, a normal
# request after the load failed, nothing was shed, the server did not exit 0).
set -euo pipefail
cd "$(dirname "$0")/.."

DURATION=${DURATION:-30s}
CONCURRENCY=${CONCURRENCY:-128}
BATCH=${BATCH:-2000}
ROBOT=${ROBOT:-panda}
OP=${OP:-compute}
HEALTH_RATE=${HEALTH_RATE:-20}
SERVER_ARGS=${SERVER_ARGS:-}

target_dir=${CARGO_TARGET_DIR:-target}
out=$(mktemp -d /tmp/kinserve-overload.XXXXXX)
cores=$(nproc)

echo "== building (release)" >&2
cargo build --release --quiet --bin kinserve --bin kinserve-load
# Run copies: a later build into the same target directory cannot swap them mid-run.
cp "$target_dir/release/kinserve" "$target_dir/release/kinserve-load" "$out/"
bin=$out

free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
http_port=$(free_port)
grpc_port=$(free_port)
while [ "$grpc_port" = "$http_port" ]; do grpc_port=$(free_port); done
HTTP=127.0.0.1:$http_port
GRPC=127.0.0.1:$grpc_port

server_pid=
sampler_pid=
cleanup() {
    [ -n "$sampler_pid" ] && kill "$sampler_pid" 2>/dev/null || true
    [ -n "$server_pid" ] && kill -KILL "$server_pid" 2>/dev/null || true
}
trap cleanup EXIT

start_server() {
    # shellcheck disable=SC2086
    "$bin/kinserve" --http-addr "$HTTP" --grpc-addr "$GRPC" --log warn $SERVER_ARGS \
        >>"$out/server.log" 2>&1 &
    server_pid=$!
    for _ in $(seq 200); do
        curl -sf "http://$HTTP/readyz" >/dev/null 2>&1 && return 0
        sleep 0.05
    done
    echo "the server did not become ready; log:" >&2
    cat "$out/server.log" >&2
    exit 1
}

rss_kb() { awk -v k="$1:" '$1 == k { print $2 }' "/proc/$server_pid/status"; }

load() { # load <transport> <concurrency> <duration> <json file> [more args]
    local transport=$1 conc=$2 dur=$3 json=$4
    shift 4
    local addr=$GRPC
    [ "$transport" = http ] && addr=$HTTP
    "$bin/kinserve-load" --transport "$transport" --target "$addr" --op "$OP" \
        --robot "$ROBOT" --batch "$BATCH" --concurrency "$conc" --duration "$dur" \
        --timeout 60s --no-progress --json "$json" "$@" >"${json%.json}.txt" 2>&1 || true
}

health() { # health <transport> <duration> <json file>
    local addr=$GRPC
    [ "$1" = http ] && addr=$HTTP
    "$bin/kinserve-load" --transport "$1" --target "$addr" --op health --concurrency 2 \
        --rate "$HEALTH_RATE" --duration "$2" --timeout 10s --no-progress --json "$3" \
        >"${3%.json}.txt" 2>&1 || true
}

j() { jq -r "$1" "$2"; }

start_server
echo "== server pid $server_pid, HTTP $HTTP, gRPC $GRPC, $cores cores; results in $out" >&2
rss_before=$(rss_kb VmRSS)

echo "== capacity: gRPC $OP $ROBOT batch $BATCH, concurrency $((2 * cores)), 10 s" >&2
load grpc $((2 * cores)) 10s "$out/capacity.json"
cap_rps=$(j '.results.requests_per_s' "$out/capacity.json")
cap_p99=$(j '.results.latency_us.p99' "$out/capacity.json")

echo "== overload: $CONCURRENCY tasks on gRPC + $CONCURRENCY on HTTP for $DURATION" >&2
(
    while kill -0 "$server_pid" 2>/dev/null; do
        printf '%s %s %s\n' "$(date +%s.%N)" "$(rss_kb VmRSS)" "$(rss_kb VmHWM)"
        sleep 0.1
    done
) >"$out/rss.txt" 2>/dev/null &
sampler_pid=$!
health http "$DURATION" "$out/health_http.json" &
h1=$!
health grpc "$DURATION" "$out/health_grpc.json" &
h2=$!
# And /healthz over a new connection each time (as a Kubernetes probe does), 5 a second:
# "<seconds> <HTTP status>" per probe.
secs=${DURATION%s}
(
    end=$(($(date +%s) + ${secs%.*}))
    while [ "$(date +%s)" -lt "$end" ]; do
        curl -s -o /dev/null --max-time 30 -w '%{time_total} %{http_code}\n' "http://$HTTP/healthz" || echo "30 000"
        sleep 0.2
    done
) >"$out/health_curl.txt" 2>/dev/null &
h3=$!
load grpc "$CONCURRENCY" "$DURATION" "$out/over_grpc.json" &
l1=$!
load http "$CONCURRENCY" "$DURATION" "$out/over_http.json" &
l2=$!
wait "$l1" "$l2" "$h1" "$h2" "$h3"
for f in over_grpc over_http health_http health_grpc; do
    [ -s "$out/$f.json" ] || { echo "FAIL: $f did not run:" >&2; cat "$out/$f.txt" >&2; exit 1; }
done
kill "$sampler_pid" 2>/dev/null || true
wait "$sampler_pid" 2>/dev/null || true
sampler_pid=
peak_rss=$(awk 'BEGIN { m = 0 } $2 > m { m = $2 } END { print m }' "$out/rss.txt")
hwm=$(rss_kb VmHWM)
samples=$(wc -l <"$out/rss.txt")

echo "== after the load" >&2
sleep 1
rss_after=$(rss_kb VmRSS)
fk_status=$(curl -s -o "$out/after_fk.json" -w '%{http_code}' "http://$HTTP/v1/robots/$ROBOT/fk" \
    -H 'content-type: application/json' -d '{"q": [0, -0.5, 0, -2, 0, 1.5, 0.8, 0.02]}')
"$bin/kinserve-load" --transport grpc --target "$GRPC" --op fk --robot "$ROBOT" --batch 100 \
    --concurrency 1 --requests 50 --no-progress --json "$out/after_grpc.json" >/dev/null 2>&1 || true
load grpc $((2 * cores)) 10s "$out/recovered.json"
rss_end=$(rss_kb VmRSS)

echo "== shutdown under load: SIGTERM once a new overload keeps the server full" >&2
load grpc "$CONCURRENCY" 20s "$out/term_grpc.json" &
t1=$!
load http "$CONCURRENCY" 20s "$out/term_http.json" &
t2=$!
# The load tools prime their connections one by one first: wait until the compute
# slots are full (or 15 s), then 1 s more.
in_flight=0
for _ in $(seq 150); do
    in_flight=$(curl -s --max-time 2 "http://$HTTP/metrics" | awk '/^kinserve_requests_in_flight/ { print int($2) }')
    [ "${in_flight:-0}" -ge 64 ] && break
    sleep 0.1
done
sleep 1
in_flight=$(curl -s --max-time 2 "http://$HTTP/metrics" | awk '/^kinserve_requests_in_flight/ { print int($2) }')
t0=$(date +%s%N)
kill -TERM "$server_pid"
set +e
wait "$server_pid"
server_rc=$?
set -e
term_ms=$((($(date +%s%N) - t0) / 1000000))
server_pid=
wait "$t1" "$t2"

# ---------------------------------------------------------------- summary
sum() { # sum <jq path> <files…>
    local f=$1
    shift
    jq -s "map($f) | add" "$@"
}
codes() { # codes <files…>: every error key with its count, summed over the files
    jq -rs 'map(.results.errors_by_code | to_entries[]) | group_by(.key) | map("\(.[0].key) \(map(.value) | add)") | join(", ")' "$@"
}
shed() { # shed <file>: requests shed (503 / RESOURCE_EXHAUSTED)
    jq '[.results.errors_by_code | to_entries[] | select(.key == "http 503" or .key == "grpc ResourceExhausted") | .value] | add // 0' "$1"
}
other_errors() {
    jq '[.results.errors_by_code | to_entries[] | select(.key != "http 503" and .key != "grpc ResourceExhausted") | .value] | add // 0' "$1"
}
shed_lat() { # shed_lat <file> <quantile key>
    jq -r --arg q "$2" '[.results.error_latency_us | to_entries[] | select(.key == "http 503" or .key == "grpc ResourceExhausted") | .value[$q]] | first // "-"' "$1"
}
row() { # row <transport> <file>
    local f=$2 secs
    secs=$(j '.results.elapsed_s' "$f")
    printf '  %-5s offered %4s tasks  attempts %8.1f req/s  admitted %6.1f req/s (%s ok)  shed %s (503 answered in p50 %s / p99 %s µs)  other errors %s  admitted latency p50 %s / p99 %s / max %s µs\n' \
        "$1" "$(j '.parameters.concurrency' "$f")" \
        "$(jq '.results.requests / .results.elapsed_s' "$f")" \
        "$(j '.results.requests_per_s' "$f")" "$(j '.results.ok' "$f")" \
        "$(shed "$f")" "$(shed_lat "$f" p50)" "$(shed_lat "$f" p99)" "$(other_errors "$f")" \
        "$(j '.results.latency_us.p50 // "-"' "$f")" "$(j '.results.latency_us.p99 // "-"' "$f")" \
        "$(j '.results.latency_us.max // "-"' "$f")"
    : "$secs"
}
term_files=()
for f in "$out"/term_grpc.json "$out"/term_http.json; do [ -s "$f" ] && term_files+=("$f"); done
[ ${#term_files[@]} -gt 0 ] || term_files=(/dev/null)
attempts=$(jq -s 'map(.results.requests / .results.elapsed_s) | add' "$out/over_grpc.json" "$out/over_http.json")
admitted=$(jq -s 'map(.results.requests_per_s) | add' "$out/over_grpc.json" "$out/over_http.json")
shed_total=$(($(shed "$out/over_grpc.json") + $(shed "$out/over_http.json")))
health_errors=$(jq -s 'map(.results.errors) | add' "$out/health_http.json" "$out/health_grpc.json")

{
    echo "kinserve overload, $(date -u +%Y-%m-%dT%H:%MZ), $cores cores ($(uptime | sed 's/.*load average: //' | cut -d, -f1) load average at the end)"
    echo "  server: release, default limits (max in flight 64, $cores CPU workers)${SERVER_ARGS:+, $SERVER_ARGS}"
    echo "  work: $OP on $ROBOT, $BATCH configurations per request"
    printf '  capacity (gRPC, %d tasks, no shedding): %.1f req/s = %.0f configurations/s, p99 %s µs\n' \
        $((2 * cores)) "$cap_rps" "$(jq '.results.configurations_per_s' "$out/capacity.json")" "$cap_p99"
    printf '  overload for %s: %d tasks (%d per transport), offered %.0f req/s = %.0f× capacity; admitted %.1f req/s; shed %d\n' \
        "$DURATION" $((2 * CONCURRENCY)) "$CONCURRENCY" "$attempts" "$(jq -n "$attempts / $cap_rps")" "$admitted" "$shed_total"
    row grpc "$out/over_grpc.json"
    row http "$out/over_http.json"
    for t in http grpc; do
        f=$out/health_$t.json
        printf '  health %-4s %s probes, %s errors, latency p50 %s / p99 %s / max %s µs\n' "$t" \
            "$(j '.results.requests' "$f")" "$(j '.results.errors' "$f")" \
            "$(j '.results.latency_us.p50 // "-"' "$f")" "$(j '.results.latency_us.p99 // "-"' "$f")" \
            "$(j '.results.latency_us.max // "-"' "$f")"
    done
    sort -n "$out/health_curl.txt" | awk '{ t[NR] = $1; if ($2 != 200) bad++ }
        END { i50 = int(NR * 0.5) + 1; i99 = int(NR * 0.99) + 1; if (i99 > NR) i99 = NR
              printf "  health curl %d probes (a new connection each), %d not 200, latency p50 %.0f / p99 %.0f / max %.0f µs\n",
              NR, bad, t[i50] * 1e6, t[i99] * 1e6, t[NR] * 1e6 }'
    printf '  RSS: %d MiB before, peak %d MiB sampled (%d samples), VmHWM %d MiB, %d MiB 1 s after the load, %d MiB at the end\n' \
        $((rss_before / 1024)) $((peak_rss / 1024)) "$samples" $((hwm / 1024)) $((rss_after / 1024)) $((rss_end / 1024))
    printf '  after the load: HTTP fk %s; gRPC fk %s/50 ok; capacity again %.1f req/s (p99 %s µs)\n' \
        "$fk_status" "$(j '.results.ok' "$out/after_grpc.json")" \
        "$(j '.results.requests_per_s' "$out/recovered.json")" "$(j '.results.latency_us.p99' "$out/recovered.json")"
    printf '  SIGTERM under load (%s requests in flight): exited %s after %d ms; the two loads (20 s, cut short by the exit) saw %s ok and errors: %s\n' \
        "${in_flight:-?}" "$server_rc" "$term_ms" \
        "$(sum '.results.ok' "${term_files[@]}")" "$(codes "${term_files[@]}")"
} | tee "$out/summary.txt"

fail=0
[ "$shed_total" -gt 0 ] || { echo "FAIL: nothing was shed (not overloaded?)"; fail=1; }
[ "$health_errors" -eq 0 ] || { echo "FAIL: health checks failed under load"; fail=1; }
[ "$(awk '$2 != 200' "$out/health_curl.txt" | wc -l)" -eq 0 ] || { echo "FAIL: /healthz (curl) failed under load"; fail=1; }
[ "$fk_status" = 200 ] || { echo "FAIL: HTTP fk after the load: $fk_status"; fail=1; }
[ "$(j '.results.errors' "$out/after_grpc.json")" = 0 ] && [ "$(j '.results.ok' "$out/after_grpc.json")" = 50 ] ||
    { echo "FAIL: gRPC fk after the load"; fail=1; }
[ "$server_rc" = 0 ] || { echo "FAIL: the server exited $server_rc after SIGTERM"; fail=1; }
[ "$(j '.results.errors' "$out/over_grpc.json")" != null ] || { echo "FAIL: no gRPC load result"; fail=1; }
exit $fail
