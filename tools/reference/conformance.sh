#!/usr/bin/env bash
# Conformance run: compare kinserve with Pinocchio on every suitable robot of example-robot-data.
#
#   tools/reference/conformance.sh [extra arguments for the conformance example]
#
# 1. creates a Python venv (default target/conformance/venv; reused if present),
# 2. pip installs tools/reference/requirements.txt into it,
# 3. writes fixtures with pinocchio_fixtures.py --example-robot-data into target/conformance/fixtures
#    (skipped robots and why: target/conformance/fixtures/skipped.json),
# 4. runs `cargo run --release --example conformance -- target/conformance/fixtures` from the repo root
#    and exits with its status.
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

step "writing Pinocchio fixtures of example-robot-data into $OUT"
run rm -rf "$OUT"
start=$SECONDS
run "$VENV/bin/python" tools/reference/pinocchio_fixtures.py --example-robot-data --out "$OUT"
step "fixtures written in $((SECONDS - start)) s: $(du -sh "$OUT" | cut -f1) in $OUT"

step "running the Rust conformance example"
status=0
run cargo run --release --example conformance -- "$OUT" "$@" || status=$?
if [[ $status -eq 0 ]]; then
  step "conformance: passed"
else
  step "conformance: FAILED (exit status $status)"
fi
exit "$status"
