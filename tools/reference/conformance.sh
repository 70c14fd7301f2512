#!/usr/bin/env bash
# Conformance run: compare kinserve with Pinocchio on every suitable robot of example-robot-data,
# and check where the committed fixtures come from.
#
#   tools/reference/conformance.sh [extra arguments for the conformance example]
#   tools/reference/conformance.sh --write-expect tools/reference/expected_conformance.json
#       (deliberately update the expected compared / skipped robots; review and commit the diff)
#
# 1. creates a Python venv (default target/conformance/venv; reused if present),
# 2. pip installs tools/reference/requirements.txt into it,
# 3. provenance of the committed fixtures: provenance.py regenerates tests/fixtures/pinocchio from
#    robots/*.urdf and compares byte for byte; selfcheck.py checks the committed fixtures and
#    testdata/*.urdf against an independent FK and finite differences; robots/check_dh_urdf.py
#    validates the bundled robot models,
# 4. writes fixtures with pinocchio_fixtures.py --example-robot-data into target/conformance/fixtures
#    (skipped robots and why: target/conformance/fixtures/skipped.json),
# 5. runs `cargo run --release --example conformance -- target/conformance/fixtures
#    --expect tools/reference/expected_conformance.json` from the repo root: every robot must agree,
#    and the robots compared and skipped (with their reasons) must be exactly the expected ones.
#
# Every check runs even when an earlier one failed; the exit status is non-zero when any failed,
# and the failed ones are listed at the end. A one-line status per check goes to
# target/conformance/status.txt (printed in the summary of .ci/run).
#
# Environment: CONFORMANCE_VENV, CONFORMANCE_FIXTURES (directories, relative to the repo root or absolute),
# PYTHON (interpreter that creates the venv; default python3.11 if present, else python3).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
VENV="${CONFORMANCE_VENV:-target/conformance/venv}"
OUT="${CONFORMANCE_FIXTURES:-target/conformance/fixtures}"
if [[ -z "${PYTHON:-}" ]]; then
  if command -v python3.11 >/dev/null 2>&1; then PYTHON=python3.11; else PYTHON=python3; fi
fi

step() { echo "==> $*"; }
run() { echo "+ $*"; "$@"; }

STATUS=target/conformance/status.txt
mkdir -p "$(dirname "$STATUS")"
: >"$STATUS"
finished=0
trap 'st=$?; [[ $finished -eq 1 ]] || echo "FAILED  conformance.sh stopped early (exit status $st)" >>"$STATUS"' EXIT

step "repo root: $ROOT"
if [[ -x "$VENV/bin/python" ]]; then
  step "reusing venv $VENV ($("$VENV/bin/python" --version 2>&1))"
else
  step "creating venv $VENV with $PYTHON ($("$PYTHON" --version 2>&1))"
  run mkdir -p "$(dirname "$VENV")"
  run "$PYTHON" -m venv "$VENV"
fi

step "installing tools/reference/requirements.txt"
run "$VENV/bin/python" -m pip install --disable-pip-version-check -q -r tools/reference/requirements.txt

failed=()
# check LABEL COMMAND...: runs it, records "ok"/"FAILED" for LABEL, never stops the script.
check() {
  local label=$1 t0=$SECONDS st=0
  shift
  step "$label"
  run "$@" || st=$?
  if [[ $st -eq 0 ]]; then
    echo "ok      $label ($((SECONDS - t0)) s)" >>"$STATUS"
  else
    echo "FAILED  $label (exit status $st)" >>"$STATUS"
    failed+=("$label")
    step "FAILED: $label (exit status $st)"
  fi
}

check "committed fixtures regenerate byte for byte (provenance.py)" \
  "$VENV/bin/python" tools/reference/provenance.py
