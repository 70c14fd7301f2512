#!/usr/bin/env bash
# Regenerates the committed gRPC stubs (src/kinserve/v1/kinserve_pb2{,_grpc}.py{,i})
# from proto/kinserve/v1/kinserve.proto. Needs grpcio-tools==1.86.0 (the `test` extra):
#   pip install './clients/python[test]' && bash clients/python/gen_stubs.sh
# OUT=dir writes them elsewhere (tests/test_stubs_in_sync.py compares the two).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
out="${OUT:-$here/src}"
mkdir -p "$out"
"${PYTHON:-python}" -m grpc_tools.protoc -I "$repo/proto" \
    --python_out="$out" --pyi_out="$out" --grpc_python_out="$out" \
    "$repo/proto/kinserve/v1/kinserve.proto"
