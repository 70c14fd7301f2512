#!/usr/bin/env bash
# kinserve vs Pinocchio, back to back: builds the Pinocchio baseline (bench.cpp) against
# the PyPI package `pin`, runs it, runs the matching kinserve criterion benches, and
# prints the ratios (also written to target/pinocchio-bench/ratios.md).
#
#   benches/pinocchio/run.sh            # from anywhere; works in the repo it lives in
#
# Environment:
#   PIN_VENV=/tmp/pin-venv      virtual env with requirements.txt (created if missing)
#   PYTHON=python3.11           interpreter that creates it
#   CXX=g++
#   KINSERVE_THREADS=1          RAYON_NUM_THREADS of the kinserve run: 1 = single thread,
#                               as Pinocchio (the batch engine's pool is Engine::new(0))
#   ROUNDS=1                    Pinocchio-then-kinserve rounds; with more, each side's time
#                               is the median over the rounds (for a machine that is not idle)
#   PIN_BENCH_ARGS=             extra arguments of the C++ program, e.g. "--quick"
#   SKIP_KINSERVE=1             only the Pinocchio side (the table then lacks kinserve)
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
OUT="$ROOT/target/pinocchio-bench"
VENV="${PIN_VENV:-/tmp/pin-venv}"
PYTHON="${PYTHON:-python3.11}"
CXX="${CXX:-g++}"
THREADS="${KINSERVE_THREADS:-1}"
ROUNDS="${ROUNDS:-1}"
mkdir -p "$OUT"

echo "== venv $VENV"
if ! "$VENV/bin/python" -c 'import pinocchio, cmeel' 2>/dev/null \
   || [ ! -d "$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix/include/eigen3" ]; then
  "$PYTHON" -m venv "$VENV"
  "$VENV/bin/pip" install -q -r "$HERE/requirements.txt"
fi
PREFIX="$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix"
echo "   pin $("$VENV/bin/python" -c 'import pinocchio; print(pinocchio.__version__)'), prefix $PREFIX"

echo "== models -> $OUT"
"$VENV/bin/python" "$HERE/gen_models.py" --robots "$ROOT/robots" --out "$OUT"

# Compile definitions the installed CMake config exports for pinocchio::pinocchio_default
# (lib/cmake/pinocchio/pinocchioTargets.cmake).
COMMON=(-O3 -DNDEBUG -std=c++17 -I"$PREFIX/include" -I"$PREFIX/include/eigen3"
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12)
LINK=(-L"$PREFIX/lib" -Wl,-rpath,"$PREFIX/lib")
build() { # name compile-flags... -- libraries...
  local bin="$OUT/$1"; shift
  local flags=() libs=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do flags+=("$1"); shift; done
  [ $# -gt 0 ] && shift
  libs=("$@")
  if [ ! -x "$bin" ] || [ "$HERE/bench.cpp" -nt "$bin" ] || [ "$HERE/run.sh" -nt "$bin" ]; then
    "$CXX" "${COMMON[@]}" "${flags[@]}" "$HERE/bench.cpp" -o "$bin.tmp" "${LINK[@]}" "${libs[@]}"
    mv "$bin.tmp" "$bin"
  fi
}
echo "== build Pinocchio baseline ($("$CXX" --version | head -1))"
# inline: every template compiled here for this CPU.
# lib: the algorithms come from libpinocchio_default.so. No -march=native there: with AVX,
# Eigen's alignment (EIGEN_MAX_ALIGN_BYTES 32) would differ from the wheel's build, and
# objects crossing the library boundary break (free(): invalid pointer).
build bench-inline -march=native -- -lboost_serialization &
p1=$!
build bench-lib -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -- -lpinocchio_default -lboost_serialization &
p2=$!
wait $p1
wait $p2

if [ -z "${SKIP_KINSERVE:-}" ]; then
  echo "== build kinserve benches"
  (cd "$ROOT" && cargo bench --bench core --no-run)
fi

{
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), nproc $(nproc)"
  echo "kernel $(uname -r); $("$CXX" --version | head -1); $(rustc -V 2>/dev/null || echo 'rustc ?')"
  echo "pin $("$VENV/bin/python" -c 'import pinocchio; print(pinocchio.__version__)'), Eigen 3.4.1 (cmeel-eigen); kinserve ${KINSERVE_REV:-$(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo '?')$(git -C "$ROOT" diff --quiet HEAD -- src benches/core.rs 2>/dev/null || echo ' (+ uncommitted changes)')}"
  echo "kinserve RAYON_NUM_THREADS=$THREADS; rounds $ROUNDS; load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
} > "$OUT/machine.txt"

FILTER='^(fk|fk_jacobian|gravity|frame_velocity|jacobian_derivative|singularity)/(panda|ur5e)$|^(svd|singular_values)/6x7$|^batch_fk(_jacobian)?/panda/(1024|16384)$'
rm -rf "$OUT"/pinocchio-r*.jsonl "$OUT"/criterion-r*
for r in $(seq 1 "$ROUNDS"); do
  echo "== round $r/$ROUNDS: Pinocchio baseline"
  for v in inline lib; do
    # shellcheck disable=SC2086
    "$OUT/bench-$v" "$OUT" ${PIN_BENCH_ARGS:-} | tee -a "$OUT/pinocchio-r$r.jsonl"
  done
  if [ -z "${SKIP_KINSERVE:-}" ]; then
    echo "== round $r/$ROUNDS: kinserve benches (RAYON_NUM_THREADS=$THREADS)"
    # KINSERVE_PINOCCHIO_CHECK: the bench first checks kinserve's results against
    # Pinocchio's (check.tsv, from gen_models.py) and exits if they differ.
    (cd "$ROOT" && RAYON_NUM_THREADS="$THREADS" CRITERION_HOME="$OUT/criterion-r$r" \
      KINSERVE_PINOCCHIO_CHECK="$OUT/check.tsv" cargo bench --bench core -- "$FILTER")
  fi
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/machine.txt"

echo "== ratios"
"$VENV/bin/python" "$HERE/compare.py" --out "$OUT"