check "committed fixtures vs independent FK and finite differences (selfcheck.py)" \
  "$VENV/bin/python" tools/reference/selfcheck.py tests/fixtures/pinocchio/*.json
check "tools/reference/testdata/*.urdf (selfcheck.py)" "$VENV/bin/python" tools/reference/selfcheck.py
check "bundled robot models (robots/check_dh_urdf.py)" "$VENV/bin/python" robots/check_dh_urdf.py

run rm -rf "$OUT"
check "Pinocchio fixtures of example-robot-data into $OUT (pinocchio_fixtures.py)" \
  "$VENV/bin/python" tools/reference/pinocchio_fixtures.py --example-robot-data --out "$OUT"

check "kinserve vs Pinocchio on example-robot-data, robots as tools/reference/expected_conformance.json" \
  cargo run --release --example conformance -- "$OUT" --expect tools/reference/expected_conformance.json "$@"

check "release server for the IK check (cargo build --release --bin kinserve)" \
  cargo build --release --locked --bin kinserve
check "kinserve's SRDF named states vs Pinocchio's loadReferenceConfigurations on the example-robot-data SRDFs (srdf_conformance.py)" \
  "$VENV/bin/python" tools/reference/srdf_conformance.py --server "${KINSERVE_BIN:-${CARGO_TARGET_DIR:-target}/release/kinserve}"
check "kinserve's position IK on the example-robot-data arms, every answer re-checked by Pinocchio (ik_conformance.py)" \
  "$VENV/bin/python" tools/reference/ik_conformance.py --fixtures "$OUT" --server "${CARGO_TARGET_DIR:-target}/release/kinserve"

# Robotics Toolbox's manipulability / jacobm / payload_capacity vs the release server (docstring of rtb_conformance.py); own venv: CONFORMANCE_RTB_VENV
RTB_VENV="${CONFORMANCE_RTB_VENV:-target/conformance/rtb-venv}"
[[ -x "$RTB_VENV/bin/python" ]] || run "$PYTHON" -m venv "$RTB_VENV"
run "$RTB_VENV/bin/python" -m pip install --disable-pip-version-check -q -r tools/reference/requirements-rtb.txt
check "kinserve's manipulability and its gradient, gravity torque and payload capacity (1 kg, a force, a wrench) vs Robotics Toolbox manipulability / jacobm / payload_capacity on panda, ur5e, iiwa14 (rtb_conformance.py)" \
  "$RTB_VENV/bin/python" tools/reference/rtb_conformance.py --server "${KINSERVE_BIN:-${CARGO_TARGET_DIR:-target}/release/kinserve}"
check "kinserve's DH tables (flipped joints included) vs Robotics Toolbox fkine / jacob0 on its 24 DH models (rtb_dh.py)" \
  "$RTB_VENV/bin/python" tools/reference/rtb_dh.py --server "${KINSERVE_BIN:-${CARGO_TARGET_DIR:-target}/release/kinserve}"

# kinserve's MJCF reader vs MuJoCo's own FK and Jacobians on the MJCF models gymnasium and dm_control ship
# (docstring of mujoco_conformance.py); own venv: CONFORMANCE_MUJOCO_VENV
MUJOCO_VENV="${CONFORMANCE_MUJOCO_VENV:-target/conformance/mujoco-venv}"
[[ -x "$MUJOCO_VENV/bin/python" ]] || run "$PYTHON" -m venv "$MUJOCO_VENV"
run "$MUJOCO_VENV/bin/python" -m pip install --disable-pip-version-check -q --no-deps -r tools/reference/requirements-mujoco.txt
check "kinserve's MJCF FK and Jacobians of every body and site vs MuJoCo mj_kinematics / mj_jacBody / mj_jacSite (mujoco_conformance.py)" \
  "$MUJOCO_VENV/bin/python" tools/reference/mujoco_conformance.py --server "${KINSERVE_BIN:-${CARGO_TARGET_DIR:-target}/release/kinserve}"

finished=1
if [[ ${#failed[@]} -eq 0 ]]; then
  step "conformance: passed"
  exit 0
fi
step "conformance: FAILED (${#failed[@]} check(s)):"
printf '      %s\n' "${failed[@]}"
exit 1
