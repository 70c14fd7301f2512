#!/usr/bin/env bash
# CI of the Python client: a fresh virtual environment, `pip install` of the package
# from the repository (as a user would), mypy --strict over it, then pytest against a
# real kinserve that the tests start on free loopback ports.
#
#   KINSERVE_BIN  the server binary (default: target/release/kinserve, built here when
#                 missing; $CARGO_TARGET_DIR is honoured)
#   PY_VENV       where the venv goes (default: target/kinserve-py-venv)
#   PYTHON        the interpreter that makes the venv (default: python3)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
cd "$repo"
target="${CARGO_TARGET_DIR:-$repo/target}"
bin="${KINSERVE_BIN:-$target/release/kinserve}"
if [[ ! -x "$bin" ]]; then
    echo "== building $bin"
    cargo build --release --locked --bin kinserve
fi
bin="$(realpath "$bin")"  # the tests run from clients/python
venv="${PY_VENV:-$target/kinserve-py-venv}"
echo "== venv $venv"
"${PYTHON:-python3}" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "$here[test]"
# Not editable, and reinstalled from the work tree even when the venv is reused: the
# tests use the installed package (py.typed, stubs and all).
"$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps "$here"
"$venv/bin/python" - <<'PY'
import pathlib, kinserve
pkg = pathlib.Path(kinserve.__file__).parent
assert (pkg / "py.typed").exists(), "py.typed missing from the installed package"
assert (pkg / "v1" / "kinserve_pb2.pyi").exists(), "stub types missing from the installed package"
print("installed", kinserve.__version__, "from", pkg)
PY
echo "== mypy --strict"
(cd "$here" && "$venv/bin/python" -m mypy)
echo "== pytest (server: $bin)"
(cd "$here" && KINSERVE_BIN="$bin" "$venv/bin/python" -m pytest -q -p no:cacheprovider tests)
