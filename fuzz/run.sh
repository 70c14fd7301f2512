#!/usr/bin/env bash
# Runs one fuzz target for a fixed time (default 600 s) with the flags of README.md
# and prints one summary row for the README's run table:
#
#   fuzz/run.sh <target> [seconds]
#
# The log goes to fuzz/logs/<target>-<UTC time>.log (not committed); new inputs to
# fuzz/corpus/<target> (not committed); a crash to fuzz/artifacts/<target>/.
set -euo pipefail
cd "$(dirname "$0")"
target=${1:?usage: fuzz/run.sh <urdf|dh|http_json|grpc_proto> [seconds]}
secs=${2:-600}
case $target in
urdf) extra=(-dict=dicts/urdf.dict) ;;
dh | http_json) extra=(-dict=dicts/json.dict) ;;
grpc_proto) extra=() ;;
*) echo "unknown target $target" >&2; exit 2 ;;
esac
mkdir -p "corpus/$target" logs
log="logs/$target-$(date -u +%Y%m%dT%H%M%SZ).log"
echo "building $target" >&2
RUSTC_BOOTSTRAP=1 cargo fuzz build -s none "$target" >"$log.build" 2>&1 || {
    cat "$log.build" >&2
    exit 1
}
echo "fuzzing $target for ${secs}s, log $log" >&2
start=$(date +%s)
set +e
RUSTC_BOOTSTRAP=1 cargo fuzz run -s none "$target" "corpus/$target" "seeds/$target" -- \
    -max_total_time="$secs" "${extra[@]}" -timeout=25 -print_final_stats=1 >"$log" 2>&1
rc=$?
set -e
end=$(date +%s)
stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -1; }
execs=$(stat number_of_executed_units)
rate=$(stat average_exec_per_sec)
rss=$(stat peak_rss_mb)
# libFuzzer's last status line: the corpus it holds (seeds included), units/bytes.
corpus=$(grep -o 'corp: [0-9]*/[0-9]*[a-zA-Z]*' "$log" | tail -1 | sed 's/corp: //')
cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | sed 's/cov: //')
crash=yes
if [ "$rc" -eq 0 ] && ! grep -qE '^(==[0-9]+== ERROR|SUMMARY: libFuzzer|artifact_prefix.*Test unit written)' "$log"; then
    crash=no
fi
echo "| \`$target\` | $(date -u -d "@$start" +%H:%M) | $((end - start)) s | ${execs:-?} | ${rate:-?} | ${corpus:-?} | ${cov:-?} | ${rss:-?} MB | $([ $crash = no ] && echo yes || echo "**no** (exit $rc)") |"
